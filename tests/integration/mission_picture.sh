# mission.png and mission.svg in every run folder: a simulated mission's
# picture has the nest, the start, the drop-offs and both tracks where the
# world, summary.json and the trajectories put them (picture_check.py), and
# its replay draws the same bytes; a run without the simulator, and one
# without a map, still get a picture; a picture that cannot be written is
# named, with exit 1, after the wheels have stopped; a device in a track's
# place is not read.
. "$(dirname "$0")/lib.sh" "$@"
check() { python3 "$(dirname "$0")/picture_check.py" "$@"; }

out=$TMP/run
"$KHEPD" run --sim "$WORLD_NAME" --fast --seed 1 --duration 80s --mode localise --task mission \
  --out "$out" --status off >"$TMP/run.txt" 2>&1 || { cat "$TMP/run.txt"; fail "run exited $?"; }
grep -q "outputs in $out: mission.png, mission.svg, " "$TMP/run.txt" ||
  fail "the outputs line does not name the picture first"
check run "$out" "$WORLD_FILE" || fail "the simulated run's picture"
pass "a simulated mission's picture: nest, start, drop-offs and tracks in place"

"$KHEPD" replay "$out/khepd.klog" --out "$TMP/replay" --quiet || fail "replay exited $?"
for f in mission.png mission.svg; do
  cmp "$out/$f" "$TMP/replay/$f" || fail "the replay's $f differs from the run's"
done
pass "the replay draws the same mission.png and mission.svg, byte for byte"

# Without the simulator: khep-sim on a pty of its own, khepd on the port,
# with the arena's world and then with no world at all (so no map).
link=$TMP/robot.pty
start_sim "$link" "$TMP/sim1" --fast
"$KHEPD" run --port "$link" --world "$WORLD_NAME" --duration 2s --out "$TMP/port-world" \
  --status off >"$TMP/port-world.txt" 2>&1 || { cat "$TMP/port-world.txt"; fail "port run"; }
kill "$SIM_PID" 2>/dev/null
check nosim "$TMP/port-world" "$WORLD_FILE" || fail "the picture of a run without the simulator"
pass "a run without the simulator: walls, nest and the estimated track, no true track"
start_sim "$link" "$TMP/sim2" --fast
"$KHEPD" run --port "$link" --duration 2s --out "$TMP/port-bare" --status off \
  >"$TMP/port-bare.txt" 2>&1 || { cat "$TMP/port-bare.txt"; fail "bare port run"; }
kill "$SIM_PID" 2>/dev/null
check nosim "$TMP/port-bare" || fail "the picture of a run without a map"
pass "a run without a world or map: the estimated track alone"

# An endless device in a track's place (/dev/zero takes the run's writes
# and reads back zeros for ever): the picture refuses to read it, says so,
# and is drawn without that track, in bounded time and memory.
out=$TMP/zero
mkdir -p "$out"
ln -s /dev/zero "$out/trajectory_estimate.tum"
timeout 60 "$KHEPD" run --sim "$WORLD_NAME" --fast --duration 3s --out "$out" --status off \
  >"$TMP/zero.txt" 2>&1 || { cat "$TMP/zero.txt"; fail "run with /dev/zero as a track: exit $?"; }
grep -q "khepd: mission picture: $out/trajectory_estimate.tum: cannot read: not a regular file" \
  "$TMP/zero.txt" || fail "/dev/zero: no note naming the track"
grep -q 'id="true_track"' "$out/mission.svg" && ! grep -q 'id="estimate_track"' "$out/mission.svg" ||
  fail "/dev/zero: the picture should have the true track and no estimated one"
pass "a device in a track's place: not read, named, the picture drawn without it"

# mission.svg cannot be renamed into place (a folder holds its name).
out=$TMP/blocked
mkdir -p "$out/mission.svg"
"$KHEPD" run --sim "$WORLD_NAME" --fast --duration 3s --out "$out" --status off \
  >"$TMP/blocked.txt" 2>&1
rc=$?
cat "$TMP/blocked.txt"
[ "$rc" = 1 ] || fail "blocked mission.svg: exit $rc"
stop_line=$(grep -n "wheels stopped (STOP acknowledged)" "$TMP/blocked.txt" | head -1 | cut -d: -f1)
fail_line=$(grep -n "khepd: mission picture not saved: $out/mission.svg: " "$TMP/blocked.txt" |
  head -1 | cut -d: -f1)
[ -n "$stop_line" ] && [ -n "$fail_line" ] && [ "$stop_line" -lt "$fail_line" ] ||
  fail "blocked mission.svg: no wheel stop before a message naming the file"
grep -q "run failed (exit 1): mission picture not saved: $out/mission.svg" "$TMP/blocked.txt" ||
  fail "blocked mission.svg: no closing failure line"
grep -q "\"failure\": \"mission picture not saved: $out/mission.svg" "$out/summary.json" ||
  fail "blocked mission.svg: summary.json failure"
pass "a picture that cannot be written: wheels stopped, mission.svg named, exit 1"

# The same for a replay's picture.
mkdir -p "$TMP/replay2/mission.png"
"$KHEPD" replay "$TMP/run/khepd.klog" --out "$TMP/replay2" --quiet 2>"$TMP/replay2.err"
rc=$?
cat "$TMP/replay2.err"
[ "$rc" = 1 ] || fail "replay with a blocked mission.png: exit $rc"
grep -q "khepd: mission picture not saved: $TMP/replay2/mission.png: " "$TMP/replay2.err" ||
  fail "replay: the message does not name mission.png"
pass "a replay whose picture cannot be written: mission.png named, exit 1"
