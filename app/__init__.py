"""graspless app: the command line and the viser web planner.

The app holds no mechanics: it reads scenarios, calls ``solver``, and shows or
writes the frozen results.
"""
