#!/usr/bin/env python3
"""Prove k2_libgcc.c right: build it with k2_libgcc_vectors.c for m68k-linux
(-mcpu=cpu32), run it under qemu-m68k and recompute every printed result
with Python integers (truncating division, C semantics)."""

import argparse
import os
import subprocess
import sys
import tempfile


def signed(v):
    return v - (1 << 64) if v >> 63 else v


def expect(op, a, b):
    m64 = (1 << 64) - 1
    if op == "udiv":
        return a // b
    if op == "umod":
        return a % b
    if op in ("sdiv", "smod"):
        sa, sb = signed(a), signed(b)
        q = abs(sa) // abs(sb) * (1 if (sa < 0) == (sb < 0) else -1)
        return (q if op == "sdiv" else sa - q * sb) & m64
    width = 64 if op.endswith("d") else 32
    if op.startswith("clz"):
        return width - a.bit_length()
    if op.startswith("ctz"):
        return (a & -a).bit_length() - 1
    if op.startswith("ffs"):
        return (a & -a).bit_length()
    raise ValueError(op)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cc", required=True)
    ap.add_argument("--qemu", required=True)
    ap.add_argument("--impl", required=True, help="k2_libgcc.c")
    ap.add_argument("--vectors", required=True, help="k2_libgcc_vectors.c")
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        exe = os.path.join(tmp, "vectors")
        subprocess.run([a.cc, "-mcpu=cpu32", "-O2", "-static", "-std=c99", "-Wall",
                        "-Werror", a.impl, a.vectors, "-o", exe], check=True)
        # The ELF says CPU32, which qemu would map to a ColdFire; the 68020
        # is the nearest superset it models.
        out = subprocess.run([a.qemu, "-cpu", "m68020", exe], check=True, capture_output=True,
                             text=True).stdout
    n, bad = 0, []
    for line in out.splitlines():
        op, x, y, got = line.split()
        x, y, got = int(x, 16), int(y, 16), int(got, 16)
        n += 1
        if expect(op, x, y) != got:
            bad.append(f"{op}(0x{x:x}, 0x{y:x}) = 0x{got:x}, expected 0x{expect(op, x, y):x}")
    for b in bad[:20]:
        print("FAIL:", b)
    print(f"{n} results of the CPU32-safe libgcc replacements checked, {len(bad)} wrong")
    return 1 if bad or n < 1000 else 0


if __name__ == "__main__":
    sys.exit(main())
