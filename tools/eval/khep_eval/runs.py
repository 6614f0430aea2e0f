"""One seed's run folder (host/app/OUTPUTS.md) -> its metrics.

Every file but the simulator's ground truth is optional: what is missing
gives null metrics and a note saying which file was absent, so the tool
works with older khepd builds and with runs that failed half way.
"""

import json
import math
import os

from . import mapio, metrics

SEED_KEYS = (
    "dropoffs", "dropoffs_within_10cm", "nest_error_max_m", "food_per_minute",
    "ate_position_rmse_m", "ate_heading_rmse_rad", "map_f1", "collisions",
    "cpu_s_per_sim_min",
)

# Also in every seed (null when unknown), beside the required keys.
EXTRA_KEYS = (
    "success_rate", "nest_error_mean_m", "food_delivered", "deliveries", "food_delivered_khepd",
    "food_per_minute_khepd", "food_count_differs", "rounds",
    "collisions_while_following", "khepd_cpu_s", "khepd_cpu_s_per_sim_min", "map_built",
    "map_precision", "map_recall", "map_f1_within_1_cell", "map_explored_fraction", "ate",
    "ticks", "latency_us_p50", "latency_us_p99", "latency_us_max", "ticks_late", "ticks_missed",
    "sim_realtime_factor", "sim_dropped_bytes", "returns_started", "returns_completed",
    "returns_abandoned", "returns_retried", "return_retries", "returns_in_progress",
    "returns_within_10cm", "return_success_rate", "localiser_recovery",
    # --mode slam --task mission (summary.json "mapping"): when and why
    # mapping ended, the mission's minutes after it, its food per minute
    # (the simulator's food over those minutes) and the ATE of each phase.
    "mapping_end_s", "mapping_end_reason", "mission_minutes", "mission_food_per_minute",
    "ate_mapping", "ate_mission",
)


def parse_events(path):
    """sim/events.log -> [(t_s, kind, {key: value})]."""
    out = []
    with open(path, encoding="utf-8") as f:
        for n, line in enumerate(f, 1):
            s = line.strip()
            if not s or s.startswith("#"):
                continue
            parts = s.split()
            if len(parts) < 2:
                raise metrics.MetricsError("%s:%d: expected 't_s kind ...'" % (path, n))
            try:
                t = float(parts[0])
            except ValueError:
                raise metrics.MetricsError("%s:%d: time '%s' is not a number"
                                           % (path, n, parts[0])) from None
            kv = {}
            for p in parts[2:]:
                k, _, v = p.partition("=")
                kv[k] = v
            out.append((t, parts[1], kv))
    return out


def food_from_events(events, path="sim/events.log"):
    """The simulator's deliveries (its 'delivery' events: the robot entered
    the nest carrying food from the lamps it reached since the last one):
    (deliveries, food)."""
    deliveries, food = 0, 0
    for t, kind, kv in events:
        if kind != "delivery":
            continue
        try:
            n = int(kv.get("food", ""))
        except ValueError:
            raise metrics.MetricsError("%s: delivery at %.3f s: food '%s' is not a whole number"
                                       % (path, t, kv.get("food", ""))) from None
        if n < 0:
            raise metrics.MetricsError("%s: delivery at %.3f s: food %d is negative"
                                       % (path, t, n))
        deliveries += 1
        food += n
    return deliveries, food


def collisions_while_following(events, following_s, offset_s=0.0):
    """Collisions of events inside khepd's path-following intervals.

    following_s: summary.json's [[from_s, to_s], ...] in mission time, each
    [from, to). Compared in whole milliseconds, the resolution of khepd's
    mission clock. None when there are no intervals or no events."""
    if following_s is None or not events:
        return None
    spans = [(int(round(a * 1000)), int(round(b * 1000))) for a, b in following_s]
    n = 0
    for t, kind, _kv in events:
        if kind != "collision":
            continue
        t_ms = int(math.floor((t - offset_s) * 1000 + 0.5))
        n += any(a <= t_ms < b for a, b in spans)
    return n


def parse_summary_txt(path):
    """summary.txt 'key: value' lines; the link line's k=v pairs as numbers."""
    out, link = {}, {}
    with open(path, encoding="utf-8") as f:
        for line in f:
            if line.startswith("---"):
                break
            k, sep, v = line.partition(":")
            if not sep:
                continue
            k, v = k.strip(), v.strip()
            if k == "link":
                for pair in v.split():
                    a, _, b = pair.partition("=")
                    try:
                        link[a] = int(b)
                    except ValueError:
                        try:
                            link[a] = float(b)
                        except ValueError:
                            link[a] = b
            else:
                out[k] = v
    out["link"] = link
    return out


