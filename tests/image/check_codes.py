#!/usr/bin/env python3
"""Check kbios_codes.h, the one function-code table firmware and sim share.

  - codes unique per trap, names unique, 0..5 arguments, a known confidence,
    a source for every entry;
  - the CONFIRMED entries are exactly the ones the hardware sheet (section
    8.5) confirms, with their argument counts;
  - KHEP_K2_POSITION_FN names a table entry;
  - the header compiles, warning-free, as C99 and as C++17 with the host
    compilers (the simulator includes it from C++) and the X-macro expands
    into a table a simulator would build;
  - with --readme, the table in the board README (between the kbios-table
    markers) is the one generated from the header; --write-readme rewrites it.
"""

import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile

from k2image import read_codes

# (trap, code) -> (name, nargs): hardware sheet section 8.5, "Confirmed names".
SHEET_CONFIRMED = {
    (0, 0x13): ("tim_suspend_task", 1), (0, 0x14): ("tim_generate_event", 0),
    (0, 0x15): ("tim_wait_event", 1), (0, 0x1C): ("tim_define_association", 2),
    (0, 0x1D): ("tim_find_association", 1), (0, 0x30): ("mot_reset", 0),
    (0, 0x31): ("mot_config_speed_1m", 4), (0, 0x34): ("mot_get_speed", 1),
    (0, 0x39): ("mot_new_speed_2m", 2), (0, 0x40): ("sens_reset", 0),
    (0, 0x43): ("sens_get_pointer", 0), (0, 0x60): ("var_reset", 0),
    (0, 0x80): ("str_reset", 0), (6, 0x00): ("com_reset", 0),
}

PROGRAM = r"""
#include "kbios_codes.h"
struct fn { int trap; int code; const char *name; int nargs; int conf; const char *src; };
#define ROW(trap, code, name, nargs, conf, src) { trap, code, #name, nargs, conf, src },
static const struct fn table[] = { KHEP_K2_BIOS_CALLS(ROW) };
int count(void);
int count(void)
{
	return (int)(sizeof(table) / sizeof(table[0])) + KHEP_K2_FN_mot_new_speed_2m
	       + KHEP_K2_TRAP_com_reset + KHEP_K2_NARGS_mot_config_speed_1m;
}
"""


BEGIN, END = "<!-- kbios-table:begin -->", "<!-- kbios-table:end -->"


def readme_table(calls):
    """The README's markdown table, generated from the header."""
    rows = ["| trap | code | function | args | confidence | source |",
            "|---|---|---|---|---|---|"]
    for c in calls:
        rows.append(f"| #{c['trap']} | 0x{c['code']:02X} | `{c['name']}` | {c['nargs']} | "
                    f"{c['confidence'].replace('KHEP_K2_', '')} | {c['source']} |")
    return "\n".join(rows)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--codes", required=True)
    ap.add_argument("--readme", help="README.md holding the generated table")
    ap.add_argument("--write-readme", action="store_true")
    a = ap.parse_args()
    calls, defines = read_codes(a.codes)
    problems = []
    with open(a.codes) as f:
        text = f.read()
    n_x = len(re.findall(r"^\s*X\(", text, re.M))
    if n_x != len(calls):
        problems.append(f"{n_x} X( lines but {len(calls)} parsed: a malformed entry")
    seen, names = {}, set()
    for c in calls:
        key = (c["trap"], c["code"])
        if key in seen:
            problems.append(f"{c['name']}: trap {key[0]} code 0x{key[1]:02X} also {seen[key]}")
        seen[key] = c["name"]
        if c["name"] in names:
            problems.append(f"{c['name']}: listed twice")
        names.add(c["name"])
        if c["trap"] not in (0, 6) or not 0 <= c["code"] <= 0xFF:
            problems.append(f"{c['name']}: trap {c['trap']} code {c['code']:#x}")
        if not 0 <= c["nargs"] <= 5:
            problems.append(f"{c['name']}: {c['nargs']} arguments")
        if c["confidence"] not in ("KHEP_K2_CONFIRMED", "KHEP_K2_INFERRED", "KHEP_K2_GUESSED"):
            problems.append(f"{c['name']}: confidence {c['confidence']}")
        if not c["source"].strip():
            problems.append(f"{c['name']}: no source")
    confirmed = {(c["trap"], c["code"]): (c["name"], c["nargs"])
                 for c in calls if c["confidence"] == "KHEP_K2_CONFIRMED"}
    for key, want in SHEET_CONFIRMED.items():
        if confirmed.get(key) != want:
            problems.append(f"trap {key[0]} 0x{key[1]:02X}: sheet confirms {want}, "
                            f"table has {confirmed.get(key, 'it not CONFIRMED')}")
    for key in set(confirmed) - set(SHEET_CONFIRMED):
        problems.append(f"{confirmed[key][0]}: CONFIRMED but the sheet does not confirm it")
    m = re.search(r"#define KHEP_K2_POSITION_FN (\w+)", text)
    if not m or m.group(1) not in names:
        problems.append("KHEP_K2_POSITION_FN does not name a table entry")
    by = {}
    for c in calls:
        by.setdefault(c["confidence"].replace("KHEP_K2_", ""), []).append(c)
    for level in ("CONFIRMED", "INFERRED", "GUESSED"):
        print(f"{level:9s} {len(by.get(level, [])):2d}: " + ", ".join(
            f"{c['name']}={'t6:' if c['trap'] else ''}0x{c['code']:02X}"
            for c in by.get(level, [])))
    for key in ("KHEP_K2_SPEED_2M_RIGHT_FIRST", "KHEP_K2_TIME_SOURCE",
                "KHEP_K2_IR_ELEM_BYTES", "KHEP_K2_IR_PROX_OFFSET",
                "KHEP_K2_IR_AMBIENT_OFFSET"):
        print(f"  {key} = {defines.get(key)}")

    # Host compilers: C99 and C++17, as the simulator will include it.
    inc = os.path.dirname(os.path.abspath(a.codes))
    with tempfile.TemporaryDirectory() as tmp:
        src = os.path.join(tmp, "codes.c")
        with open(src, "w") as f:
            f.write(PROGRAM)
        for cc, std, lang in (("cc", "-std=c99", "c"), ("c++", "-std=c++17", "c++")):
            exe = shutil.which(cc)
            if exe is None:
                problems.append(f"host {cc} not found: cannot check that the table "
                                f"compiles as {lang} ({std}); install g++")
                continue
            r = subprocess.run([exe, std, "-x", lang, "-Wall", "-Wextra", "-Werror",
                                "-pedantic", "-I", inc, "-c", src, "-o",
                                os.path.join(tmp, "codes.o")],
                               capture_output=True, text=True)
            if r.returncode:
                problems.append(f"{cc} {std}: {r.stderr.strip()}")
            else:
                print(f"  compiles as {lang} ({std}) with the host {cc}")
    if a.readme:
        with open(a.readme) as f:
            doc = f.read()
        if BEGIN not in doc or END not in doc:
            problems.append(f"{a.readme}: no {BEGIN} ... {END} block")
        else:
            head, rest = doc.split(BEGIN, 1)
            old, tail = rest.split(END, 1)
            new = "\n" + readme_table(calls) + "\n"
            if a.write_readme:
                with open(a.readme, "w") as f:
                    f.write(head + BEGIN + new + END + tail)
                print(f"  {a.readme}: table rewritten")
            elif old != new:
                problems.append(f"{a.readme}: table differs from the header "
                                "(run check_codes.py --write-readme)")
            else:
                print(f"  {a.readme}: table matches the header")
    for p in problems:
        print("FAIL:", p)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
