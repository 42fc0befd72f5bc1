description: "A human brings a bottle and holds it out: receive it, then place it in the basket"
duration: 130.0
station:
  objects:
  - {name: bottle, model: bottle.sdf, xyz: [0.50, 0.30, 0.825]}  # starts in bob's hand
humans:
- name: bob
  holding: bottle
  driver: !ScriptedDriver
    start: [4.0, 0.5, 3.14159]
    actions:
    - {kind: walk, target: [1.15, 0.0, 3.14159], speed: 1.0}
    - {kind: look, toward: robot, duration: 0.5}
    - {kind: offer, side: right, duration: 1.0}
    - {kind: stand, until: handover}  # until the robot holds the bottle
    - {kind: stand, duration: 6.0}  # while the arm backs off with it
    - {kind: withdraw, side: right, duration: 1.0}
    - {kind: leave, speed: 1.0}
criteria:
  in_basket: [bottle]
  phases: [RECEIVE, PLACE]
