#!/usr/bin/env python3
"""Seed corpora for the libFuzzer targets (ctest fuzz_seeds), made from the
repository's own files so that none has to be committed:

  parser  tests/fixtures/packets/*.bin
  world   every world of tests/host/world/worlds and tools/sim/worlds, with
          its map YAML and image (the three files of one input are joined
          by the separator of fuzz_files.hpp; the paths are rewritten to
          map.yaml and map.pgm)
  map     every map of tools/sim/worlds/maps and tests/host/mapping/fixtures,
          and the small ones again as PNG
  klog    4 kB windows (header plus records) of a log that a short simulated
          run records (khepd run --sim box --fast)
  srec    the firmware fixtures written as S1/S9, S2/S8 and S3/S7 files, and
          the valid file of tests/flash/test_srec.cpp
  config  the example configuration of host/app/include/khep/app/khepd_config.hpp

usage: make_seeds.py SOURCE_DIR OUT_DIR KHEPD RUN_DIR
"""
import os
import re
import shutil
import struct
import subprocess
import sys
import zlib

SEPARATOR = b"\n#khep-fuzz-next-file\n"
KLOG_HEADER_BYTES = 32
KLOG_WINDOW_BYTES = 4096
SREC_LOAD_ADDRESS = 0x108000  # user RAM (tools/srec: kUserRam)


def write(out_dir, name, data):
    os.makedirs(out_dir, exist_ok=True)
    with open(os.path.join(out_dir, name), "wb") as f:
        f.write(data)


def field(text, key):
    """The value of a top-level 'key: value' line, or None."""
    m = re.search(rb"^" + key + rb":[ \t]*([^\s#]+)", text, re.M)
    return m.group(1).decode() if m else None


def replace_field(text, key, value):
    return re.sub(rb"^" + key + rb":.*$", key + b": " + value, text, count=1, flags=re.M)


def map_files(map_yaml):
    """(map YAML with image rewritten to map.pgm, image bytes) or None."""
    with open(map_yaml, "rb") as f:
        text = f.read()
    image = field(text, b"image")
    if image is None:
        return None
    path = os.path.join(os.path.dirname(map_yaml), image)
    if not os.path.isfile(path):
        return None
    with open(path, "rb") as f:
        return replace_field(text, b"image", b"map.pgm"), f.read()


def read_pgm(data):
    """(width, height, maxval, pixels) of a P2 or P5 file."""
    tokens, pos = [], 2
    while len(tokens) < 3:
        while data[pos:pos + 1].isspace():
            pos += 1
        if data[pos:pos + 1] == b"#":
            pos = data.index(b"\n", pos)
            continue
        end = pos
        while not data[end:end + 1].isspace():
            end += 1
        tokens.append(int(data[pos:end]))
        pos = end
    w, h, maxval = tokens
    if data[1:2] == b"5":
        pixels = data[pos + 1:pos + 1 + w * h]
    else:
        pixels = bytes(int(t) for t in data[pos:].split()[:w * h])
    return w, h, maxval, pixels


def png_grey(w, h, pixels):
    """An 8-bit greyscale PNG."""
    def chunk(kind, body):
        return (struct.pack(">I", len(body)) + kind + body +
                struct.pack(">I", zlib.crc32(kind + body) & 0xFFFFFFFF))
    raw = b"".join(b"\x00" + pixels[y * w:(y + 1) * w] for y in range(h))
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 0, 0, 0, 0)) +
            chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))


def seeds_parser(src, out):
    d = os.path.join(src, "tests/fixtures/packets")
    for n in sorted(os.listdir(d)):
        if n.endswith(".bin"):
            shutil.copy(os.path.join(d, n), os.path.join(out, n))


def seeds_world(src, out):
    for d in ("tests/host/world/worlds", "tools/sim/worlds"):
        folder = os.path.join(src, d)
        for n in sorted(os.listdir(folder)):
            if not n.endswith(".yaml"):
                continue
            with open(os.path.join(folder, n), "rb") as f:
                world = f.read()
            parts = [world]
            m = field(world, b"map")
            if m is not None:
                parts = [replace_field(world, b"map", b"map.yaml")]
                path = os.path.normpath(os.path.join(folder, m))
                files = map_files(path) if os.path.isfile(path) else None
                if files:
                    parts += files
            write(out, d.replace("/", "_") + "_" + n, SEPARATOR.join(parts))


def seeds_map(src, out):
    for d in ("tools/sim/worlds/maps", "tests/host/mapping/fixtures"):
        folder = os.path.join(src, d)
        for n in sorted(os.listdir(folder)):
            if not n.endswith(".yaml"):
                continue
            files = map_files(os.path.join(folder, n))
            if not files:
                continue
            yaml, image = files
            write(out, n, yaml + SEPARATOR + image)
            w, h, maxval, pixels = read_pgm(image)
            if maxval == 255 and w * h <= 10000:
                write(out, n[:-5] + "_png.yaml", yaml + SEPARATOR + png_grey(w, h, pixels))


