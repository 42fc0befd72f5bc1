description: "The recorded KTH taker (motion capture) receives the tape box from the robot"
duration: 90.0
station:
  objects:
  - {name: tape_box, model: tape_box.sdf, xyz: [0.60, 0.10, 0.80]}
humans:
- name: taker
  # The recorded taker already faces -x: placed unrotated with the hip at (1.28, 0.04), across
  # the table. Replayed from recording time 2.25 s at 1/40 speed: the right hand is held out
  # from sim 9 s to 65 s (intent "take" 6-72 s, "offering" to the robot's eyes 9-65 s), still
  # at (0.79-0.81, 0.02-0.06, 1.09-1.11) from 20 s to 50 s, in front of the robot's shoulder
  # and within its reach, while the robot picks the box (13-21 s) and brings it.
  driver: !MocapDriver
    person: taker  # the CSV's column prefix
    role: taker  # a held-out right hand takes
    xyz: [0.6, 0.16, 0.0]
    yaw: 0.0
    start_s: 2.25
    time_scale: 0.025
criteria:
  in_hand: {tape_box: taker/right}
  phases: [PICK, GIVE]
