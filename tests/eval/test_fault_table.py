"""tools/eval/fault-table end to end against the real khepd and khep-sim:
the rows it prints are read from the faults it made.

  test_fault_table.py FAULT_TABLE OUT_DIR [--all]

Without --all, a few quick faults (a bad world, a torn klog, SIGINT); with
--all the whole table (about five minutes), every fault a row, none left
unmeasured."""

import os
import re
import shutil
import subprocess
import sys
import unittest

sys.dont_write_bytecode = True
TOOL = OUT = None
ALL = False
QUICK = ("world_no_map", "klog_torn_tail", "sigint")


def rows(text):
    """{fault title: (did, lost)} of a Markdown fault table."""
    out = {}
    for line in text.splitlines():
        if line.startswith("| ") and not line.startswith("| fault |"):
            cells = [c.strip() for c in re.split(r"(?<!\\)\|", line)[1:-1]]
            out[cells[0]] = tuple(cells[1:])
    return out


class FaultTable(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        shutil.rmtree(OUT, ignore_errors=True)
        cmd = [TOOL, OUT] + ([] if ALL else ["--only", ",".join(QUICK)])
        cls.proc = subprocess.run(cmd, capture_output=True, text=True, timeout=900)
        sys.stderr.write(cls.proc.stdout + cls.proc.stderr)
        cls.rows = rows(cls.proc.stdout)
        listing = subprocess.run([TOOL, "--list"], capture_output=True, text=True, timeout=60)
        cls.listed = [ln.split(None, 2) for ln in listing.stdout.splitlines()]

    def row(self, prefix):
        hits = [v for k, v in self.rows.items() if k.startswith(prefix)]
        self.assertEqual(len(hits), 1, "%s in %s" % (prefix, list(self.rows)))
        return hits[0]

    def test_table_written(self):
        self.assertEqual(self.proc.returncode, 0)
        with open(os.path.join(OUT, "fault-table.md")) as f:
            self.assertEqual(rows(f.read()), self.rows)
        self.assertRegex(self.proc.stdout, r"Made by `tools/eval/fault-table` at revision \S+")

    def test_bad_world_row(self):
        did, lost = self.row("a world without `map:`")
        self.assertRegex(did, r"^exit 2: .*world\.yaml: field 'map'")
        self.assertTrue(lost.startswith("nothing"), lost)

    def test_torn_klog_row(self):
        did, lost = self.row("a klog cut inside its last record")
        m = re.search(r"cut at byte (\d+) of (\d+)\. log info: torn tail (\d+) bytes", did)
        self.assertIsNotNone(m, did)
        # The torn record starts where the reader stopped: byte N - torn.
        self.assertIn("klog bytes %d-%s" % (int(m.group(1)) - int(m.group(3)), m.group(1)), lost)

    def test_sigint_row(self):
        did, lost = self.row("SIGINT to khepd")
        self.assertRegex(did, r"^exit 0 \d+ ms after SIGINT; wheels stopped \(STOP acknowledged\)")
        self.assertIn("shutdown: wheels stopped, confirmed", did)
        self.assertIn("summary, pipeline and map written", lost)

    def test_every_fault_has_a_row(self):
        if not ALL:
            self.assertEqual(len(self.rows), len(QUICK))
            return
        for _n, _k, t in self.listed:
            self.assertTrue(any(k.startswith(t) for k in self.rows), t)
        for did, _lost in self.rows.values():
            self.assertNotIn("could not make this fault", did)
        for t, (did, _lost) in self.rows.items():
            self.assertNotIn("not measured yet", did, t)

    def test_link_rows(self):
        if not ALL:
            return
        did, lost = self.row("link: bit flips")
        crc = int(re.search(r"khepd counted: crc_errors (\d+)", did).group(1))
        self.assertGreater(crc, 0, did)
        self.assertIn("%d rejected for their CRC (never acted on)" % crc, lost)
        did, _lost = self.row("link: the robot silent")
        self.assertRegex(did, r"silence_stops [1-9]")
        self.assertIn("wheels still", did)
        self.assertNotIn("never moved again", did)

    def test_disk_and_resume_rows(self):
        if not ALL:
            return
        did, lost = self.row("output disk fills: /dev/full")
        self.assertRegex(did, r"exit 1: .*trajectory_estimate\.tum")
        self.assertIn("wheels stopped (STOP acknowledged)", did)
        did, _lost = self.row("khepd killed with SIGKILL after its first drop-off")
        self.assertRegex(did, r"resume: exit 0: .*khepd: resuming")
        self.assertIn("replay of the joined klog identical", did)

    def test_unknown_fault_refused(self):
        r = subprocess.run([TOOL, "--only", "no_such_fault"], capture_output=True, text=True,
                           timeout=60)
        self.assertEqual(r.returncode, 2)
        self.assertIn("no fault no_such_fault", r.stderr)


if __name__ == "__main__":
    TOOL, OUT = sys.argv[1], sys.argv[2]
    ALL = "--all" in sys.argv[3:]
    unittest.main(argv=sys.argv[:1])
