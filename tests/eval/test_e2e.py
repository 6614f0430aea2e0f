"""khep-eval end to end: 2 seeds in the box world against the real khepd and
khep-sim (fast mode, 60 s of sim time each, in parallel), then the report's
keys and values; and the usage errors (exit 2).

  test_e2e.py KHEP_EVAL OUT_DIR"""

import json
import math
import os
import shutil
import subprocess
import sys
import unittest

sys.dont_write_bytecode = True
KHEP_EVAL = None
OUT = None

TOTAL_KEYS = ("dropoffs", "dropoffs_within_10cm", "nest_error_max_m", "food_per_minute",
              "ate_position_rmse_m", "ate_heading_rmse_rad", "map_f1", "collisions",
              "cpu_s_per_sim_min")


def run(*args):
    return subprocess.run([KHEP_EVAL] + list(args), capture_output=True, text=True, timeout=600)


class BoxRun(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.out = os.path.join(OUT, "box")
        shutil.rmtree(cls.out, ignore_errors=True)
        cls.proc = run("--world", "box", "--mode", "dead-reckoning", "--seeds", "2",
                       "--duration", "60", "--jobs", "2", "--out", cls.out, "--progress", "plain")
        sys.stderr.write(cls.proc.stdout + cls.proc.stderr)
        with open(os.path.join(cls.out, "report.json")) as f:
            cls.rep = json.load(f)

    def test_exit_and_files(self):
        self.assertEqual(self.proc.returncode, 0)
        for name in ("report.json", "report.md", "trajectory.png", "error.png"):
            self.assertTrue(os.path.exists(os.path.join(self.out, name)), name)
        for name in ("trajectory.png", "error.png"):
            with open(os.path.join(self.out, name), "rb") as f:
                self.assertEqual(f.read(8), b"\x89PNG\r\n\x1a\n", name)
        # Plain progress lines off a terminal: one start and one end per seed.
        self.assertEqual(self.proc.stderr.count("done: exit 0"), 2)

    def test_command_and_revision(self):
        self.assertIn("--seeds", self.rep["command"])
        self.assertIn("--world box", self.rep["command_line"])
        self.assertRegex(self.rep["git"]["revision"], r"^[0-9a-f]{40}$")
        self.assertEqual(self.rep["mode"], "dead-reckoning")
        self.assertEqual(self.rep["duration_s"], 60.0)

    def test_keys_total_and_seeds(self):
        tot = self.rep["total"]
        for k in TOTAL_KEYS:
            self.assertIn(k, tot)
        self.assertEqual([s["seed"] for s in self.rep["seeds"]], [1, 2])
        for s in self.rep["seeds"]:
            for k in TOTAL_KEYS:
                self.assertIn(k, s)
            self.assertTrue(s["ok"])
            self.assertEqual(s["exit_code"], 0)

    def test_sane_values(self):
        tot = self.rep["total"]
        for s in self.rep["seeds"]:
            self.assertGreaterEqual(s["sim_time_s"], 59.5)
            self.assertLess(s["sim_time_s"], 61.0)
            # Dead reckoning on a real (noisy) robot: off, but inside the arena's scale.
            self.assertGreater(s["ate_position_rmse_m"], 0.0)
            self.assertLess(s["ate_position_rmse_m"], 1.5)
            self.assertGreater(s["ate"]["samples"], 2900)  # 50 Hz for 60 s
            self.assertLessEqual(s["ate_heading_rmse_rad"], math.pi)
            self.assertIsInstance(s["collisions"], int)
            self.assertGreaterEqual(s["collisions"], 0)
            self.assertGreater(s["cpu_s_per_sim_min"], 0.0)
            self.assertEqual(s["link"]["errors"], 0)
            self.assertGreater(s["link"]["rx_frames"], 2900)
            self.assertEqual(s["convergence"], [])  # known start, no kidnap
            # Food from the simulator's delivery events, khepd's count beside it.
            self.assertIsInstance(s["food_delivered"], int)
            self.assertIsInstance(s["food_delivered_khepd"], int)
            self.assertEqual(s["food_count_differs"],
                             s["food_delivered"] != s["food_delivered_khepd"])
            # Lockstep runs are timed too.
            self.assertGreater(s["ticks"], 2900)
            self.assertLessEqual(s["latency_us_p50"], s["latency_us_max"])
        self.assertEqual(tot["seeds"], 2)
        self.assertEqual(tot["collisions"], sum(s["collisions"] for s in self.rep["seeds"]))
        lo = min(s["ate_position_rmse_m"] for s in self.rep["seeds"])
        hi = max(s["ate_position_rmse_m"] for s in self.rep["seeds"])
        self.assertTrue(lo <= tot["ate_position_rmse_m"] <= hi)
        # Without a built map the map score is null, not 0.
        if not any(s.get("map") for s in self.rep["seeds"]):
            self.assertIsNone(tot["map_f1"])
        # The estimate starts at the world's start pose: the first second is
        # close to the truth whatever happens later.
        with open(os.path.join(self.out, "seed-1", "errors.csv")) as f:
            rows = [line.split(",") for line in f.read().splitlines()[1:]]
        early = [math.hypot(float(r[1]), float(r[2])) for r in rows if float(r[0]) < 1.0]
        self.assertTrue(early)
        self.assertLess(max(early), 0.02)

    def test_clocks_agree(self):
        # The estimate's clock is the simulator's: the robot starts from rest,
        # so the moment it has moved 2 mm is a timing mark in both tracks
        # that odometry scale errors hardly move (2 % of 2 mm). They must
        # agree within a telemetry period plus a ground-truth period.
        sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..",
                                        "tools", "eval"))
        from khep_eval import metrics
        d = os.path.join(self.out, "seed-1")
        est_name = "trajectory_estimate.tum"
        if not os.path.exists(os.path.join(d, est_name)):
            est_name = "trajectory_host.tum"
        est = metrics.load_tum(os.path.join(d, est_name))
        truth = metrics.load_tum(os.path.join(d, "sim", "trajectory.tum"))

        def onset(track):
            x0, y0 = track[0][1], track[0][2]
            for t, x, y, _th in track:
                if math.hypot(x - x0, y - y0) > 0.002:
                    return t
            return None

        t_est, t_true = onset(est), onset(truth)
        if t_est is None or t_true is None:
            self.fail("the robot did not move in %s (estimate onset %s, true onset %s): "
                      "nothing to compare" % (d, t_est, t_true))
        self.assertLessEqual(abs(t_est - t_true), 0.03, (t_est, t_true))

    def test_markdown_table(self):
        with open(os.path.join(self.out, "report.md")) as f:
            md = f.read()
        self.assertIn("| seed | drop-offs |", md)
        self.assertIn("| **all** |", md)
        self.assertIn(self.rep["git"]["revision"], md)

    def test_reuse_scores_again_without_running(self):
        p = run("--world", "box", "--mode", "dead-reckoning", "--seeds", "2", "--duration", "60",
                "--jobs", "2", "--out", self.out, "--reuse", "--no-plots", "--progress", "plain")
        self.assertEqual(p.returncode, 0, p.stderr)
        self.assertIn("reusing seeds 1, 2", p.stderr)
        with open(os.path.join(self.out, "report.json")) as f:
            again = json.load(f)
        self.assertEqual(again["total"]["ate_position_rmse_m"],
                         self.rep["total"]["ate_position_rmse_m"])
        # Without --reuse an existing seed folder is refused.
        p = run("--world", "box", "--mode", "dead-reckoning", "--seeds", "1", "--duration", "60",
                "--out", self.out)
        self.assertEqual(p.returncode, 2)
        self.assertIn("already exists", p.stderr)


