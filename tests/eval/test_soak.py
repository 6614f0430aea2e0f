"""khep-eval --soak's verdicts against hand-made samples, logs and run
folders: the slope, the flat tests, CPU per update, the klog check, the
replay comparison and the growing-file reader.

Every expected figure is worked out in the comment beside it."""

import os
import sys
import tempfile
import unittest

sys.dont_write_bytecode = True
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..",
                                "tools", "eval"))

from khep_eval import soak  # noqa: E402


def samples(rss_of_s, minutes=60, cpu_us_of_s=lambda _s: 100.0):
    """One sample a minute of robot time; 50 updates a second; CPU time
    accumulated from the per-update cost in force during each minute."""
    out, cpu = [], 0.0
    for m in range(minutes + 1):
        t = 60.0 * m
        if m:
            cpu += 3000 * cpu_us_of_s(t) * 1e-6
        out.append({"robot_s": t, "rss_kib": rss_of_s(t), "updates": 3000 * m, "cpu_s": cpu,
                    "fds": 9})
    return out


class Descriptors(unittest.TestCase):
    def test_growing_descriptors_are_not_flat(self):
        grown = samples(lambda _t: 12000)
        for i, s in enumerate(grown):
            s["fds"] = 9 + i // 20  # one more every 20 minutes: 12 at minute 60
        v = soak.fds_verdict(grown, 600)
        self.assertEqual((v["at_warmup"], v["last"]), (9, 12))
        self.assertFalse(v["flat"])

    def test_closing_at_the_end_is_flat(self):
        closed = samples(lambda _t: 12000)
        closed[-1]["fds"] = 5  # the port and log closed as the run ends
        self.assertTrue(soak.fds_verdict(closed, 600)["flat"])
        self.assertFalse(soak.fds_verdict([], 600)["flat"])


class Slope(unittest.TestCase):
    def test_linear_fit_exact(self):
        # y = 2x + 1 through three points.
        self.assertEqual(soak.linear_fit([0, 1, 2], [1, 3, 5]), (2.0, 1.0))
        self.assertEqual(soak.linear_fit([1], [1]), (None, None))
        self.assertEqual(soak.linear_fit([1, 1], [1, 2]), (None, None))

    def test_constant_rss_is_flat(self):
        v = soak.rss_verdict(samples(lambda _t: 12000), 600)
        self.assertEqual(v["slope_kib_per_h"], 0.0)
        self.assertEqual(v["samples_after_warmup"], 51)  # minutes 10..60
        self.assertAlmostEqual(v["span_h"], 50 / 60)
        self.assertTrue(v["flat"])

    def test_warmup_growth_left_out(self):
        # 1 MiB of growth in the first 10 minutes, then nothing: flat.
        v = soak.rss_verdict(samples(lambda t: 10000 + min(t, 600) / 600 * 1024), 600)
        self.assertAlmostEqual(v["slope_kib_per_h"], 0.0)
        self.assertEqual(v["rss_kib_at_warmup"], 11024)
        self.assertTrue(v["flat"])

    def test_leak_is_not_flat(self):
        # 600 KiB/h over 50 min: 500 KiB by the fit > the 256 KiB floor
        # (1 % of 12000 KiB is 120 KiB, less than the floor).
        v = soak.rss_verdict(samples(lambda t: 12000 + 600 * t / 3600), 600)
        self.assertAlmostEqual(v["slope_kib_per_h"], 600.0)
        self.assertAlmostEqual(v["growth_fit_kib"], 500.0)
        self.assertEqual(v["limit_kib"], 256.0)
        self.assertFalse(v["flat"])

    def test_limit_scales_with_rss(self):
        # 100 MiB resident: the limit is 1 % of the 102566.7 KiB at minute
        # 10, 1025.7 KiB; 1000 KiB/h over 50 min is 833 KiB by the fit: flat.
        v = soak.rss_verdict(samples(lambda t: 102400 + 1000 * t / 3600), 600)
        self.assertAlmostEqual(v["limit_kib"], 1025.0 + 2 / 3)
        self.assertAlmostEqual(v["growth_fit_kib"], 2500 / 3)
        self.assertTrue(v["flat"])

    def test_shrinking_is_flat(self):
        v = soak.rss_verdict(samples(lambda t: 20000 - t / 10), 600)
        self.assertLess(v["slope_kib_per_h"], 0)
        self.assertTrue(v["flat"])

    def test_no_samples_after_warmup(self):
        v = soak.rss_verdict(samples(lambda _t: 1, minutes=5), 600)
        self.assertIsNone(v["flat"])
        self.assertEqual(v["samples_after_warmup"], 0)


