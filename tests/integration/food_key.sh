# The food key over a real pseudo-terminal: khepd run --sim on a pty as its
# controlling terminal (stdin), space pressed twice and another key once.
# The presses are logged (log info key_presses), reach the mission
# (pipeline.txt mission_key_presses), a replay reproduces the run's
# pipeline.txt bit for bit, and the terminal's modes are back as they were
# after a normal end and after SIGQUIT (a fatal signal). While khepd runs,
# the terminal is in cbreak mode (no ICANON, no ECHO, ISIG kept). Under a
# minimal job-control shell, ^Z stops khepd with the terminal's modes
# restored, and after fg (SIGCONT in the foreground) cbreak is back and a
# press still counts. A second khepd on the same terminal reads no keys.
. "$(dirname "$0")/lib.sh" "$@"
python3 - "$KHEPD" "$TMP" <<'PY' || fail "food key on a pty"
import fcntl, os, select, signal, subprocess, sys, termios, time

khepd, tmp = sys.argv[1], sys.argv[2]

def spawn(out, duration):
    master, slave = os.openpty()
    before = termios.tcgetattr(slave)
    def ctty():
        fcntl.ioctl(0, termios.TIOCSCTTY, 0)  # the pty is khepd's terminal
    log = open(out + ".stdout", "w")
    # Real time (no --fast), so the run is still going when the keys come.
    p = subprocess.Popen([khepd, "run", "--sim", "box", "--seed", "2",
                          "--duration", duration, "--mode", "dead-reckoning",
                          "--out", out, "--status", "plain", "--wall-limit", "120s"],
                         stdin=slave, stdout=log, stderr=subprocess.STDOUT,
                         start_new_session=True, preexec_fn=ctty)
    return p, master, slave, before

def wait_text(path, text, limit_s):
    end = time.time() + limit_s
    while time.time() < end:
        if os.path.exists(path) and text in open(path).read():
            return True
        time.sleep(0.05)
    return False

def cbreak(slave):
    lflag = termios.tcgetattr(slave)[3]
    return not (lflag & termios.ICANON) and not (lflag & termios.ECHO) and bool(lflag & termios.ISIG)

def kv(path):
    d = {}
    for line in open(path):
        if ": " in line:
            k, v = line.rstrip("\n").split(": ", 1)
            d.setdefault(k.strip(), v)
    return d

# 1. A normal end.
out = tmp + "/run"
p, master, slave, before = spawn(out, "4s")
assert wait_text(out + ".stdout", "press space", 20), open(out + ".stdout").read()
assert wait_text(out + ".stdout", "session up", 20), open(out + ".stdout").read()
deadline = time.time() + 5
while not cbreak(slave) and time.time() < deadline:
    time.sleep(0.02)
