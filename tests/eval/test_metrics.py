"""khep-eval metrics against hand-made trajectories, maps and run folders.

Every expected figure is worked out by hand in the comment beside it, so a
wrong formula (variance for RMSE, nearest sample for interpolation, heading
not wrapped, wrong clock, F1 over the wrong cells) fails here."""

import json
import math
import os
import sys
import tempfile
import unittest

sys.dont_write_bytecode = True
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..",
                                "tools", "eval"))

from khep_eval import mapio, metrics, report, runs  # noqa: E402


def tum_line(t, x, y, th):
    return "%.3f %.6f %.6f 0 0 0 %.9f %.9f\n" % (t, x, y, math.sin(th / 2), math.cos(th / 2))


def straight_truth(t_end=10.0, dt=0.01, speed=0.1, th=0.0):
    """Robot driving along theta at speed m/s from (0, 0)."""
    n = int(round(t_end / dt))
    return [(k * dt, speed * k * dt * math.cos(th), speed * k * dt * math.sin(th), th)
            for k in range(n + 1)]


class TumTest(unittest.TestCase):
    def test_yaw_from_quaternion_and_sorting(self):
        text = "# header\n" + tum_line(1.0, 2.0, 3.0, -2.5) + tum_line(0.5, 1.0, 1.0, 3.0)
        poses = metrics.parse_tum(text)
        self.assertEqual([p[0] for p in poses], [0.5, 1.0])
        self.assertAlmostEqual(poses[0][3], 3.0, places=6)
        self.assertAlmostEqual(poses[1][3], -2.5, places=6)
        self.assertEqual(poses[1][1:3], (2.0, 3.0))

    def test_bad_line_names_file_and_line(self):
        with self.assertRaisesRegex(metrics.MetricsError, r"est\.tum:3: expected 8 fields"):
            metrics.parse_tum("# h\n" + tum_line(0, 0, 0, 0) + "1 2 3\n", "est.tum")
        with self.assertRaisesRegex(metrics.MetricsError, r"x\.tum:1: not a number"):
            metrics.parse_tum("0 a 0 0 0 0 0 1\n", "x.tum")

    def test_compose_start_pose(self):
        # (1, 0) in a frame at (2, 3) turned by +90 deg is (2, 4), heading 90 + 10 deg.
        t, x, y, th = metrics.compose((2.0, 3.0, math.pi / 2), (5.0, 1.0, 0.0, math.radians(10)))
        self.assertEqual(t, 5.0)
        self.assertAlmostEqual(x, 2.0)
        self.assertAlmostEqual(y, 4.0)
        self.assertAlmostEqual(th, math.radians(100))


class TruthTest(unittest.TestCase):
    def test_linear_interpolation_between_samples(self):
        tr = metrics.Truth([(0.0, 0.0, 0.0, 0.0), (0.01, 0.002, -0.001, 0.02)])
        t, x, y, th = tr.at(0.0025)  # a quarter of the way
        self.assertAlmostEqual(x, 0.0005)
        self.assertAlmostEqual(y, -0.00025)
        self.assertAlmostEqual(th, 0.005)

    def test_heading_interpolates_across_pi(self):
        # 170 deg -> -170 deg is a 20 deg turn through 180, not 340 back through 0.
        tr = metrics.Truth([(0.0, 0, 0, math.radians(170)), (1.0, 0, 0, math.radians(-170))])
        self.assertAlmostEqual(abs(tr.at(0.5)[3]), math.pi, places=9)
        self.assertAlmostEqual(tr.at(0.25)[3], math.radians(175), places=9)

    def test_no_interpolation_across_a_teleport(self):
        tr = metrics.Truth([(0.0, 0.1, 0.1, 0.0), (0.01, 0.6, 0.3, 1.0)])
        self.assertEqual(tr.at(0.004)[1:], (0.1, 0.1, 0.0))
        self.assertEqual(tr.at(0.006)[1:], (0.6, 0.3, 1.0))

    def test_outside_the_track_is_none(self):
        tr = metrics.Truth(straight_truth(1.0))
        self.assertIsNone(tr.at(-0.2))
        self.assertIsNone(tr.at(1.2))
        self.assertIsNotNone(tr.at(1.04))  # within the 50 ms slack


class AteTest(unittest.TestCase):
    def test_constant_offset_gives_known_rmse(self):
        truth = straight_truth()
        # 30 mm and 40 mm off: 50 mm everywhere; heading 0.1 rad off.
        est = [(t, x + 0.03, y + 0.04, th + 0.1) for t, x, y, th in truth[::2]]
        a = metrics.ate(metrics.align(est, truth))
        self.assertEqual(a["samples"], len(est))
        self.assertAlmostEqual(a["position_rmse_m"], 0.05, places=9)
        self.assertAlmostEqual(a["heading_rmse_rad"], 0.1, places=9)

    def test_rmse_not_mean_not_variance(self):
        truth = straight_truth(1.0)  # x = 0.1 t
        # Ten samples whose x errors alternate 10 mm and 70 mm: RMSE
        # sqrt((100 + 4900) / 2) = 50 mm; their mean is 40 mm and their
        # spread about it 30 mm.
        est = [(0.1 * k, 0.01 * k + (0.01 if k % 2 == 0 else 0.07), 0.0, 0.0) for k in range(10)]
        a = metrics.ate(metrics.align(est, truth))
        self.assertEqual(a["samples"], 10)
        self.assertAlmostEqual(a["position_rmse_m"], 0.05, places=9)
        self.assertAlmostEqual(a["position_max_m"], 0.07, places=9)

    def test_heading_error_is_wrapped(self):
        truth = [(0.0, 0, 0, math.radians(179)), (1.0, 0, 0, math.radians(179))]
        est = [(0.5, 0, 0, math.radians(-179))]  # 2 deg off, not 358
        a = metrics.ate(metrics.align(est, truth))
        self.assertAlmostEqual(a["heading_rmse_rad"], math.radians(2), places=9)

    def test_aligned_on_time_by_interpolation(self):
        # Truth every 10 ms at 1 m/s; estimate exact but at 5 ms past each
        # 20 ms: interpolation gives zero error, the nearest sample 5 mm.
        truth = straight_truth(2.0, speed=1.0)
        est = [(0.005 + 0.02 * k, 0.005 + 0.02 * k, 0.0, 0.0) for k in range(99)]
        a = metrics.ate(metrics.align(est, truth))
        self.assertLess(a["position_rmse_m"], 1e-9)

    def test_clock_offset(self):
        # The estimate's clock runs 0.5 s behind the simulator's.
        truth = straight_truth(3.0, speed=1.0)
        est = [(t - 0.5, x, y, th) for t, x, y, th in truth[60:250:5]]
        self.assertLess(metrics.ate(metrics.align(est, truth, 0.5))["position_rmse_m"], 1e-9)
        self.assertAlmostEqual(metrics.ate(metrics.align(est, truth, 0.0))["position_rmse_m"],
                               0.5, places=6)

    def test_samples_outside_the_truth_are_dropped(self):
        truth = straight_truth(1.0)
        est = [(0.5, 0.05, 0, 0), (5.0, 9, 9, 0)]
        self.assertEqual(len(metrics.align(est, truth)), 1)
        self.assertIsNone(metrics.ate([]))

    def test_pooled_is_over_all_samples(self):
        # Run A: 1 sample 30 mm off; run B: 3 samples 10 mm off.
        # Pooled RMSE sqrt((900 + 3 * 100) / 4) mm = sqrt(300) mm; the mean of
        # the two runs' RMSE would be 20 mm.
        a = metrics.ate([(0, 0.03, 0, 0)])
        b = metrics.ate([(0, 0.01, 0, 0)] * 3)
        p = metrics.pooled_ate([a, None, b])
        self.assertEqual(p["samples"], 4)
        self.assertAlmostEqual(p["position_rmse_m"], math.sqrt(300) / 1000, places=12)


