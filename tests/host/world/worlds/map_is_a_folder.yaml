# The map is a folder (fuzz_world, tests/regression/issue_18_yaml_file_is_a_folder).
map: maps
start: {x: 0.5, y: 0.4, theta: 0}
nest: {x: 0.5, y: 0.4}
