#!/usr/bin/env python3
"""Tunes the PID cascade baseline of the paper vehicle by coordinate search on a tuning campaign.

Honest by construction: every candidate flies the same tuning campaign, the default campaign's dispersions with a
seed of its own (--seed, default 7; never the default campaign's 20261218) and --runs runs (default 60). A
candidate is better when it contains more runs (no funnel event on x, y, z, yaw, no failsafe), ties broken by fewer
lost runs (post-fault RMS above 0.5 m), then by a p50 post-fault RMS lower by 1 % at least. The search starts
from the hand-tuned set (HAND_TUNED below) and, gain by gain, tries the gain times and divided by the step (1.5
first); a move is kept when it is better; after a pass with no kept move the step shrinks (1.5, 1.25, 1.1) and the search ends
after the last. Every candidate is one line of OUT/tuning.log (the effort: how many candidates, which won) and the
best gains are printed as a [pid_cascade] table for board_configs/paper_quad/vehicle.toml.

With --thrust-limits the tuning campaign flies the cascade with the acceleration limits from the thrust margin
(`[limits] accel_from_thrust = true`, thrust_reserve 0.25: the default campaign's `pid_thrust`), so that the
cascade the robust variant is judged against is tuned for the limits it flies with.

Usage: /usr/bin/python3 tools/tune_pid.py [--build build/host] [--out runs/pid_tuning] [--runs 60] [--seed 7]
                                          [--thrust-limits]
"""

import argparse
import json
import os
import re
import shutil
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import vehicle_gen  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
VEHICLE = os.path.join(ROOT, "board_configs/paper_quad/vehicle.toml")
SCENARIO = os.path.join(ROOT, "sim_host/scenarios/paper.toml")
CAMPAIGN = os.path.join(ROOT, "sim_host/campaigns/paper_faults.toml")
LOST_RMS_M = 0.5

# The searched gains: name -> (key, indices of the key's list it sets, or None for a scalar). Roll and pitch move
# together (the vehicle is symmetric), as do x and y.
SEARCH = {
    "torque_scale_rp": ("torque_scale_nm", (0, 1)),
    "torque_scale_yaw": ("torque_scale_nm", (2,)),
    "xy_p": ("xy_p", None),
    "xy_vel_p": ("xy_vel_p", None),
    "xy_vel_i": ("xy_vel_i", None),
    "xy_vel_d": ("xy_vel_d", None),
    "z_p": ("z_p", None),
    "z_vel_p": ("z_vel_p", None),
    "z_vel_i": ("z_vel_i", None),
    "roll_pitch_p": (("roll_p", "pitch_p"), None),
    "yaw_p": ("yaw_p", None),
    "yaw_weight": ("yaw_weight", None),
    "rate_p_rp": ("rate_p", (0, 1)),
    "rate_p_yaw": ("rate_p", (2,)),
    "rate_i_rp": ("rate_i", (0, 1)),
    "rate_i_yaw": ("rate_i", (2,)),
    "rate_d_rp": ("rate_d", (0, 1)),
}
# Bounds a move must stay in (PX4's own parameter ranges where it has one; yaw_weight is a weight in (0, 1]).
BOUNDS = {"yaw_weight": (0.05, 1.0)}
STEPS = (1.5, 1.25, 1.1)
MIN_GAIN = 0.01
# Where the search starts: the hand-tuned set (chosen on the paper run alone; docs/design.md, "The tuned gains of
# the paper vehicle"), every other gain PX4's default (the struct's, read as tools/vehicle_gen.py reads it).
HAND_TUNED = {"torque_scale_nm": [9.6, 9.6, 4.0], "xy_p": 2.0, "xy_vel_p": 4.0, "xy_vel_i": 2.0, "z_p": 2.0,
              "z_vel_p": 8.0, "z_vel_i": 6.0, "roll_p": 12.0, "pitch_p": 12.0, "yaw_p": 6.0,
              "rate_p": [0.15, 0.15, 0.4], "rate_i": [0.2, 0.2, 0.8]}


def start_gains():
    _, px4 = vehicle_gen.read_pid_fields()
    searched = {key for key, _ in SEARCH.values() if not isinstance(key, tuple)} | {"roll_p", "pitch_p"}
    gains = {k: (list(v) if isinstance(v, list) else v) for k, v in px4.items() if k in searched}
    gains.update({k: (list(v) if isinstance(v, list) else v) for k, v in HAND_TUNED.items()})
    return gains


def get(gains, name):
    key, idx = SEARCH[name]
    key = key[0] if isinstance(key, tuple) else key
    return gains[key][idx[0]] if idx else gains[key]


def moved(gains, name, value):
    g = {k: (list(v) if isinstance(v, list) else v) for k, v in gains.items()}
    keys, idx = SEARCH[name]
    for key in keys if isinstance(keys, tuple) else (keys,):
        if idx:
            for i in idx:
                g[key][i] = value
        else:
            g[key] = value
    return g


def toml_value(v):
    return "[" + ", ".join(f"{x:.6g}" for x in v) + "]" if isinstance(v, list) else f"{v:.6g}"


def pid_table(gains):
    return "[pid_cascade]\n" + "".join(f"{k} = {toml_value(gains[k])}\n" for k in sorted(gains))


