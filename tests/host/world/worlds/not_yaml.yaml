map: ../../../../tools/sim/worlds/maps/box.yaml
start: [0.5, 0.4
