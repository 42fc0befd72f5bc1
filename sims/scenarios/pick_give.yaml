description: "A human waits across the table with an open hand: pick the tape box and give it"
duration: 90.0
station:
  objects:
  - {name: tape_box, model: tape_box.sdf, xyz: [0.60, 0.10, 0.80]}
humans:
- name: alice
  driver: !ScriptedDriver
    start: [1.25, -0.25, 3.14159]
    actions:
    - {kind: look, toward: robot, duration: 0.5}
    - {kind: take, side: right, duration: 1.0}
criteria:
  in_hand: {tape_box: alice/right}
  phases: [PICK, GIVE]
