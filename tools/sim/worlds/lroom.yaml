# An L-shaped room: 1.2 x 1.2 m with the top-right 0.6 x 0.6 m quarter
# solid, so two 0.6 m wide arms meet in the bottom-left square. Nest
# in that square; lamps at the ends of both arms and along the upper one.
# Made by make_open_arenas.py (edit it and run it again, not this file).
name: lroom
map: maps/lroom.yaml
start: {x: 0.30, y: 0.30, theta: 0.7854}
nest: {x: 0.30, y: 0.30, radius: 0.10}
food:
  - {x: 0.30, y: 1.05, intensity: 1.0}
  - {x: 1.05, y: 0.30, intensity: 1.0}
  - {x: 0.45, y: 0.80, intensity: 1.0}
noise: {seed: 1}
