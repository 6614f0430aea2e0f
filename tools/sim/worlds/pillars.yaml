# A 1.4 x 1.0 m room with four free-standing 80 mm square pillars at
# (0.35 | 1.05, 0.30 | 0.70) and a 0.25 m stub wall down from the middle
# of the top wall. The nest is in the open between the pillars, 0.3 m
# from the nearest of them; a lamp in each corner.
# Made by make_open_arenas.py (edit it and run it again, not this file).
name: pillars
map: maps/pillars.yaml
start: {x: 0.70, y: 0.40, theta: 0.0000}
nest: {x: 0.70, y: 0.40, radius: 0.10}
food:
  - {x: 0.16, y: 0.84, intensity: 1.0}
  - {x: 1.24, y: 0.84, intensity: 1.0}
  - {x: 1.24, y: 0.16, intensity: 1.0}
  - {x: 0.16, y: 0.16, intensity: 1.0}
noise: {seed: 1}
