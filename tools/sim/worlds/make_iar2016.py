#!/usr/bin/env python3
"""Make maps/iar2016.{pgm,yaml} from the 2016 team's arena drawing.

Run once (the output is committed):
    python3 tools/sim/worlds/make_iar2016.py [../shared/worlds/iar2016-preset.png]

Input: the 175 x 102 RGBA PNG drawn by the 2016 team (AngusP/Khepera-II-IAR,
preset.png; see shared/worlds/README.md), black = obstacle, drawn with
anti-aliased edges. Scale: 10 mm per pixel (their grid's cell size; an
inference, kept as the map's resolution so it can be changed in one place).

Output: a map_server trinary map. A pixel is an obstacle when its grey level
(alpha-composited on white) is below 128; light pixels that a flood fill
from the image border reaches without crossing the outer wall are outside
the arena and become unknown (205); the remaining light pixels are free
(254), obstacles 0. Origin [0, 0, 0]: map x right, y up, the image's bottom
row is y = 0.

Plain Python 3 (zlib only): a minimal PNG decoder for 8-bit,
non-interlaced greyscale/RGB/RGBA images, which is what the input is.
"""
import os
import struct
import sys
import zlib

RESOLUTION_M = 0.01
HERE = os.path.dirname(os.path.abspath(__file__))
DEFAULT_IN = os.path.join(HERE, "..", "..", "..", "..", "shared", "worlds", "iar2016-preset.png")


def read_png(path):
    """Return (width, height, rows) with rows[y][x] = grey 0..255 (top row first)."""
    with open(path, "rb") as f:
        data = f.read()
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        sys.exit(f"{path}: not a PNG file")
    pos, idat, hdr = 8, b"", None
    while pos < len(data):
        (length,) = struct.unpack(">I", data[pos:pos + 4])
        kind = data[pos + 4:pos + 8]
        body = data[pos + 8:pos + 8 + length]
        pos += 12 + length
        if kind == b"IHDR":
            hdr = struct.unpack(">IIBBBBB", body)
        elif kind == b"IDAT":
            idat += body
        elif kind == b"IEND":
            break
    width, height, depth, ctype, _, _, interlace = hdr
    channels = {0: 1, 2: 3, 4: 2, 6: 4}.get(ctype)
    if depth != 8 or channels is None or interlace != 0:
        sys.exit(f"{path}: only 8-bit non-interlaced grey/RGB/RGBA PNGs are supported")
    raw = zlib.decompress(idat)
    stride = width * channels
    prev = bytearray(stride)
    rows, pos = [], 0
    for _ in range(height):
        ftype, line = raw[pos], bytearray(raw[pos + 1:pos + 1 + stride])
        pos += 1 + stride
        for i in range(stride):  # PNG filters (spec section 9)
            a = line[i - channels] if i >= channels else 0
            b = prev[i]
            c = prev[i - channels] if i >= channels else 0
            if ftype == 1:
                line[i] = (line[i] + a) & 255
            elif ftype == 2:
                line[i] = (line[i] + b) & 255
            elif ftype == 3:
                line[i] = (line[i] + (a + b) // 2) & 255
            elif ftype == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                pred = a if pa <= pb and pa <= pc else (b if pb <= pc else c)
                line[i] = (line[i] + pred) & 255
        prev = line
        grey = []
        for x in range(width):
            px = line[x * channels:(x + 1) * channels]
            if channels in (1, 2):
                v, alpha = px[0], (px[1] if channels == 2 else 255)
            else:
                v, alpha = sum(px[:3]) / 3.0, (px[3] if channels == 4 else 255)
            grey.append(v * alpha / 255.0 + 255.0 * (1 - alpha / 255.0))
        rows.append(grey)
    return width, height, rows


def main():
    src = sys.argv[1] if len(sys.argv) > 1 else DEFAULT_IN
    w, h, rows = read_png(src)
    obstacle = [[rows[y][x] < 128 for x in range(w)] for y in range(h)]
    outside = [[False] * w for _ in range(h)]
    stack = [(x, y) for x in range(w) for y in (0, h - 1)] + [(x, y) for y in range(h) for x in (0, w - 1)]
    while stack:
        x, y = stack.pop()
        if 0 <= x < w and 0 <= y < h and not obstacle[y][x] and not outside[y][x]:
            outside[y][x] = True
            stack += [(x + 1, y), (x - 1, y), (x, y + 1), (x, y - 1)]
    pixels = bytearray()
    for y in range(h):
        for x in range(w):
            pixels.append(0 if obstacle[y][x] else (205 if outside[y][x] else 254))
    out_dir = os.path.join(HERE, "maps")
    os.makedirs(out_dir, exist_ok=True)
    with open(os.path.join(out_dir, "iar2016.pgm"), "wb") as f:
        f.write(b"P5\n# khep: IAR 2016 arena, 10 mm per pixel, from preset.png\n%d %d\n255\n" % (w, h))
        f.write(pixels)
    with open(os.path.join(out_dir, "iar2016.yaml"), "w") as f:
        f.write("# IAR 2016 task arena (tools/sim/worlds/make_iar2016.py)\n"
                "image: iar2016.pgm\nresolution: %.3f\norigin: [0.0, 0.0, 0.0]\n"
                "negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\nmode: trinary\n" % RESOLUTION_M)
    free = pixels.count(254)
    print(f"maps/iar2016.pgm: {w} x {h} cells, {free} free, {pixels.count(0)} occupied, "
          f"{pixels.count(205)} unknown ({free * RESOLUTION_M ** 2:.3f} m^2 of floor)")


if __name__ == "__main__":
    main()
