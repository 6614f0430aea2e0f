"""report.json and report.md from the analysed seeds."""

import json
import math
import os
import tempfile


def _clean(v):
    """JSON-safe: NaN/inf become null, private keys (leading _) dropped."""
    if isinstance(v, float):
        return v if math.isfinite(v) else None
    if isinstance(v, dict):
        return {k: _clean(x) for k, x in v.items() if not str(k).startswith("_")}
    if isinstance(v, (list, tuple)):
        return [_clean(x) for x in v]
    return v


def write_atomic(path, text):
    d = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(prefix=".tmp-", dir=d)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def write_json(path, report):
    write_atomic(path, json.dumps(_clean(report), indent=2, sort_keys=False) + "\n")


def _f(v, scale=1.0, digits=1):
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "yes" if v else "no"
    return "%.*f" % (digits, v * scale)


def _i(v):
    return "-" if v is None else str(v)


def _conv(s):
    c = s.get("convergence_s")
    if not s.get("convergence"):
        return "-"
    return "never" if c is None else "%.1f" % c


def _khepd_food(s):
    """khepd's own food count, flagged '!' when the simulator saw another."""
    v = s.get("food_delivered_khepd")
    if v is None:
        return "-"
    return "%d !" % v if s.get("food_count_differs") else str(v)


def _latency(s):
    """p50 / p99 / max command latency in us (khepd's wall clock)."""
    if s.get("latency_us_max") is None:
        return "-"
    return "%s / %s / %s" % (_i(s.get("latency_us_p50")), _i(s.get("latency_us_p99")),
                             _i(s.get("latency_us_max")))


def _late_missed(s):
    if s.get("ticks") is None:
        return "-"
    return "%s / %s" % (_i(s.get("ticks_late")), _i(s.get("ticks_missed")))


COLUMNS = [
    ("seed", lambda s: _i(s.get("seed"))),
    ("drop-offs", lambda s: _i(s.get("dropoffs"))),
    ("<= 10 cm", lambda s: _i(s.get("dropoffs_within_10cm"))),
    ("nest err max mm", lambda s: _f(s.get("nest_error_max_m"), 1000)),
    ("food", lambda s: _i(s.get("food_delivered"))),
    ("khepd food", _khepd_food),
    ("food/min", lambda s: _f(s.get("food_per_minute"), 1, 2)),
    ("ATE pos mm", lambda s: _f(s.get("ate_position_rmse_m"), 1000)),
    ("ATE head deg", lambda s: _f(s.get("ate_heading_rmse_rad"), 180 / math.pi)),
    ("conv s", _conv),
    ("map F1", lambda s: _f(s.get("map_f1"), 1, 3)),
    ("map F1 +-1", lambda s: _f(s.get("map_f1_within_1_cell"), 1, 3)),
    ("explored", lambda s: _f(s.get("map_explored_fraction"), 100, 0) +
     ("%" if s.get("map_explored_fraction") is not None else "")),
    ("collisions", lambda s: _i(s.get("collisions"))),
    ("CPU s/sim min", lambda s: _f(s.get("cpu_s_per_sim_min"), 1, 2)),
    ("link errors", lambda s: _i((s.get("link") or {}).get("errors"))),
    ("latency p50 / p99 / max us", _latency),
    ("ticks late / missed", _late_missed),
]


def table(seeds, tot):
    head = "| " + " | ".join(c for c, _ in COLUMNS) + " |"
    rule = "|" + "|".join("---:" for _ in COLUMNS) + "|"
    rows = [head, rule]
    for s in seeds:
        rows.append("| " + " | ".join(fn(s) for _, fn in COLUMNS) + " |")
    t = dict(tot)
    t["seed"] = "**all**"
    t["convergence"] = bool(tot.get("convergence_seeds"))
    t["convergence_s"] = tot.get("convergence_s_median")
    t["food_count_differs"] = bool(tot.get("food_count_differs_seeds"))
    rows.append("| " + " | ".join(fn(t) if c != "seed" else "**all**" for c, fn in COLUMNS) + " |")
    return "\n".join(rows)


