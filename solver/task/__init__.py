"""Planning whole manipulations on the floor: from a start pose to a goal pose by slides, tumbles and pivots.

The room is built on the rest of the solver (plans, placements, sweeps' schedules, the executor) and
nothing in the rest of the solver imports it.

- ``task_file``: ``graspless-task/1`` files read into a checked, frozen ``Task`` (``read_task``);
- ``floor``: the object's states on the floor: the faces it can rest on, its pose on one, where it stands;
- ``rotations``: rotations of the object on the floor: about the vertical, about a line, between two
  directions;
- ``primitives``: the primitives: a slide, a tumble about a floor edge, a pivot about a floor vertex;
- ``samples``: the scenarios of a manipulation's samples, posed, moving and grasped as each sample is;
- ``sequences``: candidate sequences of primitives from the start to the goal, fewest first;
- ``evaluator``: the plans a search spends, memoised, counted against the budget, on the executor;
- ``grasps``: which grasp holds which primitive: the grasp searches and the regrasps;
- ``assignment``: a pool of grasps and the assignment to the primitives with the fewest regrasps;
- ``search``: ``plan_task``, the cheapest planned sequence of primitives within the budget, or why none;
- ``manipulation``: ``Manipulation``, its steps and samples, the modes scheduled along all of it, the
  ``graspless-manipulation/1`` file;
- ``plot``: the picture of a manipulation: the object along the way in 3D, z along the samples.

May import: everything in the solver (``io``, ``mechanics``, ``formulation``, ``backends``, ``exact``,
``methods``, ``analysis``, ``planning``, ``plan_writer``, ``studies``, and ``solver.errors``,
``solver.tolerances``, ``solver.modes``) but ``sim``.  Never ``app``.
"""