class RealtimeBusyRun(unittest.TestCase):
    """One 5 s seed with the simulator on the wall clock and a load process
    beside it: the latency figures are there and consistent (their values
    depend on the machine, so only their order is checked)."""

    @classmethod
    def setUpClass(cls):
        cls.out = os.path.join(OUT, "realtime")
        shutil.rmtree(cls.out, ignore_errors=True)
        cls.proc = run("--world", "iar2016", "--mode", "localise", "--seeds", "1",
                       "--duration", "5", "--jobs", "1", "--realtime", "--busy",
                       "--busy-workers", "1", "--no-plots", "--out", cls.out,
                       "--progress", "plain")
        sys.stderr.write(cls.proc.stdout + cls.proc.stderr)
        with open(os.path.join(cls.out, "report.json")) as f:
            cls.rep = json.load(f)

    def test_simulator_on_the_wall_clock(self):
        self.assertEqual(self.proc.returncode, 0)
        self.assertIs(self.rep["realtime"], True)
        self.assertEqual(self.rep["busy"], {"workers": 1})
        self.assertIn("busy: 1 load processes started", self.proc.stderr)
        seed = self.rep["seeds"][0]
        with open(os.path.join(seed["dir"], "eval-run.json")) as f:
            self.assertNotIn("--fast", json.load(f)["command"])
        with open(os.path.join(seed["dir"], "sim", "params.yaml")) as f:
            self.assertIn("fast: false", f.read())
        self.assertIn("| real time, busy (1 load workers) |", self.rep_compare())

    def rep_compare(self):
        p = run("compare", self.out)
        self.assertEqual(p.returncode, 0, p.stderr)
        return p.stdout

    def test_latency_figures(self):
        seed = self.rep["seeds"][0]
        with open(os.path.join(seed["dir"], "summary.json")) as f:
            ticks = json.load(f)["ticks"]
        self.assertEqual(ticks["late_threshold_us"], 20000)
        self.assertGreater(ticks["ticks"], 100)  # 50 Hz for 5 s, less the handshake
        self.assertEqual(ticks["commanded"] + ticks["missed"], ticks["ticks"])
        self.assertLessEqual(ticks["late"], ticks["commanded"])
        self.assertTrue(0 <= ticks["latency_us_p50"] <= ticks["latency_us_p99"]
                        <= ticks["latency_us_max"], ticks)
        self.assertEqual(seed["latency_us_max"], ticks["latency_us_max"])
        self.assertEqual(seed["ticks_missed"], ticks["missed"])
        self.assertIn("latency p50/p99/max", self.proc.stderr)

    def test_reuse_needs_the_same_load(self):
        p = run("--world", "iar2016", "--mode", "localise", "--seeds", "1", "--duration", "5",
                "--jobs", "1", "--realtime", "--no-plots", "--out", self.out, "--reuse")
        self.assertEqual(p.returncode, 2)
        self.assertIn("was run with 1 load processes beside it, this call asks for none",
                      p.stderr)


