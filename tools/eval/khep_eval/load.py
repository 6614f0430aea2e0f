"""A CPU load for khep-eval --busy: one spinning process per worker, the
machine kept busy the way `stress --cpu N` would (Debian's stress is not
among khep's packages). Each worker mixes integer and floating-point work
over a 1 MB buffer, so the caches are shared as well as the cores."""

import os
import signal
import subprocess
import sys

# The worker's program: runs until killed, or until khep-eval is gone (a
# khep-eval killed with SIGKILL leaves no load behind).
_WORKER = """
import array, math, os, sys
parent = int(sys.argv[1])
buf = array.array('d', range(131072))
i = 0
while i % 200000 or os.getppid() == parent:
    j = (i * 7919) % 131072
    buf[j] = math.sqrt(buf[j] + i) * 1.0001
    i += 1
"""


class Load:
    """Starts `workers` spinning processes; stop() ends them (also on
    interpreter exit through the context manager)."""

    def __init__(self, workers):
        self.workers = workers
        self.procs = []

    def start(self):
        for _ in range(self.workers):
            self.procs.append(subprocess.Popen(
                [sys.executable, "-c", _WORKER, str(os.getpid())], stdin=subprocess.DEVNULL,
                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True))
        return self

    def running(self):
        return sum(1 for p in self.procs if p.poll() is None)

    def stop(self):
        for p in self.procs:
            if p.poll() is None:
                os.kill(p.pid, signal.SIGKILL)
        for p in self.procs:
            p.wait()
        self.procs = []

    def __enter__(self):
        return self.start()

    def __exit__(self, *_exc):
        self.stop()
