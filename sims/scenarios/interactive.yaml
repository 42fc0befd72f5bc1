description: "You play the human from the browser: H holds out your hand to ask for / offer the object; W/S/A/D walk, Q/E turn, G gaze"
# Run with: attn-drake simulate interactive --realtime 1   and open the Meshcat address.
# The camera starts behind your right shoulder; the HUD at the bottom of the view shows the
# robot's task, your own state (hand, gaze, what the robot perceives) and the keys.
# A handover: press W five times (to 1.25 m from the robot; from farther away your hand is
# out of its reach), then H: your empty hand asks for the object; the robot picks the tape box and
# gives it to you (about 30 s); H again takes your hand back with it.
duration: 600.0
stop_when_done: false
station:
  objects:
  - {name: tape_box, model: tape_box.sdf, xyz: [0.60, 0.10, 0.80]}
  - {name: cube, model: cube.sdf, xyz: [0.70, 0.30, 0.775]}
humans:
- name: you
  driver: !InteractiveDriver
    start: [2.5, 0.0, 3.14159]
