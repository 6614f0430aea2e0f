#!/usr/bin/env python3
"""Parse khep-firmware.s37 back and compare it with the ELF it came from.

Checks (each failure names the reason and exits 1):
  - every record is well formed and its checksum is right;
  - S0 header first, data only in S3 records, S5/S6 counts (if any) right;
  - every data byte lies in user RAM [KHEP_K2_LOAD_ADDR, KHEP_K2_RAM_END);
  - exactly one end record, an S7, whose entry is KHEP_K2_LOAD_ADDR and the
    ELF's entry;
  - the first word at the load address is a bra.w to KHEP_K2_START_ADDR;
  - the bytes equal the ELF's loadable bytes (PT_LOAD file images) exactly;
  - the image header's own fields (crt0.S) match the ELF.
Prints a summary with the download time at 38400 and 115200 baud (8N2).

--selftest instead corrupts a copy of the good file in the ways above and
checks that each copy is rejected.
"""

import argparse
import sys

from k2image import SrecError, parse_srec, read_codes, read_elf


def check(text, elf, d):
    """Return a list of problems (empty when the file is good) and the parse."""
    problems = []
    try:
        s = parse_srec(text)
    except SrecError as e:
        return [str(e)], None
    recs = s["records"]
    if not recs or recs[0][1] != "0":
        problems.append("line 1: the first record is not an S0 header")
    for no, kind, _, _ in recs:
        if kind in "12":
            problems.append(f"line {no}: S{kind} data record (expected S3 only)")
        if kind == "0" and no != recs[0][0]:
            problems.append(f"line {no}: a second S0 record")
    ndata = sum(1 for r in recs if r[1] in "123")
    for no, value in s["counts"]:
        if value != ndata:
            problems.append(f"line {no}: count record says {value}, file has {ndata}")
    lo, hi = d["KHEP_K2_LOAD_ADDR"], d["KHEP_K2_RAM_END"]
    for no, kind, addr, data in recs:
        if kind in "123" and (addr < lo or addr + len(data) > hi):
            problems.append(f"line {no}: bytes 0x{addr:08x}+{len(data)} outside "
                            f"user RAM 0x{lo:06x}-0x{hi - 1:06x}")
    ends = s["ends"]
    if len(ends) != 1:
        problems.append(f"{len(ends)} end records (expected exactly one S7)")
    else:
        no, entry = ends[0]
        kind = next(r[1] for r in recs if r[0] == no)
        if kind != "7":
            problems.append(f"line {no}: end record S{kind} (expected S7)")
        if entry != lo:
            problems.append(f"line {no}: entry 0x{entry:08x}, expected 0x{lo:08x}")
        if elf is not None and entry != elf["entry"]:
            problems.append(f"line {no}: entry 0x{entry:08x} but the ELF's is "
                            f"0x{elf['entry']:08x}")
        if recs[-1][0] != no:
            problems.append(f"line {no}: records follow the end record")
    mem = s["mem"]

    def word(a):
        if a not in mem or a + 1 not in mem:
            return None
        return mem[a] << 8 | mem[a + 1]

    w0, disp = word(lo), word(lo + 2)
    if w0 != 0x6000 or disp is None:
        problems.append(f"the first word at 0x{lo:06x} is not a bra.w "
                        f"({'missing' if w0 is None else hex(w0)})")
    else:
        target = lo + 2 + (disp - 0x10000 if disp & 0x8000 else disp)
        if target != d["KHEP_K2_START_ADDR"]:
            problems.append(f"bra.w goes to 0x{target:06x}, expected "
                            f"0x{d['KHEP_K2_START_ADDR']:06x}")
    if elf is not None:
        load = elf["load"]
        missing = sorted(set(load) - set(mem))
        extra = sorted(set(mem) - set(load))
        differ = sorted(a for a in set(mem) & set(load) if mem[a] != load[a])
        for what, lst in (("ELF bytes missing from the S-records", missing),
                          ("S-record bytes not in the ELF", extra),
                          ("bytes differing from the ELF", differ)):
            if lst:
                problems.append(f"{len(lst)} {what}, first at 0x{lst[0]:08x}")
    return problems, s


