"""Minimal .klog reader for the integration tests (format: host/log/include/khep/log/klog.hpp).

  klog_tool.py records LOG         one line per record:
                                   index offset size kind robot_t id host_us
  klog_tool.py cut LOG OUT N       write the first N bytes of LOG to OUT
  klog_tool.py flip LOG OUT N B    LOG with bit B of byte N inverted
  klog_tool.py setlen LOG OUT I L  LOG with record I's length field set to L
  klog_tool.py craft LOG OUT I     LOG with a record inserted before record I: whole (its
                                   CRC holds) but its frame garbage, as khepd never writes
  klog_tool.py cat OUT LOG...      the logs back to back, headers and all
"""
import struct
import sys
import zlib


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
    data = open(path, "rb").read() if cmd != "cat" else b""
    if cmd == "records":
        for r in records(data):
            print(*r)
    elif cmd == "cut":
        open(sys.argv[3], "wb").write(data[: int(sys.argv[4])])
    elif cmd == "flip":
        b = bytearray(data)
        b[int(sys.argv[4])] ^= 1 << int(sys.argv[5])
        open(sys.argv[3], "wb").write(b)
    elif cmd == "setlen":
        off = list(records(data))[int(sys.argv[4])][1]
        b = bytearray(data)
        struct.pack_into("<H", b, off, int(sys.argv[5]))
        open(sys.argv[3], "wb").write(b)
    elif cmd == "craft":
        off = list(records(data))[int(sys.argv[4])][1]
        body = struct.pack("<BBQI", 1, 0, 0, 0) + b"\xaa\x03\x00\xfe garbage"
        rec = struct.pack("<H", len(body)) + body
        rec += struct.pack("<I", zlib.crc32(rec))
        open(sys.argv[3], "wb").write(data[:off] + rec + data[off:])
    elif cmd == "cat":
        with open(path, "wb") as out:
            for p in sys.argv[3:]:
                out.write(open(p, "rb").read())


try:
    main()
except BrokenPipeError:  # the reader had what it wanted
    sys.stderr.close()
