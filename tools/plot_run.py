#!/usr/bin/python3
"""Plot one funnelfc simulation run.

Usage: /usr/bin/python3 tools/plot_run.py <run_dir> [--out <dir>]

Reads <run_dir>/telemetry.csv and <run_dir>/metrics.json and writes
fig2_states.png, trajectory_3d.png, fig3_funnels.png, fig3_funnels_steady.png (from
5 s on, zoomed to the funnel) and rotors.png into the
output directory (default: <run_dir>), printing one line per written file.
Bad input ends with one line on stderr and exit status 2.
"""

import argparse
import csv
import json
import logging
import math
import operator
import os
import sys

import numpy as np

logging.getLogger("matplotlib").setLevel(logging.ERROR)  # keep its first-run cache notices off stderr
import matplotlib  # noqa: E402  (quietened above)

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (the backend must be chosen first)

EXIT_BAD_INPUT = 2
FIGSIZE_IN = (12, 9)
DPI = 110
CHANNELS = ("x", "y", "z", "roll", "pitch", "yaw")
STATE_COLUMNS = ("x_m", "y_m", "z_m", "roll_rad", "pitch_rad", "yaw_rad")
UNITS = ("m", "m", "m", "rad", "rad", "rad")
ROTORS = (1, 2, 3, 4)
MAX_POINTS = 20000  # longer time series are thinned to this many points per line
STEADY_FROM_S = 5.0  # the zoomed funnel figure starts here, once the funnels are near δ∞
REQUIRED_COLUMNS = (
    ("t_s",)
    + STATE_COLUMNS
    + tuple(f"{c}_ref" for c in CHANNELS)
    + tuple(f"e_{c}" for c in CHANNELS)
    + tuple(f"delta_{c}" for c in CHANNELS)
    + tuple(f"omega{i}" for i in ROTORS)
    + tuple(f"rho{i}" for i in ROTORS)
)


class InputError(Exception):
    """A problem with an input or output file, reported as one line on stderr."""

    def __init__(self, path, problem, expected):
        super().__init__(f"{path}: {problem} ({expected})")


class ArgumentParser(argparse.ArgumentParser):
    """Argument parser whose usage errors are a single line, like input errors."""

    def error(self, message):
        """Report a command-line error on one line and exit with status 2."""
        self.exit(EXIT_BAD_INPUT, f"plot_run: {message} (usage: plot_run.py <run_dir> [--out <dir>])\n")


def read_telemetry(path):
    """Return the required telemetry columns of a CSV file as a dict of float arrays."""
    try:
        with open(path, newline="", encoding="utf-8-sig") as f:
            reader = csv.reader(f)
            header = next(reader, None)
            if header is None:
                raise InputError(path, "file is empty", "expected a header row and at least one data row")
            header = [name.strip() for name in header]
            missing = [name for name in REQUIRED_COLUMNS if name not in header]
            if missing:
                raise InputError(path, f"header lacks column(s) {', '.join(missing)}",
                                 f"required: {', '.join(REQUIRED_COLUMNS)}")
            duplicated = sorted({name for name in REQUIRED_COLUMNS if header.count(name) > 1})
            if duplicated:
                raise InputError(path, f"header repeats column(s) {', '.join(duplicated)}",
                                 "expected each column once")
            pick = operator.itemgetter(*(header.index(name) for name in REQUIRED_COLUMNS))
            picked, line_numbers = [], []
            for row in reader:
                if not row:
                    continue
                if len(row) != len(header):
                    raise InputError(path, f"line {reader.line_num} has {len(row)} cells",
                                     f"expected {len(header)}, one per header column")
                picked.append(pick(row))
                line_numbers.append(reader.line_num)
    except OSError as exc:
        raise InputError(path, f"cannot read file: {exc.strerror or exc}",
                         "expected a readable telemetry CSV") from None
    except UnicodeDecodeError:
        raise InputError(path, "file is not UTF-8 text", "expected a telemetry CSV") from None
    except csv.Error as exc:
        raise InputError(path, f"malformed CSV: {exc}", "expected comma-separated numbers") from None
    if not picked:
        raise InputError(path, "no data rows after the header", "expected at least one data row")
    return {name: to_floats(path, name, cells, line_numbers)
            for name, cells in zip(REQUIRED_COLUMNS, zip(*picked))}


def to_floats(path, name, cells, line_numbers):
    """Convert one column of CSV cells to a float array, naming the first bad cell."""
    try:
        return np.fromiter(map(float, cells), dtype=np.float64, count=len(cells))
    except ValueError:
        cell, line = next((c, n) for c, n in zip(cells, line_numbers) if not is_float(c))
        raise InputError(path, f"line {line}, column {name}: {cell!r} is not a number",
                         "expected a decimal number, nan or inf") from None


