# Every navigation mode runs against khep-sim and writes its outputs:
# localise (known and unknown start), map-only (the map from the true poses,
# built after the sim ended; a replay with the truth rebuilds it), baseline-2016
# and dead reckoning; the simulator options reach khep-sim (a kidnap in its
# events, a dead sensor reading 0); replays of every log equal the run.
. "$(dirname "$0")/lib.sh" "$@"
run() {  # run NAME ARGS...
  local name=$1; shift
  "$KHEPD" run --sim iar2016 --fast --seed 2 --duration 8s --out "$TMP/$name" --status off \
    --wall-limit 120s "$@" >"$TMP/$name.txt" 2>&1 || { cat "$TMP/$name.txt"; fail "$name: exit $?"; }
  [ -s "$TMP/$name/summary.json" ] || fail "$name: no summary.json"
  "$KHEPD" replay "$TMP/$name/khepd.klog" --out "$TMP/$name.replay" --quiet || fail "$name: replay"
  for f in pipeline.txt trajectory_estimate.tum estimate.csv; do
    cmp -s "$TMP/$name/$f" "$TMP/$name.replay/$f" || fail "$name: replay differs in $f"
  done
}
json() { python3 -c "import json,sys; print(json.load(open(sys.argv[1]))[sys.argv[2]])" "$1" "$2"; }

run localise --mode localise
[ "$(json "$TMP/localise/summary.json" mode)" = localise ] || fail "localise: mode"
[ "$(field "$TMP/localise/pipeline.txt" start)" = known ] || fail "localise: start"
awk -F, 'NR > 1 && $7 == 0 { bad = 1 } END { exit bad }' "$TMP/localise/estimate.csv" ||
  fail "localise: a row without particles"
# Column 10: the cloud's modes (of at least 10 % of the weight): a known start is one.
awk -F, 'NR > 1 && $10 < 1 { bad = 1 } END { exit bad }' "$TMP/localise/estimate.csv" ||
  fail "localise: a row without a mode"

run unknown --mode localise --start unknown --task idle
awk -F, 'NR == 2 { exit !($7 >= 1000 && $8 == 0) }' "$TMP/unknown/estimate.csv" ||
  fail "unknown start: the first estimate is not a global, unconfident cloud"
awk -F, 'NR == 2 { exit !($10 == 0) }' "$TMP/unknown/estimate.csv" ||
  fail "unknown start: the uniform cloud has a mode of 10 % of the weight"

run maponly --mode map-only --task wander
[ "$(json "$TMP/maponly/summary.json" map_built)" = True ] || fail "map-only: no map"
for f in map.yaml map.pgm map.png; do [ -s "$TMP/maponly/$f" ] || fail "map-only: no $f"; done
grep -q "^image: map.pgm" "$TMP/maponly/map.yaml" || fail "map-only: map.yaml does not name map.pgm"
for f in map.yaml map.pgm; do
  cmp -s "$TMP/maponly/$f" "$TMP/maponly.replay/$f" || fail "map-only: replay map differs in $f"
done

run baseline --mode baseline-2016 --task wander
[ "$(json "$TMP/baseline/summary.json" mode)" = baseline-2016 ] || fail "baseline: mode"

run deadrec --mode dead-reckoning --kidnap 4:0.5,0.4,0 --dead-sensor 3
grep -q " kidnap" "$TMP/deadrec/sim/events.log" || fail "--kidnap did not reach khep-sim"
awk -F, 'NR > 1 && $10 != 0 { bad = 1 } END { exit bad }' "$TMP/deadrec/estimate.csv" ||
  fail "dead reckoning: modes without a filter"
"$KHEPD" log export "$TMP/deadrec/khepd.klog" --csv -o "$TMP/deadrec.csv" || fail "export"
# Column 7 is ir3 (t_ms,left,right,ir0..ir7,...).
awk -F, 'NR > 1 && $7 != 0 { bad = 1 } END { exit bad }' "$TMP/deadrec.csv" ||
  fail "--dead-sensor 3 did not reach khep-sim"
awk -F, 'NR > 1 && $5 != 0 { ok = 1 } END { exit !ok }' "$TMP/deadrec.csv" || fail "every sensor dead?"
pass "modes localise (known, unknown), map-only, baseline-2016, dead-reckoning; sim options forwarded; replays identical"
