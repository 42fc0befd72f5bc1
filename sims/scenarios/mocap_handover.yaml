description: "The recorded KTH taker (motion capture) receives the tape box from the robot"
duration: 60.0
station:
  objects:
  - {name: tape_box, model: tape_box.sdf, xyz: [0.60, 0.10, 0.80]}
humans:
- name: taker
  # The recorded taker already faces -x: placed (no rotation) with the hip at (1.28, 0.04),
  # across the table. Recording 2.0 s on at 1/20 speed: the right hand rises from sim 0 s, is
  # held out ("take", and offering to the robot's eyes) from 10 s to 37 s, and still at
  # (0.79-0.81, 0.02-0.06, 1.09-1.11) from 15 s to 30 s, while the robot picks (~13 s) and
  # brings the box; it withdraws from 37 s ("take" ends at 40 s).
  driver: !MocapDriver
    person: taker
    xyz: [0.6, 0.16, 0.0]
    yaw: 0.0
    start_s: 2.0
    time_scale: 0.05
criteria:
  in_hand: {tape_box: taker/right}
  phases: [PICK, GIVE]