def is_float(text):
    """Tell whether a CSV cell parses as a float."""
    try:
        float(text)
    except ValueError:
        return False
    return True


def read_metrics(path):
    """Return (scenario, fault onset in s or None, {channel: max funnel ratio}) from metrics.json."""
    try:
        with open(path, encoding="utf-8") as f:
            metrics = json.load(f)
    except OSError as exc:
        raise InputError(path, f"cannot read file: {exc.strerror or exc}",
                         "expected a readable metrics JSON file") from None
    except UnicodeDecodeError:
        raise InputError(path, "file is not UTF-8 text", "expected a JSON object") from None
    except json.JSONDecodeError as exc:
        raise InputError(path, f"not valid JSON: {exc.msg} at line {exc.lineno} column {exc.colno}",
                         "expected a JSON object") from None
    if not isinstance(metrics, dict):
        raise InputError(path, f"top level is a JSON {type(metrics).__name__}", "expected a JSON object")
    scenario = metrics.get("scenario")
    if not isinstance(scenario, str):
        raise InputError(path, f"scenario is {json.dumps(scenario)}", "expected a string")
    onset = metrics.get("fault_onset_s")
    if onset is not None and not is_finite_number(onset):
        raise InputError(path, f"fault_onset_s is {json.dumps(onset)}", "expected a finite number or null")
    channels = metrics.get("channels")
    ratios = {}
    if isinstance(channels, dict):
        for name in CHANNELS:
            entry = channels.get(name)
            if isinstance(entry, dict) and is_finite_number(entry.get("max_funnel_ratio")):
                ratios[name] = entry["max_funnel_ratio"]
    return scenario, onset, ratios


