"""PNG plots with matplotlib (Agg): trajectories over the true map, error
over time, per-seed nest error. Each function returns the file name it
wrote, or None when there was nothing to draw.

Maps, tracks, the nest, lamps, the start and drop-offs have the look of
khepd's mission picture (mission.png): colours, symbols, widths and legend
names come from host/app/mission_palette.txt, the one palette of both."""

import math
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (after the backend is chosen)

from . import metrics  # noqa: E402


PALETTE_PATH = os.path.join(os.path.dirname(os.path.abspath(__file__)), os.pardir, os.pardir,
                            os.pardir, "host", "app", "mission_palette.txt")
# The palette's symbols as matplotlib markers.
_MARKERS = {"star": "*", "diamond": "D", "x": "x", "plus": "+", "triangle": "^", "circle": "o"}
# The palette's sizes are pixels of the mission picture; matplotlib's are points.
_PT_PER_PX = 0.75


def _read_palette(path=PALETTE_PATH):
    """{key: {colour, fill, symbol, width_px, size_px, legend}} from the palette
    file (its format is described at its top)."""
    out = {}
    with open(path) as f:
        for line in f:
            if not line.strip() or line.startswith("#"):
                continue
            key, colour, fill, symbol, width, size, legend = line.split(None, 6)
            out[key] = {"colour": colour, "fill": None if fill == "none" else fill,
                        "symbol": symbol, "width_px": float(width), "size_px": float(size),
                        "legend": legend.strip()}
    return out


PALETTE = _read_palette()


def _rgb(hexcolour):
    return tuple(int(hexcolour[i:i + 2], 16) / 255.0 for i in (1, 3, 5))


def _line(ax, key, xs, ys, label=True):
    p = PALETTE[key]
    ax.plot(xs, ys, "-", color=p["colour"], lw=p["width_px"] * _PT_PER_PX,
            label=p["legend"] if label else None)


def _symbol(ax, key, x, y, label=False, heading_rad=None):
    """One palette symbol at (x, y); a triangle points along heading_rad."""
    p = PALETTE[key]
    marker = _MARKERS[p["symbol"]]
    if p["symbol"] == "triangle" and heading_rad is not None:
        marker = (3, 0, math.degrees(heading_rad) - 90)
    filled = p["symbol"] not in ("x", "plus")
    ax.plot(x, y, linestyle="none", marker=marker, ms=p["size_px"] * _PT_PER_PX,
            mew=p["width_px"] * _PT_PER_PX, mec=p["colour"],
            color=p["colour"], mfc=(p["fill"] or "none") if filled else p["colour"],
            label=p["legend"] if label else None)


def _nest(ax, world, label=False):
    p = PALETTE["nest"]
    ax.add_patch(plt.Circle(world.nest, world.nest_radius_m, fill=False, color=p["colour"],
                            lw=p["width_px"] * _PT_PER_PX, label=p["legend"] if label else None))


def _map_image(grid):
    """RGB image of a Grid for imshow (top row first), in the palette's
    free, wall and unknown colours, and its extent."""
    shade = {metrics.FREE: _rgb(PALETTE["free"]["colour"]),
             metrics.OCCUPIED: _rgb(PALETTE["wall"]["colour"]),
             metrics.UNKNOWN: _rgb(PALETTE["unknown"]["colour"])}
    img = [[shade[grid.cells[iy * grid.width + ix]] for ix in range(grid.width)]
           for iy in range(grid.height - 1, -1, -1)]
    ox, oy, _ = grid.origin
    ext = (ox, ox + grid.width * grid.resolution_m, oy, oy + grid.height * grid.resolution_m)
    return img, ext


