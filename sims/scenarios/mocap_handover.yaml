description: "The recorded KTH taker (motion capture) receives the tape box from the robot"
duration: 90.0
station:
  objects:
  - {name: tape_box, model: tape_box.sdf, xyz: [0.60, 0.10, 0.80]}
humans:
- name: taker
  driver: !MocapDriver
    person: taker
    xyz: [0.6, 0.16, 0.0]
    yaw: 0.0
    time_scale: 0.15
criteria:
  in_hand: {tape_box: taker/right}
  phases: [PICK, GIVE]
