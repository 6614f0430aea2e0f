#!/usr/bin/env python3
"""Check the robot ELF for what the CPU32 and a bare BIOS cannot provide.

  - every BIOS stub in the image has exactly the byte shape of kbios_stubs.S
    with the trap and function code of its KHEP_K2_BIOS_CALLS entry, and no
    trap #0 / trap #6 occurs outside the stubs;
  - no instruction the MC68331's CPU32 core lacks: FPU (F-line), bit field
    (bf*), cas/cas2, callm/rtm, pack/unpk, move16, MMU ops, memory-indirect
    addressing, or undecodable words in code;
  - nm -u of the linked ELF is empty;
  - the symbols the linked objects and libraries (the map's LOAD lines, but
    libgcc) leave undefined are all resolved by libgcc.a or the linker
    script, so nothing comes from a C library; they are listed.
"""

import argparse
import os
import re
import subprocess
import sys

from k2image import read_codes, read_elf

FORBIDDEN = re.compile(
    r"^(f\w*|bf\w+|cas2?\w*|callm|rtm|pack|unpk|move16|cinv\w*|cpush\w*|"
    r"p(?!ea)\w*)$")


def stub_bytes(call):
    n = call["nargs"]
    out = [0x4E56, 0x0000] + [0x2F2F, 4 + 4 * n] * n
    out += [0x4E40 | call["trap"], call["code"]]
    if n:
        out += [0x4FEF, 4 * n]
    out += [0x4E5E, 0x4E75]
    return b"".join(w.to_bytes(2, "big") for w in out)


def nm_symbols(nm, path):
    """(defined, undefined, weak_undefined) symbol-name sets of a file."""
    out = subprocess.run([nm, path], check=True, capture_output=True, text=True).stdout
    defined, undef, weak = set(), set(), set()
    for line in out.splitlines():
        parts = line.split()
        if len(parts) == 2 and parts[0] == "U":
            undef.add(parts[1])
        elif len(parts) == 2 and parts[0] in "wv":
            weak.add(parts[1])
        elif len(parts) == 3:
            defined.add(parts[2])
    return defined, undef, weak


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--elf", required=True)
    ap.add_argument("--objdump", required=True)
    ap.add_argument("--nm", required=True)
    ap.add_argument("--libgcc", required=True)
    ap.add_argument("--codes", required=True)
    ap.add_argument("--kteam-lib", action="store_true",
                    help="K-Team library linked: its functions replace our stubs")
    ap.add_argument("--ldscript", required=True)
    ap.add_argument("--map", required=True, help="the link map (-Map)")
    ap.add_argument("--link-dir", required=True, help="directory the link ran in")
    a = ap.parse_args()
    calls, _ = read_codes(a.codes)
    elf = read_elf(a.elf)
    problems = []

    # 1. Stubs against the table.
    stubs = {}
    for c in calls:
        if c["name"] not in elf["symbols"]:
            continue
        addr, size = elf["symbols"][c["name"]]
        want = stub_bytes(c)
        got = bytes(elf["load"].get(addr + i, 0) for i in range(len(want)))
        if (got != want or size != len(want)) and a.kteam_lib:
            print(f"  {c['name']}: from the K-Team library, not our stub")
            continue
        if got != want or size != len(want):
            problems.append(f"stub {c['name']} at 0x{addr:06x} is {got.hex()} "
                            f"(size {size}), expected {want.hex()}")
        stubs[c["name"]] = (addr, len(want))
    print(f"{len(stubs)} BIOS stubs in the image match the table: "
          + ", ".join(f"{n}({'t6 ' if c['trap'] else ''}0x{c['code']:02X})"
                      for c in calls for n in [c["name"]] if n in stubs))

    # The K-Team code is theirs: it may trap anywhere and is not scanned.
    elf_stub_names = {c["name"] for c in calls}

    # 2. Instruction scan of everything but the stubs and the header data.
    dis = subprocess.run([a.objdump, "-d", a.elf], check=True,
                         capture_output=True, text=True).stdout
    func, n_insn, bad = None, 0, []
    line_re = re.compile(r"^\s*([0-9a-f]+):\t([0-9a-f ]+)\t(\S+)\s*(.*)$")
    for line in dis.splitlines():
        m = re.match(r"^[0-9a-f]+ <(.+)>:$", line)
        if m:
            func = m.group(1)
            continue
        m = line_re.match(line)
        if not m or func in stubs or func == "k2_header" or (
                a.kteam_lib and func in elf_stub_names):
            continue
        addr, mnem, ops = int(m.group(1), 16), m.group(3), m.group(4)
        n_insn += 1
        base = mnem.split(".")[0]
        if FORBIDDEN.match(base):
            bad.append(f"0x{addr:06x} <{func}>: {mnem} {ops}")
        elif mnem == ".short" or mnem == ".byte":
            bad.append(f"0x{addr:06x} <{func}>: undecodable word {ops}")
        elif ")@(" in ops or "@)@" in ops:
            bad.append(f"0x{addr:06x} <{func}>: memory-indirect operand {ops}")
        elif base == "trap" and ops in ("#0", "#6"):
            bad.append(f"0x{addr:06x} <{func}>: BIOS trap outside a stub")
    for b in bad:
        problems.append("non-CPU32 or stray: " + b)
    print(f"{n_insn} instructions outside the stubs scanned: {len(bad)} not for the CPU32")

    # 3. The linked image is complete.
    _, undef, weak = nm_symbols(a.nm, a.elf)
    if undef or weak:
        problems.append("undefined in the ELF: " + " ".join(sorted(undef | weak)))

    # 4. What our inputs need from outside: libgcc (or the linker script) only.
    with open(a.map) as f:
        loads = [l.split(None, 1)[1].strip() for l in f if l.startswith("LOAD ")]
    inputs = [os.path.join(a.link_dir, p) for p in loads
              if os.path.realpath(os.path.join(a.link_dir, p)) != os.path.realpath(a.libgcc)]
    if len(inputs) == len(loads):
        problems.append("libgcc.a is not among the linked files")
    with open(a.ldscript) as f:
        script_syms = set(re.findall(r"\b(\w+)\s*=[^=]", f.read()))
    defined, needed = set(script_syms), set()
    for path in inputs:
        d, u, w = nm_symbols(a.nm, path)
        defined |= d
        needed |= u | w
    external = sorted(needed - defined)
    gcc_defined, _, _ = nm_symbols(a.nm, a.libgcc)
    not_gcc = [s for s in external if s not in gcc_defined]
    if not_gcc:
        problems.append("needed but not in libgcc (C library?): " + " ".join(not_gcc))
    print(f"{len(inputs)} linked inputs; resolved by libgcc: "
          + (" ".join(external) if external else "(nothing)"))

    for p in problems:
        print("FAIL:", p)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