def err_series(spec, dt=0.1):
    """[(t0, t1, pos_err_m, heading_err_rad)] -> align()-style samples."""
    out = []
    for t0, t1, e, h in spec:
        k = 0
        while t0 + k * dt < t1 - 1e-9:
            out.append((t0 + k * dt, e, 0.0, h))
            k += 1
    return out


class ConvergenceTest(unittest.TestCase):
    def test_first_run_that_holds_ten_seconds(self):
        e = err_series([(0, 20, 0.3, 0.0),       # lost
                        (20, 25, 0.01, 0.0),     # good for only 5 s
                        (25, 26, 0.08, 0.0),     # 80 mm again
                        (26, 50, 0.02, 0.05)])   # good from 26 s on
        self.assertAlmostEqual(metrics.convergence_time(e, 0.0), 26.0, places=6)
        # From a later reference (a kidnap at 22 s): still 26 s, i.e. 4 s after it.
        self.assertAlmostEqual(metrics.convergence_time(e, 22.0), 4.0, places=6)

    def test_heading_counts_too(self):
        e = err_series([(0, 30, 0.01, math.radians(12)), (30, 45, 0.01, math.radians(9))])
        self.assertAlmostEqual(metrics.convergence_time(e, 0.0), 30.0, places=6)

    def test_never_when_the_track_ends_too_soon(self):
        e = err_series([(0, 10, 0.5, 0), (10, 19.5, 0.0, 0)])  # 9.5 s of good samples
        self.assertIsNone(metrics.convergence_time(e, 0.0))

    def test_thresholds_are_strict(self):
        e = err_series([(0, 20, 0.05, 0.0)])  # exactly 50 mm is not below 50 mm
        self.assertIsNone(metrics.convergence_time(e, 0.0))


class NestTest(unittest.TestCase):
    def test_true_distance_at_drop_off_times(self):
        truth = straight_truth(10.0, speed=0.1)  # x = 0.1 t
        d = metrics.nest_errors([2.0, 5.55, 99.0], truth, (0.5, 0.0))
        self.assertAlmostEqual(d[0], 0.3)
        self.assertAlmostEqual(d[1], 0.055)
        self.assertIsNone(d[2])


# A 7 x 6 true map at 0.1 m, origin (0, 0): walls on the border and one
# pillar cell. Top row first.
TRUE_ROWS = [
    "#######",
    "#.....#",
    "#..#..#",
    "#.....#",
    "#.....#",
    "#######",
]


