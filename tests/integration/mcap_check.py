#!/usr/bin/env python3
"""An MCAP checker written from the published specification (mcap.dev/spec,
format version 0), independently of khepd's writer: python3 and its standard
library only (struct, zlib.crc32, json, base64).

    mcap_check.py FILE [--topic T ...] [--require-truth]   check one file
    mcap_check.py --corrupt FILE                           check that damage is caught
    mcap_check.py --poses TOPIC FILE                       print "t_s x y yaw" lines

It checks: the magic at both ends; every record's opcode and that its
length fits the file; Header first and Footer last; the Data End record and
its CRC (of every byte before it, leading magic included); the summary
grouped by opcode, its CRC in the Footer, summary_start and
summary_offset_start pointing at the right records, and each Summary Offset
covering exactly its group; schema and channel ids (non-zero, unique, copies
identical, defined before use); the Statistics record's counts and times
against the messages; every message's JSON and the fields of its Foxglove
schema, and its timestamp against its log time. Prints one line a topic, or
the problems found (exit 1).
"""
import base64
import json
import struct
import sys
import zlib

MAGIC = b"\x89MCAP0\r\n"
OP_NAMES = {
    0x01: "Header", 0x02: "Footer", 0x03: "Schema", 0x04: "Channel", 0x05: "Message",
    0x06: "Chunk", 0x07: "MessageIndex", 0x08: "ChunkIndex", 0x09: "Attachment",
    0x0A: "AttachmentIndex", 0x0B: "Statistics", 0x0C: "Metadata", 0x0D: "MetadataIndex",
    0x0E: "SummaryOffset", 0x0F: "DataEnd",
}
DATA_OPS = {0x03, 0x04, 0x05, 0x06, 0x07, 0x09, 0x0C}
SUMMARY_OPS = {0x03, 0x04, 0x08, 0x0A, 0x0B, 0x0D}

# Required members of the Foxglove types (from their published JSON schemas).
TIME = ["sec", "nsec"]
VEC3 = ["x", "y", "z"]
QUAT = ["x", "y", "z", "w"]
COLOR = ["r", "g", "b", "a"]
ENTITY = ["timestamp", "frame_id", "id", "lifetime", "frame_locked", "metadata", "arrows",
          "cubes", "spheres", "cylinders", "lines", "triangles", "texts", "models"]
PRIMITIVES = {
    "arrows": ["pose", "shaft_length", "shaft_diameter", "head_length", "head_diameter", "color"],
    "cubes": ["pose", "size", "color"],
    "spheres": ["pose", "size", "color"],
    "cylinders": ["pose", "size", "bottom_scale", "top_scale", "color"],
    "lines": ["type", "pose", "thickness", "scale_invariant", "points", "color", "colors",
              "indices"],
    "triangles": ["pose", "points", "color", "colors", "indices"],
    "texts": ["pose", "billboard", "font_size", "scale_invariant", "color", "text"],
    "models": ["pose", "scale", "color", "override_color", "url", "media_type", "data"],
}


class Problems(Exception):
    pass


class Reader:
    """Byte-level cursor over one record body."""

    def __init__(self, data, what):
        self.d, self.p, self.what = data, 0, what

    def take(self, n):
        if self.p + n > len(self.d):
            raise Problems(f"{self.what}: field runs past the record's end")
        b = self.d[self.p:self.p + n]
        self.p += n
        return b

    def u8(self):
        return self.take(1)[0]

    def u16(self):
        return struct.unpack("<H", self.take(2))[0]

    def u32(self):
        return struct.unpack("<I", self.take(4))[0]

    def u64(self):
        return struct.unpack("<Q", self.take(8))[0]

    def string(self):
        return self.take(self.u32()).decode("utf-8")

    def prefixed(self):
        return self.take(self.u32())

    def map_ss(self):
        r = Reader(self.prefixed(), self.what + " map")
        out = {}
        while r.p < len(r.d):
            k = r.string()
            out[k] = r.string()
        return out

    def map_u16_u64(self):
        r = Reader(self.prefixed(), self.what + " map")
        out = {}
        while r.p < len(r.d):
            k = r.u16()
            out[k] = r.u64()
        return out


