"""Metrics of one mission run: pure functions over poses, times and grids.

Nothing here starts processes or reads run folders (runs.py does that), so
the unit tests feed hand-made trajectories and maps straight in.

Poses are (t_s, x_m, y_m, theta_rad) tuples in the map frame; errors are
estimate minus truth, headings wrapped to [-pi, pi).
"""

import bisect
import math

# A step in the ground truth longer than this between two samples is a
# teleport (khep-sim --kidnap), not motion: the robot moves < 1 m/s and the
# truth is sampled every 10 ms, so 5 cm between neighbours cannot be driven.
TELEPORT_STEP_M = 0.05

NEST_SUCCESS_M = 0.10
CONVERGED_POS_M = 0.05
CONVERGED_HEADING_RAD = math.radians(10.0)
CONVERGED_HOLD_S = 10.0
CONVERGED_WITHIN_S = 60.0


class MetricsError(ValueError):
    """Malformed input: the message names the file and line or the field."""


def wrap_angle(a_rad):
    """Angle in [-pi, pi)."""
    return (a_rad + math.pi) % (2.0 * math.pi) - math.pi


def parse_tum(text, name="<tum>"):
    """TUM lines 't x y z qx qy qz qw' -> [(t, x, y, theta)], sorted by t.

    The heading is the yaw of the quaternion; khep writes planar poses
    (qx = qy = 0), so yaw = 2 atan2(qz, qw)."""
    poses = []
    for n, line in enumerate(text.splitlines(), 1):
        s = line.strip()
        if not s or s.startswith("#"):
            continue
        f = s.split()
        if len(f) != 8:
            raise MetricsError("%s:%d: expected 8 fields 't x y z qx qy qz qw', got %d"
                               % (name, n, len(f)))
        try:
            t, x, y, _z, qx, qy, qz, qw = (float(v) for v in f)
        except ValueError:
            raise MetricsError("%s:%d: not a number in '%s'" % (name, n, s)) from None
        if not all(math.isfinite(v) for v in (t, x, y, qx, qy, qz, qw)):
            raise MetricsError("%s:%d: non-finite value" % (name, n))
        # Full yaw formula, so a slightly non-planar quaternion still works.
        theta = math.atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))
        poses.append((t, x, y, theta))
    poses.sort(key=lambda p: p[0])
    return poses


def load_tum(path):
    with open(path, encoding="utf-8") as f:
        return parse_tum(f.read(), path)


def compose(base, pose):
    """base (x, y, theta) applied to a pose in base's frame -> (t, x, y, theta)."""
    bx, by, bth = base
    t, x, y, th = pose
    c, s = math.cos(bth), math.sin(bth)
    return (t, bx + c * x - s * y, by + s * x + c * y, wrap_angle(bth + th))


class Truth:
    """Ground-truth track with interpolation at arbitrary times.

    Linear in position, shortest arc in heading, and never across a
    teleport: inside such a step the nearer sample is taken."""

    def __init__(self, poses, slack_s=0.05):
        if not poses:
            raise MetricsError("ground truth is empty")
        self.poses = poses
        self.times = [p[0] for p in poses]
        self.slack_s = slack_s

    def at(self, t_s):
        """Pose at t_s, or None outside the track (plus slack_s either side)."""
        ts = self.times
        if t_s < ts[0] - self.slack_s or t_s > ts[-1] + self.slack_s:
            return None
        i = bisect.bisect_left(ts, t_s)
        if i == 0:
            return self.poses[0]
        if i >= len(ts):
            return self.poses[-1]
        p0, p1 = self.poses[i - 1], self.poses[i]
        dt = p1[0] - p0[0]
        if dt <= 0:
            return p1
        if math.hypot(p1[1] - p0[1], p1[2] - p0[2]) > TELEPORT_STEP_M:
            return p0 if t_s - p0[0] < p1[0] - t_s else p1
        a = (t_s - p0[0]) / dt
        return (t_s, p0[1] + a * (p1[1] - p0[1]), p0[2] + a * (p1[2] - p0[2]),
                wrap_angle(p0[3] + a * wrap_angle(p1[3] - p0[3])))


