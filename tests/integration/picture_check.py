"""Checks of a run folder's mission.png and mission.svg for
mission_picture.sh, from the files alone: the SVG parsed with xml.etree, the
PNG decoded here (zlib and the PNG filters, no imaging package).

  picture_check.py run RUN_DIR WORLD_YAML   a simulated run: coordinates of
      the nest, the start, the drop-offs and both tracks against the world,
      summary.json, trajectory_estimate.tum and sim/trajectory.tum; pixel
      colours at the nest ring and the start
  picture_check.py nosim RUN_DIR [WORLD_YAML]   a run without the simulator
      (and, without WORLD_YAML, without a map): a picture, no true track
Prints one line per check; exit 1 at the first failure."""

import json
import math
import os
import struct
import sys
import xml.etree.ElementTree as ET
import zlib

SVG = "{http://www.w3.org/2000/svg}"
PALETTE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "host", "app",
                       "mission_palette.txt")


def fail(msg):
    print("FAIL: " + msg)
    sys.exit(1)


def check(cond, msg):
    if not cond:
        fail(msg)
    print("ok: " + msg)


def palette():
    out = {}
    with open(PALETTE) as f:
        for line in f:
            if line.strip() and not line.startswith("#"):
                k, colour, fill = line.split()[:3]
                out[k] = (colour, fill)
    return out


def rgb(hexcolour):
    return tuple(int(hexcolour[i:i + 2], 16) for i in (1, 3, 5))


