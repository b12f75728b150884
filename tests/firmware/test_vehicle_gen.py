#!/usr/bin/env python3
"""tools/vehicle_gen.py: the paper quad and the paper scenario's reference become a header with a constexpr
TaskConfig; a file that does not parse (type, unknown key, missing table, not TOML) is refused with one line that
names the field, and no header is written. Values that break a rule are the firmware's to refuse: they fail the
image's build (tests/firmware/CMakeLists.txt, firmware.vehicle.*)."""

import os
import subprocess
import sys
import tempfile
import unittest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
GEN = os.path.join(ROOT, "tools", "vehicle_gen.py")
PAPER = os.path.join(ROOT, "board_configs", "paper_quad", "vehicle.toml")
SCENARIO = os.path.join(ROOT, "sim_host", "scenarios", "paper.toml")


def generate(toml_text=None, path=None, scenario_text=None, with_rate=False):
    with tempfile.TemporaryDirectory() as tmp:
        src = path
        if toml_text is not None:
            src = os.path.join(tmp, "vehicle.toml")
            with open(src, "w", encoding="utf-8") as f:
                f.write(toml_text)
        scenario = SCENARIO
        if scenario_text is not None:
            scenario = os.path.join(tmp, "scenario.toml")
            with open(scenario, "w", encoding="utf-8") as f:
                f.write(scenario_text)
        out = os.path.join(tmp, "vehicle.hpp")
        rate = os.path.join(tmp, "vehicle_rate.hpp")
        proc = subprocess.run([sys.executable, GEN, src, "--scenario", scenario, "-o", out, "--rate-header", rate],
                              capture_output=True, text=True)
        header = open(out, encoding="utf-8").read() if os.path.exists(out) else None
        rate_header = open(rate, encoding="utf-8").read() if os.path.exists(rate) else None
        if with_rate:
            return proc, header, rate_header
        return proc, header


def paper_with(old, new):
    text = open(PAPER, encoding="utf-8").read()
    assert old in text, old
    return text.replace(old, new, 1)


