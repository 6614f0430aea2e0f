map: ../../../../tools/sim/worlds/maps/box.yaml
start: {x: 0.5, y: 0.4, theta: north}
nest: {x: 0.5, y: 0.4}