def align(estimate, truth, offset_s=0.0):
    """Errors of estimate against truth on robot time.

    estimate: [(t, x, y, theta)]; an estimate at t is compared with the
    truth at t + offset_s (offset_s converts the estimate's clock to the
    simulator's). Returns [(t, ex_m, ey_m, eth_rad)] for estimate samples
    inside the truth's time span, t on the estimate's clock."""
    tr = truth if isinstance(truth, Truth) else Truth(truth)
    out = []
    for t, x, y, th in estimate:
        g = tr.at(t + offset_s)
        if g is None:
            continue
        out.append((t, x - g[1], y - g[2], wrap_angle(th - g[3])))
    return out


def ate(errors):
    """Absolute trajectory error of aligned samples (no fit: both tracks are
    in the map frame, so a rigid alignment would hide a wrong start).
    Returns dict with position and heading RMSE and maxima, or None."""
    if not errors:
        return None
    n = len(errors)
    se_pos = sum(ex * ex + ey * ey for _t, ex, ey, _e in errors)
    se_th = sum(e * e for _t, _x, _y, e in errors)
    return {
        "samples": n,
        "position_rmse_m": math.sqrt(se_pos / n),
        "heading_rmse_rad": math.sqrt(se_th / n),
        "position_max_m": max(math.hypot(ex, ey) for _t, ex, ey, _e in errors),
        "heading_max_rad": max(abs(e) for _t, _x, _y, e in errors),
        "sum_sq_position_m2": se_pos,
        "sum_sq_heading_rad2": se_th,
    }


def pooled_ate(parts):
    """ATE over several runs' samples together, from ate() results."""
    parts = [p for p in parts if p]
    n = sum(p["samples"] for p in parts)
    if n == 0:
        return None
    return {
        "samples": n,
        "position_rmse_m": math.sqrt(sum(p["sum_sq_position_m2"] for p in parts) / n),
        "heading_rmse_rad": math.sqrt(sum(p["sum_sq_heading_rad2"] for p in parts) / n),
        "position_max_m": max(p["position_max_m"] for p in parts),
        "heading_max_rad": max(p["heading_max_rad"] for p in parts),
    }


def convergence_time(errors, t_ref_s, pos_tol_m=CONVERGED_POS_M,
                     heading_tol_rad=CONVERGED_HEADING_RAD, hold_s=CONVERGED_HOLD_S):
    """Seconds from t_ref_s until the error stays inside both tolerances for
    hold_s: the first sample time t_c >= t_ref_s such that every sample in
    [t_c, t_c + hold_s] is inside and the track reaches t_c + hold_s.
    None when that never happens. errors: align() output (sorted by t)."""
    start = None  # first sample of the current run of good samples
    for t, ex, ey, eth in errors:
        if t < t_ref_s:
            continue
        good = math.hypot(ex, ey) < pos_tol_m and abs(eth) < heading_tol_rad
        if not good:
            start = None
            continue
        if start is None:
            start = t
        if t - start >= hold_s - 1e-9:
            return start - t_ref_s
    return None


def nest_errors(times_s, truth, nest_xy):
    """True distance from the nest centre at each time (None where the truth
    does not cover it)."""
    tr = truth if isinstance(truth, Truth) else Truth(truth)
    out = []
    for t in times_s:
        g = tr.at(t)
        out.append(None if g is None else math.hypot(g[1] - nest_xy[0], g[2] - nest_xy[1]))
    return out


def rmse(values):
    return math.sqrt(sum(v * v for v in values) / len(values)) if values else None


# ---------------------------------------------------------------- maps

FREE, OCCUPIED, UNKNOWN = 0, 1, 2


