description: "A human walks through the far and interaction spaces and leaves; the robot tracks"
duration: 16.0
station:
  objects: []
humans:
- name: walker
  driver: !ScriptedDriver
    start: [4.8, 2.0, -1.9]
    actions:
    - {kind: walk, target: [2.0, 0.5, -2.6], speed: 1.0}
    - {kind: walk, target: [3.5, -2.5, -1.2], speed: 1.0}
    - {kind: leave, speed: 1.2}
criteria:
  released: [track, avoid]
