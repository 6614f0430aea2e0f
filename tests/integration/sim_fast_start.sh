# khep-sim --fast starts sim time at the client's first byte: a client that
# opens the line and waits sees no robot output (the boot frames would
# otherwise race the opening), and sees it as soon as it sends a byte.
. "$(dirname "$0")/lib.sh" "$@"
# The wait for the client's first byte is long here (2 s by default): a
# loaded machine can take longer than 2 s to start the client below.
start_sim "$TMP/l.tty" "$TMP/sim" --fast --fast-start-wait-ms 60000 --seed 1 --duration 5
python3 - "$TMP/l.tty" <<'PY' || fail "fast start"
import os, select, sys, termios, time, tty
fd = os.open(sys.argv[1], os.O_RDWR | os.O_NOCTTY | os.O_NONBLOCK)
tty.setraw(fd)
time.sleep(0.5)  # well inside the wait a read-only client is granted
r, _, _ = select.select([fd], [], [], 0)
if r:
    print("FAIL: %d bytes before the client's first byte" % len(os.read(fd, 4096)))
    sys.exit(1)
os.write(fd, b"\x00")  # not a frame start: the firmware skips it
got = b""
end = time.time() + 2
while time.time() < end and len(got) < 64:
    if select.select([fd], [], [], 0.1)[0]:
        got += os.read(fd, 4096)
print("after the first byte: %d bytes, first 0x%02x" % (len(got), got[0] if got else 0))
sys.exit(0 if len(got) >= 64 and got[0] == 0xAA else 1)
PY
pass "no output before the client's first byte, frames after it"
