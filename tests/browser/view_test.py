#!/usr/bin/env python3
"""The web view against real processes: khepd run --sim (and khepd view) with
--view on a free port, Debian's chromium headless driven over its DevTools
protocol (a websocket client written here on the standard library), and raw
sockets for what a browser would not do.

Usage: view_test.py KHEPD CASE   (CASE: page, replay, refuse, limits,
slow-reader). Prints PASS lines; exits 1 with FAIL: on the first failure.
Each case takes under ~15 s on an idle machine.
"""

import base64
import json
import os
import re
import shutil
import signal
import socket
import struct
import subprocess
import sys
import tempfile
import time
import urllib.error
import urllib.request

KHEPD = sys.argv[1] if len(sys.argv) > 1 else "khepd"
CASE = sys.argv[2] if len(sys.argv) > 2 else "page"
TMP = tempfile.mkdtemp(prefix="khep-view-")
CHILDREN = []


def fail(msg):
    print("FAIL: " + msg, file=sys.stderr)
    for p in CHILDREN:
        out = getattr(p, "out_path", None)
        if out and os.path.exists(out):
            print("--- " + out + " (last lines)", file=sys.stderr)
            print("".join(open(out, errors="replace").readlines()[-15:]), file=sys.stderr)
    sys.exit(1)


def passed(msg):
    print("PASS: " + msg, flush=True)


def wait_for(pred, limit_s, step_s=0.05):
    end = time.time() + limit_s
    while time.time() < end:
        v = pred()
        if v:
            return v
        time.sleep(step_s)
    return None


def start_khepd(args, name):
    out = os.path.join(TMP, name + ".out")
    f = open(out, "w")
    p = subprocess.Popen([KHEPD] + args, stdin=subprocess.DEVNULL, stdout=f,
                         stderr=subprocess.STDOUT, start_new_session=True)
    p.out_path = out
    CHILDREN.append(p)
    return p


def text_of(p):
    return open(p.out_path, errors="replace").read()


def view_url(p):
    m = wait_for(lambda: re.search(r"view at (http://127\.0\.0\.1:(\d+)/\?token=(\w+))",
                                   text_of(p)), 15)
    if not m:
        fail("khepd printed no view address")
    return m.group(1), int(m.group(2)), m.group(3)


def start_run(name, extra=()):
    out = os.path.join(TMP, name)
    # Lockstep runs 10 minutes of robot time in 15-20 s here: 60 minutes
    # outlast every case, which stops the run itself.
    p = start_khepd(["run", "--sim", "iar2016", "--fast", "--duration", "60m", "--out", out,
                     "--status", "off", "--view", "127.0.0.1:0", "--wall-limit", "60s"]
                    + list(extra), name)
    url, port, token = view_url(p)
    return p, out, url, port, token


def stop(p, limit_s=15):
    if p.poll() is None:
        os.kill(p.pid, signal.SIGINT)
    try:
        return p.wait(limit_s)
    except subprocess.TimeoutExpired:
        os.kill(p.pid, signal.SIGKILL)
        fail("khepd did not end within %d s of SIGINT" % limit_s)


def request(port, path, method="GET", headers=None, body=None, timeout=5):
    req = urllib.request.Request("http://127.0.0.1:%d%s" % (port, path), method=method,
                                 data=body, headers=headers or {})
    try:
        with urllib.request.urlopen(req, timeout=timeout) as r:
            return r.status, r.read()
    except urllib.error.HTTPError as e:
        return e.code, e.read()


def rss_kib(pid):
    for line in open("/proc/%d/status" % pid):
        if line.startswith("VmRSS:"):
            return int(line.split()[1])
    return 0


# --- a websocket client (RFC 6455), enough for the DevTools protocol --------

