# Exploration for mapping (--task explore) against khep-sim: the empty box,
# true poses for the map (map-only), 120 s of robot time. The walls come
# first, then frontiers; the map it leaves is scored by khep-eval against
# the true walls: F1 within one cell >= 0.85 and explored >= 64 %. The IR
# wander on the same seed and time reaches neither (seeds 5 and 6: F1 +-1
# 0.63 and 0.51, explored 60 % and 54 %; explore: 0.96, 69 % and 71 %). The
# run ends with the wheels stopped and no exception; a replay of its log
# gives the same decisions.
. "$(dirname "$0")/lib.sh" "$@"
out=$TMP/run
"$KHEPD" run --sim box --fast --seed 5 --duration 120s --mode map-only --task explore --out "$out" \
  --status plain --wall-limit 120s >"$TMP/stdout" 2>&1 || { cat "$TMP/stdout"; fail "khepd run exited $?"; }
grep "^khepd: explore" "$TMP/stdout" || true
grep -q "^khepd: explore t_s=0.000 wall-follow: walls first" "$TMP/stdout" || fail "no walls-first line"
grep -q "^khepd: explore t_s=[0-9.]* frontier: loop closed" "$TMP/stdout" ||
  fail "the follow round the box did not close its loop"
grep -q "^khepd: wheels stopped (STOP acknowledged)" "$TMP/stdout" || fail "wheels not stopped at the end"
! grep -qiE "terminate|exception|what\(\)" "$TMP/stdout" || fail "an exception in the output"
[ "$(field "$out/pipeline.txt" task)" = explore ] || fail "task not explore"
grep -q "^explore: wall_follows=[1-9]" "$out/pipeline.txt" || fail "no explore counters"
KHEP_SIM="$SIM" "$(dirname "$0")/../../tools/eval/khep-eval" score "$out" --json "$TMP/score.json" \
  >"$TMP/score.txt" || { cat "$TMP/score.txt"; fail "khep-eval score exited $?"; }
python3 - "$TMP/score.json" <<'PY' || fail "map below the bounds"
import json, sys
s = json.load(open(sys.argv[1]))
f1, explored = s["map_f1_within_1_cell"], s["map_explored_fraction"]
print("map F1 +-1 %.3f, explored %.1f %%, collisions %s" % (f1, 100 * explored, s["collisions"]))
sys.exit(0 if f1 >= 0.85 and explored >= 0.64 else 1)
PY
"$KHEPD" replay "$out/khepd.klog" --out "$TMP/replay" --quiet || fail "replay"
cmp -s "$out/pipeline.txt" "$TMP/replay/pipeline.txt" || fail "replay differs in pipeline.txt"
pass "explore: walls first, then frontiers; the box mapped above the bounds; wheels stopped; replay identical"