def markdown(report):
    r = report
    tot = r["total"]
    lines = [
        "# khep-eval: %s, mode %s, %d seeds x %s s" % (r["world"]["name"], r["mode"],
                                                       len(r["seeds"]), _f(r["duration_s"], 1, 0)),
        "",
        "Command: `%s`  " % r["command_line"],
        "Revision: `%s`%s  " % (r["git"]["revision"], " (uncommitted changes)" if r["git"]["dirty"]
                                else ""),
        "Scenario: %s  " % _scenario_text(r),
        "Timing: %s" % timing_text(r),
        "",
        table(r["seeds"], tot),
        "",
    ]
    summ = []
    if tot.get("dropoffs"):
        summ.append("drop-offs within 10 cm of the nest centre: %d of %d (%.1f %%), worst %.1f mm"
                    % (tot["dropoffs_within_10cm"], tot["dropoffs"], 100 * tot["success_rate"],
                       1000 * (tot["nest_error_max_m"] or 0)))
    if tot.get("convergence_seeds"):
        summ.append("converged (< 50 mm and < 10 deg for 10 s) within 60 s: %d of %d seeds"
                    % (tot["converged_within_60s"], tot["convergence_seeds"]))
    if tot.get("ate_position_rmse_m") is not None:
        summ.append("trajectory error over all seeds: position RMSE %.1f mm, heading RMSE %.2f deg"
                    % (1000 * tot["ate_position_rmse_m"],
                       math.degrees(tot["ate_heading_rmse_rad"])))
    if tot.get("mapping_end_s_median") is not None:
        # --mode slam --task mission: mapping first, then the mission.
        ends = ", ".join("%s: %s s (%s)" % (s["seed"], _f(s.get("mapping_end_s"), 1, 0),
                                            s.get("mapping_end_reason") or "-")
                         for s in r["seeds"])
        summ.append("mapping, then the mission: mapping ended at %s; the mission's %.1f min "
                    "after it: %s food/min; ATE while mapping %s mm, during the mission %s mm"
                    % (ends, tot.get("mission_minutes") or 0,
                       _f(tot.get("mission_food_per_minute"), 1, 2),
                       _f(tot.get("ate_mapping_position_rmse_m"), 1000),
                       _f(tot.get("ate_mission_position_rmse_m"), 1000)))
    if summ:
        lines += ["- " + s for s in summ] + [""]
    lines.append("Columns: nest error is the true distance from the nest centre at each drop-off "
                 "(simulator ground truth); ATE is the RMSE of the estimate against the truth at "
                 "the estimate's times (no fit); conv s is the time from the start (or the kidnap) "
                 "until the error stays under 50 mm and 10 deg for 10 s (median in the total row); "
                 "map F1 is over occupied cells at the map's resolution (+-1: within one cell); "
                 "CPU is khepd plus khep-sim; food is what the simulator saw delivered (food "
                 "carried from the lamps the robot reached into the nest), khepd food khepd's "
                 "own count, '!' where the two differ; latency is khepd's wall-clock time from "
                 "reading a TELEMETRY frame to writing its command (the total row: median p50, "
                 "worst p99 and max), late a latency above the telemetry period, missed a "
                 "frame with no command.")
    notes = list(r.get("notes") or [])
    by_note = {}
    for s in r["seeds"]:
        for n in s.get("notes") or []:
            by_note.setdefault(n, []).append(str(s["seed"]))
    for n, who in by_note.items():
        notes.append("%s (seed%s %s)" % (n, "s" if len(who) > 1 else "", ", ".join(who)))
    if notes:
        lines += ["", "Notes:"] + ["- " + n for n in notes]
    plots = r.get("plots") or []
    if plots:
        lines += [""] + ["![%s](%s)" % (os.path.splitext(p)[0], p) for p in plots]
    return "\n".join(lines) + "\n"


def timing_text(r):
    """'lockstep', 'real time' or 'real time, busy (2 load workers)'."""
    t = "real time" if r.get("realtime") else "lockstep"
    busy = r.get("busy")
    if busy:
        t += ", busy (%d load workers)" % busy.get("workers", 0)
    return t