def _trajectory_frame_note(path):
    with open(path, encoding="utf-8") as f:
        first = f.readline()
    return "odometry frame" in first


def _count(returns, key):
    v = returns.get(key)
    return v if isinstance(v, int) and not isinstance(v, bool) and v >= 0 else None


def _score_returns(res, returns, notes):
    """The returns to the nest (summary.json "returns", task/mission.hpp
    says what each count is): started, completed (a drop-off), abandoned,
    retried, and the started ones that dropped off within 10 cm of the nest
    centre by the simulator's truth. A return that never dropped off (abandoned,
    or still on at the end) counts as not within, so the success rate is of
    every return started, not only of those completed."""
    if returns is None:
        notes.append("summary.json has no returns (an older khepd): returns_started unknown, "
                     "the drop-offs stand in for them")
        return
    if not isinstance(returns, dict):
        notes.append("summary.json field 'returns' is not an object: returns not scored")
        return
    keys = ("started", "completed", "abandoned", "retried", "retries", "in_progress")
    got = {k: _count(returns, k) for k in keys}
    bad = [k for k in keys if got[k] is None]
    if bad:
        notes.append("summary.json field 'returns': %s missing or not a count: returns not scored"
                     % ", ".join("'%s'" % k for k in bad))
        return
    res["returns_started"] = got["started"]
    res["returns_completed"] = got["completed"]
    res["returns_abandoned"] = got["abandoned"]
    res["returns_retried"] = got["retried"]
    res["return_retries"] = got["retries"]
    res["returns_in_progress"] = got["in_progress"]
    if got["completed"] + got["abandoned"] + got["in_progress"] != got["started"]:
        notes.append("summary.json returns: %d started but %d completed + %d abandoned + %d "
                     "in progress" % (got["started"], got["completed"], got["abandoned"],
                                      got["in_progress"]))
    if res["dropoffs"] is not None and res["dropoffs"] != got["completed"]:
        notes.append("summary.json returns: %d completed but %d drop-offs listed"
                     % (got["completed"], res["dropoffs"]))
    # Each completed return is one drop-off, so the drop-offs within 10 cm
    # are the returns that arrived within 10 cm.
    within = res["dropoffs_within_10cm"]
    res["returns_within_10cm"] = within
    res["return_success_rate"] = (within / got["started"]
                                  if within is not None and got["started"] else None)