def records(d, start, end):
    """(offset, opcode, body) of each record in d[start:end]."""
    pos = start
    while pos < end:
        if pos + 9 > end:
            raise Problems(f"byte {pos}: a record header cut short")
        op = d[pos]
        (length,) = struct.unpack_from("<Q", d, pos + 1)
        if op not in OP_NAMES:
            raise Problems(f"byte {pos}: unknown opcode 0x{op:02x}")
        if pos + 9 + length > end:
            raise Problems(f"byte {pos}: {OP_NAMES[op]} of {length} bytes runs past the end")
        yield pos, op, d[pos + 9:pos + 9 + length]
        pos += 9 + length


def need(obj, keys, where, errors):
    if not isinstance(obj, dict):
        errors.append(f"{where}: not an object")
        return False
    missing = [k for k in keys if k not in obj]
    if missing:
        errors.append(f"{where}: missing {', '.join(missing)}")
        return False
    return True


def check_pose(p, where, errors):
    if need(p, ["position", "orientation"], where, errors):
        need(p["position"], VEC3, where + ".position", errors)
        if need(p["orientation"], QUAT, where + ".orientation", errors):
            q = p["orientation"]
            norm = sum(q[k] ** 2 for k in QUAT)
            if abs(norm - 1) > 1e-3:
                errors.append(f"{where}.orientation: not a unit quaternion ({norm:.6f})")


def check_time(t, log_time, where, errors):
    if need(t, TIME, where, errors):
        if not 0 <= t["nsec"] <= 999999999:
            errors.append(f"{where}: nsec {t['nsec']} out of range")
        elif log_time is not None and t["sec"] * 1000000000 + t["nsec"] != log_time:
            errors.append(f"{where}: {t} is not the log time {log_time} ns")


def check_message(schema, m, log_time, where, errors):
    if schema == "foxglove.PoseInFrame":
        if need(m, ["timestamp", "frame_id", "pose"], where, errors):
            check_time(m["timestamp"], log_time, where + ".timestamp", errors)
            check_pose(m["pose"], where + ".pose", errors)
    elif schema == "foxglove.FrameTransform":
        if need(m, ["timestamp", "parent_frame_id", "child_frame_id", "translation", "rotation"],
                where, errors):
            check_time(m["timestamp"], log_time, where + ".timestamp", errors)
            need(m["translation"], VEC3, where + ".translation", errors)
            need(m["rotation"], QUAT, where + ".rotation", errors)
    elif schema == "foxglove.Grid":
        keys = ["timestamp", "frame_id", "pose", "column_count", "cell_size", "row_stride",
                "cell_stride", "fields", "data"]
        if need(m, keys, where, errors):
            check_time(m["timestamp"], log_time, where + ".timestamp", errors)
            check_pose(m["pose"], where + ".pose", errors)
            need(m["cell_size"], ["x", "y"], where + ".cell_size", errors)
            for i, f in enumerate(m["fields"]):
                need(f, ["name", "offset", "type"], f"{where}.fields[{i}]", errors)
            try:
                data = base64.b64decode(m["data"], validate=True)
            except ValueError as e:
                errors.append(f"{where}.data: not base64 ({e})")
                return
            stride = m["row_stride"]
            if stride != m["column_count"] * m["cell_stride"] or stride <= 0:
                errors.append(f"{where}: row_stride {stride} is not column_count x cell_stride")
            elif len(data) % stride != 0 or not data:
                errors.append(f"{where}: {len(data)} bytes of data is not whole rows of {stride}")
    elif schema == "foxglove.SceneUpdate":
        if need(m, ["deletions", "entities"], where, errors):
            for i, e in enumerate(m["entities"]):
                ew = f"{where}.entities[{i}]"
                if not need(e, ENTITY, ew, errors):
                    continue
                check_time(e["timestamp"], log_time, ew + ".timestamp", errors)
                for kind, keys in PRIMITIVES.items():
                    for j, prim in enumerate(e[kind]):
                        pw = f"{ew}({e['id']}).{kind}[{j}]"
                        if need(prim, keys, pw, errors):
                            check_pose(prim["pose"], pw + ".pose", errors)
                            need(prim["color"], COLOR, pw + ".color", errors)
                            if kind == "lines":
                                for k, pt in enumerate(prim["points"]):
                                    if not need(pt, VEC3, f"{pw}.points[{k}]", errors):
                                        break
                                if prim["colors"] and len(prim["colors"]) != len(prim["points"]):
                                    errors.append(f"{pw}: colors and points differ in length")
    elif schema == "foxglove.Log":
        if need(m, ["timestamp", "level", "message", "name", "file", "line"], where, errors):
            check_time(m["timestamp"], log_time, where + ".timestamp", errors)
            if m["level"] not in range(6):
                errors.append(f"{where}: level {m['level']} is not 0..5")
    else:
        errors.append(f"{where}: schema {schema} is not one this checker knows")