class Grid:
    """A trinary occupancy grid in the map frame (map_server conventions):
    cell (ix, iy) covers [ox + ix res, ox + (ix+1) res) in the grid's own
    axes, rotated by yaw about the origin; row iy = 0 is the bottom."""

    def __init__(self, width, height, resolution_m, origin=(0.0, 0.0, 0.0), cells=None):
        if width <= 0 or height <= 0 or not resolution_m > 0:
            raise MetricsError("grid needs width, height and resolution > 0")
        self.width, self.height = width, height
        self.resolution_m = resolution_m
        self.origin = tuple(float(v) for v in origin)
        self._c, self._s = math.cos(self.origin[2]), math.sin(self.origin[2])
        self.cells = cells if cells is not None else bytearray([UNKNOWN]) * (width * height)
        if len(self.cells) != width * height:
            raise MetricsError("grid cells: %d, expected %d" % (len(self.cells), width * height))

    @classmethod
    def from_rows(cls, rows, resolution_m, origin=(0.0, 0.0, 0.0)):
        """rows: strings, top row first as in an image; '#' occupied, '.' free,
        '?' unknown. For tests and small fixtures."""
        h, w = len(rows), len(rows[0])
        g = cls(w, h, resolution_m, origin)
        code = {"#": OCCUPIED, ".": FREE, "?": UNKNOWN}
        for r, row in enumerate(rows):
            if len(row) != w:
                raise MetricsError("row %d has %d cells, expected %d" % (r, len(row), w))
            for ix, ch in enumerate(row):
                g.set(ix, h - 1 - r, code[ch])
        return g

    def get(self, ix, iy):
        if 0 <= ix < self.width and 0 <= iy < self.height:
            return self.cells[iy * self.width + ix]
        return None

    def set(self, ix, iy, v):
        self.cells[iy * self.width + ix] = v

    def centre(self, ix, iy):
        gx, gy = (ix + 0.5) * self.resolution_m, (iy + 0.5) * self.resolution_m
        return (self.origin[0] + self._c * gx - self._s * gy,
                self.origin[1] + self._s * gx + self._c * gy)

    def index_at(self, x_m, y_m):
        dx, dy = x_m - self.origin[0], y_m - self.origin[1]
        gx = (self._c * dx + self._s * dy) / self.resolution_m
        gy = (-self._s * dx + self._c * dy) / self.resolution_m
        return int(math.floor(gx)), int(math.floor(gy))

    def value_at(self, x_m, y_m):
        """Cell value at a point, None outside the grid."""
        return self.get(*self.index_at(x_m, y_m))


def reachable_free(truth, start_xy):
    """Free cells of truth 4-connected to the cell holding start_xy: the
    arena the robot can be in (or see from inside)."""
    w, h = truth.width, truth.height
    sx, sy = truth.index_at(*start_xy)
    seen = bytearray(w * h)
    if truth.get(sx, sy) != FREE:
        raise MetricsError("start (%.3f, %.3f) is not in a free cell of the true map"
                           % start_xy)
    stack = [(sx, sy)]
    seen[sy * w + sx] = 1
    while stack:
        x, y = stack.pop()
        for nx, ny in ((x + 1, y), (x - 1, y), (x, y + 1), (x, y - 1)):
            if 0 <= nx < w and 0 <= ny < h and not seen[ny * w + nx] \
                    and truth.cells[ny * w + nx] == FREE:
                seen[ny * w + nx] = 1
                stack.append((nx, ny))
    return seen


def resample(grid, resolution_m, origin_xy, width, height):
    """grid sampled at the cell centres of another (unrotated) lattice;
    outside grid: UNKNOWN."""
    out = Grid(width, height, resolution_m, (origin_xy[0], origin_xy[1], 0.0))
    for iy in range(height):
        for ix in range(width):
            v = grid.value_at(*out.centre(ix, iy))
            out.cells[iy * width + ix] = UNKNOWN if v is None else v
    return out


def comparison_truth(estimate, truth):
    """The true map on the lattice the scores are counted on: the finer of
    the two maps', so the coarser one is sampled at the finer one's cell
    centres (lossless when the lattices nest, as a 5 mm map on a 10 mm
    world does). A finer estimate gets the true map resampled onto its own
    lattice, over the true map's extent."""
    if estimate.resolution_m >= truth.resolution_m * (1 - 1e-9) or \
            estimate.origin[2] != 0.0 or truth.origin[2] != 0.0:
        return truth
    r = estimate.resolution_m
    ex, ey = estimate.origin[0], estimate.origin[1]
    tx0, ty0 = truth.origin[0], truth.origin[1]
    tx1 = tx0 + truth.width * truth.resolution_m
    ty1 = ty0 + truth.height * truth.resolution_m
    ox = ex + math.floor((tx0 - ex) / r + 1e-9) * r
    oy = ey + math.floor((ty0 - ey) / r + 1e-9) * r
    w = int(math.ceil((tx1 - ox) / r - 1e-9))
    h = int(math.ceil((ty1 - oy) / r - 1e-9))
    return resample(truth, r, (ox, oy), w, h)


