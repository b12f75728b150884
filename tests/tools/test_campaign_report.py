#!/usr/bin/python3
"""Tests for tools/campaign_report.py: the report and figures of a synthetic campaign, and clean failures."""

import csv
import json
import os
import subprocess
import sys
import tempfile
import unittest

TOOL = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tools",
                                     "campaign_report.py"))
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
COLUMNS = ["run", "controller", "seed", "status", "reason"] + [f"faults[0].efficiency[{i}]" for i in range(4)] + [
    "feasible", "infeasible_reason", "contained", "max_funnel_ratio", "funnel_events", "post_fault_rms_m",
    "position_max_error_after_fault_m", "recovery_time_s", "chattering", "saturated_time_s", "failsafe",
    "lost", "control_output_hash"]
KINDS = ("ppc_nftsmc", "nftsmc")


def block(contained, runs):
    pct = {"p50": 0.01, "p95": 0.02, "p99": 0.03, "max": 0.04, "n": runs}
    return {"containment": {"contained": contained, "runs": runs, "rate": contained / runs, "lower95": 0.1,
                            "upper95": 0.9},
            "post_fault_rms_m": pct, "max_funnel_ratio": pct, "recovery_time_s": dict(pct, p95=None),
            "chattering": pct, "saturated_time_s": pct, "failed": 0, "lost": 3}


def write_campaign(folder, runs=8):
    with open(os.path.join(folder, "runs.csv"), "w", newline="", encoding="utf-8") as f:
        w = csv.writer(f)
        w.writerow(COLUMNS)
        for run in range(runs):
            for kind in KINDS:
                eff = [0.6 + 0.05 * run, 1.0, 1.0, 1.0]
                contained = "1" if run % 2 == 0 else "0"
                w.writerow([run, kind, 1000 + run, "ok", ""] + eff + [
                    "1", "", contained, 0.3 + 0.05 * run, 0, 0.01 * (run + 1), 0.05, "", 12.5, 0.2 * run,
                    "0", "0", "00000000deadbeef"])
    summary = {"campaign": "synthetic", "runs": runs, "seed": 7, "default_controller": "ppc_nftsmc",
               "controller_order": list(KINDS), "controllers": {}}
    summary["lost_rms_m"] = 0.5
    for kind in KINDS:
        other = [k for k in KINDS if k != kind][0]
        kept = {"lost_where_kept": {other: 2 if kind == KINDS[0] else 1}}
        summary["controllers"][kind] = {
            "all": dict(block(runs // 2, runs), **kept), "feasible": dict(block(runs // 2, runs), **kept),
            "failing_runs": [{"run": r, "feasible": True, "command": f"funnel-campaign --only {r} --controller {kind}"}
                             for r in range(1, runs, 2)]}
    with open(os.path.join(folder, "summary.json"), "w", encoding="utf-8") as f:
        json.dump(summary, f)


def run_tool(folder):
    return subprocess.run([sys.executable, TOOL, folder], capture_output=True, text=True, timeout=120, check=False)


class CampaignReport(unittest.TestCase):
    def test_writes_the_report_and_both_figures(self):
        with tempfile.TemporaryDirectory() as d:
            write_campaign(d)
            r = run_tool(d)
            self.assertEqual(r.returncode, 0, r.stderr)
            with open(os.path.join(d, "report.md"), encoding="utf-8") as f:
                text = f.read()
            self.assertIn("4 / 8 = 50.0 %", text)  # containment with its interval, per controller
            self.assertIn("`nftsmc`", text)
            self.assertIn("funnel-campaign --only 3 --controller ppc_nftsmc", text)  # failing runs, re-fly commands
            self.assertIn("10 / 20 / 30 / 40", text)  # post-fault RMS percentiles in mm
            self.assertIn("| 3 | 0 |", text)  # lost, failed
            self.assertIn("above 0.5 m", text)
            self.assertIn("| `ppc_nftsmc` |  | 2 |", text)  # lost by the row where the column keeps the vehicle
            self.assertIn("| `nftsmc` | 1 |  |", text)
            for name in ("cdf.png", "severity.png"):
                with open(os.path.join(d, name), "rb") as f:
                    self.assertEqual(f.read(8), PNG_SIGNATURE, name)
            self.assertFalse([n for n in os.listdir(d) if n.endswith(".partial")])

    def test_a_missing_folder_is_one_line_and_exit_2(self):
        r = run_tool("/nonexistent/campaign")
        self.assertEqual(r.returncode, 2)
        self.assertEqual(len(r.stderr.strip().splitlines()), 1, r.stderr)
        self.assertIn("not a folder", r.stderr)

    def test_a_corrupt_summary_is_refused_and_nothing_is_written(self):
        with tempfile.TemporaryDirectory() as d:
            write_campaign(d)
            with open(os.path.join(d, "summary.json"), "w", encoding="utf-8") as f:
                f.write('{"controllers": {')  # torn
            r = run_tool(d)
            self.assertEqual(r.returncode, 2)
            self.assertEqual(len(r.stderr.strip().splitlines()), 1, r.stderr)
            self.assertIn("summary.json: not JSON", r.stderr)
            self.assertFalse(os.path.exists(os.path.join(d, "report.md")))

    def test_a_runs_file_without_its_columns_or_with_a_bad_number_is_refused(self):
        with tempfile.TemporaryDirectory() as d:
            write_campaign(d)
            with open(os.path.join(d, "runs.csv"), "w", encoding="utf-8") as f:
                f.write("run,controller\n0,ppc_nftsmc\n")
            r = run_tool(d)
            self.assertEqual(r.returncode, 2)
            self.assertIn("missing columns", r.stderr)
            write_campaign(d)
            path = os.path.join(d, "runs.csv")
            with open(path, encoding="utf-8") as f:
                text = f.read()
            with open(path, "w", encoding="utf-8") as f:
                f.write(text.replace(",12.5,", ",twelve,", 1).replace("0.01,", "NaNx,", 1))
            r = run_tool(d)
            self.assertEqual(r.returncode, 2)
            self.assertEqual(len(r.stderr.strip().splitlines()), 1, r.stderr)
            self.assertFalse(os.path.exists(os.path.join(d, "cdf.png")))


if __name__ == "__main__":
    unittest.main()
