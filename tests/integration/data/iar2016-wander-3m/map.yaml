image: map.pgm
resolution: 0.005
origin: [0.115, 0.09, 0]
negate: 0
occupied_thresh: 0.65
free_thresh: 0.196
mode: trinary
