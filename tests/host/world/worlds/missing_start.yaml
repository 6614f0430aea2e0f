# no start pose
map: ../../../../tools/sim/worlds/maps/box.yaml
nest: {x: 0.5, y: 0.4}
