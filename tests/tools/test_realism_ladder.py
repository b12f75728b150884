#!/usr/bin/python3
"""Tests for tools/realism_ladder.sh, tools/ladder_table.py and tools/plot_estimation.py on real runs.

FUNNEL_SIM names the funnel-sim binary (ctest sets it); the ladder flies with it instead of building.
"""

import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import unittest

ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
LADDER = os.path.join(ROOT, "tools", "realism_ladder.sh")
TABLE = os.path.join(ROOT, "tools", "ladder_table.py")
PLOT = os.path.join(ROOT, "tools", "plot_estimation.py")
SCENARIOS = os.path.join(ROOT, "sim_host", "scenarios")
FUNNEL_SIM = os.environ.get("FUNNEL_SIM", os.path.join(ROOT, "build", "host", "sim_host", "funnel-sim"))
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
TIMEOUT_S = 600
# The steps of each table of ladder.md, in order.
LADDER_STEPS = [str(i) for i in range(7)]
SETTINGS_STEPS = ["5", "5a", "5b", "5c"]
MISMATCH_STEPS = ["5", "5 at 10 %"]
# Columns of a row that hold a number on every run; the estimate columns hold one on estimator runs.
NUMBER_COLUMNS = (2, 3, 5, 10)
ESTIMATE_COLUMNS = (7, 8, 9)
NUMBER = re.compile(r"^-?\d+(\.\d+)?(e-?\d+)?$")


def run(*args, env=None):
    """Run a command and return the completed process."""
    return subprocess.run(list(args), capture_output=True, text=True, timeout=TIMEOUT_S, env=env)


def fly(scenario, out, *options):
    """Fly one scenario file with funnel-sim into out; return its metrics."""
    result = run(FUNNEL_SIM, "--scenario", os.path.join(SCENARIOS, scenario), "--out", out, "--no-ulog",
                 *options)
    if result.returncode != 0:
        raise AssertionError(f"funnel-sim {scenario}: exit {result.returncode}: {result.stderr}")
    with open(os.path.join(out, "metrics.json"), encoding="utf-8") as f:
        return json.load(f)


def tables(markdown):
    """The rows of each markdown table, as lists of cells, in order."""
    found, rows = [], None
    for line in markdown.splitlines():
        if line.startswith("|"):
            if rows is None:
                rows = []
                found.append(rows)
            cells = [c.strip() for c in re.split(r"(?<!\\)\|", line.strip())[1:-1]]
            rows.append(cells)
        else:
            rows = None
    return [rows[2:] for rows in found]  # without the header and the separator


