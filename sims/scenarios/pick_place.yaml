description: "Nobody around: pick the tape box from the table and place it in the basket"
duration: 60.0
station:
  objects:
  - {name: tape_box, model: tape_box.sdf, xyz: [0.60, 0.10, 0.80]}
criteria:
  in_basket: [tape_box]
  phases: [PICK, PLACE]
