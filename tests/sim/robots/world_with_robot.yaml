# A box world with a simulated robot of its own (3 rays over 40 degrees):
# a robot file given beside it replaces that robot whole.
name: box-own-robot
map: ../../../tools/sim/worlds/maps/box.yaml
start: {x: 0.50, y: 0.40, theta: 0.0}
nest: {x: 0.50, y: 0.40, radius: 0.10}
food:
  - {x: 0.20, y: 0.65}
noise: {seed: 42, slip: 0.005}
ir: {rays: 3, cone_deg: 40}
