#!/usr/bin/python3
"""Tests for tools/plot_run.py: figures from a synthetic run, and clean failures on bad input."""

import json
import math
import os
import subprocess
import sys
import tempfile
import unittest

TOOL = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tools", "plot_run.py"))
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
FIGURES = ("fig2_states.png", "trajectory_3d.png", "fig3_funnels.png", "fig3_funnels_steady.png", "rotors.png")
HEADER = (
    "t_s,mode,x_m,y_m,z_m,roll_rad,pitch_rad,yaw_rad,x_ref,y_ref,z_ref,roll_ref,pitch_ref,yaw_ref,"
    "e_x,e_y,e_z,e_roll,e_pitch,e_yaw,delta_x,delta_y,delta_z,delta_roll,delta_pitch,delta_yaw,"
    "xi_x,xi_y,xi_z,xi_roll,xi_pitch,xi_yaw,s_x,s_y,s_z,s_roll,s_pitch,s_yaw,u1x,u1y,u1z,"
    "thrust_n,torque_roll_nm,torque_pitch_nm,torque_yaw_nm,omega1,omega2,omega3,omega4,"
    "motor1,motor2,motor3,motor4,rho1,rho2,rho3,rho4,funnel_events,funnel_event,saturated"
).split(",")
CHANNELS = ("x", "y", "z", "roll", "pitch", "yaw")
STATES = ("x_m", "y_m", "z_m", "roll_rad", "pitch_rad", "yaw_rad")


def synthetic_row(t, fault_onset_s):
    """One telemetry row at time t: a helix reference, a lagging state and a shrinking funnel."""
    row = dict.fromkeys(HEADER, 0.0)
    row["t_s"] = t
    row["mode"] = 2
    refs = (math.cos(t), math.sin(t), 1.0 + 0.2 * t, 0.0, 0.0, 0.1 * t)
    faulty = fault_onset_s is not None and t >= fault_onset_s
    for channel, state, ref in zip(CHANNELS, STATES, refs):
        error = 0.3 * math.exp(-t) * math.cos(3.0 * t) + (0.05 * math.sin(5.0 * t) if faulty else 0.0)
        delta = 0.1 + 0.5 * math.exp(-2.0 * t)
        row[f"{channel}_ref"] = ref
        row[state] = ref + error
        row[f"e_{channel}"] = error
        row[f"delta_{channel}"] = delta
        row[f"xi_{channel}"] = error / delta
    for i in range(1, 5):
        rho = 0.6 if faulty and i == 1 else 1.0
        row[f"rho{i}"] = rho
        row[f"omega{i}"] = 700.0 / math.sqrt(rho) + 10.0 * math.sin(t + i)
        row[f"motor{i}"] = row[f"omega{i}"] / 1400.0
    row["thrust_n"] = 9.81
    return row


def write_run(run_dir, rows=300, fault_onset_s=1.0, scenario="rotor1_loss_40pct"):
    """Write a consistent synthetic telemetry.csv and metrics.json into run_dir."""
    os.makedirs(run_dir, exist_ok=True)
    with open(os.path.join(run_dir, "telemetry.csv"), "w", encoding="utf-8") as f:
        f.write(",".join(HEADER) + "\n")
        for k in range(rows):
            row = synthetic_row(0.01 * k, fault_onset_s)
            f.write(",".join(repr(row[name]) if isinstance(row[name], float) else str(row[name])
                             for name in HEADER) + "\n")
    metrics = {
        "scenario": scenario,
        "fault_onset_s": fault_onset_s,
        "channels": {c: {"max_funnel_ratio": 0.5} for c in CHANNELS},
    }
    with open(os.path.join(run_dir, "metrics.json"), "w", encoding="utf-8") as f:
        json.dump(metrics, f)


def run_tool(*args):
    """Run the tool with the system interpreter and return the completed process."""
    return subprocess.run([sys.executable, TOOL, *args], capture_output=True, text=True, timeout=120)


