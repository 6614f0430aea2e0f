"""Shared helpers of the robot-image checks (host-side, python3 only).

Readers for the three inputs the checks compare: Motorola S-records, a
32-bit big-endian ELF (m68k), and the function-code table and memory map in
firmware/hal/khepera2/kbios_codes.h.
"""

import re
import struct


class SrecError(Exception):
    """A bad S-record file; message names the line number and the reason."""


def parse_srec(text):
    """Parse S-record text.

    Returns a dict: records (list of (line_no, type, address, data)), mem
    (address -> byte), entry (address of the single S7/S8/S9 record or
    None), counts (line_no, value of each S5/S6 record). Raises SrecError on
    a malformed record, a bad checksum, an overlapping byte, or a data record
    after the end record.
    """
    addr_len = {"0": 2, "1": 2, "2": 3, "3": 4, "5": 2, "6": 3,
                "7": 4, "8": 3, "9": 2}
    records, mem, ends, counts = [], {}, [], []
    for no, raw in enumerate(text.splitlines(), 1):
        line = raw.strip()
        if not line:
            continue
        if len(line) < 4 or line[0] != "S" or line[1] not in addr_len:
            raise SrecError(f"line {no}: not an S-record: {line[:12]!r}")
        try:
            body = bytes.fromhex(line[2:])
        except ValueError:
            raise SrecError(f"line {no}: bad hex digits") from None
        count = body[0]
        if count != len(body) - 1:
            raise SrecError(f"line {no}: count {count} but {len(body) - 1} bytes follow")
        if (~sum(body[:-1])) & 0xFF != body[-1]:
            raise SrecError(f"line {no}: bad checksum")
        kind = line[1]
        alen = addr_len[kind]
        if count < alen + 1:
            raise SrecError(f"line {no}: record too short")
        addr = int.from_bytes(body[1:1 + alen], "big")
        data = body[1 + alen:-1]
        if kind in "123":
            if ends:
                raise SrecError(f"line {no}: data after the end record")
            for i, b in enumerate(data):
                if addr + i in mem:
                    raise SrecError(f"line {no}: byte 0x{addr + i:08x} written twice")
                mem[addr + i] = b
        elif kind in "789":
            ends.append((no, addr))
        elif kind in "56":
            counts.append((no, addr))
        records.append((no, kind, addr, data))
    return {"records": records, "mem": mem, "ends": ends, "counts": counts}


def read_elf(path):
    """Read a 32-bit big-endian ELF: entry, loadable bytes, sections, symbols.

    Returns a dict: entry, load (address -> byte of every PT_LOAD file
    image, at its physical address), sections (name -> (addr, size, type,
    flags)), symbols (name -> (value, size)).
    """
    with open(path, "rb") as f:
        img = f.read()
    if img[:4] != b"\x7fELF" or img[4] != 1 or img[5] != 2:
        raise ValueError(f"{path}: not a 32-bit big-endian ELF")
    (e_type, e_machine, _, e_entry, e_phoff, e_shoff, _, _, e_phentsize,
     e_phnum, e_shentsize, e_shnum, e_shstrndx) = struct.unpack_from(
         ">HHIIIIIHHHHHH", img, 16)
    if e_machine != 4:
        raise ValueError(f"{path}: not an m68k ELF (machine {e_machine})")
    load = {}
    for i in range(e_phnum):
        p_type, p_off, _, p_paddr, p_filesz, _, _, _ = struct.unpack_from(
            ">IIIIIIII", img, e_phoff + i * e_phentsize)
        if p_type == 1:
            for j in range(p_filesz):
                load[p_paddr + j] = img[p_off + j]
    shdrs = [struct.unpack_from(">IIIIIIIIII", img, e_shoff + i * e_shentsize)
             for i in range(e_shnum)]
    strtab_off = shdrs[e_shstrndx][4]

    def name_at(off, base):
        end = img.index(b"\0", base + off)
        return img[base + off:end].decode()

    sections, symbols = {}, {}
    for sh in shdrs:
        name = name_at(sh[0], strtab_off)
        sections[name] = (sh[3], sh[5], sh[1], sh[2])
    for sh in shdrs:
        if sh[1] == 2:  # SHT_SYMTAB
            link_off = shdrs[sh[6]][4]
            for k in range(sh[5] // 16):
                st_name, st_value, st_size, _, _, _ = struct.unpack_from(
                    ">IIIBBH", img, sh[4] + 16 * k)
                if st_name:
                    symbols[name_at(st_name, link_off)] = (st_value, st_size)
    return {"entry": e_entry, "load": load, "sections": sections,
            "symbols": symbols, "type": e_type}


_X_RE = re.compile(
    r"X\(\s*(\d+)\s*,\s*(0x[0-9A-Fa-f]+)\s*,\s*(\w+)\s*,\s*(\d+)\s*,\s*"
    r"(KHEP_K2_\w+)\s*,\s*\"([^\"]*)\"\s*\)")
_DEF_RE = re.compile(r"^#define\s+(KHEP_K2_\w+)\s+(0x[0-9A-Fa-f]+|\d+)\b", re.M)


def read_codes(path):
    """Parse kbios_codes.h.

    Returns (calls, defines): calls is a list of dicts (trap, code, name,
    nargs, confidence, source) in table order; defines maps every numeric
    KHEP_K2_* #define to its value.
    """
    with open(path) as f:
        text = f.read()
    start = text.index("#define KHEP_K2_BIOS_CALLS(X)")
    end = text.index("/* clang-format on */", start)
    calls = [
        {"trap": int(m[0]), "code": int(m[1], 16), "name": m[2],
         "nargs": int(m[3]), "confidence": m[4], "source": m[5]}
        for m in _X_RE.findall(text[start:end])
    ]
    defines = {m[0]: int(m[1], 0) for m in _DEF_RE.findall(text)}
    # One level of aliases: #define KHEP_K2_X KHEP_K2_Y.
    for m in re.findall(r"^#define\s+(KHEP_K2_\w+)\s+(KHEP_K2_\w+)\s*$", text, re.M):
        if m[1] in defines:
            defines.setdefault(m[0], defines[m[1]])
    return calls, defines