def analyse_seed(run_dir, world, mode, opts):
    """Metrics of one seed. opts: dict with seed, start ('known'|'unknown'),
    time_offset_s (added to estimate times to get sim time; default 0), run
    (the runner's record: exit code, cpu, wall), keep_errors (bool)."""
    notes = []
    res = {k: None for k in SEED_KEYS + EXTRA_KEYS}
    run = opts.get("run") or {}
    res.update({
        "seed": opts.get("seed"),
        "dir": run_dir,
        "exit_code": run.get("exit_code"),
        "ok": run.get("exit_code") == 0,
        "wall_s": run.get("wall_s"),
        "cpu_s": run.get("cpu_s"),
    })

    def path(*p):
        return os.path.join(run_dir, *p)

    # Ground truth and events.
    truth = None
    if os.path.exists(path("sim", "trajectory.tum")):
        poses = metrics.load_tum(path("sim", "trajectory.tum"))
        if poses:
            truth = metrics.Truth(poses)
    if truth is None:
        notes.append("sim/trajectory.tum missing or empty: no ground truth")
    events = []
    if os.path.exists(path("sim", "events.log")):
        events = parse_events(path("sim", "events.log"))
    else:
        notes.append("sim/events.log missing: collisions and kidnaps unknown")
    ends = [kv for _t, k, kv in events if k == "end"]
    sim_time_s = None
    if ends and "sim_s" in ends[-1]:
        sim_time_s = float(ends[-1]["sim_s"])
    elif truth is not None:
        sim_time_s = truth.times[-1]
    res["sim_time_s"] = sim_time_s
    if ends:
        # Simulated seconds per wall second (1 in real time unless the
        # simulator fell behind) and the robot's bytes the pty had no room for.
        try:
            sim_s, wall_s = float(ends[-1]["sim_s"]), float(ends[-1]["wall_s"])
            res["sim_realtime_factor"] = sim_s / wall_s if wall_s > 0 else None
        except (KeyError, ValueError):
            pass
        if ends[-1].get("dropped", "").isdigit():
            res["sim_dropped_bytes"] = int(ends[-1]["dropped"])
    sim_min = sim_time_s / 60.0 if sim_time_s else None
    res["collisions"] = sum(1 for _t, k, _kv in events if k == "collision") if events else None
    kidnaps = [(t, kv) for t, k, kv in events if k == "kidnap"]

    summary = None
    if os.path.exists(path("summary.json")):
        try:
            with open(path("summary.json"), encoding="utf-8") as f:
                summary = json.load(f)
        except (OSError, ValueError) as e:
            notes.append("summary.json unreadable (%s)" % e)
    else:
        notes.append("summary.json missing (khepd without the mission outputs): "
                     "no drop-offs, food or khepd CPU figures")
    summary_txt = parse_summary_txt(path("summary.txt")) if os.path.exists(path("summary.txt")) \
        else {}

    # The localiser's losses and how they ended (khepd's summary.txt
    # localiser_recovery: local_searches, slides_recovered, global_searches).
    rec = {}
    for pair in summary_txt.get("localiser_recovery", "").split():
        k, _, v = pair.partition("=")
        rec[k] = int(v) if v.isdigit() else v
    res["localiser_recovery"] = rec or None

    # Clock: estimate times are khepd mission time, which is robot time =
    # sim time unless the robot restarted (host/app/OUTPUTS.md).
    offset_s = opts.get("time_offset_s") or 0.0
    res["time_offset_s"] = offset_s
    restarts = summary_txt.get("robot_restarts")
    if restarts not in (None, "0"):
        notes.append("the robot restarted %s times: estimate times after a restart are "
                     "not on the simulator's clock" % restarts)

    # Drop-offs: khepd reports when and where it thought it was; the true
    # distance comes from the simulator's ground truth at that time.
    drops = []
    if summary is not None:
        nest = world.nest
        if isinstance(summary.get("nest"), dict):
            n = summary["nest"]
            if "x_m" in n and "y_m" in n and math.hypot(n["x_m"] - nest[0], n["y_m"] - nest[1]) > 1e-3:
                notes.append("summary.json nest (%.3f, %.3f) differs from the world's (%.3f, %.3f);"
                             " the world's is used" % (n["x_m"], n["y_m"], nest[0], nest[1]))
        for d in summary.get("dropoffs") or []:
            t = d.get("t_s")
            err = None
            at = truth.at(t + offset_s) if truth is not None and t is not None else None
            if at is not None:
                err = metrics.nest_errors([t + offset_s], truth, nest)[0]
            elif t is not None:
                notes.append("drop-off at %.1f s outside the ground truth: no true error" % t)
            drops.append({"t_s": t, "round": d.get("round"), "food": d.get("food"),
                          "true_nest_error_m": err,
                          "true_x_m": at[1] if at else None, "true_y_m": at[2] if at else None,
                          "est_x_m": d.get("est_x_m"), "est_y_m": d.get("est_y_m"),
                          "est_nest_error_m": d.get("est_nest_error_m")})
        errs = [d["true_nest_error_m"] for d in drops if d["true_nest_error_m"] is not None]
        res["dropoffs"] = len(drops)
        res["dropoffs_within_10cm"] = sum(1 for e in errs if e <= metrics.NEST_SUCCESS_M)
        res["nest_error_max_m"] = max(errs) if errs else None
        res["nest_error_mean_m"] = sum(errs) / len(errs) if errs else None
        res["success_rate"] = res["dropoffs_within_10cm"] / len(drops) if drops else None
        res["food_delivered_khepd"] = summary.get("food_delivered")
        res["rounds"] = summary.get("rounds")
        res["food_per_minute_khepd"] = summary.get("food_per_minute")
        res["collisions_while_following"] = collisions_while_following(
            events, summary.get("following_s"), offset_s)
        if summary.get("following_s") is None:
            notes.append("summary.json has no following_s: collisions while following unknown")
        _score_returns(res, summary.get("returns"), notes)
        res["khepd_cpu_s"] = summary.get("cpu_s")
        res["map_built"] = summary.get("map_built")
        mapping = summary.get("mapping")
        if isinstance(mapping, dict):
            res["mapping_end_s"] = mapping.get("end_s")
            res["mapping_end_reason"] = mapping.get("reason")
            if mapping.get("end_s") is None:
                notes.append("still mapping at the end (budget %s s): no mission"
                             % mapping.get("budget_s"))
            elif mapping.get("failure"):
                notes.append("no mission after mapping: %s" % mapping["failure"])
    res["dropoff_list"] = drops

    # Food: what the simulator saw delivered, never khepd's own count, which
    # is kept beside it; a difference is flagged.
    if events:
        res["deliveries"], res["food_delivered"] = food_from_events(
            events, path("sim", "events.log"))
        if sim_min:
            res["food_per_minute"] = res["food_delivered"] / sim_min
    khepd_food = res["food_delivered_khepd"]
    if res["food_delivered"] is not None and khepd_food is not None:
        res["food_count_differs"] = khepd_food != res["food_delivered"]
        if res["food_count_differs"]:
            notes.append("khepd counted %d food delivered, the simulator saw %d in %d deliveries "
                         "(food/min is the simulator's)"
                         % (khepd_food, res["food_delivered"], res["deliveries"]))

    end_s = res["mapping_end_s"]
    if end_s is not None and sim_time_s and sim_time_s > end_s:
        res["mission_minutes"] = (sim_time_s - end_s) / 60.0
        if res["food_delivered"] is not None:
            res["mission_food_per_minute"] = res["food_delivered"] / res["mission_minutes"]

    # Timing (khepd's summary.json "ticks": wall clock, measured only).
    ticks = (summary or {}).get("ticks")
    if isinstance(ticks, dict):
        res["ticks"] = ticks.get("ticks")
        res["ticks_late"] = ticks.get("late")
        res["ticks_missed"] = ticks.get("missed")
        for k in ("p50", "p99", "max"):
            res["latency_us_" + k] = ticks.get("latency_us_" + k)

    # CPU: the runner's rusage covers khepd and the khep-sim it waited for.
    if res["cpu_s"] is not None and sim_min:
        res["cpu_s_per_sim_min"] = res["cpu_s"] / sim_min
    if res.get("khepd_cpu_s") is not None and sim_min:
        res["khepd_cpu_s_per_sim_min"] = res["khepd_cpu_s"] / sim_min

    # Link.
    link = None
    if summary is not None and isinstance(summary.get("link"), dict):
        link = dict(summary["link"])
    if summary_txt.get("link"):
        link = dict(summary_txt["link"], **(link or {}))
    res["link"] = link

    # Trajectory error.
    est_file = None
    if os.path.exists(path("trajectory_estimate.tum")):
        est_file = "trajectory_estimate.tum"
    elif mode == "dead-reckoning" and os.path.exists(path("trajectory_host.tum")):
        est_file = "trajectory_host.tum"
        notes.append("trajectory_estimate.tum missing: dead reckoning (trajectory_host.tum) scored")
    else:
        notes.append("trajectory_estimate.tum missing: no trajectory error")
    res["estimate_file"] = est_file
    errors = []
    estimate = []
    if est_file and truth is not None:
        estimate = metrics.load_tum(path(est_file))
        if _trajectory_frame_note(path(est_file)):
            # Older khepd wrote dead reckoning from (0, 0, 0): put it at the
            # world's start, as the contract's map frame does.
            estimate = [metrics.compose(world.start, p) for p in estimate]
            notes.append("%s is in the odometry frame: the world's start pose applied" % est_file)
        errors = metrics.align(estimate, truth, offset_s)
        a = metrics.ate(errors)
        res["ate"] = a
        if a:
            res["ate_position_rmse_m"] = a["position_rmse_m"]
            res["ate_heading_rmse_rad"] = a["heading_rmse_rad"]
        if res["mapping_end_s"] is not None:
            end_s = res["mapping_end_s"]
            res["ate_mapping"] = metrics.ate([e for e in errors if e[0] < end_s])
            res["ate_mission"] = metrics.ate([e for e in errors if e[0] >= end_s])
        if estimate and len(errors) < len(estimate):
            notes.append("%d of %d estimate samples outside the ground truth's time span"
                         % (len(estimate) - len(errors), len(estimate)))

    # Convergence (issue 7): from each kidnap, else from the start when it
    # is unknown. A known start is converged at 0 s by construction: the
    # trajectory error is its figure, not this.
    conv = []
    if errors:
        refs = [("kidnap", t - offset_s) for t, _kv in kidnaps]
        if not refs and opts.get("start") == "unknown":
            refs = [("start", 0.0)]
        for kind, t_ref in refs:
            c = metrics.convergence_time(errors, t_ref)
            conv.append({"from": kind, "t_ref_s": t_ref, "seconds": c,
                         "within_60s": c is not None and c <= metrics.CONVERGED_WITHIN_S})
    res["convergence"] = conv
    res["convergence_s"] = conv[0]["seconds"] if conv else None
    res["converged_within_60s"] = conv[0]["within_60s"] if conv else None
    res["kidnaps"] = [{"t_s": t, "to": [float(kv.get("to_x", "nan")), float(kv.get("to_y", "nan")),
                                        float(kv.get("to_theta", "nan"))]} for t, kv in kidnaps]

    # Map.
    res["map"] = None
    if os.path.exists(path("map.yaml")):
        try:
            est_map = mapio.load_map(path("map.yaml"))
            exact = metrics.map_scores(est_map, world.map, world.start[:2], 0)
            tol = metrics.map_scores(est_map, world.map, world.start[:2], 1)
            res["map"] = {"exact": exact, "within_1_cell": tol}
            res["map_f1"] = exact["f1"]
            res["map_precision"] = exact["precision"]
            res["map_recall"] = exact["recall"]
            res["map_f1_within_1_cell"] = tol["f1"]
            res["map_explored_fraction"] = exact["explored_fraction"]
        except metrics.MetricsError as e:
            notes.append("map.yaml not scored: %s" % e)
    elif mode in ("map-only", "baseline-2016", "slam"):
        notes.append("map.yaml missing although mode %s builds a map" % mode)

    res["notes"] = notes
    if opts.get("keep_errors"):
        res["_errors"] = errors
        res["_estimate"] = estimate
        res["_truth"] = truth.poses if truth is not None else []
    return res


