"""Worlds and maps, as khep's one loader of those formats reads them.

khep-eval parses neither the world format nor map_server YAML + PGM: it
asks khep-sim (`--print-world`, `--print-map`), which loads and checks
them with the code khepd uses (host/world, host/mapping), and reads the
JSON it prints (host/world/include/khep/world/world_json.hpp). So a file
khepd or the simulator refuses is refused here with the same message.

For scoring a cell is free (0), occupied (100) or unknown: anything else,
so the in-between shades of a 'scale' map count as unknown, as before.
"""

import json
import os
import subprocess

from .metrics import FREE, OCCUPIED, UNKNOWN, Grid, MetricsError

_program = None

# MapImage cell value -> the scorer's class.
_CLASSES = bytes(FREE if v == 0 else OCCUPIED if v == 100 else UNKNOWN for v in range(256))


def set_program(path):
    """The khep-sim that reads worlds and maps (default: $KHEP_SIM)."""
    global _program
    _program = path


def _dump(args):
    prog = _program or os.environ.get("KHEP_SIM")
    if not prog:
        raise MetricsError("no khep-sim to read worlds and maps with (build it, pass --build "
                           "BUILD or --khep-sim, or set KHEP_SIM)")
    try:
        r = subprocess.run([prog] + args, capture_output=True, timeout=120)
    except (OSError, subprocess.TimeoutExpired) as e:
        raise MetricsError("cannot run %s %s: %s" % (prog, " ".join(args), e)) from None
    if r.returncode != 0:
        lines = r.stderr.decode("utf-8", "replace").strip().splitlines()
        text = lines[-1] if lines else "%s exited with %d" % (prog, r.returncode)
        raise MetricsError(text[len("khep-sim: "):] if text.startswith("khep-sim: ") else text)
    try:
        return json.loads(r.stdout.decode("utf-8"))
    except ValueError as e:
        raise MetricsError("%s %s: unreadable JSON (%s)" % (prog, " ".join(args), e)) from None


def _grid(m):
    cells = bytearray(bytes.fromhex(m["cells_hex"]).translate(_CLASSES))
    return Grid(m["width"], m["height"], m["resolution_m"], m["origin"], cells)


def load_map(yaml_path):
    """map_server YAML (+ its image) -> Grid."""
    return _grid(_dump(["--print-map", yaml_path]))


class World:
    """The parts of a khep-sim world file the evaluation needs."""

    def __init__(self, path, robot=None):
        """robot: a robot file (khep-sim --robot) in place of the world's
        simulated robot, or None."""
        self.path = os.path.abspath(path)
        doc = _dump(["--print-world", "--world", path] + (["--robot", robot] if robot else []))
        self.name = doc["name"]
        self.map_path = os.path.abspath(doc["map_path"])
        s, n = doc["start"], doc["nest"]
        self.start = (s["x_m"], s["y_m"], s["theta_rad"])
        self.nest = (n["x_m"], n["y_m"])
        self.nest_radius_m = n["radius_m"]
        self.food = [(f["x_m"], f["y_m"]) for f in doc["food"]]
        self.robot_radius_m = doc["robot"]["radius_m"]
        self.robot_name = doc["robot"].get("name") or None
        self.map = _grid(doc["map"])
