# khepd log export --mcap on a real run (khep-sim, --fast, 4 s of mission),
# checked by an MCAP reader written apart from khepd's writer
# (mcap_check.py: magic, record lengths, both CRCs, summary offsets, ids,
# statistics, Foxglove fields): every topic present; damage the reader
# must catch is caught; the same log gives the same bytes; a damaged log
# is reported as replay reports it, exit 1 (0 with --allow-damage) and the
# file still whole; a bad log or a failed write leaves no OUT (an old OUT
# stays as it was) and no temporary file; usage errors exit 2.
. "$(dirname "$0")/lib.sh" "$@"
check="python3 $(dirname "$0")/mcap_check.py"
tool="python3 $(dirname "$0")/klog_tool.py"
"$KHEPD" run --sim "$WORLD_NAME" --fast --duration 4s --out "$TMP/run" --status off \
  >"$TMP/run.txt" 2>&1 || { cat "$TMP/run.txt"; fail "khepd run"; }
log=$TMP/run/khepd.klog
out=$TMP/run.mcap

"$KHEPD" log export "$log" --mcap "$out" >"$TMP/export.txt" 2>&1 ||
  { cat "$TMP/export.txt"; fail "log export --mcap: exit $?"; }
grep -q "^khepd: log export: $out: [0-9]* messages, [0-9.]* MB, 2[0-9][0-9] TELEMETRY, 4.000 s of mission time$" \
  "$TMP/export.txt" || { cat "$TMP/export.txt"; fail "no closing line"; }
topics=""
for t in /map/known /map/built /tf /estimate /odometry /truth /scene /particles /events; do
  topics="$topics --topic $t"
done
# shellcheck disable=SC2086
$check "$out" $topics >"$TMP/check.txt" 2>&1 || { cat "$TMP/check.txt"; fail "mcap_check"; }
cat "$TMP/check.txt"
# 4 s at 50 Hz: a pose a TELEMETRY, a scene every 100 ms, particles every 200 ms.
grep -Eq "/estimate 20[0-9]," "$TMP/check.txt" || fail "not a pose per TELEMETRY"
grep -Eq "/scene (40|41)," "$TMP/check.txt" || fail "not 10 scenes a second"
grep -Eq "/particles (20|21)," "$TMP/check.txt" || fail "not 5 particle clouds a second"
$check --corrupt "$out" >"$TMP/corrupt.txt" 2>&1 || { cat "$TMP/corrupt.txt"; fail "damage not caught"; }
[ "$(grep -c '^caught' "$TMP/corrupt.txt")" -ge 7 ] || fail "fewer damages caught"
# The poses are the run's: /estimate against trajectory_estimate.tum (the
# replay is bit-identical), /truth against the simulator's track.
$check --poses /estimate "$out" >"$TMP/est.txt"
[ "$(wc -l <"$TMP/est.txt")" = "$(grep -vc '^#' "$TMP/run/trajectory_estimate.tum")" ] ||
  fail "/estimate: not one pose per line of trajectory_estimate.tum"
paste -d' ' "$TMP/est.txt" <(grep -v '^#' "$TMP/run/trajectory_estimate.tum") |
  awk '{ if ($1 != $5 || ($2 - $6) ^ 2 > 1e-8 || ($3 - $7) ^ 2 > 1e-8) { print; bad = 1 } }
       END { exit bad }' >"$TMP/est.diff" || { head "$TMP/est.diff"; fail "/estimate differs from the run"; }
$check --poses /truth "$out" | tail -1 >"$TMP/truth.txt"
read -r tt tx ty _ <"$TMP/truth.txt"
awk -v t="$tt" -v x="$tx" -v y="$ty" '!/^#/ && sprintf("%.3f", $1) == t &&
  ($2 - x) ^ 2 + ($3 - y) ^ 2 < 1e-8 { ok = 1 } END { exit !ok }' "$TMP/run/sim/trajectory.tum" ||
  fail "/truth: $tt $tx $ty is not in sim/trajectory.tum"
pass "export of a 4 s run: every topic, whole by an independent reader, the run's poses"

"$KHEPD" log export "$log" --mcap "$TMP/again.mcap" --quiet >"$TMP/again.txt" 2>&1 ||
  fail "second export"
[ -s "$TMP/again.txt" ] && fail "--quiet printed: $(cat "$TMP/again.txt")"
cmp -s "$out" "$TMP/again.mcap" || fail "two exports of one log differ"
pass "the same log gives the same bytes"