def total(seeds):
    """The same keys over all seeds: counts summed, rates over the summed
    time, RMSE and map scores over the pooled samples and cells."""
    t = {}
    with_drops = [s for s in seeds if s.get("dropoffs") is not None]
    t["seeds"] = len(seeds)
    t["seeds_ok"] = sum(1 for s in seeds if s.get("ok"))
    t["dropoffs"] = sum(s["dropoffs"] for s in with_drops) if with_drops else None
    t["dropoffs_within_10cm"] = (sum(s["dropoffs_within_10cm"] for s in with_drops)
                                 if with_drops else None)
    t["success_rate"] = (t["dropoffs_within_10cm"] / t["dropoffs"]
                         if t["dropoffs"] else None)
    errs = [s["nest_error_max_m"] for s in seeds if s.get("nest_error_max_m") is not None]
    t["nest_error_max_m"] = max(errs) if errs else None
    food = [s for s in seeds if s.get("food_delivered") is not None and s.get("sim_time_s")]
    t["food_delivered"] = sum(s["food_delivered"] for s in food) if food else None
    t["food_per_minute"] = (t["food_delivered"] / (sum(s["sim_time_s"] for s in food) / 60.0)
                            if food else None)
    kfood = [s for s in seeds if s.get("food_delivered_khepd") is not None and s.get("sim_time_s")]
    t["food_delivered_khepd"] = sum(s["food_delivered_khepd"] for s in kfood) if kfood else None
    t["food_per_minute_khepd"] = (t["food_delivered_khepd"] /
                                  (sum(s["sim_time_s"] for s in kfood) / 60.0) if kfood else None)
    t["food_count_differs_seeds"] = sum(1 for s in seeds if s.get("food_count_differs"))
    # Timing: percentiles are per seed, so the total shows the worst seed's
    # (the median of p50s for p50); ticks late and missed are summed.
    timed = [s for s in seeds if s.get("ticks") is not None]
    t["ticks"] = sum(s["ticks"] for s in timed) if timed else None
    t["ticks_late"] = sum(s.get("ticks_late") or 0 for s in timed) if timed else None
    t["ticks_missed"] = sum(s.get("ticks_missed") or 0 for s in timed) if timed else None
    p50 = sorted(s["latency_us_p50"] for s in timed if s.get("latency_us_p50") is not None)
    t["latency_us_p50"] = p50[len(p50) // 2] if p50 else None
    for k in ("p99", "max"):
        v = [s["latency_us_" + k] for s in timed if s.get("latency_us_" + k) is not None]
        t["latency_us_" + k] = max(v) if v else None
    rt = [s["sim_realtime_factor"] for s in seeds if s.get("sim_realtime_factor") is not None]
    t["sim_realtime_factor_min"] = min(rt) if rt else None
    dropped = [s["sim_dropped_bytes"] for s in seeds if s.get("sim_dropped_bytes") is not None]
    t["sim_dropped_bytes"] = sum(dropped) if dropped else None
    a = metrics.pooled_ate([s.get("ate") for s in seeds])
    t["ate"] = a
    t["ate_position_rmse_m"] = a["position_rmse_m"] if a else None
    t["ate_heading_rmse_rad"] = a["heading_rmse_rad"] if a else None
    m = metrics.pool_map_scores([(s.get("map") or {}).get("exact") for s in seeds])
    m1 = metrics.pool_map_scores([(s.get("map") or {}).get("within_1_cell") for s in seeds])
    t["map_f1"] = m["f1"] if m else None
    t["map_precision"] = m["precision"] if m else None
    t["map_recall"] = m["recall"] if m else None
    t["map_f1_within_1_cell"] = m1["f1"] if m1 else None
    t["map_explored_fraction"] = m["explored_fraction"] if m else None
    ends = sorted(s["mapping_end_s"] for s in seeds if s.get("mapping_end_s") is not None)
    t["mapping_end_s_median"] = ends[len(ends) // 2] if ends else None
    msum = [s for s in seeds
            if s.get("mission_minutes") is not None and s.get("food_delivered") is not None]
    t["mission_minutes"] = sum(s["mission_minutes"] for s in msum) if msum else None
    t["mission_food_per_minute"] = (sum(s["food_delivered"] for s in msum) / t["mission_minutes"]
                                    if msum and t["mission_minutes"] else None)
    for k in ("ate_mapping", "ate_mission"):
        a = metrics.pooled_ate([s.get(k) for s in seeds])
        t[k + "_position_rmse_m"] = a["position_rmse_m"] if a else None
    col = [s["collisions"] for s in seeds if s.get("collisions") is not None]
    t["collisions"] = sum(col) if col else None
    # Counts other keys may bring per seed (None where no seed has them).
    for k in ("collisions_while_following", "returns_started", "returns_completed",
              "returns_abandoned", "returns_retried", "return_retries", "returns_in_progress",
              "returns_within_10cm"):
        v = [s[k] for s in seeds if s.get(k) is not None]
        t[k] = sum(v) if v else None
    t["return_success_rate"] = (t["returns_within_10cm"] / t["returns_started"]
                                if t["returns_started"] and t["returns_within_10cm"] is not None
                                else None)
    cpu = [s for s in seeds if s.get("cpu_s") is not None and s.get("sim_time_s")]
    t["cpu_s"] = sum(s["cpu_s"] for s in cpu) if cpu else None
    t["cpu_s_per_sim_min"] = (t["cpu_s"] / (sum(s["sim_time_s"] for s in cpu) / 60.0)
                              if cpu else None)
    kc = [s for s in seeds if s.get("khepd_cpu_s") is not None and s.get("sim_time_s")]
    t["khepd_cpu_s_per_sim_min"] = (sum(s["khepd_cpu_s"] for s in kc) /
                                    (sum(s["sim_time_s"] for s in kc) / 60.0) if kc else None)
    st = [s["sim_time_s"] for s in seeds if s.get("sim_time_s")]
    t["sim_time_s"] = sum(st) if st else None
    conv = [s for s in seeds if s.get("convergence")]
    t["convergence_seeds"] = len(conv)
    t["converged_within_60s"] = sum(1 for s in conv if s["converged_within_60s"])
    secs = sorted(s["convergence_s"] for s in conv if s["convergence_s"] is not None)
    t["convergence_s_median"] = secs[len(secs) // 2] if secs else None
    t["convergence_s_max"] = secs[-1] if secs else None
    links = [s["link"] for s in seeds if s.get("link")]
    if links:
        keys = ("rx_frames", "tx_frames", "rx_bad_crc", "rx_bad_len", "rx_seq_gaps", "retries",
                "cmd_failed", "disconnects", "errors")
        t["link"] = {k: sum(l.get(k, 0) for l in links if isinstance(l.get(k, 0), (int, float)))
                     for k in keys}
        rtts = [l["rtt_mean_us"] for l in links if isinstance(l.get("rtt_mean_us"), (int, float))]
        t["link"]["rtt_mean_us"] = sum(rtts) / len(rtts) if rtts else None
    else:
        t["link"] = None
    return t
