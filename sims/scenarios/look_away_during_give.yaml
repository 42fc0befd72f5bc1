description: "During the give the human looks away: the arm backs off along its path, then resumes"
# Measured: PICK 0.1-12.1 s (given on request), GIVE 12.1-39.4 s; she looks away from 4 s after
# the robot holds the box, for 3 s, inside the GIVE reach; the arm backs off, then resumes.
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
    # 4 s after the robot has the box (the give is under way), 3 s of looking away
    - {kind: stand, until: robot_holds}
    - {kind: stand, duration: 4.0}
    - {kind: look, toward: away, duration: 0.5}
    - {kind: stand, duration: 2.5}
    - {kind: look, toward: robot, duration: 0.5}
criteria:
  in_hand: {tape_box: alice/right}
  phases: [PICK, GIVE]
  backed_off: true