def map_scores(estimate, truth, start_xy, tolerance_cells=0):
    """Occupied-cell accuracy of an estimated map against the true map,
    counted on the finer of the two lattices (comparison_truth): each cell
    there takes the estimate's value at its centre, so origins and
    resolutions may differ.

    - predicted occupied: comparison cells whose estimate is occupied, plus
      estimated occupied cells outside the true map's extent (in comparison
      cell units), which are always wrong: IR cannot see through the outer
      wall;
    - precision: predicted occupied cells with a blocked true cell (occupied
      or unknown, as khep-sim treats them) within tolerance_cells
      (Chebyshev distance);
    - recall: of the wall surface the robot can observe (true blocked cells
      4-adjacent to the reachable free space), the part with a predicted
      occupied cell within tolerance_cells; deep wall interiors cannot be
      sensed and are not asked for;
    - explored: fraction of the reachable free cells the estimate knows
      (free or occupied).
    Returns a dict with counts so runs can be pooled."""
    true_map = truth
    truth = comparison_truth(estimate, truth)
    w, h = truth.width, truth.height
    reach = reachable_free(truth, start_xy)
    pred = bytearray(w * h)
    known = bytearray(w * h)
    for iy in range(h):
        for ix in range(w):
            v = estimate.value_at(*truth.centre(ix, iy))
            if v is None or v == UNKNOWN:
                continue
            known[iy * w + ix] = 1
            if v == OCCUPIED:
                pred[iy * w + ix] = 1
    # Estimated occupied cells outside the true map, in true-cell units.
    outside = 0
    for iy in range(estimate.height):
        for ix in range(estimate.width):
            if estimate.cells[iy * estimate.width + ix] == OCCUPIED and \
                    true_map.value_at(*estimate.centre(ix, iy)) is None:
                outside += 1
    outside_cells = int(round(outside * (estimate.resolution_m / truth.resolution_m) ** 2))

    def blocked(ix, iy):
        v = truth.get(ix, iy)
        return v is None or v != FREE

    k = int(tolerance_cells)

    def near(ix, iy, test):
        for dy in range(-k, k + 1):
            for dx in range(-k, k + 1):
                if test(ix + dx, iy + dy):
                    return True
        return False

    def is_pred(ix, iy):
        return 0 <= ix < w and 0 <= iy < h and pred[iy * w + ix] == 1

    surface = 0
    surface_hit = 0
    pred_n = 0
    pred_ok = 0
    reach_n = 0
    reach_known = 0
    for iy in range(h):
        for ix in range(w):
            i = iy * w + ix
            if reach[i]:
                reach_n += 1
                reach_known += known[i]
            if pred[i]:
                pred_n += 1
                if near(ix, iy, blocked):
                    pred_ok += 1
            if blocked(ix, iy) and any(
                    0 <= nx < w and 0 <= ny < h and reach[ny * w + nx]
                    for nx, ny in ((ix + 1, iy), (ix - 1, iy), (ix, iy + 1), (ix, iy - 1))):
                surface += 1
                if near(ix, iy, is_pred):
                    surface_hit += 1
    pred_n += outside_cells
    return finish_map_scores({
        "tolerance_cells": k,
        "resolution_m": truth.resolution_m,
        "predicted_occupied": pred_n,
        "predicted_correct": pred_ok,
        "predicted_outside_true_map": outside_cells,
        "surface_cells": surface,
        "surface_found": surface_hit,
        "reachable_free_cells": reach_n,
        "reachable_known": reach_known,
    })


def finish_map_scores(c):
    """Ratios from the counts of map_scores (also for pooled counts)."""
    p = c["predicted_correct"] / c["predicted_occupied"] if c["predicted_occupied"] else None
    r = c["surface_found"] / c["surface_cells"] if c["surface_cells"] else None
    if p is None or r is None:
        f1 = None
    elif p + r == 0:
        f1 = 0.0
    else:
        f1 = 2.0 * p * r / (p + r)
    out = dict(c)
    out.update({
        "precision": p,
        "recall": r,
        "f1": f1,
        "explored_fraction": (c["reachable_known"] / c["reachable_free_cells"]
                              if c["reachable_free_cells"] else None),
    })
    return out


def pool_map_scores(parts):
    parts = [p for p in parts if p]
    if not parts:
        return None
    keys = ("predicted_occupied", "predicted_correct", "predicted_outside_true_map",
            "surface_cells", "surface_found", "reachable_free_cells", "reachable_known")
    c = {k: sum(p[k] for p in parts) for k in keys}
    c["tolerance_cells"] = parts[0]["tolerance_cells"]
    c["resolution_m"] = parts[0].get("resolution_m")
    return finish_map_scores(c)