def check(d, errors):
    """Checks a whole file; returns {topic: message count}. Problems go to errors."""
    if len(d) < 8 + 9 + 8 + 9 + 20 + 8:
        raise Problems(f"{len(d)} bytes: too short for an MCAP file")
    if d[:8] != MAGIC:
        raise Problems("no MCAP magic at the start")
    if d[-8:] != MAGIC:
        raise Problems("no MCAP magic at the end")
    end = len(d) - 8
    recs = list(records(d, 8, end))
    if not recs or recs[0][1] != 0x01:
        raise Problems("the first record is not a Header")
    foot_off, foot_op, foot = recs[-1]
    if foot_op != 0x02 or len(foot) != 20:
        raise Problems("the last record is not a 20-byte Footer")
    summary_start, summary_offset_start, summary_crc = struct.unpack("<QQI", foot)
    h = Reader(recs[0][2], "Header")
    h.string()  # profile
    h.string()  # library

    ends = [i for i, r in enumerate(recs) if r[1] == 0x0F]
    if len(ends) != 1:
        raise Problems(f"{len(ends)} Data End records (expected 1)")
    de = ends[0]
    de_off = recs[de][0]
    (data_crc,) = struct.unpack_from("<I", recs[de][2], 0)
    if data_crc == 0:
        errors.append("Data End: no data section CRC (0)")
    elif data_crc != zlib.crc32(d[:de_off]):
        errors.append(f"Data End: data section CRC 0x{data_crc:08x}, the bytes give "
                      f"0x{zlib.crc32(d[:de_off]):08x}")

    schemas, channels = {}, {}
    counts, times = {}, []
    for off, op, body in recs[1:de]:
        if op not in DATA_OPS:
            errors.append(f"byte {off}: {OP_NAMES[op]} is not allowed in the data section")
        if op == 0x03:
            r = Reader(body, "Schema")
            sid = r.u16()
            s = (r.string(), r.string(), r.prefixed())
            if sid == 0:
                errors.append(f"byte {off}: Schema id 0")
            elif sid in schemas and schemas[sid] != s:
                errors.append(f"byte {off}: Schema {sid} redefined differently")
            schemas[sid] = s
        elif op == 0x04:
            r = Reader(body, "Channel")
            cid, sid = r.u16(), r.u16()
            c = (sid, r.string(), r.string(), r.map_ss())
            if sid != 0 and sid not in schemas:
                errors.append(f"byte {off}: Channel {cid} names Schema {sid} before it is defined")
            if cid in channels and channels[cid] != c:
                errors.append(f"byte {off}: Channel {cid} redefined differently")
            channels[cid] = c
        elif op == 0x05:
            r = Reader(body, "Message")
            cid, _seq, log_time, publish_time = r.u16(), r.u32(), r.u64(), r.u64()
            payload = body[r.p:]
            if cid not in channels:
                errors.append(f"byte {off}: Message on channel {cid}, not defined before it")
                continue
            sid, topic, encoding, _meta = channels[cid]
            counts[cid] = counts.get(cid, 0) + 1
            times.append(log_time)
            if publish_time != log_time:
                errors.append(f"byte {off}: publish_time {publish_time} != log_time {log_time}")
            if encoding != "json":
                errors.append(f"byte {off}: {topic}: message encoding {encoding!r}, not json")
                continue
            try:
                m = json.loads(payload.decode("utf-8"))
            except ValueError as e:
                errors.append(f"byte {off}: {topic}: message is not JSON ({e})")
                continue
            check_message(schemas[sid][0] if sid else "", m, log_time,
                          f"byte {off} {topic}", errors)
        if len(errors) > 20:
            raise Problems("too many problems")

    for sid, (name, enc, data) in schemas.items():
        if enc != "jsonschema":
            errors.append(f"Schema {sid} ({name}): encoding {enc!r}, not jsonschema")
            continue
        try:
            js = json.loads(data.decode("utf-8"))
        except ValueError as e:
            errors.append(f"Schema {sid} ({name}): not JSON ({e})")
            continue
        if js.get("title") != name or js.get("type") != "object":
            errors.append(f"Schema {sid} ({name}): title {js.get('title')!r} / type "
                          f"{js.get('type')!r}")

    # The summary section.
    summary = recs[de + 1:-1]
    if not summary:
        if summary_start or summary_offset_start:
            errors.append("Footer points at a summary the file does not have")
        return {channels[c][1]: n for c, n in counts.items()}
    if summary_start != summary[0][0]:
        errors.append(f"Footer summary_start {summary_start}, the summary starts at "
                      f"{summary[0][0]}")
    offsets = [r for r in summary if r[1] == 0x0E]
    groups = [r for r in summary if r[1] != 0x0E]
    if offsets and summary_offset_start != offsets[0][0]:
        errors.append(f"Footer summary_offset_start {summary_offset_start}, the first Summary "
                      f"Offset is at {offsets[0][0]}")
    if offsets and any(r[1] != 0x0E for r in summary[summary.index(offsets[0]):]):
        errors.append("a summary record after the Summary Offset section")
    crc_end = foot_off + 9 + 16
    if summary_crc == 0:
        errors.append("Footer: no summary CRC (0)")
    elif summary_crc != zlib.crc32(d[summary_start:crc_end]):
        errors.append(f"Footer: summary CRC 0x{summary_crc:08x}, the bytes give "
                      f"0x{zlib.crc32(d[summary_start:crc_end]):08x}")
    seen_ops, last_op = set(), None
    for off, op, _ in groups:
        if op not in SUMMARY_OPS:
            errors.append(f"byte {off}: {OP_NAMES[op]} is not allowed in the summary")
        if op != last_op and op in seen_ops:
            errors.append(f"byte {off}: summary not grouped by opcode ({OP_NAMES[op]} again)")
        seen_ops.add(op)
        last_op = op
    starts = {off: (op, 9 + len(body)) for off, op, body in groups}
    covered = set()
    for off, _, body in offsets:
        r = Reader(body, "SummaryOffset")
        gop, gstart, glen = r.u8(), r.u64(), r.u64()
        members = [o for o, op, b in groups if gstart <= o < gstart + glen]
        if gstart not in starts or starts[gstart][0] != gop:
            errors.append(f"byte {off}: Summary Offset for {OP_NAMES.get(gop, gop)} points at "
                          f"byte {gstart}, not such a record")
            continue
        total = sum(starts[o][1] for o in members)
        if total != glen or any(starts[o][0] != gop for o in members):
            errors.append(f"byte {off}: Summary Offset for {OP_NAMES[gop]} covers {glen} bytes, "
                          f"not exactly its group")
        if len(members) != sum(1 for g in groups if g[1] == gop):
            errors.append(f"byte {off}: Summary Offset for {OP_NAMES[gop]} misses records")
        covered.add(gop)
    if covered != seen_ops:
        errors.append(f"summary groups without a Summary Offset: "
                      f"{sorted(OP_NAMES[o] for o in seen_ops - covered)}")

    stats = [b for _, op, b in groups if op == 0x0B]
    for off, op, body in groups:
        if op == 0x03:
            r = Reader(body, "Schema")
            sid = r.u16()
            if schemas.get(sid) != (r.string(), r.string(), r.prefixed()):
                errors.append(f"byte {off}: summary Schema {sid} differs from the data section's")
        elif op == 0x04:
            r = Reader(body, "Channel")
            cid, sid = r.u16(), r.u16()
            if channels.get(cid) != (sid, r.string(), r.string(), r.map_ss()):
                errors.append(f"byte {off}: summary Channel {cid} differs from the data section's")
    if len(stats) != 1:
        errors.append(f"{len(stats)} Statistics records (expected 1)")
    else:
        r = Reader(stats[0], "Statistics")
        n, ns, nc = r.u64(), r.u16(), r.u32()
        na, nm, nch = r.u32(), r.u32(), r.u32()
        t0, t1 = r.u64(), r.u64()
        per = r.map_u16_u64()
        if n != sum(counts.values()):
            errors.append(f"Statistics: message_count {n}, the file holds {sum(counts.values())}")
        if ns != len(schemas) or nc != len(channels):
            errors.append(f"Statistics: {ns} schemas / {nc} channels, the file holds "
                          f"{len(schemas)} / {len(channels)}")
        if na or nm or nch:
            errors.append("Statistics: attachments, metadata or chunks the file does not hold")
        if times and (t0 != min(times) or t1 != max(times)):
            errors.append(f"Statistics: times {t0}..{t1}, the messages {min(times)}..{max(times)}")
        for cid in channels:
            if per.get(cid, 0) != counts.get(cid, 0):
                errors.append(f"Statistics: channel {cid} ({channels[cid][1]}) "
                              f"{per.get(cid, 0)} messages, the file holds {counts.get(cid, 0)}")
    return {channels[c][1]: n for c, n in counts.items()}


