#!/usr/bin/env python3
"""Make maps/box.{pgm,yaml} and maps/maze.{pgm,yaml} (run once; output committed).

    python3 tools/sim/worlds/make_box_maze.py

box:  an empty 1.0 x 0.8 m arena inside 20 mm walls.
maze: 1.5 x 1.0 m inside 20 mm walls, interior 20 mm walls on a 0.25 m grid
      (corridors 0.23 m wide, about three robot widths), dead ends (the
      bottom-right corridor, the top-right bay) and a loop around a square
      post, so that localisation meets similar places and a planner has to
      choose. Walls are listed in map metres (interior lower-left corner at
      (0, 0)); the map origin is placed so that holds.
Both at 10 mm per cell, map_server trinary PGM (254 free, 0 occupied).
"""
import os

RES = 0.01
WALL = 0.02
HERE = os.path.dirname(os.path.abspath(__file__))

MAZE_WALLS = [  # (x0, y0, x1, y1) centre lines, metres
    (0.25, 0.00, 0.25, 0.75),
    (0.50, 0.25, 0.50, 1.00),
    (0.50, 0.25, 1.00, 0.25),
    (0.75, 0.50, 1.25, 0.50),
    (1.25, 0.00, 1.25, 0.50),
    (0.75, 0.75, 1.25, 0.75),
    (1.00, 0.75, 1.00, 1.00),
]
# (x, y, half side): a 60 mm square post with 85 / 95 mm gaps on either side,
# so the robot (70 mm) can circle it: the loop.
MAZE_PILLARS = [(1.375, 0.625, 0.03)]


def write(name, inner_w, inner_h, walls=(), pillars=(), comment="", script="make_box_maze.py",
          out_dir=HERE):
    b = int(round(WALL / RES))
    w = int(round(inner_w / RES)) + 2 * b
    h = int(round(inner_h / RES)) + 2 * b
    occ = [[False] * w for _ in range(h)]  # occ[iy][ix], iy = 0 bottom

    def fill(x0, y0, x1, y1):  # metres in the interior frame, inclusive box
        for iy in range(h):
            cy = (iy - b + 0.5) * RES
            if not (y0 <= cy <= y1):
                continue
            for ix in range(w):
                cx = (ix - b + 0.5) * RES
                if x0 <= cx <= x1:
                    occ[iy][ix] = True

    for iy in range(h):
        for ix in range(w):
            if ix < b or iy < b or ix >= w - b or iy >= h - b:
                occ[iy][ix] = True
    for x0, y0, x1, y1 in walls:
        fill(min(x0, x1) - WALL / 2, min(y0, y1) - WALL / 2, max(x0, x1) + WALL / 2, max(y0, y1) + WALL / 2)
    for x, y, s in pillars:
        fill(x - s, y - s, x + s, y + s)
    os.makedirs(os.path.join(out_dir, "maps"), exist_ok=True)
    with open(os.path.join(out_dir, "maps", name + ".pgm"), "wb") as f:
        f.write(b"P5\n%d %d\n255\n" % (w, h))
        for iy in reversed(range(h)):  # PGM rows are top first
            f.write(bytes(0 if occ[iy][ix] else 254 for ix in range(w)))
    with open(os.path.join(out_dir, "maps", name + ".yaml"), "w") as f:
        f.write("# %s (tools/sim/worlds/%s)\n" % (comment, script))
        f.write("image: %s.pgm\nresolution: %.3f\norigin: [%.3f, %.3f, 0.0]\n" % (name, RES, -WALL, -WALL))
        f.write("negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\nmode: trinary\n")
    print("maps/%s.pgm: %d x %d cells" % (name, w, h))


if __name__ == "__main__":
    write("box", 1.0, 0.8, comment="empty 1.0 x 0.8 m arena")
    write("maze", 1.5, 1.0, MAZE_WALLS, MAZE_PILLARS, comment="1.5 x 1.0 m maze, 0.25 m grid")
