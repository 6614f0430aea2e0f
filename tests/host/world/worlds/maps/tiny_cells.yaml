# 4 x 4 free cells of 1 nm (tiny_resolution.yaml)
image: tiny_cells.pgm
resolution: 1e-9
origin: [0, 0, 0]
