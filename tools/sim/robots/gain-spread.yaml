# Sensors that differ more from one another: gain N(1, 0.35) (clamped to
# 0.5..1.5) against the default 0.15, floors N(80, 60) (clamped to 0..200)
# against 40; the hardware sheet's nihakue data show floors from 0..68 to
# 136..164 on one robot.
name: gain-spread
noise: {ir_gain_sigma: 0.35, ir_floor_sigma: 60}
