# A key that is a mapping, not a name (fuzz_world,
# tests/regression/issue_18_yaml_key_not_a_name).
map: ../../../../tools/sim/worlds/maps/box.yaml
{x: 1}: 2