def fly(args, gains, name):
    """Flies the tuning campaign with @p gains; returns (contained, lost, p50) and the summary's folder."""
    d = os.path.join(args.out, name)
    os.makedirs(d, exist_ok=True)
    with open(SCENARIO, encoding="utf-8") as f:
        scenario = re.sub(r'^vehicle = .*$', f'vehicle = "{VEHICLE}"', f.read(), flags=re.M)
    limits = "[limits]\naccel_from_thrust = true\nthrust_reserve = 0.25\n" if args.thrust_limits else ""
    with open(os.path.join(d, "scenario.toml"), "w", encoding="utf-8") as f:
        f.write(scenario + "\n" + pid_table(gains) + limits)
    with open(CAMPAIGN, encoding="utf-8") as f:
        campaign = f.read()
    for key, value in (("scenario", '"scenario.toml"'), ("seed", str(args.seed)), ("runs", str(args.runs)),
                       ("controllers", '["pid_cascade"]'), ("name", f'"pid_tuning_{name}"')):
        # A value to the end of its line, or an array over as many lines as it takes (controllers).
        campaign = re.sub(rf"^{key} = (\[[^\]]*\]|.*$)", f"{key} = {value}", campaign, count=1, flags=re.M)
    with open(os.path.join(d, "campaign.toml"), "w", encoding="utf-8") as f:
        f.write(campaign)
    result = os.path.join(d, "result")
    shutil.rmtree(result, ignore_errors=True)
    tool = os.path.join(args.build, "sim_host/funnel-campaign")
    subprocess.run([tool, "--campaign", os.path.join(d, "campaign.toml"), "--out", result, "--quiet"], check=True,
                   stdout=subprocess.DEVNULL)
    with open(os.path.join(result, "summary.json"), encoding="utf-8") as f:
        s = json.load(f)["controllers"]["pid_cascade"]
    lost = 0
    with open(os.path.join(result, "runs.csv"), encoding="utf-8") as f:
        header = f.readline().rstrip("\n").split(",")
        col = header.index("post_fault_rms_m")
        for line in f:
            v = line.rstrip("\n").split(",")[col]
            lost += 1 if v == "" or float(v) > LOST_RMS_M else 0
    p50 = s["post_fault_rms_m"]["p50"]
    shutil.rmtree(result)
    return (s["containment"]["contained"], lost, p50 if p50 is not None else float("inf"))


def better(a, b):
    """a better than b: more contained, then fewer lost, then a p50 lower by at least MIN_GAIN (a smaller gain is
    noise of the draws, and would keep the search going for nothing)."""
    if a[0] != b[0]:
        return a[0] > b[0]
    if a[1] != b[1]:
        return a[1] < b[1]
    return a[2] < b[2] * (1.0 - MIN_GAIN)


def main(argv):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--build", default=os.path.join(ROOT, "build/host"))
    p.add_argument("--out", default=os.path.join(ROOT, "runs/pid_tuning"))
    p.add_argument("--runs", type=int, default=60)
    p.add_argument("--seed", type=int, default=7)
    p.add_argument("--thrust-limits", action="store_true",
                   help="tune with the acceleration limits from the thrust margin (the campaign's pid_thrust)")
    a = p.parse_args(argv)
    if a.seed == 20261218:
        print("tune_pid: --seed: value 20261218 is not allowed (the default campaign's own seed)", file=sys.stderr)
        return 2
    if not os.access(os.path.join(a.build, "sim_host/funnel-campaign"), os.X_OK):
        print(f"tune_pid: {a.build}/sim_host/funnel-campaign missing (build the host preset first)", file=sys.stderr)
        return 2
    os.makedirs(a.out, exist_ok=True)
    log = open(os.path.join(a.out, "tuning.log"), "w", encoding="utf-8")

    def note(line):
        print(line, flush=True)
        log.write(line + "\n")
        log.flush()

    best = start_gains()
    score = fly(a, best, "c0")
    count = 1
    note(f"tuning campaign: seed {a.seed}, {a.runs} runs{', limits from the thrust margin' if a.thrust_limits else ''}; "
         "candidate, move, contained, lost, p50 post-fault RMS (m)")
    note(f"c0 start (hand-tuned) {score[0]} {score[1]} {score[2]:.5g}")
    for step in STEPS:
        improved = True
        while improved:
            improved = False
            for name in SEARCH:
                for factor in (step, 1.0 / step):
                    value = get(best, name) * factor
                    low, high = BOUNDS.get(name, (1e-6, 1e6))
                    if value <= 0.0 and get(best, name) == 0.0:
                        continue
                    if not low <= value <= high:
                        continue
                    cand = moved(best, name, value)
                    s = fly(a, cand, f"c{count}")
                    kept = better(s, score)
                    note(f"c{count} {name}x{factor:.3g}={value:.4g} {s[0]} {s[1]} {s[2]:.5g}{' kept' if kept else ''}")
                    count += 1
                    if kept:
                        best, score, improved = cand, s, True
                        break
    note(f"best after {count} candidates: contained {score[0]} of {a.runs}, lost {score[1]}, p50 {score[2]:.5g} m")
    note(pid_table(best))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
