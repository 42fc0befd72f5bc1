description: "A human reaches into the arm's path: AVOID stops it, it resumes when they withdraw"
# carol stands at the table's far edge and puts her hand at a point beside the path from the
# tape box to the basket, below her pelvis height (so it is not perceived as an offer, which
# would release GIVE). When the moving arm comes within avoid.stop_distance (minimal
# body distance) AVOID stops it; it resumes after she withdraws (beyond resume_distance) and
# steps back. Measured: PICK 0.1-22.4 s, PLACE from 22.4 s, AVOID stop 25-31 s, PLACE done 45 s.
duration: 90.0
station:
  objects:
  - {name: tape_box, model: tape_box.sdf, xyz: [0.60, 0.10, 0.80]}
humans:
- name: carol
  driver: !ScriptedDriver
    start: [1.2, -0.2, 3.14159]
    actions:
    - {kind: look, toward: robot, duration: 0.5}
    - {kind: reach, at: 10.0, side: right, toward: point, target: [0.88, -0.2, 0.92], duration: 1.5}
    - {kind: withdraw, at: 34.0, side: right, duration: 1.0}
    - {kind: walk, at: 35.0, target: [2.2, -0.6, 3.14159], speed: 0.8}
criteria:
  in_basket: [tape_box]
  phases: [PICK, PLACE]
  avoid_stopped: true