class BoardGen(unittest.TestCase):
    def assertRefused(self, toml_text, field, *fragments, scenario_text=None):
        proc, header = generate(toml_text, scenario_text=scenario_text)
        self.assertEqual(proc.returncode, 1, proc.stderr)
        lines = proc.stderr.strip().splitlines()
        self.assertEqual(len(lines), 1, proc.stderr)
        self.assertIn(f"field '{field}'", lines[0])
        for fragment in fragments:
            self.assertIn(fragment, lines[0])
        self.assertIsNone(header, "no header may be written for a bad file")

    def test_PaperQuadBecomesAHeaderWithItsGains(self):
        proc, header, rate = generate(path=PAPER, with_rate=True)
        self.assertEqual(proc.returncode, 0, proc.stderr)
        self.assertIn('kName = "paper_quad"', header)
        self.assertIn(".mass_kg = static_cast<float>(0.8)", header)
        self.assertIn(".thrust_coeff = static_cast<float>(2e-06)", header)
        self.assertIn("control::Switching::Sat", header)
        self.assertIn("inline constexpr task::TaskConfig kTaskConfig", header)
        self.assertIn("// yaw", header)
        self.assertIn("kControlRateHz = 1000U", rate)

    def test_TheHeaderCarriesTheScenariosReferenceAndFault(self):
        proc, header = generate(path=PAPER)
        self.assertEqual(proc.returncode, 0, proc.stderr)
        # x = cos 0.5t: amplitude 1, omega 0.5, phase pi/2.
        self.assertIn("{static_cast<float>(0.0), static_cast<float>(0.0), static_cast<float>(1.0), "
                      "static_cast<float>(0.5), static_cast<float>(1.5707963267948966)},  // x", header)
        self.assertIn("kFaultEfficiency = {static_cast<float>(0.85), static_cast<float>(0.8), "
                      "static_cast<float>(0.75), static_cast<float>(0.7)}", header)

    def test_TheHeaderStaticAssertsTheFirmwaresValidation(self):
        proc, header = generate(path=PAPER)
        self.assertEqual(proc.returncode, 0, proc.stderr)
        self.assertIn("task::validateConfig(kTaskConfig)", header)
        self.assertIn("static_assert(task::ConfigAccepted<", header)

    def test_ValuesThatBreakARuleAreLeftToTheFirmwaresStaticAssert(self):
        # Parsed, not judged here: one home for the rules (firmware.vehicle.* tests see the build fail).
        for old, new in (("delta0 = 0.3", "delta0 = -0.3"), ("control_rate_hz = 1000", "control_rate_hz = 3000"),
                         ("omega_max_rad_s = 1400.0", "omega_max_rad_s = 900.0"), ("mass_kg = 0.8", "mass_kg = nan"),
                         ("mass_kg = 0.8", "mass_kg = 1e300")):
            proc, header = generate(paper_with(old, new))
            self.assertEqual(proc.returncode, 0, proc.stderr)
            self.assertIsNotNone(header)

    def test_ADoubleBeyondTheFloatRangeBecomesInfinityNotAnOverflow(self):
        proc, header = generate(paper_with("mass_kg = 0.8", "mass_kg = 1e300"))
        self.assertEqual(proc.returncode, 0, proc.stderr)
        self.assertIn(".mass_kg = std::numeric_limits<float>::infinity()", header)

    def test_ARateThatIsNotAnIntegerIsRefused(self):
        self.assertRefused(paper_with("control_rate_hz = 1000", "control_rate_hz = 1000.5"),
                           "controller.control_rate_hz", "1000.5", "wrong type")

    def test_ANegativeRateIsRefusedAsNotRepresentable(self):
        self.assertRefused(paper_with("control_rate_hz = 1000", "control_rate_hz = -1000"),
                           "controller.control_rate_hz", "-1000", "an integer in [0, 4294967295]")

    def test_AScenarioThatWouldChangeTheControllerIsRefused(self):
        scenario = open(SCENARIO, encoding="utf-8").read() + "\n[gains.x]\nalpha = 2.0\n"
        self.assertRefused(open(PAPER, encoding="utf-8").read(), "gains", "not possible in the image's scenario",
                           scenario_text=scenario)

    def test_AnUnknownReferenceKeyIsRefused(self):
        scenario = open(SCENARIO, encoding="utf-8").read().replace("[reference.z]", "[reference.z]\nslop = 1.0")
        self.assertRefused(open(PAPER, encoding="utf-8").read(), "reference.z.slop", "unknown key",
                           scenario_text=scenario)

    def test_UnknownKeyIsRefused(self):
        self.assertRefused(paper_with("[vehicle]\n", "[vehicle]\nmass_lb = 2\n"), "vehicle.mass_lb", "unknown key")

    def test_MissingChannelIsRefused(self):
        text = open(PAPER, encoding="utf-8").read()
        text = text[: text.index("[gains.yaw]")]
        self.assertRefused(text, "gains.yaw", "missing")

    def test_WrongTypeIsRefused(self):
        self.assertRefused(paper_with('switching = "sat"', "switching = 1"), "controller.switching", "wrong type")

    def test_NotTomlIsOneLine(self):
        proc, header = generate("[vehicle\n")
        self.assertEqual(proc.returncode, 1)
        self.assertEqual(len(proc.stderr.strip().splitlines()), 1, proc.stderr)
        self.assertIn("not valid TOML", proc.stderr)
        self.assertIsNone(header)

    def test_TheCascadesFieldsAndDefaultsComeFromTheStructsDeclaration(self):
        sys.path.insert(0, os.path.join(ROOT, "tools"))
        import vehicle_gen  # noqa: E402
        fields, defaults = vehicle_gen.read_pid_fields()
        # 41 floats in declaration order, PX4's defaults as the struct has them.
        self.assertEqual(sum(n for _, n in fields), 41)
        self.assertEqual(fields[0], ("xy_p", 1))
        self.assertEqual(fields[-1], ("torque_scale_nm", 3))
        self.assertEqual(defaults["xy_vel_d"], 0.2)
        self.assertEqual(defaults["rate_max_deg_s"], [220.0, 220.0, 200.0])
        # A struct whose vector field does not hold three values is refused, naming the field.
        with tempfile.TemporaryDirectory() as tmp:
            bad = os.path.join(tmp, "pid_cascade.hpp")
            with open(bad, "w", encoding="utf-8") as f:
                f.write("struct PidCascadeGains {\n  float xy_p = 0.95F;\n  Vec3 rate_p{0.15F, 0.2F};\n};\n")
            with self.assertRaises(SystemExit) as e:
                vehicle_gen.read_pid_fields(bad)
            self.assertIn("PidCascadeGains::rate_p has 2 values", str(e.exception))

    def test_TheGeneratedHeaderChecksItWroteEveryCascadeGain(self):
        proc, header = generate(path=PAPER)
        self.assertEqual(proc.returncode, 0, proc.stderr)
        self.assertIn("static_assert(sizeof(control::PidCascadeGains) == 41 * sizeof(float)", header)
        self.assertIn(".torque_scale_nm = {static_cast<float>(48.6), static_cast<float>(48.6), static_cast<float>(9.0)}",
                      header)


    def test_TheMeasuredHeadingIsOffUnlessTheVehicleFileTurnsItOn(self):
        proc, header = generate(path=PAPER)
        self.assertEqual(proc.returncode, 0, proc.stderr)
        self.assertIn(".measured_heading = false,", header)
        proc, header = generate(paper_with("[controller]\n", "[controller]\nmeasured_heading = true\n"))
        self.assertEqual(proc.returncode, 0, proc.stderr)
        self.assertIn(".measured_heading = true,", header)
        proc, header = generate(paper_with("[controller]\n", "[controller]\nmeasured_heading = 1\n"))
        self.assertEqual(proc.returncode, 1)
        self.assertIn("measured_heading", proc.stderr)
        self.assertIsNone(header)


    def test_TheVariantsBeyondThePaperAreOffUnlessTheVehicleFileTurnsThemOn(self):
        proc, header = generate(path=PAPER)
        self.assertEqual(proc.returncode, 0, proc.stderr)
        self.assertIn(".accel_from_thrust = false,", header)
        self.assertIn(".yaw_rebase_rad = static_cast<float>(0.0),", header)
        off = "{static_cast<float>(0.0), static_cast<float>(0.0), static_cast<float>(0.5)},  //"
        self.assertEqual(header.count(off), 6, "bias_rate, k_rate, k_leak of every channel")
        body = paper_with("[controller]\n", "[controller]\nyaw_rebase_rad = 1.0\n")
        body = body.replace("[gains.roll]\n", "[gains.roll]\nbias_rate = 156.25\nk_rate = 8.0\n")
        body = body.replace("[limits]\n", "[limits]\naccel_from_thrust = true\nthrust_reserve = 0.2\n")
        proc, header = generate(body)
        self.assertEqual(proc.returncode, 0, proc.stderr)
        self.assertIn("{static_cast<float>(156.25), static_cast<float>(8.0), static_cast<float>(0.5)},  // roll",
                      header)
        self.assertIn(".accel_from_thrust = true,", header)
        self.assertIn(".thrust_reserve = static_cast<float>(0.2)}", header)
        self.assertIn(".yaw_rebase_rad = static_cast<float>(1.0),", header)
        proc, header = generate(paper_with("[limits]\n", "[limits]\naccel_from_thrust = \"yes\"\n"))
        self.assertEqual(proc.returncode, 1)
        self.assertIn("accel_from_thrust", proc.stderr)

    def test_TheRobustVariantIsTheRuleAppliedToTheFilesNumbers(self):
        proc, header = generate(path=PAPER)
        self.assertEqual(proc.returncode, 0, proc.stderr)
        self.assertNotIn("robustVariant", header, "the paper vehicle says variant = \"paper\"")
        proc, header = generate(paper_with('variant = "paper"\n', ""))
        self.assertEqual(proc.returncode, 0, proc.stderr)
        self.assertIn("control::robustVariant(", header, "a vehicle file that does not say flies the robust variant")
        proc, header = generate(paper_with('variant = "paper"\n', 'variant = "robust"\n'))
        self.assertEqual(proc.returncode, 0, proc.stderr)
        self.assertIn(".controller = control::robustVariant(control::ControllerConfig", header)
        self.assertIn('#include "funnelfc/control/robust_variant.hpp"', header)
        # The file's own numbers, which the rule scales and derives from.
        self.assertIn("static_cast<float>(2.0), static_cast<float>(0.5), static_cast<float>(0.05)},", header)
        self.assertRefused(paper_with('variant = "paper"\n', 'variant = "fast"\n'), "controller.variant", '"fast"')
        body = paper_with('variant = "paper"\n', 'variant = "robust"\n')
        self.assertRefused(body.replace("[gains.roll]\n", "[gains.roll]\nk_rate = 8.0\n"), "controller.variant",
                           "gains.roll.k_rate", 'variant = "paper"')
        # Every setting the rule sets: a value of the file's own would be lost.
        self.assertRefused(body.replace("[limits]\n", "[limits]\nthrust_reserve = 0.4\n"), "controller.variant",
                           "limits.thrust_reserve")
        self.assertRefused(body.replace("[gains.z]\n", "[gains.z]\nk_leak = 0.25\n"), "controller.variant",
                           "gains.z.k_leak")
        self.assertRefused(body.replace("[controller]\n", "[controller]\nmeasured_heading = true\n"),
                           "controller.variant", "controller.measured_heading")
        proc, header = generate(body)
        self.assertIn("inline constexpr control::LawVariant kLawVariant = control::LawVariant::Robust;", header)
        # The rule is of the paper's law: another kind flies as written, its own settings allowed.
        pid = paper_with('variant = "paper"\n', 'kind = "pid_cascade"\n')
        proc, header = generate(pid.replace("[limits]\n", "[limits]\nthrust_reserve = 0.4\n"))
        self.assertEqual(proc.returncode, 0, proc.stderr)
        self.assertNotIn("robustVariant(", header)
        self.assertIn("kLawVariant = control::LawVariant::Paper;", header)


if __name__ == "__main__":
    unittest.main(verbosity=2)
