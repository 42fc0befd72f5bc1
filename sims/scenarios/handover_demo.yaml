description: "The paper's Section 3.2.2 story: pick, place, pick, switch PLACE to GIVE, receive, place"
# Two objects lie on the table; nobody is there, so the robot picks the tape box and places it
# in the basket, then picks the cube. alice has come to the table meanwhile (hand down); as the
# robot starts to carry the cube to the basket she holds out her hand: GIVE's period (4) is
# below PLACE's (10) by more than K_new,old = 3, the executive switches PLACE -> GIVE and hands
# her the cube. Then bob brings a bottle: RECEIVE, PLACE.
# The humans' arrivals follow the clock, timed against measured phases (headless run): PICK
# tape 0.1-13.5 s, PLACE tape 13.5-29.0 s, PICK cube 29.1-45.7 s, PLACE cube 45.7-45.8 s
# (switched: alice's hand is still at 45.8 s), GIVE from 45.8 s, RECEIVE from 79.7 s; each
# keeps the hand out until the object has changed hands (`until: handover`), whatever the
# robot's speed. The switch needs her ready within ~1 s after PLACE starts (PLACE's level
# drops below 8 as the cube nears the basket); readier earlier, during PICK's lift, the robot
# goes PICK -> GIVE directly (the criteria still hold).
duration: 160.0
station:
  objects:
  - {name: tape_box, model: tape_box.sdf, xyz: [0.60, 0.10, 0.80]}
  - {name: cube, model: cube.sdf, xyz: [0.70, 0.30, 0.775]}
  - {name: bottle, model: bottle.sdf, xyz: [0.50, 0.30, 0.825]}  # starts in bob's hand
humans:
- name: alice
  driver: !ScriptedDriver
    start: [5.5, 1.5, 3.14159]
    actions:
    - {kind: walk, at: 30.0, target: [1.25, -0.15, 3.14159], speed: 1.2}
    - {kind: look, toward: robot, duration: 0.5}
    - {kind: take, at: 44.8, side: right, duration: 1.0}
    - {kind: stand, until: handover}  # until she holds the cube
    - {kind: stand, duration: 1.5}
    - {kind: withdraw, side: right, duration: 1.0}
    - {kind: leave, speed: 1.2}
- name: bob
  holding: bottle
  shirt_rgba: [0.7, 0.3, 0.2, 1.0]
  driver: !ScriptedDriver
    start: [5.8, -2.0, 2.8]
    actions:
    - {kind: walk, at: 74.0, target: [1.15, 0.0, 3.14159], speed: 1.2}
    - {kind: look, toward: robot, duration: 0.5}
    - {kind: offer, side: right, duration: 1.0}
    - {kind: stand, until: handover}  # until the robot holds the bottle
    - {kind: stand, duration: 6.0}  # while the arm backs off with it (its retreat takes ~6 s)
    - {kind: withdraw, side: right, duration: 1.0}
    - {kind: leave, speed: 1.2}
criteria:
  in_basket: [tape_box, bottle]
  in_hand: {cube: alice/right}
  phases: [PICK, PLACE, PICK, GIVE, RECEIVE, PLACE]
