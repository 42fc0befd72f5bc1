description: "The recorded KTH taker (motion capture) receives the tape box from the robot"
duration: 90.0
station:
  objects:
  - {name: tape_box, model: tape_box.sdf, xyz: [0.60, 0.10, 0.80]}
humans:
- name: taker
  # The recorded taker already faces -x: placed unrotated with the hip at (1.28, 0.04), across
  # the table. Replayed whole at real speed: the right hand reaches out from recording 2.0 s
  # and is first held out and still (the offer model) at 2.83 s, at (0.79, 0.02, 1.11), in
  # front of the robot's shoulder and within its reach. There the replay holds until the
  # taker has the box (or 60 s pass), then plays on: the hand withdraws with it.
  driver: !MocapDriver
    person: taker  # the CSV's column prefix
    role: taker  # a held-out right hand takes
    xyz: [0.6, 0.16, 0.0]
    yaw: 0.0
    hold_until: handover  # hold at the clip's hold segment until the handover completes
    hold_for_s: 60.0  # the patience
criteria:
  in_hand: {tape_box: taker/right}
  phases: [PICK, GIVE]