def seeds_klog(klog, out):
    with open(klog, "rb") as f:
        data = f.read()
    header, body = data[:KLOG_HEADER_BYTES], data[KLOG_HEADER_BYTES:]
    window = KLOG_WINDOW_BYTES - KLOG_HEADER_BYTES
    for i, at in enumerate((0, len(body) // 3, 2 * len(body) // 3, max(0, len(body) - window))):
        write(out, "window%d.klog" % i, header + body[at:at + window])


def srec_record(kind, address, payload):
    addr_bytes = {0: 2, 1: 2, 2: 3, 3: 4, 5: 2, 7: 4, 8: 3, 9: 2}[kind]
    body = address.to_bytes(addr_bytes, "big") + payload
    count = len(body) + 1
    check = ~(count + sum(body)) & 0xFF
    return "S%d%02X%s%02X" % (kind, count, body.hex().upper(), check)


def srec_file(data, data_kind, end_kind, address):
    lines = [srec_record(0, 0, b"khep")]
    for at in range(0, len(data), 16):
        lines.append(srec_record(data_kind, address + at, data[at:at + 16]))
    lines.append(srec_record(5, len(lines) - 1, b""))
    lines.append(srec_record(end_kind, address, b""))
    return ("\n".join(lines) + "\n").encode()


def seeds_srec(src, out):
    d = os.path.join(src, "tests/fixtures/firmware")
    for n in sorted(os.listdir(d)):
        with open(os.path.join(d, n), "rb") as f:
            data = f.read()[:1024]
        stem = n.rsplit(".", 1)[0]
        write(out, stem + "_s3.s37", srec_file(data, 3, 7, SREC_LOAD_ADDRESS))
        write(out, stem + "_s2.s28", srec_file(data, 2, 8, SREC_LOAD_ADDRESS))
        write(out, stem + "_s1.s19", srec_file(data[:256], 1, 9, 0x1000))
    with open(os.path.join(src, "tests/flash/test_srec.cpp")) as f:
        text = f.read()
    block = re.search(r"kGood\[\] = \{(.*?)\};", text, re.S)
    if block:
        lines = re.findall(r'"(S[0-9A-F]+)"', block.group(1))
        write(out, "test_srec_good.s37", ("\n".join(lines) + "\n").encode())


def seeds_config(src, out):
    with open(os.path.join(src, "host/app/include/khep/app/khepd_config.hpp")) as f:
        text = f.read()
    block = re.search(r"// Config file.*?\n//\n(.*?)\n//\n", text, re.S)
    lines = [l[5:] if l.startswith("//   ") else "" for l in block.group(1).splitlines()]
    example = "\n".join(lines) + "\n"
    write(out, "example.yaml", example.encode())
    # Without the comments, every value is one short line the fuzzer mutates.
    bare = [re.sub(r"\s*#.*$", "", l) for l in lines]
    write(out, "example_bare.yaml", ("\n".join(l for l in bare if l.strip()) + "\n").encode())
    write(out, "empty.yaml", b"")


def record_klog(khepd, run_dir):
    shutil.rmtree(run_dir, ignore_errors=True)
    cmd = [khepd, "run", "--sim", "box", "--duration", "4s", "--fast", "--out", run_dir]
    r = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, timeout=100)
    klog = os.path.join(run_dir, "khepd.klog")
    if r.returncode != 0 or not os.path.isfile(klog):
        sys.stdout.write(r.stdout.decode(errors="replace"))
        sys.exit("make_seeds.py: '%s' failed (exit %d), no %s" % (" ".join(cmd), r.returncode,
                                                                   klog))
    return klog


def main():
    if len(sys.argv) != 5:
        sys.exit(__doc__)
    src, out, khepd, run_dir = sys.argv[1:]
    shutil.rmtree(out, ignore_errors=True)
    for name, make in (("parser", seeds_parser), ("world", seeds_world), ("map", seeds_map),
                       ("srec", seeds_srec), ("config", seeds_config)):
        os.makedirs(os.path.join(out, name))
        make(src, os.path.join(out, name))
    os.makedirs(os.path.join(out, "klog"))
    seeds_klog(record_klog(khepd, run_dir), os.path.join(out, "klog"))
    for name in sorted(os.listdir(out)):
        files = os.listdir(os.path.join(out, name))
        size = sum(os.path.getsize(os.path.join(out, name, f)) for f in files)
        print("fuzz seeds %-6s %3d inputs, %7d bytes" % (name, len(files), size))


if __name__ == "__main__":
    main()
