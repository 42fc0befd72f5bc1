description: "Two humans hold out a hand; GIVE chooses the hand with the lower reachability cost"
duration: 90.0
station:
  objects:
  - {name: tape_box, model: tape_box.sdf, xyz: [0.60, 0.10, 0.80]}
humans:
- name: alice
  driver: !ScriptedDriver
    start: [1.25, 0.3, 3.14159]
    actions:
    - {kind: look, toward: robot, duration: 0.5}
    - {kind: take, side: right, duration: 1.0}
- name: dave
  shirt_rgba: [0.7, 0.3, 0.2, 1.0]
  driver: !ScriptedDriver
    start: [1.35, -0.5, 2.8]
    actions:
    - {kind: look, toward: robot, duration: 0.5}
    - {kind: take, side: right, target: [1.0, -0.75, 1.65], duration: 1.0}
criteria:
  in_hand: {tape_box: alice/right}
  phases: [PICK, GIVE]
