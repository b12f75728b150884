#!/usr/bin/env python3
"""tools/tune_pid.py: the campaign's own seed and a missing build are refused with one line and exit 2 (nothing
flown); the search starts from the hand-tuned set over PX4's defaults; the order of candidates (contained, then
lost, then a p50 lower by 1 % at least); a move sets both gains of a pair and leaves the start untouched; a
candidate's tuning scenario carries the limits from the thrust margin with --thrust-limits only."""

import argparse
import os
import subprocess
import sys
import tempfile
import tomllib
import unittest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
TOOL = os.path.join(ROOT, "tools", "tune_pid.py")
sys.path.insert(0, os.path.join(ROOT, "tools"))
import tune_pid  # noqa: E402


def run(*args):
    return subprocess.run([sys.executable, TOOL, *args], capture_output=True, text=True)


class TunePid(unittest.TestCase):
    def test_TheDefaultCampaignsSeedIsRefused(self):
        with tempfile.TemporaryDirectory() as tmp:
            out = os.path.join(tmp, "out")
            proc = run("--seed", "20261218", "--out", out)
            self.assertEqual(proc.returncode, 2)
            self.assertEqual(len(proc.stderr.strip().splitlines()), 1, proc.stderr)
            self.assertIn("--seed: value 20261218 is not allowed", proc.stderr)
            self.assertFalse(os.path.exists(out))

    def test_AMissingBuildIsRefused(self):
        with tempfile.TemporaryDirectory() as tmp:
            proc = run("--build", os.path.join(tmp, "nothing"), "--out", os.path.join(tmp, "out"))
            self.assertEqual(proc.returncode, 2)
            self.assertIn("funnel-campaign missing", proc.stderr)
            self.assertFalse(os.path.exists(os.path.join(tmp, "out")))

    def test_TheSearchStartsFromTheHandTunedSetOverPx4sDefaults(self):
        g = tune_pid.start_gains()
        self.assertEqual(g["torque_scale_nm"], [9.6, 9.6, 4.0])
        self.assertEqual(g["z_vel_p"], 8.0)
        self.assertEqual(g["xy_vel_d"], 0.2)  # not hand-tuned: PX4's
        self.assertEqual(g["yaw_weight"], 0.4)
        for name in tune_pid.SEARCH:
            self.assertGreater(tune_pid.get(g, name), 0.0, name)

    def test_TheCurrentGainsAreTheCampaignsSearchedSetOrTheVehicleFiles(self):
        with open(os.path.join(ROOT, "sim_host/campaigns/paper_faults.toml"), "rb") as f:
            tuned = tomllib.load(f)["variants"]["pid_thrust_tuned"]["set"]
        with open(os.path.join(ROOT, "board_configs/paper_quad/vehicle.toml"), "rb") as f:
            vehicle = tomllib.load(f)["pid_cascade"]
        thrust = tune_pid.current_gains(True)
        plain = tune_pid.current_gains(False)
        self.assertEqual(set(thrust), set(tune_pid.start_gains()))
        self.assertEqual(thrust["z_vel_p"], tuned["pid_cascade.z_vel_p"])
        self.assertEqual(thrust["rate_p"], tuned["pid_cascade.rate_p"])
        self.assertEqual(plain["z_vel_p"], vehicle["z_vel_p"])
        self.assertEqual(plain["torque_scale_nm"], vehicle["torque_scale_nm"])
        self.assertNotEqual(thrust["z_vel_p"], plain["z_vel_p"])

    def test_CandidatesAreOrderedByContainedThenLostThenAClearlyLowerP50(self):
        better = tune_pid.better
        self.assertTrue(better((5, 9, 1.0), (4, 0, 0.001)))
        self.assertTrue(better((5, 2, 1.0), (5, 3, 0.001)))
        self.assertTrue(better((5, 2, 0.0098), (5, 2, 0.01)))
        self.assertFalse(better((5, 2, 0.00995), (5, 2, 0.01)))  # 0.5 % lower: noise, not kept
        self.assertFalse(better((5, 2, 0.01), (5, 2, 0.01)))

    def test_AMoveSetsBothGainsOfAPairAndCopies(self):
        g = tune_pid.start_gains()
        m = tune_pid.moved(g, "roll_pitch_p", 3.0)
        self.assertEqual((m["roll_p"], m["pitch_p"]), (3.0, 3.0))
        m = tune_pid.moved(g, "rate_p_rp", 0.5)
        self.assertEqual(m["rate_p"], [0.5, 0.5, 0.4])
        self.assertEqual(g["rate_p"], [0.15, 0.15, 0.4])
        self.assertIn("rate_p = [0.5, 0.5, 0.4]\n", tune_pid.pid_table(m))

    def test_ThrustLimitsGoIntoTheTuningScenarioOnlyWhenAsked(self):
        # A stand-in for funnel-campaign: a summary, so that fly() can read what it needs.
        with tempfile.TemporaryDirectory() as tmp:
            tool_dir = os.path.join(tmp, "build", "sim_host")
            os.makedirs(tool_dir)
            tool = os.path.join(tool_dir, "funnel-campaign")
            with open(tool, "w", encoding="utf-8") as f:
                f.write("#!/bin/sh\nout=$4\nmkdir -p \"$out\"\n"
                        "echo '{\"controllers\": {\"pid_cascade\": {\"containment\": {\"contained\": 1}, "
                        "\"lost\": 2, \"failed\": 1, \"post_fault_rms_m\": {\"p50\": 0.002}}}}' "
                        "> \"$out/summary.json\"\n")
            os.chmod(tool, 0o755)
            for thrust, name in ((False, "plain"), (True, "thrust")):
                args = argparse.Namespace(build=os.path.join(tmp, "build"), out=os.path.join(tmp, "out"),
                                                   runs=3, seed=7, thrust_limits=thrust)
                score = tune_pid.fly(args, tune_pid.start_gains(), name)
                self.assertEqual(score, (1, 3, 0.002))  # lost: 2 lost + 1 that did not fly
                with open(os.path.join(tmp, "out", name, "scenario.toml"), encoding="utf-8") as f:
                    scenario = f.read()
                self.assertIn("[pid_cascade]", scenario)
                self.assertEqual("accel_from_thrust = true" in scenario, thrust, name)
                with open(os.path.join(tmp, "out", name, "campaign.toml"), encoding="utf-8") as f:
                    campaign = f.read()
                parsed = tomllib.loads(campaign)["campaign"]  # the default campaign's list spans two lines
                self.assertEqual(parsed["seed"], 7)
                self.assertEqual(parsed["runs"], 3)
                self.assertEqual(parsed["controllers"], ["pid_cascade"])
                self.assertEqual(parsed["scenario"], "scenario.toml")


if __name__ == "__main__":
    unittest.main(verbosity=2)