class WebSocket:
    def __init__(self, url):
        m = re.match(r"ws://([^:/]+):(\d+)(/.*)", url)
        self.sock = socket.create_connection((m.group(1), int(m.group(2))), timeout=10)
        key = base64.b64encode(os.urandom(16)).decode()
        self.sock.sendall(("GET %s HTTP/1.1\r\nHost: %s:%s\r\nUpgrade: websocket\r\n"
                           "Connection: Upgrade\r\nSec-WebSocket-Key: %s\r\n"
                           "Sec-WebSocket-Version: 13\r\n\r\n"
                           % (m.group(3), m.group(1), m.group(2), key)).encode())
        head = b""
        while b"\r\n\r\n" not in head:
            chunk = self.sock.recv(4096)
            if not chunk:
                raise OSError("websocket handshake: connection closed")
            head += chunk
        head, self.buf = head.split(b"\r\n\r\n", 1)
        if b" 101 " not in head.split(b"\r\n")[0]:
            raise OSError("websocket handshake refused: %r" % head[:200])

    def send(self, text):
        data = text.encode()
        mask = os.urandom(4)
        n = len(data)
        if n < 126:
            header = struct.pack("!BB", 0x81, 0x80 | n)
        elif n < 65536:
            header = struct.pack("!BBH", 0x81, 0x80 | 126, n)
        else:
            header = struct.pack("!BBQ", 0x81, 0x80 | 127, n)
        masked = bytes(b ^ mask[i % 4] for i, b in enumerate(data))
        self.sock.sendall(header + mask + masked)

    def _read(self, n):
        while len(self.buf) < n:
            chunk = self.sock.recv(65536)
            if not chunk:
                raise OSError("websocket closed")
            self.buf += chunk
        out, self.buf = self.buf[:n], self.buf[n:]
        return out

    def recv(self):
        message = b""
        while True:
            b0, b1 = self._read(2)
            n = b1 & 0x7F
            if n == 126:
                n = struct.unpack("!H", self._read(2))[0]
            elif n == 127:
                n = struct.unpack("!Q", self._read(8))[0]
            payload = self._read(n)
            opcode = b0 & 0x0F
            if opcode == 8:
                raise OSError("websocket closed by the browser")
            if opcode in (0, 1, 2):
                message += payload
                if b0 & 0x80:
                    return message.decode()


class Browser:
    """Headless chromium with one page, driven over DevTools."""

    def __init__(self):
        exe = shutil.which("chromium") or shutil.which("chromium-browser")
        if not exe:
            fail("chromium not found (tools/setup.sh installs Debian's chromium)")
        # A profile of its own: a stale DevToolsActivePort would name a dead port.
        self.profile = tempfile.mkdtemp(prefix="chromium-", dir=TMP)
        self.log_path = self.profile + ".log"
        self.proc = subprocess.Popen(
            [exe, "--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
             "--no-first-run", "--no-default-browser-check", "--disable-extensions",
             "--disable-background-networking", "--remote-debugging-port=0",
             "--user-data-dir=" + self.profile, "about:blank"],
            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
            stderr=open(self.log_path, "w"), start_new_session=True)
        CHILDREN.append(self.proc)
        port_file = os.path.join(self.profile, "DevToolsActivePort")
        if not wait_for(lambda: os.path.exists(port_file) and
                        len(open(port_file).read().split()) >= 2, 20):
            fail("chromium did not start its DevTools server (see %s)" % self.log_path)
        port = int(open(port_file).read().split()[0])
        targets = wait_for(lambda: [t for t in self._json(port, "/json/list")
                                    if t.get("type") == "page"], 10)
        if not targets:
            fail("chromium has no page target")
        self.ws = WebSocket(targets[0]["webSocketDebuggerUrl"])
        self.next_id = 0
        self.errors = []
        self.call("Runtime.enable")
        self.call("Log.enable")
        self.call("Page.enable")

    @staticmethod
    def _json(port, path):
        try:
            with urllib.request.urlopen("http://127.0.0.1:%d%s" % (port, path), timeout=5) as r:
                return json.loads(r.read())
        except OSError:
            return []

    def _event(self, m):
        method = m.get("method")
        p = m.get("params", {})
        if method == "Runtime.exceptionThrown":
            self.errors.append("exception: " + json.dumps(p.get("exceptionDetails", {}))[:400])
        elif method == "Runtime.consoleAPICalled" and p.get("type") in ("error", "assert"):
            self.errors.append("console.error: " + json.dumps(p.get("args", []))[:400])
        elif method == "Log.entryAdded" and p.get("entry", {}).get("level") == "error":
            self.errors.append("log: " + p["entry"].get("text", "")[:400])

    def call(self, method, params=None, timeout_s=10):
        self.next_id += 1
        my_id = self.next_id
        self.ws.send(json.dumps({"id": my_id, "method": method, "params": params or {}}))
        self.ws.sock.settimeout(timeout_s)
        while True:
            m = json.loads(self.ws.recv())
            if m.get("id") == my_id:
                if "error" in m:
                    fail("DevTools %s: %s" % (method, m["error"]))
                return m.get("result", {})
            self._event(m)

    def eval(self, expr):
        r = self.call("Runtime.evaluate", {"expression": expr, "returnByValue": True,
                                           "awaitPromise": True})
        if "exceptionDetails" in r:
            fail("page script %r threw: %s" % (expr, r["exceptionDetails"]))
        return r.get("result", {}).get("value")

    def drain(self, seconds):
        """Reads events for a while (console errors arrive as events)."""
        end = time.time() + seconds
        while time.time() < end:
            self.ws.sock.settimeout(max(0.01, end - time.time()))
            try:
                self._event(json.loads(self.ws.recv()))
            except (socket.timeout, TimeoutError):
                break

    def close(self):
        try:
            self.call("Browser.close", timeout_s=3)
        except Exception:  # the browser is going anyway
            pass
        try:
            self.proc.wait(5)
        except subprocess.TimeoutExpired:
            os.killpg(self.proc.pid, signal.SIGKILL)


