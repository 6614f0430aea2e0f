"""khep-eval --soak end to end against the real khepd and khep-sim: one
lockstep mission, then the soak's own outputs and verdicts.

  test_soak_run.py KHEP_EVAL OUT_DIR SOAK SAMPLE_EVERY WARMUP

The CPU-per-update verdict is reported but not asserted here: it is a
CPU-time figure, which another job on the machine moves."""

import csv
import json
import os
import shutil
import subprocess
import sys
import unittest

sys.dont_write_bytecode = True
ARGS = None


class SoakRun(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        khep_eval, cls.out, soak, every, warmup = ARGS
        shutil.rmtree(cls.out, ignore_errors=True)
        cls.proc = subprocess.run([khep_eval, "--soak", soak, "--sample-every", every,
                                   "--warmup", warmup, "--out", cls.out, "--no-plots"],
                                  capture_output=True, text=True, timeout=1800)
        sys.stderr.write(cls.proc.stdout + cls.proc.stderr)
        with open(os.path.join(cls.out, "soak.json")) as f:
            cls.rep = json.load(f)

    def test_exit_code_names_the_failed_checks(self):
        failed = [k for k, v in self.rep["checks"].items() if not v]
        self.assertEqual(self.proc.returncode, 1 if failed else 0)
        for k in failed:
            self.assertIn("soak check failed: %s" % k, self.proc.stderr)
        self.assertIn("| soak |", self.proc.stdout)

    def test_run_reached_its_duration(self):
        self.assertTrue(self.rep["checks"]["exit_ok"])
        self.assertEqual(self.rep["exit_code"], 0)
        self.assertGreaterEqual(self.rep["robot_s"], self.rep["duration_s"] - 1)
        # 50 Hz TELEMETRY, one update each.
        self.assertGreater(self.rep["updates"], 49 * self.rep["duration_s"])

    def test_samples_on_robot_time(self):
        with open(os.path.join(self.out, "samples.csv")) as f:
            rows = list(csv.DictReader(f))
        self.assertEqual(len(rows), self.rep["samples"])
        every = self.rep["sample_every_s"]
        # One sample per period of robot time, from the first update on.
        self.assertGreaterEqual(len(rows), int(self.rep["duration_s"] / every))
        self.assertLessEqual(len(rows), int(self.rep["duration_s"] / every) + 2)
        t = [float(r["robot_s"]) for r in rows]
        self.assertEqual(t, sorted(t))
        for a, b in zip(t, t[1:]):
            self.assertLess(b - a, 2 * every)
        for r in rows:
            self.assertGreater(int(r["rss_kib"]), 1000)
        cpu = [float(r["cpu_s"]) for r in rows]
        self.assertEqual(cpu, sorted(cpu))
        self.assertGreater(cpu[-1], 0)

    def test_memory_and_descriptors_flat(self):
        rss = self.rep["rss"]
        self.assertIsNotNone(rss["slope_kib_per_h"])
        if os.environ.get("KHEP_SANITIZED"):
            pass  # AddressSanitizer's quarantine: RSS is not khepd's own
        elif rss["span_h"] >= 0.1:
            self.assertTrue(self.rep["checks"]["rss_flat"], rss)
        else:
            # A minute or so after the warm-up: khepd's RSS still rises in
            # its early steps (the 8 h soak's first 1.5 h), so flatness is
            # the 20 min soak's to judge; here, no runaway growth (4 MiB in a
            # minute would be over 1 kB per update).
            self.assertLess(rss["rss_kib_max"] - rss["rss_kib_at_warmup"], 4096, rss)
        self.assertTrue(self.rep["checks"]["fds_flat"], self.rep["fds"])
        self.assertGreater(self.rep["cpu"]["us_per_update_mean"], 0)

    def test_klog_intact_and_replay_identical(self):
        self.assertTrue(self.rep["checks"]["klog_intact"], self.rep["klog"]["problems"])
        rp = self.rep["replay"]
        self.assertTrue(self.rep["checks"]["replay_identical"], rp)
        self.assertRegex(rp["command_digest_live"], r"^0x[0-9a-f]{16}$")
        self.assertEqual(rp["command_digest_live"], rp["command_digest_replay"])
        with open(os.path.join(self.out, "run", "pipeline.txt"), "rb") as a, \
                open(os.path.join(self.out, "replay", "pipeline.txt"), "rb") as b:
            self.assertEqual(a.read(), b.read())

    def test_second_soak_into_the_same_folder_refused(self):
        r = subprocess.run([ARGS[0], "--soak", "20m", "--out", self.out], capture_output=True,
                           text=True, timeout=60)
        self.assertEqual(r.returncode, 2)
        self.assertIn("already exists", r.stderr)
        r = subprocess.run([ARGS[0], "--soak", "5m", "--warmup", "10m", "--out",
                            self.out + "-x"], capture_output=True, text=True, timeout=60)
        self.assertEqual(r.returncode, 2)
        self.assertIn("--warmup 10m leaves nothing", r.stderr)
        r = subprocess.run([ARGS[0], "--soak", "soon"], capture_output=True, text=True,
                           timeout=60)
        self.assertEqual(r.returncode, 2)
        self.assertIn("--soak: 'soon' is not a duration", r.stderr)


if __name__ == "__main__":
    ARGS = sys.argv[1:6]
    unittest.main(argv=sys.argv[:1] + sys.argv[6:])
