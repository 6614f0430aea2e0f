"""khep-eval --soak T: one long lockstep mission (khepd run --sim --fast),
khepd's memory and CPU sampled while it runs, then the log checked and
replayed whole.

Samples are taken every minute of ROBOT time, not wall time: what could
make khepd grow is what it processes (frames, updates, mission events),
and that follows robot time; in lockstep the wall time a robot minute takes
depends on how busy the machine is, so wall-time samples would be spaced
unevenly in work done. The slopes are per hour of robot time, which on a
real robot is an hour of wall time too.

Checks (each a key of soak.json `checks`; exit 1 when one fails):
  exit_ok          khepd exited 0 and reached the duration
  rss_flat         after the warm-up (default 10 min) the least-squares
                   RSS slope times the span it covers is at most
                   max(RSS_FLAT_MIN_KIB, RSS_FLAT_FRACTION x the RSS at the
                   warm-up's end): over 8 h that is 33 KiB/h, about 0.2
                   bytes per 50 Hz update
  fds_flat         the open file descriptors at the last sample are no more
                   than at the warm-up's end (fewer is khepd closing its
                   port and log as the run ends: not a leak)
  cpu_flat         the median CPU time per update over the last quarter of
                   the windows after the warm-up is at most CPU_FLAT_RATIO
                   times that of the first quarter (a CPU-time figure: the
                   machine's load moves it, see the README)
  klog_intact      `khepd log info`: no CRC, length, id, sequence, NACK,
                   failed-command, missing-telemetry, torn-tail or corrupt-
                   record count, and the shutdown recorded as confirmed
  replay_identical `khepd replay` of the whole log: pipeline.txt and every
                   trajectory file byte for byte the live run's, and its
                   command_digest the live summary's
"""

import argparse
import json
import os
import re
import shlex
import signal
import subprocess
import sys
import time

from . import report

RSS_FLAT_MIN_KIB = 256.0
RSS_FLAT_FRACTION = 0.01
CPU_FLAT_RATIO = 1.5
# Counters of `khepd log info` that a clean lockstep run leaves at 0.
LOG_ZERO_KEYS = ("crc", "bad_length", "unknown_id", "seq_gaps", "bytes_skipped", "nacks",
                 "commands_failed", "telemetry_missing", "log_torn_tail_bytes",
                 "log_corrupt_records")
# Files of the run that a replay writes again and must match byte for byte.
REPLAY_FILES = ("pipeline.txt", "trajectory_host.tum", "trajectory_firmware.tum",
                "trajectory_estimate.tum", "estimate.csv")
CLK_TCK = os.sysconf("SC_CLK_TCK")


def linear_fit(xs, ys):
    """Least-squares (slope, intercept) of ys on xs; (None, None) for fewer
    than two distinct xs."""
    n = len(xs)
    if n < 2:
        return None, None
    mx = sum(xs) / n
    my = sum(ys) / n
    sxx = sum((x - mx) ** 2 for x in xs)
    if sxx == 0:
        return None, None
    slope = sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sxx
    return slope, my - slope * mx


