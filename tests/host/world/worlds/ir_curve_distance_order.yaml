map: ../../../../tools/sim/worlds/maps/box.yaml
start: {x: 0.5, y: 0.4, theta: 0}
nest: {x: 0.5, y: 0.4}
ir: {curve: [[10, 1000], [10, 900], [100, 80]]}
