# 1.2 x 1.2 m L-shaped room (tools/sim/worlds/make_open_arenas.py)
image: lroom.pgm
resolution: 0.010
origin: [-0.020, -0.020, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
mode: trinary
