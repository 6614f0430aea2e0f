# khepd run --map FILE: the mission on a map khepd built in an earlier run.
# The map (data/iar2016-wander-3m/map.yaml, map.pgm) is OUT/map.yaml of
#   khepd run --sim iar2016 --mode map-only --task wander --fast --duration 3m --seed 101
# (revision a4a7c3a): 5 mm cells from origin (0.115, 0.09) m where the world's map has
# 10 mm from (0, 0), walls with gaps, 33 % unknown. On it, in the simulated iar2016, the
# mission collects food and drops it off within 10 cm of the nest (khep-eval score: the
# true distances); a replay with the map file gone gives the run's command digest (the
# log holds the map). Then the errors, each exit 2 with nothing started: a missing
# file, a bad field, a start pose outside the map or on an occupied cell, no world.
# And a map too big to keep whole in the log: its replay reads the file, and refuses
# it once its cells changed.
. "$(dirname "$0")/lib.sh" "$@"
data=$(cd "$(dirname "$0")/data/iar2016-wander-3m" && pwd)
mkdir -p "$TMP/maps"
cp "$data/map.yaml" "$data/map.pgm" "$TMP/maps/"

out=$TMP/run
"$KHEPD" run --sim iar2016 --map "$TMP/maps/map.yaml" --mode localise --task mission --fast \
  --seed 3 --duration 120s --out "$out" --status off --wall-limit 120s >"$TMP/stdout" 2>&1 ||
  { cat "$TMP/stdout"; fail "khepd run --map exited $?"; }
grep -E "^khepd: (map|mission|drop-off)" "$TMP/stdout"
grep -q "^khepd: map $TMP/maps/map.yaml: 268 x 167 cells of 5.0 mm, x 0.115 to 1.455 m, y 0.090 to 0.925 m, 33 % unknown (in place of iar2016's map)" \
  "$TMP/stdout" || fail "no line naming the map in use"
KHEP_SIM="$SIM" "$(dirname "$0")/../../tools/eval/khep-eval" score "$out" --json "$TMP/score.json" \
  >"$TMP/score.txt" || { cat "$TMP/score.txt"; fail "khep-eval score exited $?"; }
grep "TRUE nest distance" "$TMP/score.txt"
python3 - "$TMP/score.json" <<'PY' || fail "the mission on the built map"
import json, sys
s = json.load(open(sys.argv[1]))
assert s["food_delivered"] >= 1, s["food_delivered"]
assert s["dropoffs_within_10cm"] >= 1, (s["dropoffs"], s["dropoffs_within_10cm"])
print("food delivered %d, %d of %d drop-offs within 10 cm (true), ATE %.0f mm"
      % (s["food_delivered"], s["dropoffs_within_10cm"], s["dropoffs"],
         s["ate_position_rmse_m"] * 1000))
PY
# The log keeps the map whole: the replay needs no file.
rm "$TMP/maps/map.yaml" "$TMP/maps/map.pgm"
"$KHEPD" replay "$out/khepd.klog" --out "$TMP/replay" --quiet || fail "replay exited $?"
run_digest=$(field "$out/pipeline.txt" command_digest)
[ -n "$run_digest" ] || fail "no command_digest in the run's pipeline.txt"
[ "$(field "$TMP/replay/pipeline.txt" command_digest)" = "$run_digest" ] ||
  fail "replay digest $(field "$TMP/replay/pipeline.txt" command_digest), run $run_digest"
pass "mission on a built map, replayed without the file (digest $run_digest)"

# Errors: exit 2, the file and the fault named, nothing started.
cp "$data/map.yaml" "$data/map.pgm" "$TMP/maps/"
expect_refusal() {  # NAME TEXT ARGS...: exit 2, TEXT on stderr, no output folder
  local name=$1 text=$2; shift 2
  local o=$TMP/err-$name
  "$KHEPD" run --out "$o" --duration 5s --status off "$@" >"$TMP/$name.out" 2>"$TMP/$name.err"
  local rc=$?
  [ "$rc" = 2 ] || { cat "$TMP/$name.err"; fail "$name: exit $rc, not 2"; }
  grep -qF -- "$text" "$TMP/$name.err" || { cat "$TMP/$name.err"; fail "$name: no '$text'"; }
  [ ! -e "$o" ] || fail "$name: $o was made"
  echo "$name: $(cat "$TMP/$name.err")"
}
expect_refusal missing "--map: $TMP/maps/none.yaml: cannot open a map YAML file" \
  --sim iar2016 --map "$TMP/maps/none.yaml"
