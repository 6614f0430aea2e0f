# The food key over a real pseudo-terminal: khepd run --sim on a pty as its
# controlling terminal (stdin), space pressed twice and another key once.
# The presses are logged (log info key_presses), reach the mission
# (pipeline.txt mission_key_presses), a replay reproduces the run's
# pipeline.txt bit for bit, and the terminal's modes are back as they were
# after a normal end and after SIGQUIT (a fatal signal). While khepd runs,
# the terminal is in cbreak mode (no ICANON, no ECHO, ISIG kept).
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
        if text in open(path).read():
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
try:
    os.killpg(p.pid, signal.SIGKILL)  # khep-sim, left behind by the crash
except ProcessLookupError:
    pass
assert rc == -signal.SIGQUIT, rc
assert termios.tcgetattr(slave) == before, "terminal modes not restored after SIGQUIT"
print("SIGQUIT: died of the signal, modes restored")
PY
pass "food key: logged, given to the mission, replayed; terminal restored"
