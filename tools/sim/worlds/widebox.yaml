# An empty 1.2 x 0.9 m arena (interior from (0, 0) to (1.2, 0.9)):
# the nest 0.3 m off the left wall, in the open; lamps on the far side.
# Made by make_open_arenas.py (edit it and run it again, not this file).
name: widebox
map: maps/widebox.yaml
start: {x: 0.30, y: 0.45, theta: 0.0000}
nest: {x: 0.30, y: 0.45, radius: 0.10}
food:
  - {x: 0.95, y: 0.72, intensity: 1.0}
  - {x: 0.95, y: 0.18, intensity: 1.0}
  - {x: 0.62, y: 0.75, intensity: 1.0}
noise: {seed: 1}
