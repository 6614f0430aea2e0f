# khepd run --resume: a simulated mission killed with SIGKILL mid-run goes
# on from its klog: mission time continues, the food delivered counts on,
# the drop-offs and the map built before the kill are kept, the simulator
# starts at the robot's last true pose, and the klog (the killed part and
# the resumed one) replays bit-identically. A run that ended by itself is
# refused.
. "$(dirname "$0")/lib.sh" "$@"
out=$TMP/run
"$KHEPD" run --sim "$WORLD_NAME" --fast --duration 30m --out "$out" --status plain \
  >"$TMP/first.txt" 2>&1 &
KPID=$!
PIDS+=("$KPID")
# Until the first drop-off (about 72 s of mission time), then SIGKILL.
delivered() { grep -qE " food [1-9][0-9]* " "$TMP/first.txt"; }
wait_for 60 delivered || { cat "$TMP/first.txt"; fail "no food delivered before the kill"; }
kill -9 "$KPID"
wait "$KPID" 2>/dev/null
# The simulator ends with khepd and writes its truth.
wait_for 5 grep -q " end " "$out/sim/events.log" || fail "the first simulator did not end"
cp "$out/khepd.klog" "$TMP/killed.klog"
"$KHEPD" replay "$TMP/killed.klog" --out "$TMP/killed" --quiet || fail "replay of the killed log"
t0=$(field "$TMP/killed/pipeline.txt" mission_time_ms)
f0=$(field "$TMP/killed/pipeline.txt" food_delivered)
m0=$(field "$TMP/killed/pipeline.txt" map_updates)
[ "$f0" -ge 1 ] || fail "killed run: food_delivered $f0"
until_s=$((t0 / 1000 + 90))

"$KHEPD" run --resume "$out" --sim --fast --duration "${until_s}s" --status plain \
  >"$TMP/resumed.txt" 2>&1
rc=$?
grep "^khepd:" "$TMP/resumed.txt"
[ "$rc" = 0 ] || { cat "$TMP/resumed.txt"; fail "resumed run exited $rc"; }
grep -q "khepd: resuming $out/khepd.klog after its [0-9]* records: mission time $(printf '%d.%03d' $((t0 / 1000)) $((t0 % 1000))) s, [0-9]* rounds, $f0 food delivered" \
  "$TMP/resumed.txt" || fail "no resume line with mission time $t0 ms and $f0 food"
t1=$(field "$out/pipeline.txt" mission_time_ms)
f1=$(field "$out/pipeline.txt" food_delivered)
m1=$(field "$out/pipeline.txt" map_updates)
[ "$t1" -ge $((until_s * 1000)) ] || fail "mission time did not continue: $t1 ms"
[ "$f1" -gt "$f0" ] || fail "food delivered did not count on: $f0, then $f1"
[ "$m1" -gt "$m0" ] || fail "map updates $m1 after $m0"
# Every drop-off of the killed run is kept, in order.
grep "^drop_off:" "$TMP/killed/pipeline.txt" >"$TMP/drops0"
grep "^drop_off:" "$out/pipeline.txt" | head -n "$(wc -l <"$TMP/drops0")" >"$TMP/drops1"
cmp -s "$TMP/drops0" "$TMP/drops1" || fail "the killed run's drop-offs changed"
grep -q '"exit_code": 0' "$out/summary.json" || fail "summary.json"
[ "$(field "$out/pipeline.txt" map_updates)" -gt 0 ] || fail "no map"
# The new simulator started where the robot was.
read -r _ x y _ <<<"$(tail -1 "$out/sim/trajectory.tum")"
k=$(sed -n 's/^0\.000 kidnap .* to_x=\([^ ]*\) to_y=\([^ ]*\) .*/\1 \2/p' "$out/sim.1/events.log")
awk -v k="$k" -v x="$x" -v y="$y" 'BEGIN { split(k, p, " ");
  d = (p[1] - x) ^ 2 + (p[2] - y) ^ 2; exit !(k != "" && d < 1e-6) }' ||
  fail "the simulator did not start at the last true pose $x, $y (kidnap: $k)"
# One klog, both parts, replayed to the same decisions.
"$KHEPD" log info "$out/khepd.klog" >"$TMP/info"
[ "$(field "$TMP/info" sessions)" = 2 ] || fail "sessions"
[ "$(field "$TMP/info" log_torn_tail_bytes)" = 0 ] || fail "torn tail"
"$KHEPD" replay "$out/khepd.klog" --out "$TMP/replay" --quiet || fail "replay"
for f in pipeline.txt trajectory_host.tum trajectory_estimate.tum; do
  cmp -s "$out/$f" "$TMP/replay/$f" || fail "replay of the resumed klog: $f differs"
done
pass "resumed at $t0 ms with $f0 food: ran to $t1 ms, $f1 food, map updates $m0 -> $m1, replay identical"

# A run that ended by itself has nothing to resume.
"$KHEPD" run --resume "$out" --sim --fast --duration 1s >"$TMP/again.txt" 2>&1
rc=$?
[ "$rc" = 2 ] || fail "resume of an ended run: exit $rc"
grep -q "ended with a shutdown" "$TMP/again.txt" || fail "resume of an ended run: no reason"
pass "a run that ended is not resumed (exit 2)"