def header_problems(s, elf, d):
    """The header fields crt0.S writes (own layout, "KHEP")."""
    mem, lo = s["mem"], d["KHEP_K2_LOAD_ADDR"]

    def long(off):
        return int.from_bytes(bytes(mem.get(lo + off + i, 0) for i in range(4)), "big")

    magic = bytes(mem.get(lo + 4 + i, 0) for i in range(4))
    if magic == b"FUUA":
        return [], "observed (FUUA) layout"
    sym = elf["symbols"]
    want = {
        0x08: 1,
        0x0C: lo,
        0x10: sym["__load_end"][0] - lo,
        0x14: sym["_end"][0] - lo,
        0x18: sym["__bss_start"][0],
        0x1C: sym["__bss_end"][0],
        0x20: d["KHEP_K2_STACK_TOP"],
        0x24: sym["khep_k2_build_info"][0],
    }
    problems = [] if magic == b"KHEP" else [f"header magic {magic!r}"]
    for off, value in want.items():
        if long(off) != value:
            problems.append(f"header +0x{off:02x} = 0x{long(off):x}, expected 0x{value:x}")
    if sym["_end"][0] > d["KHEP_K2_IMAGE_LIMIT"]:
        problems.append("image + bss reach past KHEP_K2_IMAGE_LIMIT")
    return problems, "own (KHEP) layout"


def selftest(text, elf, d):
    """Each corruption must be caught; returns the number that were not."""
    lines = text.splitlines()
    data_idx = next(i for i, l in enumerate(lines) if l.startswith("S3"))

    def with_line(i, new):
        out = list(lines)
        out[i] = new
        return "\n".join(out) + "\n"

    def reseal(body_hex):
        body = bytes.fromhex(body_hex)
        return (body + bytes([(~sum(body)) & 0xFF])).hex().upper()

    first = lines[data_idx]
    body = bytes.fromhex(first[2:-2])
    s7 = next(i for i, l in enumerate(lines) if l.startswith("S7"))
    cases = {
        "bad checksum": with_line(data_idx, first[:-2] + f"{int(first[-2:], 16) ^ 1:02X}"),
        "address out of range": with_line(
            data_idx, "S3" + reseal(body[:1].hex() + "0013FFFF" + body[5:].hex())),
        "missing end record": "\n".join(l for l in lines if not l.startswith("S7")) + "\n",
        "two end records": "\n".join(lines + [lines[s7]]) + "\n",
        "wrong entry": with_line(s7, "S7" + reseal("0500108004")),
        "S9 instead of S7": with_line(s7, "S9" + reseal("038000")),
        "no bra.w first": with_line(
            data_idx, "S3" + reseal(body[:5].hex() + "4E71" + body[7:].hex())),
        "changed byte": with_line(
            data_idx, "S3" + reseal(body[:-1].hex() + f"{body[-1] ^ 0x40:02X}")),
        "bad hex": with_line(data_idx, first[:10] + "ZZ" + first[12:]),
        "short count": with_line(data_idx, "S3" + reseal(f"{body[0] - 1:02X}" + body[1:].hex())),
        "S2 data record": with_line(data_idx, "S2" + reseal("0508000060")),
    }
    missed = 0
    for name, bad in cases.items():
        problems, _ = check(bad, elf, d)
        print(f"  selftest {name:22s} -> {'rejected: ' + problems[0] if problems else 'MISSED'}")
        missed += not problems
    return missed


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--s37", required=True)
    ap.add_argument("--elf", required=True)
    ap.add_argument("--codes", required=True, help="kbios_codes.h")
    ap.add_argument("--selftest", action="store_true")
    a = ap.parse_args()
    with open(a.s37) as f:
        text = f.read()
    elf = read_elf(a.elf)
    _, d = read_codes(a.codes)
    problems, s = check(text, elf, d)
    if s is not None and not problems:
        hp, layout = header_problems(s, elf, d)
        problems += hp
    if a.selftest:
        if problems:
            print("the good image itself fails:", *problems, sep="\n  ")
            return 1
        missed = selftest(text, elf, d)
        print(f"{missed} corruption(s) missed")
        return 1 if missed else 0
    for p in problems:
        print("FAIL:", p)
    if problems:
        return 1
    mem = s["mem"]
    chars = sum(len(l) + 1 for l in text.splitlines())
    print(f"{a.s37}: {len(s['records'])} records, {len(mem)} data bytes at "
          f"0x{min(mem):06x}-0x{max(mem):06x}, entry 0x{s['ends'][0][1]:06x}, "
          f"header: {layout}")
    print(f"  matches the ELF's {len(elf['load'])} loadable bytes; "
          f"{chars} characters to send")
    for baud in (38400, 115200):
        print(f"  download at {baud} baud (8N2, 11 bits/char): {chars * 11 / baud:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
