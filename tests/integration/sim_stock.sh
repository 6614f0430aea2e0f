# khepd against khep-sim's stock ASCII protocol: the session is found by
# auto detection (HELLO unanswered, then B), H/N/O are polled, D drives,
# D,0,0 stops; a replay reproduces the run.
. "$(dirname "$0")/lib.sh" "$@"
link=$TMP/robot.pty
start_sim "$link" "$TMP/sim" --protocol stock
out=$TMP/run
"$KHEPD" run --port "$link" --protocol auto --duration 5s --out "$out" --status plain \
  >"$TMP/stdout" 2>&1 || { cat "$TMP/stdout"; fail "khepd run exited $?"; }
cat "$TMP/stdout"
grep -q "session up: stock" "$TMP/stdout" || fail "no stock session"
grep -q "wheels stopped (D,0,0 answered)" "$TMP/stdout" || fail "D,0,0 not confirmed"
"$KHEPD" log info "$out/khepd.klog" >"$TMP/info" || fail "log info"
cat "$TMP/info"
[ "$(field "$TMP/info" protocol)" = stock ] || fail "protocol"
h=$(sed -n 's/^ *stock H *rx *\([0-9]*\).*/\1/p' "$TMP/info")
d=$(sed -n 's/^ *stock D *rx *\([0-9]*\).*/\1/p' "$TMP/info")
[ "${h:-0}" -gt 100 ] || fail "only ${h:-0} H replies"
[ "${d:-0}" -gt 5 ] || fail "only ${d:-0} D replies"
timeouts=$(field "$TMP/info" stock_timeouts)
[ "$timeouts" -le 2 ] || fail "$timeouts stock timeouts"
grep -q "firmware_pose: none (stock protocol)" "$out/pipeline.txt" || fail "stock pose"
"$KHEPD" replay "$out/khepd.klog" --out "$TMP/r1" >/dev/null || fail "replay"
cmp "$out/pipeline.txt" "$TMP/r1/pipeline.txt" || fail "replay differs from the run"
cmp "$out/trajectory_host.tum" "$TMP/r1/trajectory_host.tum" || fail "replay track differs"
pass "stock protocol: $h H replies, $d D commands answered, replay identical"