def _median(v):
    s = sorted(v)
    n = len(s)
    if not n:
        return None
    return s[n // 2] if n % 2 else 0.5 * (s[n // 2 - 1] + s[n // 2])


def rss_verdict(samples, warmup_s):
    """RSS slope (KiB per robot hour) over the samples at or after warmup_s,
    and whether it is flat (module docstring). samples: dicts with robot_s
    and rss_kib."""
    after = [s for s in samples if s["robot_s"] >= warmup_s]
    out = {"samples_after_warmup": len(after), "slope_kib_per_h": None, "span_h": None,
           "growth_fit_kib": None, "limit_kib": None, "flat": None,
           "rss_kib_at_warmup": after[0]["rss_kib"] if after else None,
           "rss_kib_last": after[-1]["rss_kib"] if after else None,
           "rss_kib_min": min(s["rss_kib"] for s in after) if after else None,
           "rss_kib_max": max(s["rss_kib"] for s in after) if after else None}
    slope_s, _ = linear_fit([s["robot_s"] for s in after], [s["rss_kib"] for s in after])
    if slope_s is None:
        return out
    span_h = (after[-1]["robot_s"] - after[0]["robot_s"]) / 3600.0
    limit = max(RSS_FLAT_MIN_KIB, RSS_FLAT_FRACTION * after[0]["rss_kib"])
    out.update({"slope_kib_per_h": slope_s * 3600.0, "span_h": span_h,
                "growth_fit_kib": slope_s * 3600.0 * span_h, "limit_kib": limit})
    out["flat"] = out["growth_fit_kib"] <= limit
    return out


def fds_verdict(samples, warmup_s):
    """Open descriptors at the warm-up's end and at the last sample; flat
    unless the last is more (a leak grows; fewer is the run closing its port
    and log at the end)."""
    after = [s for s in samples if s["robot_s"] >= warmup_s]
    first = after[0]["fds"] if after else None
    last = after[-1]["fds"] if after else None
    return {"at_warmup": first, "last": last,
            "flat": first is not None and last is not None and last <= first}


def cpu_windows(samples):
    """Per window between consecutive samples: robot_s at its end, updates,
    CPU seconds, microseconds of CPU per update."""
    w = []
    for a, b in zip(samples, samples[1:]):
        du = b["updates"] - a["updates"]
        if du <= 0:
            continue
        dc = b["cpu_s"] - a["cpu_s"]
        w.append({"robot_s": b["robot_s"], "updates": du, "cpu_s": dc,
                  "us_per_update": 1e6 * dc / du})
    return w


def cpu_verdict(samples, warmup_s):
    """CPU per update after the warm-up: its slope, the first and last
    quarters' medians and whether it is flat (module docstring)."""
    wins = [w for w in cpu_windows(samples) if w["robot_s"] > warmup_s]
    out = {"windows_after_warmup": len(wins), "us_per_update_mean": None,
           "slope_us_per_update_per_h": None, "first_quarter_median_us": None,
           "last_quarter_median_us": None, "ratio": None, "flat": None}
    if not wins:
        return out
    cpu = sum(w["cpu_s"] for w in wins)
    upd = sum(w["updates"] for w in wins)
    out["us_per_update_mean"] = 1e6 * cpu / upd
    slope, _ = linear_fit([w["robot_s"] for w in wins], [w["us_per_update"] for w in wins])
    out["slope_us_per_update_per_h"] = None if slope is None else slope * 3600.0
    if len(wins) < 4:
        return out
    q = len(wins) // 4
    first = _median([w["us_per_update"] for w in wins[:q]])
    last = _median([w["us_per_update"] for w in wins[-q:]])
    out["first_quarter_median_us"] = first
    out["last_quarter_median_us"] = last
    if first > 0:
        out["ratio"] = last / first
        out["flat"] = last <= CPU_FLAT_RATIO * first
    else:
        out["flat"] = last == 0
    return out


def parse_log_info(text):
    """`khepd log info` text -> {key: value string} (first occurrence)."""
    out = {}
    for line in text.splitlines():
        k, sep, v = line.strip().partition(":")
        if sep and k not in out:
            out[k] = v.strip()
    return out


def log_verdict(info_text, rc):
    info = parse_log_info(info_text)
    bad = []
    if rc != 0:
        bad.append("log info exited %d" % rc)
    for k in LOG_ZERO_KEYS:
        v = info.get(k)
        if v is None:
            bad.append("%s missing" % k)
        elif v.split()[0] != "0":
            bad.append("%s %s" % (k, v))
    if info.get("shutdown") != "wheels stopped, confirmed":
        bad.append("shutdown: %s" % info.get("shutdown"))
    return {"ok": not bad, "problems": bad, "records": info.get("records"),
            "bytes": info.get("bytes"), "telemetry": info.get("telemetry"),
            "duration_robot_s": info.get("duration_robot_s")}


def field(text, key):
    m = re.search(r"^%s: (.*)$" % re.escape(key), text, re.M)
    return m.group(1).strip() if m else None


def _same_file(a, b):
    try:
        if os.path.getsize(a) != os.path.getsize(b):
            return False
        with open(a, "rb") as fa, open(b, "rb") as fb:
            while True:
                x = fa.read(1 << 20)
                if x != fb.read(1 << 20):
                    return False
                if not x:
                    return True
    except OSError:
        return False


def replay_verdict(run_dir, replay_dir, rc, stderr_text):
    differ = [f for f in REPLAY_FILES if not _same_file(os.path.join(run_dir, f),
                                                         os.path.join(replay_dir, f))]
    live = replay = None
    try:
        with open(os.path.join(run_dir, "summary.txt"), encoding="utf-8") as f:
            live = field(f.read(), "command_digest")
        with open(os.path.join(replay_dir, "pipeline.txt"), encoding="utf-8") as f:
            replay = field(f.read(), "command_digest")
    except OSError:
        pass
    ok = rc == 0 and not differ and live is not None and live == replay \
        and not stderr_text.strip()
    return {"ok": ok, "exit_code": rc, "files_differ": differ, "command_digest_live": live,
            "command_digest_replay": replay, "stderr": stderr_text.strip()}


class TrackReader:
    """Follows a growing TUM file (khepd writes one line per TELEMETRY):
    the number of complete lines so far and the last one's time."""

    def __init__(self, path):
        self.path, self.offset, self.lines, self.t_s, self.rest = path, 0, 0, 0.0, b""

    def poll(self):
        try:
            with open(self.path, "rb") as f:
                f.seek(self.offset)
                chunk = f.read()
        except OSError:
            return
        self.offset += len(chunk)
        data = self.rest + chunk
        cut = data.rfind(b"\n")
        if cut < 0:
            self.rest = data
            return
        self.rest = data[cut + 1:]
        last = None
        for line in data[:cut].split(b"\n"):
            if line and not line.startswith(b"#"):
                self.lines += 1
                last = line
        if last is not None:
            try:
                self.t_s = float(last.split()[0])
            except (ValueError, IndexError):
                pass


def proc_sample(pid):
    """RSS and peak (KiB), CPU seconds (user + system) and open descriptors
    of a live process, or None once it is gone."""
    try:
        with open("/proc/%d/status" % pid) as f:
            status = f.read()
        with open("/proc/%d/stat" % pid) as f:
            stat = f.read()
        fds = len(os.listdir("/proc/%d/fd" % pid))
    except OSError:
        return None
    rss = re.search(r"^VmRSS:\s+(\d+) kB", status, re.M)
    hwm = re.search(r"^VmHWM:\s+(\d+) kB", status, re.M)
    # Fields after the parenthesised command name: utime and stime are the
    # 14th and 15th of the whole line.
    rest = stat[stat.rindex(")") + 2:].split()
    cpu = (int(rest[11]) + int(rest[12])) / CLK_TCK
    if not rss:
        return None
    return {"rss_kib": int(rss.group(1)), "hwm_kib": int(hwm.group(1)) if hwm else None,
            "cpu_s": cpu, "fds": fds}


def parse_args(argv, modes):
    p = argparse.ArgumentParser(
        prog="khep-eval",
        description="One long lockstep mission: khepd's RSS and CPU per update sampled every "
                    "minute of robot time and their slopes after a warm-up, the klog checked "
                    "(khepd log info) and replayed whole (pipeline.txt, trajectories and "
                    "command digest equal to the live run's). Writes OUT/soak.json, "
                    "OUT/soak.md, OUT/samples.csv and the run in OUT/run.",
        epilog="Example: khep-eval --soak 8h --out /tmp/soak8h. Exit codes: 0 every check "
               "passed, 1 a check failed (named on stderr), 2 bad usage or setup.")
    p.add_argument("--soak", required=True, metavar="T",
                   help="robot time of the mission: 8h, 30m, 1200s")
    p.add_argument("--world", default="iar2016", help="world (default iar2016)")
    p.add_argument("--mode", default="localise", help="|".join(modes) + " (default localise)")
    p.add_argument("--seed", type=int, default=1, help="seed (default 1)")
    p.add_argument("--out", help="output folder (default soak-WORLD-DATE-TIME)")
    p.add_argument("--sample-every", default="60s", metavar="T",
                   help="robot time between samples (default 60s)")
    p.add_argument("--warmup", default="10m", metavar="T",
                   help="robot time left out of the slopes (default 10m)")
    p.add_argument("--wall-limit", help="khepd --wall-limit (default the robot time + 300 s)")
    p.add_argument("--khepd", help="khepd program (default: the build's)")
    p.add_argument("--khep-sim", help="khep-sim program (default: the build's)")
    p.add_argument("--build", help="build folder holding host/app/khepd and tools/sim/khep-sim")
    p.add_argument("--khepd-arg", action="append", default=[], metavar="ARG",
                   help="extra khepd run argument (repeatable)")
    p.add_argument("--no-plots", action="store_true", help="skip soak.png")
    return p.parse_args(argv)


def run_soak(args, khepd, sim, world_path, out, duration_s, every_s, warmup_s, log):
    """Runs khepd, samples it, then checks and replays its log. Returns the
    soak report (a dict)."""
    run_dir = os.path.join(out, "run")
    wall = args.wall_limit or "%ds" % int(duration_s + 300)
    cmd = [khepd, "run", "--sim", world_path, "--fast", "--seed", str(args.seed),
           "--duration", "%gs" % duration_s, "--out", run_dir, "--status", "off",
           "--wall-limit", wall, "--mode", args.mode] + args.khepd_arg
    log("soak: %s" % shlex.join(cmd))
    env = dict(os.environ, KHEP_SIM=sim)
    t0 = time.monotonic()
    with open(os.path.join(out, "khepd.stdout"), "w") as so, \
            open(os.path.join(out, "khepd.stderr"), "w") as se:
        proc = subprocess.Popen(cmd, stdout=so, stderr=se, stdin=subprocess.DEVNULL, env=env,
                                start_new_session=True)
    track = TrackReader(os.path.join(run_dir, "trajectory_host.tum"))
    samples = []
    next_s = 0.0
    stop = {"sig": None}

    def on_signal(sig, _frame):
        stop["sig"] = sig

    old = {s: signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        while proc.poll() is None:
            if stop["sig"]:
                os.kill(proc.pid, signal.SIGTERM)
                proc.wait()
                raise KeyboardInterrupt
            track.poll()
            if track.lines and track.t_s >= next_s:
                s = proc_sample(proc.pid)
                if s is not None:
                    s.update({"robot_s": track.t_s, "wall_s": time.monotonic() - t0,
                              "updates": track.lines,
                              "klog_bytes": _size(os.path.join(run_dir, "khepd.klog"))})
                    samples.append(s)
                    if len(samples) % 30 == 1:
                        log("soak: robot %.0f s, wall %.0f s, RSS %d KiB, CPU %.1f s"
                            % (s["robot_s"], s["wall_s"], s["rss_kib"], s["cpu_s"]))
                    next_s = (int(track.t_s // every_s) + 1) * every_s
            time.sleep(0.02)
    finally:
        for s, h in old.items():
            signal.signal(s, h)
    wall_s = time.monotonic() - t0
    track.poll()
    rc = proc.returncode

    info = subprocess.run([khepd, "log", "info", os.path.join(run_dir, "khepd.klog")],
                          capture_output=True, text=True)
    _write(os.path.join(out, "log-info.txt"), info.stdout + info.stderr)
    replay_dir = os.path.join(out, "replay")
    log("soak: khepd replay %s" % os.path.join(run_dir, "khepd.klog"))
    t1 = time.monotonic()
    with open(os.path.join(out, "replay.stdout"), "w") as ro:
        rp = subprocess.run([khepd, "replay", os.path.join(run_dir, "khepd.klog"), "--out",
                             replay_dir], stdout=ro, stderr=subprocess.PIPE, text=True)
    replay_wall_s = time.monotonic() - t1

    summary = {}
    try:
        with open(os.path.join(run_dir, "summary.json"), encoding="utf-8") as f:
            summary = json.load(f)
    except (OSError, ValueError):
        pass
    robot_s = (summary.get("sim_time_s") or track.t_s) if summary else track.t_s
    rss = rss_verdict(samples, warmup_s)
    cpu = cpu_verdict(samples, warmup_s)
    after = [s for s in samples if s["robot_s"] >= warmup_s]
    fds = fds_verdict(samples, warmup_s)
    klog_slope, _ = linear_fit([s["robot_s"] for s in after], [s["klog_bytes"] for s in after])
    logv = log_verdict(info.stdout, info.returncode)
    rep = replay_verdict(run_dir, replay_dir, rp.returncode, rp.stderr)
    checks = {
        "exit_ok": rc == 0 and robot_s >= duration_s - 1.0,
        "rss_flat": bool(rss["flat"]),
        "fds_flat": fds["flat"],
        "cpu_flat": bool(cpu["flat"]),
        "klog_intact": logv["ok"],
        "replay_identical": rep["ok"],
    }
    return {
        "tool": "khep-eval --soak",
        "format": 1,
        "khepd_command": cmd,
        "world": world_path, "mode": args.mode, "seed": args.seed,
        "duration_s": duration_s, "sample_every_s": every_s, "warmup_s": warmup_s,
        "sampled_on": "robot time",
        "exit_code": rc, "robot_s": robot_s, "wall_s": wall_s, "replay_wall_s": replay_wall_s,
        "updates": track.lines,
        "samples": len(samples),
        "rss": rss,
        "rss_kib_peak": max((s["hwm_kib"] or 0 for s in samples), default=None),
        "cpu": cpu,
        "fds": fds,
        "klog_bytes_per_h": None if klog_slope is None else klog_slope * 3600.0,
        "klog": logv,
        "replay": rep,
        "mission": {k: summary.get(k) for k in ("rounds", "food_delivered", "food_per_minute",
                                                "cpu_s")},
        "dropoffs": len(summary.get("dropoffs") or []),
        "checks": checks,
        "ok": all(checks.values()),
        "_samples": samples,
    }


def _size(p):
    try:
        return os.path.getsize(p)
    except OSError:
        return 0


def _write(path, text):
    with open(path, "w", encoding="utf-8") as f:
        f.write(text)


def _g(v, fmt):
    return "-" if v is None else fmt % v


def markdown(r):
    rss, cpu = r["rss"], r["cpu"]
    rows = [
        ("robot time / wall time", "%.0f s / %.0f s (replay %.0f s)"
         % (r["robot_s"], r["wall_s"], r["replay_wall_s"])),
        ("updates (TELEMETRY)", "%d, %d samples every %g s of robot time"
         % (r["updates"], r["samples"], r["sample_every_s"])),
        ("RSS after %g min" % (r["warmup_s"] / 60), "%s KiB at the warm-up's end, %s KiB last, "
         "%s-%s KiB, peak %s KiB" % (rss["rss_kib_at_warmup"], rss["rss_kib_last"],
                                     rss["rss_kib_min"], rss["rss_kib_max"],
                                     r["rss_kib_peak"])),
        ("RSS slope", "%s KiB/h over %s h: %s KiB by the fit (limit %s KiB): %s"
         % (_g(rss["slope_kib_per_h"], "%.1f"), _g(rss["span_h"], "%.2f"),
            _g(rss["growth_fit_kib"], "%.1f"), _g(rss["limit_kib"], "%.0f"),
            "flat" if r["checks"]["rss_flat"] else "NOT flat")),
        ("CPU per update", "%s us mean; first / last quarter medians %s / %s us (ratio %s, "
         "limit %.1f); slope %s us/h: %s"
         % (_g(cpu["us_per_update_mean"], "%.1f"), _g(cpu["first_quarter_median_us"], "%.1f"),
            _g(cpu["last_quarter_median_us"], "%.1f"), _g(cpu["ratio"], "%.2f"),
            CPU_FLAT_RATIO, _g(cpu["slope_us_per_update_per_h"], "%.2f"),
            "flat" if r["checks"]["cpu_flat"] else "NOT flat")),
        ("open descriptors", "%s at the warm-up's end, %s last" % (r["fds"]["at_warmup"],
                                                                   r["fds"]["last"])),
        ("klog", "%s bytes, %s records, %s KiB per robot hour: %s"
         % (r["klog"]["bytes"], r["klog"]["records"],
            _g(r["klog_bytes_per_h"] and r["klog_bytes_per_h"] / 1024, "%.0f"),
            "intact" if r["klog"]["ok"] else "; ".join(r["klog"]["problems"]))),
        ("replay of the whole log", "%s: command_digest %s (live %s)%s"
         % ("identical" if r["replay"]["ok"] else "DIFFERS", r["replay"]["command_digest_replay"],
            r["replay"]["command_digest_live"],
            "; differ: " + ", ".join(r["replay"]["files_differ"])
            if r["replay"]["files_differ"] else "")),
        ("mission", "%s rounds, %s food delivered, %s drop-offs (khepd's count)"
         % (r["mission"]["rounds"], r["mission"]["food_delivered"], r["dropoffs"])),
    ]
    return "| soak | %s |\n|---|---|\n%s\n" % (
        "passed" if r["ok"] else "FAILED: " + ", ".join(k for k, v in r["checks"].items()
                                                       if not v),
        "\n".join("| %s | %s |" % row for row in rows))


def write_outputs(out, r, plots):
    with open(os.path.join(out, "samples.csv"), "w") as f:
        f.write("robot_s,wall_s,updates,rss_kib,hwm_kib,cpu_s,fds,klog_bytes\n")
        for s in r["_samples"]:
            f.write("%.3f,%.3f,%d,%d,%s,%.2f,%d,%d\n" % (
                s["robot_s"], s["wall_s"], s["updates"], s["rss_kib"], s["hwm_kib"],
                s["cpu_s"], s["fds"], s["klog_bytes"]))
    report.write_json(os.path.join(out, "soak.json"), r)
    report.write_atomic(os.path.join(out, "soak.md"), markdown(r))
    if plots:
        try:
            import matplotlib
            matplotlib.use("Agg")
            import matplotlib.pyplot as plt
        except ImportError:
            return
        s = r["_samples"]
        w = cpu_windows(s)
        fig, (a, b) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
        a.plot([x["robot_s"] / 3600 for x in s], [x["rss_kib"] for x in s], ".-")
        a.axvline(r["warmup_s"] / 3600, color="grey", ls=":")
        a.set_ylabel("khepd RSS (KiB)")
        b.plot([x["robot_s"] / 3600 for x in w], [x["us_per_update"] for x in w], ".")
        b.set_ylabel("CPU per update (us)")
        b.set_xlabel("robot time (h)")
        fig.tight_layout()
        fig.savefig(os.path.join(out, "soak.png"), dpi=90)
        plt.close(fig)


def main(args, argv, defaults, programs, world_path, times, out):
    """The soak of the parsed args: programs (khepd, khep_sim), times
    (duration_s, every_s, warmup_s), the output folder; all checked by the
    caller. Returns the exit code."""
    khepd, sim = programs
    duration_s, every_s, warmup_s = times
    os.makedirs(out, exist_ok=True)

    def log(text):
        sys.stderr.write("khep-eval: %s\n" % text)
        sys.stderr.flush()

    r = run_soak(args, khepd, sim, world_path, out, duration_s, every_s, warmup_s, log)
    r["command"] = [defaults.get("argv0", "khep-eval")] + list(argv)
    write_outputs(out, r, not args.no_plots)
    print(markdown(r))
    print("khep-eval: soak outputs in %s (soak.json, soak.md, samples.csv%s, run/, replay/)"
          % (out, "" if args.no_plots else ", soak.png"))
    for k, v in r["checks"].items():
        if not v:
            log("soak check failed: %s (see %s/soak.json)" % (k, out))
    if r["exit_code"] != 0:
        log("khepd exited %s (%s/khepd.stderr)" % (r["exit_code"], out))
    return 0 if r["ok"] else 1
