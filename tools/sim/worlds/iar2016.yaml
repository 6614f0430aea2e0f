# The 2016 IAR task arena (shared/worlds/README.md): 1.75 x 1.02 m outside,
# 10 mm per pixel (inferred). Map: maps/iar2016.yaml (make_iar2016.py).
# Nest: the pencil circle near the bottom centre of the photo, radius about
# 0.10 m, measured against the wall stub and the diagonal wall beside it.
# Food: five lamps on open floor, each at least 0.115 m from any wall,
# spread over the arena (chosen by farthest-point selection from the nest).
name: iar2016
map: maps/iar2016.yaml
start: {x: 0.85, y: 0.28, theta: 1.5708}
nest: {x: 0.85, y: 0.28, radius: 0.10}
food:
  - {x: 0.27, y: 0.78, intensity: 1.0}
  - {x: 0.45, y: 0.40, intensity: 1.0}
  - {x: 0.59, y: 0.62, intensity: 1.0}
  - {x: 1.13, y: 0.52, intensity: 1.0}
  - {x: 1.21, y: 0.24, intensity: 1.0}
noise: {seed: 1}
