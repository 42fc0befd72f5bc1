description: "During the give the human looks away: the arm backs off along its path, then resumes"
# Measured: PICK 0.1-21.3 s, GIVE reach 21.4-37 s; she looks away 26-29 s, inside the reach.
duration: 100.0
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
    - {kind: look, at: 26.0, toward: away, duration: 0.5}
    - {kind: look, at: 29.0, toward: robot, duration: 0.5}
criteria:
  in_hand: {tape_box: alice/right}
  phases: [PICK, GIVE]
  backed_off: true
