"""The fault table of issue 18: each fault made for real against the built
khepd and khep-sim, and one Markdown row per fault saying what khep did
(exit code, message, wheels) and what was lost, read from the run's own
outputs (exit status, stderr, `khepd log info`, summary.json, the
simulator's folder: its true track says whether the wheels stopped).

Each fault is one function registered with @fault(title): it gets a Ctx
(programs, its own folder, helpers) and returns Row(s), each titled by the
fault's title or a title that starts with it. A fault that cannot be made
with today's tools can be registered with @hook(title, needs): its row says
what it waits for (none is left).

Run time is bounded: every process has a wall limit, and the whole table
takes about five minutes on a 2-core machine, most of it real-time runs
(two of 60 s, three of 25 s); the lockstep runs are faster than real time.
"""

import collections
import json
import math
import os
import re
import resource
import select
import shutil
import signal
import struct
import subprocess
import threading
import time

from . import load, mapio, metrics, runs, soak

Row = collections.namedtuple("Row", "fault did lost")
FAULTS = []  # (name, title, function, kind): kind "fault" or "hook"

# A flooding robot's process is stopped beyond these, to keep the table's
# own machine safe; the row says so when it happens.
RSS_CAP_KIB = 1 << 20
KLOG_CAP_BYTES = 1 << 30
# What a 115200-baud 8N2 line can carry at most (11 bits a byte).
LINE_BYTES_PER_S = 115200 / 11


def fault(title):
    def wrap(fn):
        FAULTS.append((fn.__name__, title, fn, "fault"))
        return fn
    return wrap


def hook(title, needs):
    """A fault whose tools are being built (issue 18): a marked row."""
    def wrap(fn):
        def row(_ctx):
            return [Row(title, "**not measured yet**: needs %s" % needs, "-")]
        FAULTS.append((fn.__name__, title, row, "hook"))
        return fn
    return wrap


class Ctx:
    def __init__(self, khepd, sim, source_dir, out):
        self.khepd, self.sim, self.source_dir, self.out = khepd, sim, source_dir, out
        self.env = dict(os.environ, KHEP_SIM=sim)
        mapio.set_program(sim)  # worlds are read by khep-sim's own loader

    def dir(self, name):
        d = os.path.join(self.out, name)
        shutil.rmtree(d, ignore_errors=True)
        os.makedirs(d)
        return d

    def world(self, name):
        return os.path.join(self.source_dir, "tools", "sim", "worlds", name + ".yaml")

    def start(self, args, d, tag="khepd", preexec=None):
        """khepd ARGS in its own session, stdout and stderr to d/TAG.*."""
        with open(os.path.join(d, tag + ".stdout"), "w") as so, \
                open(os.path.join(d, tag + ".stderr"), "w") as se:
            p = subprocess.Popen([self.khepd] + args, stdout=so, stderr=se,
                                 stdin=subprocess.DEVNULL, env=self.env,
                                 start_new_session=True, preexec_fn=preexec)
        p.t0 = time.monotonic()
        p.dir, p.tag = d, tag
        return p

    def khepd_run(self, args, timeout_s=60):
        return subprocess.run([self.khepd] + args, capture_output=True, text=True,
                              env=self.env, timeout=timeout_s, stdin=subprocess.DEVNULL)


def read(path):
    try:
        with open(path, encoding="utf-8", errors="replace") as f:
            return f.read()
    except OSError:
        return ""


def out_text(p, which):
    return read(os.path.join(p.dir, "%s.%s" % (p.tag, which)))


def message(text, most=3):
    """What khepd said on stderr: its last `most` distinct lines, quoted
    for the table, or that it said nothing."""
    lines = []
    for ln in text.splitlines():
        ln = ln.strip()
        if ln and ln not in lines:
            lines.append(ln)
    return q(" / ".join(lines[-most:])) if lines else "**nothing on stderr**"


def size_text(n):
    return "%.1f MB" % (n / 1e6) if n >= 1e5 else "%d bytes" % n


def not_written(out, names=("summary.json", "summary.txt", "pipeline.txt", "map.yaml")):
    missing = [f for f in names if not os.path.exists(os.path.join(out, f))]
    empty = [f for f in names if f not in missing and not os.path.getsize(os.path.join(out, f))]
    parts = (["not written: " + ", ".join(missing)] if missing else []) + \
        (["**empty**: " + ", ".join(empty)] if empty else [])
    return "; ".join(parts) or "summary, pipeline and map written"


def q(text, limit=240):
    text = text.replace("|", "\\|").replace("`", "'")
    return "`%s`" % (text if len(text) <= limit else text[:limit - 3] + "...")


def exit_text(rc):
    if rc is None:
        return "still running"
    if rc < 0:
        try:
            return "killed by %s" % signal.Signals(-rc).name
        except ValueError:
            return "killed by signal %d" % -rc
    return "exit %d" % rc


def wait_for(pred, timeout_s, step_s=0.02):
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        if pred():
            return True
        time.sleep(step_s)
    return pred()


def children(pid):
    try:
        with open("/proc/%d/task/%d/children" % (pid, pid)) as f:
            return [int(x) for x in f.read().split()]
    except OSError:
        return []


def alive(pid):
    try:
        with open("/proc/%d/stat" % pid) as f:
            return f.read().split(")")[-1].split()[0] != "Z"
    except OSError:
        return False


def log_info(ctx, klog):
    """`khepd log info` as (dict, SET_SPEED frames sent, text)."""
    r = ctx.khepd_run(["log", "info", klog])
    info = soak.parse_log_info(r.stdout)
    m = re.search(r"^\s*SET_SPEED\s+rx\s+\d+\s+tx\s+(\d+)", r.stdout, re.M)
    info["_rc"] = r.returncode
    return info, int(m.group(1)) if m else 0, r.stdout + r.stderr


def wheels(stdout, info):
    """What khepd's own outputs say about the wheels at the end."""
    m = re.search(r"wheels stopped \(([^)]*)\)", stdout)
    if m:
        return "wheels stopped (%s)" % m.group(1)
    if "stop was not confirmed" in stdout:
        return "wheel stop NOT confirmed"
    s = info.get("shutdown")
    return "shutdown in the klog: %s" % s if s else "no shutdown in the klog"