def check_file(path, topics, quiet=False):
    d = open(path, "rb").read()
    errors = []
    try:
        found = check(d, errors)
    except Problems as e:
        errors.append(str(e))
        found = {}
    for t in topics:
        if not found.get(t):
            errors.append(f"no message on {t}")
    if errors:
        if not quiet:
            for e in errors:
                print(f"{path}: {e}", file=sys.stderr)
        return False
    if not quiet:
        print(f"{path}: {len(d)} bytes, MCAP whole: " +
              ", ".join(f"{t} {n}" for t, n in sorted(found.items())))
    return True


def corrupt(path):
    """Damage a good file in several ways; every one must be caught."""
    d = bytearray(open(path, "rb").read())
    errors = []
    check(bytes(d), errors)
    if errors:
        print(f"{path}: not a good file to start from: {errors[0]}", file=sys.stderr)
        return False
    recs = list(records(bytes(d), 8, len(d) - 8))
    de = next(o for o, op, _ in recs if op == 0x0F)
    foot = recs[-1][0]
    msg = next(o for o, op, _ in recs if op == 0x05)
    stat = next(o for o, op, _ in recs if op == 0x0B)
    soff = next(o for o, op, _ in recs if op == 0x0E)

    def flip(at, bit=0x01):
        e = bytearray(d)
        e[at] ^= bit
        return bytes(e)

    def resigned(e):
        # The summary CRC made right again, so only the other checks can tell.
        e = bytearray(e)
        start = struct.unpack_from("<Q", e, foot + 9)[0]
        struct.pack_into("<I", e, foot + 9 + 16, zlib.crc32(bytes(e[start:foot + 9 + 16])))
        return bytes(e)

    cases = {
        "a summary offset one byte off (summary CRC made right)":
            resigned(flip(soff + 9 + 1, 0x01)),
        "a statistics count one off (summary CRC made right)": resigned(flip(stat + 9, 0x01)),
        "a flipped byte in a message": flip(msg + 9 + 30),
        "a flipped byte in the summary": flip(stat + 9 + 2),
        "a summary offset one byte off": flip(soff + 9 + 1, 0x01),
        "summary_start one byte off": flip(foot + 9, 0x01),
        "the trailing magic cut": bytes(d[:-1]),
        "a record length one too long": flip(msg + 1, 0x01),
        "the Data End CRC changed": flip(de + 9),
    }
    ok = True
    for name, bad in cases.items():
        errs = []
        try:
            check(bad, errs)
        except (Problems, struct.error, UnicodeDecodeError) as e:
            errs.append(str(e))
        if errs:
            print(f"caught {name}: {errs[0]}")
        else:
            print(f"{path}: NOT caught: {name}", file=sys.stderr)
            ok = False
    return ok


