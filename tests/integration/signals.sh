# SIGTERM, SIGINT and SIGHUP stop the wheels before khepd exits: STOP sent and
# acknowledged (binary), D,0,0 sent and answered (stock); exit code 0, the
# klog complete, summary.json written, within a bound (prints the time).
# khepd killed with SIGKILL: the klog reads back whole to its last record
# and the simulator child ends with khepd. The simulator killed with
# SIGKILL: khepd stops with exit 1 and says so.
. "$(dirname "$0")/lib.sh" "$@"

# children_of PID: the pids whose parent is PID (from /proc, no procps).
children_of() {
  local f
  for f in /proc/[0-9]*/stat; do
    [ "$(sed 's/.*) //' "$f" 2>/dev/null | cut -d' ' -f2)" = "$1" ] && basename "${f%/stat}"
  done
  return 0
}
for case in "TERM binary" "INT stock" "HUP binary"; do
  read -r sig proto <<<"$case"
  out=$TMP/$sig-$proto
  "$KHEPD" run --sim "$WORLD_NAME" --protocol "$proto" --out "$out" --status plain \
    >"$TMP/$sig-$proto.txt" 2>&1 &
  KPID=$!
  PIDS+=("$KPID")
  wait_for 15 grep -q "session up" "$TMP/$sig-$proto.txt" || fail "$proto: no session"
  sleep 2
  t0=$(now_ms)
  kill -"$sig" "$KPID"
  wait "$KPID"
  rc=$?
  ms=$(($(now_ms) - t0))
  cat "$TMP/$sig-$proto.txt"
  [ "$rc" = 0 ] || fail "$proto: khepd exited $rc after SIG$sig"
  # The bound (README): the handshake's 1.7 s at most, then the outputs.
  [ "$ms" -lt 10000 ] || fail "$proto: $ms ms from SIG$sig to exit"
  grep -q '"exit_code": 0' "$out/summary.json" || fail "$proto: no summary.json"
  want="STOP acknowledged"
  [ "$proto" = stock ] && want="D,0,0 answered"
  grep -q "wheels stopped ($want)" "$TMP/$sig-$proto.txt" || fail "$proto: no confirmed stop"
  "$KHEPD" log info "$out/khepd.klog" >"$TMP/$sig-$proto.info"
  grep -q "shutdown: wheels stopped, confirmed" "$TMP/$sig-$proto.info" || fail "$proto: log lacks the stop"
  if [ "$proto" = binary ]; then
    grep -qE "^ *STOP +rx +0 +tx +1$" "$TMP/$sig-$proto.info" || fail "binary: STOP not sent once"
  fi
  pass "SIG$sig with the $proto protocol: wheels stopped and confirmed, exit 0 after $ms ms"
done

# SIGKILL: nothing of khepd runs, so nothing stops the wheels but the
# firmware's own watchdog; what khepd wrote is on the disk and the
# simulator ends with it (PR_SET_PDEATHSIG).
out=$TMP/killed
"$KHEPD" run --sim "$WORLD_NAME" --out "$out" --status plain >"$TMP/killed.txt" 2>&1 &
KPID=$!
PIDS+=("$KPID")
wait_for 15 grep -q "session up" "$TMP/killed.txt" || fail "SIGKILL: no session"
sim_pid=$(children_of "$KPID" | head -1)
[ -n "$sim_pid" ] || fail "SIGKILL: no simulator child of khepd $KPID"
sleep 2
kill -9 "$KPID"
wait "$KPID" 2>/dev/null
wait_for 5 bash -c "! kill -0 $sim_pid 2>/dev/null" || fail "SIGKILL: khep-sim $sim_pid still runs"
"$KHEPD" log info "$out/khepd.klog" >"$TMP/killed.info" || fail "SIGKILL: log info"
[ "$(field "$TMP/killed.info" log_torn_tail_bytes)" = 0 ] || fail "SIGKILL: torn tail"
[ "$(field "$TMP/killed.info" log_corrupt_records)" = 0 ] || fail "SIGKILL: corrupt records"
grep -q "shutdown: not recorded" "$TMP/killed.info" || fail "SIGKILL: a shutdown in the log?"
"$KHEPD" replay "$out/khepd.klog" --out "$TMP/killed-replay" >/dev/null || fail "SIGKILL: replay"
t=$(field "$TMP/killed.info" duration_robot_s)
pass "SIGKILL of khepd: klog whole to its last record ($t s of robot time), khep-sim gone"

# The simulator killed: khepd stops, says so, exit 1.
out=$TMP/simkilled
"$KHEPD" run --sim "$WORLD_NAME" --out "$out" --status plain >"$TMP/simkilled.txt" 2>&1 &
KPID=$!
PIDS+=("$KPID")
wait_for 15 grep -q "session up" "$TMP/simkilled.txt" || fail "sim killed: no session"
sim_pid=$(children_of "$KPID" | head -1)
[ -n "$sim_pid" ] || fail "sim killed: no simulator child of khepd $KPID"
sleep 1
t0=$(now_ms)
kill -9 "$sim_pid"
wait "$KPID"
rc=$?
ms=$(($(now_ms) - t0))
cat "$TMP/simkilled.txt"
[ "$rc" = 1 ] || fail "sim killed: khepd exited $rc"
grep -q "khepd: khep-sim ended (signal 9); see $out/khep-sim.log" "$TMP/simkilled.txt" ||
  fail "sim killed: khepd did not say so"
grep -q '"exit_code": 1' "$out/summary.json" || fail "sim killed: summary.json"
pass "khep-sim killed: khepd said so and exited 1 after $ms ms"
