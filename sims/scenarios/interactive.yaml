description: "You play the human from the browser (W/S/A/D walk, Q/E turn, G gaze, H hand, T take/offer)"
# Run with: attn-drake simulate interactive --realtime 1   and open the Meshcat address.
duration: 600.0
stop_when_done: false
station:
  objects:
  - {name: tape_box, model: tape_box.sdf, xyz: [0.60, 0.10, 0.80]}
  - {name: cube, model: cube.sdf, xyz: [0.70, 0.30, 0.775]}
humans:
- name: you
  driver: !InteractiveDriver
    start: [3.5, 0.0, 3.14159]