class MapTest(unittest.TestCase):
    def setUp(self):
        self.truth = metrics.Grid.from_rows(TRUE_ROWS, 0.1)
        self.start = (0.15, 0.15)  # cell (1, 1), free

    def test_perfect_map(self):
        s = metrics.map_scores(self.truth, self.truth, self.start)
        # Surface: the wall cells 4-adjacent to the 19 free cells: 5 + 5 top and
        # bottom, 4 + 4 left and right, and the pillar = 19 cells.
        self.assertEqual(s["surface_cells"], 19)
        self.assertEqual(s["reachable_free_cells"], 19)
        self.assertEqual((s["precision"], s["recall"], s["f1"]), (1.0, 1.0, 1.0))
        self.assertEqual(s["explored_fraction"], 1.0)

    def test_hand_counted_precision_recall_f1(self):
        est = metrics.Grid.from_rows([
            "???????",
            "?.....#",   # right wall cell seen (surface, correct)
            "?.##..#",   # (2, 3) is free truly: wrong; pillar found; right wall found
            "?.....?",
            "?.....?",
            "?######",   # bottom wall, 5 surface cells + the corner (correct, not surface)
        ], 0.1)
        s = metrics.map_scores(est, self.truth, self.start)
        # Predicted occupied 1 + 3 + 6 = 10, correct 9. Surface found: right
        # wall 2, pillar 1, bottom 5 = 8 of 19. P = 0.9, R = 8/19.
        self.assertEqual(s["predicted_occupied"], 10)
        self.assertEqual(s["predicted_correct"], 9)
        self.assertEqual(s["surface_found"], 8)
        self.assertAlmostEqual(s["precision"], 0.9)
        self.assertAlmostEqual(s["recall"], 8 / 19)
        self.assertAlmostEqual(s["f1"], 2 * 0.9 * (8 / 19) / (0.9 + 8 / 19))
        # Every one of the 19 free cells is known (2, 3 as occupied): 19 of 19.
        self.assertEqual(s["explored_fraction"], 1.0)

    def test_explored_counts_unknown(self):
        est = metrics.Grid.from_rows(["???????"] * 3 + ["?.....?"] * 2 + ["???????"], 0.1)
        s = metrics.map_scores(est, self.truth, self.start)
        self.assertAlmostEqual(s["explored_fraction"], 10 / 19)
        self.assertIsNone(s["precision"])  # nothing predicted occupied
        self.assertIsNone(s["f1"])

    def test_tolerance_one_cell(self):
        # The right wall drawn one cell inside (x = 5): wrong at the grid
        # resolution, right within one cell.
        est = metrics.Grid.from_rows(["???????", "?????#?", "?????#?", "?????#?", "?????#?",
                                      "???????"], 0.1)
        exact = metrics.map_scores(est, self.truth, self.start, 0)
        tol = metrics.map_scores(est, self.truth, self.start, 1)
        self.assertEqual(exact["predicted_correct"], 0)
        self.assertEqual(exact["f1"], 0.0)
        self.assertEqual(tol["precision"], 1.0)
        # Within one cell of x = 5: the 4 right-wall surface cells, the top and
        # bottom wall cells at x = 4, 5 (x = 6 is a corner, not surface):
        # 4 + 2 + 2 = 8 of 19.
        self.assertEqual(tol["surface_found"], 8)

    def test_other_origin_and_resolution(self):
        # The same truth at 0.05 m from origin (-0.1, -0.1): each estimate cell
        # is a quarter of a true cell; the true map's cells sample it at their
        # centres, so a perfect map still scores 1.
        fine = metrics.Grid(18, 16, 0.05, (-0.1, -0.1, 0.0))
        for iy in range(fine.height):
            for ix in range(fine.width):
                x, y = fine.centre(ix, iy)
                v = self.truth.value_at(x, y)
                fine.set(ix, iy, metrics.UNKNOWN if v is None else v)
        s = metrics.map_scores(fine, self.truth, self.start)
        self.assertEqual((s["precision"], s["recall"]), (1.0, 1.0))

    def test_finer_estimate_counted_on_its_own_cells(self):
        # One 5 cm hit in the right wall's cell (6, 2), off that cell's centre:
        # sampling the estimate at the true 10 cm centres would miss it.
        est = metrics.Grid(14, 12, 0.05)
        est.set(12, 5, metrics.OCCUPIED)  # centre (0.625, 0.275)
        s = metrics.map_scores(est, self.truth, self.start)
        self.assertEqual(s["resolution_m"], 0.05)
        self.assertEqual((s["predicted_occupied"], s["predicted_correct"]), (1, 1))
        # Surface at 5 cm: 10 + 10 along the top and bottom walls, 8 + 8 along
        # the sides, and the pillar's 4 cells (all on its rim).
        self.assertEqual(s["surface_cells"], 40)
        self.assertEqual(s["surface_found"], 1)
        self.assertEqual(s["reachable_free_cells"], 4 * 19)

    def test_rotated_origin(self):
        # Estimate grid turned by 90 deg about its origin (0.7, 0): its x axis
        # is the map's +y and its y axis the map's -x, so cell (ix, iy) is
        # centred at (0.7 - (iy + 0.5) res, (ix + 0.5) res). Filled by sampling
        # the truth, so it must score 1.
        g = metrics.Grid(6, 7, 0.1, (0.7, 0.0, math.pi / 2))
        for iy in range(g.height):
            for ix in range(g.width):
                v = self.truth.value_at(*g.centre(ix, iy))
                g.set(ix, iy, metrics.UNKNOWN if v is None else v)
        self.assertEqual(metrics.map_scores(g, self.truth, self.start)["f1"], 1.0)
        self.assertEqual(g.index_at(0.65, 0.05), (0, 0))

    def test_occupied_outside_the_true_map_is_wrong(self):
        est = metrics.Grid(9, 6, 0.1)  # two columns beyond the true map's right edge
        for iy in range(6):
            for ix in range(7):
                est.set(ix, iy, self.truth.get(ix, iy))
        est.set(8, 2, metrics.OCCUPIED)
        s = metrics.map_scores(est, self.truth, self.start)
        self.assertEqual(s["predicted_outside_true_map"], 1)
        n_occ = sum(1 for c in self.truth.cells if c == metrics.OCCUPIED)
        self.assertAlmostEqual(s["precision"], n_occ / (n_occ + 1))

    def test_unknown_true_cells_are_walls(self):
        # khep-sim blocks unknown cells (iar2016 is unknown outside its
        # walls): the left wall given as unknown is still a wall to find.
        truth = metrics.Grid.from_rows(["#######", "?.....#", "?..#..#", "?.....#", "?.....#",
                                        "#######"], 0.1)
        est = metrics.Grid.from_rows(["???????", "#??????", "#??????", "#??????", "#??????",
                                      "???????"], 0.1)
        s = metrics.map_scores(est, truth, self.start)
        self.assertEqual(s["surface_cells"], 19)
        self.assertEqual((s["predicted_occupied"], s["predicted_correct"]), (4, 4))
        self.assertEqual(s["surface_found"], 4)

    def test_start_in_a_wall_is_an_error(self):
        with self.assertRaisesRegex(metrics.MetricsError, "not in a free cell"):
            metrics.map_scores(self.truth, self.truth, (0.05, 0.05))

    def test_pooled_counts(self):
        a = metrics.finish_map_scores({"predicted_occupied": 10, "predicted_correct": 9,
                                       "predicted_outside_true_map": 0, "surface_cells": 20,
                                       "surface_found": 10, "reachable_free_cells": 100,
                                       "reachable_known": 50, "tolerance_cells": 0})
        b = dict(a, predicted_occupied=30, predicted_correct=15, surface_found=20)
        p = metrics.pool_map_scores([a, b])
        self.assertAlmostEqual(p["precision"], 24 / 40)
        self.assertAlmostEqual(p["recall"], 30 / 40)


def write_map(d, name, rows, res, origin, negate=False, comment=True):
    """map_server YAML + binary PGM: occupied 0, free 254, unknown 205."""
    h, w = len(rows), len(rows[0])
    px = {"#": 0, ".": 254, "?": 205}
    data = bytes(px[c] if not negate else 255 - px[c] for r in rows for c in r)
    with open(os.path.join(d, name + ".pgm"), "wb") as f:
        f.write(b"P5\n" + (b"# made by the test\n" if comment else b"") +
                b"%d %d\n255\n" % (w, h) + data)
    with open(os.path.join(d, name + ".yaml"), "w") as f:
        f.write("image: %s.pgm\nresolution: %g\norigin: [%g, %g, 0.0]\nnegate: %d\n"
                "occupied_thresh: 0.65\nfree_thresh: 0.196\n"
                % (name, res, origin[0], origin[1], 1 if negate else 0))
    return os.path.join(d, name + ".yaml")


