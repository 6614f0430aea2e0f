# empty 1.2 x 0.9 m arena (tools/sim/worlds/make_open_arenas.py)
image: widebox.pgm
resolution: 0.010
origin: [-0.020, -0.020, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
mode: trinary
