# The food mission end to end: khepd run --sim box (dead reckoning, so the
# test is about the pipeline, the mission and the link, not the filter's
# accuracy) delivers at least one food; the outputs of the contract are
# there (summary.json with every drop-off, trajectory_estimate.tum,
# estimate.csv, map files); the scorer (khep-eval score) gives every
# drop-off's TRUE nest distance from sim/trajectory.tum; two replays give the
# run's outputs bit for bit.
. "$(dirname "$0")/lib.sh" "$@"
out=$TMP/run
"$KHEPD" run --sim box --fast --seed 1 --duration 60s --mode dead-reckoning --out "$out" \
  --status plain --wall-limit 120s >"$TMP/stdout" 2>&1 || { cat "$TMP/stdout"; fail "khepd run exited $?"; }
cat "$TMP/stdout" | grep -E "^khepd: (mission|drop-off)" || true
for f in khepd.klog trajectory_host.tum trajectory_estimate.tum estimate.csv map.yaml map.pgm map.png \
         pipeline.txt summary.txt summary.json sim/trajectory.tum sim/events.log; do
  [ -s "$out/$f" ] || fail "missing $out/$f"
done
[ ! -e "$out/summary.json.tmp" ] || fail "summary.json.tmp left behind"
grep -q "^khepd: mission: [0-9]* rounds, [0-9]* food delivered, [0-9.]* food per minute" "$TMP/stdout" ||
  fail "no mission line"
! grep -q "TRUE" "$TMP/stdout" || fail "khepd printed a true figure (the scorer's job)"
KHEP_SIM="$SIM" "$(dirname "$0")/../../tools/eval/khep-eval" score "$out" --json "$TMP/score.json" >"$TMP/score.txt" ||
  { cat "$TMP/score.txt"; fail "khep-eval score exited $?"; }
cat "$TMP/score.txt"
grep -q "TRUE nest distance" "$TMP/score.txt" || fail "no drop-off with its true nest distance"
python3 - "$out" "$TMP/score.json" <<'PY' || fail "summary.json"
import json, math, sys
out = sys.argv[1]
s = json.load(open(out + "/summary.json"))
for k in ("mode", "world", "seed", "duration_s", "sim_time_s", "cpu_s", "map_built", "rounds",
          "food_delivered", "food_per_minute", "dropoffs", "nest", "link", "following_s"):
    assert k in s, k
for k in ("collisions_while_following", "collisions_total"):
    assert k not in s, k
for d in s["dropoffs"]:
    assert not [k for k in d if k.startswith("true_")], d
assert s["mode"] == "dead-reckoning" and s["world"] == "box" and s["seed"] == 1, s
assert s["food_delivered"] >= 1, s["food_delivered"]
assert s["map_built"] is True
# The median of the sampled RTTs (ACK and PONG), beside the link's mean.
l = s["link"]
assert isinstance(l["rtt_ms_median"], float) and 0 < l["rtt_ms_median"] <= 1000, l
print("rtt median %.3f ms, mean %.3f ms" % (l["rtt_ms_median"], l["rtt_ms_mean"]))
assert abs(s["sim_time_s"] - 60.0) < 0.1, s["sim_time_s"]
# Every TELEMETRY of the mission is answered by a command; the latency is
# measured (its value depends on the machine, its order does not).
t = s["ticks"]
assert t["ticks"] >= 2900 and t["commanded"] == t["ticks"] and t["missed"] == 0, t
assert t["late_threshold_us"] == 20000 and t["late"] <= t["commanded"], t
assert 0 <= t["latency_us_p50"] <= t["latency_us_p99"] <= t["latency_us_max"], t
print("command latency p50 %d us, p99 %d us, max %d us, %d late of %d"
      % (t["latency_us_p50"], t["latency_us_p99"], t["latency_us_max"], t["late"], t["ticks"]))
assert len(s["dropoffs"]) == s["rounds"] >= 1
# The scorer's true nest distance is the ground truth's pose at t_s.
score = json.load(open(sys.argv[2]))
assert len(score["dropoff_list"]) == len(s["dropoffs"])
assert isinstance(score["collisions_while_following"], int), score["collisions_while_following"]
gt = {}
for line in open(out + "/sim/trajectory.tum"):
    if line.startswith("#"):
        continue
    f = line.split()
    gt[round(float(f[0]) * 1000)] = (float(f[1]), float(f[2]))
n = s["nest"]
for d in score["dropoff_list"]:
    x, y = gt[round(d["t_s"] * 1000)]
    assert abs(d["true_x_m"] - x) < 1e-6 and abs(d["true_y_m"] - y) < 1e-6, d
    assert abs(d["true_nest_error_m"] - math.hypot(x - n["x_m"], y - n["y_m"])) < 1e-6, d
    print("drop-off t %.2f s: true nest error %.1f mm" % (d["t_s"], d["true_nest_error_m"] * 1e3))
# One estimate line per TELEMETRY, on sim time.
rows = open(out + "/estimate.csv").read().splitlines()
assert rows[0] == "t_s,x_m,y_m,theta_rad,sd_xy_m,sd_theta_rad,particles,confident,stage,modes", rows[0]
assert {r.split(",")[8] for r in rows[1:]} <= {"tracking", "local", "global", "none"}, rows[1]
tel = int([l for l in open(out + "/pipeline.txt") if l.startswith("telemetry: ")][0].split()[1])
assert len(rows) - 1 == tel, (len(rows), tel)
tum = [l for l in open(out + "/trajectory_estimate.tum") if not l.startswith("#")]
assert len(tum) == tel
t_first = float(tum[0].split()[0])
assert round(t_first * 1000) in gt
PY
for k in 1 2; do
  "$KHEPD" replay "$out/khepd.klog" --out "$TMP/r$k" >"$TMP/r$k.txt" || fail "replay $k"
done
for f in pipeline.txt trajectory_host.tum trajectory_estimate.tum estimate.csv map.yaml map.pgm map.png; do
  cmp "$TMP/r1/$f" "$TMP/r2/$f" || fail "replays differ in $f"
  cmp "$out/$f" "$TMP/r1/$f" || fail "replay differs from the run in $f"
done
pass "box mission: $(field "$out/pipeline.txt" food_delivered) food delivered in 60 s of sim time; replays identical"
