# A link that misbehaves, on the real simulator and a real pty: khep-sim
# --link-faults flips bits all along, silences the robot for 1.5 s at 3 s
# and unplugs the pty for 1 s at 6 s (real time, so sim time is host time).
# khepd must reject the corrupt frames, stop the wheels 200 ms into the
# silence (its PINGs keep the firmware's watchdog fed), let the firmware's
# watchdog stop them while unplugged, resynchronise after both and go on
# with its mission from the pose it had; the counts are in summary.json.
. "$(dirname "$0")/lib.sh" "$@"
out=$TMP/run
KHEP_SIM=$SIM "$KHEPD" run --sim box --duration 9s --out "$out" --status plain \
  --link-faults flip=1e-4,silent=1500ms@3s,replug=1s@6s >"$TMP/stdout" 2>&1
rc=$?
[ "$rc" = 0 ] || { cat "$TMP/stdout"; fail "khepd exit $rc"; }
# khepd's lines, shown when a check below fails.
said() { grep -v "^t [0-9]" "$TMP/stdout" | head -20; }
grep -q "session down: robot silent" "$TMP/stdout" || { said; fail "no session end for the silence"; }
# The unplug is seen by a read (a hangup, or EIO from a pty whose master
# closed) or by a write (EIO), whichever comes first: host timing decides.
grep -Eq "session down: .*sim\.pty: (port closed|write failed)" "$TMP/stdout" ||
  { said; fail "no session end for the unplug"; }
grep -q "link replugged" "$out/khep-sim.log" || fail "khep-sim did not replug"
# The damage is said on stderr too, not only filed in summary.json.
grep -Eq "^khepd: link damage on .*: [0-9]+ frames failed their CRC \(not acted on\).*silences" \
  "$TMP/stdout" || fail "no link damage line"
python3 - "$out" <<'PY' || fail "see above"
import json, math, sys
out = sys.argv[1]
link = json.load(open(out + "/summary.json"))["link"]
ok = True
def check(cond, what):
    global ok
    print(("ok: " if cond else "FAIL: ") + what)
    ok = ok and cond
for key, least in [("crc_errors", 1), ("garbage_bytes", 1), ("silences", 1),
                   ("silence_stops", 1), ("resyncs", 2), ("reopens", 1), ("sessions", 3)]:
    check(link.get(key, -1) >= least, "summary.json link.%s = %s >= %d" % (key, link.get(key), least))
for key in ["rx_bytes", "tx_bytes", "frames_rx", "down_ms", "stray_lines"]:
    check(key in link, "summary.json link.%s present" % key)
tum = lambda p: [list(map(float, l.split())) for l in open(p) if not l.startswith("#")]
truth = tum(out + "/sim/trajectory.tum")
est = tum(out + "/trajectory_estimate.tum")
th = lambda r: 2 * math.atan2(r[6], r[7])
def at(t):
    return min(truth, key=lambda r: abs(r[0] - t))
def moved(t0, t1):  # largest translation (mm) and rotation (deg) in [t0, t1]
    rs = [r for r in truth if t0 <= r[0] <= t1]
    d = max(1000 * math.hypot(r[1] - rs[0][1], r[2] - rs[0][2]) for r in rs)
    a = max(abs(math.degrees((th(r) - th(rs[0]) + math.pi) % (2 * math.pi) - math.pi)) for r in rs)
    return d, a
d, a = moved(2.0, 3.0)
check(d > 2 or a > 2, "the robot moved before the silence (%.1f mm, %.1f deg)" % (d, a))
# Silent from 3.0 s to 4.5 s: khepd stops at 3.2 s (the wheels' lag is
# 30 ms); nothing else would stop them before 4.5 s, since khepd's PINGs
# feed the firmware's watchdog. The stop is a host deadline on a real
# clock, so the check allows a loaded machine (a sanitizer build beside
# other tests) up to 3.7 s, and says when the wheels came to rest.
def rest_from(t0, t1):  # earliest t in [t0, t1] after which the robot is still
    for r in truth:
        if t0 <= r[0] <= t1:
            d, a = moved(r[0], t1)
            if d < 1 and a < 0.5:
                return r[0]
    return None
t = rest_from(3.0, 4.45)
check(t is not None and t <= 3.7,
      "still while silent, at rest from %s s (khepd stops at 3.2 s)" %
      ("never" if t is None else "%.2f" % t))
# Unplugged from 6.0 s: the firmware's watchdog (500 ms) stops them.
d, a = moved(6.6, 6.95)
check(d < 1 and a < 0.5, "still while unplugged, from 6.6 s (%.2f mm, %.2f deg)" % (d, a))
d, a = moved(7.3, 9.0)
check(d > 5 or a > 5, "moving again after the replug (%.1f mm, %.1f deg)" % (d, a))
# The estimate goes on from where it was: after each gap it is still near
# the truth (a reset, or a pose lost with the session, would not be).
gaps = [(a[0], b[0]) for a, b in zip(est, est[1:]) if b[0] - a[0] > 0.5]
check(len(gaps) == 2, "two gaps in the estimate's track: %s" % gaps)
for _, t1 in gaps:
    for e in [r for r in est if t1 <= r[0] <= t1 + 0.5]:
        g = at(e[0])
        err = 1000 * math.hypot(e[1] - g[1], e[2] - g[2])
        dth = abs(math.degrees((th(e) - th(g) + math.pi) % (2 * math.pi) - math.pi))
        if err > 60 or dth > 15:
            check(False, "estimate at %.2f s off by %.1f mm, %.1f deg" % (e[0], err, dth))
            break
    else:
        check(True, "estimate within 60 mm and 15 deg of the truth for 0.5 s after %.2f s" % t1)
check(est[-1][0] > 8.5, "the mission ran to the end (last estimate at %.2f s)" % est[-1][0])
sys.exit(0 if ok else 1)
PY

# Lockstep with faults is reproducible: the faults are drawn from the
# run's seed, so two runs send the same commands.
for i in 1 2; do
  KHEP_SIM=$SIM "$KHEPD" run --sim box --fast --seed 2 --duration 20s --out "$TMP/fast$i" \
    --status off --link-faults drop=2e-4,flip=2e-5,garbage=32B/3s >"$TMP/fast$i.out" 2>&1 ||
    fail "lockstep run $i with faults: exit $?"
done
d1=$(field "$TMP/fast1/summary.txt" command_digest)
d2=$(field "$TMP/fast2/summary.txt" command_digest)
[ -n "$d1" ] && [ "$d1" = "$d2" ] || fail "lockstep runs with faults differ: $d1 vs $d2"
grep -q '"crc_errors": [1-9]' "$TMP/fast1/summary.json" || fail "no CRC errors in the lockstep run"
# A clean run says nothing of damage.
KHEP_SIM=$SIM "$KHEPD" run --sim box --fast --seed 2 --duration 5s --out "$TMP/clean" \
  --status off >"$TMP/clean.out" 2>&1 || fail "clean run: exit $?"
! grep -q "link damage" "$TMP/clean.out" || fail "a clean run reports link damage"
pass "flips rejected, stop on silence, watchdog while unplugged, resync with the pose kept; lockstep with faults reproducible ($d1)"
