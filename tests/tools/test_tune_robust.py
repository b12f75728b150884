#!/usr/bin/env python3
"""tools/tune_robust.py: the campaign's own seed and a missing build are refused with one line and exit 2 (nothing
flown); the search starts from s_d = 1/16, s_K = 0.2 and scales 1 and never moves a funnel; a
candidate's tables derive the rates from the scaled gains; the tables go into a scenario that already has some of
them as valid TOML with the candidate's values; the gate refuses a candidate whose paper run loses a funnel (roll
included), misses SPEC §4 or fails, and passes one that holds them, against a stand-in funnel-sim."""

import json
import os
import subprocess
import sys
import tempfile
import tomllib
import unittest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
TOOL = os.path.join(ROOT, "tools", "tune_robust.py")
sys.path.insert(0, os.path.join(ROOT, "tools"))
import tune_robust  # noqa: E402

GOOD_CHANNEL = {"funnel_events": 0, "max_funnel_ratio": 0.5, "rms_error": 0.01}


def run(*args):
    return subprocess.run([sys.executable, TOOL, *args], capture_output=True, text=True)


def stand_in_sim(tmp, metrics):
    """A funnel-sim that writes @p metrics as <--out>/metrics.json (its arguments: --scenario F --out D ...)."""
    tool_dir = os.path.join(tmp, "build", "sim_host")
    os.makedirs(tool_dir, exist_ok=True)
    with open(os.path.join(tmp, "metrics.json"), "w", encoding="utf-8") as f:
        json.dump(metrics, f)
    tool = os.path.join(tool_dir, "funnel-sim")
    with open(tool, "w", encoding="utf-8") as f:
        f.write(f"#!/bin/sh\nmkdir -p \"$4\"\ncp {os.path.join(tmp, 'metrics.json')} \"$4/metrics.json\"\n")
    os.chmod(tool, 0o755)
    return os.path.join(tmp, "build")


def metrics(**changes):
    m = {"channels": {ch: dict(GOOD_CHANNEL) for ch in ("x", "y", "z", "roll", "pitch", "yaw")},
         "position_rms_m": {"post_fault_45_80": 0.002}, "failsafe_steps": 0, "non_finite_steps": 0,
         "spec4_failures": []}
    m.update(changes)
    return m


