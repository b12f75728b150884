#!/usr/bin/env python3
"""tools/board_gen.py: the paper quad becomes a header with its values; a bad file is refused with one line that
names the field, and no header is written."""

import os
import subprocess
import sys
import tempfile
import unittest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
GEN = os.path.join(ROOT, "tools", "board_gen.py")
PAPER = os.path.join(ROOT, "board_configs", "paper_quad", "board.toml")


def generate(toml_text=None, path=None):
    with tempfile.TemporaryDirectory() as tmp:
        src = path
        if toml_text is not None:
            src = os.path.join(tmp, "board.toml")
            with open(src, "w", encoding="utf-8") as f:
                f.write(toml_text)
        out = os.path.join(tmp, "vehicle.hpp")
        proc = subprocess.run([sys.executable, GEN, src, "-o", out], capture_output=True, text=True)
        header = open(out, encoding="utf-8").read() if os.path.exists(out) else None
        return proc, header


def paper_with(old, new):
    text = open(PAPER, encoding="utf-8").read()
    assert old in text, old
    return text.replace(old, new, 1)


class BoardGen(unittest.TestCase):
    def assertRefused(self, toml_text, field, *fragments):
        proc, header = generate(toml_text)
        self.assertEqual(proc.returncode, 1, proc.stderr)
        lines = proc.stderr.strip().splitlines()
        self.assertEqual(len(lines), 1, proc.stderr)
        self.assertIn(f"field '{field}'", lines[0])
        for fragment in fragments:
            self.assertIn(fragment, lines[0])
        self.assertIsNone(header, "no header may be written for a bad file")

    def test_PaperQuadBecomesAHeaderWithItsGains(self):
        proc, header = generate(path=PAPER)
        self.assertEqual(proc.returncode, 0, proc.stderr)
        self.assertIn('kName = "paper_quad"', header)
        self.assertIn("kMassKg = static_cast<float>(0.8)", header)
        self.assertIn("kThrustCoeff = static_cast<float>(2e-06)", header)
        self.assertIn("control::Switching::Sat", header)
        self.assertIn("taskConfig(std::uint32_t rate_hz)", header)
        self.assertIn("// yaw", header)

    def test_NegativeFunnelWidthIsRefused(self):
        self.assertRefused(paper_with("delta0 = 0.3", "delta0 = -0.3"), "gains.yaw.delta0", "value -0.3",
                           "> 0")

    def test_RateWithoutWholeMicrosecondPeriodIsRefused(self):
        self.assertRefused(paper_with("control_rate_hz = 1000", "control_rate_hz = 3000"),
                           "controller.control_rate_hz", "3000")

    def test_UnknownKeyIsRefused(self):
        self.assertRefused(paper_with("[vehicle]\n", "[vehicle]\nmass_lb = 2\n"), "vehicle.mass_lb", "unknown key")

    def test_MissingChannelIsRefused(self):
        text = open(PAPER, encoding="utf-8").read()
        text = text[: text.index("[gains.yaw]")]
        self.assertRefused(text, "gains.yaw", "missing")

    def test_WrongTypeIsRefused(self):
        self.assertRefused(paper_with('switching = "sat"', "switching = 1"), "controller.switching", "wrong type")

    def test_RotorsThatCannotLiftAreRefused(self):
        self.assertRefused(paper_with("omega_max_rad_s = 1400.0", "omega_max_rad_s = 900.0"),
                           "rotors.omega_max_rad_s", "cannot lift")

    def test_RecoveryAboveGuardIsRefused(self):
        self.assertRefused(paper_with("funnel_recovery_ratio = 0.6", "funnel_recovery_ratio = 0.995"),
                           "controller.funnel_recovery_ratio", "funnel_guard")

    def test_NotTomlIsOneLine(self):
        proc, header = generate("[vehicle\n")
        self.assertEqual(proc.returncode, 1)
        self.assertEqual(len(proc.stderr.strip().splitlines()), 1, proc.stderr)
        self.assertIn("not valid TOML", proc.stderr)
        self.assertIsNone(header)


if __name__ == "__main__":
    unittest.main(verbosity=2)
