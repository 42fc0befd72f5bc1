description: "The paper's Section 3.2.2 story: pick, place, switch PLACE to GIVE, receive, place"
# Two objects lie on the table; nobody is there, so the robot picks the tape box and places it
# in the basket. It picks the cube; while it carries it to the basket, alice arrives and holds
# out her hand: GIVE's period drops below PLACE's by more than K_new,old, the executive
# switches to GIVE, replans and hands her the cube. Then bob brings a bottle: RECEIVE, PLACE.
duration: 140.0
station:
  objects:
  - {name: tape_box, model: tape_box.sdf, xyz: [0.60, 0.10, 0.80]}
  - {name: cube, model: cube.sdf, xyz: [0.70, 0.30, 0.775]}
  - {name: bottle, model: bottle.sdf, xyz: [0.50, 0.30, 0.825]}
humans:
- name: alice
  driver: !ScriptedDriver
    start: [5.5, 1.5, 3.14159]
    actions:
    - {kind: walk, at: 51.0, target: [1.25, 0.0, 3.14159], speed: 1.2}
    - {kind: look, toward: robot, duration: 0.5}
    - {kind: take, side: right, duration: 1.0}
    - {kind: stand, duration: 14.0}
    - {kind: withdraw, side: right, duration: 1.0}
    - {kind: leave, speed: 1.2}
- name: bob
  holding: bottle
  shirt_rgba: [0.7, 0.3, 0.2, 1.0]
  driver: !ScriptedDriver
    start: [5.8, -2.0, 2.8]
    actions:
    - {kind: walk, at: 76.0, target: [1.25, -0.2, 3.14159], speed: 1.2}
    - {kind: look, toward: robot, duration: 0.5}
    - {kind: offer, side: right, duration: 1.0}
    - {kind: stand, duration: 14.0}
    - {kind: withdraw, side: right, duration: 1.0}
    - {kind: leave, speed: 1.2}
criteria:
  in_basket: [tape_box, bottle]
  in_hand: {cube: alice/right}
  phases: [PICK, PLACE, PICK, GIVE, RECEIVE, PLACE]
