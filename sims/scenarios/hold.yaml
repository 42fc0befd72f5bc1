description: "The station alone: no behaviour runs, the arm holds its configuration"
duration: 10.0
behaviors:
  enabled: []
