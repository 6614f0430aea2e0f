# localisability.pgm and localisability.yaml in a localise run's folder:
# the layer of where the robot can see on the known map (OUTPUTS.md). The
# PGM's size and grey levels (walls 0, open floor 1, cells beside walls
# brighter, corners brightest) and the YAML's keys; a replay writes the same
# bytes; a layer that cannot be written is named, with exit 1, after the
# wheels have stopped; a dead-reckoning run writes none.
. "$(dirname "$0")/lib.sh" "$@"

out=$TMP/run
"$KHEPD" run --sim "$WORLD_NAME" --fast --seed 1 --duration 3s --mode localise --out "$out" \
  --status off >"$TMP/run.txt" 2>&1 || { cat "$TMP/run.txt"; fail "run exited $?"; }
grep -q "outputs in $out: .*localisability.pgm, localisability.yaml" "$TMP/run.txt" ||
  fail "the outputs line does not name the layer"
python3 - "$out" <<'PY' || fail "the layer's files"
import sys
d = sys.argv[1]
raw = open(d + "/localisability.pgm", "rb").read()
magic, size, maxval, px = raw.split(b"\n", 3)
w, h = map(int, size.split())
assert magic == b"P5" and maxval == b"255" and len(px) == w * h, "P5 header and size"
keys = dict(l.split(": ", 1) for l in open(d + "/localisability.yaml").read().splitlines()
            if l and not l.startswith("#"))
assert keys["image"] == "localisability.pgm" and keys["resolution"] == "0.02", keys
assert keys["mode"] == "raw" and keys["headings"] == "16", keys
# iar2016 is 1.75 x 1.02 m inside its walls: about 88 x 51 cells.
assert 80 <= w <= 100 and 45 <= h <= 60, (w, h)
levels = set(px)
assert 0 in levels and 1 in levels, "walls and open floor"
assert max(levels) > 150, "corners pin the pose"
assert sum(1 for v in px if 60 <= v <= 150) > w, "cells beside walls"
PY
pass "a localise run's folder holds the layer: P5 and map_server YAML, walls, open floor, corners"

"$KHEPD" replay "$out/khepd.klog" --out "$TMP/replay" --quiet || fail "replay exited $?"
for f in localisability.pgm localisability.yaml; do
  cmp "$out/$f" "$TMP/replay/$f" || fail "the replay's $f differs from the run's"
done
pass "the replay writes the same layer, byte for byte"

out=$TMP/blocked
mkdir -p "$out/localisability.pgm"
"$KHEPD" run --sim "$WORLD_NAME" --fast --duration 3s --mode localise --out "$out" \
  --status off >"$TMP/blocked.txt" 2>&1
rc=$?
[ "$rc" = 1 ] || { cat "$TMP/blocked.txt"; fail "blocked localisability.pgm: exit $rc"; }
stop_line=$(grep -n "wheels stopped (STOP acknowledged)" "$TMP/blocked.txt" | head -1 | cut -d: -f1)
fail_line=$(grep -n "khepd: localisability layer not saved: $out/localisability.pgm: " \
  "$TMP/blocked.txt" | head -1 | cut -d: -f1)
[ -n "$stop_line" ] && [ -n "$fail_line" ] && [ "$stop_line" -lt "$fail_line" ] ||
  { cat "$TMP/blocked.txt"; fail "blocked layer: no wheel stop before a message naming the file"; }
pass "a layer that cannot be written: wheels stopped, the file named, exit 1"

out=$TMP/dr
"$KHEPD" run --sim "$WORLD_NAME" --fast --duration 2s --mode dead-reckoning --out "$out" \
  --status off >"$TMP/dr.txt" 2>&1 || { cat "$TMP/dr.txt"; fail "dead-reckoning run exited $?"; }
[ ! -e "$out/localisability.pgm" ] || fail "dead reckoning has no localiser, so no layer"
pass "a dead-reckoning run writes no layer"
