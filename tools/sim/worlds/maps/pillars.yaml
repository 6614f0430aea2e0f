# 1.4 x 1.0 m room, four 80 mm pillars and a stub wall (tools/sim/worlds/make_open_arenas.py)
image: pillars.pgm
resolution: 0.010
origin: [-0.020, -0.020, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
mode: trinary