def _thin(poses, n=4000):
    step = max(1, len(poses) // n)
    return poses[::step]


def trajectories(out_dir, world, seeds, name="trajectory.png"):
    drawn = [s for s in seeds if s.get("_truth")]
    if not drawn:
        return None
    drawn = drawn[:12]
    cols = min(len(drawn), 3 if len(drawn) > 4 else 2 if len(drawn) > 1 else 1)
    rows = int(math.ceil(len(drawn) / cols))
    grid = world.map
    img, ext = _map_image(grid)
    aspect = (ext[3] - ext[2]) / (ext[1] - ext[0])
    fig, axes = plt.subplots(rows, cols, figsize=(5.0 * cols, 5.0 * cols * aspect * rows / cols
                                                  + 0.6 * rows), squeeze=False)
    first = True
    for ax, s in zip([a for r in axes for a in r], drawn):
        ax.imshow(img, extent=ext, interpolation="nearest")
        _nest(ax, world, label=first)
        for i, (fx, fy) in enumerate(world.food):
            _symbol(ax, "lamp", fx, fy, label=first and i == 0)
        tr = _thin(s["_truth"])
        _line(ax, "true_track", [p[1] for p in tr], [p[2] for p in tr], label=first)
        est = _thin(s.get("_estimate") or [])
        if est:
            _line(ax, "estimate_track", [p[1] for p in est], [p[2] for p in est], label=first)
        _symbol(ax, "start", world.start[0], world.start[1], label=first,
                heading_rad=world.start[2])
        seen = set()
        for d in s.get("dropoff_list") or []:
            for key, x, y in (("dropoff_true", d.get("true_x_m"), d.get("true_y_m")),
                              ("dropoff_est", d.get("est_x_m"), d.get("est_y_m"))):
                if x is not None:
                    _symbol(ax, key, x, y, label=first and key not in seen)
                    seen.add(key)
        for k in s.get("kidnaps") or []:
            ax.plot(k["to"][0], k["to"][1], "v", color="tab:purple", ms=7)
        first = False
        ax.set_title("seed %s" % s["seed"], fontsize=9)
        ax.set_xlim(ext[0], ext[1])
        ax.set_ylim(ext[2], ext[3])
        ax.set_aspect("equal")
        ax.tick_params(labelsize=7)
    for ax in [a for r in axes for a in r][len(drawn):]:
        ax.axis("off")
    axes[0][0].legend(loc="upper right", fontsize=7)
    fig.suptitle("%s: estimated and true tracks, drop-offs (the look of mission.png)"
                 % world.name, fontsize=10)
    fig.tight_layout()
    fig.savefig(os.path.join(out_dir, name), dpi=110)
    plt.close(fig)
    return name


def errors_over_time(out_dir, seeds, name="error.png"):
    drawn = [s for s in seeds if s.get("_errors")]
    if not drawn:
        return None
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    for s in drawn:
        e = _thin(s["_errors"], 6000)
        t = [x[0] for x in e]
        # Log scale: 1 mm and 1 m both readable; a floor keeps exact zeros drawable.
        a1.plot(t, [max(0.1, 1000 * math.hypot(x[1], x[2])) for x in e], lw=0.8,
                label="seed %s" % s["seed"])
        a2.plot(t, [math.degrees(abs(x[3])) for x in e], lw=0.8)
        for c in s.get("convergence") or []:
            if c["from"] == "kidnap":
                a1.axvline(c["t_ref_s"], color="tab:purple", lw=0.6, ls=":")
                a2.axvline(c["t_ref_s"], color="tab:purple", lw=0.6, ls=":")
    a1.axhline(1000 * metrics.CONVERGED_POS_M, color="k", lw=0.6, ls="--")
    a2.axhline(math.degrees(metrics.CONVERGED_HEADING_RAD), color="k", lw=0.6, ls="--")
    a1.set_ylabel("position error (mm)")
    a2.set_ylabel("|heading error| (deg)")
    a2.set_xlabel("mission time (s)")
    a1.set_yscale("log")
    a1.set_ylim(bottom=0.5)
    if len(drawn) <= 12:
        a1.legend(fontsize=7, ncol=4)
    a1.set_title("estimate error against the ground truth (dashed: 50 mm, 10 deg; dotted: kidnap)",
                 fontsize=10)
    fig.tight_layout()
    fig.savefig(os.path.join(out_dir, name), dpi=110)
    plt.close(fig)
    return name


def nest_error(out_dir, seeds, name="nest_error.png"):
    if not any(s.get("dropoff_list") for s in seeds):
        return None
    fig, ax = plt.subplots(figsize=(max(4.0, 0.6 * len(seeds) + 2), 4))
    labels = []
    for i, s in enumerate(seeds):
        labels.append(str(s["seed"]))
        errs = [d["true_nest_error_m"] for d in s.get("dropoff_list") or []
                if d.get("true_nest_error_m") is not None]
        for e in errs:
            ax.plot(i, 1000 * e, "o", ms=4, alpha=0.7,
                    color=PALETTE["dropoff_est"]["colour"] if e > metrics.NEST_SUCCESS_M
                    else PALETTE["nest"]["colour"])
    ax.axhline(1000 * metrics.NEST_SUCCESS_M, color="k", lw=0.8, ls="--")
    ax.set_xticks(range(len(seeds)))
    ax.set_xticklabels(labels)
    ax.set_xlabel("seed")
    ax.set_ylabel("true distance from the nest centre (mm)")
    ax.set_title("nest error at every drop-off (dashed: 10 cm)", fontsize=10)
    ax.set_ylim(bottom=0)
    fig.tight_layout()
    fig.savefig(os.path.join(out_dir, name), dpi=110)
    plt.close(fig)
    return name


def built_map(out_dir, world, seed, est_map, name):
    """The estimated map beside the true one (first seed with a map)."""
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4.2))
    _img, true_ext = _map_image(world.map)
    for ax, g, title in ((a1, world.map, "true map"), (a2, est_map, "map built, seed %s" % seed)):
        img, ext = _map_image(g)
        ax.imshow(img, extent=ext, interpolation="nearest")
        ax.set_title(title, fontsize=9)
        ax.set_facecolor(_rgb(PALETTE["unknown"]["colour"]))  # beyond the grid: unknown
        # Both on the true map's extent, so they compare at a glance.
        ax.set_xlim(true_ext[0], true_ext[1])
        ax.set_ylim(true_ext[2], true_ext[3])
        ax.set_aspect("equal")
        ax.tick_params(labelsize=7)
    fig.tight_layout()
    fig.savefig(os.path.join(out_dir, name), dpi=110)
    plt.close(fig)
    return name