class Cpu(unittest.TestCase):
    def test_windows(self):
        w = soak.cpu_windows(samples(lambda _t: 1, minutes=2))
        self.assertEqual(len(w), 2)
        self.assertEqual(w[0]["updates"], 3000)
        self.assertAlmostEqual(w[0]["us_per_update"], 100.0)

    def test_flat_cost(self):
        v = soak.cpu_verdict(samples(lambda _t: 1), 600)
        self.assertEqual(v["windows_after_warmup"], 50)  # windows ending at minutes 11..60
        self.assertAlmostEqual(v["us_per_update_mean"], 100.0)
        self.assertAlmostEqual(v["ratio"], 1.0)
        self.assertTrue(v["flat"])

    def test_growing_cost(self):
        # 100 us per update, rising by 100 us an hour of robot time: the
        # first quarter's windows (minutes 11-22) cost about 128 us, the
        # last quarter's (minutes 49-60) about 191 us: ratio 1.49 < 1.5.
        v = soak.cpu_verdict(samples(lambda _t: 1, cpu_us_of_s=lambda t: 100 + 100 * t / 3600),
                             600)
        self.assertAlmostEqual(v["slope_us_per_update_per_h"], 100.0, places=6)
        self.assertTrue(v["flat"])
        # Twice as fast a rise: ratio 1.8.
        v = soak.cpu_verdict(samples(lambda _t: 1, cpu_us_of_s=lambda t: 100 + 200 * t / 3600),
                             600)
        self.assertGreater(v["ratio"], 1.5)
        self.assertFalse(v["flat"])


INFO_CLEAN = """log: x.klog
bytes: 2002628
records: 48030
duration_robot_s: 300.040
telemetry: 15003
telemetry_missing: 0
errors:
  crc: 0
  bad_length: 0
  unknown_id: 0
  seq_gaps: 0
  bytes_skipped: 0
  nacks: 0
  retries: 0
  commands_failed: 0
  faults: 0 (watchdog 0)
  log_torn_tail_bytes: 0
  log_corrupt_records: 0
shutdown: wheels stopped, confirmed
"""


class Klog(unittest.TestCase):
    def test_clean(self):
        v = soak.log_verdict(INFO_CLEAN, 0)
        self.assertTrue(v["ok"], v["problems"])
        self.assertEqual(v["records"], "48030")

    def test_each_count_fails(self):
        for k in soak.LOG_ZERO_KEYS:
            text = INFO_CLEAN.replace("  %s: 0" % k, "  %s: 3" % k).replace(
                "%s: 0" % k, "%s: 3" % k)
            v = soak.log_verdict(text, 0)
            self.assertFalse(v["ok"], k)
            self.assertIn("%s 3" % k, v["problems"])

    def test_missing_key_and_shutdown(self):
        v = soak.log_verdict(INFO_CLEAN.replace("  crc: 0\n", "").replace(
            "wheels stopped, confirmed", "not recorded (killed?)"), 0)
        self.assertEqual(v["problems"], ["crc missing", "shutdown: not recorded (killed?)"])
        self.assertFalse(soak.log_verdict(INFO_CLEAN, 2)["ok"])


class Replay(unittest.TestCase):
    def folders(self, digest_live="0x1", digest_replay="0x1", traj="a\n"):
        d = tempfile.mkdtemp()
        run, rep = os.path.join(d, "run"), os.path.join(d, "replay")
        for f in (run, rep):
            os.makedirs(f)
        for name in soak.REPLAY_FILES:
            with open(os.path.join(run, name), "w") as f:
                f.write("command_digest: %s\n" % digest_live if name == "pipeline.txt" else "a\n")
            with open(os.path.join(rep, name), "w") as f:
                f.write("command_digest: %s\n" % digest_replay if name == "pipeline.txt" else traj)
        with open(os.path.join(run, "summary.txt"), "w") as f:
            f.write("telemetry: 5\ncommand_digest: %s\n" % digest_live)
        return run, rep

    def test_identical(self):
        run, rep = self.folders()
        v = soak.replay_verdict(run, rep, 0, "")
        self.assertTrue(v["ok"])
        self.assertEqual(v["command_digest_replay"], "0x1")

    def test_differences(self):
        run, rep = self.folders(traj="b\n")
        v = soak.replay_verdict(run, rep, 0, "")
        self.assertFalse(v["ok"])
        self.assertEqual(v["files_differ"], list(soak.REPLAY_FILES[1:]))
        run, rep = self.folders(digest_replay="0x2")
        self.assertFalse(soak.replay_verdict(run, rep, 0, "")["ok"])
        run, rep = self.folders()
        self.assertFalse(soak.replay_verdict(run, rep, 0, "khepd: skipped a torn tail")["ok"])
        self.assertFalse(soak.replay_verdict(run, rep, 1, "")["ok"])


class Track(unittest.TestCase):
    def test_follows_a_growing_file(self):
        d = tempfile.mkdtemp()
        p = os.path.join(d, "t.tum")
        r = soak.TrackReader(p)
        r.poll()  # not there yet
        self.assertEqual((r.lines, r.t_s), (0, 0.0))
        with open(p, "w") as f:
            f.write("# header\n0.020 1 2 0 0 0 0 1\n0.04")
        r.poll()
        self.assertEqual((r.lines, r.t_s), (1, 0.02))
        with open(p, "a") as f:
            f.write("0 1 2 0 0 0 0 1\n0.060 1 2 0 0 0 0 1\n")
        r.poll()
        self.assertEqual((r.lines, r.t_s), (3, 0.06))

    def test_proc_sample_of_self(self):
        s = soak.proc_sample(os.getpid())
        self.assertGreater(s["rss_kib"], 1000)
        self.assertGreaterEqual(s["cpu_s"], 0.0)
        self.assertGreater(s["fds"], 2)
        self.assertIsNone(soak.proc_sample(2 ** 22 + 1))


if __name__ == "__main__":
    unittest.main()
