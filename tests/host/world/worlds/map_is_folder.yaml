# map: names a folder, not a map YAML file.
map: .
start: {x: 0.5, y: 0.4, theta: 0}
nest: {x: 0.5, y: 0.4}
