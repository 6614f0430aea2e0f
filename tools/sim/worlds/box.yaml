# An empty 1.0 x 0.8 m arena (interior from (0, 0) to (1.0, 0.8)).
name: box
map: maps/box.yaml
start: {x: 0.50, y: 0.40, theta: 0.0}
nest: {x: 0.50, y: 0.40, radius: 0.10}
food:
  - {x: 0.20, y: 0.65, intensity: 1.0}
  - {x: 0.80, y: 0.15, intensity: 1.0}
noise: {seed: 1}
