# A map of 1 nm cells: the 35 mm robot spans 7e7 cells, and the overlap check
# must not visit them all (fuzz_world, tests/regression/issue_18_world_tiny_resolution).
map: maps/tiny_cells.yaml
start: {x: 2e-9, y: 2e-9, theta: 0}
nest: {x: 2e-9, y: 2e-9}