class TuneRobust(unittest.TestCase):
    def test_TheDefaultCampaignsSeedAndAMissingBuildAreRefused(self):
        with tempfile.TemporaryDirectory() as tmp:
            out = os.path.join(tmp, "out")
            proc = run("--seed", "20261218", "--out", out)
            self.assertEqual(proc.returncode, 2)
            self.assertEqual(len(proc.stderr.strip().splitlines()), 1, proc.stderr)
            self.assertIn("--seed: value 20261218 is not allowed", proc.stderr)
            proc = run("--build", os.path.join(tmp, "nothing"), "--out", out)
            self.assertEqual(proc.returncode, 2)
            self.assertIn("funnel-campaign missing", proc.stderr)
            self.assertFalse(os.path.exists(out))

    def test_TheSearchStartsFromAQuarterOfCriticalAndNeverMovesAFunnel(self):
        for g in tune_robust.GROUPS:
            self.assertEqual(tune_robust.START[f"bias_share_{g}"], 1.0 / 16.0)
            self.assertEqual(tune_robust.START[f"k_share_{g}"], 0.2)
            self.assertEqual(tune_robust.START[f"k_s_{g}"], 1.0)
        self.assertEqual(set(tune_robust.SEARCH), set(tune_robust.START))
        for name in tune_robust.SEARCH:
            self.assertNotIn("delta", name)
            self.assertNotIn("rate_", name)
        low, high = tune_robust.BOUNDS["rebase"]
        self.assertLess(high, 3.1416, "beyond pi the wrapped yaw error flips")

    def test_TheCurrentRuleIsReadFromTheHeaderThatFliesIt(self):
        with tempfile.TemporaryDirectory() as tmp:
            header = os.path.join(tmp, "robust_variant.hpp")
            with open(header, "w", encoding="utf-8") as f:
                for i, name in enumerate(("Xy", "Z", "RollPitch", "Yaw")):
                    f.write(f"inline constexpr RobustChannelRule kRobust{name}{{1.0F / {2 ** (i + 1)}.0F, 0.{i + 1}F, "
                            f"{i + 1}.5F, 2.0F * 3.0F, 2.0F / 3.0F}};\n")
                f.write("inline constexpr RobustRule kRobustRule{\n    {kRobustXy, kRobustXy, kRobustZ, "
                        "kRobustRollPitch, kRobustRollPitch, kRobustYaw}, 0.75F, 1.25F, 0.125F};\n")
            rule = tune_robust.current_rule(header)
            self.assertEqual(set(rule), set(tune_robust.START))
            self.assertEqual(rule["bias_share_xy"], 0.5)
            self.assertEqual(rule["bias_share_yaw"], 1.0 / 16.0)
            self.assertEqual(rule["k_share_z"], 0.2)
            self.assertEqual(rule["k_s_rp"], 3.5)
            self.assertEqual(rule["k_robust_yaw"], 6.0)
            self.assertAlmostEqual(rule["boundary_xy"], 2.0 / 3.0)
            self.assertEqual((rule["leak"], rule["rebase"], rule["reserve"]), (0.75, 1.25, 0.125))
            with open(header, "w", encoding="utf-8") as f:
                f.write("inline constexpr RobustChannelRule kRobustXy{0.1F, two, 1.0F, 1.0F, 1.0F};\n")
            with self.assertRaises(ValueError):
                tune_robust.current_rule(header)
        today = tune_robust.current_rule()  # the repository's header: every constant found, each a positive number
        self.assertEqual(set(today), set(tune_robust.START))
        self.assertTrue(all(v > 0.0 for v in today.values()), today)

    def test_StepsMustBeFactorsAboveOneLargestFirst(self):
        for bad in ("0.9", "1.1,1.5", "1.5,x", "", "1.0"):
            proc = run("--steps", bad, "--out", os.path.join(tempfile.gettempdir(), "never_written"))
            self.assertEqual(proc.returncode, 2, bad)
            self.assertIn("--steps", proc.stderr)
            self.assertIn("is not allowed", proc.stderr)
        p = tune_robust.tuning.parser("x", "y")
        self.assertEqual(p.parse_args(["--steps", "1.05"]).steps, (1.05,))
        self.assertEqual(p.parse_args([]).steps, (1.5, 1.25, 1.1))
        self.assertEqual(p.parse_args([]).start, "first")

    def test_ACandidatesRatesAreDerivedFromItsScaledGains(self):
        base = tune_robust.base_gains(tune_robust.tuning.SCENARIO)
        rule = dict(tune_robust.START, k_s_rp=1.5, boundary_rp=0.5, bias_share_rp=0.25, k_share_rp=0.1)
        t = tune_robust.rule_tables(rule, base)
        roll = tomllib.loads("\n".join(t["gains.roll"]))
        k_s, k, phi = 10.0 * 1.5, 4.0, 0.1 * 0.5  # the vehicle file's roll gains, scaled
        self.assertAlmostEqual(roll["k_s"], k_s)
        self.assertAlmostEqual(roll["boundary"], phi)
        self.assertAlmostEqual(roll["bias_rate"], 0.25 * (k_s + k / phi) ** 2, places=3)
        self.assertAlmostEqual(roll["k_rate"], 0.1 * k / phi, places=6)
        self.assertEqual(t["gains.pitch"], t["gains.roll"], "roll and pitch move together")
        x = tomllib.loads("\n".join(t["gains.x"]))
        self.assertAlmostEqual(x["bias_rate"], (2.0 + 0.5 / 0.05) ** 2 / 16.0, places=4)
        self.assertIn("accel_from_thrust = true", t["limits"])

    def test_TablesMergeIntoAScenarioThatHasSomeOfThemAsValidToml(self):
        realistic = os.path.join(ROOT, "sim_host/scenarios/paper_realistic.toml")
        base = tune_robust.base_gains(realistic)
        self.assertEqual(base["z"]["k_robust"], 5.0, "the scenario's own z gain over the vehicle's")
        rule = dict(tune_robust.START, k_robust_z=2.0)
        with open(realistic, encoding="utf-8") as f:
            text = tune_robust.merged(f.read(), tune_robust.rule_tables(rule, base))
        parsed = tomllib.loads(text)  # no table twice, no key twice
        self.assertEqual(parsed["gains"]["z"]["k_robust"], 10.0)
        self.assertEqual(parsed["limits"]["accel_max_m_s2"], [3.0, 3.0, 5.0], "the scenario's own keys stay")
        self.assertTrue(parsed["limits"]["accel_from_thrust"])
        self.assertEqual(parsed["controller"]["filter_natural_frequency_rad_s"], 12.0)
        self.assertTrue(parsed["controller"]["measured_heading"])
        self.assertIn("bias_rate", parsed["gains"]["yaw"])

    def test_TheGateRefusesALostFunnelAMissedSpecAndAFailedRunAndPassesAHeldOne(self):
        rule = dict(tune_robust.START)
        with tempfile.TemporaryDirectory() as tmp:
            build = stand_in_sim(tmp, metrics())
            self.assertIsNone(tune_robust.gate(build, os.path.join(tmp, "c"), rule))
            roll = metrics()
            roll["channels"]["roll"] = {"funnel_events": 2, "max_funnel_ratio": 0.99, "rms_error": 0.02}
            build = stand_in_sim(tmp, roll)
            self.assertIn("roll 2 events", tune_robust.gate(build, os.path.join(tmp, "c"), rule))
            near = metrics()
            near["channels"]["pitch"]["max_funnel_ratio"] = 0.91
            build = stand_in_sim(tmp, near)
            self.assertIn("pitch 0 events, max |e/delta| 0.910", tune_robust.gate(build, os.path.join(tmp, "c"), rule))
            build = stand_in_sim(tmp, metrics(spec4_failures=["position RMS [10, 40) s = 0.009 m (need <= 0.005)"]))
            self.assertIn("SPEC §4 not met: position RMS [10, 40)", tune_robust.gate(build, os.path.join(tmp, "c"), rule))
            build = stand_in_sim(tmp, metrics(position_rms_m={"post_fault_45_80": 0.007}))
            self.assertIn("paper.toml: RMS [45, 80) 0.007", tune_robust.gate(build, os.path.join(tmp, "c"), rule))
            build = stand_in_sim(tmp, metrics(position_rms_m={"post_fault_45_80": float("nan")}))
            self.assertIn("RMS [45, 80) nan", tune_robust.gate(build, os.path.join(tmp, "c"), rule))
            with open(os.path.join(build, "sim_host", "funnel-sim"), "w", encoding="utf-8") as f:
                f.write("#!/bin/sh\necho 'funnel-sim: field x: refused' >&2\nexit 2\n")
            self.assertIn("field x: refused", tune_robust.gate(build, os.path.join(tmp, "c"), rule))


if __name__ == "__main__":
    unittest.main(verbosity=2)
