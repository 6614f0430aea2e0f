"""khep-eval command line: run seeded khepd + khep-sim trials, score them,
write report.json, report.md and plots. Exit codes: 0 every seed ran,
1 a seed failed (the report is still written), 2 bad usage or setup
(unknown world or mode, missing program, option khepd does not have)."""

import argparse
import datetime
import json
import os
import re
import shlex
import signal
import subprocess
import sys
import time

from . import load, mapio, metrics, report, runs, soak

MODES = ("dead-reckoning", "baseline-2016", "localise", "map-only", "slam")
EXIT_OK, EXIT_FAILED, EXIT_USAGE = 0, 1, 2


class UsageError(Exception):
    pass


def parse_duration_s(text, option="--duration"):
    m = re.fullmatch(r"\s*([0-9]*\.?[0-9]+)\s*(ms|s|m|min|h)?\s*", text)
    if not m:
        raise UsageError("%s: '%s' is not a duration (examples: 60, 60s, 10m)" % (option, text))
    v = float(m.group(1)) * {"ms": 0.001, "s": 1, None: 1, "m": 60, "min": 60,
                             "h": 3600}[m.group(2)]
    if v <= 0:
        raise UsageError("%s must be > 0" % option)
    return v


def check_kidnap(text):
    """[T, X, Y, TH] of a --kidnap, or [T, None, None, None] for T:random
    (khep-sim draws the place: tools/sim/include/khep/sim/kidnap.hpp)."""
    r = re.fullmatch(r"([0-9.]+):random", text)
    if r:
        try:
            return [float(r.group(1)), None, None, None]
        except ValueError:
            raise UsageError("--kidnap: '%s' holds a bad number" % text) from None
    m = re.fullmatch(r"([0-9.]+):(-?[0-9.]+),(-?[0-9.]+),(-?[0-9.]+)", text)
    if not m:
        raise UsageError("--kidnap: '%s' is not T:X,Y,TH (e.g. 60:0.4,0.6,1.57) or T:random"
                         % text)
    try:
        return [float(g) for g in m.groups()]
    except ValueError:
        raise UsageError("--kidnap: '%s' holds a bad number" % text) from None


def robot_place_problem(world, x_m, y_m):
    """'' when the robot's disc fits at (x, y) in the true map, else why not
    (khep-sim refuses such a kidnap only after the run has started)."""
    g = world.map
    r = world.robot_radius_m
    if g.value_at(x_m, y_m) != metrics.FREE:
        return "(%.3f, %.3f) is not free space in %s" % (x_m, y_m, world.map_path)
    n = int(r / g.resolution_m) + 1
    ix0, iy0 = g.index_at(x_m, y_m)
    for iy in range(iy0 - n, iy0 + n + 1):
        for ix in range(ix0 - n, ix0 + n + 1):
            cx, cy = g.centre(ix, iy)
            # Nearest point of the cell to the centre, for the disc overlap.
            h = g.resolution_m / 2
            dx = max(abs(cx - x_m) - h, 0.0)
            dy = max(abs(cy - y_m) - h, 0.0)
            if dx * dx + dy * dy < r * r and g.get(ix, iy) != metrics.FREE:
                return ("the robot (radius %.0f mm) at (%.3f, %.3f) overlaps a wall of %s"
                        % (1000 * r, x_m, y_m, world.map_path))
    return ""


