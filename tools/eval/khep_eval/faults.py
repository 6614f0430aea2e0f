"""The fault table of issue 18: each fault made for real against the built
khepd and khep-sim, and one Markdown row per fault saying what khep did
(exit code, message, wheels) and what was lost, read from the run's own
outputs (exit status, stderr, `khepd log info`, summary files, the
simulator's folder).

Each fault is one function registered with @fault(title): it gets a Ctx
(programs, its own folder, helpers) and returns Row(s). A fault that
cannot be made with today's tools is a @hook(title, needs): its row says
what it waits for, and whoever builds that part replaces the hook with a
@fault function of the same name (the HOOK comments say what to run).

Run time is bounded: every process has a wall limit, and the whole table
takes about three minutes on an idle 2-core machine (the real-time run is
90 s of it).
"""

import collections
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

from . import mapio, runs, soak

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
    return "not written: " + ", ".join(missing) if missing else \
        "summary, pipeline and map written"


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
        return "%s, %s" % (exit_text(rc), q(err.splitlines()[-1]) if err else "**silent**")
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

REALTIME_S = 90


def _score(ctx, out):
    world = mapio.World(ctx.world("iar2016"))
    r = runs.analyse_seed(out, world, "localise", {"seed": 1, "start": "known"})
    s = soak.field(read(os.path.join(out, "summary.txt")), "command_digest")
    link = r.get("link") or {}
    return "%d drop-offs, worst true nest error %s mm, %s collisions, RTT median %s ms, " \
        "digest %s" % (r["dropoffs"] or 0, "-" if r["nest_error_max_m"] is None else
                       "%.1f" % (1000 * r["nest_error_max_m"]), r["collisions"],
                       link.get("rtt_ms_median", "-"), s)


@fault("real time (no `--fast`) beside lockstep, iar2016 seed 1, 90 s")
def realtime(ctx):
    d = ctx.dir("realtime")
    res = {}
    for tag, fast in (("lockstep", True), ("realtime", False)):
        out = os.path.join(d, tag)
        r = ctx.khepd_run(["run", "--sim", "iar2016", "--seed", "1", "--duration",
                           "%ds" % REALTIME_S, "--out", out, "--status", "off", "--wall-limit",
                           "%ds" % (REALTIME_S + 60)] + (["--fast"] if fast else []),
                          timeout_s=REALTIME_S + 90)
        res[tag] = "%s; %s" % (exit_text(r.returncode), _score(ctx, out))
    did = "real time: %s. Lockstep: %s" % (res["realtime"], res["lockstep"])
    return [Row(name_title("realtime"), did, "nothing measured as lost (no latency figure yet: "
                "item 1)")]


# --- hooks: faults whose tools issue 18's other items are building -----------------
# HOOK(item 2): replace each with a @fault that runs khepd run --sim with khep-sim's
# --link-faults SPEC (through khepd's pass-through, or khep-sim on a --link and khepd
# --port) and reads the counts from summary.json.

@hook("link: bytes dropped", "khep-sim --link-faults (issue 18 item 2)")
def link_drops(ctx):
    pass


@hook("link: bit flips", "khep-sim --link-faults (issue 18 item 2)")
def link_bit_flips(ctx):
    pass


@hook("link: bursts of garbage", "khep-sim --link-faults (issue 18 item 2)")
def link_garbage(ctx):
    pass


@hook("link: the robot silent for N s", "khep-sim --link-faults (issue 18 item 2)")
def link_silence(ctx):
    pass


@hook("link: unplug and replug (pty closed and reopened)",
      "khep-sim --link-faults (issue 18 item 2)")
def link_replug(ctx):
    pass


@hook("link: baud mismatch", "khep-sim --link-faults (issue 18 item 2)")
def link_baud(ctx):
    pass


# HOOK(item 4): a small filesystem that fills (root can mount a tmpfs with size=3m;
# a loop-mounted image otherwise) as --out of a 20 min mission: exit code, message
# naming the file, wheels, and the klog's last robot time.
@hook("output disk fills", "a full-filesystem run (issue 18 item 4)")
def disk_full(ctx):
    pass


# HOOK(item 3): kill -9 khepd mid-mission, then khepd run --resume DIR: what of the map,
# pose, food and mission time came back.
@hook("khepd killed, then `khepd run --resume`", "khepd run --resume (issue 18 item 3)")
def resume(ctx):
    pass


# HOOK(item 1): khep-eval --realtime, idle and with both cores busy: command latency
# p50 / p99 / max, late and missed ticks.
@hook("real time: command latency idle and busy", "khep-eval --realtime (issue 18 item 1)")
def realtime_latency(ctx):
    pass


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
