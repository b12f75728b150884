#!/usr/bin/env python3
"""Post-build check of a firmware image: no heap, no exception support, within the board's budgets.

- Heap: the image must not contain (defined or referenced) malloc, free, calloc, realloc, their reentrant forms,
  _sbrk, or any operator new / delete. Exceptions: no __cxa_throw, __cxa_allocate_exception,
  __gxx_personality_v0, __cxa_begin_catch or _Unwind_RaiseException. Found with arm-none-eabi-nm.
- Size: flash = every allocated section stored in flash (vectors, code, constants, init arrays, the .data image);
  static RAM = .data + .bss (+ .ccm, .axi); the stack reservation is listed apart. From arm-none-eabi-size -A.

Prints the report, writes it to --report, exits 1 with one line per problem when a check fails.
"""

import argparse
import re
import subprocess
import sys

FORBIDDEN_EXACT = {
    "malloc": "heap", "free": "heap", "calloc": "heap", "realloc": "heap", "memalign": "heap",
    "aligned_alloc": "heap", "posix_memalign": "heap",
    "_malloc_r": "heap", "_free_r": "heap", "_calloc_r": "heap", "_realloc_r": "heap", "_memalign_r": "heap",
    "_sbrk": "heap", "_sbrk_r": "heap",
    "__cxa_throw": "exceptions", "__cxa_allocate_exception": "exceptions", "__gxx_personality_v0": "exceptions",
    "__cxa_begin_catch": "exceptions", "_Unwind_RaiseException": "exceptions",
}
# operator new / new[] / delete / delete[] in every overload (Itanium mangling).
FORBIDDEN_PREFIX = {"_Znw": "heap", "_Zna": "heap", "_Zdl": "heap", "_Zda": "heap"}

FLASH_BASE = 0x0800_0000
RAM_SECTIONS = (".data", ".bss", ".ccm", ".axi")


def forbidden_symbols(nm, elf):
    out = subprocess.run([nm, elf], check=True, capture_output=True, text=True).stdout
    found = []
    for line in out.splitlines():
        parts = line.split()
        if not parts:
            continue
        symbol = parts[-1]
        kind = FORBIDDEN_EXACT.get(symbol)
        if kind is None:
            kind = next((k for p, k in FORBIDDEN_PREFIX.items() if symbol.startswith(p)), None)
        if kind is not None:
            found.append((symbol, kind))
    return found


def sections(size, elf):
    out = subprocess.run([size, "-A", "-d", elf], check=True, capture_output=True, text=True).stdout
    result = []
    for line in out.splitlines():
        m = re.match(r"^(\.\S+)\s+(\d+)\s+(\d+)\s*$", line)
        if m:
            result.append((m.group(1), int(m.group(2)), int(m.group(3))))
    return result


def main(argv):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--elf", required=True)
    p.add_argument("--nm", required=True)
    p.add_argument("--size", required=True)
    p.add_argument("--board", required=True)
    p.add_argument("--mcu", required=True)
    p.add_argument("--flash-budget", type=int, required=True)
    p.add_argument("--ram-budget", type=int, required=True)
    p.add_argument("--report", required=True)
    a = p.parse_args(argv)

    problems = []
    bad = forbidden_symbols(a.nm, a.elf)
    for symbol, kind in bad:
        problems.append(f"fw_image_check: {a.elf}: links {symbol} ({kind}); firmware images have no {kind}")

    secs = sections(a.size, a.elf)
    flash = 0
    ram = {}
    stack = 0
    for name, size, addr in secs:
        if size == 0:
            continue
        if name == ".stack":
            stack = size
        elif name in RAM_SECTIONS:
            ram[name] = size
            if name == ".data":
                flash += size  # its initial values are stored in flash
        elif FLASH_BASE <= addr < FLASH_BASE + 0x1000_0000:
            flash += size
    static_ram = sum(ram.values())
    if flash > a.flash_budget:
        problems.append(f"fw_image_check: {a.elf}: flash {flash} B exceeds the budget of board {a.board} "
                        f"({a.flash_budget} B)")
    if static_ram > a.ram_budget:
        problems.append(f"fw_image_check: {a.elf}: static RAM {static_ram} B exceeds the budget of board {a.board} "
                        f"({a.ram_budget} B)")

    image = a.elf.rsplit("/", 1)[-1]
    ram_parts = " + ".join(f"{n} {s}" for n, s in ram.items()) or "none"
    lines = [
        f"image       {image}",
        f"board       {a.board} ({a.mcu})",
        f"flash       {flash} B of {a.flash_budget} B budget ({100.0 * flash / a.flash_budget:.1f} %)",
        f"static RAM  {static_ram} B of {a.ram_budget} B budget ({100.0 * static_ram / a.ram_budget:.1f} %): {ram_parts}",
        f"stack       {stack} B reserved (.stack, below .data/.bss)",
        "heap        none: " + ("FAIL, " + ", ".join(s for s, _ in bad) if bad else
                               "no malloc/free/operator new/_sbrk, no exception runtime"),
        "sections    " + ", ".join(f"{n} {s}" for n, s, _ in secs if s > 0 and not n.startswith((".debug", ".comment", ".ARM.attributes"))),
    ]
    report = "\n".join(lines) + "\n"
    with open(a.report, "w", encoding="utf-8") as f:
        f.write(report)
    sys.stdout.write(report)
    for line in problems:
        print(line, file=sys.stderr)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
