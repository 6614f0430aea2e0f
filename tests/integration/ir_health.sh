# IR sensor health end to end (issue 8: a stuck IR sensor stopped the food
# mission cold): khepd run --sim box with --stuck-sensor 2 (khep-sim reads
# 1023 on the front-left sensor for the whole run; dead reckoning, so the
# test is about the monitor and the behaviours, not the filter). khepd logs
# the sensor as stuck with its mission time, ignores it, and the mission
# still delivers food; summary.json counts it; a replay of the .klog takes
# the same decisions (pipeline.txt identical, the health events in it).
. "$(dirname "$0")/lib.sh" "$@"
out=$TMP/run
KHEP_SIM=$SIM "$KHEPD" run --sim box --fast --seed 1 --duration 90s --mode dead-reckoning \
  --stuck-sensor 2 --out "$out" --status plain --wall-limit 120s >"$TMP/stdout" 2>&1 ||
  { cat "$TMP/stdout"; fail "khepd run exited $?"; }
grep -E "^khepd: (t [0-9.]+ s: IR sensor|mission)" "$TMP/stdout" || true
grep -Eq "^khepd: t [0-9]+\.[0-9]{3} s: IR sensor 2 stuck at 1023 .*: ignored$" "$TMP/stdout" ||
  fail "no log line for the stuck sensor 2"
python3 - "$out" <<'PY' || fail "summary.json"
import json, sys
s = json.load(open(sys.argv[1] + "/summary.json"))
h = s["ir_health"]
assert h["stuck"] == 1 and h["dead"] == 0 and h["recovered"] == 0, h
assert h["ignored_at_end"] == [2], h
assert len(h["sensors"]) == 8 and h["sensors"][2]["stuck"] == 1, h
assert all(h["sensors"][k]["stuck"] + h["sensors"][k]["dead"] == 0 for k in range(8) if k != 2), h
e = h["events"]
assert len(e) == 1 and e[0]["sensor"] == 2 and e[0]["state"] == "stuck" and e[0]["value"] == 1023, e
assert 0 < e[0]["t_s"] < 30, e
assert s["food_delivered"] >= 1, s["food_delivered"]
print("sensor 2 flagged stuck at t %.2f s; %d food delivered" % (e[0]["t_s"], s["food_delivered"]))
PY
grep -q "^ir_health: stuck 1, dead 0" "$out/summary.txt" || fail "summary.txt has no ir_health line"
"$KHEPD" replay "$out/khepd.klog" --out "$TMP/r1" >"$TMP/r1.txt" || fail "replay"
for f in pipeline.txt trajectory_estimate.tum estimate.csv map.pgm; do
  cmp "$out/$f" "$TMP/r1/$f" || fail "replay differs from the run in $f"
done
grep -q "^ir_health_event: t [0-9.]* s: IR sensor 2 stuck" "$TMP/r1/pipeline.txt" || fail "replay: no health event"
pass "stuck sensor 2: flagged at $(grep -o 't [0-9.]* s: IR sensor 2' "$out/pipeline.txt" | head -1), $(field "$out/pipeline.txt" food_delivered) food delivered; replay identical"
