# 1.5 x 1.0 m maze, 0.25 m grid (tools/sim/worlds/make_box_maze.py)
image: maze.pgm
resolution: 0.010
origin: [-0.020, -0.020, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
mode: trinary
