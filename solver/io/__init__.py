"""Files in and out: scenarios read into a checked ``Scenario``, plan files read back, atomic writes.

- ``scenario``: ``graspless-scenario/1`` files into a checked, frozen ``Scenario`` (``load_scenario``);
- ``reading``: size-limited bytes, and strict JSON (no NaN, Infinity or huge numbers);
- ``fields``: the fields of a scenario: numbers, vectors, unit normals, objects, JSON data;
- ``shapes``: ``object.shape`` (a box, a pyramid, vertices and faces, a mesh file) made a checked body;
- ``paths``: where a mesh file may be read from (the one confinement check);
- ``presets``: the presets shipped in the assets folder (scenarios, sweeps, meshes), by name;
- ``limits``: the sizes and magnitudes a scenario may have, in one object;
- ``known_keys``: the keys a scenario may hold, and those of a file this version skips (by path);
- ``value_count``: the cap on the values outside a scenario's mesh arrays, checked before the full walk;
- ``plan_file``: the ``graspless-plan/1`` file's vocabulary (``PlanStatus``, ``Choice``) and
  ``read_plan``, which returns a typed, frozen ``PlanFile``;
- ``atomic``: atomic file writes (a temporary file and a rename), for every result file.

May import: ``solver.errors``, ``solver.tolerances``, ``solver.modes``, and of ``solver.mechanics`` (the
same layer: a scenario holds its object's geometry) only ``mechanics.geometry`` and ``mechanics.solids``
(the body a scenario describes), ``mechanics.rotation`` (the pose's rotation) and ``mechanics.contacts``
(the size of the LPs a scenario would give).
Never ``formulation``, ``exact``, ``backends``, ``analysis``, ``studies``, ``planning`` or ``app``:
writing a plan is ``solver.plan_writer``'s.
"""