def build_parser():
    p = argparse.ArgumentParser(
        prog="khep-eval",
        description="Seeded mission trials of khepd against khep-sim, with metrics "
                    "(nest-return error, food per minute, trajectory error, convergence, "
                    "map accuracy, collisions, CPU, link), report.json, report.md and plots.",
        epilog="Example: khep-eval --world iar2016 --mode localise --seeds 10 --duration 5m "
               "--out /tmp/eval-localise. 'khep-eval compare DIR...' puts several reports' "
               "totals in one table; 'khep-eval --soak 8h' runs one long mission and checks "
               "khepd's memory, CPU, log and replay (--soak 8h --help). "
               "Exit codes: 0 all seeds ran, 1 a seed failed "
               "(report still written), 2 bad usage or setup.")
    p.add_argument("--world", required=True, help="world name (iar2016, box, maze) or world file")
    p.add_argument("--mode", required=True, help="|".join(MODES))
    p.add_argument("--seeds", type=int, default=10, help="number of seeds (default 10)")
    p.add_argument("--first-seed", type=int, default=1, help="first seed (default 1)")
    p.add_argument("--duration", required=True, help="simulated time per seed: 300, 300s, 5m")
    p.add_argument("--jobs", "-j", type=int, default=os.cpu_count() or 1,
                   help="seeds run in parallel (default: the core count, %(default)s here)")
    p.add_argument("--out", help="output folder (default eval-WORLD-MODE-DATE-TIME)")
    p.add_argument("--kidnap", action="append", default=[], metavar="T:X,Y,TH",
                   help="teleport the robot at sim time T (repeatable); T:random: to a place "
                        "khep-sim draws from the seed, 0.3 m or more away")
    p.add_argument("--dead-sensor", action="append", type=int, default=[], metavar="K",
                   help="IR sensor K reads 0 (repeatable)")
    p.add_argument("--stuck-sensor", action="append", type=int, default=[], metavar="K",
                   help="IR sensor K reads 1023 (repeatable)")
    p.add_argument("--robot", metavar="FILE|NAME",
                   help="the simulated robot: a robot file or a name in tools/sim/robots "
                        "(nominal, curve2, sloppy, ...; khep-sim --robot, passed by khepd "
                        "--sim-robot); default: the world's robot")
    p.add_argument("--start", choices=("known", "unknown"),
                   help="filter start: known (khepd's default) or unknown (global localisation)")
    p.add_argument("--khepd", help="khepd program (default: the build's)")
    p.add_argument("--khep-sim", help="khep-sim program (default: the build's)")
    p.add_argument("--build", help="build folder holding host/app/khepd and tools/sim/khep-sim")
    p.add_argument("--khepd-arg", action="append", default=[], metavar="ARG",
                   help="extra argument for every khepd run (repeatable)")
    p.add_argument("--wall-limit", help="khepd --wall-limit per seed (default 4 x duration + 120 s)")
    p.add_argument("--time-offset", type=float, default=0.0,
                   help="seconds to add to khepd's mission time to get sim time (default 0: "
                        "mission time is robot time, which is sim time)")
    p.add_argument("--realtime", action="store_true",
                   help="run khepd without --fast: the simulator keeps wall-clock time and never "
                        "waits for khepd, as a robot would not (default: lockstep)")
    p.add_argument("--busy", action="store_true",
                   help="keep the machine busy while the seeds run: one spinning load process "
                        "per core (see --busy-workers)")
    p.add_argument("--busy-workers", type=int, default=os.cpu_count() or 1,
                   help="load processes for --busy (default: the core count, %(default)s here)")
    p.add_argument("--reuse", action="store_true",
                   help="keep seed folders that already hold a finished run (score them again)")
    p.add_argument("--no-plots", action="store_true", help="skip the PNG plots")
    p.add_argument("--progress", choices=("auto", "bar", "plain", "off"), default="auto",
                   help="a bar on a terminal, plain lines otherwise (default auto)")
    return p


def _exe(p):
    return p if p and os.path.isfile(p) and os.access(p, os.X_OK) else None


def resolve_programs(args, defaults):
    """khepd and khep-sim paths, from the options, the build folder or the
    paths CMake wrote into the launcher."""
    searched = []

    def pick(explicit, rel, default_key, env=None):
        if explicit:
            if not _exe(explicit):
                raise UsageError("%s is not an executable file" % explicit)
            return os.path.abspath(explicit)
        cands = []
        if args.build:
            cands.append(os.path.join(args.build, rel))
        if env and os.environ.get(env):
            cands.append(os.environ[env])
        if defaults.get(default_key):
            cands.append(defaults[default_key])
        for b in defaults.get("build_dirs", []):
            cands.append(os.path.join(b, rel))
        for c in cands:
            if _exe(c):
                return os.path.abspath(c)
        searched.extend(cands)
        return None

    khepd = pick(args.khepd, "host/app/khepd", "khepd")
    sim = pick(args.khep_sim, "tools/sim/khep-sim", "khep_sim", "KHEP_SIM")
    if not khepd or not sim:
        raise UsageError("%s not found (looked at: %s); build it (cmake --build BUILD --target "
                         "khepd khep-sim) and pass --build BUILD or --khepd/--khep-sim"
                         % (" and ".join(n for n, v in (("khepd", khepd), ("khep-sim", sim))
                                         if not v), ", ".join(searched) or "nothing"))
    return khepd, sim


def resolve_world(name, source_dir):
    if os.path.isfile(name):
        return os.path.abspath(name)
    wdir = os.path.join(source_dir, "tools", "sim", "worlds")
    p = os.path.join(wdir, name + ".yaml")
    if os.path.isfile(p):
        return p
    known = sorted(f[:-5] for f in os.listdir(wdir) if f.endswith(".yaml")) \
        if os.path.isdir(wdir) else []
    raise UsageError("world '%s': no such file and no %s.yaml in %s (worlds there: %s)"
                     % (name, name, wdir, ", ".join(known) or "none"))


