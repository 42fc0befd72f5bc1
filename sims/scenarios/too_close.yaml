description: "A human reaches toward the moving arm: AVOID stops it, it resumes when they step back"
duration: 90.0
station:
  objects:
  - {name: tape_box, model: tape_box.sdf, xyz: [0.60, 0.10, 0.80]}
humans:
- name: carol
  driver: !ScriptedDriver
    start: [1.3, -0.9, 2.5]
    actions:
    - {kind: look, toward: robot, duration: 0.5}
    - {kind: reach, at: 4.0, side: right, toward: tool, duration: 1.0}
    - {kind: withdraw, at: 7.0, side: right, duration: 1.0}
    - {kind: walk, at: 8.0, target: [2.6, -1.2, 2.7], speed: 0.8}
criteria:
  in_basket: [tape_box]
  phases: [PICK, PLACE]
  avoid_stopped: true
