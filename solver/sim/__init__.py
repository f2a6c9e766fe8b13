"""The physics check: plans executed in MuJoCo and measured against z.

A room of its own: nothing else in ``solver`` imports it, and ``import solver`` does not load MuJoCo
(``simulate`` and the result's types are exported from ``solver`` lazily).  MuJoCo does the physics; this
package builds the scene, the motion and the controller, runs and measures:

- ``simulate``: ``simulate`` puts the rest together: the executed combination, the compared ones with the
  calibration offset, the disturbance study, all on the project's executor;
- ``settings``: ``SimSettings``, every number the physics check chooses, in one frozen object;
- ``errors``: ``SimulationError``, an option or a plan that does not fit the scenario;
- ``plan_check``: the plan's best, a plan file's best or a combination asked for, checked against the
  scenario;
- ``executed``: the combinations executed, with their commands, z, certified bracket and limiting
  disturbance;
- ``scene``: a checked ``Scenario`` as MuJoCo will hold it (plain numbers, picklable), or a refusal naming
  the key;
- ``mjcf``: the scene and a combination of modes as an MJCF model: bodies, actuators, contact pairs;
- ``motion``: the desired motion (the scenario's twist as a slow screw motion) and the run's timeline;
- ``controller``: the fingers' hybrid controller as the tables MuJoCo's integrator actuators follow;
- ``run``: one run in MuJoCo, stepped along the timeline and measured;
- ``measures``: what a run measures, and the rule that makes it a success;
- ``rollout``: what a run leaves to look at, frames of the object, fingertips and contact forces;
- ``directions``: directions of disturbance spread evenly over the unit sphere of R^6 (eq. (6)'s norm);
- ``study``: the jobs for the executor and the bisection of a disturbance threshold;
- ``result``: ``Simulation``, the outcome, and its ``graspless-simulation/1`` file.

May import: everything in the solver but ``task`` (``io``, ``mechanics``, ``formulation``, ``backends``,
``exact``, ``methods``, ``analysis``, ``planning``, ``plan_writer``, ``studies`` for its executor, and
``solver.errors``, ``solver.tolerances``, ``solver.modes``), and MuJoCo.  Never ``task`` or ``app``.
"""

from __future__ import annotations