class MapFileTest(unittest.TestCase):
    def test_pgm_yaml_with_negate_and_origin(self):
        with tempfile.TemporaryDirectory() as d:
            for negate in (False, True):
                p = write_map(d, "m%d" % negate, TRUE_ROWS, 0.1, (-0.2, 0.3), negate)
                g = mapio.load_map(p)
                self.assertEqual((g.width, g.height, g.resolution_m), (7, 6, 0.1))
                self.assertEqual(g.origin, (-0.2, 0.3, 0.0))
                # Image top row is the map's top: cell (3, 3) is the pillar.
                self.assertEqual(g.get(3, 3), metrics.OCCUPIED)
                self.assertEqual(g.get(1, 1), metrics.FREE)
                self.assertEqual(g.value_at(-0.15, 0.35), metrics.OCCUPIED)  # corner
                self.assertEqual(g.value_at(-0.05, 0.45), metrics.FREE)

    def test_unknown_and_errors(self):
        with tempfile.TemporaryDirectory() as d:
            g = mapio.load_map(write_map(d, "u", ["#?.", "..."], 0.05, (0, 0), comment=False))
            self.assertEqual(g.get(1, 1), metrics.UNKNOWN)
            with open(os.path.join(d, "bad.yaml"), "w") as f:
                f.write("image: u.pgm\norigin: [0, 0, 0]\n")
            with self.assertRaisesRegex(metrics.MetricsError, r"bad\.yaml: missing field "
                                                              r"'resolution'"):
                mapio.load_map(os.path.join(d, "bad.yaml"))

    def test_shipped_worlds_score_perfectly_against_themselves(self):
        worlds = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tools",
                              "sim", "worlds")
        for name in ("box", "iar2016"):
            w = mapio.World(os.path.join(worlds, name + ".yaml"))
            s = metrics.map_scores(w.map, w.map, w.start[:2])
            self.assertEqual(s["f1"], 1.0, name)
            self.assertGreater(s["surface_cells"], 300, name)