class UsageErrors(unittest.TestCase):
    def test_unknown_world(self):
        p = run("--world", "nowhere", "--mode", "dead-reckoning", "--seeds", "1", "--duration",
                "10", "--out", os.path.join(OUT, "x"))
        self.assertEqual(p.returncode, 2)
        self.assertIn("world 'nowhere'", p.stderr)
        self.assertIn("box", p.stderr)  # lists the worlds there are

    def test_unknown_mode(self):
        p = run("--world", "box", "--mode", "teleport", "--seeds", "1", "--duration", "10",
                "--out", os.path.join(OUT, "x"))
        self.assertEqual(p.returncode, 2)
        self.assertIn("unknown mode 'teleport'", p.stderr)

    def test_missing_program(self):
        p = run("--world", "box", "--mode", "dead-reckoning", "--seeds", "1", "--duration", "10",
                "--khepd", "/nonexistent/khepd", "--out", os.path.join(OUT, "x"))
        self.assertEqual(p.returncode, 2)
        self.assertIn("/nonexistent/khepd is not an executable file", p.stderr)

    def test_bad_duration_and_kidnap(self):
        p = run("--world", "box", "--mode", "dead-reckoning", "--duration", "soon")
        self.assertEqual(p.returncode, 2)
        self.assertIn("not a duration", p.stderr)
        p = run("--world", "box", "--mode", "dead-reckoning", "--duration", "10",
                "--kidnap", "30:0.5")
        self.assertEqual(p.returncode, 2)
        self.assertIn("not T:X,Y,TH", p.stderr)
        # A teleport into the wall is refused before anything runs.
        p = run("--world", "box", "--mode", "dead-reckoning", "--duration", "10",
                "--kidnap", "5:0.01,0.40,0", "--out", os.path.join(OUT, "x"))
        self.assertEqual(p.returncode, 2)
        self.assertIn("overlaps a wall", p.stderr)
        self.assertFalse(os.path.exists(os.path.join(OUT, "x", "seed-1")))


if __name__ == "__main__":
    KHEP_EVAL, OUT = sys.argv[1], sys.argv[2]
    os.makedirs(OUT, exist_ok=True)
    unittest.main(argv=[sys.argv[0], "-v"])