# A damaged log: a TELEMETRY record's CRC broken.
read -r tel_off _ <<<"$($tool records "$log" | awk '$4 == 1 && $6 == 16 && ++k == 50 { print $2 }')"
[ -n "$tel_off" ] || fail "no TELEMETRY record found"
bad=$TMP/bad.klog
$tool flip "$log" "$bad" "$((tel_off + 20))" 3
"$KHEPD" replay "$bad" >/dev/null 2>"$TMP/replay.err"
"$KHEPD" log export "$bad" --mcap "$TMP/bad.mcap" >/dev/null 2>"$TMP/bad.err"
rc=$?
[ "$rc" = 1 ] || fail "damaged log: exit $rc (expected 1)"
grep -qF "khepd: $bad: damaged at byte $tel_off: a record whose CRC fails: 1 record" "$TMP/bad.err" ||
  { cat "$TMP/bad.err"; fail "damaged log: no damage report"; }
cmp -s "$TMP/replay.err" "$TMP/bad.err" ||
  { diff "$TMP/replay.err" "$TMP/bad.err"; fail "damaged log: reported unlike replay"; }
$check "$TMP/bad.mcap" --topic /scene >/dev/null || fail "damaged log: the MCAP is not whole"
"$KHEPD" log export "$bad" --mcap "$TMP/bad2.mcap" --allow-damage >/dev/null 2>&1 ||
  fail "damaged log --allow-damage: exit $?"
cmp -s "$TMP/bad.mcap" "$TMP/bad2.mcap" || fail "--allow-damage wrote another file"
pass "a damaged log: reported as replay does, exit 1 / 0 with --allow-damage, MCAP whole"

# Not a log: exit 2, no OUT, no temporary file.
head -c 4096 /dev/urandom >"$TMP/noise.klog"
"$KHEPD" log export "$TMP/noise.klog" --mcap "$TMP/noise.mcap" >/dev/null 2>"$TMP/noise.err"
rc=$?
[ "$rc" = 2 ] || fail "not a log: exit $rc (expected 2)"
grep -q "$TMP/noise.klog" "$TMP/noise.err" || fail "not a log: the message does not name it"
[ -e "$TMP/noise.mcap" ] && fail "not a log: OUT written"
"$KHEPD" log export "$TMP/missing.klog" --mcap "$TMP/noise.mcap" >/dev/null 2>&1
[ $? = 2 ] || fail "missing log: exit code"
pass "not a log, a missing log: exit 2, nothing written"

# A failed write: a 256 kB file size limit (EFBIG); an older OUT stays.
printf 'old\n' >"$TMP/limited.mcap"
(trap '' XFSZ; ulimit -f 256 && exec "$KHEPD" log export "$log" --mcap "$TMP/limited.mcap") \
  >/dev/null 2>"$TMP/limited.err"
rc=$?
[ "$rc" = 1 ] || fail "write over ulimit -f: exit $rc (expected 1)"
grep -q "khepd: log export: $TMP/limited.mcap: write failed: File too large" "$TMP/limited.err" ||
  { cat "$TMP/limited.err"; fail "write over ulimit -f: no message naming the file and errno"; }
[ "$(cat "$TMP/limited.mcap")" = old ] || fail "write over ulimit -f: the old OUT was touched"
ls "$TMP"/limited.mcap.* >/dev/null 2>&1 && fail "write over ulimit -f: a temporary file left"
pass "a failed write: exit 1 naming OUT and the errno, the old OUT kept, no temporary file"

# Usage errors.
"$KHEPD" log export "$log" --mcap "$TMP/u.mcap" -o "$TMP/u.txt" >/dev/null 2>&1
[ $? = 2 ] || fail "--mcap with -o: not a usage error"
"$KHEPD" log export "$log" --mcap "$TMP/u.mcap" --scene-hz 0 >/dev/null 2>"$TMP/u.err"
[ $? = 2 ] || fail "--scene-hz 0: not a usage error"
grep -q -- "--scene-hz" "$TMP/u.err" || fail "--scene-hz 0: the message does not name it"
"$KHEPD" log export "$log" --mcap "$TMP/u.mcap" --truth "$TMP/none.tum" >/dev/null 2>"$TMP/u.err"
[ $? = 2 ] || fail "--truth missing: not a usage error"
grep -q "none.tum" "$TMP/u.err" || fail "--truth missing: the message does not name the file"
"$KHEPD" log export "$log" --mcap "$TMP/u.mcap" --csv >/dev/null 2>&1
[ $? = 2 ] || fail "--mcap with --csv: not a usage error"
[ -e "$TMP/u.mcap" ] && fail "a usage error wrote OUT"
# Whole, then searched (grep -q on a pipe under pipefail: a SIGPIPE race).
export_help=$("$KHEPD" log export --help) || fail "khepd log export --help exited $?"
grep -q -- "--mcap" <<<"$export_help" || fail "--help does not name --mcap"
pass "usage errors exit 2 and write nothing"
