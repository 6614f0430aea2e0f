# The committed arenas and robot variants as a user meets them, through the
# real programs: every world with every robot passes khep-sim --print-world
# (the loader khepd uses), the open arenas' generator remakes the committed
# files byte for byte, a bad robot file is refused (exit 2) naming the file
# and the field by khep-sim and by khepd run --sim --sim-robot, a short
# lockstep mission runs with a variant, which the simulator records, and
# khep-eval --robot runs one and puts it in the arena table's row.
# Usage: bash worlds_robots.sh KHEPD KHEP_SIM (from tests/, as ctest runs it).
. "$(dirname "$0")/../integration/lib.sh" "$@"
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
KHEPD=$(realpath "$KHEPD")
SIM=$(realpath "$SIM")
cd "$ROOT" || fail "no source tree"

n=0
for w in tools/sim/worlds/*.yaml; do
  for r in "" tools/sim/robots/*.yaml; do
    "$SIM" --print-world --world "$w" ${r:+--robot "$r"} >"$TMP/w.json" 2>"$TMP/w.err" ||
      fail "$w ${r:+with $r}: $(cat "$TMP/w.err")"
    n=$((n + 1))
  done
done
[ "$n" -ge 56 ] || fail "only $n world x robot combinations (7 worlds x 8 robots expected)"
pass "$n world x robot combinations load"

python3 tools/sim/worlds/make_open_arenas.py --out "$TMP/gen" >/dev/null || fail "generator"
for w in widebox tworooms lroom pillars; do
  for f in "$w.yaml" "maps/$w.yaml" "maps/$w.pgm"; do
    cmp -s "$TMP/gen/$f" "tools/sim/worlds/$f" || fail "tools/sim/worlds/$f differs from what make_open_arenas.py makes"
  done
done
pass "make_open_arenas.py remakes the committed arenas"

"$SIM" --print-world --world tools/sim/worlds/box.yaml --robot tests/sim/robots/bad_rays.yaml \
  >/dev/null 2>"$TMP/bad.err"
code=$?
[ "$code" -eq 2 ] || fail "khep-sim took a bad robot file (exit $code)"
grep -q "tests/sim/robots/bad_rays.yaml: field 'ir.rays'" "$TMP/bad.err" ||
  fail "khep-sim's message names neither file nor field: $(cat "$TMP/bad.err")"
# Whole, then searched: grep -q on the pipe can exit before khep-sim has
# written the rest, and under pipefail its SIGPIPE failed the check.
sim_help=$("$SIM" --help) || fail "khep-sim --help exited $?"
grep -q -- "--robot" <<<"$sim_help" || fail "khep-sim --help has no --robot"
pass "khep-sim refuses a bad robot file: $(cat "$TMP/bad.err")"

export KHEP_SIM="$SIM"
"$KHEPD" run --sim tworooms --sim-robot tests/sim/robots/bad_seed.yaml --fast --duration 5s \
  --out "$TMP/bad-run" --status off >"$TMP/bad-run.out" 2>"$TMP/bad-run.err"
code=$?
[ "$code" -eq 2 ] || fail "khepd run with a bad robot file: exit $code, expected 2"
grep -q "bad_seed.yaml: field 'noise.seed'" "$TMP/bad-run.err" ||
  fail "khepd does not pass on the simulator's message: $(cat "$TMP/bad-run.err")"
pass "khepd run --sim-robot BAD: exit 2, $(head -1 "$TMP/bad-run.err")"

"$KHEPD" run --sim-robot tools/sim/robots/curve2.yaml --port /dev/null --duration 1s \
  >/dev/null 2>"$TMP/nosim.err"
code=$?
[ "$code" -eq 2 ] || fail "--sim-robot without --sim: exit $code, expected 2"

"$KHEPD" run --sim tworooms --sim-robot tools/sim/robots/curve2.yaml --fast --duration 5s \
  --out "$TMP/run" --status off >"$TMP/run.out" 2>"$TMP/run.err" ||
  fail "khepd run --sim tworooms --sim-robot curve2: $(tail -3 "$TMP/run.err")"
[ "$(field "$TMP/run/sim/params.yaml" robot)" = curve2 ] || fail "params.yaml names no robot curve2"
[ "$(field "$TMP/run/sim/params.yaml" ir_curve_floor)" = 36 ] || fail "params.yaml: not curve2's floor"
grep -q "start world=tworooms seed=1 robot=curve2" "$TMP/run/sim/events.log" ||
  fail "events.log: no start event with the robot"
pass "khepd run --sim tworooms --sim-robot curve2: 5 s, the simulator ran robot curve2"

# khep-eval --robot: a trial with a variant, named in its report and in the
# arena table; an unknown robot is exit 2 naming the robots there are.
E=tools/eval/khep-eval
"$E" --world tworooms --robot nosuch --mode localise --seeds 1 --duration 5s \
  --khepd "$KHEPD" --khep-sim "$SIM" --out "$TMP/eval-bad" >/dev/null 2>"$TMP/eval-bad.err"
code=$?
[ "$code" -eq 2 ] || fail "khep-eval --robot nosuch: exit $code, expected 2"
grep -q "robot 'nosuch'.*curve2" "$TMP/eval-bad.err" || fail "khep-eval: $(cat "$TMP/eval-bad.err")"
"$E" --world tworooms --robot sloppy --mode localise --seeds 1 --duration 5s --jobs 1 \
  --no-plots --progress off --khepd "$KHEPD" --khep-sim "$SIM" --out "$TMP/eval" \
  >"$TMP/eval.out" 2>&1 || fail "khep-eval --robot sloppy: $(tail -3 "$TMP/eval.out")"
python3 - "$TMP/eval/seed-1/eval-run.json" "$ROOT/tools/sim/robots/sloppy.yaml" <<'PY' ||
import json, sys
cmd = json.load(open(sys.argv[1]))["command"]
sys.exit(0 if cmd[cmd.index("--sim-robot") + 1] == sys.argv[2] else 1)
PY
  fail "khep-eval did not pass --sim-robot sloppy.yaml to khepd"
[ "$(field "$TMP/eval/seed-1/sim/params.yaml" robot)" = sloppy ] || fail "the seed ran no sloppy robot"
"$E" compare --table arena "$TMP/eval" >"$TMP/table.md" || fail "compare --table arena"
grep -q "^| tworooms | sloppy | 1 x 5 | 0 | 0 | 0 | 0 |" "$TMP/table.md" ||
  fail "arena table row: $(cat "$TMP/table.md")"
pass "khep-eval --robot sloppy: $(sed -n 3p "$TMP/table.md")"

# khep-sim --ir-table --robot: the variant's model against its own curve.
"$SIM" --ir-table --ir-robots 20 --robot tools/sim/robots/curve2.yaml >"$TMP/ir.txt" ||
  fail "khep-sim --ir-table --robot curve2"
grep -q "^IR model of robot curve2" "$TMP/ir.txt" || fail "ir table: $(head -1 "$TMP/ir.txt")"
grep -Eq "^ +20 +264 +264\.0 \|" "$TMP/ir.txt" || fail "ir table: no 264 at 20 mm: $(cat "$TMP/ir.txt")"
pass "khep-sim --ir-table --robot curve2: $(grep -E '^ +20 ' "$TMP/ir.txt")"