class RunFolderTest(unittest.TestCase):
    """analyse_seed on a hand-made run folder (the contract's files)."""

    def make_run(self, d, est_rows=None):
        os.makedirs(os.path.join(d, "sim"))
        # Truth: from the nest (0.35, 0.25) along +x at 0.05 m/s for 20 s,
        # kidnapped at 10 s back to (0.15, 0.15).
        truth = []
        for k in range(2001):
            t = k * 0.01
            x = 0.35 + 0.05 * t if t < 10 else 0.15 + 0.05 * (t - 10)
            y = 0.25 if t < 10 else 0.15
            truth.append((t, x, y, 0.0))
        with open(os.path.join(d, "sim", "trajectory.tum"), "w") as f:
            f.write("# truth\n" + "".join(tum_line(*p) for p in truth))
        with open(os.path.join(d, "sim", "events.log"), "w") as f:
            f.write("# khep-sim events: t_s kind key=value ...\n"
                    "0.000 start world=t seed=1\n"
                    "3.100 collision x=0.5 y=0.25 theta=0 mode=slide\n"
                    "5.000 delivery food=2 lamps=0,1 x=0.35 y=0.25 d=0.01\n"
                    "10.000 kidnap from_x=0.85 from_y=0.25 from_theta=0 to_x=0.15 to_y=0.15 "
                    "to_theta=0\n"
                    "12.000 collision x=0.2 y=0.15 theta=0 mode=stop\n"
                    "15.000 delivery food=1 lamps=1 x=0.35 y=0.25 d=0.02\n"
                    "20.000 end sim_s=20.000 wall_s=3 reason=duration\n")
        # Estimate every 20 ms: 20 mm off in y until the kidnap, then still at
        # the old place (lost) until 13 s, then 10 mm off in x.
        est = []
        for k in range(1000):
            t = k * 0.02
            if k < 500:
                est.append((t, 0.35 + 0.05 * t, 0.27, 0.0))
            elif k < 650:
                est.append((t, 0.85, 0.25, 0.0))
            else:
                est.append((t, 0.16 + 0.05 * (t - 10), 0.15, 0.0))
        with open(os.path.join(d, "trajectory_estimate.tum"), "w") as f:
            f.write("# estimate, map frame\n" + "".join(tum_line(*p) for p in est))
        # Drop-offs: khepd thought it was 1 mm from the nest; the truth says
        # otherwise at those times. It followed a path from 3 s to 3.5 s.
        summary = {"mode": "localise", "world": "t", "seed": 1, "duration_s": 20.0,
                   "sim_time_s": 20.0, "cpu_s": 0.5, "map_built": est_rows is not None,
                   "rounds": 2, "food_delivered": 3, "food_per_minute": 9.0,
                   "dropoffs": [{"t_s": 1.0, "est_x_m": 0.4, "est_y_m": 0.25,
                                 "est_nest_error_m": 0.001},
                                {"t_s": 4.0, "est_x_m": 0.55, "est_y_m": 0.25,
                                 "est_nest_error_m": 0.001}],
                   "nest": {"x_m": 0.35, "y_m": 0.25, "radius_m": 0.1},
                   "link": {"frames_rx": 10, "frames_tx": 5, "crc_errors": 0, "drops": 0,
                            "rtt_ms_median": 1},
                   "following_s": [[3.0, 3.5], [11.0, 12.0]]}
        with open(os.path.join(d, "summary.json"), "w") as f:
            json.dump(summary, f)
        if est_rows is not None:
            write_map(d, "map", est_rows, 0.1, (0.0, 0.0))
        world_dir = os.path.join(d, "world")
        os.makedirs(world_dir)
        write_map(world_dir, "true", TRUE_ROWS, 0.1, (0.0, 0.0))
        with open(os.path.join(world_dir, "t.yaml"), "w") as f:
            f.write("name: t\nmap: true.yaml\nstart: {x: 0.35, y: 0.25, theta: 0}\n"
                    "nest: {x: 0.35, y: 0.25, radius: 0.1}\n")
        return mapio.World(os.path.join(world_dir, "t.yaml"))

    def test_run_folder_metrics(self):
        with tempfile.TemporaryDirectory() as d:
            world = self.make_run(d, est_rows=TRUE_ROWS)
            r = runs.analyse_seed(d, world, "localise", {
                "seed": 1, "time_offset_s": 0.0,
                "run": {"exit_code": 0, "cpu_s": 1.5, "wall_s": 3.0}})
            # Drop-offs from the truth: at 1 s x = 0.40 (50 mm from the nest), at
            # 4 s x = 0.55 (200 mm): one within 10 cm, worst 0.2 m.
            self.assertEqual(r["dropoffs"], 2)
            self.assertEqual(r["dropoffs_within_10cm"], 1)
            self.assertAlmostEqual(r["nest_error_max_m"], 0.2, places=6)
            self.assertEqual([d_["est_nest_error_m"] for d_ in r["dropoff_list"]],
                             [0.001, 0.001])
            self.assertAlmostEqual(r["food_per_minute"], 3 / (20 / 60))
            self.assertEqual(r["collisions"], 2)
            # The collision at 3.1 s is inside [3.0, 3.5); the one at 12.0 s
            # is at the end of [11.0, 12.0), so outside.
            self.assertEqual(r["collisions_while_following"], 1)
            self.assertAlmostEqual(r["cpu_s_per_sim_min"], 1.5 / (20 / 60))
            # ATE: 500 samples 20 mm off, 150 lost ones (x error 0.85 - true x,
            # y error 0.1 m), 350 samples 10 mm off; RMSE over the 1000.
            se = 500 * 0.02 ** 2 + 350 * 0.01 ** 2
            for k in range(500, 650):
                t = k * 0.02
                se += (0.85 - (0.15 + 0.05 * (t - 10))) ** 2 + 0.1 ** 2
            self.assertAlmostEqual(r["ate_position_rmse_m"], math.sqrt(se / 1000), places=6)
            self.assertEqual(r["ate_heading_rmse_rad"], 0.0)
            # Convergence from the kidnap at 10 s: good from 13 s on, held to 20 s
            # is only 7 s: never. The map equals the truth: F1 1.
            self.assertEqual(r["convergence"][0]["from"], "kidnap")
            self.assertIsNone(r["convergence_s"])
            self.assertFalse(r["converged_within_60s"])
            self.assertEqual(r["map_f1"], 1.0)
            self.assertEqual(r["link"]["frames_rx"], 10)
            for k in runs.SEED_KEYS:
                self.assertIn(k, r)

    def rewrite_summary(self, d, **fields):
        with open(os.path.join(d, "summary.json"), encoding="utf-8") as f:
            summary = json.load(f)
        summary.update(fields)
        with open(os.path.join(d, "summary.json"), "w", encoding="utf-8") as f:
            json.dump(summary, f)

    def test_returns_scored_of_every_return_started(self):
        # Three returns: two dropped off (one 50 mm from the nest, one 200 mm
        # by the truth), one abandoned after two retries. Within 10 cm is 1 of
        # the 3 started, not 1 of the 2 completed.
        with tempfile.TemporaryDirectory() as d:
            world = self.make_run(d)
            self.rewrite_summary(d, returns={"started": 3, "completed": 2, "abandoned": 1,
                                             "retried": 1, "retries": 2, "in_progress": 0})
            r = runs.analyse_seed(d, world, "localise", {"seed": 1})
            self.assertEqual(r["returns_started"], 3)
            self.assertEqual(r["returns_completed"], 2)
            self.assertEqual(r["returns_abandoned"], 1)
            self.assertEqual(r["returns_retried"], 1)
            self.assertEqual(r["return_retries"], 2)
            self.assertEqual(r["returns_within_10cm"], 1)
            self.assertAlmostEqual(r["return_success_rate"], 1 / 3)
            self.assertEqual(r["notes"], [])
            t = runs.total([r, dict(r, seed=2)])
            self.assertEqual(t["returns_started"], 6)
            self.assertEqual(t["returns_abandoned"], 2)
            self.assertAlmostEqual(t["return_success_rate"], 1 / 3)
            text, notes = report.arena_table([{"world": {"name": "t"}, "robot": None,
                                               "duration_s": 20.0, "seeds": [r], "total": t}])
            self.assertEqual(notes, [])
            self.assertIn("| 6 | 2 (33.3 %) | 2 (33.3 %) | 2 (33.3 %) | 200.0 |", text)

    def test_returns_that_do_not_add_up_or_are_missing(self):
        with tempfile.TemporaryDirectory() as d:
            world = self.make_run(d)
            # A return still on at the end is started, not completed: fine.
            self.rewrite_summary(d, returns={"started": 3, "completed": 2, "abandoned": 0,
                                             "retried": 0, "retries": 0, "in_progress": 1})
            r = runs.analyse_seed(d, world, "localise", {"seed": 1})
            self.assertEqual(r["notes"], [])
            self.assertAlmostEqual(r["return_success_rate"], 1 / 3)
            # Counts that do not add up are scored and flagged.
            self.rewrite_summary(d, returns={"started": 1, "completed": 2, "abandoned": 0,
                                             "retried": 0, "retries": 0, "in_progress": 0})
            r = runs.analyse_seed(d, world, "localise", {"seed": 1})
            self.assertIn("1 started but 2 completed", " ".join(r["notes"]))
            # A count that is not one: not scored, the field named.
            self.rewrite_summary(d, returns={"started": "3", "completed": 2, "abandoned": 0,
                                             "retried": 0, "retries": 0, "in_progress": 0})
            r = runs.analyse_seed(d, world, "localise", {"seed": 1})
            self.assertIsNone(r["returns_started"])
            self.assertIn("field 'returns': 'started' missing or not a count", " ".join(r["notes"]))
            # An older khepd: no returns at all.
            self.rewrite_summary(d, returns=None)
            r = runs.analyse_seed(d, world, "localise", {"seed": 1})
            self.assertIsNone(r["returns_started"])
            self.assertIsNone(r["return_success_rate"])

    def test_missing_optional_files(self):
        with tempfile.TemporaryDirectory() as d:
            world = self.make_run(d)
            os.unlink(os.path.join(d, "summary.json"))
            os.unlink(os.path.join(d, "trajectory_estimate.tum"))
            r = runs.analyse_seed(d, world, "map-only", {"seed": 2, "time_offset_s": 0.0})
            self.assertIsNone(r["dropoffs"])
            self.assertIsNone(r["ate_position_rmse_m"])
            self.assertIsNone(r["map_f1"])
            self.assertEqual(r["collisions"], 2)
            self.assertIsNone(r["collisions_while_following"])
            text = " ".join(r["notes"])
            self.assertIn("summary.json missing", text)
            self.assertIn("trajectory_estimate.tum missing", text)
            self.assertIn("map.yaml missing", text)

    def test_convergence_reference(self):
        with tempfile.TemporaryDirectory() as d:
            world = self.make_run(d)
            ev = os.path.join(d, "sim", "events.log")
            with open(ev) as f:
                lines = [ln for ln in f if " kidnap " not in ln]
            with open(ev, "w") as f:
                f.writelines(lines)
            known = runs.analyse_seed(d, world, "localise", {"seed": 1, "start": "known"})
            self.assertEqual(known["convergence"], [])
            self.assertIsNone(known["converged_within_60s"])
            # Unknown start: from 0 s. Good (20 mm) for 0 .. 9.98 s only, then
            # lost, then good from 13 s to the end at 19.98 s: never 10 s.
            unknown = runs.analyse_seed(d, world, "localise", {"seed": 1, "start": "unknown"})
            self.assertEqual(unknown["convergence"][0]["from"], "start")
            self.assertIsNone(unknown["convergence_s"])
            self.assertIs(unknown["converged_within_60s"], False)

    def test_total_pools_seeds(self):
        with tempfile.TemporaryDirectory() as d:
            world = self.make_run(d, est_rows=TRUE_ROWS)
            r = runs.analyse_seed(d, world, "localise", {
                "seed": 1, "time_offset_s": 0.0, "run": {"exit_code": 0, "cpu_s": 1.5}})
            t = runs.total([r, dict(r, seed=2)])
            self.assertEqual(t["dropoffs"], 4)
            self.assertEqual(t["dropoffs_within_10cm"], 2)
            self.assertAlmostEqual(t["nest_error_max_m"], 0.2, places=6)
            self.assertAlmostEqual(t["food_per_minute"], 6 / (40 / 60))
            self.assertAlmostEqual(t["ate_position_rmse_m"], r["ate_position_rmse_m"])
            self.assertEqual(t["collisions"], 4)
            self.assertEqual(t["map_f1"], 1.0)
            self.assertEqual(t["converged_within_60s"], 0)
            for k in runs.SEED_KEYS:
                self.assertIn(k, t)


