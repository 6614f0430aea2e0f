# khepd run --sim (binary protocol, fast): exit 0, outputs, 50 Hz telemetry
# on robot time without errors, the wheels stopped on exit, host dead
# reckoning beside the firmware pose; two replays of the log give identical
# outputs, equal to the run's own. 10 s of robot time (500 telemetry
# frames) shows each of these; the run and its two replays are most of
# the test's time under the sanitize preset.
. "$(dirname "$0")/lib.sh" "$@"
out=$TMP/run
"$KHEPD" run --sim "$WORLD_NAME" --fast --seed 3 --duration 10s --out "$out" --status plain \
  >"$TMP/stdout" 2>&1 || { cat "$TMP/stdout"; fail "khepd run exited $?"; }
for f in khepd.klog trajectory_host.tum trajectory_firmware.tum pipeline.txt summary.txt sim/trajectory.tum; do
  [ -s "$out/$f" ] || fail "missing $out/$f"
done
"$KHEPD" log info "$out/khepd.klog" >"$TMP/info" || fail "log info"
cat "$TMP/info"
[ "$(field "$TMP/info" protocol)" = binary ] || fail "protocol"
rate=$(field "$TMP/info" telemetry_rate_hz)
awk -v r="$rate" 'BEGIN { exit !(r > 49.5 && r < 50.5) }' || fail "telemetry rate $rate"
for k in crc bad_length unknown_id seq_gaps nacks commands_failed; do
  [ "$(field "$TMP/info" $k)" = 0 ] || fail "$k is not 0"
done
grep -q "shutdown: wheels stopped, confirmed" "$TMP/info" || fail "stop not confirmed"
grep -q "telemetry_missing: 0" "$TMP/info" || fail "telemetry missing"
diff_mm=$(field "$out/pipeline.txt" host_minus_firmware_mm)
awk -v d="$diff_mm" 'BEGIN { exit !(d < 5) }' || fail "host and firmware poses differ by $diff_mm mm"
[ "$(wc -l <"$out/trajectory_host.tum")" -gt 450 ] || fail "short trajectory"

"$KHEPD" replay "$out/khepd.klog" --out "$TMP/r1" >"$TMP/r1.txt" || fail "replay 1"
"$KHEPD" replay "$out/khepd.klog" --out "$TMP/r2" >"$TMP/r2.txt" || fail "replay 2"
for f in pipeline.txt trajectory_host.tum trajectory_firmware.tum; do
  cmp "$TMP/r1/$f" "$TMP/r2/$f" || fail "replays differ in $f"
  cmp "$out/$f" "$TMP/r1/$f" || fail "replay differs from the run in $f"
done
cmp "$TMP/r1.txt" "$TMP/r2.txt" || fail "replay summaries differ"
"$KHEPD" log export "$out/khepd.klog" --csv -o "$TMP/t.csv" || fail "export csv"
"$KHEPD" log export "$out/khepd.klog" --tum --source host -o "$TMP/h.tum" || fail "export tum"
[ "$(wc -l <"$TMP/t.csv")" -gt 500 ] || fail "csv rows"
grep -v '^#' "$out/trajectory_host.tum" | cmp - "$TMP/h.tum" || fail "exported host track differs"
echo "host_minus_firmware_mm: $diff_mm"
pass "binary protocol against khep-sim; replays identical ($(field "$out/pipeline.txt" telemetry) telemetry, digest $(field "$out/pipeline.txt" command_digest))"
