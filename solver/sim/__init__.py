"""The physics check: plans executed in MuJoCo and measured against z.

A room of its own: nothing else in ``solver`` imports it, and ``import
solver`` does not load MuJoCo (``simulate`` and the result's types are
exported from ``solver`` lazily).  MuJoCo does the physics; this package
builds the scene (``scene``, ``mjcf``), the desired motion (``motion``), the
fingers' hybrid controller as MuJoCo actuators (``controller``), runs and
their measures (``run``, ``measures``, ``rollout``), the disturbance study
(``directions``, ``study``) and the result file (``result``);
``simulate.simulate`` puts them together.
"""

from __future__ import annotations