class FoodFromTruthTest(unittest.TestCase):
    """Food per minute is the simulator's count (its delivery events), never
    khepd's, which is kept beside it and flagged when it differs."""

    make_run = RunFolderTest.make_run

    def set_khepd_food(self, d, n):
        p = os.path.join(d, "summary.json")
        with open(p) as f:
            s = json.load(f)
        s["food_delivered"] = n
        s["food_per_minute"] = n / (20 / 60)
        with open(p, "w") as f:
            json.dump(s, f)

    def test_khepd_counting_one_more_is_flagged(self):
        with tempfile.TemporaryDirectory() as d:
            world = self.make_run(d)
            self.set_khepd_food(d, 4)  # the simulator saw 3 (2 + 1)
            r = runs.analyse_seed(d, world, "localise", {"seed": 1})
            self.assertEqual(r["food_delivered"], 3)
            self.assertEqual(r["deliveries"], 2)
            self.assertAlmostEqual(r["food_per_minute"], 3 / (20 / 60))
            self.assertEqual(r["food_delivered_khepd"], 4)
            self.assertAlmostEqual(r["food_per_minute_khepd"], 4 / (20 / 60))
            self.assertIs(r["food_count_differs"], True)
            self.assertIn("khepd counted 4 food delivered, the simulator saw 3 in 2 deliveries",
                          " ".join(r["notes"]))
            t = runs.total([r, dict(r, seed=2)])
            self.assertEqual(t["food_delivered"], 6)
            self.assertEqual(t["food_delivered_khepd"], 8)
            self.assertEqual(t["food_count_differs_seeds"], 2)
            self.assertAlmostEqual(t["food_per_minute"], 6 / (40 / 60))
            # Flagged in the seed table and in the compare table.
            text = report.table([r], t)
            self.assertIn("| 3 | 4 ! | 9.00 |", text)
            rep = {"world": {"name": "t"}, "mode": "localise", "scenario": {},
                   "duration_s": 20.0, "seeds": [r], "total": t}
            self.assertIn("| 9.00 (khepd 12.00 !) |", report.compare_table([rep]))

    def test_khepd_count_never_moves_food_per_minute(self):
        with tempfile.TemporaryDirectory() as d:
            world = self.make_run(d)
            for n in (0, 3, 10):
                self.set_khepd_food(d, n)
                r = runs.analyse_seed(d, world, "localise", {"seed": 1})
                self.assertAlmostEqual(r["food_per_minute"], 3 / (20 / 60))
                self.assertEqual(r["food_count_differs"], n != 3)
            text = report.table([r], runs.total([r]))
            self.assertIn("| 3 | 10 ! |", text)

    def test_no_delivery_events_is_no_food(self):
        with tempfile.TemporaryDirectory() as d:
            world = self.make_run(d)
            ev = os.path.join(d, "sim", "events.log")
            with open(ev) as f:
                lines = [ln for ln in f if " delivery " not in ln]
            with open(ev, "w") as f:
                f.writelines(lines)
            r = runs.analyse_seed(d, world, "localise", {"seed": 1})
            self.assertEqual(r["food_delivered"], 0)
            self.assertEqual(r["food_per_minute"], 0.0)
            self.assertIs(r["food_count_differs"], True)  # khepd said 3

    def test_without_events_food_is_unknown(self):
        with tempfile.TemporaryDirectory() as d:
            world = self.make_run(d)
            os.unlink(os.path.join(d, "sim", "events.log"))
            r = runs.analyse_seed(d, world, "localise", {"seed": 1})
            self.assertIsNone(r["food_delivered"])
            self.assertIsNone(r["food_per_minute"])
            self.assertEqual(r["food_delivered_khepd"], 3)
            self.assertIsNone(r["food_count_differs"])

    def test_bad_food_value_names_the_file(self):
        with tempfile.TemporaryDirectory() as d:
            world = self.make_run(d)
            with open(os.path.join(d, "sim", "events.log"), "a") as f:
                f.write("19.000 delivery food=two lamps=0\n")
            with self.assertRaises(metrics.MetricsError) as e:
                runs.analyse_seed(d, world, "localise", {"seed": 1})
            self.assertIn("events.log: delivery at 19.000 s: food 'two'", str(e.exception))


