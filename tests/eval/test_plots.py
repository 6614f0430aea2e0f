"""khep-eval's plots (tools/eval/khep_eval/plots.py) in the look of khepd's
mission picture: the palette file both read (host/app/mission_palette.txt)
holds every layer with a colour, a symbol and a legend name, and the plots
draw each layer in its colour, symbol and name."""

import os
import re
import sys
import tempfile
import unittest

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..",
                                "tools", "eval"))
from khep_eval import metrics, plots  # noqa: E402

import matplotlib.pyplot as plt  # noqa: E402  (plots chose the backend)

# The layers khepd's mission picture draws (host/app/mission_picture.cpp).
LAYERS = ["free", "unknown", "built_wall", "wall", "nest", "lamp", "lamp_picked", "site",
          "site_collected", "true_track", "estimate_track", "start", "dropoff_true",
          "dropoff_est"]
COLOUR = re.compile(r"^#[0-9a-f]{6}$")


class World:
    name = "test"
    nest = (0.3, 0.3)
    nest_radius_m = 0.1
    food = [(0.8, 0.2), (0.2, 0.6)]
    start = (0.3, 0.3, 1.5708)

    def __init__(self):
        cells = bytearray([metrics.FREE]) * (20 * 16)
        for ix in range(20):
            cells[ix] = metrics.OCCUPIED
        self.map = metrics.Grid(20, 16, 0.05, (0.0, 0.0, 0.0), cells)


class PaletteTest(unittest.TestCase):
    def test_every_layer_has_a_colour_symbol_and_name(self):
        for key in LAYERS:
            p = plots.PALETTE[key]
            self.assertRegex(p["colour"], COLOUR, key)
            self.assertTrue(p["fill"] is None or COLOUR.match(p["fill"]), key)
            self.assertIn(p["symbol"], ["cells", "line"] + list(plots._MARKERS), key)
            self.assertTrue(p["legend"], key)
        self.assertEqual(plots.PALETTE["true_track"]["legend"], "true track (khep-sim)")

    def test_layers_drawn_in_palette_colours_and_names(self):
        fig, ax = plt.subplots()
        plots._line(ax, "estimate_track", [0, 1], [0, 1])
        plots._symbol(ax, "dropoff_est", 0.5, 0.5, label=True)
        plots._symbol(ax, "lamp_picked", 0.2, 0.2, label=True)
        est, drop, lamp = ax.lines
        self.assertEqual(est.get_color(), plots.PALETTE["estimate_track"]["colour"])
        self.assertEqual(est.get_label(), "estimated track (khepd)")
        self.assertEqual(drop.get_marker(), "x")
        self.assertEqual(drop.get_label(), plots.PALETTE["dropoff_est"]["legend"])
        self.assertEqual(lamp.get_marker(), "*")
        self.assertEqual(lamp.get_markerfacecolor(), plots.PALETTE["lamp_picked"]["fill"])
        plt.close(fig)
        img, _ext = plots._map_image(World().map)
        self.assertEqual(img[-1][0], plots._rgb(plots.PALETTE["wall"]["colour"]))
        self.assertEqual(img[0][0], plots._rgb(plots.PALETTE["free"]["colour"]))

    def test_trajectory_plot_written(self):
        seed = {"seed": 1, "_truth": [(t * 0.1, 0.3 + 0.01 * t, 0.3, 0) for t in range(50)],
                "_estimate": [(t * 0.1, 0.31 + 0.01 * t, 0.3, 0) for t in range(50)],
                "dropoff_list": [{"est_x_m": 0.31, "est_y_m": 0.3, "true_x_m": 0.33,
                                  "true_y_m": 0.32}]}
        with tempfile.TemporaryDirectory() as d:
            self.assertEqual(plots.trajectories(d, World(), [seed]), "trajectory.png")
            with open(os.path.join(d, "trajectory.png"), "rb") as f:
                self.assertEqual(f.read(8), b"\x89PNG\r\n\x1a\n")


if __name__ == "__main__":
    unittest.main()
