"""The planner's state of one browser, without any browser: what is edited, solved and shown, as data.

May import ``solver``, numpy, scipy, trimesh and the standard library; never
``app.web``, ``app.cli`` or viser (a test pins it), so the state is testable
without a server and another front end could reuse it.

Modules:

- ``planner_state``: ``PlannerState``, the scenario being edited (versions, edits, uploads, downloads)
- ``solving``: ``Solved`` and ``solve_data`` (load + plan of a scenario dict), copies, why no plan is stable
- ``scenario_edits``: the edits as pure functions of a scenario dict; the finger limits
- ``fingertips``: where a fingertip goes (pointer rays, a free spot, a new shape)
- ``raycast``: ray casts against a triangle mesh (vectorised Moller-Trumbore)
- ``motion``: floor edges to tumble about, how a motion is shown
- ``pose``: ``Pose``, where the object stands in the world
- ``rotations``: the app's one rotation helper (scipy's ``Rotation``)
- ``history``: undo / redo entries
- ``analysis_state``: when and what the plan analysis computes, the browser's objective
- ``uploads``: upload limits, presets, where an uploaded scenario's mesh may come from
- ``upload_folder``: one browser's folder of uploaded meshes
- ``files``: uploads read, downloads written
"""
