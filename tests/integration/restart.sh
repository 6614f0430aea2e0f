# khep-sim killed (SIGKILL) and started again under a running khepd: khepd
# sees the hangup, keeps its state, reopens the port with backoff, shakes
# hands with the new firmware and resumes; mission time and the host pose
# continue across the robot's restart. Prints the reconnect time.
. "$(dirname "$0")/lib.sh" "$@"
link=$TMP/robot.pty
start_sim "$link" "$TMP/sim1"
out=$TMP/run
"$KHEPD" run --port "$link" --duration 10s --out "$out" --status plain >"$TMP/stdout" 2>&1 &
KPID=$!
PIDS+=("$KPID")
wait_for 10 grep -q "session up" "$TMP/stdout" || fail "no first session"
sleep 3
kill -9 "$SIM_PID"
wait "$SIM_PID" 2>/dev/null
# A killed khep-sim leaves its link behind, naming a pty number the kernel
# gives the next pty opened anywhere: khepd's reconnects through it would
# reach another test's terminal or simulator (and did: that test's khepd
# found its terminal locked, and this one never saw a session). A
# restarted simulator replaces the link; until then there is none.
rm -f "$link"
wait_for 5 grep -q "session down" "$TMP/stdout" || fail "khepd did not notice the hangup"
sleep 0.5
start_sim "$link" "$TMP/sim2"
t_link=$(now_ms)
ups() { [ "$(grep -c 'session up' "$TMP/stdout")" -ge 2 ]; }
wait_for 10 ups || { cat "$TMP/stdout"; fail "no second session"; }
t_up=$(now_ms)
wait "$KPID"
rc=$?
cat "$TMP/stdout"
[ "$rc" = 0 ] || fail "khepd exited $rc"
"$KHEPD" log info "$out/khepd.klog" >"$TMP/info" || fail "log info"
# Two sessions and one disconnect: the restart. A robot slowed by a busy
# machine may add a resync (a silence, a session again), so more are
# allowed here; the restart itself is counted once (robot_restarts below).
sessions=$(field "$TMP/info" sessions)
disconnects=$(field "$TMP/info" disconnects)
[ "$sessions" -ge 2 ] && [ "$disconnects" -ge 1 ] ||
  fail "sessions $sessions, disconnects $disconnects (want at least 2 and 1)"
[ "$(field "$out/pipeline.txt" robot_restarts)" = 1 ] || fail "restart not seen"
[ "$(field "$out/pipeline.txt" mission_time_ms)" -ge 10000 ] || fail "mission time"
gap=$(field "$TMP/info" gap_ms_max)
reconnect=$(sed -n 's/.*last_reconnect_ms=\([0-9]*\).*/\1/p' "$out/summary.txt" | tail -1)
# The host pose continues (no step over 5 mm between 20 ms samples) while
# the firmware's pose starts again from zero.
python3 - "$out" <<'PY' || fail "pose continuity"
import math, sys
def track(p):
    return [list(map(float, l.split()[1:3])) for l in open(p) if not l.startswith("#")]
h, f = track(sys.argv[1] + "/trajectory_host.tum"), track(sys.argv[1] + "/trajectory_firmware.tum")
step = lambda t: max(math.dist(a, b) for a, b in zip(t, t[1:]))
print("largest step: host %.2f mm, firmware %.2f mm" % (1000 * step(h), 1000 * step(f)))
sys.exit(0 if step(h) < 0.005 and step(f) > 0.02 else 1)
PY
"$KHEPD" replay "$out/khepd.klog" --out "$TMP/r" >/dev/null || fail "replay"
cmp "$out/pipeline.txt" "$TMP/r/pipeline.txt" || fail "replay differs"
echo "reconnect: link down ${gap} ms in all; new sim's pty -> session up $((t_up - t_link)) ms (test clock, +-20 ms); port reopen -> session up ${reconnect} ms (khepd)"
pass "khepd survived a simulator restart and resumed"
