# --mode slam --task mission: map first, then the mission on the map slam
# built, in one run. iar2016, tuning seed 101, a 90 s mapping budget,
# 3 min of robot time. Checks: mapping ends at 90 s for the budget and
# khepd says so; the wheels are commanded to 0 at the switch; the frozen
# map is written as OUT/slam_map.yaml (a map --map takes: a short run
# localises on it); after the switch the pose is the localiser's, not the
# slam filter's; the mission delivers food (the simulator's count: 2 food
# in one drop-off, 36 mm from the nest, when this test was written; at
# least 1 is required) and its drop-offs are scored; summary.json holds
# both phases; a replay gives the same commands and the same map.
. "$(dirname "$0")/lib.sh" "$@"
EVAL="$(dirname "$0")/../../tools/eval/khep-eval"
out=$TMP/run
"$KHEPD" run --sim iar2016 --fast --seed 101 --duration 3m --mode slam --task mission --map-time 90s \
  --out "$out" --status off --wall-limit 120s >"$TMP/stdout" 2>&1 ||
  { cat "$TMP/stdout"; fail "khepd run exited $?"; }
grep "^khepd: mapping ended\|^khepd: map frozen" "$TMP/stdout"
grep -q "^khepd: mapping ended at mission time 90.00 s (mapping time of 90 s reached): wheels stopped" \
  "$TMP/stdout" || fail "no line on the end of mapping"
grep -q "^khepd: map frozen as $out/slam_map.yaml" "$TMP/stdout" || fail "no line on the frozen map"
grep -q "^khepd: wheels stopped (STOP acknowledged)" "$TMP/stdout" || fail "wheels not stopped at the end"
! grep -qiE "terminate|exception|what\(\)" "$TMP/stdout" || fail "an exception in the output"
[ -s "$out/slam_map.yaml" ] && [ -s "$out/slam_map.pgm" ] || fail "no slam_map.yaml + .pgm"
[ "$(field "$out/pipeline.txt" mapping_end_s)" = 90.000 ] || fail "mapping_end_s is not 90.000"
# The switch's TELEMETRY (90.000 s) stops the wheels; the slam filter's rows
# end there and the localiser's begin.
python3 - "$out/estimate.csv" "$out/khepd.klog" <<'PY' || fail "the pose after the switch is not the localiser's"
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
before = [r for r in rows if float(r["t_s"]) <= 90.0]
after = [r for r in rows if float(r["t_s"]) > 90.0]
assert before and after, "no rows on both sides of the switch"
assert all(r["stage"] == "slam" for r in before), "a row before the switch not from slam"
assert all(r["stage"] in ("tracking", "local", "global") for r in after), \
    "a row after the switch not from the localiser: %s" % {r["stage"] for r in after}
print("estimate: %d rows from slam, %d from the localiser" % (len(before), len(after)))
PY
python3 - "$out/summary.json" <<'PY' || fail "summary.json lacks the mapping phase"
import json, sys
s = json.load(open(sys.argv[1]))
m = s["mapping"]
assert m["budget_s"] == 90 and m["end_s"] == 90.0 and m["failure"] is None, m
assert "90 s" in m["reason"], m
assert s["returns"]["started"] >= 1, s["returns"]
PY
KHEP_SIM="$SIM" "$EVAL" score "$out" --json "$TMP/score.json" >"$TMP/score.txt" ||
  { cat "$TMP/score.txt"; fail "khep-eval score exited $?"; }
python3 - "$TMP/score.json" <<'PY' || fail "no food collected on the map slam built"
import json, sys
s = json.load(open(sys.argv[1]))
print("food delivered (simulator) %s, drop-offs %s (%s within 10 cm), mapping ended at %s s, "
      "mission food/min %.2f, ATE %.1f mm"
      % (s["food_delivered"], s["dropoffs"], s["dropoffs_within_10cm"], s["mapping_end_s"],
         s["mission_food_per_minute"], 1e3 * s["ate_position_rmse_m"]))
sys.exit(0 if s["food_delivered"] >= 1 and s["mapping_end_s"] == 90.0 and s["dropoffs"] >= 1 else 1)
PY
"$KHEPD" replay "$out/khepd.klog" --out "$TMP/replay" --quiet || fail "replay"
[ "$(field "$TMP/replay/pipeline.txt" command_digest)" = "$(field "$out/pipeline.txt" command_digest)" ] ||
  fail "the replay's command digest differs"
cmp -s "$out/slam_map.pgm" "$TMP/replay/slam_map.pgm" || fail "the replay froze another map"
# The frozen map is one --map takes.
"$KHEPD" run --sim iar2016 --fast --seed 101 --duration 5s --map "$out/slam_map.yaml" \
  --out "$TMP/reuse" --status off --wall-limit 60s >"$TMP/reuse.txt" 2>&1 ||
  { cat "$TMP/reuse.txt"; fail "--map on slam_map.yaml exited $?"; }
grep -q "^khepd: map $out/slam_map.yaml: " "$TMP/reuse.txt" || fail "--map did not describe the map"
pass "slam mission: mapped 90 s, switched with the wheels stopped, food collected on that map; replay identical"
