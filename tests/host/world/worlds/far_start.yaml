# A start pose 10^12 m away: refused, and no out-of-range conversion on the way
# (fuzz_world, tests/regression/issue_18_world_far_start).
map: ../../../../tools/sim/worlds/maps/box.yaml
start: {x: 1e12, y: 0.4, theta: 0}
nest: {x: 0.5, y: 0.4}