def resolve_robot(name, source_dir):
    """A robot file: the path given, or tools/sim/robots/NAME.yaml."""
    if os.path.isfile(name):
        return os.path.abspath(name)
    rdir = os.path.join(source_dir, "tools", "sim", "robots")
    p = os.path.join(rdir, name + ".yaml")
    if os.path.isfile(p):
        return p
    known = sorted(f[:-5] for f in os.listdir(rdir) if f.endswith(".yaml")) \
        if os.path.isdir(rdir) else []
    raise UsageError("robot '%s': no such file and no %s.yaml in %s (robots there: %s)"
                     % (name, name, rdir, ", ".join(known) or "none"))


def khepd_run_options(khepd):
    """The options 'khepd run --help' lists, and the help text."""
    try:
        r = subprocess.run([khepd, "run", "--help"], capture_output=True, text=True, timeout=20)
    except (OSError, subprocess.TimeoutExpired) as e:
        raise UsageError("cannot run %s run --help: %s" % (khepd, e)) from None
    text = r.stdout + r.stderr
    return set(re.findall(r"(--[a-z][a-z0-9-]*)", text)), text


def git_info(source_dir):
    def git(*a):
        try:
            r = subprocess.run(["git", "-C", source_dir] + list(a), capture_output=True,
                               text=True, timeout=20)
            return r.stdout.strip() if r.returncode == 0 else None
        except (OSError, subprocess.TimeoutExpired):
            return None
    rev = git("rev-parse", "HEAD")
    if rev is None:
        # A tree exported with git archive has no .git; whoever exported it
        # may leave the revision in .git-revision.
        try:
            with open(os.path.join(source_dir, ".git-revision"), encoding="utf-8") as f:
                return {"revision": f.read().strip() or "unknown", "dirty": False,
                        "from": ".git-revision"}
        except OSError:
            return {"revision": "unknown", "dirty": False}
    dirty = git("status", "--porcelain", "--untracked-files=no")
    return {"revision": rev, "dirty": bool(dirty)}


def tail_time(path):
    """Time stamp of the last complete line of a TUM file (progress only)."""
    try:
        with open(path, "rb") as f:
            f.seek(0, os.SEEK_END)
            size = f.tell()
            f.seek(max(0, size - 512))
            chunk = f.read().decode("ascii", "replace")
    except OSError:
        return 0.0
    lines = [ln for ln in chunk.split("\n")[:-1] if ln and not ln.startswith("#")]
    if not lines:
        return 0.0
    try:
        return float(lines[-1].split()[0])
    except (ValueError, IndexError):
        return 0.0


class Progress:
    def __init__(self, style, total_seeds, duration_s):
        if style == "auto":
            style = "bar" if sys.stderr.isatty() else "plain"
        self.style, self.n, self.duration_s = style, total_seeds, duration_s
        self.t0 = time.monotonic()
        self.last = 0.0

    def line(self, text):
        if self.style == "off":
            return
        if self.style == "bar":
            sys.stderr.write("\r\033[K")
        sys.stderr.write("khep-eval: " + text + "\n")
        sys.stderr.flush()

    def update(self, done, running, sim_s):
        if self.style != "bar" or time.monotonic() - self.last < 0.25:
            return
        self.last = time.monotonic()
        total = self.n * self.duration_s
        frac = min(1.0, sim_s / total) if total else 1.0
        wall = time.monotonic() - self.t0
        eta = "%d:%02d" % divmod(int(wall / frac - wall), 60) if frac > 0.02 else "?"
        width = 30
        fill = int(round(frac * width))
        sys.stderr.write("\r\033[K[%s%s] %3d%%  seeds %d/%d done, %d running  sim %.0f/%.0f s"
                         "  wall %d:%02d  eta %s" % ("#" * fill, "-" * (width - fill),
                                                     int(100 * frac), done, self.n, running,
                                                     sim_s, total, *divmod(int(wall), 60), eta))
        sys.stderr.flush()

    def finish(self):
        if self.style == "bar":
            sys.stderr.write("\r\033[K")
            sys.stderr.flush()


class Job:
    def __init__(self, seed, run_dir, cmd):
        self.seed, self.dir, self.cmd = seed, run_dir, cmd
        self.git = None
        self.busy = None  # load processes beside the run (--busy), or None
        self.proc = None
        self.t0 = None
        self.record = None


def _start(job, env, git):
    os.makedirs(job.dir, exist_ok=True)
    out = open(os.path.join(job.dir, "khepd.stdout"), "w")
    err = open(os.path.join(job.dir, "khepd.stderr"), "w")
    job.t0 = time.monotonic()
    job.git = git
    # Own session: a terminal's Ctrl-C reaches only khep-eval, which then
    # stops every khepd (each stops its khep-sim) in order.
    job.proc = subprocess.Popen(job.cmd, stdout=out, stderr=err, stdin=subprocess.DEVNULL,
                                env=env, start_new_session=True)
    out.close()
    err.close()