def _food_per_minute(t):
    """The simulator's food per minute, and khepd's beside it when they differ."""
    v = _f(t.get("food_per_minute"), 1, 2)
    if t.get("food_count_differs_seeds"):
        v += " (khepd %s !)" % _f(t.get("food_per_minute_khepd"), 1, 2)
    return v


def _scenario_text(r):
    sc = r.get("scenario") or {}
    parts = ["start " + sc.get("start", "known")]
    if r.get("robot"):
        parts.append("robot " + r["robot"]["name"])
    for k in ("kidnap", "dead_sensor", "stuck_sensor"):
        if sc.get(k):
            parts.append("%s %s" % (k.replace("_", "-"), ",".join(str(v) for v in sc[k])))
    return ", ".join(parts)


def _seed_range(seeds):
    """'1-10' for consecutive seeds, else the list: which seeds a row is of."""
    ids = sorted(s["seed"] for s in seeds)
    if not ids:
        return "0"
    if ids == list(range(ids[0], ids[-1] + 1)) and len(ids) > 1:
        return "%d-%d" % (ids[0], ids[-1])
    return ",".join(str(i) for i in ids)


def _report_rows(cols, reports, left):
    """A Markdown table, one row per report: cols are (heading, fn(report,
    total)); the first `left` columns (and any named "timing") left-aligned,
    the rest right-aligned."""
    rows = ["| " + " | ".join(c for c, _ in cols) + " |",
            "|" + "|".join("---" if i < left or c == "timing" else "---:"
                           for i, (c, _fn) in enumerate(cols)) + "|"]
    for r in reports:
        rows.append("| " + " | ".join(fn(r, r["total"]) for _, fn in cols) + " |")
    return "\n".join(rows)


def compare_table(reports):
    """One row per report.json: the totals side by side (khep-eval compare)."""
    cols = [
        ("world", lambda r, t: r["world"]["name"]),
        ("mode", lambda r, t: r["mode"]),
        ("scenario", lambda r, t: _scenario_text(r)),
        ("seeds x s", lambda r, t: "%s x %s" % (_seed_range(r["seeds"]), _f(r["duration_s"], 1, 0))),
        ("timing", lambda r, t: timing_text(r)),
        ("drop-offs <= 10 cm", lambda r, t: "-" if t.get("dropoffs") is None else
         "%d / %d" % (t["dropoffs_within_10cm"], t["dropoffs"])),
        ("nest err max mm", lambda r, t: _f(t.get("nest_error_max_m"), 1000)),
        ("food/min", lambda r, t: _food_per_minute(t)),
        ("ATE pos mm", lambda r, t: _f(t.get("ate_position_rmse_m"), 1000)),
        ("ATE head deg", lambda r, t: _f(t.get("ate_heading_rmse_rad"), 180 / math.pi)),
        ("converged <= 60 s", lambda r, t: "-" if not t.get("convergence_seeds") else
         "%d / %d" % (t["converged_within_60s"], t["convergence_seeds"])),
        ("map F1", lambda r, t: _f(t.get("map_f1"), 1, 3)),
        ("map F1 +-1", lambda r, t: _f(t.get("map_f1_within_1_cell"), 1, 3)),
        ("collisions", lambda r, t: _i(t.get("collisions"))),
        ("CPU s/sim min", lambda r, t: _f(t.get("cpu_s_per_sim_min"), 1, 2)),
        ("latency p50 / p99 / max us", lambda r, t: _latency(t)),
        ("ticks late / missed", lambda r, t: _late_missed(t)),
    ]
    return _report_rows(cols, reports, 3)


# arena_table's footnotes, printed under it when a row needs them.
ARENA_NOTE_RETURNS = ("\\* khep-eval reports no `returns_started` for these runs: the drop-offs "
                      "are counted as the returns started, so a return that was abandoned or "
                      "retried is not in the row.")