def read_png(path):
    data = open(path, "rb").read()
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        fail(path + ": not a PNG")
    pos, idat, w, h = 8, b"", 0, 0
    while pos < len(data):
        n, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + n]
        if kind == b"IHDR":
            w, h, depth, ctype = struct.unpack(">IIBB", body[:10])
            if (depth, ctype) != (8, 2):
                fail(path + ": not 8-bit RGB")
        elif kind == b"IDAT":
            idat += body
        pos += 12 + n
    raw = zlib.decompress(idat)
    stride = w * 3
    rows, prev = [], bytearray(stride)
    for y in range(h):
        f = raw[y * (stride + 1)]
        line = bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for i in range(stride):
            a = line[i - 3] if i >= 3 else 0
            b = prev[i]
            c = prev[i - 3] if i >= 3 else 0
            if f == 1:
                line[i] = (line[i] + a) & 255
            elif f == 2:
                line[i] = (line[i] + b) & 255
            elif f == 3:
                line[i] = (line[i] + (a + b) // 2) & 255
            elif f == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                pred = a if pa <= pb and pa <= pc else b if pb <= pc else c
                line[i] = (line[i] + pred) & 255
        rows.append(bytes(line))
        prev = line
    return w, h, rows


def pixel(rows, x, y):
    x, y = int(math.floor(x)), int(math.floor(y))
    return tuple(rows[y][x * 3:x * 3 + 3])


def load_svg(path):
    root = ET.parse(path).getroot()  # raises on a malformed file
    groups = {g.get("id"): g for g in root.iter(SVG + "g") if g.get("id")}
    return root, groups


def world_of(path):
    """nest, start and map origin of a world file (simple YAML, no package)."""
    out = {}
    for line in open(path):
        for key in ("nest", "start"):
            if line.startswith(key + ":"):
                body = line.split("{", 1)[1].split("}", 1)[0]
                out[key] = {k.strip(): float(v) for k, v in
                            (kv.split(":") for kv in body.split(","))}
    return out


def tum_first(path):
    for line in open(path):
        if not line.startswith("#"):
            return [float(v) for v in line.split()[:3]]
    return None


def tum_nearest(path, t):
    best = None
    for line in open(path):
        if line.startswith("#"):
            continue
        p = [float(v) for v in line.split()[:3]]
        if best is None or abs(p[0] - t) < abs(best[0] - t):
            best = p
    return best


def first_point(poly):
    x, y = poly.get("points").split()[0].split(",")
    return float(x), float(y)


def main(argv):
    kind, run = argv[1], argv[2]
    world_yaml = argv[3] if len(argv) > 3 else None
    pal = palette()
    root, groups = load_svg(os.path.join(run, "mission.svg"))
    w, h, rows = read_png(os.path.join(run, "mission.png"))
    check((w, h) == (int(root.get("width")), int(root.get("height"))),
          "PNG %d x %d px, the SVG's size" % (w, h))
    m = groups["map"]
    left, top = float(m.get("data-left-px")), float(m.get("data-top-px"))
    ppm = float(m.get("data-px-per-m"))
    x_min, y_max = float(m.get("data-x-min-m")), float(m.get("data-y-max-m"))

    def px(x, y):
        return left + (x - x_min) * ppm, top + (y_max - y) * ppm

    polylines = {p.get("id"): p for p in m.iter(SVG + "polyline") if p.get("id")}
    est = polylines.get("estimate_track")
    check(est is not None and len(est.get("points").split()) > 10, "an estimated track")
    t0 = tum_first(os.path.join(run, "trajectory_estimate.tum"))
    ex, ey = first_point(est)
    want = px(t0[1], t0[2])
    check(abs(ex - want[0]) < 0.01 and abs(ey - want[1]) < 0.01,
          "the estimated track starts at trajectory_estimate.tum's first pose")
    if kind == "nosim":
        check("true_track" not in polylines, "no true track without the simulator")
        check("khep-sim" not in open(os.path.join(run, "mission.svg")).read(),
              "the simulator named nowhere")
        if world_yaml is None:
            check("wall" not in [e.get("id") for e in m.iter()], "no walls without a map")
            check("nest" not in groups, "no nest without a world")
        else:
            check("wall" in [e.get("id") for e in m.iter()], "the known map's walls")
            check("nest" in groups, "the nest")
        return 0

    world = world_of(world_yaml)
    nest = groups["nest"]
    nx, ny, nr = (float(nest.get(k)) for k in ("data-x-m", "data-y-m", "data-radius-m"))
    check((nx, ny, nr) == (world["nest"]["x"], world["nest"]["y"], world["nest"]["radius"]),
          "the nest of the world file (%.2f, %.2f, r %.2f m)" % (nx, ny, nr))
    circle = nest.find(SVG + "circle")
    cx, cy = px(nx, ny)
    check(abs(float(circle.get("cx")) - cx) < 0.01 and abs(float(circle.get("cy")) - cy) < 0.01
          and abs(float(circle.get("r")) - nr * ppm) < 0.01,
          "the nest circle where the map puts it")
    nest_rgb = rgb(pal["nest"][0])
    on_ring = sum(pixel(rows, cx + nr * ppm * math.cos(a) - 0.5, cy + nr * ppm * math.sin(a) - 0.5)
                  == nest_rgb for a in [k * math.pi / 16 for k in range(32)])
    check(on_ring >= 16, "the PNG's nest ring in the nest colour (%d of 32 samples)" % on_ring)

    start = groups["start"]
    sx, sy = float(start.get("data-x-m")), float(start.get("data-y-m"))
    check((sx, sy) == (world["start"]["x"], world["start"]["y"]), "the start of the world file")
    th = float(start.get("data-theta-rad"))
    spx = px(sx, sy)
    start_colours = {rgb(pal["start"][0]), rgb(pal["start"][1])}
    near = [pixel(rows, spx[0] + 3 * math.cos(th) + dx, spx[1] - 3 * math.sin(th) + dy)
            for dx in (-1, 0, 1) for dy in (-1, 0, 1)]
    check(any(p in start_colours for p in near), "the PNG's start triangle in the start colours")

    summary = json.load(open(os.path.join(run, "summary.json")))
    drops = [g for g in m.iter(SVG + "g") if g.get("class") == "dropoff"]
    check(len(drops) == len(summary["dropoffs"]) and drops,
          "%d drop-offs, as in summary.json" % len(drops))
    truth = os.path.join(run, "sim", "trajectory.tum")
    for g, d in zip(drops, summary["dropoffs"]):
        check(abs(float(g.get("data-est-x-m")) - d["est_x_m"]) < 1e-4
              and abs(float(g.get("data-est-y-m")) - d["est_y_m"]) < 1e-4,
              "drop-off %s at summary.json's estimate" % g.get("data-n"))
        t = tum_nearest(truth, d["t_s"])
        tx, ty = float(g.get("data-true-x-m")), float(g.get("data-true-y-m"))
        check(abs(tx - t[1]) < 1e-4 and abs(ty - t[2]) < 1e-4,
              "drop-off %s at the true pose of its time" % g.get("data-n"))
        # The error is written to 0.1 mm (0.05 mm of rounding) and the true
        # pose to 0.1 mm per axis (up to 0.071 mm on the distance).
        err = 1000 * math.hypot(tx - nx, ty - ny)
        check(abs(float(g.get("data-error-mm")) - err) < 0.125,
              "drop-off %s error %.1f mm (true distance to the nest centre)"
              % (g.get("data-n"), err))
    tru = polylines.get("true_track")
    t0 = tum_first(truth)
    tx, ty = first_point(tru)
    want = px(t0[1], t0[2])
    check(abs(tx - want[0]) < 0.01 and abs(ty - want[1]) < 0.01,
          "the true track starts at sim/trajectory.tum's first pose")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
