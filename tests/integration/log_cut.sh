# A log cut inside its last record (as after a crash) still replays all
# complete records: the replay equals the replay of the log without that
# record, and log info reports the torn tail. The cuts: at the record's
# start, at every byte of its length and the first bytes of its header,
# at the header's end, at the first, middle and last byte of the payload
# and at every byte of the CRC (record layout: u16 length, 14 header bytes,
# payload, u32 CRC). Every offset took a minute of CI time; the reader's
# other offsets are the fuzzer's (fuzz_klog).
. "$(dirname "$0")/lib.sh" "$@"
tool="python3 $(dirname "$0")/klog_tool.py"
"$KHEPD" run --sim "$WORLD_NAME" --fast --duration 4s --out "$TMP/run" --status off \
  >"$TMP/stdout" 2>&1 || { cat "$TMP/stdout"; fail "khepd run"; }
log=$TMP/run/khepd.klog
# The last record of the cut logs: the 100th TELEMETRY (id 0x10 = 16).
read -r idx off size <<<"$($tool records "$log" | awk '$4 == 1 && $6 == 16 && ++n == 100 { print $1, $2, $3; exit }')"
[ -n "${size:-}" ] || fail "no 100th telemetry"
$tool cut "$log" "$TMP/prefix.klog" "$off"
$tool cut "$log" "$TMP/whole.klog" $((off + size))
"$KHEPD" replay "$TMP/prefix.klog" --out "$TMP/prefix" >/dev/null || fail "replay prefix"
"$KHEPD" replay "$TMP/whole.klog" --out "$TMP/whole" >/dev/null || fail "replay whole"
# (TELEMETRY before the handshake completed is logged but not used.)
n_prefix=$(field "$TMP/prefix/pipeline.txt" telemetry)
[ "$n_prefix" -ge 90 ] || fail "prefix: only $n_prefix telemetry"
[ "$(field "$TMP/whole/pipeline.txt" telemetry)" = $((n_prefix + 1)) ] || fail "whole telemetry"
cuts=0
payload=$((size - 20))
[ "$payload" -ge 3 ] || fail "last record: $size bytes, too short"
cuts_at=()
for rel in 0 1 2 3 4 15 16 $((16 + payload / 2)) $((15 + payload)) $((16 + payload)) \
  $((17 + payload)) $((18 + payload)) $((19 + payload)); do
  cuts_at+=($((off + rel)))
done
for cut in "${cuts_at[@]}"; do
  $tool cut "$log" "$TMP/cut.klog" "$cut"
  rm -rf "$TMP/cut"
  # A torn tail is damage: reported, exit 1, accepted by --allow-damage.
  "$KHEPD" replay "$TMP/cut.klog" --out "$TMP/cut" --quiet 2>"$TMP/cut.err"
  rc=$?
  if [ "$cut" = "$off" ]; then want=0; else want=1; fi
  [ "$rc" = "$want" ] || fail "replay at cut $cut: exit $rc (expected $want)"
  "$KHEPD" replay "$TMP/cut.klog" --quiet --allow-damage 2>/dev/null || fail "replay --allow-damage at cut $cut"
  for f in pipeline.txt trajectory_host.tum trajectory_firmware.tum; do
    cmp -s "$TMP/prefix/$f" "$TMP/cut/$f" || fail "cut at $cut: $f differs"
  done
  torn=$("$KHEPD" log info "$TMP/cut.klog" 2>/dev/null | sed -n 's/^ *log_torn_tail_bytes: //p')
  [ "$torn" = $((cut - off)) ] || fail "cut at $cut: torn tail $torn"
  cuts=$((cuts + 1))
done
pass "$cuts cuts of a $size-byte last record (header, payload, CRC): every replay equals the replay of the complete records"
