# A valid world whose simulated robot has its own IR curve and floor.
map: ../../../../tools/sim/worlds/maps/box.yaml
start: {x: 0.5, y: 0.4, theta: 0}
nest: {x: 0.5, y: 0.4}
ir:
  curve: [[0, 1400], [5, 1023], [12.5, 600], [40, 200], [90, 60]]
  curve_floor: 60