def frames(b):
    return int(b.eval("Number((document.body && document.body.dataset.frames) || 0)"))


def pose(b):
    return b.eval("[Number(document.getElementById('pose').dataset.x),"
                  " Number(document.getElementById('pose').dataset.y),"
                  " Number(document.getElementById('t').textContent)]")


def open_page(b, url):
    b.call("Page.navigate", {"url": url})
    if not wait_for(lambda: frames(b) >= 3, 10):
        fail("the page drew fewer than 3 frames in 10 s (%s)" % b.eval("document.body.innerText"))


# --- the cases ---------------------------------------------------------------

def case_page():
    p, out, url, port, token = start_run("page")
    b = Browser()
    open_page(b, url)
    x0, y0, t0 = pose(b)
    time.sleep(1.5)
    x1, y1, t1 = pose(b)
    moved_mm = ((x1 - x0) ** 2 + (y1 - y0) ** 2) ** 0.5 * 1000
    if not (t1 > t0 and moved_mm > 5):
        fail("the pose did not move: t %.2f -> %.2f s, %.1f mm" % (t0, t1, moved_mm))
    passed("the pose moves: t %.2f -> %.2f s, %.0f mm" % (t0, t1, moved_mm))
    if b.eval("document.getElementById('conn').textContent") != "live":
        fail("the page does not say it is live")
    b.eval("document.getElementById('btn-food').click()")
    if not wait_for(lambda: "khepd: food key (view)" in text_of(p), 5):
        fail("khepd did not take the food key from the page")
    if not wait_for(lambda: b.eval("document.getElementById('control-msg').textContent")
                    == "food: sent", 3):
        fail("the page did not confirm the food key")
    passed("the food button reached khepd")
    b.eval("document.getElementById('btn-pause').click()")
    if not wait_for(lambda: b.eval("document.getElementById('state').textContent")
                    .startswith("PAUSED"), 5):
        fail("the page does not show the pause")
    paused_x, paused_y, _ = pose(b)
    time.sleep(1.0)
    px, py, _ = pose(b)
    if ((px - paused_x) ** 2 + (py - paused_y) ** 2) ** 0.5 > 0.005:
        fail("the robot moved while paused")
    b.eval("document.getElementById('btn-resume').click()")
    if not wait_for(lambda: "khepd: resumed (view)" in text_of(p), 5):
        fail("khepd did not take the resume")
    passed("pause holds the robot, resume goes on")
    b.drain(0.5)
    b.eval("document.getElementById('btn-stop').click()")
    try:
        rc = p.wait(15)
    except subprocess.TimeoutExpired:
        fail("the Stop wheels button did not end the run")
    if rc != 0 or "stop requested from the view" not in text_of(p) or \
            "wheels stopped (STOP acknowledged)" not in text_of(p):
        fail("Stop wheels: exit %d, output without the stop and the acknowledged wheel stop" % rc)
    passed("Stop wheels ended the run with the wheels stopped (exit 0)")
    b.drain(0.3)
    if b.errors:
        fail("the page logged errors: " + "; ".join(b.errors))
    passed("no console error or exception on the page")
    b.close()
    pipeline = open(os.path.join(out, "pipeline.txt")).read()
    if "mission_key_presses: 1" not in pipeline or "operator_pauses: 1" not in pipeline:
        fail("pipeline.txt does not show the food key and the pause:\n" + pipeline)
    passed("pipeline.txt: mission_key_presses 1, operator_pauses 1")
    rep = subprocess.run([KHEPD, "replay", os.path.join(out, "khepd.klog")],
                         capture_output=True, text=True, timeout=60)
    if rep.stdout != pipeline:
        fail("the replay of the run's log differs from its pipeline.txt")
    passed("the replay reproduces pipeline.txt (food key and pause at their places)")


