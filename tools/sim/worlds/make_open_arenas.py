#!/usr/bin/env python3
"""Make the open arenas: maps/W.{pgm,yaml} and W.yaml for W in widebox,
tworooms, lroom and pillars (run once; output committed, the same bytes on
every run).

    python3 tools/sim/worlds/make_open_arenas.py [--out DIR]   # default: beside this script

Arenas where walls are often out of the IR sensors' reach (about 0.1 m), so
that the estimate has to cross open floor, as in a real arena, which is a
box more often than a maze (issue 17). The layouts are those of the open
arenas host/localisation/README.md quotes figures on:

widebox:  an empty 1.2 x 0.9 m rectangle, nest 0.3 m off the left wall.
tworooms: 1.6 x 0.8 m, two 0.8 m rooms joined by a 0.22 m door (free width)
          in the middle of the wall between them; nest in the middle of the
          left room, the start in the right room, away from the nest.
lroom:    1.2 x 1.2 m with the top-right 0.6 x 0.6 m quarter solid (an L),
          nest in the corner square, lamps at the ends of both arms.
pillars:  1.4 x 1.0 m, four free-standing 80 mm square pillars and a
          0.25 m stub wall from the top wall; nest in the open between the
          pillars.

Same format as make_box_maze.py (10 mm cells inside 20 mm walls, interior
lower-left corner at (0, 0), map_server trinary PGM). Lamps stand at least
0.115 m from any wall, as in iar2016, so a robot (radius 35 mm) can stop
within a lamp's 0.10 m reach without touching a wall; the script checks
that, and that every start, nest and lamp is in free space.
"""
import argparse
import math
import os

from make_box_maze import HERE, RES, WALL, write

PI = 3.1416

# name: (inner_w, inner_h, walls, pillars, comment, start, nest, lamps, about)
#   walls: (x0, y0, x1, y1) centre lines of 20 mm walls, metres
#   pillars: (x, y, half side) squares, metres
#   start: (x, y, theta); nest: (x, y, radius); lamps: [(x, y)]
ARENAS = {
    "widebox": (
        1.2, 0.9, [], [], "empty 1.2 x 0.9 m arena",
        (0.30, 0.45, 0.0), (0.30, 0.45, 0.10),
        [(0.95, 0.72), (0.95, 0.18), (0.62, 0.75)],
        ["An empty 1.2 x 0.9 m arena (interior from (0, 0) to (1.2, 0.9)):",
         "the nest 0.3 m off the left wall, in the open; lamps on the far side."]),
    "tworooms": (
        1.6, 0.8,
        # The door: free from y = 0.29 to 0.51 (each segment's 20 mm wall
        # reaches 10 mm past its centre line).
        [(0.80, 0.00, 0.80, 0.28), (0.80, 0.52, 0.80, 0.80)], [],
        "two 0.8 x 0.8 m rooms joined by a 0.22 m door",
        (1.30, 0.40, PI), (0.40, 0.40, 0.10),
        [(1.30, 0.66), (1.45, 0.16), (0.16, 0.66)],
        ["Two 0.8 x 0.8 m rooms side by side (1.6 x 0.8 m inside) joined by a",
         "0.22 m door in the middle of the wall between them. The nest is in the",
         "middle of the left room, in the open; the robot starts in the right",
         "room, 0.9 m from the nest, facing the door."]),
    "lroom": (
        1.2, 1.2, [], [(0.90, 0.90, 0.30)], "1.2 x 1.2 m L-shaped room",
        (0.30, 0.30, 0.7854), (0.30, 0.30, 0.10),
        [(0.30, 1.05), (1.05, 0.30), (0.45, 0.80)],
        ["An L-shaped room: 1.2 x 1.2 m with the top-right 0.6 x 0.6 m quarter",
         "solid, so two 0.6 m wide arms meet in the bottom-left square. Nest",
         "in that square; lamps at the ends of both arms and along the upper one."]),
    "pillars": (
        1.4, 1.0, [(0.70, 0.75, 0.70, 1.00)],
        [(0.35, 0.30, 0.04), (0.35, 0.70, 0.04), (1.05, 0.30, 0.04), (1.05, 0.70, 0.04)],
        "1.4 x 1.0 m room, four 80 mm pillars and a stub wall",
        (0.70, 0.40, 0.0), (0.70, 0.40, 0.10),
        [(0.16, 0.84), (1.24, 0.84), (1.24, 0.16), (0.16, 0.16)],
        ["A 1.4 x 1.0 m room with four free-standing 80 mm square pillars at",
         "(0.35 | 1.05, 0.30 | 0.70) and a 0.25 m stub wall down from the middle",
         "of the top wall. The nest is in the open between the pillars, 0.3 m",
         "from the nearest of them; a lamp in each corner."]),
}

