#!/usr/bin/env python3
"""fw_cost.json of the benchmark image (written by the firmware.cost test, tools/fw_cost.py): it reports the
estimator beside the chain, as min, mean, max and samples per part; predict runs every step, fuse on the steps
with a new fix (100 Hz), and the estimator part is their sum; every controller kind is costed (the chain and its
parts of nftsmc and pid_cascade beside the vehicle's ppc_nftsmc, and the robust variant's chain, on as many steps,
fed the same inputs), and the
other kinds' chains count differently from the default one; every bit-for-bit check held and both targets are
stated with their verdicts.

Usage: test_fw_cost_json.py <fw_cost.json>"""

import json
import sys
import unittest

STATS = ("min", "mean", "max", "samples")
CHAIN_PARTS = ("task_step", "chain", "position_loop", "attitude_reference", "attitude_loop", "mixer")
ESTIMATOR_PARTS = ("estimator", "estimator_predict", "estimator_fuse")
# Per controller kind other than the vehicle's: its whole chain first, then its parts.
KIND_PARTS = {
    "nftsmc": ("chain_nftsmc", "position_loop_nftsmc", "attitude_reference_nftsmc", "attitude_loop_nftsmc",
               "mixer_nftsmc"),
    "pid_cascade": ("chain_pid_cascade", "cascade_pid_cascade", "funnel_monitor_pid_cascade", "mixer_pid_cascade"),
    "ppc_robust": ("chain_ppc_robust",),  # the robust variant: its whole chain only
    "ppc_integral": ("chain_ppc_integral",),  # its gains with integral action alone
    "ppc_adaptive": ("chain_ppc_adaptive",),  # its gains with adaptive K alone
}
KINDS_PARTS = tuple(name for names in KIND_PARTS.values() for name in names)
FIX_EVERY_STEPS = 10  # the on-board model's fix: 100 Hz at the 1 kHz control rate

PATH = None


class FwCostJson(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        with open(PATH, encoding="utf-8") as f:
            cls.report = json.load(f)
        cls.parts = cls.report["parts"]
        cls.steps = cls.report["steps"]

    def test_every_part_has_min_mean_max_and_samples_in_order(self):
        for name in CHAIN_PARTS + ESTIMATOR_PARTS + KINDS_PARTS:
            with self.subTest(part=name):
                self.assertIn(name, self.parts)
                part = self.parts[name]
                for key in STATS:
                    self.assertIsInstance(part[key], int, key)
                self.assertLessEqual(part["min"], part["mean"])
                self.assertLessEqual(part["mean"], part["max"])
                self.assertGreater(part["min"], 0)
                self.assertTrue(part["what"], "no description")

    def test_predict_runs_every_step_and_fuse_on_the_steps_with_a_new_fix(self):
        self.assertGreater(self.steps, 0)
        self.assertEqual(self.parts["estimator"]["samples"], self.steps)
        self.assertEqual(self.parts["estimator_predict"]["samples"], self.steps)
        self.assertEqual(self.parts["estimator_fuse"]["samples"], self.steps // FIX_EVERY_STEPS)

    def test_the_estimator_part_is_predict_plus_fuse(self):
        p = self.parts
        # Means are truncated to whole instructions: the totals agree within a step's worth of rounding.
        total = p["estimator"]["mean"] * p["estimator"]["samples"]
        parts_total = (p["estimator_predict"]["mean"] * p["estimator_predict"]["samples"] +
                       p["estimator_fuse"]["mean"] * p["estimator_fuse"]["samples"])
        self.assertLessEqual(abs(total - parts_total), 2 * self.steps)
        self.assertGreaterEqual(p["estimator"]["min"], p["estimator_predict"]["min"])
        self.assertLessEqual(p["estimator"]["max"], p["estimator_predict"]["max"] + p["estimator_fuse"]["max"])

    def test_every_kind_is_costed_on_every_step_like_the_default_chain(self):
        self.assertEqual(self.report["passes"], 1 + len(KIND_PARTS))
        self.assertEqual(self.parts["chain"]["samples"], self.steps)
        for name in KINDS_PARTS:
            with self.subTest(part=name):
                self.assertGreater(self.parts[name]["samples"], 0)
                self.assertEqual(self.parts[name]["samples"], self.parts["chain"]["samples"])
        for kind, names in KIND_PARTS.items():
            with self.subTest(kind=kind):
                self.assertEqual(self.report["kinds"][kind], list(names))

    def test_the_other_kinds_run_other_code_than_the_default_chain(self):
        default = tuple(self.parts["chain"][key] for key in ("min", "mean", "max"))
        for kind, (chain, *_) in KIND_PARTS.items():
            with self.subTest(kind=kind):
                counts = tuple(self.parts[chain][key] for key in ("min", "mean", "max"))
                self.assertNotEqual(counts, default)
        nftsmc = tuple(self.parts["chain_nftsmc"][key] for key in ("min", "mean", "max"))
        pid = tuple(self.parts["chain_pid_cascade"][key] for key in ("min", "mean", "max"))
        self.assertNotEqual(nftsmc, pid)

    def test_the_robust_variant_pays_for_what_it_learns(self):
        # The same chain with integral action, adaptive K, the heading rebase and the derived limits: more work
        # per step than the paper's law as written, on the same inputs.
        self.assertEqual(self.report["kinds"]["ppc_robust"], ["chain_ppc_robust"])
        self.assertGreater(self.parts["chain_ppc_robust"]["mean"], self.parts["chain"]["mean"])
        # Each learning law alone adds work to the paper's chain, and the whole variant does both and more.
        for part in ("chain_ppc_integral", "chain_ppc_adaptive"):
            with self.subTest(part=part):
                self.assertGreater(self.parts[part]["mean"], self.parts["chain"]["mean"])
                self.assertGreater(self.parts["chain_ppc_robust"]["mean"], self.parts[part]["mean"])

    def test_each_kind_s_parts_add_up_to_its_chain(self):
        # The parts are the chain's work split into sections (their outputs equal the chain's every step): their
        # means add up to the chain's within 20 %.
        chains = {"chain": CHAIN_PARTS[2:], **{names[0]: names[1:] for names in KIND_PARTS.values() if names[1:]}}
        for chain, names in chains.items():
            with self.subTest(chain=chain):
                parts_mean = sum(self.parts[name]["mean"] for name in names)
                self.assertGreater(self.parts[chain]["mean"], 0.8 * parts_mean)
                self.assertLess(self.parts[chain]["mean"], 1.2 * parts_mean)

    def test_the_second_filter_and_chain_matched_the_task_every_step(self):
        checks = self.report["checks"]
        self.assertTrue(checks["estimator_equals_task_estimator_every_step"])
        self.assertTrue(checks["chain_equals_task_chain_every_step"])
        self.assertTrue(checks["parts_equal_chain_every_step"])
        self.assertTrue(checks["every_kind_fed_the_same_inputs"])

    def test_both_targets_are_stated_with_their_verdicts(self):
        target = self.report["target"]
        self.assertEqual(target["met"], self.parts["chain"]["max"] <= target["chain_max_instructions"])
        self.assertEqual(target["estimator_met"],
                         self.parts["estimator"]["mean"] <= target["estimator_mean_instructions"])


if __name__ == "__main__":
    if len(sys.argv) != 2:
        print("usage: test_fw_cost_json.py <fw_cost.json>", file=sys.stderr)
        sys.exit(2)
    PATH = sys.argv.pop(1)
    unittest.main()
