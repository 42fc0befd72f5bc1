description: "The station alone: the arm holds its configuration, objects rest on the table"
duration: 10.0
