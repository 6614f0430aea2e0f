# khepd killed with SIGKILL while the robot drives: the firmware's link
# watchdog stops the wheels 500 ms (robot time) after the last host frame.
# Measured on the simulator's ground truth (real-time mode, so sim time is
# the firmware's time).
. "$(dirname "$0")/lib.sh" "$@"
link=$TMP/robot.pty
start_sim "$link" "$TMP/sim"
cat >"$TMP/cfg.yaml" <<'YAML'
drive: {mode: wander, cruise: 10, turn: 8}
YAML
out=$TMP/run
"$KHEPD" run --port "$link" --config "$TMP/cfg.yaml" --out "$out" --status plain >"$TMP/stdout" 2>&1 &
KPID=$!
PIDS+=("$KPID")
wait_for 10 grep -q "session up" "$TMP/stdout" || fail "no session"
sleep 3
kill -9 "$KPID"
wait "$KPID" 2>/dev/null
sleep 1.5
kill -TERM "$SIM_PID"
wait "$SIM_PID" 2>/dev/null
python3 - "$(dirname "$0")/klog_tool.py" "$out/khepd.klog" "$TMP/sim/trajectory.tum" "$TMP/sim/events.log" <<'PY'
import math, subprocess, sys
recs = [list(map(int, l.split())) for l in
        subprocess.run(["python3", sys.argv[1], "records", sys.argv[2]], capture_output=True,
                       text=True, check=True).stdout.splitlines()]
# The firmware's time when our last frame reached it: the robot time of the
# last TELEMETRY received before it, plus that frame's own time on the line
# (46 bytes at 115200 8N2), plus host time until we wrote ours, plus ours
# on the line (sim time runs at wall speed in real-time mode).
last_tx = max(i for i, r in enumerate(recs) if r[3] == 2)
tel = max(i for i, r in enumerate(recs[:last_tx]) if r[3] == 1 and r[5] == 0x10)
line_ms = lambda n: n * 11 * 1000.0 / 115200
t_rx = recs[tel][4] + line_ms(46) + (recs[last_tx][6] - recs[tel][6]) / 1000.0 + line_ms(recs[last_tx][2] - 20)
rows = [list(map(float, l.split())) for l in open(sys.argv[3]) if not l.startswith("#")]
b = 0.053
th = lambda r: 2 * math.atan2(r[6], r[7])
wheel = []  # (t_ms at the end of the interval, largest wheel speed in mm/s)
for a, c in zip(rows, rows[1:]):
    dt = c[0] - a[0]
    if dt <= 0:
        continue
    v = math.hypot(c[1] - a[1], c[2] - a[2]) / dt
    w = ((th(c) - th(a) + math.pi) % (2 * math.pi) - math.pi) / dt
    wheel.append((1000 * c[0], 1000 * max(abs(v - w * b / 2), abs(v + w * b / 2))))
before = [s for t, s in wheel if t_rx - 200 <= t <= t_rx]
moving = sum(before) / max(1, len(before))
# The ground truth carries wheel-slip noise (+-15 % per 10 ms sample):
# average three samples. "Half speed" is the first time the average drops
# below half the cruise speed and stays there; the motor's first-order lag
# (speed_tau 30 ms in the world) puts it about 21 ms after the stop command.
avg = [(wheel[i][0], sum(s for _, s in wheel[i - 2:i + 1]) / 3) for i in range(2, len(wheel))]
onset = None
for i, (t, s) in enumerate(avg):
    if t > t_rx and all(x < 0.5 * moving for _, x in avg[i:]):
        onset = t - 10  # the window's centre
        break
still = None
for i, (t, s) in enumerate(wheel):
    if t > t_rx and all(x < 1.0 for _, x in wheel[i:]):
        still = t
        break
end = onset if onset is not None else 1e12
collided = any(l.split()[1] == "collision" and t_rx <= 1000 * float(l.split()[0]) <= end
               for l in open(sys.argv[4]) if not l.startswith("#"))
print("watchdog: last host frame reached the firmware at t=%.1f ms (sim time), wheels at %.0f mm/s; "
      "half speed at +%s ms, standstill (< 1 mm/s) at +%s ms%s"
      % (t_rx, moving, onset and round(onset - t_rx), still and round(still - t_rx),
         " (a collision intervened)" if collided else ""))
ok = moving > 30 and onset is not None and still is not None and not collided
# 500 ms, plus the 10 ms firmware tick, the motor lag to half speed (21 ms)
# and a 10 ms ground-truth sample.
ok = ok and 495 <= onset - t_rx <= 545 and still - t_rx <= 800
sys.exit(0 if ok else 1)
PY
[ $? = 0 ] || fail "the watchdog did not stop the wheels in time"
# The log of the killed khepd still replays (its tail may be torn).
"$KHEPD" replay "$out/khepd.klog" --allow-damage >/dev/null || fail "replay of the killed run's log"
pass "firmware watchdog stopped the wheels after khepd was killed"
