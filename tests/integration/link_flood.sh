# A "robot" that floods the pty with random bytes (khep-sim --link-faults
# garbage=flood: as fast as the pty takes them, megabytes a second), with
# khepd on the port: its memory stays bounded and its klog grows at most
# at the line rate (115200 baud 8N2: 10473 B/s) whatever arrives; it says
# no robot answered and exits 1 at --wall-limit. Then bad fault specs:
# exit 2 naming the field and its unit.
. "$(dirname "$0")/lib.sh" "$@"
link=$TMP/robot.pty
start_sim "$link" "$TMP/sim" --link-faults garbage=flood
out=$TMP/run
"$KHEPD" run --port "$link" --out "$out" --status plain --wall-limit 6s >"$TMP/stdout" 2>&1 &
KPID=$!
PIDS+=("$KPID")
sleep 5
rss_kb=$(sed -n "s/^VmRSS:[^0-9]*\([0-9]*\) kB/\1/p" "/proc/$KPID/status")
klog_5s=$(stat -c %s "$out/khepd.klog")
wait "$KPID"
rc=$?
kill -TERM "$SIM_PID"
wait "$SIM_PID" 2>/dev/null
echo "after 5 s of flood: khepd RSS ${rss_kb} kB, klog ${klog_5s} bytes"
[ "$rc" = 1 ] || fail "khepd exit $rc at --wall-limit (want 1)"
grep -q "no answer on $link" "$TMP/stdout" || fail "khepd did not say the robot does not answer"
# Not under AddressSanitizer (KHEP_SANITIZED): its quarantine holds freed
# memory by design, so RSS is not the program's.
if [ -z "${KHEP_SANITIZED:-}" ]; then
  [ -n "$rss_kb" ] && [ "$rss_kb" -lt 40000 ] || fail "RSS ${rss_kb} kB after 5 s of flood (bound 40000)"
fi
# The line rate for 5 s, plus 2 kB of records a second (kStats, notes).
bound=$(( 10473 * 5 + 2048 * 5 ))
[ "$klog_5s" -le "$bound" ] || fail "klog ${klog_5s} bytes after 5 s (bound $bound)"
python3 - "$out/summary.json" "$TMP/sim.log" <<'PY' || fail "see above"
import json, re, sys
link = json.load(open(sys.argv[1]))["link"]
flood = int(re.search(r"garbage_bytes=(\d+)", open(sys.argv[2]).read()).group(1))
print("flood %d bytes; khepd read %d, garbage %d, frames %d"
      % (flood, link["rx_bytes"], link["garbage_bytes"], link["frames_rx"]))
assert flood > 1000000, "the flood was not a flood"
assert link["rx_bytes"] > 1000000, "khepd read little of it"
assert link["garbage_bytes"] >= link["rx_bytes"] - 1000, "garbage not counted"
PY

# Bad specs: nothing starts, exit 2, the field and its unit named.
check_bad() {  # SPEC WORDS...
  local spec=$1; shift
  "$SIM" --world "$WORLD_FILE" --link-faults "$spec" --duration 1 >"$TMP/bad" 2>&1
  local code=$?
  [ "$code" = 2 ] || fail "khep-sim --link-faults '$spec': exit $code (want 2)"
  for w in "$@"; do grep -q -- "$w" "$TMP/bad" || fail "'$spec': message lacks '$w': $(cat "$TMP/bad")"; done
}
check_bad "drop=1.5" "drop" "probability per byte"
check_bad "flip=1e-5,silent=3@60s" "silent" "with units"
check_bad "garbage=64/10s" "garbage" "64B/10s"
check_bad "baud=57" "baud" "bit/s"
check_bad "loss=0.1" "unknown field 'loss'"
# Through khepd: the same refusal, exit 2 (bad input), khep-sim's message
# on khepd's own stderr.
code=0
KHEP_SIM=$SIM "$KHEPD" run --sim box --duration 1s --out "$TMP/bad_run" --status off \
  --link-faults "replug=2s" >"$TMP/bad_run.out" 2>&1 || code=$?
[ "$code" = 2 ] || fail "khepd run --sim with a bad --link-faults: exit $code (want 2)"
grep -q "replug: expected DURATION@TIME" "$TMP/bad_run/khep-sim.log" ||
  fail "khep-sim.log does not name the field: $(cat "$TMP/bad_run.out")"
grep -q "replug: expected DURATION@TIME" "$TMP/bad_run.out" ||
  fail "khepd does not repeat khep-sim's message: $(cat "$TMP/bad_run.out")"
pass "flood: RSS ${rss_kb} kB, klog ${klog_5s} B after 5 s; bad specs refused"