class RealismLadderTest(unittest.TestCase):
    """The ladder flown once, into a temporary folder, and the plot of the realistic run."""

    @classmethod
    def setUpClass(cls):
        """Fly the ladder and the realistic scenario (with its telemetry) once for all tests."""
        cls._tmp = tempfile.TemporaryDirectory()
        cls.ladder_dir = os.path.join(cls._tmp.name, "ladder")
        env = dict(os.environ, FUNNEL_SIM=FUNNEL_SIM)
        cls.ladder = run("bash", LADDER, cls.ladder_dir, env=env)
        cls.realistic_dir = os.path.join(cls._tmp.name, "realistic")
        cls.realistic = fly("paper_realistic.toml", cls.realistic_dir)

    @classmethod
    def tearDownClass(cls):
        cls._tmp.cleanup()

    def ladder_md(self):
        """The text of ladder.md, once the ladder has succeeded."""
        self.assertEqual(self.ladder.returncode, 0, self.ladder.stderr)
        with open(os.path.join(self.ladder_dir, "ladder.md"), encoding="utf-8") as f:
            return f.read()

    def assert_one_line_failure(self, result, prefix, *words):
        """A command failed with status 2 and a single stderr line naming the problem."""
        self.assertEqual(result.returncode, 2, result.stdout + result.stderr)
        lines = result.stderr.splitlines()
        self.assertEqual(len(lines), 1, result.stderr)
        self.assertTrue(lines[0].startswith(prefix), lines[0])
        for word in words:
            self.assertIn(word, lines[0])

    def test_ladder_md_has_one_row_per_step_with_numbers(self):
        found = tables(self.ladder_md())
        self.assertEqual([[r[0] for r in t] for t in found], [LADDER_STEPS, LADDER_STEPS, SETTINGS_STEPS, MISMATCH_STEPS])
        for table in found:
            for cells in table:
                self.assertEqual(len(cells), 13, cells)
                for c in NUMBER_COLUMNS:
                    self.assertRegex(cells[c], NUMBER, cells)
                self.assertRegex(cells[4].split(" (")[0], NUMBER, cells)  # max |e/δ| (channel)
                self.assertTrue(all(NUMBER.match(v) for v in cells[11].split(" / ")), cells)
                estimator = not cells[1].startswith("ideal")
                for c in ESTIMATE_COLUMNS:
                    if estimator:
                        self.assertRegex(cells[c], NUMBER, cells)
                    else:
                        self.assertTrue(cells[c].startswith("–"), cells)

    def test_the_table_is_printed_and_names_the_command_that_made_it(self):
        text = self.ladder_md()
        self.assertIn(f"`bash tools/realism_ladder.sh {self.ladder_dir}`", text)
        self.assertIn(text.strip(), self.ladder.stdout)
        self.assertFalse(os.path.exists(os.path.join(self.ladder_dir, "ladder.md.partial")))

    def test_every_scenario_of_the_ladder_is_flown_into_its_own_folder(self):
        self.ladder_md()
        stems = run(sys.executable, TABLE, "--list").stdout.split()
        self.assertEqual(len(stems), 17)
        for stem in stems:
            self.assertTrue(os.path.isfile(os.path.join(SCENARIOS, "realism", f"{stem}.toml")), stem)
            self.assertEqual(sorted(os.listdir(os.path.join(self.ladder_dir, stem))), ["metrics.json"], stem)

    def test_the_ladder_starts_at_the_paper_run_and_its_vehicle_step_5_is_the_realistic_scenario(self):
        # Each fact has one home: the ladder's files must fly what paper.toml and paper_realistic.toml fly.
        self.ladder_md()

        def hash_of(stem):
            with open(os.path.join(self.ladder_dir, stem, "metrics.json"), encoding="utf-8") as f:
                return json.load(f)["control_output_hash"]

        paper = fly("paper.toml", os.path.join(self._tmp.name, "paper"), "--no-csv")
        self.assertEqual(hash_of("paper_0_ideal"), paper["control_output_hash"])
        self.assertEqual(hash_of("vehicle_5_mismatch"), self.realistic["control_output_hash"])

    def test_the_ladder_refuses_a_second_argument(self):
        result = run("bash", LADDER, "a", "b", env=dict(os.environ, FUNNEL_SIM=FUNNEL_SIM))
        self.assert_one_line_failure(result, "realism_ladder: ", "at most one argument")

    def test_the_table_refuses_a_folder_that_lacks_a_run_and_writes_nothing(self):
        partial = os.path.join(self._tmp.name, "partial_ladder")
        shutil.copytree(os.path.join(self.ladder_dir, "paper_0_ideal"), os.path.join(partial, "paper_0_ideal"))
        result = run(sys.executable, TABLE, partial)
        self.assert_one_line_failure(result, "ladder_table: ", "paper_1_imu", "metrics.json")
        self.assertEqual(os.listdir(partial), ["paper_0_ideal"])

    def test_plot_estimation_writes_a_png_for_the_realistic_run(self):
        result = run(sys.executable, PLOT, self.realistic_dir)
        self.assertEqual(result.returncode, 0, result.stderr)
        path = os.path.join(self.realistic_dir, "estimation.png")
        self.assertEqual(result.stdout, f"plot_estimation: wrote {path}\n")
        with open(path, "rb") as f:
            data = f.read()
        self.assertGreater(len(data), 10000)
        self.assertTrue(data.startswith(PNG_SIGNATURE))
        self.assertFalse(os.path.exists(path + ".partial"))

    def test_plot_estimation_refuses_a_folder_without_telemetry(self):
        # The ladder's runs keep metrics.json only.
        folder = os.path.join(self.ladder_dir, "vehicle_5_mismatch")
        self.ladder_md()
        result = run(sys.executable, PLOT, folder)
        self.assert_one_line_failure(result, "plot_estimation: ", "telemetry.csv")
        self.assertEqual(os.listdir(folder), ["metrics.json"])

    def test_plot_estimation_refuses_a_run_on_the_true_state(self):
        folder = os.path.join(self._tmp.name, "truth")
        fly("paper.toml", folder, "--duration", "1")
        result = run(sys.executable, PLOT, folder)
        self.assert_one_line_failure(result, "plot_estimation: ", "estimation", "true state")
        self.assertNotIn("estimation.png", os.listdir(folder))


if __name__ == "__main__":
    unittest.main()