class PlotRunTest(unittest.TestCase):
    """End-to-end checks of the plotting tool."""

    def setUp(self):
        """Create a fresh run directory holding a valid synthetic run."""
        self._tmp = tempfile.TemporaryDirectory()
        self.addCleanup(self._tmp.cleanup)
        self.run_dir = os.path.join(self._tmp.name, "run")
        write_run(self.run_dir)
        self.csv_path = os.path.join(self.run_dir, "telemetry.csv")
        self.json_path = os.path.join(self.run_dir, "metrics.json")

    def assert_figures_written(self, result, out_dir):
        """The tool succeeded, reported each figure, and each figure is a non-empty PNG."""
        self.assertEqual(result.returncode, 0, result.stderr)
        self.assertEqual(result.stderr, "")
        self.assertEqual(len(result.stdout.splitlines()), len(FIGURES), result.stdout)
        for name in FIGURES:
            path = os.path.join(out_dir, name)
            self.assertIn(path, result.stdout)
            with open(path, "rb") as f:
                data = f.read()
            self.assertGreater(len(data), 1000, name)
            self.assertTrue(data.startswith(PNG_SIGNATURE), name)

    def assert_bad_input(self, result, *words):
        """The tool failed with status 2 and a single stderr line naming the problem."""
        self.assertEqual(result.returncode, 2, result.stderr)
        lines = result.stderr.splitlines()
        self.assertEqual(len(lines), 1, result.stderr)
        self.assertTrue(lines[0].startswith("plot_run: "), lines[0])
        self.assertNotIn("Traceback", result.stderr)
        for word in words:
            self.assertIn(word, lines[0])
        self.assertFalse(any(os.path.exists(os.path.join(self.run_dir, n)) for n in FIGURES))

    def rewrite_csv(self, edit):
        """Replace telemetry.csv with edit(list of its lines)."""
        with open(self.csv_path, encoding="utf-8") as f:
            lines = f.read().splitlines()
        with open(self.csv_path, "w", encoding="utf-8") as f:
            f.write("".join(line + "\n" for line in edit(lines)))

    def set_cell(self, line_index, column, value):
        """Replace one cell of telemetry.csv (line_index 0 is the header)."""
        def edit(lines):
            cells = lines[line_index].split(",")
            cells[HEADER.index(column)] = value
            return lines[:line_index] + [",".join(cells)] + lines[line_index + 1:]

        self.rewrite_csv(edit)

    def test_writes_all_figures(self):
        """A valid run with a fault onset yields all four PNGs in the run directory."""
        self.assert_figures_written(run_tool(self.run_dir), self.run_dir)

    def test_out_directory(self):
        """--out puts the figures in another (new) directory."""
        out_dir = os.path.join(self._tmp.name, "figures")
        self.assert_figures_written(run_tool(self.run_dir, "--out", out_dir), out_dir)

    def test_null_fault_onset(self):
        """fault_onset_s null means a run without a fault line."""
        write_run(self.run_dir, fault_onset_s=None, scenario="nominal_hover")
        self.assert_figures_written(run_tool(self.run_dir), self.run_dir)

    def test_nan_cells_allowed(self):
        """nan is a valid cell value."""
        self.set_cell(5, "e_y", "nan")
        self.assert_figures_written(run_tool(self.run_dir), self.run_dir)

    def test_missing_run_dir(self):
        """A run directory that does not exist."""
        missing = os.path.join(self._tmp.name, "nope")
        self.assert_bad_input(run_tool(missing), missing, "no such directory")

    def test_missing_csv(self):
        """A run directory without telemetry.csv."""
        os.remove(self.csv_path)
        self.assert_bad_input(run_tool(self.run_dir), "telemetry.csv", "cannot read")

    def test_empty_csv(self):
        """An empty telemetry.csv."""
        open(self.csv_path, "w", encoding="utf-8").close()
        self.assert_bad_input(run_tool(self.run_dir), "telemetry.csv", "empty")

    def test_header_only_csv(self):
        """A telemetry.csv with a header and no data."""
        self.rewrite_csv(lambda lines: lines[:1])
        self.assert_bad_input(run_tool(self.run_dir), "telemetry.csv", "no data rows")

    def test_header_missing_column(self):
        """A header without delta_x."""
        column = HEADER.index("delta_x")
        self.rewrite_csv(lambda lines: [",".join(c for i, c in enumerate(line.split(",")) if i != column)
                                        for line in lines])
        self.assert_bad_input(run_tool(self.run_dir), "telemetry.csv", "delta_x")

    def test_non_numeric_cell(self):
        """A cell abc in a required column."""
        self.set_cell(10, "e_x", "abc")
        self.assert_bad_input(run_tool(self.run_dir), "telemetry.csv", "line 11", "e_x", "'abc'")

    def test_short_row(self):
        """A data row with fewer cells than the header."""
        self.rewrite_csv(lambda lines: lines[:20] + [lines[20].rsplit(",", 3)[0]] + lines[21:])
        self.assert_bad_input(run_tool(self.run_dir), "telemetry.csv", "line 21", f"expected {len(HEADER)}")

    def test_invalid_json(self):
        """A metrics.json that is not JSON."""
        with open(self.json_path, "w", encoding="utf-8") as f:
            f.write('{"scenario": "x", ')
        self.assert_bad_input(run_tool(self.run_dir), "metrics.json", "not valid JSON")

    def test_bad_fault_onset(self):
        """A fault_onset_s that is neither a number nor null."""
        with open(self.json_path, "w", encoding="utf-8") as f:
            json.dump({"scenario": "x", "fault_onset_s": "soon"}, f)
        self.assert_bad_input(run_tool(self.run_dir), "metrics.json", "fault_onset_s")


if __name__ == "__main__":
    unittest.main()