def arena_table(reports):
    """One row per report.json for issue 17's table (tools/eval/arena-table):
    the arena and the simulated robot, the returns started and how many of
    them ended within 10 cm of the nest (true distance; a return that never
    dropped off is not within), the abandoned ones, the retried ones (each
    counted once however often it tried again), the worst drop-off, the ATE, wall contacts while following a path and
    the simulator's food per minute. Returns (markdown, notes)."""
    notes = []

    def returns(t):
        if t.get("returns_started") is not None:
            return t["returns_started"], ""
        if t.get("dropoffs") is not None:
            if ARENA_NOTE_RETURNS not in notes:
                notes.append(ARENA_NOTE_RETURNS)
            return t["dropoffs"], "\\*"
        return None, ""

    def started(t):
        n, mark = returns(t)
        return "-" if n is None else "%d%s" % (n, mark)

    def share(k, of):
        if k is None or of is None:
            return "-"
        return "%d (%s %%)" % (k, _f(100.0 * k / of, 1, 1)) if of else "%d" % k

    def of_started(key):
        def cell(t):
            if t.get(key) is None:
                return "not measured"
            return share(t[key], returns(t)[0])
        return cell

    def within(t):
        n, _mark = returns(t)
        k = t.get("returns_within_10cm")
        return share(k if k is not None else t.get("dropoffs_within_10cm"), n)

    cols = [
        ("arena", lambda r, t: r["world"]["name"]),
        ("robot", lambda r, t: (r.get("robot") or {}).get("name") or "world's"),
        ("seeds x s", lambda r, t: "%s x %s" % (_seed_range(r["seeds"]),
                                               _f(r["duration_s"], 1, 0))),
        ("returns started", lambda r, t: started(t)),
        ("within 10 cm (true)", lambda r, t: within(t)),
        ("abandoned", lambda r, t: of_started("returns_abandoned")(t)),
        ("retried", lambda r, t: of_started("returns_retried")(t)),
        ("worst drop-off mm", lambda r, t: _f(t.get("nest_error_max_m"), 1000)),
        ("ATE pos mm", lambda r, t: _f(t.get("ate_position_rmse_m"), 1000)),
        ("ATE head deg", lambda r, t: _f(t.get("ate_heading_rmse_rad"), 180 / math.pi)),
        ("contacts while following", lambda r, t: _i(t.get("collisions_while_following"))),
        ("food/min (sim)", lambda r, t: _f(t.get("food_per_minute"), 1, 2)),
    ]
    return _report_rows(cols, reports, 2), notes


def _task(r):
    """The task khepd ran: the value of its --task in the khep-eval command
    (--khepd-arg=--task --khepd-arg=T, or --khepd-arg --task ...), else
    "default" (khepd's own choice for the mode)."""
    args = []
    cmd = list(r.get("command") or [])
    i = 0
    while i < len(cmd):
        a = cmd[i]
        if a.startswith("--khepd-arg="):
            args.append(a[len("--khepd-arg="):])
        elif a == "--khepd-arg" and i + 1 < len(cmd):
            args.append(cmd[i + 1])
            i += 1
        i += 1
    for k, a in enumerate(args):
        if a == "--task" and k + 1 < len(args):
            return args[k + 1]
        if a.startswith("--task="):
            return a[len("--task="):]
    return "default"


# slam_table's footnote.
SLAM_NOTE_RATIO = ("F1 +-1 of map-only: the row's pooled map F1 within one cell over the "
                   "map-only row's of the same arena and robot (the issue's target: >= 0.85).")