class TimingTest(unittest.TestCase):
    """khepd's latency figures (summary.json "ticks") and the simulator's
    pace (its end event) in the seed and total rows."""

    make_run = RunFolderTest.make_run

    def test_latency_late_and_missed(self):
        with tempfile.TemporaryDirectory() as d:
            world = self.make_run(d)
            p = os.path.join(d, "summary.json")
            with open(p) as f:
                s = json.load(f)
            s["ticks"] = {"ticks": 1000, "commanded": 998, "late": 3, "missed": 2,
                          "late_threshold_us": 20000, "latency_us_p50": 300,
                          "latency_us_p99": 1900, "latency_us_max": 24000}
            with open(p, "w") as f:
                json.dump(s, f)
            r = runs.analyse_seed(d, world, "localise", {"seed": 1})
            self.assertEqual((r["latency_us_p50"], r["latency_us_p99"], r["latency_us_max"]),
                             (300, 1900, 24000))
            self.assertEqual((r["ticks"], r["ticks_late"], r["ticks_missed"]), (1000, 3, 2))
            # events.log's end line: 20 s simulated in 3 s of wall time.
            self.assertAlmostEqual(r["sim_realtime_factor"], 20 / 3)
            r2 = dict(r, seed=2, latency_us_p50=500, latency_us_p99=1000, latency_us_max=9000)
            t = runs.total([r, r2])
            self.assertEqual((t["ticks"], t["ticks_late"], t["ticks_missed"]), (2000, 6, 4))
            self.assertEqual(t["latency_us_p99"], 1900)
            self.assertEqual(t["latency_us_max"], 24000)
            text = report.table([r], t)
            self.assertIn("| 300 / 1900 / 24000 | 3 / 2 |", text)
            rep = {"world": {"name": "t"}, "mode": "localise", "scenario": {},
                   "duration_s": 20.0, "seeds": [r, r2], "total": t, "realtime": True,
                   "busy": {"workers": 2}}
            row = report.compare_table([rep]).splitlines()[2]
            self.assertIn("| real time, busy (2 load workers) |", row)
            self.assertIn("| 500 / 1900 / 24000 | 6 / 4 |", row)


class LoadTest(unittest.TestCase):
    """khep-eval --busy's load: real processes that spin until stopped."""

    def test_workers_run_until_stopped(self):
        from khep_eval import load
        with load.Load(2) as busy:
            self.assertEqual(busy.running(), 2)
            pids = [p.pid for p in busy.procs]
        self.assertEqual(busy.running(), 0)
        for pid in pids:
            self.assertFalse(os.path.exists("/proc/%d" % pid), pid)


class ScoreCommandTest(unittest.TestCase):
    """khep-eval score RUN_DIR: the same scorer on one folder, as text."""

    make_run = RunFolderTest.make_run

    def test_score_prints_true_nest_errors(self):
        import contextlib
        import io
        from khep_eval import cli
        with tempfile.TemporaryDirectory() as d:
            world = self.make_run(d)
            out = io.StringIO()
            with contextlib.redirect_stdout(out):
                rc = cli.score_main([d, "--world", world.path, "--json", d + "/score.json"],
                                    {"source_dir": d})
            self.assertEqual(rc, cli.EXIT_OK)
            text = out.getvalue()
            # 50 mm and 200 mm from the nest (test_run_folder_metrics).
            self.assertIn("drop-off 1: t 1.00 s, TRUE nest distance 50.0 mm (estimated 1.0 mm)",
                          text)
            self.assertIn("drop-off 2: t 4.00 s, TRUE nest distance 200.0 mm", text)
            self.assertIn("1 of 2 drop-offs within 10 cm", text)
            self.assertIn("collisions: 2 (while following a path: 1)", text)
            self.assertIn("food delivered (simulator): 3 in 2 deliveries; khepd counted 3\n",
                          text)
            with open(d + "/score.json") as f:
                self.assertEqual(json.load(f)["dropoffs_within_10cm"], 1)


class CompareTableTest(unittest.TestCase):
    def rep(self, seeds):
        return {"world": {"name": "box"}, "mode": "localise", "scenario": {"start": "known"},
                "duration_s": 300.0, "seeds": [{"seed": s} for s in seeds], "total": {}}

    def test_rows_name_their_seeds(self):
        # A row says which seeds it is of, so report seeds (1-10) and tuning
        # seeds (101-110) cannot be mixed up in a table.
        rows = report.compare_table([self.rep(range(1, 11)), self.rep([103, 101, 102]),
                                     self.rep([1, 3])]).splitlines()
        self.assertIn("| box | localise | start known | 1-10 x 300 |", rows[2])
        self.assertIn("| 101-103 x 300 |", rows[3])
        self.assertIn("| 1,3 x 300 |", rows[4])


