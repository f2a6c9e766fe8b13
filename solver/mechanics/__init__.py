"""The mechanics of Section II: the object's geometry, its contacts and friction cones, the model.

- ``geometry``: the object's polyhedron (``Body``) and its mass properties, closest faces;
- ``solids``: boxes and pyramids in closed form, without a mesh library;
- ``rotation``: rotations by an axis and an angle (Rodrigues), the one copy solver/ uses;
- ``faces``: the object's faces as planar polygons (coplanar triangles merged), for placing fingers;
- ``reach``: where a fingertip can go (not on a face lying against the environment, nor nearer it than
  a margin), for the maps, the placements and the plan's ``unreachable_fingers``;
- ``contacts``: environment and finger contacts, their states under the desired motion, friction cones
  (eq. 1, 2);
- ``model``: ``GraspModel``, the matrices of Section II-B (W_env, C_env, W_rob, C_rob, N_rob, Q_known,
  R) and the sphere vertices l of eq. (9).

May import: ``solver.errors``, ``solver.tolerances``, ``solver.modes``, and of ``solver.io`` (the same
layer: a model is built from a scenario) only ``io.scenario`` (``Scenario``, ``Finger``) and
``io.limits`` (the limits a body is checked against).  Never ``formulation``, ``exact``, ``backends``,
``analysis``, ``studies``, ``planning`` or ``app``.
"""
