# SIGTERM and SIGINT stop the wheels before khepd exits: STOP sent and
# acknowledged (binary), D,0,0 sent and answered (stock); exit code 0.
. "$(dirname "$0")/lib.sh" "$@"
for case in "TERM binary" "INT stock"; do
  read -r sig proto <<<"$case"
  out=$TMP/$proto
  "$KHEPD" run --sim "$WORLD_NAME" --protocol "$proto" --out "$out" --status plain \
    >"$TMP/$proto.txt" 2>&1 &
  KPID=$!
  PIDS+=("$KPID")
  wait_for 15 grep -q "session up" "$TMP/$proto.txt" || fail "$proto: no session"
  sleep 2
  kill -"$sig" "$KPID"
  wait "$KPID"
  rc=$?
  cat "$TMP/$proto.txt"
  [ "$rc" = 0 ] || fail "$proto: khepd exited $rc after SIG$sig"
  want="STOP acknowledged"
  [ "$proto" = stock ] && want="D,0,0 answered"
  grep -q "wheels stopped ($want)" "$TMP/$proto.txt" || fail "$proto: no confirmed stop"
  "$KHEPD" log info "$out/khepd.klog" >"$TMP/$proto.info"
  grep -q "shutdown: wheels stopped, confirmed" "$TMP/$proto.info" || fail "$proto: log lacks the stop"
  if [ "$proto" = binary ]; then
    grep -qE "^ *STOP +rx +0 +tx +1$" "$TMP/$proto.info" || fail "binary: STOP not sent once"
  fi
  pass "SIG$sig with the $proto protocol: wheels stopped and confirmed before exit"
done