def _reap(job, block=False):
    if job.record is not None:
        return True
    pid, status, ru = os.wait4(job.proc.pid, 0 if block else os.WNOHANG)
    if pid == 0:
        return False
    code = os.waitstatus_to_exitcode(status)
    job.proc.returncode = code
    # wait4's usage covers khepd and the khep-sim it waited for.
    job.record = {"command": job.cmd, "exit_code": code,
                  "wall_s": time.monotonic() - job.t0,
                  "cpu_user_s": ru.ru_utime, "cpu_sys_s": ru.ru_stime,
                  "cpu_s": ru.ru_utime + ru.ru_stime, "git": job.git, "busy": job.busy}
    with open(os.path.join(job.dir, "eval-run.json"), "w") as f:
        json.dump(job.record, f, indent=2)
    return True


def _stderr_tail(job, n=8):
    try:
        with open(os.path.join(job.dir, "khepd.stderr"), encoding="utf-8", errors="replace") as f:
            lines = [ln.rstrip() for ln in f if ln.strip()]
    except OSError:
        return ""
    return "\n".join("    " + ln for ln in lines[-n:])


def run_jobs(jobs, parallel, env, progress, duration_s, git):
    """Run the jobs, at most `parallel` at once. Returns the first job
    that khepd refused as bad usage (exit 2), or None."""
    pending = list(jobs)
    running = []
    done = 0
    refused = None
    stop = {"sig": None}

    def on_signal(sig, _frame):
        stop["sig"] = sig

    old = {s: signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        while pending or running:
            while pending and len(running) < parallel and not refused and not stop["sig"]:
                j = pending.pop(0)
                _start(j, env, git)
                # The whole command off a terminal (CI logs); the bar keeps it short.
                progress.line("seed %d: %s" % (j.seed, shlex.join(j.cmd)) if progress.style != "bar"
                              else "seed %d started in %s" % (j.seed, j.dir))
                running.append(j)
            if stop["sig"] or refused:
                pending.clear()
                for j in running:
                    if j.proc.returncode is None:
                        os.kill(j.proc.pid, signal.SIGTERM)
                deadline = time.monotonic() + 10
                for j in running:
                    while not _reap(j) and time.monotonic() < deadline:
                        time.sleep(0.05)
                    if j.proc.returncode is None:
                        os.killpg(j.proc.pid, signal.SIGKILL)
                        _reap(j, block=True)
                    # Stopped early: never to be taken for a finished run.
                    j.record["interrupted"] = True
                    with open(os.path.join(j.dir, "eval-run.json"), "w") as f:
                        json.dump(j.record, f, indent=2)
                running.clear()
                break
            for j in list(running):
                if _reap(j):
                    running.remove(j)
                    done += 1
                    r = j.record
                    sim_t = tail_time(os.path.join(j.dir, "sim", "trajectory.tum"))
                    progress.line("seed %d done: exit %d, %.1f s sim in %.1f s wall, %.2f s CPU%s%s"
                                  % (j.seed, r["exit_code"], sim_t, r["wall_s"], r["cpu_s"],
                                     seed_line_extra(j.dir),
                                     "" if r["exit_code"] == 0 else
                                     "\n" + _stderr_tail(j)))
                    if r["exit_code"] == EXIT_USAGE:
                        refused = j
            sim_s = done * duration_s + sum(
                min(duration_s, tail_time(os.path.join(j.dir, "trajectory_host.tum")))
                for j in running)
            progress.update(done, len(running), sim_s)
            time.sleep(0.2)
    finally:
        for s, h in old.items():
            signal.signal(s, h)
        progress.finish()
    if stop["sig"]:
        raise KeyboardInterrupt
    return refused


def seed_line_extra(run_dir):
    """', food 9 (khepd 10: DIFFERS), latency p50/p99/max 310/900/4100 us,
    late 0, missed 0' for a finished seed's progress line ('' when unknown)."""
    out = ""
    try:
        with open(os.path.join(run_dir, "summary.json"), encoding="utf-8") as f:
            summary = json.load(f)
    except (OSError, ValueError):
        summary = {}
    try:
        events = runs.parse_events(os.path.join(run_dir, "sim", "events.log"))
        _n, food = runs.food_from_events(events)
        out += ", food %d" % food
        khepd_food = summary.get("food_delivered")
        if khepd_food is not None and khepd_food != food:
            out += " (khepd counted %d: DIFFERS)" % khepd_food
    except (OSError, metrics.MetricsError):
        pass
    t = summary.get("ticks")
    if isinstance(t, dict) and t.get("latency_us_max") is not None:
        out += (", latency p50/p99/max %s/%s/%s us, late %s, missed %s"
                % (t.get("latency_us_p50"), t.get("latency_us_p99"), t.get("latency_us_max"),
                   t.get("late"), t.get("missed")))
    return out


# report.json's fields that khep-eval compare's tables read, and their types.
COMPARE_FIELDS = [("world", dict), ("mode", str), ("duration_s", (int, float)),
                  ("seeds", list), ("total", dict), ("command_line", str)]


def compare_main(argv):
    """khep-eval compare DIR|report.json ...: the totals of several runs in
    one Markdown table (modes and scenarios side by side)."""
    p = argparse.ArgumentParser(prog="khep-eval compare",
                                description="Totals of several khep-eval reports in one table")
    p.add_argument("reports", nargs="+", help="khep-eval output folders or report.json files")
    p.add_argument("--out", help="also write the table (with the commands) to this file")
    p.add_argument("--table", choices=("totals", "arena", "reloc", "slam"), default="totals",
                   help="totals: every total side by side (default); arena: issue 17's "
                        "columns, one row per arena x robot (tools/eval/arena-table); "
                        "reloc: re-convergence after an unknown start or a kidnap, one row "
                        "per arena x robot x start; slam: issue 19's mapping columns, one "
                        "row per arena x robot x method (tools/eval/slam-table)")
    args = p.parse_args(argv)
    reps = []
    for path in args.reports:
        f = os.path.join(path, "report.json") if os.path.isdir(path) else path
        try:
            with open(f, encoding="utf-8") as fh:
                rep = json.load(fh)
        except (OSError, ValueError) as e:
            print("khep-eval compare: %s: %s" % (f, e), file=sys.stderr)
            return EXIT_USAGE
        # What every table reads: a report khep-eval wrote has them all.
        missing = [k for k, kind in COMPARE_FIELDS
                   if not isinstance(rep, dict) or not isinstance(rep.get(k), kind)]
        if not missing and not isinstance(rep["world"].get("name"), str):
            missing = ["world.name"]
        if missing:
            print("khep-eval compare: %s: not a khep-eval report: field %s missing or of the "
                  "wrong type" % (f, ", ".join(missing)), file=sys.stderr)
            return EXIT_USAGE
        reps.append(rep)
    if args.table == "arena":
        text, notes = report.arena_table(reps)
        if notes:
            text += "\n\n" + "\n".join(notes)
    elif args.table == "reloc":
        text = report.reloc_table(reps)
    elif args.table == "slam":
        text, notes = report.slam_table(reps)
        text += "\n\n" + "\n".join(notes)
    else:
        text = report.compare_table(reps)
    print(text)
    if args.out:
        cmds = "\n".join("    " + r["command_line"] for r in reps)
        revs = sorted({r["git"]["revision"] + (" (dirty)" if r["git"]["dirty"] else "")
                       for r in reps})
        report.write_atomic(args.out, "%s\n\nCommands:\n\n%s\n\nRevision: %s\n"
                            % (text, cmds, ", ".join(revs)))
    return EXIT_OK


def _score_world(run_dir, summary, name, source_dir):
    """The world file of a run: --world if given, else the world khep-sim
    recorded in sim/params.yaml, else summary.json's world name."""
    if name:
        return resolve_world(name, source_dir)
    params = os.path.join(run_dir, "sim", "params.yaml")
    if os.path.exists(params):
        with open(params, encoding="utf-8") as f:
            for line in f:
                if line.startswith("world: "):
                    w = line[len("world: "):].strip()
                    for c in (w, os.path.join(source_dir, w)):
                        if os.path.isfile(c):
                            return os.path.abspath(c)
    if summary.get("world"):
        return resolve_world(summary["world"], source_dir)
    raise UsageError("%s: no world in sim/params.yaml or summary.json; give --world" % run_dir)


def score_main(argv, defaults):
    """khep-eval score RUN_DIR: one finished khepd run folder against the
    simulator's ground truth (the scorer khep-eval's trials use), as lines
    for people and optionally as JSON."""
    p = argparse.ArgumentParser(
        prog="khep-eval score",
        description="Score one khepd run folder (khepd run --sim ... --out DIR) against its "
                    "sim/ ground truth: the true nest error of every drop-off, collisions")
    p.add_argument("run", help="the run folder")
    p.add_argument("--world", help="world name or file (default: the one the run used)")
    p.add_argument("--json", help="also write the metrics to this file")
    args = p.parse_args(argv)
    try:
        summary = {}
        sp = os.path.join(args.run, "summary.json")
        if os.path.exists(sp):
            with open(sp, encoding="utf-8") as f:
                summary = json.load(f)
        world = mapio.World(_score_world(args.run, summary, args.world,
                                         defaults["source_dir"]))
        r = runs.analyse_seed(args.run, world, summary.get("mode") or "localise", {
            "seed": summary.get("seed"), "start": summary.get("start") or "known"})
    except (UsageError, metrics.MetricsError, OSError, ValueError) as e:
        print("khep-eval score: %s" % e, file=sys.stderr)
        return EXIT_USAGE
    for i, d in enumerate(r["dropoff_list"], 1):
        est = d.get("est_nest_error_m")
        est_text = " (estimated %.1f mm)" % (1000 * est) if est is not None else ""
        if d["true_nest_error_m"] is None:
            print("khep-eval: drop-off %d: t %.2f s: no ground truth%s" % (i, d["t_s"], est_text))
        else:
            print("khep-eval: drop-off %d: t %.2f s, TRUE nest distance %.1f mm%s"
                  % (i, d["t_s"], 1000 * d["true_nest_error_m"], est_text))
    known = [d for d in r["dropoff_list"] if d["true_nest_error_m"] is not None]
    if known:
        print("khep-eval: %d of %d drop-offs within 10 cm of the nest centre (true)"
              % (r["dropoffs_within_10cm"], len(known)))
    if r["food_delivered"] is not None:
        khepd_food = r["food_delivered_khepd"]
        print("khep-eval: food delivered (simulator): %d in %d deliveries; khepd counted %s%s"
              % (r["food_delivered"], r["deliveries"],
                 "-" if khepd_food is None else khepd_food,
                 ": DIFFERS" if r["food_count_differs"] else ""))
    if r["latency_us_max"] is not None:
        print("khep-eval: command latency p50 %s us, p99 %s us, max %s us; %s ticks, %s late, "
              "%s missed" % (r["latency_us_p50"], r["latency_us_p99"], r["latency_us_max"],
                             r["ticks"], r["ticks_late"], r["ticks_missed"]))
    if r["collisions"] is not None:
        following = r["collisions_while_following"]
        print("khep-eval: collisions: %d (while following a path: %s)"
              % (r["collisions"], "unknown" if following is None else following))
    for n in r["notes"]:
        print("khep-eval: note: %s" % n)
    if args.json:
        report.write_json(args.json, r)
    return EXIT_OK


def soak_main(argv, defaults):
    """khep-eval --soak T: one long lockstep mission, memory and CPU sampled,
    the log checked and replayed (soak.py)."""
    args = soak.parse_args(argv, MODES)
    try:
        if args.mode not in MODES:
            raise UsageError("--mode: unknown mode '%s' (modes: %s)"
                             % (args.mode, ", ".join(MODES)))
        times = (parse_duration_s(args.soak, "--soak"),
                 parse_duration_s(args.sample_every, "--sample-every"),
                 parse_duration_s(args.warmup, "--warmup"))
        if times[2] >= times[0]:
            raise UsageError("--warmup %s leaves nothing of --soak %s to measure"
                             % (args.warmup, args.soak))
        world_path = resolve_world(args.world, defaults["source_dir"])
        programs = resolve_programs(args, defaults)
        out = os.path.abspath(args.out or "soak-%s-%s" % (
            os.path.splitext(os.path.basename(world_path))[0],
            datetime.datetime.now().strftime("%Y%m%d-%H%M%S")))
        if os.path.exists(os.path.join(out, "run")):
            raise UsageError("%s already exists; choose another --out"
                             % os.path.join(out, "run"))
        return soak.main(args, argv, defaults, programs, world_path, times, out)
    except UsageError as e:
        print("khep-eval: %s" % e, file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print("khep-eval: interrupted; khepd stopped", file=sys.stderr)
        return 130


def _sim_for_reading(defaults, explicit=None, build=None):
    """The khep-sim that reads world and map files for mapio: the one named,
    the build folder's, $KHEP_SIM, or the launcher's."""
    cands = [explicit] if explicit else []
    if build:
        cands.append(os.path.join(build, "tools/sim/khep-sim"))
    cands += [os.environ.get("KHEP_SIM"), defaults.get("khep_sim")]
    cands += [os.path.join(b, "tools/sim/khep-sim") for b in defaults.get("build_dirs", [])]
    for c in cands:
        if _exe(c):
            return os.path.abspath(c)
    return None


def main(argv, defaults):
    mapio.set_program(_sim_for_reading(defaults))
    if argv and argv[0] == "compare":
        return compare_main(argv[1:])
    if argv and argv[0] == "score":
        return score_main(argv[1:], defaults)
    if any(a == "--soak" or a.startswith("--soak=") for a in argv):
        return soak_main(argv, defaults)
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return _main(args, argv, defaults)
    except UsageError as e:
        print("khep-eval: %s" % e, file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print("khep-eval: interrupted; runs stopped", file=sys.stderr)
        return 130


def _main(args, argv, defaults):
    source_dir = defaults["source_dir"]
    if args.mode not in MODES:
        raise UsageError("--mode: unknown mode '%s' (modes: %s)" % (args.mode, ", ".join(MODES)))
    if args.seeds < 1:
        raise UsageError("--seeds must be >= 1")
    if args.jobs < 1:
        raise UsageError("--jobs must be >= 1")
    if args.busy_workers < 1:
        raise UsageError("--busy-workers must be >= 1")
    duration_s = parse_duration_s(args.duration)
    for k in args.kidnap:
        check_kidnap(k)
    for k in args.dead_sensor + args.stuck_sensor:
        if not 0 <= k <= 7:
            raise UsageError("sensor %d: the Khepera II has IR sensors 0..7" % k)
    world_path = resolve_world(args.world, source_dir)
    robot_path = resolve_robot(args.robot, source_dir) if args.robot else None
    if args.khep_sim or args.build:
        mapio.set_program(_sim_for_reading(defaults, args.khep_sim, args.build))
    try:
        # With a robot file khep-sim checks it too, and the world's start
        # against that robot's body.
        world = mapio.World(world_path, robot_path)
    except metrics.MetricsError as e:
        raise UsageError(str(e)) from None
    for k in args.kidnap:
        _t, x, y, _th = check_kidnap(k)
        if x is None:
            continue
        problem = robot_place_problem(world, x, y)
        if problem:
            raise UsageError("--kidnap %s: %s" % (k, problem))
    khepd, sim = resolve_programs(args, defaults)
    caps, _help = khepd_run_options(khepd)

    notes = []
    extra = []
    if "--mode" in caps:
        extra += ["--mode", args.mode]
    elif args.mode == "dead-reckoning":
        notes.append("this khepd has no --mode: it ran its only behaviour (dead reckoning)")
    else:
        raise UsageError("%s has no --mode option yet, so mode '%s' cannot run (only "
                         "dead-reckoning works with this khepd)" % (khepd, args.mode))
    if args.start:
        if "--start" in caps:
            extra += ["--start", args.start]
        elif args.start == "unknown":
            raise UsageError("%s has no --start option: --start unknown cannot run" % khepd)
        else:
            notes.append("this khepd has no --start: it starts at the world's start pose")
    for opt, values in (("--kidnap", args.kidnap), ("--dead-sensor", args.dead_sensor),
                        ("--stuck-sensor", args.stuck_sensor)):
        if values and opt not in caps:
            raise UsageError("%s has no %s option yet (khepd forwards it to khep-sim "
                             "once it has)" % (khepd, opt))
        for v in values:
            extra += [opt, str(v)]
    if robot_path:
        if "--sim-robot" not in caps:
            raise UsageError("%s has no --sim-robot option: --robot cannot run" % khepd)
        extra += ["--sim-robot", robot_path]
    wall = args.wall_limit or "%ds" % int(4 * duration_s + 120)

    out = args.out or "eval-%s-%s-%s" % (world.name, args.mode,
                                         datetime.datetime.now().strftime("%Y%m%d-%H%M%S"))
    out = os.path.abspath(out)
    os.makedirs(out, exist_ok=True)
    seeds = list(range(args.first_seed, args.first_seed + args.seeds))
    jobs, reused = [], []
    for s in seeds:
        d = os.path.join(out, "seed-%d" % s)
        cmd = [khepd, "run", "--sim", world_path] + ([] if args.realtime else ["--fast"]) + [
            "--seed", str(s), "--duration", "%gs" % duration_s, "--out", d, "--status", "off",
            "--wall-limit", wall] + extra + args.khepd_arg
        j = Job(s, d, cmd)
        j.busy = args.busy_workers if args.busy else None
        if os.path.exists(d):
            rec_path = os.path.join(d, "eval-run.json")
            if args.reuse and os.path.exists(rec_path):
                with open(rec_path) as f:
                    j.record = json.load(f)
                if j.record.get("interrupted"):
                    raise UsageError("--reuse: %s holds a run that was stopped early; remove "
                                     "that folder to run the seed again" % d)
                if j.record.get("command") != cmd:
                    raise UsageError("--reuse: %s was run with another command:\n  %s"
                                     % (d, shlex.join(j.record.get("command") or [])))
                if j.record.get("busy") != j.busy:
                    raise UsageError("--reuse: %s was run with %s load processes beside it, this "
                                     "call asks for %s" % (d, j.record.get("busy") or "no",
                                                           j.busy or "none"))
                reused.append(s)
            else:
                raise UsageError("%s already exists; choose another --out%s" % (
                    d, " or pass --reuse" if os.path.exists(rec_path) else ""))
        jobs.append(j)

    env = dict(os.environ, KHEP_SIM=sim)
    progress = Progress(args.progress, len(seeds), duration_s)
    t0 = time.monotonic()
    todo = [j for j in jobs if j.record is None]
    if reused:
        progress.line("reusing seeds %s" % ", ".join(map(str, reused)))
    git_now = git_info(source_dir)
    busy = None
    if args.busy and todo:
        busy = load.Load(args.busy_workers).start()
        progress.line("busy: %d load processes started" % args.busy_workers)
    try:
        refused = run_jobs(todo, args.jobs, env, progress, duration_s, git_now) if todo else None
    finally:
        if busy:
            if busy.running() < args.busy_workers:
                notes.append("--busy: only %d of %d load processes lasted the run"
                             % (busy.running(), args.busy_workers))
            busy.stop()
    if refused:
        raise UsageError("khepd refused the run of seed %d (exit 2):\n%s"
                         % (refused.seed, _stderr_tail(refused)))
    wall_s = time.monotonic() - t0

    results = []
    for j in jobs:
        try:
            r = runs.analyse_seed(j.dir, world, args.mode, {
                "seed": j.seed, "start": args.start or "known",
                "time_offset_s": args.time_offset, "run": j.record, "keep_errors": True})
        except metrics.MetricsError as e:
            r = {k: None for k in runs.SEED_KEYS}
            r.update({"seed": j.seed, "dir": j.dir, "ok": False,
                      "exit_code": (j.record or {}).get("exit_code"),
                      "notes": ["not scored: %s" % e]})
        if not r.get("ok"):
            tail = _stderr_tail(j, 1).strip()
            r["notes"].insert(0, "khepd exited with %s%s (%s/khepd.stderr)" % (
                r.get("exit_code"), ": " + tail if tail else "", j.dir))
        results.append(r)

    rep = {
        "tool": "khep-eval",
        "format": 1,
        "command": [defaults.get("argv0", "khep-eval")] + list(argv),
        "command_line": shlex.join([defaults.get("argv0", "khep-eval")] + list(argv)),
        "cwd": os.getcwd(),
        # The revision the seeds ran at (a --reuse run scores older runs).
        "git": run_git(jobs, git_now),
        "scored_at_git": git_now,
        "date_utc": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"),
        "wall_s": wall_s,
        "world": {"name": world.name, "path": world.path, "map": world.map_path,
                  "start": list(world.start), "nest": list(world.nest),
                  "nest_radius_m": world.nest_radius_m},
        "mode": args.mode,
        "duration_s": duration_s,
        "realtime": args.realtime,
        "busy": {"workers": args.busy_workers} if args.busy else None,
        "robot": {"name": world.robot_name, "file": robot_path} if robot_path else None,
        "scenario": {"start": args.start or "known", "kidnap": args.kidnap,
                     "dead_sensor": args.dead_sensor, "stuck_sensor": args.stuck_sensor},
        "programs": {"khepd": khepd, "khep_sim": sim},
        "thresholds": {"nest_success_m": metrics.NEST_SUCCESS_M,
                       "converged_position_m": metrics.CONVERGED_POS_M,
                       "converged_heading_rad": metrics.CONVERGED_HEADING_RAD,
                       "converged_hold_s": metrics.CONVERGED_HOLD_S,
                       "converged_within_s": metrics.CONVERGED_WITHIN_S},
        "notes": notes,
        "total": runs.total(results),
        "seeds": results,
        "plots": [],
    }
    if not args.no_plots:
        rep["plots"] = make_plots(out, world, results, rep["notes"])
    for r in results:
        if r.get("_errors"):
            write_errors_csv(os.path.join(r["dir"], "errors.csv"), r["_errors"])
    report.write_json(os.path.join(out, "report.json"), rep)
    md = report.markdown(rep)
    report.write_atomic(os.path.join(out, "report.md"), md)
    print(report.table(rep["seeds"], rep["total"]))
    print("khep-eval: report in %s (report.json, report.md%s)"
          % (out, "".join(", " + p for p in rep["plots"])))
    return EXIT_OK if all(r.get("ok") for r in results) else EXIT_FAILED


def run_git(jobs, fallback):
    revs = {}
    for j in jobs:
        g = (j.record or {}).get("git") or fallback
        revs[(g["revision"], g["dirty"])] = g
    if len(revs) == 1:
        return next(iter(revs.values()))
    return {"revision": ",".join(sorted(r for r, _d in revs)),
            "dirty": any(d for _r, d in revs), "mixed": True}


def write_errors_csv(path, errors):
    with open(path, "w") as f:
        f.write("t_s,ex_m,ey_m,eth_rad\n")
        for t, ex, ey, eth in errors:
            f.write("%.3f,%.6f,%.6f,%.6f\n" % (t, ex, ey, eth))


def make_plots(out, world, results, notes):
    try:
        from . import plots
    except ImportError as e:
        notes.append("plots skipped: matplotlib not importable (%s; Debian: apt-get install "
                     "python3-matplotlib)" % e)
        return []
    made = [plots.trajectories(out, world, results), plots.errors_over_time(out, results),
            plots.nest_error(out, results)]
    for r in results:
        if r.get("map") and os.path.exists(os.path.join(r["dir"], "map.yaml")):
            est = mapio.load_map(os.path.join(r["dir"], "map.yaml"))
            made.append(plots.built_map(out, world, r["seed"], est, "map.png"))
            break
    return [m for m in made if m]
