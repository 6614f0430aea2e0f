# two 0.8 x 0.8 m rooms joined by a 0.22 m door (tools/sim/worlds/make_open_arenas.py)
image: tworooms.pgm
resolution: 0.010
origin: [-0.020, -0.020, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
mode: trinary