def case_replay():
    # A short run to replay (lockstep: about a second).
    out = os.path.join(TMP, "run")
    r = subprocess.run([KHEPD, "run", "--sim", "iar2016", "--fast", "--duration", "40s",
                        "--out", out, "--status", "off"], capture_output=True, text=True,
                       timeout=60)
    if r.returncode != 0:
        fail("the run to replay failed: " + r.stderr)
    p = start_khepd(["view", os.path.join(out, "khepd.klog"), "--view", "0", "--speed", "2"],
                    "view")
    url, port, token = view_url(p)
    b = Browser()
    open_page(b, url)
    if b.eval("document.getElementById('replay').hidden"):
        fail("the replay page shows no slider")
    end_s = float(b.eval("document.getElementById('slider').max"))
    if not 39 <= end_s <= 41:
        fail("the slider ends at %.1f s, the log at 40 s" % end_s)
    t0 = pose(b)[2]
    time.sleep(1.0)
    t1 = pose(b)[2]
    if not 1.0 <= t1 - t0 <= 4.0:
        fail("at 2x the mission time went %.2f s in 1 s" % (t1 - t0))
    passed("the replay plays at its speed (%.2f s of robot time in 1 s at 2x)" % (t1 - t0))
    b.eval("var s = document.getElementById('slider'); s.value = 30;"
           " s.dispatchEvent(new Event('change'))")
    if not wait_for(lambda: 30 <= pose(b)[2] <= 33, 5):
        fail("seek to 30 s: the page shows %.2f s" % pose(b)[2])
    b.eval("var s = document.getElementById('slider'); s.value = 5;"
           " s.dispatchEvent(new Event('change'))")
    if not wait_for(lambda: 5 <= pose(b)[2] <= 8, 5):
        fail("seek back to 5 s: the page shows %.2f s" % pose(b)[2])
    passed("the slider seeks forward and back")
    b.eval("document.getElementById('play').click()")
    time.sleep(0.5)
    ta = pose(b)[2]
    time.sleep(0.8)
    if pose(b)[2] != ta:
        fail("paused, the replay still moves")
    passed("pause holds the replay")
    b.drain(0.3)
    if b.errors:
        fail("the page logged errors: " + "; ".join(b.errors))
    passed("no console error or exception on the replay page")
    b.close()
    if stop(p) != 0:
        fail("khepd view did not exit 0 on SIGINT")


