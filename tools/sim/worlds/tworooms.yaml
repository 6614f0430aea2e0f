# Two 0.8 x 0.8 m rooms side by side (1.6 x 0.8 m inside) joined by a
# 0.22 m door in the middle of the wall between them. The nest is in the
# middle of the left room, in the open; the robot starts in the right
# room, 0.9 m from the nest, facing the door.
# Made by make_open_arenas.py (edit it and run it again, not this file).
name: tworooms
map: maps/tworooms.yaml
start: {x: 1.30, y: 0.40, theta: 3.1416}
nest: {x: 0.40, y: 0.40, radius: 0.10}
food:
  - {x: 1.30, y: 0.66, intensity: 1.0}
  - {x: 1.45, y: 0.16, intensity: 1.0}
  - {x: 0.16, y: 0.66, intensity: 1.0}
noise: {seed: 1}