class ArenaTableTest(unittest.TestCase):
    """tools/eval/arena-table's rows (khep-eval compare --table arena)."""

    def rep(self, world, robot, **total):
        t = {"dropoffs": 8, "dropoffs_within_10cm": 6, "nest_error_max_m": 0.2345,
             "ate_position_rmse_m": 0.0456, "ate_heading_rmse_rad": math.pi / 36,
             "collisions_while_following": 2, "food_per_minute": 1.234}
        t.update(total)
        return {"world": {"name": world}, "robot": {"name": robot} if robot else None,
                "duration_s": 600.0, "seeds": [{"seed": 1}, {"seed": 2}], "total": t}

    def test_row_per_arena_and_robot(self):
        text, notes = report.arena_table([self.rep("widebox", "curve2"),
                                          self.rep("box", None, returns_started=10,
                                                   returns_abandoned=1, returns_retried=3)])
        lines = text.splitlines()
        self.assertEqual(len(lines), 4)
        self.assertIn("| arena | robot | seeds x s | returns started | within 10 cm (true) | "
                      "abandoned | retried |", lines[0])
        # No returns_started: the 8 drop-offs stand in, marked, with a note;
        # 6 of 8 is 75.0 %; 5 degrees; 2 contacts; the simulator's 1.23.
        self.assertEqual(lines[2], "| widebox | curve2 | 1-2 x 600 | 8\\* | 6 (75.0 %) | "
                                   "not measured | not measured | 234.5 | 45.6 | 5.0 | 2 | 1.23 |")
        self.assertEqual(len(notes), 1)
        self.assertIn("returns_started", notes[0])
        # With the counts of returns: 6 of 10 within 10 cm, 1 of 10 abandoned.
        self.assertEqual(lines[3], "| box | world's | 1-2 x 600 | 10 | 6 (60.0 %) | 1 (10.0 %) | "
                                   "3 (30.0 %) | 234.5 | 45.6 | 5.0 | 2 | 1.23 |")

    def test_totals_sum_contacts_while_following(self):
        t = runs.total([{"seed": 1, "collisions_while_following": 2},
                        {"seed": 2, "collisions_while_following": 0},
                        {"seed": 3, "collisions_while_following": None}])
        self.assertEqual(t["collisions_while_following"], 2)
        self.assertIsNone(t["returns_started"])


class RelocTableTest(unittest.TestCase):
    """tools/eval/arena-table's re-convergence rows (khep-eval compare --table reloc)."""

    def rep(self, start, kidnap, times):
        seeds = [{"seed": 101 + i,
                  "convergence": [{"from": "kidnap" if kidnap else "start", "seconds": c}]}
                 for i, c in enumerate(times)]
        within = sum(1 for c in times if c is not None and c <= 60)
        known = sorted(c for c in times if c is not None)
        return {"world": {"name": "box"}, "robot": {"name": "nominal"}, "duration_s": 180.0,
                "scenario": {"start": start, "kidnap": kidnap}, "seeds": seeds,
                "total": {"convergence_seeds": len(times), "converged_within_60s": within,
                          "convergence_s_median": known[len(known) // 2] if known else None,
                          "ate_position_rmse_m": 0.1234}}

    def test_rows_say_what_was_found_and_how_fast(self):
        lines = report.reloc_table([self.rep("unknown", [], [12.0, 30.5, 75.0]),
                                    self.rep("known", ["60:random"], [8.0, None, 20.0])
                                    ]).splitlines()
        self.assertEqual(len(lines), 4)
        self.assertIn("| arena | robot | start | seeds x s | converged within 60 s |", lines[0])
        # 2 of 3 within 60 s; the slowest 75.0 s is the worst.
        self.assertEqual(lines[2], "| box | nominal | unknown start | 101-103 x 180 | 2 / 3 | "
                                   "30.5 | 75.0 | 123.4 |")
        # A seed that never converged is named in the worst column.
        self.assertEqual(lines[3], "| box | nominal | kidnap at 60 s (random place) | "
                                   "101-103 x 180 | 2 / 3 | 20.0 | never (1) | 123.4 |")



class SlamTableTest(unittest.TestCase):
    """tools/eval/slam-table's rows (khep-eval compare --table slam)."""

    def rep(self, mode, task_args, f1, **total):
        t = {"map_f1_within_1_cell": f1, "map_explored_fraction": 0.5,
             "ate_position_rmse_m": 0.0456, "ate_heading_rmse_rad": math.radians(3.0),
             "collisions": 1, "cpu_s_per_sim_min": 2.5}
        t.update(total)
        return {"world": {"name": "box"}, "robot": {"name": "nominal"}, "mode": mode,
                "command": ["khep-eval", "--world", "box", "--mode", mode] + task_args,
                "duration_s": 900.0, "seeds": [{"seed": 1}, {"seed": 2}], "total": t}

    def test_rows_against_map_only(self):
        text, notes = report.slam_table([
            self.rep("map-only", ["--khepd-arg=--task", "--khepd-arg=explore"], 0.8),
            self.rep("slam", ["--khepd-arg", "--task", "--khepd-arg", "mission"], 0.6,
                     returns_started=4, returns_within_10cm=3, food_per_minute=1.5),
            self.rep("dead-reckoning", [], None)])
        lines = text.splitlines()
        self.assertEqual(len(lines), 5)
        self.assertIn("| arena | robot | method | seeds x s | map F1 +-1 | of map-only |", lines[0])
        self.assertEqual(lines[2], "| box | nominal | map-only, explore | 1-2 x 900 | 0.800 | "
                                   "1 (reference) | 50% | 45.6 | 3.0 | - | - | 1 | 2.50 |")
        # 0.6 / 0.8 = 0.75 of map-only; 3 of 4 started returns within 10 cm.
        self.assertEqual(lines[3], "| box | nominal | slam, mission | 1-2 x 900 | 0.600 | 0.75 | "
                                   "50% | 45.6 | 3.0 | 3 / 4 | 1.50 | 1 | 2.50 |")
        # No task given: khepd's default for the mode; no map: no ratio.
        self.assertIn("| dead-reckoning, default | 1-2 x 900 | - | - |", lines[4])
        self.assertEqual(len(notes), 1)

    def test_compare_refuses_what_is_not_a_report(self):
        import contextlib
        import io
        from khep_eval import cli
        with tempfile.TemporaryDirectory() as d:
            for text, field in [('{"world": {}}', "mode"), ("[1]", "world"),
                                ('{"world": {"name": 3}, "mode": "slam", "duration_s": 1, '
                                 '"seeds": [], "total": {}, "command_line": "x"}', "world.name")]:
                with open(os.path.join(d, "report.json"), "w") as f:
                    f.write(text)
                err = io.StringIO()
                with contextlib.redirect_stderr(err):
                    rc = cli.compare_main([d, "--table", "slam"])
                self.assertEqual(rc, cli.EXIT_USAGE)
                self.assertIn("not a khep-eval report: field " + field, err.getvalue())


if __name__ == "__main__":
    unittest.main()