def case_refuse():
    for args, want in (
            (["--view", "0.0.0.0:0"], "is not a loopback address"),
            (["--view", "192.0.2.1:8080"], "give --view-token"),
            (["--view", "0.0.0.0:0", "--view-token", "short"], "at least 8"),
            (["--view", "0.0.0.0:0", "--view-token", "bad token!"], "only A-Z"),
            (["--view", "127.0.0.1:99999"], "not a number 0..65535"),
            (["--view", "nohost:80"], "not an IPv4 address")):
        out = os.path.join(TMP, "refused-%d" % len(os.listdir(TMP)))
        r = subprocess.run([KHEPD, "run", "--sim", "iar2016", "--fast", "--duration", "5s",
                            "--out", out, "--status", "off"] + args,
                           capture_output=True, text=True, timeout=30)
        if r.returncode != 2 or want not in r.stderr or "--view" not in r.stderr:
            fail("%s: exit %d, stderr %r (want exit 2 and %r)" % (args, r.returncode, r.stderr,
                                                                  want))
        if os.path.exists(os.path.join(out, "khepd.klog")):
            fail("%s: refused, but a run started" % args)
    passed("a non-loopback --view without a token, a bad token, port or address: exit 2, "
           "named, nothing started")
    r = subprocess.run([KHEPD, "view", "/nonexistent.klog", "--view", "0.0.0.0:0"],
                       capture_output=True, text=True, timeout=30)
    if r.returncode != 2:
        fail("khepd view with a missing log: exit %d" % r.returncode)
    # A token given: a non-loopback bind serves, and wants the token for the stream.
    p = start_khepd(["run", "--sim", "iar2016", "--fast", "--duration", "10m", "--out",
                     os.path.join(TMP, "token"), "--status", "off", "--view", "0.0.0.0:0",
                     "--view-token", "s3cret-token", "--wall-limit", "60s"], "token")
    m = wait_for(lambda: re.search(r"view at http://[\d.]+:(\d+)/\?token=s3cret-token",
                                   text_of(p)), 15)
    if not m:
        fail("--view 0.0.0.0:0 --view-token: no view address printed")
    port = int(m.group(1))
    code, _ = request(port, "/events")
    if code != 403:
        fail("non-loopback, events without the token: %d, want 403" % code)
    code, _ = request(port, "/")
    if code != 200:
        fail("non-loopback, the page: %d" % code)
    passed("0.0.0.0 with --view-token: the page 200, the stream without the token 403")
    stop(p)


