# empty 1.0 x 0.8 m arena (tools/sim/worlds/make_box_maze.py)
image: box.pgm
resolution: 0.010
origin: [-0.020, -0.020, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
mode: trinary
