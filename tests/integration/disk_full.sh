# A write that fails stops the run: the wheels first (STOP acknowledged),
# then exit 1 with the file and the errno text named, summary.json saying
# so, and the klog whole up to its last complete record. Real faults, no
# root needed: a file size limit (ulimit -f: the klog's write fails with
# EFBIG), /dev/full under an output file's name (ENOSPC mid-run and at the
# end); as root, also a real full filesystem (a small tmpfs).
. "$(dirname "$0")/lib.sh" "$@"

# check_stop NAME OUT STDOUT FILE ERRNO_TEXT: exit 1 was seen by the caller;
# the wheel stop comes before the failure line, which names FILE and
# ERRNO_TEXT, summary.json has exit_code 1 and the failure, and the klog
# reads back with no damage.
check_stop() {
  local name=$1 out=$2 txt=$3 file=$4 why=$5
  local stop_line fail_line
  stop_line=$(grep -n "wheels stopped (STOP acknowledged)" "$txt" | head -1 | cut -d: -f1)
  fail_line=$(grep -n "khepd: .*$file.*: $why" "$txt" | head -1 | cut -d: -f1)
  [ -n "$stop_line" ] || fail "$name: no confirmed wheel stop"
  [ -n "$fail_line" ] || fail "$name: no message naming $file and '$why'"
  [ "$stop_line" -lt "$fail_line" ] || fail "$name: the failure was told before the wheel stop"
  grep -q "run failed (exit 1): .*$file" "$txt" || fail "$name: no closing failure line"
  grep -q '"exit_code": 1' "$out/summary.json" || fail "$name: summary.json exit code"
  grep -q "\"failure\": \".*$file.*$why" "$out/summary.json" || fail "$name: summary.json failure"
  "$KHEPD" log info "$out/khepd.klog" >"$out.info" || fail "$name: log info"
  [ "$(field "$out.info" log_torn_tail_bytes)" = 0 ] || fail "$name: torn tail"
  [ "$(field "$out.info" log_corrupt_records)" = 0 ] || fail "$name: corrupt records"
}

# The klog over a file size limit of 16 kB (about 2.3 s of robot time;
# the simulator's own files stay below it).
out=$TMP/fsize
(ulimit -f 16 && exec "$KHEPD" run --sim "$WORLD_NAME" --fast --duration 20s --out "$out" \
  --status off) >"$TMP/fsize.txt" 2>&1
rc=$?
cat "$TMP/fsize.txt"
[ "$rc" = 1 ] || fail "klog over ulimit -f: exit $rc"
check_stop "klog over ulimit -f" "$out" "$TMP/fsize.txt" khepd.klog "File too large"
grep -q "the log is whole up to there" "$TMP/fsize.txt" || fail "klog: no word on the log"
t=$(field "$out.info" duration_robot_s)
awk -v t="$t" 'BEGIN { exit !(t > 1 && t < 5) }' || fail "klog: robot time $t s"
pass "klog over a file size limit: stopped at $t s of robot time, wheels first, exit 1"

# An output written along the way, and one written at the end, on a full
# device.
for f in trajectory_estimate.tum pipeline.txt; do
  out=$TMP/full-$f
  mkdir -p "$out"
  ln -s /dev/full "$out/$f"
  "$KHEPD" run --sim "$WORLD_NAME" --fast --duration 3s --out "$out" --status off \
    >"$TMP/$f.txt" 2>&1
  rc=$?
  cat "$TMP/$f.txt"
  [ "$rc" = 1 ] || fail "$f on /dev/full: exit $rc"
  check_stop "$f on /dev/full" "$out" "$TMP/$f.txt" "$f" "No space left on device"
  # The closing lines list it apart, not among the outputs written.
  listed=$(grep "^khepd: outputs in " "$TMP/$f.txt" | sed "s|^khepd: outputs in $out: ||")
  [ -n "$listed" ] && ! grep -q "$f" <<<"$listed" || fail "$f listed as written: $listed"
  grep -q "^khepd: not written (or not whole): $f" "$TMP/$f.txt" || fail "$f not listed apart"
  pass "$f on a full device: wheels stopped, $f named, exit 1"
done
# The end-of-run file was written after a whole run; the one along the way
# stopped it early (its first write fails at about 1.5 s of robot time).
[ "$(field "$TMP/full-trajectory_estimate.tum.info" duration_robot_s | cut -d. -f1)" -lt 3 ] ||
  fail "trajectory on /dev/full: the run did not stop early"

# A real full filesystem: root only (mount), skipped otherwise. 128 kB fills
# at about 6 s of robot time, after the start's outputs (the localisability
# layer) are written.
mnt=$TMP/tmpfs
mkdir -p "$mnt"
if [ "$(id -u)" = 0 ] && mount -t tmpfs -o size=128k khep-disk-full "$mnt" 2>/dev/null; then
  "$KHEPD" run --sim "$WORLD_NAME" --fast --duration 60s --out "$mnt/run" --status off \
    >"$TMP/tmpfs.txt" 2>&1
  rc=$?
  cat "$TMP/tmpfs.txt"
  "$KHEPD" log info "$mnt/run/khepd.klog" >"$TMP/tmpfs.info"
  umount "$mnt"
  [ "$rc" = 1 ] || fail "128 kB tmpfs: exit $rc"
  grep -q "wheels stopped (STOP acknowledged)" "$TMP/tmpfs.txt" || fail "tmpfs: no wheel stop"
  grep -q "run failed (exit 1): .*No space left on device" "$TMP/tmpfs.txt" ||
    fail "tmpfs: no failure naming ENOSPC"
  [ "$(field "$TMP/tmpfs.info" log_torn_tail_bytes)" = 0 ] || fail "tmpfs: torn tail"
  pass "a 128 kB tmpfs fills: wheels stopped, exit 1 ($(grep -o 'run failed.*' "$TMP/tmpfs.txt"))"
else
  echo "SKIP: a full tmpfs (needs root and mount)"
fi