def case_limits():
    p, out, url, port, token = start_run("limits")
    tok = {"X-View-Token": token}
    checks = [
        ("POST /control without the token", request(port, "/control?action=food", "POST",
                                                    body=b""), 403),
        ("POST /control with a wrong token", request(port, "/control?action=food", "POST",
                                                     {"X-View-Token": "x" * len(token)},
                                                     b""), 403),
        ("POST /control, the token only in the query",
         request(port, "/control?action=food&token=" + token, "POST", body=b""), 403),
        ("an unknown action", request(port, "/control?action=rm", "POST", tok, b""), 400),
        ("a value that is no number", request(port, "/control?action=food&value=1e999", "POST",
                                              tok, b""), 400),
        ("a 1 MiB body", request(port, "/control?action=food", "POST", tok,
                                 b"x" * (1 << 20)), 413),
        ("a path outside the routes", request(port, "/../../etc/passwd"), 404),
        ("a file name", request(port, "/index.html"), 404),
        ("a foreign Host", request(port, "/", headers={"Host": "evil.example:80"}), 403),
        ("the page", request(port, "/"), 200),
    ]
    for what, (code, body), want in checks:
        if code != want:
            fail("%s: HTTP %d (want %d): %r" % (what, code, want, body[:200]))
    passed("403 without the token, 400 for a bad action or value, 413 for 1 MiB, 404 for "
           "any other path, 403 for a foreign Host")
    # The headers a raw socket sends past httplib's limit: the connection is refused
    # (an error status or closed), and khepd goes on.
    s = socket.create_connection(("127.0.0.1", port), timeout=5)
    s.sendall(b"GET / HTTP/1.1\r\nHost: 127.0.0.1\r\nX-Big: " + b"a" * 200000 + b"\r\n\r\n")
    try:
        reply = s.recv(100)
    except OSError:
        reply = b""
    s.close()
    if reply.startswith(b"HTTP/1.1 200"):
        fail("200 KB of headers were served")
    # A flood: the rate limit answers 429, then serves again.
    codes = [request(port, "/favicon.ico")[0] for _ in range(120)]
    if 429 not in codes:
        fail("120 requests at once: no 429 (%s)" % sorted(set(codes)))
    time.sleep(1.5)
    if request(port, "/favicon.ico")[0] != 204:
        fail("after the flood the view does not answer")
    passed("oversized headers refused; a flood of 120 requests gets 429 (%d of them), then "
           "the view answers again" % codes.count(429))
    time.sleep(3.2)  # the burst refills
    code, _ = request(port, "/control?action=food", "POST", tok, b"")
    if code != 204 or not wait_for(lambda: "food key (view)" in text_of(p), 5):
        fail("after the bad requests a good control is not taken (HTTP %d)" % code)
    if p.poll() is not None:
        fail("khepd ended during the bad requests")
    passed("khepd runs on and takes a good control after them")
    if stop(p) != 0:
        fail("khepd did not exit 0")
    if "mission_key_presses: 1" not in open(os.path.join(out, "pipeline.txt")).read():
        fail("pipeline.txt: the one good food key did not reach the mission")
    passed("only the one good control reached the mission")


def case_slow_reader():
    p, out, url, port, token = start_run("slow")
    time.sleep(1.0)  # the run's own start-up allocations
    before = rss_kib(p.pid)
    readers = []
    for _ in range(12):
        s = socket.socket()
        s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
        s.connect(("127.0.0.1", port))
        s.sendall(b"GET /events HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n")
        readers.append(s)  # never read
    peak = before
    for _ in range(10):
        time.sleep(0.5)
        peak = max(peak, rss_kib(p.pid))
        if p.poll() is not None:
            fail("khepd ended while slow readers were connected")
    # The page still gets frames beside them (streams free up as slow ones are dropped).
    t_browser = time.time()
    b = Browser()
    b.call("Page.navigate", {"url": url})
    ok = wait_for(lambda: frames(b) >= 3, 12)
    print("the page drew 3 frames %.1f s after its browser started" % (time.time() - t_browser))
    conn = b.eval("location.href + ' ' + document.readyState + ' ' + ((document.getElementById('conn') || {}).textContent)")
    b.close()
    for s in readers:
        s.close()
    growth = peak - before
    print("khepd RSS %d KiB before, peak %d KiB with 12 sockets that never read (+%d KiB)"
          % (before, peak, growth))
    if os.environ.get("KHEP_SANITIZED") != "1" and growth > 6 * 1024:
        fail("khepd's RSS grew by %d KiB with slow readers" % growth)
    if not ok:
        fail("a page beside the slow readers got no frames (it says: %s)" % conn)
    passed("12 slow readers: RSS +%d KiB, a page beside them still drawn" % growth)
    if stop(p) != 0:
        fail("khepd did not exit 0")


def main():
    cases = {"page": case_page, "replay": case_replay, "refuse": case_refuse,
             "limits": case_limits, "slow-reader": case_slow_reader}
    if CASE not in cases:
        fail("unknown case %s (one of %s)" % (CASE, ", ".join(cases)))
    try:
        cases[CASE]()
    finally:
        for c in CHILDREN:
            if c.poll() is None:
                try:
                    os.killpg(c.pid, signal.SIGKILL)
                except OSError:
                    pass
                c.wait()
        if os.environ.get("KEEP") == "1":
            print("kept " + TMP)
        else:
            shutil.rmtree(TMP, ignore_errors=True)


if __name__ == "__main__":
    main()
