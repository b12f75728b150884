#!/usr/bin/env python3
"""tools/fw_image_check.py: an image that links an allocator, operator new or exception support, or exceeds its
board's budget, fails the build with one line naming the symbol or the budget; a clean image passes and gets its
size report. Driven with stand-in nm and size tools that print canned output."""

import os
import stat
import subprocess
import sys
import tempfile
import unittest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
CHECK = os.path.join(ROOT, "tools", "fw_image_check.py")

CLEAN_NM = """08000400 T funnelfcResetHandler
08001000 T powf
U __aeabi_uldivmod
"""
SIZE = """image.elf  :
section          size        addr
.isr_vector       392   134217728
.text           47516   134218752
.rodata          2452   134266268
.stack           4096   536870912
.data            1784   536875008
.bss             4568   536876792
.comment           30           0
Total           60838
"""


def tool(directory, name, output):
    path = os.path.join(directory, name)
    with open(path, "w", encoding="utf-8") as f:
        f.write("#!/bin/sh\ncat <<'END'\n" + output + "END\n")
    os.chmod(path, os.stat(path).st_mode | stat.S_IEXEC)
    return path


def check(nm_output, flash_budget=131072, ram_budget=32768):
    with tempfile.TemporaryDirectory() as tmp:
        nm = tool(tmp, "nm", nm_output)
        size = tool(tmp, "size", SIZE)
        report = os.path.join(tmp, "size_report.txt")
        proc = subprocess.run([sys.executable, CHECK, "--elf", "image.elf", "--nm", nm, "--size", size, "--board",
                               "netduinoplus2", "--mcu", "stm32f405rg", "--flash-budget", str(flash_budget),
                               "--ram-budget", str(ram_budget), "--report", report],
                              capture_output=True, text=True)
        text = open(report, encoding="utf-8").read() if os.path.exists(report) else ""
        return proc, text


class FwImageCheck(unittest.TestCase):
    def test_CleanImagePassesWithItsSizes(self):
        proc, report = check(CLEAN_NM)
        self.assertEqual(proc.returncode, 0, proc.stderr)
        self.assertIn("flash       52144 B of 131072 B", report)  # vectors + text + rodata + .data image
        self.assertIn("static RAM  6352 B of 32768 B", report)
        self.assertIn("stack       4096 B", report)

    def test_MallocFailsTheBuild(self):
        proc, _ = check(CLEAN_NM + "08002000 T malloc\n         U _sbrk\n")
        self.assertEqual(proc.returncode, 1)
        self.assertIn("links malloc (heap)", proc.stderr)
        self.assertIn("links _sbrk (heap)", proc.stderr)

    def test_OperatorNewFailsTheBuild(self):
        proc, _ = check(CLEAN_NM + "08002000 T _Znwj\n")
        self.assertEqual(proc.returncode, 1)
        self.assertIn("links _Znwj (heap)", proc.stderr)

    def test_ExceptionRuntimeFailsTheBuild(self):
        proc, _ = check(CLEAN_NM + "         U __cxa_throw\n")
        self.assertEqual(proc.returncode, 1)
        self.assertIn("links __cxa_throw (exceptions)", proc.stderr)

    def test_FlashOverBudgetFailsTheBuild(self):
        proc, _ = check(CLEAN_NM, flash_budget=40000)
        self.assertEqual(proc.returncode, 1)
        self.assertIn("flash 52144 B exceeds the budget of board netduinoplus2 (40000 B)", proc.stderr)

    def test_RamOverBudgetFailsTheBuild(self):
        proc, _ = check(CLEAN_NM, ram_budget=4096)
        self.assertEqual(proc.returncode, 1)
        self.assertIn("static RAM 6352 B exceeds", proc.stderr)


if __name__ == "__main__":
    unittest.main(verbosity=2)
