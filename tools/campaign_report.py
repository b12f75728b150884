#!/usr/bin/python3
"""Write the report of a funnel-campaign folder: report.md with its figures.

Usage: /usr/bin/python3 tools/campaign_report.py <campaign_dir>

Reads <campaign_dir>/runs.csv and <campaign_dir>/summary.json (funnel-campaign's merge writes both) and writes
  report.md            per controller: containment with its Clopper-Pearson 95 % interval and the percentiles of
                       summary.json, over the feasible draws and over all; the failing runs with their commands;
  cdf.png              CDFs side by side (post-fault RMS, max |e/delta| on x, y, z, yaw, saturated time);
  severity.png         containment against fault severity (the weakest rotor's efficiency), feasible draws.
Every file is written beside as <name>.partial and renamed into place. Bad input ends with one line on stderr and
exit status 2.
"""

import argparse
import csv
import json
import logging
import math
import os
import sys

logging.getLogger("matplotlib").setLevel(logging.ERROR)  # keep its first-run cache notices off stderr
import matplotlib  # noqa: E402  (quietened above)

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (the backend must be chosen first)

EXIT_BAD_INPUT = 2
EFFICIENCY_COLUMNS = [f"faults[0].efficiency[{i}]" for i in range(4)]
SEVERITY_BINS = [(0.6, 0.7), (0.7, 0.8), (0.8, 0.9), (0.9, 1.0001)]
FAILING_RUNS_LISTED = 20  # per controller; summary.json holds them all


def fail(message):
    print(f"campaign_report: {message}", file=sys.stderr)
    sys.exit(EXIT_BAD_INPUT)


def number(text):
    """A runs.csv cell as a float; empty (not defined) is NaN."""
    if text == "":
        return math.nan
    return float(text)


def read_rows(path):
    try:
        with open(path, newline="", encoding="utf-8") as f:
            rows = list(csv.DictReader(f))
    except OSError as e:
        fail(f"{path}: cannot read ({e.strerror})")
    required = {"run", "controller", "status", "feasible", "contained", "post_fault_rms_m", "max_funnel_ratio",
                "saturated_time_s"}
    if not rows:
        fail(f"{path}: no rows (expected funnel-campaign's runs.csv)")
    missing = required - set(rows[0].keys())
    if missing:
        fail(f"{path}: missing columns {', '.join(sorted(missing))} (expected funnel-campaign's runs.csv)")
    for i, r in enumerate(rows):
        for key in ("post_fault_rms_m", "max_funnel_ratio", "saturated_time_s"):
            try:
                number(r[key])
            except (TypeError, ValueError):
                fail(f"{path}: row {i + 2}, column '{key}': value {r[key]!r} is not a number")
    return rows


def read_summary(path):
    try:
        with open(path, encoding="utf-8") as f:
            s = json.load(f)
    except OSError as e:
        fail(f"{path}: cannot read ({e.strerror})")
    except json.JSONDecodeError as e:
        fail(f"{path}: not JSON ({e.msg} at line {e.lineno})")
    if not isinstance(s, dict) or "controllers" not in s or "controller_order" not in s:
        fail(f"{path}: no 'controllers' or 'controller_order' (expected funnel-campaign's summary.json)")
    return s


def show(v, scale=1.0, digits=3):
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "—"
    return f"{v * scale:.{digits}g}"


def interval(block):
    c = block["containment"]
    return (f"{c['contained']} / {c['runs']} = {100 * c['rate']:.1f} % "
            f"({100 * c['lower95']:.1f}–{100 * c['upper95']:.1f} %)") if c["runs"] else "—"


def write_beside(path, write):
    partial = path + ".partial"
    write(partial)
    os.replace(partial, path)


def cdf(ax, values, label):
    finite = sorted(v for v in values if math.isfinite(v))
    n = len(values)
    if n == 0 or not finite:
        return
    ax.step(finite, [(i + 1) / n for i in range(len(finite))], where="post", label=label)


def figures(rows, order, folder):
    fig, axes = plt.subplots(1, 3, figsize=(16, 4.5))
    for kind in order:
        mine = [r for r in rows if r["controller"] == kind and r["feasible"] == "1"]
        # A run that failed safe flew its window only up to the failsafe (as summary.json ranks it: above all).
        cdf(axes[0], [math.inf if r.get("failsafe") == "1" else number(r["post_fault_rms_m"]) for r in mine], kind)
        cdf(axes[1], [number(r["max_funnel_ratio"]) for r in mine], kind)
        cdf(axes[2], [number(r["saturated_time_s"]) for r in mine], kind)
    axes[0].set_xscale("log")
    axes[0].set_xlabel("post-fault position RMS [m] (log)")
    axes[1].set_xlabel("max |e/δ| over x, y, z, yaw")
    axes[2].set_xlabel("saturated time [s]")
    for ax in axes:
        ax.set_ylabel("fraction of feasible draws")
        ax.grid(True, alpha=0.3)
        ax.legend()
    fig.suptitle("Feasible draws; a run without a value, or one that failed safe (RMS), never reaches 1")
    fig.tight_layout()
    write_beside(os.path.join(folder, "cdf.png"), lambda p: fig.savefig(p, format="png", dpi=90))
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(8, 4.5))
    have_efficiency = all(c in rows[0] for c in EFFICIENCY_COLUMNS)
    centers = [(lo + min(hi, 1.0)) / 2 for lo, hi in SEVERITY_BINS]
    for kind in order:
        rates = []
        for lo, hi in SEVERITY_BINS:
            mine = [r for r in rows if r["controller"] == kind and r["feasible"] == "1" and have_efficiency and
                    lo <= min(number(r[c]) for c in EFFICIENCY_COLUMNS) < hi]
            rates.append(sum(r["contained"] == "1" for r in mine) / len(mine) if mine else math.nan)
        ax.plot(centers, rates, marker="o", label=kind)
    ax.set_xlabel("weakest rotor's efficiency after the fault (bin centre)")
    ax.set_ylabel("contained fraction, feasible draws")
    ax.set_ylim(-0.02, 1.02)
    ax.grid(True, alpha=0.3)
    ax.legend()
    fig.tight_layout()
    write_beside(os.path.join(folder, "severity.png"), lambda p: fig.savefig(p, format="png", dpi=90))
    plt.close(fig)


