# IAR 2016 task arena (tools/sim/worlds/make_iar2016.py)
image: iar2016.pgm
resolution: 0.010
origin: [0.0, 0.0, 0.0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
mode: trinary
