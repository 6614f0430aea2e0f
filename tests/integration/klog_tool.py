"""Minimal .klog reader for the integration tests (format: host/log/include/khep/log/klog.hpp).

  klog_tool.py records LOG         one line per record:
                                   index offset size kind robot_t id host_us
  klog_tool.py cut LOG OUT N       write the first N bytes of LOG to OUT
"""
import struct
import sys


def records(data):
    off = 32
    i = 0
    while off + 20 <= len(data):
        (length,) = struct.unpack_from("<H", data, off)
        size = 2 + length + 4
        if off + size > len(data):
            break
        kind, flags, host_us, robot_t = struct.unpack_from("<BBQI", data, off + 2)
        payload = data[off + 16:off + 2 + length]
        msg_id = payload[3] if kind in (1, 2) and len(payload) > 3 else -1
        yield i, off, size, kind, robot_t if flags & 1 else -1, msg_id, host_us
        off += size
        i += 1


def main():
    cmd, path = sys.argv[1], sys.argv[2]
    data = open(path, "rb").read()
    if cmd == "records":
        for r in records(data):
            print(*r)
    elif cmd == "cut":
        open(sys.argv[3], "wb").write(data[: int(sys.argv[4])])


try:
    main()
except BrokenPipeError:  # the reader had what it wanted
    sys.stderr.close()