def lost_where_kept(summary, order, scope):
    """The table of draws a row's controller lost where a column's kept the vehicle (none for a summary without it)."""
    blocks = [summary["controllers"][kind][scope].get("lost_where_kept") for kind in order]
    if len(order) < 2 or any(b is None for b in blocks):
        return []
    lines = [f"Lost where the column's controller keeps the vehicle ({scope} draws; lost = failed safe or a "
             f"post-fault RMS above {summary.get('lost_rms_m', '?')} m):", "",
             "| lost by \\ kept by | " + " | ".join(f"`{k}`" for k in order) + " |",
             "|---" * (len(order) + 1) + "|"]
    for kind, b in zip(order, blocks):
        lines.append(f"| `{kind}` | " + " | ".join("" if k == kind else str(b.get(k, "?")) for k in order) + " |")
    return lines + [""]


def report(summary, order, folder):
    lines = [f"# Campaign {summary.get('campaign', '')}", "",
             f"{summary.get('runs', '?')} draws, master seed {summary.get('seed', '?')}; the vehicle file flies "
             f"`{summary.get('default_controller', '?')}` by default. Contained = completed, no failsafe, no funnel "
             "event on x, y, z or yaw; lost = failed safe, or a post-fault RMS above "
             f"{summary.get('lost_rms_m', '?')} m (docs/campaigns.md).", ""]
    for scope in ("feasible", "all"):
        lines += [f"## Over {'the feasible' if scope == 'feasible' else 'all'} draws", "",
                  "| controller | contained (95 % CI) | post-fault RMS p50 / p95 / p99 / max [mm] | max \\|e/δ\\| p50 / p95 "
                  "| recovery p50 / p95 [s] | chattering p50 [N·m] | saturated p50 / p95 [s] | lost | failed |",
                  "|---|---|---|---|---|---|---|---|---|"]
        for kind in order:
            b = summary["controllers"][kind][scope]
            r, m, rec = b["post_fault_rms_m"], b["max_funnel_ratio"], b["recovery_time_s"]
            ch, sat = b["chattering"], b["saturated_time_s"]
            lines.append(
                f"| `{kind}` | {interval(b)} | {show(r['p50'], 1e3)} / {show(r['p95'], 1e3)} / {show(r['p99'], 1e3)} / "
                f"{show(r['max'], 1e3)} | {show(m['p50'])} / {show(m['p95'])} | {show(rec['p50'])} / "
                f"{show(rec['p95'])} | {show(ch['p50'])} | {show(sat['p50'])} / {show(sat['p95'])} | "
                f"{b.get('lost', '—')} | {b['failed']} |")
        lines.append("")
        lines += lost_where_kept(summary, order, scope)
    lines += ["![CDFs](cdf.png)", "", "![Containment against severity](severity.png)", "", "## Failing runs", ""]
    for kind in order:
        failing = summary["controllers"][kind].get("failing_runs", [])
        lines.append(f"`{kind}`: {len(failing)} runs not contained"
                     f"{f', the first {FAILING_RUNS_LISTED}' if len(failing) > FAILING_RUNS_LISTED else ''}:")
        lines.append("")
        for f in failing[:FAILING_RUNS_LISTED]:
            lines.append(f"- run {f.get('run')} (feasible {f.get('feasible')}): `{f.get('command', '')}`")
        lines.append("")

    def write(path):
        with open(path, "w", encoding="utf-8") as out:
            out.write("\n".join(lines))

    write_beside(os.path.join(folder, "report.md"), write)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folder", help="a funnel-campaign --out folder holding runs.csv and summary.json")
    a = parser.parse_args()
    if not os.path.isdir(a.folder):
        fail(f"{a.folder}: not a folder (expected a funnel-campaign --out folder)")
    rows = read_rows(os.path.join(a.folder, "runs.csv"))
    summary = read_summary(os.path.join(a.folder, "summary.json"))
    order = summary["controller_order"]
    unknown = [k for k in order if k not in summary["controllers"]]
    if unknown:
        fail(f"summary.json: controller '{unknown[0]}' of controller_order has no entry in 'controllers'")
    figures(rows, order, a.folder)
    report(summary, order, a.folder)
    print(f"campaign_report: {os.path.join(a.folder, 'report.md')}")


if __name__ == "__main__":
    main()