LAMP_WALL_CLEARANCE_M = 0.115


def blocked_cells(inner_w, inner_h, walls, pillars):
    """Interior-frame rectangles (x0, y0, x1, y1) that are solid, outer
    walls included, as write() fills them."""
    h = WALL / 2
    rects = [(-WALL, -WALL, inner_w + WALL, 0), (-WALL, inner_h, inner_w + WALL, inner_h + WALL),
             (-WALL, -WALL, 0, inner_h + WALL), (inner_w, -WALL, inner_w + WALL, inner_h + WALL)]
    for x0, y0, x1, y1 in walls:
        rects.append((min(x0, x1) - h, min(y0, y1) - h, max(x0, x1) + h, max(y0, y1) + h))
    for x, y, s in pillars:
        rects.append((x - s, y - s, x + s, y + s))
    return rects


def clearance(x, y, rects):
    """Distance from (x, y) to the nearest solid rectangle, metres (0 inside)."""
    best = math.inf
    for x0, y0, x1, y1 in rects:
        dx = max(x0 - x, 0.0, x - x1)
        dy = max(y0 - y, 0.0, y - y1)
        best = min(best, math.hypot(dx, dy))
    return best


def check(name, arena):
    inner_w, inner_h, walls, pillars, _c, start, nest, lamps, _a = arena
    rects = blocked_cells(inner_w, inner_h, walls, pillars)
    # 35 mm robot radius plus a cell of rasterisation.
    for what, (x, y) in (("start", start[:2]), ("nest", nest[:2])):
        if clearance(x, y, rects) < 0.035 + RES:
            raise SystemExit("%s: %s (%.3f, %.3f) too near a wall" % (name, what, x, y))
    for i, (x, y) in enumerate(lamps):
        if clearance(x, y, rects) < LAMP_WALL_CLEARANCE_M:
            raise SystemExit("%s: lamp %d (%.3f, %.3f) nearer than %.3f m to a wall"
                             % (name, i, x, y, LAMP_WALL_CLEARANCE_M))


def world_yaml(name, arena):
    _w, _h, _walls, _p, _c, start, nest, lamps, about = arena
    lines = ["# " + a for a in about]
    lines.append("# Made by make_open_arenas.py (edit it and run it again, not this file).")
    lines += ["name: %s" % name, "map: maps/%s.yaml" % name,
              "start: {x: %.2f, y: %.2f, theta: %.4f}" % start,
              "nest: {x: %.2f, y: %.2f, radius: %.2f}" % nest, "food:"]
    lines += ["  - {x: %.2f, y: %.2f, intensity: 1.0}" % l for l in lamps]
    lines.append("noise: {seed: 1}")
    return "\n".join(lines) + "\n"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default=HERE, help="folder for W.yaml and maps/ (default: %(default)s)")
    args = ap.parse_args()
    for name, arena in ARENAS.items():
        check(name, arena)
        inner_w, inner_h, walls, pillars, comment = arena[:5]
        write(name, inner_w, inner_h, walls, pillars, comment=comment,
              script="make_open_arenas.py", out_dir=args.out)
        with open(os.path.join(args.out, name + ".yaml"), "w") as f:
            f.write(world_yaml(name, arena))
        print("%s.yaml" % name)


if __name__ == "__main__":
    main()
