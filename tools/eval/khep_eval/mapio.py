"""ROS map_server maps (YAML + PGM) and khep world files, read into metrics.Grid.

The same rules as host/mapping/map_io.cpp: occupancy p = (255 - v) / 255
(v negated first when negate is set); p > occupied_thresh is occupied,
p < free_thresh free, anything else unknown (trinary). 'scale' maps are
read as trinary too (the in-between shades are unknown for scoring); 'raw'
maps hold 0..100 occupancy percentages, anything above 100 unknown.
"""

import os

import yaml

from .metrics import FREE, OCCUPIED, UNKNOWN, Grid, MetricsError


def _tokens(data, name):
    """Header tokens of a PNM file and the offset of the raster."""
    toks, i, n = [], 0, len(data)
    while len(toks) < 4:
        while i < n and data[i:i + 1].isspace():
            i += 1
        if i < n and data[i:i + 1] == b"#":
            while i < n and data[i:i + 1] not in (b"\n", b"\r"):
                i += 1
            continue
        j = i
        while j < n and not data[j:j + 1].isspace() and data[j:j + 1] != b"#":
            j += 1
        if j == i:
            raise MetricsError("%s: truncated PGM header" % name)
        toks.append(data[i:j])
        i = j
    return toks, i + 1  # one whitespace byte ends the header


def read_pgm(path):
    """-> (width, height, maxval, values top row first)."""
    with open(path, "rb") as f:
        data = f.read()
    if data[:2] not in (b"P5", b"P2"):
        raise MetricsError("%s: not a PGM image (magic %r)" % (path, data[:2]))
    toks, start = _tokens(data, path)
    try:
        w, h, maxval = int(toks[1]), int(toks[2]), int(toks[3])
    except ValueError:
        raise MetricsError("%s: bad PGM header" % path) from None
    if w <= 0 or h <= 0 or not 0 < maxval < 65536:
        raise MetricsError("%s: bad PGM size %dx%d or maxval %d" % (path, w, h, maxval))
    if data[:2] == b"P2":
        vals = [int(v) for v in data[start:].split()]
    elif maxval < 256:
        vals = list(data[start:start + w * h])
    else:
        raw = data[start:start + 2 * w * h]
        vals = [(raw[2 * k] << 8) | raw[2 * k + 1] for k in range(len(raw) // 2)]
    if len(vals) < w * h:
        raise MetricsError("%s: %d pixels, expected %d" % (path, len(vals), w * h))
    return w, h, maxval, vals[:w * h]


def _field(doc, key, path, default=None):
    if key not in doc:
        if default is None:
            raise MetricsError("%s: missing field '%s'" % (path, key))
        return default
    return doc[key]


def load_map(yaml_path):
    """map_server YAML (+ its image) -> Grid."""
    try:
        with open(yaml_path, encoding="utf-8") as f:
            doc = yaml.safe_load(f)
    except OSError as e:
        raise MetricsError("%s: %s" % (yaml_path, e.strerror)) from None
    except yaml.YAMLError as e:
        raise MetricsError("%s: not YAML (%s)" % (yaml_path, e)) from None
    if not isinstance(doc, dict):
        raise MetricsError("%s: expected a mapping" % yaml_path)
    image = str(_field(doc, "image", yaml_path))
    fields = [_field(doc, "resolution", yaml_path), _field(doc, "origin", yaml_path),
              _field(doc, "occupied_thresh", yaml_path, 0.65),
              _field(doc, "free_thresh", yaml_path, 0.196)]
    try:
        res = float(fields[0])
        origin = [float(v) for v in fields[1]]
        occ_th, free_th = float(fields[2]), float(fields[3])
    except (TypeError, ValueError):
        raise MetricsError("%s: resolution, origin, occupied_thresh and free_thresh "
                           "must be numbers" % yaml_path) from None
    if len(origin) != 3:
        raise MetricsError("%s: field 'origin' must be [x, y, yaw]" % yaml_path)
    negate = doc.get("negate", 0)
    negate = bool(int(negate)) if not isinstance(negate, bool) else negate
    mode = str(doc.get("mode", "trinary"))
    if mode not in ("trinary", "scale", "raw"):
        raise MetricsError("%s: field 'mode' is '%s' (trinary, scale or raw)" % (yaml_path, mode))
    img_path = image if os.path.isabs(image) else os.path.join(os.path.dirname(yaml_path), image)
    if not img_path.endswith(".pgm"):
        raise MetricsError("%s: field 'image': only PGM images are read (%s)" % (yaml_path, image))
    w, h, maxval, vals = read_pgm(img_path)
    grid = Grid(w, h, res, origin)
    for row in range(h):
        iy = h - 1 - row  # image row 0 is the map's top row
        for ix in range(w):
            v = vals[row * w + ix] * 255 // maxval
            if negate:
                v = 255 - v
            if mode == "raw":
                cell = UNKNOWN if v > 100 else (OCCUPIED if v > occ_th * 100 else
                                                FREE if v < free_th * 100 else UNKNOWN)
            else:
                p = (255 - v) / 255.0
                cell = OCCUPIED if p > occ_th else FREE if p < free_th else UNKNOWN
            grid.cells[iy * w + ix] = cell
    return grid


class World:
    """The parts of a khep-sim world file the evaluation needs."""

    def __init__(self, path):
        self.path = os.path.abspath(path)
        try:
            with open(path, encoding="utf-8") as f:
                doc = yaml.safe_load(f)
        except OSError as e:
            raise MetricsError("%s: %s" % (path, e.strerror)) from None
        except yaml.YAMLError as e:
            raise MetricsError("%s: not YAML (%s)" % (path, e)) from None
        if not isinstance(doc, dict):
            raise MetricsError("%s: expected a mapping" % path)
        self.name = str(doc.get("name", os.path.splitext(os.path.basename(path))[0]))
        m = _field(doc, "map", path)
        self.map_path = m if os.path.isabs(m) else os.path.join(os.path.dirname(self.path), m)

        def xy(key, extra):
            node = _field(doc, key, path)
            try:
                return tuple(float(node[k]) for k in ("x", "y") + extra)
            except (KeyError, TypeError, ValueError):
                raise MetricsError("%s: field '%s' needs numbers x, y%s"
                                   % (path, key, "".join(", " + e for e in extra))) from None

        self.start = xy("start", ("theta",))
        nest = _field(doc, "nest", path)
        self.nest = xy("nest", ())
        self.nest_radius_m = float(nest.get("radius", 0.10)) if isinstance(nest, dict) else 0.10
        self.food = [(float(f["x"]), float(f["y"])) for f in (doc.get("food") or [])]
        robot = doc.get("robot") if isinstance(doc.get("robot"), dict) else {}
        self.robot_radius_m = float(robot.get("radius", 0.035))
        self._map = None

    @property
    def map(self):
        if self._map is None:
            self._map = load_map(self.map_path)
        return self._map