def slam_table(reports):
    """One row per report.json for issue 19's table (tools/eval/slam-table):
    the arena, the simulated robot, the method (khep-eval mode and khepd
    task), the map's F1 within one cell against the true map's observable
    walls and that F1 over map-only's on the same arena and robot, the
    explored share of the reachable floor, the ATE, the mission's returns
    within 10 cm when the task was the mission, wall contacts, and the CPU
    per simulated minute (khepd and the simulator). Returns (markdown, notes)."""
    ref = {}
    for r in reports:
        if r["mode"] == "map-only":
            key = (r["world"]["name"], (r.get("robot") or {}).get("name"))
            ref[key] = r["total"].get("map_f1_within_1_cell")

    def ratio(r, t):
        if r["mode"] == "map-only":
            return "1 (reference)"
        base = ref.get((r["world"]["name"], (r.get("robot") or {}).get("name")))
        f1 = t.get("map_f1_within_1_cell")
        return "-" if not base or f1 is None else _f(f1 / base, 1, 2)

    def returns(t):
        n = t.get("returns_started")
        if n is None:
            n = t.get("dropoffs")
        k = t.get("returns_within_10cm")
        if k is None:
            k = t.get("dropoffs_within_10cm")
        if not n:
            return "-"
        return "%d / %d" % (k or 0, n)

    cols = [
        ("arena", lambda r, t: r["world"]["name"]),
        ("robot", lambda r, t: (r.get("robot") or {}).get("name") or "world's"),
        ("method", lambda r, t: r["mode"] + ", " + _task(r)),
        ("seeds x s", lambda r, t: "%s x %s" % (_seed_range(r["seeds"]),
                                               _f(r["duration_s"], 1, 0))),
        ("map F1 +-1", lambda r, t: _f(t.get("map_f1_within_1_cell"), 1, 3)),
        ("of map-only", ratio),
        ("explored", lambda r, t: _f(t.get("map_explored_fraction"), 100, 0) +
         ("%" if t.get("map_explored_fraction") is not None else "")),
        ("ATE pos mm", lambda r, t: _f(t.get("ate_position_rmse_m"), 1000)),
        ("ATE head deg", lambda r, t: _f(t.get("ate_heading_rmse_rad"), 180 / math.pi)),
        ("returns within 10 cm", lambda r, t: returns(t)),
        ("food/min (sim)", lambda r, t: _f(t.get("food_per_minute"), 1, 2)),
        ("contacts", lambda r, t: _i(t.get("collisions"))),
        ("CPU s/sim min", lambda r, t: _f(t.get("cpu_s_per_sim_min"), 1, 2)),
    ]
    return _report_rows(cols, reports, 3), [SLAM_NOTE_RATIO]


def reloc_table(reports):
    """One row per report.json of an unknown start or a kidnap (issue 17's
    target: re-converged within 60 s in >= 9 of 10 seeds on every arena):
    the arena, the robot, what the localiser had to find, how many seeds
    converged (< 50 mm and < 10 deg held 10 s, metrics.convergence_time)
    within 60 s, the median and worst time to converge ("never" counts as
    the worst), and the run's ATE."""
    def start(r):
        sc = r.get("scenario") or {}
        kid = sc.get("kidnap") or []
        if kid:
            return "kidnap at " + ", ".join(k.split(":")[0] + " s" + (" (random place)"
                                            if k.endswith(":random") else "") for k in kid)
        return "unknown start" if sc.get("start") == "unknown" else "known start"

    def within(t):
        n = t.get("convergence_seeds")
        return "-" if not n else "%d / %d" % (t["converged_within_60s"], n)

    def worst(r):
        times = [c.get("seconds") for s in r["seeds"] for c in (s.get("convergence") or [])]
        if not times:
            return "-"
        if any(x is None for x in times):
            return "never (%d)" % sum(1 for x in times if x is None)
        return _f(max(times), 1, 1)

    cols = [
        ("arena", lambda r, t: r["world"]["name"]),
        ("robot", lambda r, t: (r.get("robot") or {}).get("name") or "world's"),
        ("start", lambda r, t: start(r)),
        ("seeds x s", lambda r, t: "%s x %s" % (_seed_range(r["seeds"]),
                                               _f(r["duration_s"], 1, 0))),
        ("converged within 60 s", lambda r, t: within(t)),
        ("median s", lambda r, t: _f(t.get("convergence_s_median"), 1, 1)),
        ("worst s", lambda r, t: worst(r)),
        ("ATE pos mm", lambda r, t: _f(t.get("ate_position_rmse_m"), 1000)),
    ]
    return _report_rows(cols, reports, 3)

