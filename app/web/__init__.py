"""The viser web planner: one server, an independent planner per browser.

May import ``app.state``, ``solver``, viser and the rest of the standard and
third-party stack; never ``app.cli``.  Private viser attributes are reached
only through ``viser_adapter``.  The app never builds a matrix: callbacks set
state or call one solver function, drawing reads frozen results inside
``client.atomic()``.

Modules, by what they do:

- the server and a browser's session: ``server`` (``Planner``), ``session`` (``ClientSession``,
  the wiring), ``security`` (who may connect), ``uploads`` (checks in front of viser's handlers),
  ``viser_adapter`` (the private viser uses), ``hosts`` (the small protocols through which the
  parts see the session)
- solving: ``replan`` (newest request only, accept or revert), ``worker`` (``LatestOnly``),
  ``request`` (what a solve is for), ``drag`` (drag events -> ray casts -> re-solves)
- the panel: ``panel`` (every handle), ``panel_writer`` (what it shows), ``plan_html`` (the plan as
  HTML), ``wiring`` (handle events -> actions), ``actions`` (the action table), ``presets``
  (presets, undo and redo), ``in_flight`` (inputs the user is changing), ``debounce`` (typed
  numbers), ``inputs`` (checked values), ``fields`` (typed numbers and their limits in words),
  ``dialogs`` (help, questions), ``help``
- the scene: ``scene`` (``SceneView``), ``scene_parts`` (contacts, fingers, motion, world axes),
  ``retained`` (nodes updated in place), ``view`` (colours, sizes, meshes), ``camera`` (the reset
  view), ``screen`` (scene and panel drawn together)
- features: ``analysis_view`` (reading the plan), ``sweep_tab``, ``map_layer`` and ``placements``
  (the Map folder)
- per browser: ``ui_state`` (selected and dragged finger), ``notifier`` and ``messages``
  (notifications and their log), ``metrics`` (latencies, counters)
"""
