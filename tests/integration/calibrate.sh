# khepd calibrate end to end on a real khep-sim over a real pty: a robot
# whose IR gains and floors are fixed (data/fixed-sensors.yaml) is
# calibrated in iar2016; each floor must come back within 3 counts and each
# gain within 8 % (the sim's smooth curve against the host's piecewise
# table leaves about -3 %), the exponent within 0.9..1.1 (the robot has the
# host's curve). Then khepd run --ir-calibration reads the file (its replay
# identical), and a bad file is exit 2 naming the file and the field, with
# nothing run.
. "$(dirname "$0")/lib.sh" "$@"
here=$(cd "$(dirname "$0")" && pwd)
out=$TMP/cal
KHEP_SIM=$SIM "$KHEPD" calibrate --sim iar2016 --fast --seed 5 \
  --sim-robot "$here/data/fixed-sensors.yaml" --out "$out" --status off --wall-limit 60s \
  >"$TMP/stdout" 2>&1 || { cat "$TMP/stdout"; fail "khepd calibrate exited $?"; }
grep "^khepd: IR sensor" "$TMP/stdout" || fail "no per-sensor lines"
grep -q "^khepd: IR calibration in $out/ir_calibration.yaml" "$TMP/stdout" || fail "no file named"
python3 - "$out" <<'PY' || fail "the fit is out of bounds"
import re, sys
d = sys.argv[1]
truth = open(d + "/sim/params.yaml").read()
gains = [float(x) for x in re.search(r"^ir_gain: \[(.*)\]", truth, re.M).group(1).split(",")]
floors = [float(x) for x in re.search(r"^ir_floor: \[(.*)\]", truth, re.M).group(1).split(",")]
text = open(d + "/ir_calibration.yaml").read()
assert text.count("format: khepd-ir-calibration 1") == 1
rows = re.findall(r"\{sensor: (\d), floor_raw: (\d+), gain: ([0-9.]+), curve_exponent: ([0-9.]+)",
                  text)
assert len(rows) == 8, rows
for k, f, g, e in rows:
    k, f, g, e = int(k), float(f), float(g), float(e)
    print("sensor %d: floor %.0f (true %.0f), gain %.3f (true %.3f, %+.1f %%), exponent %.3f"
          % (k, f, floors[k], g, gains[k], 100 * (g / gains[k] - 1), e))
    assert abs(f - floors[k]) <= 3, k
    assert abs(g / gains[k] - 1) <= 0.08, k
    assert 0.9 <= e <= 1.1, k
PY
"$KHEPD" replay "$out/khepd.klog" --out "$TMP/r0" >/dev/null || fail "replay of the calibration"
cmp "$out/pipeline.txt" "$TMP/r0/pipeline.txt" || fail "the calibration's replay differs"

run=$TMP/run
KHEP_SIM=$SIM "$KHEPD" run --sim iar2016 --fast --seed 5 --duration 8s \
  --sim-robot "$here/data/fixed-sensors.yaml" --ir-calibration "$out/ir_calibration.yaml" \
  --out "$run" --status off --wall-limit 60s >"$TMP/run.txt" 2>&1 ||
  { cat "$TMP/run.txt"; fail "khepd run --ir-calibration exited $?"; }
"$KHEPD" replay "$run/khepd.klog" --out "$TMP/r1" >/dev/null || fail "replay"
cmp "$run/pipeline.txt" "$TMP/r1/pipeline.txt" || fail "the run's replay differs (calibration not in the log?)"

sed 's/gain: [0-9.]*/gain: 9/' "$out/ir_calibration.yaml" >"$TMP/bad.yaml"
rc=0
KHEP_SIM=$SIM "$KHEPD" run --sim iar2016 --fast --duration 5s --ir-calibration "$TMP/bad.yaml" \
  --out "$TMP/bad" --status off >"$TMP/bad.txt" 2>&1 || rc=$?
cat "$TMP/bad.txt"
[ "$rc" = 2 ] || fail "a bad calibration file: exit $rc, not 2"
grep -q "^khepd: $TMP/bad.yaml: field 'sensors\[0\].gain': value 9 out of range" "$TMP/bad.txt" ||
  fail "the error does not name the file and the field"
[ ! -e "$TMP/bad/khepd.klog" ] || fail "a bad calibration file: something ran"
pass "calibrated 8 sensors within bounds ($(grep -c '^khepd: IR sensor' "$TMP/stdout") lines), run and replay with the file, bad file refused"