def is_finite_number(value):
    """Tell whether a decoded JSON value is a finite number (booleans are not numbers)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return False
    try:
        return math.isfinite(value)
    except OverflowError:
        return False


def plot_series(ax, t, y, **style):
    """Plot y against t; past MAX_POINTS samples, draw each bucket's minimum and maximum so no peak is lost."""
    if len(t) > MAX_POINTS:
        starts = np.linspace(0, len(t), MAX_POINTS // 2, endpoint=False).astype(int)
        ends = np.append(starts[1:], len(t)) - 1
        low, high = np.fmin.reduceat(y, starts), np.fmax.reduceat(y, starts)
        t, y = np.column_stack((t[starts], t[ends])).ravel(), np.column_stack((low, high)).ravel()
    ax.plot(t, y, **style)


def mark_fault(ax, onset):
    """Draw the fault onset as a labelled vertical dotted line, if there is one."""
    if onset is not None:
        ax.axvline(onset, color="tab:gray", linestyle=":", linewidth=1.5, label=f"fault onset ({onset:g} s)")


def finish(fig, title, path):
    """Title, lay out, save and close a figure, then print the written path."""
    fig.suptitle(title)
    fig.tight_layout()
    try:
        fig.savefig(path, dpi=DPI)
    except OSError as exc:
        raise InputError(path, f"cannot write file: {exc.strerror or exc}",
                         "expected a writable output directory") from None
    finally:
        plt.close(fig)
    print(f"plot_run: wrote {path}")


def plot_states(data, scenario, onset, path):
    """Fig. 2: each position and attitude state against its reference."""
    fig, axes = plt.subplots(3, 2, figsize=FIGSIZE_IN, sharex=True)
    t = data["t_s"]
    for ax, channel, column, unit in zip(axes.T.flat, CHANNELS, STATE_COLUMNS, UNITS):
        plot_series(ax, t, data[column], color="tab:blue", linewidth=1.2, label="actual")
        plot_series(ax, t, data[f"{channel}_ref"], color="black", linestyle="--", linewidth=1.0,
                    label="reference")
        mark_fault(ax, onset)
        ax.set_ylabel(f"{channel} [{unit}]")
        ax.grid(True)
        ax.legend(loc="best", fontsize="small")
    for ax in axes[-1]:
        ax.set_xlabel("time [s]")
    finish(fig, f"{scenario}: states and references", path)


def plot_trajectory(data, scenario, onset, path):
    """The 3D flight path against the reference path."""
    fig = plt.figure(figsize=FIGSIZE_IN)
    ax = fig.add_subplot(projection="3d")
    ax.plot(data["x_m"], data["y_m"], data["z_m"], color="tab:blue", linewidth=1.2, label="actual")
    ax.plot(data["x_ref"], data["y_ref"], data["z_ref"], color="black", linestyle="--", linewidth=1.0,
            label="reference")
    if onset is not None:
        i = min(int(np.searchsorted(data["t_s"], onset)), len(data["t_s"]) - 1)
        ax.scatter([data["x_m"][i]], [data["y_m"][i]], [data["z_m"][i]], color="tab:red", marker="o", s=40,
                   label=f"fault onset ({onset:g} s)")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.legend(loc="best")
    finish(fig, f"{scenario}: 3D trajectory", path)


def plot_funnels(data, scenario, onset, ratios, path, start_s=None):
    """Fig. 3: each tracking error inside its funnel boundary; from start_s on, if given, zoomed to the funnel."""
    fig, axes = plt.subplots(3, 2, figsize=FIGSIZE_IN, sharex=True)
    keep = data["t_s"] >= start_s if start_s is not None else np.ones(len(data["t_s"]), dtype=bool)
    t = data["t_s"][keep]
    for ax, channel, unit in zip(axes.T.flat, CHANNELS, UNITS):
        delta = data[f"delta_{channel}"][keep]
        plot_series(ax, t, data[f"e_{channel}"][keep], color="tab:red", linewidth=1.2, label=f"e_{channel}")
        plot_series(ax, t, delta, color="tab:blue", linestyle="--", linewidth=1.0, label="±δ")
        plot_series(ax, t, -delta, color="tab:blue", linestyle="--", linewidth=1.0)
        if start_s is not None and len(delta) > 0 and np.isfinite(np.nanmax(delta)):
            ax.set_ylim(-1.15 * np.nanmax(delta), 1.15 * np.nanmax(delta))
        mark_fault(ax, onset)
        if channel in ratios:
            ax.set_title(f"{channel}: max |e/δ| = {ratios[channel]:.3g}", fontsize="medium")
        ax.set_ylabel(f"e_{channel} [{unit}]")
        ax.grid(True)
        ax.legend(loc="best", fontsize="small")
    for ax in axes[-1]:
        ax.set_xlabel("time [s]")
    window = f" from {start_s:g} s" if start_s is not None else ""
    finish(fig, f"{scenario}: tracking errors and funnels{window}", path)


def plot_rotors(data, scenario, onset, path):
    """Rotor speeds and true rotor efficiencies against time."""
    fig, (ax_speed, ax_rho) = plt.subplots(2, 1, figsize=FIGSIZE_IN, sharex=True)
    t = data["t_s"]
    for i in ROTORS:
        plot_series(ax_speed, t, data[f"omega{i}"], linewidth=1.2, label=f"ω{i}")
        plot_series(ax_rho, t, data[f"rho{i}"], linewidth=1.2, label=f"ρ{i}")
    for ax, label in ((ax_speed, "rotor speed ω [rad/s]"), (ax_rho, "efficiency ρ [-]")):
        mark_fault(ax, onset)
        ax.set_ylabel(label)
        ax.grid(True)
        ax.legend(loc="best", fontsize="small")
    ax_rho.set_xlabel("time [s]")
    finish(fig, f"{scenario}: rotor speeds and efficiencies", path)


def main(argv=None):
    """Read one run directory and write its figures; return the exit status."""
    parser = ArgumentParser(prog="plot_run", description="Plot a funnelfc run (telemetry.csv, metrics.json).")
    parser.add_argument("run_dir", help="directory holding telemetry.csv and metrics.json")
    parser.add_argument("--out", help="directory for the PNG files (default: run_dir)")
    args = parser.parse_args(argv)
    out_dir = args.out or args.run_dir
    try:
        if not os.path.isdir(args.run_dir):
            raise InputError(args.run_dir, "no such directory", "expected a run directory")
        data = read_telemetry(os.path.join(args.run_dir, "telemetry.csv"))
        scenario, onset, ratios = read_metrics(os.path.join(args.run_dir, "metrics.json"))
        try:
            os.makedirs(out_dir, exist_ok=True)
        except OSError as exc:
            raise InputError(out_dir, f"cannot create directory: {exc.strerror or exc}",
                             "expected a writable output directory") from None
        plot_states(data, scenario, onset, os.path.join(out_dir, "fig2_states.png"))
        plot_trajectory(data, scenario, onset, os.path.join(out_dir, "trajectory_3d.png"))
        plot_funnels(data, scenario, onset, ratios, os.path.join(out_dir, "fig3_funnels.png"))
        plot_funnels(data, scenario, onset, ratios, os.path.join(out_dir, "fig3_funnels_steady.png"),
                     start_s=STEADY_FROM_S)
        plot_rotors(data, scenario, onset, os.path.join(out_dir, "rotors.png"))
    except InputError as exc:
        print(f"plot_run: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    return 0


if __name__ == "__main__":
    sys.exit(main())