assert cbreak(slave), "not in cbreak mode while running"
time.sleep(0.5)
os.write(master, b" ")
time.sleep(0.3)
os.write(master, b"x")  # not the food key: ignored
time.sleep(0.3)
os.write(master, b" ")
assert p.wait(60) == 0, open(out + ".stdout").read()
assert termios.tcgetattr(slave) == before, "terminal modes not restored after a normal end"
text = open(out + ".stdout").read()
assert text.count("khepd: food key (space)") == 2, text
pipe = kv(out + "/pipeline.txt")
assert pipe["key_presses"] == "2", pipe.get("key_presses")
assert pipe["mission_key_presses"] == "2", pipe.get("mission_key_presses")
info = subprocess.run([khepd, "log", "info", out + "/khepd.klog"], capture_output=True, text=True)
assert info.returncode == 0 and "key_presses: 2\n" in info.stdout, info.stdout
for i in (1, 2):
    r = subprocess.run([khepd, "replay", out + "/khepd.klog", "--out", "%s/replay%d" % (tmp, i), "--quiet"],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert open("%s/replay%d/pipeline.txt" % (tmp, i)).read() == open(out + "/pipeline.txt").read(), \
        "replay %d differs from the run" % i
print("normal end: key_presses 2, mission_key_presses 2, replays identical, modes restored")
os.close(master); os.close(slave)

# 2. A fatal signal.
out = tmp + "/quit"
p, master, slave, before = spawn(out, "60s")
assert wait_text(out + ".stdout", "session up", 20), open(out + ".stdout").read()
deadline = time.time() + 5
while not cbreak(slave) and time.time() < deadline:
    time.sleep(0.02)
assert cbreak(slave), "not in cbreak mode while running"
os.kill(p.pid, signal.SIGQUIT)
rc = p.wait(30)
assert rc == -signal.SIGQUIT, rc
# khepd's simulator dies with it (parent-death signal), even after a crash.
def sims_left():
    pids = []
    for d in os.listdir("/proc"):
        try:
            with open("/proc/%s/cmdline" % d, "rb") as f:
                cmd = f.read()
        except (OSError, ValueError):
            continue
        if (out + "/sim.pty").encode() in cmd and d.isdigit():
            pids.append(int(d))
    return pids
deadline = time.time() + 10
while sims_left() and time.time() < deadline:
    time.sleep(0.05)
left = sims_left()
for pid in left:
    os.kill(pid, signal.SIGKILL)
assert not left, "khep-sim still running after khepd died of SIGQUIT"
assert termios.tcgetattr(slave) == before, "terminal modes not restored after SIGQUIT"
print("SIGQUIT: died of the signal, modes restored")
os.close(master); os.close(slave)

# 3. ^Z and fg under a job-control "shell": khepd in its own process group,
# the terminal's foreground, with the shell as its parent (so the group is
# not orphaned and a stop really stops it).
SHELL = r"""
import os, signal, subprocess, sys, time
signal.signal(signal.SIGTTOU, signal.SIG_IGN)  # the shell may take the terminal back
status, go = sys.argv[1], sys.argv[2]
def child():
    os.setpgid(0, 0)
    os.tcsetpgrp(0, os.getpid())
    signal.signal(signal.SIGTTOU, signal.SIG_DFL)
p = subprocess.Popen(sys.argv[3:], stdout=open(status + ".stdout", "w"),
                     stderr=subprocess.STDOUT, preexec_fn=child)
_, st = os.waitpid(p.pid, os.WUNTRACED)
if not os.WIFSTOPPED(st):
    sys.exit(90)
os.tcsetpgrp(0, os.getpgrp())
open(status, "w").write("stopped\n")
while not os.path.exists(go):
    time.sleep(0.02)
os.tcsetpgrp(0, p.pid)
os.killpg(p.pid, signal.SIGCONT)
_, st = os.waitpid(p.pid, 0)
sys.exit(os.waitstatus_to_exitcode(st) & 0xff)
"""
out = tmp + "/stop"
master, slave = os.openpty()
before = termios.tcgetattr(slave)
def ctty():
    fcntl.ioctl(0, termios.TIOCSCTTY, 0)
status, go = out + ".status", out + ".go"
sh = subprocess.Popen([sys.executable, "-c", SHELL, status, go, khepd, "run", "--sim", "box",
                       "--seed", "3", "--duration", "4s", "--mode", "dead-reckoning", "--out", out,
                       "--status", "plain", "--wall-limit", "60s"],
                      stdin=slave, start_new_session=True, preexec_fn=ctty)
assert wait_text(status + ".stdout", "session up", 20), "no session"
deadline = time.time() + 5
while not cbreak(slave) and time.time() < deadline:
    time.sleep(0.02)
assert cbreak(slave), "not in cbreak mode in the foreground"
os.write(master, b"\x1a")  # ^Z: the terminal sends SIGTSTP to the foreground group
end = time.time() + 10
while not os.path.exists(status) and time.time() < end:
    time.sleep(0.02)
assert os.path.exists(status), "khepd did not stop on ^Z"
assert termios.tcgetattr(slave) == before, "terminal modes not restored while stopped"
open(go, "w").close()
deadline = time.time() + 5
while not cbreak(slave) and time.time() < deadline:
    time.sleep(0.02)
assert cbreak(slave), "cbreak not back after fg"
os.write(master, b" ")
rc = sh.wait(60)
try:
    os.killpg(sh.pid, signal.SIGKILL)
except ProcessLookupError:
    pass
assert rc == 0, (rc, open(status + ".stdout").read())
assert termios.tcgetattr(slave) == before, "terminal modes not restored after the end"
assert kv(out + "/pipeline.txt")["key_presses"] == "1"
print("^Z: stopped with modes restored, cbreak again after fg, the press counted")
os.close(master); os.close(slave)

# 4. Two khepd on one terminal: the second leaves its keys and modes alone.
out = tmp + "/first"
p, master, slave, before = spawn(out, "3s")
deadline = time.time() + 20
while not cbreak(slave) and time.time() < deadline:
    time.sleep(0.02)
assert cbreak(slave), "first khepd not in cbreak mode"
log2 = open(tmp + "/second.stdout", "w")
q = subprocess.Popen([khepd, "run", "--sim", "box", "--seed", "4", "--duration", "2s",
                      "--mode", "dead-reckoning", "--out", tmp + "/second", "--status", "plain",
                      "--wall-limit", "60s"], stdin=slave, stdout=log2, stderr=subprocess.STDOUT)
assert q.wait(60) == 0 and p.wait(60) == 0
assert "press space" in open(out + ".stdout").read()
assert "press space" not in open(tmp + "/second.stdout").read(), "the second khepd took the keys"
assert termios.tcgetattr(slave) == before, "terminal modes not restored after two khepd"
print("two khepd on one terminal: the second reads no keys; modes restored")
PY
pass "food key: logged, given to the mission, replayed; terminal restored"