def poses(topic, path):
    """The PoseInFrame messages of topic as "t_s x y yaw_rad" lines."""
    import math
    d = open(path, "rb").read()
    recs = list(records(d, 8, len(d) - 8))
    chans = {}
    for _, op, body in recs:
        if op == 0x04:
            r = Reader(body, "Channel")
            cid, _ = r.u16(), r.u16()
            chans[cid] = r.string()
        elif op == 0x05:
            r = Reader(body, "Message")
            cid, _, t, _ = r.u16(), r.u32(), r.u64(), r.u64()
            if chans.get(cid) != topic:
                continue
            p = json.loads(body[r.p:].decode("utf-8"))["pose"]
            q = p["orientation"]
            yaw = 2 * math.atan2(q["z"], q["w"])
            print(f"{t / 1e9:.3f} {p['position']['x']:.4f} {p['position']['y']:.4f} {yaw:.4f}")
        elif op == 0x0F:
            break
    return 0


def main(argv):
    if len(argv) == 2 and argv[0] == "--corrupt":
        return 0 if corrupt(argv[1]) else 1
    if len(argv) == 3 and argv[0] == "--poses":
        return poses(argv[1], argv[2])
    topics, paths = [], []
    it = iter(argv)
    for a in it:
        if a == "--topic":
            topics.append(next(it))
        else:
            paths.append(a)
    if not paths:
        print(__doc__, file=sys.stderr)
        return 2
    return 0 if all(check_file(p, topics) for p in paths) else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