def lost_in_klog(info):
    torn = int((info.get("log_torn_tail_bytes") or "0").split()[0])
    bad = int((info.get("log_corrupt_records") or "0").split()[0])
    size = int(info.get("bytes") or 0)
    parts = []
    if torn:
        parts.append("klog bytes %d-%d (a torn last record, %d bytes)" % (size - torn, size, torn))
    if bad:
        parts.append("%d corrupt klog records" % bad)
    return parts


def watch(p, timeout_s, klog=None):
    """Waits for p (at most timeout_s), following its RSS and the klog's
    size; stops it past the caps. Returns (peak RSS KiB, klog bytes, capped)."""
    peak, size, capped = 0, 0, None
    end = time.monotonic() + timeout_s
    while p.poll() is None and time.monotonic() < end:
        s = soak.proc_sample(p.pid)
        if s:
            peak = max(peak, s["rss_kib"])
        if klog and os.path.exists(klog):
            size = os.path.getsize(klog)
        if peak > RSS_CAP_KIB or size > KLOG_CAP_BYTES:
            capped = "RSS %d MiB, klog %d MB" % (peak >> 10, size // 10 ** 6)
            break
        time.sleep(0.05)
    if p.poll() is None:
        os.killpg(p.pid, signal.SIGKILL)
        p.wait()
        capped = capped or "still running after %.0f s" % timeout_s
    if klog and os.path.exists(klog):
        size = os.path.getsize(klog)
    return peak, size, capped


# --- a robot on a pseudo-terminal that misbehaves ---------------------------

def _pty_robot(ctx, name, chunk, seconds=8):
    """khepd --port on a pty whose other end sends chunk() bytes as fast as
    the pty takes them (chunk None: a silent robot) and reads what khepd
    sends."""
    d = ctx.dir(name)
    master, slave = os.openpty()
    link = os.path.join(d, "robot.pty")
    os.symlink(os.ttyname(slave), link)
    os.set_blocking(master, False)
    stop = threading.Event()
    sent = [0]

    def robot():
        while not stop.is_set():
            data = chunk() if chunk else None
            _r, w, _x = select.select([master], [master] if data else [], [], 0.05)
            try:
                if _r:
                    os.read(master, 65536)
                if data and w:
                    sent[0] += os.write(master, data)
            except (BlockingIOError, OSError):
                time.sleep(0.001)

    t = threading.Thread(target=robot, daemon=True)
    t.start()
    out = os.path.join(d, "run")
    p = ctx.start(["run", "--port", link, "--wall-limit", "%ds" % seconds, "--out", out,
                   "--status", "off"], d)
    peak, size, capped = watch(p, seconds + 20, os.path.join(out, "khepd.klog"))
    wall = time.monotonic() - p.t0
    stop.set()
    t.join()
    os.close(master)
    os.close(slave)
    info, set_speed, _ = log_info(ctx, os.path.join(out, "khepd.klog"))
    did = "%s after %.1f s: %s; RSS peak %.1f MiB, klog %s (%.1f kB/s; the line carries " \
          "at most %.1f kB/s)%s; wheels never driven (%d SET_SPEED sent)" % (
              exit_text(p.returncode), wall, message(out_text(p, "stderr")), peak / 1024,
              size_text(size), size / 1e3 / max(wall, 0.1), LINE_BYTES_PER_S / 1e3,
              "; **stopped by fault-table: %s**" % capped if capped else "", set_speed)
    lost = "nothing (no robot data); the robot sent %s, khepd counted %s bytes skipped" \
        % (size_text(sent[0]), info.get("bytes_skipped", "?"))
    return [Row(name_title(name), did, lost)]


def name_title(name):
    return next(t for n, t, _f, _k in FAULTS if n == name.replace("-", "_"))


@fault("a silent robot (a pty that never answers), 8 s")
def silent_robot(ctx):
    return _pty_robot(ctx, "silent-robot", None)


@fault("a robot flooding the pty with random bytes, 8 s")
def flood_random(ctx):
    return _pty_robot(ctx, "flood-random", lambda: os.urandom(4096))


@fault("a robot flooding the pty with frame markers (0xAA), 8 s")
def flood_markers(ctx):
    block = b"\xaa" * 4096
    return _pty_robot(ctx, "flood-markers", lambda: block)


# --- bad world files --------------------------------------------------------

def _world_variant(ctx, name, edit):
    """A copy of iar2016.yaml changed by edit(text, map_path) -> text; the run
    that khepd makes of it and what it left behind."""
    d = ctx.dir(name)
    src = ctx.world("iar2016")
    map_path = os.path.join(os.path.dirname(src), "maps", "iar2016.yaml")
    text = read(src).replace("map: maps/iar2016.yaml", "map: " + map_path)
    world = os.path.join(d, "world.yaml")
    with open(world, "w") as f:
        f.write(edit(text, d))
    out = os.path.join(d, "run")
    r = ctx.khepd_run(["run", "--sim", world, "--fast", "--duration", "5s", "--out", out,
                       "--status", "off"])
    left = sorted(os.listdir(out)) if os.path.isdir(out) else []
    did = "%s: %s" % (exit_text(r.returncode), message(r.stderr))
    lost = "nothing (no run started, --out %s)" % ("left empty" if not left else
                                                    "holds " + ", ".join(left)) \
        if r.returncode == 2 and "khepd.klog" not in left else \
        "a run was started: --out holds %s" % ", ".join(left)
    return [Row(name_title(name), did, lost)]


@fault("a world whose `map:` is a folder")
def world_map_folder(ctx):
    def edit(text, d):
        os.makedirs(os.path.join(d, "adir"), exist_ok=True)
        return re.sub(r"^map: .*$", "map: " + os.path.join(d, "adir"), text, flags=re.M)
    return _world_variant(ctx, "world-map-folder", edit)


@fault("a world without `map:`")
def world_no_map(ctx):
    return _world_variant(ctx, "world-no-map",
                          lambda t, _d: re.sub(r"^map: .*\n", "", t, flags=re.M))


@fault("a world whose nest is inside a wall")
def world_nest_in_wall(ctx):
    # (0.005, 0.005) is the arena's outer wall (maps/iar2016.pgm).
    return _world_variant(ctx, "world-nest-in-wall", lambda t, _d: re.sub(
        r"^nest: .*$", "nest: {x: 0.005, y: 0.005, radius: 0.10}", t, flags=re.M))


@fault("a world with an unknown key")
def world_unknown_key(ctx):
    return _world_variant(ctx, "world-unknown-key", lambda t, _d: t + "colour: red\n")


# --- damaged klogs ------------------------------------------------------------

KLOG_HEADER_BYTES = 32


def klog_records(data):
    """(offset, size) of each whole record (tests/integration/klog_tool.py)."""
    off, out = KLOG_HEADER_BYTES, []
    while off + 20 <= len(data):
        (length,) = struct.unpack_from("<H", data, off)
        size = 2 + length + 4
        if off + size > len(data):
            break
        out.append((off, size))
        off += size
    return out


def last_telemetry_robot_s(path):
    """Robot time of the last TELEMETRY received in a klog (kind 1, frame
    id 0x10; the record's robot time is the frame's firmware tick, ms)."""
    with open(path, "rb") as f:
        data = f.read()
    last = None
    for off, size in klog_records(data):
        kind, flags, _host_us, robot_ms = struct.unpack_from("<BBQI", data, off + 2)
        payload = data[off + 16:off + size - 4]
        if kind == 1 and flags & 1 and len(payload) > 3 and payload[3] == 0x10:
            last = robot_ms / 1000.0
    return last


_clean_log = {}


def clean_log(ctx):
    """A clean 20 s lockstep run's klog (made once) and its replay's
    telemetry count and export line count."""
    if "path" not in _clean_log:
        d = ctx.dir("klog-clean")
        r = ctx.khepd_run(["run", "--sim", "iar2016", "--fast", "--seed", "2", "--duration",
                           "20s", "--out", os.path.join(d, "run"), "--status", "off"])
        if r.returncode != 0:
            raise RuntimeError("the clean run for the klog faults failed: %s" % message(r.stderr))
        _clean_log["path"] = os.path.join(d, "run", "khepd.klog")
        _clean_log.update(_readers(ctx, _clean_log["path"], os.path.join(d, "replay")))
    return _clean_log


def _readers(ctx, klog, replay_dir):
    """What each klog reader makes of klog: exit codes, messages, counts."""
    info, _s, _t = log_info(ctx, klog)
    rp = ctx.khepd_run(["replay", klog, "--out", replay_dir])
    tel = soak.field(read(os.path.join(replay_dir, "pipeline.txt")), "telemetry")
    ex = ctx.khepd_run(["log", "export", klog, "--tum"])
    rows = sum(1 for ln in ex.stdout.splitlines() if ln and not ln.startswith("#"))
    return {"info": info, "replay_rc": rp.returncode, "replay_err": rp.stderr.strip(),
            "telemetry": int(tel) if tel and tel.isdigit() else None,
            "export_rc": ex.returncode, "export_err": ex.stderr.strip(), "export_rows": rows}


def _damaged(ctx, name, damage):
    """damage(bytearray of the clean log, records) -> (bytes, what was done)."""
    clean = clean_log(ctx)
    d = ctx.dir(name)
    with open(clean["path"], "rb") as f:
        data = bytearray(f.read())
    bad, how = damage(data, klog_records(data))
    klog = os.path.join(d, "damaged.klog")
    with open(klog, "wb") as f:
        f.write(bad)
    r = _readers(ctx, klog, os.path.join(d, "replay"))
    i = r["info"]

    def said(rc, err):
        # The damage report and the exit-status note, when there are both.
        return "%s, %s" % (exit_text(rc), message(err, 2) if err else "**silent**")
    did = "%s. log info: torn tail %s bytes, %s corrupt records; replay: %s; export --tum: %s" % (
        how, i.get("log_torn_tail_bytes", "?"), i.get("log_corrupt_records", "?"),
        said(r["replay_rc"], r["replay_err"]), said(r["export_rc"], r["export_err"]))
    lost = lost_in_klog(i) or ["nothing the reader saw"]
    if r["telemetry"] is not None and clean["telemetry"] is not None:
        lost.append("replay lost %d of %d telemetry" % (clean["telemetry"] - r["telemetry"],
                                                    clean["telemetry"])
                    if r["telemetry"] <= clean["telemetry"] else
                    "replay: %d telemetry more than the clean log's %d"
                    % (r["telemetry"] - clean["telemetry"], clean["telemetry"]))
    lost.append("export lost %d of %d poses" % (clean["export_rows"] - r["export_rows"],
                                            clean["export_rows"])
                if r["export_rows"] <= clean["export_rows"] else
                "export: %d poses more" % (r["export_rows"] - clean["export_rows"]))
    return [Row(name_title(name), did, "; ".join(lost))]


@fault("a klog cut inside its last record (as by a crash)")
def klog_torn_tail(ctx):
    def damage(data, recs):
        off, size = recs[-1]
        return data[:off + size // 2], "cut at byte %d of %d" % (off + size // 2, len(data))
    return _damaged(ctx, "klog-torn-tail", damage)


@fault("a klog whose last record claims a bad length")
def klog_bad_last_length(ctx):
    def damage(data, recs):
        off, _size = recs[-1]
        struct.pack_into("<H", data, off, 0xFFFF)
        return data, "length of the last record (byte %d) set to 65535" % off
    return _damaged(ctx, "klog-bad-last-length", damage)


@fault("a klog with one bit flipped in a middle record")
def klog_bit_flip(ctx):
    def damage(data, recs):
        off, size = recs[len(recs) // 2]
        data[off + size // 2] ^= 0x10
        return data, "bit 4 of byte %d flipped (record %d of %d)" % (off + size // 2,
                                                                     len(recs) // 2, len(recs))
    return _damaged(ctx, "klog-bit-flip", damage)


@fault("two klogs concatenated, a bit flipped in the second")
def klog_concatenated(ctx):
    def damage(data, recs):
        second = bytearray(data)
        off, size = recs[len(recs) // 2]
        second[off + size // 2] ^= 0x01
        return data + second, "the log twice (%d + %d bytes), bit 0 of byte %d flipped" % (
            len(data), len(second), len(data) + off + size // 2)
    return _damaged(ctx, "klog-concatenated", damage)


# --- processes that die -------------------------------------------------------

def _sim_run(ctx, name, fast, extra=()):
    """khepd run --sim iar2016 started; returns (proc, out dir, sim pid)
    once the session is up."""
    d = ctx.dir(name)
    out = os.path.join(d, "run")
    args = ["run", "--sim", "iar2016", "--seed", "1", "--duration", "10m", "--out", out,
            "--status", "plain", "--wall-limit", "60s"] + (["--fast"] if fast else []) \
        + list(extra)
    p = ctx.start(args, d)
    up = wait_for(lambda: "session up" in out_text(p, "stdout") or p.poll() is not None, 20)
    sims = children(p.pid)
    if not up or p.poll() is not None or not sims:
        os.killpg(p.pid, signal.SIGKILL)
        p.wait()
        raise RuntimeError("%s: khepd did not come up: %s" % (name,
                                                             message(out_text(p, "stderr"))))
    return p, out, sims[0]


@fault("khepd killed with SIGKILL (real time, khep-sim its child)")
def kill_khepd(ctx):
    p, out, sim = _sim_run(ctx, "kill-khepd", fast=False)
    time.sleep(3)
    os.kill(p.pid, signal.SIGKILL)
    t = time.monotonic()
    p.wait()
    gone = wait_for(lambda: not alive(sim), 5)
    sim_ms = (time.monotonic() - t) * 1000
    if not gone:
        os.kill(sim, signal.SIGKILL)
    info, _s, _t = log_info(ctx, os.path.join(out, "khepd.klog"))
    did = "%s; khep-sim (pid %d) %s; wheels: khepd cannot stop them (the firmware's link " \
          "watchdog does: next row)" % (
              exit_text(p.returncode), sim,
              "ended %.0f ms later" % sim_ms if gone else
              "**still running 5 s later** (killed by fault-table)")
    lost = lost_in_klog(info) or ["no klog record torn"]
    lost.append("klog reads back %s records to robot time %s s" % (info.get("records"),
                                                                   info.get("duration_robot_s")))
    lost.append(not_written(out))
    return [Row(name_title("kill_khepd"), did, "; ".join(lost))]


WHEEL_BASE_M = 0.053


def standstill_after(truth_path, t0_s):
    """Sim time from t0_s until the wheels, from the simulator's true
    track, stay below 1 mm/s for good; None if they never do."""
    rows = [list(map(float, ln.split())) for ln in read(truth_path).splitlines()
            if ln and not ln.startswith("#")]
    still = None
    for a, b in zip(rows, rows[1:]):
        dt = b[0] - a[0]
        if dt <= 0 or b[0] <= t0_s:
            continue
        v = ((b[1] - a[1]) ** 2 + (b[2] - a[2]) ** 2) ** 0.5 / dt
        th = [2 * math.atan2(r[6], r[7]) for r in (a, b)]
        w = ((th[1] - th[0] + math.pi) % (2 * math.pi) - math.pi) / dt
        wheel = max(abs(v - w * WHEEL_BASE_M / 2), abs(v + w * WHEEL_BASE_M / 2))
        if wheel >= 0.001:
            still = None
        elif still is None:
            still = a[0]
    return None if still is None else still - t0_s


@fault("khepd killed with SIGKILL while driving (khep-sim on a port, real time)")
def kill_khepd_driving(ctx):
    d = ctx.dir("kill-khepd-driving")
    link, simdir = os.path.join(d, "robot.pty"), os.path.join(d, "sim")
    with open(os.path.join(d, "khep-sim.log"), "w") as lg:
        sim = subprocess.Popen([ctx.sim, "--world", ctx.world("iar2016"), "--link", link,
                                "--out", simdir, "--duration", "60"], stdout=lg,
                               stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                               start_new_session=True)
    try:
        if not wait_for(lambda: os.path.exists(link), 10):
            raise RuntimeError("khep-sim did not make %s" % link)
        with open(os.path.join(d, "drive.yaml"), "w") as f:
            f.write("drive: {mode: wander, cruise: 10, turn: 8}\n")
        out = os.path.join(d, "run")
        p = ctx.start(["run", "--port", link, "--config", os.path.join(d, "drive.yaml"),
                       "--out", out, "--status", "plain", "--wall-limit", "30s"], d)
        if not wait_for(lambda: "session up" in out_text(p, "stdout"), 10):
            raise RuntimeError("no session: %s" % message(out_text(p, "stderr")))
        time.sleep(3)
        os.kill(p.pid, signal.SIGKILL)
        p.wait()
        time.sleep(1.5)
    finally:
        if sim.poll() is None:
            sim.send_signal(signal.SIGTERM)
        try:
            sim.wait(10)
        except subprocess.TimeoutExpired:
            sim.kill()
            sim.wait()
    info, _s, _t = log_info(ctx, os.path.join(out, "khepd.klog"))
    t_last = last_telemetry_robot_s(os.path.join(out, "khepd.klog")) or 0.0
    still = standstill_after(os.path.join(simdir, "trajectory.tum"), t_last)
    did = "%s; wheels stopped by the firmware's link watchdog: standstill (< 1 mm/s, the " \
          "simulator's true track) %s after the last telemetry khepd logged (robot time " \
          "%.3f s)" % (exit_text(p.returncode), "**never**" if still is None else
                       "%.0f ms" % (1000 * still), t_last)
    lost = lost_in_klog(info) or ["no klog record torn"]
    lost.append(not_written(out))
    return [Row(name_title("kill_khepd_driving"), did, "; ".join(lost))]


@fault("khep-sim killed with SIGKILL (real time)")
def kill_sim(ctx):
    p, out, sim = _sim_run(ctx, "kill-sim", fast=False)
    time.sleep(2)
    os.kill(sim, signal.SIGKILL)
    t = time.monotonic()
    if not wait_for(lambda: p.poll() is not None, 15):
        os.killpg(p.pid, signal.SIGKILL)
        p.wait()
    ms = (time.monotonic() - t) * 1000
    info, _s, _t = log_info(ctx, os.path.join(out, "khepd.klog"))
    did = "%s %.0f ms after the kill: %s; %s" % (
        exit_text(p.returncode), ms, message(out_text(p, "stderr")),
        wheels(out_text(p, "stdout"), info))
    lost = lost_in_klog(info) or ["nothing: klog intact"]
    lost.append(not_written(out))
    return [Row(name_title("kill_sim"), did, "; ".join(lost))]


@fault("SIGINT to khepd mid-run (lockstep)")
def sigint(ctx):
    p, out, _sim = _sim_run(ctx, "sigint", fast=True)
    time.sleep(2)
    os.kill(p.pid, signal.SIGINT)
    t = time.monotonic()
    if not wait_for(lambda: p.poll() is not None, 15):
        os.killpg(p.pid, signal.SIGKILL)
        p.wait()
    ms = (time.monotonic() - t) * 1000
    info, _s, _t = log_info(ctx, os.path.join(out, "khepd.klog"))
    did = "%s %.0f ms after SIGINT; %s; log info shutdown: %s" % (
        exit_text(p.returncode), ms, wheels(out_text(p, "stdout"), info), info.get("shutdown"))
    lost = lost_in_klog(info) or ["nothing: klog intact"]
    lost.append(not_written(out))
    return [Row(name_title("sigint"), did, "; ".join(lost))]


# --- files that cannot grow ---------------------------------------------------

FSIZE_LIMIT_BYTES = 512 * 1024


@fault("a file-size limit (`ulimit -f` 512 KiB) on khepd and its khep-sim, lockstep")
def file_size_limit(ctx):
    d = ctx.dir("ulimit-f")
    out = os.path.join(d, "run")

    def limit():
        resource.setrlimit(resource.RLIMIT_FSIZE, (FSIZE_LIMIT_BYTES, FSIZE_LIMIT_BYTES))

    p = ctx.start(["run", "--sim", "iar2016", "--fast", "--seed", "1", "--duration", "3m",
                   "--out", out, "--status", "off", "--wall-limit", "60s"], d, preexec=limit)
    watch(p, 90)
    klog = os.path.join(out, "khepd.klog")
    info, _s, _t = log_info(ctx, klog)
    full = sorted(f for f in os.listdir(out) if os.path.isfile(os.path.join(out, f)) and
                  os.path.getsize(os.path.join(out, f)) >= FSIZE_LIMIT_BYTES)
    did = "%s: %s; %s" % (exit_text(p.returncode), message(out_text(p, "stderr")),
                          wheels(out_text(p, "stdout"), info))
    lost = lost_in_klog(info)
    lost.append("klog ends at byte %s, robot time %s s of 180 s" % (info.get("bytes"),
                                                                     info.get("duration_robot_s")))
    lost.append("files at the limit: %s" % (", ".join(full) or "none"))
    lost.append(not_written(out))
    return [Row(name_title("file_size_limit"), did, "; ".join(lost))]


# --- real time --------------------------------------------------------------------

# Each real-time run is this long (so the real-time rows take about 2 min of
# the table's wall time).
REALTIME_S = 60
_runs = {}


def _mission(ctx, tag, fast, seconds, extra=(), busy=0, wall_limit_s=None):
    """khepd run --sim iar2016 --seed 1 (made once per tag, so rows can share
    a run): (exit code, wall s, out dir, runs.analyse_seed of it with the
    pose errors, the CompletedProcess)."""
    if tag not in _runs:
        d = os.path.join(ctx.out, "runs")
        os.makedirs(d, exist_ok=True)
        out = os.path.join(d, tag)
        shutil.rmtree(out, ignore_errors=True)
        limit_s = wall_limit_s or seconds + 60
        args = ["run", "--sim", "iar2016", "--seed", "1", "--duration", "%ds" % seconds,
                "--out", out, "--status", "off", "--wall-limit", "%ds" % limit_s] + \
            (["--fast"] if fast else []) + list(extra)
        t = time.monotonic()
        with load.Load(busy) as _l:
            r = ctx.khepd_run(args, timeout_s=limit_s + 30)
        with open(os.path.join(d, tag + ".stdout"), "w") as f:
            f.write(r.stdout)
        with open(os.path.join(d, tag + ".stderr"), "w") as f:
            f.write(r.stderr)
        world = mapio.World(ctx.world("iar2016"))
        a = runs.analyse_seed(out, world, "localise",
                              {"seed": 1, "start": "known", "keep_errors": True})
        _runs[tag] = (r.returncode, time.monotonic() - t, out, a, r)
    return _runs[tag]


def _score(ctx, a):
    s = soak.field(read(os.path.join(a["dir"], "summary.txt")), "command_digest")
    link = a.get("link") or {}
    return "%d drop-offs, worst true nest error %s mm, %s collisions, RTT median %s ms, " \
        "digest %s" % (a["dropoffs"] or 0, "-" if a["nest_error_max_m"] is None else
                       "%.1f" % (1000 * a["nest_error_max_m"]), a["collisions"],
                       link.get("rtt_ms_median", "-"), s)


def _latency(a):
    def us(k):
        v = a.get("latency_us_" + k)
        return "-" if v is None else "%d" % v
    return "command latency p50 / p99 / max %s / %s / %s us, %s ticks, %s late (> 20 ms), " \
        "%s missed" % (us("p50"), us("p99"), us("max"), a.get("ticks"), a.get("ticks_late"),
                       a.get("ticks_missed"))


@fault("real time (no `--fast`) beside lockstep, iar2016 seed 1, 60 s")
def realtime(ctx):
    res = {}
    for tag, fast in (("lockstep-60s", True), ("realtime-idle", False)):
        rc, _w, _o, a, _r = _mission(ctx, tag, fast, REALTIME_S)
        res[tag] = "%s; %s" % (exit_text(rc), _score(ctx, a))
    did = "real time: %s. Lockstep: %s" % (res["realtime-idle"], res["lockstep-60s"])
    return [Row(name_title("realtime"), did, "nothing measured as lost (the latency: next row)")]


@fault("real time: command latency, idle and both cores busy, iar2016 seed 1, 60 s each")
def realtime_latency(ctx):
    rows = []
    for tag, busy in (("realtime-idle", 0), ("realtime-busy", os.cpu_count() or 1)):
        rc, _w, _o, a, _r = _mission(ctx, tag, False, REALTIME_S, busy=busy)
        rows.append("%s: %s; %s; %s" % (
            "busy (%d spinning load processes, as khep-eval --busy)" % busy if busy else "idle",
            exit_text(rc), _latency(a), _score(ctx, a)))
    return [Row(name_title("realtime_latency"), ". ".join(rows),
                "nothing measured as lost (a late tick drives one more 20 ms period on the "
                "previous command)")]


# --- the link misbehaves (khep-sim --link-faults) ----------------------------------

LINK_S = 90  # lockstep runs: past the first drop-off (about 72 s) of seed 1
LINK_COUNTS = ("crc_errors", "drops", "garbage_bytes", "silences", "silence_stops", "resyncs",
               "reopens", "sessions")
SIM_COUNTS = ("dropped_bytes", "flipped_bits", "garbage_bytes", "overwritten_bytes",
              "silenced_bytes", "unplugged_bytes", "framing_errors", "replugs")


def wheel_speeds(truth_path):
    """[(t_s, fastest wheel m/s)] from the simulator's true track."""
    rows = [list(map(float, ln.split())) for ln in read(truth_path).splitlines()
            if ln and not ln.startswith("#")]
    out = []
    for a, b in zip(rows, rows[1:]):
        dt = b[0] - a[0]
        if dt <= 0:
            continue
        v = ((b[1] - a[1]) ** 2 + (b[2] - a[2]) ** 2) ** 0.5 / dt
        th = [2 * math.atan2(r[6], r[7]) for r in (a, b)]
        w = ((th[1] - th[0] + math.pi) % (2 * math.pi) - math.pi) / dt
        out.append((a[0], max(abs(v - w * WHEEL_BASE_M / 2), abs(v + w * WHEEL_BASE_M / 2))))
    return out


def _still_in(speeds, t0_s, t1_s):
    """How the wheels went in [t0_s, t1_s): ms to the first standstill, and
    whether they stayed still to t1_s."""
    inside = [(t, v) for t, v in speeds if t0_s <= t < t1_s]
    if not inside:
        return "**no true track** in %.1f-%.1f s" % (t0_s, t1_s)
    if inside[-1][1] >= 0.001:
        return "**the wheels were turning at its end** (true track, %.1f-%.1f s)" % (t0_s, t1_s)
    moving = [t for t, v in inside if v >= 0.001]
    # The first sample of the standstill that lasts to the window's end.
    still = next((t for t, _v in inside if t > moving[-1]), t0_s) if moving else t0_s
    return "wheels still (true track, < 1 mm/s) from %.0f ms after it began to its end" % (
        1000 * (still - t0_s))


def _pose(a, t0_s, t1_s=None):
    """Position error of the estimate against the truth (mm): (max in
    [t0_s, t1_s), last)."""
    errs = [math.hypot(ex, ey) for t, ex, ey, _e in a.get("_errors") or []
            if t >= t0_s and (t1_s is None or t < t1_s)]
    return (1000 * max(errs), 1000 * errs[-1]) if errs else (None, None)


def summary(out):
    """out/summary.json as a dict ({} if missing or unreadable)."""
    try:
        return json.loads(read(os.path.join(out, "summary.json")) or "{}")
    except ValueError:
        return {}


def _mm(v):
    return "-" if v is None else "%.0f" % v


def _link_row(ctx, name, spec, fault_s=None, fast=True, seconds=LINK_S, wall_limit_s=None):
    """khepd run --sim iar2016 --link-faults SPEC; fault_s (from, to) is the
    fault's window in sim time (None: all along)."""
    rc, wall, out, a, r = _mission(ctx, name, fast, seconds, ["--link-faults", spec],
                                   wall_limit_s=wall_limit_s)
    clean = _mission(ctx, "lockstep-%ds" % seconds if fast else "realtime-%ds" % seconds,
                     fast, seconds)[3]
    link = a.get("link") or {}
    ends = [kv for _t, k, kv in runs.parse_events(os.path.join(out, "sim", "events.log"))
            if k == "end"] if os.path.exists(os.path.join(out, "sim", "events.log")) else []
    made = ", ".join("%s %s" % (k, ends[-1][k]) for k in SIM_COUNTS
                     if ends and ends[-1].get(k, "0") != "0") or "nothing counted"
    counted = ", ".join("%s %s" % (k, link.get(k)) for k in LINK_COUNTS if k in link) or \
        "no summary.json"
    told = [ln for ln in r.stdout.splitlines() if ln.startswith("khepd: session down") or
            "after a gap" in ln]
    parts = ["`--link-faults %s`, %s: %s after %.1f s: %s%s" % (
        spec, "lockstep" if fast else "real time", exit_text(rc), wall, message(r.stderr),
        "; on stdout %s" % message("\n".join(told)) if told else ""),
        "khep-sim made: %s" % made, "khepd counted: %s" % counted]
    speeds = wheel_speeds(os.path.join(out, "sim", "trajectory.tum"))
    if fault_s:
        parts.append(_still_in(speeds, fault_s[0], fault_s[1]))
        after = [t for t, v in speeds if t >= fault_s[1] and v >= 0.001]
        follow = [iv for iv in summary(out).get("following_s") or [] if iv[1] > fault_s[1]]
        parts.append("mission after it: %s" % (
            "driving again %.1f s after it ended%s" % (after[0] - fault_s[1],
                                                       ", following a path" if follow else "")
            if after else "**the robot never moved again**"))
        b_max, _b = _pose(a, 0, fault_s[0])
        f_max, f_last = _pose(a, fault_s[1])
        c_max, c_last = _pose(clean, fault_s[1])
        parts.append("pose error (estimate vs truth) max %s mm before, max %s mm after, %s mm "
                     "at the end (same run without the fault: %s, %s mm)" % (
                         _mm(b_max), _mm(f_max), _mm(f_last), _mm(c_max), _mm(c_last)))
    else:
        f_max, f_last = _pose(a, 0)
        c_max, c_last = _pose(clean, 0)
        parts.append("mission: %d drop-offs, worst true nest error %s mm, %s collisions "
                     "(without the fault: %d, %s mm, %s)" % (
                         a["dropoffs"] or 0, _mm(a["nest_error_max_m"] and
                                                1000 * a["nest_error_max_m"]),
                         a["collisions"], clean["dropoffs"] or 0,
                         _mm(clean["nest_error_max_m"] and 1000 * clean["nest_error_max_m"]),
                         clean["collisions"]))
        parts.append("pose error max %s mm, %s mm at the end (without the fault: %s, %s mm)" % (
            _mm(f_max), _mm(f_last), _mm(c_max), _mm(c_last)))
    info, _s, _t = log_info(ctx, os.path.join(out, "khepd.klog"))
    lost = ["frames the link lost or spoiled: %s lost by sequence number, %s rejected for "
            "their CRC (never acted on)" % (link.get("drops", "?"), link.get("crc_errors", "?"))]
    lost += lost_in_klog(info) or ["klog intact"]
    lost.append(not_written(out))
    return [Row(name_title(name), "; ".join(parts), "; ".join(lost))]


@fault("link: bytes dropped (each byte lost with p 0.001), iar2016 seed 1, 90 s")
def link_drops(ctx):
    return _link_row(ctx, "link_drops", "drop=0.001")


@fault("link: bit flips (each bit with p 1e-4), iar2016 seed 1, 90 s")
def link_bit_flips(ctx):
    return _link_row(ctx, "link_bit_flips", "flip=1e-4")


@fault("link: bursts of garbage (64 random bytes every 5 s), iar2016 seed 1, 90 s")
def link_garbage(ctx):
    return _link_row(ctx, "link_garbage", "garbage=64B/5s")


@fault("link: the robot silent for 3 s (at 8 s), real time, 25 s")
def link_silence(ctx):
    return _link_row(ctx, "link_silence", "silent=3s@8s", (8.0, 11.0), fast=False, seconds=25)


@fault("link: unplug and replug (pty gone for 2 s at 8 s), real time, 25 s")
def link_replug(ctx):
    return _link_row(ctx, "link_replug", "replug=2s@8s", (8.0, 10.0), fast=False, seconds=25)


@fault("link: baud mismatch (robot at 57600, pty at 115200), 10 s wall limit")
def link_baud(ctx):
    return _link_row(ctx, "link_baud", "baud=57600", wall_limit_s=10)


# --- the output disk fills ------------------------------------------------------------

TMPFS_BYTES = 256 * 1024
TMPFS_TITLE = "output disk fills: a real 256 KiB tmpfs as --out, real time"


def _disk_row(ctx, title, out, logs, seconds, how):
    """A real-time mission into out (on a full device) whose stdout and
    stderr go to logs (elsewhere): in real time the simulator runs on after
    khepd's wheel stop, so its true track shows whether the wheels stopped."""
    p = ctx.start(["run", "--sim", "iar2016", "--seed", "1", "--duration", "%ds" % seconds,
                   "--out", out, "--status", "off", "--wall-limit", "%ds" % (seconds + 30)], logs,
                 tag=os.path.basename(os.path.dirname(out)) + "-" + os.path.basename(out))
    watch(p, seconds + 60)
    info, _s, _t = log_info(ctx, os.path.join(out, "khepd.klog"))
    said = out_text(p, "stdout") + out_text(p, "stderr")
    fail = summary(out).get("failure")
    speeds = wheel_speeds(os.path.join(out, "sim", "trajectory.tum"))
    moving = [t for t, v in speeds if v >= 0.001]
    t_last = last_telemetry_robot_s(os.path.join(out, "khepd.klog")) or 0.0
    if not speeds or not moving:
        truth = "the true track: %s" % ("missing" if not speeds else "the robot never moved")
    elif speeds[-1][0] + 0.01 < t_last:
        truth = "**the true track (on the same full disk) is cut at %.2f s**, before the last " \
            "telemetry logged (%.2f s)" % (speeds[-1][0] + 0.01, t_last)
    elif moving[-1] == speeds[-1][0]:
        # khepd ends its simulator as it exits, tens of ms after the stop.
        truth = "the true track ends %.0f ms after the last telemetry logged, too soon to show " \
            "the stop" % (1000 * (speeds[-1][0] + 0.01 - t_last))
    else:
        truth = "the true track still from %.2f s to its end at %.2f s" % (moving[-1],
                                                                           speeds[-1][0])
    err = out_text(p, "stderr")
    first = next((ln for ln in err.splitlines() if "run stopped" in ln), "")
    failed = []
    for f in re.findall(r"(\S+): write failed", err):
        if os.path.basename(f) not in failed:
            failed.append(os.path.basename(f))
    did = "%s; %s: %s; write failures named: %s; %s; %s; summary.json failure: %s" % (
        how, exit_text(p.returncode), q(first) if first else message(err),
        ", ".join(failed) or "**none**", wheels(said, info), truth, q(fail) if fail else
        "**none** (summary.json %s)" % ("written" if summary(out) else "not written"))
    lost = lost_in_klog(info)
    lost.append("klog ends at byte %s, robot time %s s of %d s" % (
        info.get("bytes"), info.get("duration_robot_s"), seconds))
    lost.append(not_written(out))
    empty = sorted(os.path.relpath(os.path.join(dp, f), out) for dp, _d, fs in os.walk(out)
                   for f in fs if not os.path.islink(os.path.join(dp, f)) and
                   not os.path.getsize(os.path.join(dp, f)) and f not in ("summary.txt",
                                                                           "pipeline.txt"))
    if empty:
        lost.append("**empty**: " + ", ".join(empty))
    return Row(title, did, "; ".join(lost))


@fault("output disk fills")
def disk_full(ctx):
    d = ctx.dir("disk-full")
    rows = []
    mnt = os.path.join(d, "tmpfs")
    os.makedirs(mnt)
    m = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=%d" % TMPFS_BYTES, "khep-fault-table",
                        mnt], capture_output=True, text=True) if os.geteuid() == 0 else None
    if m is not None and m.returncode == 0:
        try:
            rows.append(_disk_row(ctx, TMPFS_TITLE, os.path.join(mnt, "run"), d, 60,
                                  "--out on a %d KiB tmpfs, 60 s mission" % (TMPFS_BYTES >> 10)))
        finally:
            # The copy keeps the outputs readable after the unmount.
            shutil.copytree(mnt, os.path.join(d, "tmpfs-copy"), dirs_exist_ok=True)
            subprocess.run(["umount", mnt], capture_output=True)
    else:
        rows.append(Row(TMPFS_TITLE, "**not made**: a tmpfs needs root and mount "
                        "(%s); the `ulimit -f` row stands in" % (
                            "not root" if m is None else m.stderr.strip()), "-"))
    out = os.path.join(d, "dev-full")
    os.makedirs(out)
    os.symlink("/dev/full", os.path.join(out, "trajectory_estimate.tum"))
    rows.append(_disk_row(ctx, "output disk fills: /dev/full under an output's name, real time",
                          out, d, 20, "trajectory_estimate.tum -> /dev/full "
                          "(written along the way), 20 s mission"))
    return rows


# --- khepd killed, then resumed ------------------------------------------------------

RESUME_MORE_S = 90


@fault("khepd killed with SIGKILL after its first drop-off, then `khepd run --resume`, lockstep")
def resume(ctx):
    d = ctx.dir("resume")
    out = os.path.join(d, "run")
    p = ctx.start(["run", "--sim", "iar2016", "--fast", "--seed", "1", "--duration", "30m",
                   "--out", out, "--status", "plain", "--wall-limit", "120s"], d)
    fed = wait_for(lambda: re.search(r" food [1-9][0-9]* ", out_text(p, "stdout")) or
                   p.poll() is not None, 90)
    if not fed or p.poll() is not None:
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGKILL)
        p.wait()
        raise RuntimeError("no food delivered in 90 s: %s" % message(out_text(p, "stderr")))
    os.kill(p.pid, signal.SIGKILL)
    p.wait()
    wait_for(lambda: " end " in read(os.path.join(out, "sim", "events.log")), 5)
    killed = os.path.join(d, "killed")
    shutil.copy(os.path.join(out, "khepd.klog"), os.path.join(d, "killed.klog"))
    ctx.khepd_run(["replay", os.path.join(d, "killed.klog"), "--out", killed, "--quiet"])
    pipe0 = read(os.path.join(killed, "pipeline.txt"))
    t0_ms = int(soak.field(pipe0, "mission_time_ms") or 0)
    drops0 = [ln for ln in pipe0.splitlines() if ln.startswith("drop_off:")]
    until_s = t0_ms // 1000 + RESUME_MORE_S
    r = ctx.khepd_run(["run", "--resume", out, "--sim", "--fast", "--duration", "%ds" % until_s,
                       "--status", "off"], timeout_s=120)
    pipe1 = read(os.path.join(out, "pipeline.txt"))
    drops1 = [ln for ln in pipe1.splitlines() if ln.startswith("drop_off:")]
    line = next((ln for ln in r.stdout.splitlines() if ln.startswith("khepd: resuming")), "")
    rp = ctx.khepd_run(["replay", os.path.join(out, "khepd.klog"), "--out",
                        os.path.join(d, "replay"), "--quiet"])
    same = rp.returncode == 0 and all(
        read(os.path.join(out, f)) == read(os.path.join(d, "replay", f))
        for f in ("pipeline.txt", "trajectory_estimate.tum"))
    # The new simulator's truth starts at 0 where mission time is t0: the
    # estimate after the resume against it.
    errs = []
    truth_path = os.path.join(out, "sim.1", "trajectory.tum")
    if os.path.exists(truth_path):
        truth = metrics.Truth(metrics.load_tum(truth_path))
        est = [e for e in metrics.load_tum(os.path.join(out, "trajectory_estimate.tum"))
               if e[0] >= t0_ms / 1000]
        errs = [math.hypot(ex, ey) * 1000
                for _t, ex, ey, _e in metrics.align(est, truth, -t0_ms / 1000)]

    def f(text, k):
        return soak.field(text, k) or "?"
    did = "killed at mission time %.3f s with %s food delivered, %s rounds, %s map updates " \
          "(its klog replayed); resume: %s: %s; went on to mission time %s s: food %s, rounds " \
          "%s, map updates %s; %d of %d earlier drop-offs kept unchanged; pose error after " \
          "the resume %s mm at first, max %s mm; replay of the joined klog %s" % (
              t0_ms / 1000, f(pipe0, "food_delivered"), f(pipe0, "rounds"),
              f(pipe0, "map_updates"), exit_text(r.returncode), q(line or r.stderr.strip()),
              "%.3f" % (int(f(pipe1, "mission_time_ms").replace("?", "0")) / 1000),
              f(pipe1, "food_delivered"), f(pipe1, "rounds"),
              f(pipe1, "map_updates"), sum(1 for a, b in zip(drops0, drops1) if a == b),
              len(drops0), _mm(errs[0] if errs else None), _mm(max(errs) if errs else None),
              "identical" if same else "**differs** (exit %d)" % rp.returncode)
    info, _s, _t = log_info(ctx, os.path.join(out, "khepd.klog"))
    lost = lost_in_klog(info) or ["no klog record torn"]
    lost.append("the wall time between kill and resume (mission time goes on from %.3f s); "
                "the simulator's noise sequence starts again from the seed" % (t0_ms / 1000))
    return [Row(name_title("resume"), did, "; ".join(lost))]


def table(ctx, names=None, log=lambda _t: None):
    """Runs the faults (all, or those named) and returns the Markdown."""
    rows = []
    for name, title, fn, kind in FAULTS:
        if names and name not in names:
            continue
        t = time.monotonic()
        try:
            got = fn(ctx)
        except (RuntimeError, OSError, subprocess.SubprocessError) as e:
            got = [Row(title, "**fault-table could not make this fault**: %s" % e, "-")]
        rows += got
        if kind == "fault":
            log("%s: %.1f s" % (name, time.monotonic() - t))
    lines = ["| fault | what khep did | what was lost |", "|---|---|---|"]
    # Folders as OUT, so a row reads the same wherever the table was made.
    lines += ["| %s | %s | %s |" % tuple(c.replace(ctx.out, "OUT") for c in r) for r in rows]
    return "\n".join(lines) + "\n"