sed 's/^resolution: .*/resolution: -0.005/' "$TMP/maps/map.yaml" >"$TMP/maps/bad.yaml"
expect_refusal bad_field "$TMP/maps/bad.yaml" --sim iar2016 --map "$TMP/maps/bad.yaml"
grep -q "resolution" "$TMP/bad_field.err" || fail "bad_field: the field is not named"
sed 's/^origin: .*/origin: [2.0, 0.09, 0]/' "$TMP/maps/map.yaml" >"$TMP/maps/away.yaml"
expect_refusal outside "$TMP/maps/away.yaml: the world's start pose (0.850, 0.280) m lies outside the map, which covers x 2.000 to 3.340 m" \
  --sim iar2016 --map "$TMP/maps/away.yaml"
# A 0.2 m square of wall with one free cell, around iar2016's start (0.85, 0.28).
python3 - "$TMP/maps" <<'PY'
import sys
d = sys.argv[1]
px = bytearray([0] * 1600)
px[0] = 254
open(d + "/wall.pgm", "wb").write(b"P5\n40 40\n255\n" + bytes(px))
open(d + "/wall.yaml", "w").write("image: wall.pgm\nresolution: 0.005\norigin: [0.7475, 0.1775, 0]\n")
PY
expect_refusal occupied "$TMP/maps/wall.yaml: the world's start pose (0.850, 0.280) m is on an occupied cell (20, 20)" \
  --sim iar2016 --map "$TMP/maps/wall.yaml"
expect_refusal no_world "needs a world" --port /dev/null --map "$TMP/maps/map.yaml"
printf 'navigation:\n  map: %s\n' "$TMP/maps/none.yaml" >"$TMP/cfg.yaml"
expect_refusal config_field "--map: $TMP/maps/none.yaml: cannot open" --sim iar2016 --config "$TMP/cfg.yaml"
pass "bad maps refused before anything started"

# A map whose cells take more than the log keeps (48 KiB of run lengths):
# 180 x 180 cells of a checkerboard (about 64 kB of them). Its replay reads the file, and refuses a changed one.
python3 - "$TMP/maps" <<'PY'
import sys
d = sys.argv[1]
w = h = 180
px = bytearray(w * h)
for y in range(h):
    for x in range(w):
        px[(h - 1 - y) * w + x] = 254 if (x + y) % 2 else 205
open(d + "/big.pgm", "wb").write(b"P5\n%d %d\n255\n" % (w, h) + bytes(px))
open(d + "/big.yaml", "w").write("image: big.pgm\nresolution: 0.005\norigin: [0.0, 0.0, 0]\n")
PY
big=$TMP/big
"$KHEPD" run --sim iar2016 --map "$TMP/maps/big.yaml" --mode dead-reckoning --task idle --fast \
  --duration 3s --out "$big" --status off >"$TMP/big.out" 2>&1 || { cat "$TMP/big.out"; fail "big map run exited $?"; }
"$KHEPD" replay "$big/khepd.klog" --quiet --out "$TMP/big-replay" || fail "big map replay exited $?"
[ "$(field "$TMP/big-replay/pipeline.txt" command_digest)" = "$(field "$big/pipeline.txt" command_digest)" ] ||
  fail "big map: replay digest differs"
python3 - "$TMP/maps/big.pgm" <<'PY'
import sys
b = bytearray(open(sys.argv[1], "rb").read())
b[-1] = 0  # one cell becomes a wall
open(sys.argv[1], "wb").write(bytes(b))
PY
"$KHEPD" replay "$big/khepd.klog" --quiet 2>"$TMP/changed.err"
rc=$?
[ "$rc" = 2 ] || { cat "$TMP/changed.err"; fail "changed map: replay exit $rc, not 2"; }
grep -q "$TMP/maps/big.yaml: the map changed since the run (CRC-32 of its cells 0x[0-9a-f]* then, 0x[0-9a-f]* now)" \
  "$TMP/changed.err" || { cat "$TMP/changed.err"; fail "changed map: no message naming it"; }
cat "$TMP/changed.err"
pass "a map too big for the log replays by its digest, and a changed one is refused"
