#!/usr/bin/env python3
"""Tunes the PID cascade baseline of the paper vehicle by coordinate search on a tuning campaign.

Honest by construction: every candidate flies the tuning campaign of tools/tuning.py, the default campaign's
dispersions with a seed of its own (--seed, default 7; never the default campaign's 20261218) and --runs runs
(default 60), and candidates are ordered and moved as tools/tuning.py says (contained, then lost, then a p50 lower by
1 %; factors 1.5, 1.25, 1.1). The search starts from the hand-tuned set (HAND_TUNED below), gain by gain. Every
candidate is one line of OUT/tuning.log (the effort: how many candidates, which won) and the best gains are printed
as a [pid_cascade] table for board_configs/paper_quad/vehicle.toml.

With --thrust-limits the tuning campaign flies the cascade with the acceleration limits from the thrust margin
(`[limits] accel_from_thrust = true`, thrust_reserve 0.25: the default campaign's `pid_thrust`), so that the
cascade the robust variant is judged against is tuned for the limits it flies with.

With --start current the search starts from what flies today (the default campaign's pid_thrust_tuned with
--thrust-limits, else the vehicle file's [pid_cascade]); --steps sets the factors (a finer last step: --steps 1.05).

Usage: /usr/bin/python3 tools/tune_pid.py [--build build/host] [--out runs/pid_tuning] [--runs 60] [--seed 7]
                                          [--thrust-limits] [--start first|current] [--steps 1.5,1.25,1.1]
"""

import os
import tomllib
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import tuning  # noqa: E402
import vehicle_gen  # noqa: E402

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


def current_gains(thrust_limits):
    """What flies today, over start_gains(): the default campaign's pid_thrust_tuned (its search with the limits
    from the thrust margin) with @p thrust_limits, else the vehicle file's [pid_cascade] (the first search's)."""
    gains = start_gains()
    if thrust_limits:
        with open(tuning.CAMPAIGN, "rb") as f:
            pairs = tomllib.load(f)["variants"]["pid_thrust_tuned"]["set"].items()
        found = {k.split(".", 1)[1]: v for k, v in pairs if k.startswith("pid_cascade.")}
    else:
        with open(tuning.VEHICLE, "rb") as f:
            found = tomllib.load(f)["pid_cascade"]
    gains.update({k: (list(v) if isinstance(v, list) else v) for k, v in found.items() if k in gains})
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
    """Flies the tuning campaign with @p gains; returns (contained, lost, p50)."""
    limits = "[limits]\naccel_from_thrust = true\nthrust_reserve = 0.25\n" if args.thrust_limits else ""
    return tuning.fly(args.build, os.path.join(args.out, name), pid_table(gains) + limits, args.seed, args.runs,
                      "pid_cascade", f"pid_tuning_{name}")


better = tuning.better


def main(argv):
    p = tuning.parser(__doc__.splitlines()[0], "pid_tuning")
    p.add_argument("--thrust-limits", action="store_true",
                   help="tune with the acceleration limits from the thrust margin (the campaign's pid_thrust)")
    a = tuning.arguments(p, argv, "tune_pid")
    if a is None:
        return 2
    note = tuning.open_log(a.out)
    note(f"tuning campaign: seed {a.seed}, {a.runs} runs{', limits from the thrust margin' if a.thrust_limits else ''}; "
         "candidate, move, contained, lost, p50 post-fault RMS (m)")
    start = current_gains(a.thrust_limits) if a.start == "current" else start_gains()
    best, score, count = tuning.search(start, SEARCH, get, moved, BOUNDS, lambda g, n: fly(a, g, n), note, a.steps)
    note(f"best after {count} candidates: contained {score[0]} of {a.runs}, lost {score[1]}, p50 {score[2]:.5g} m")
    note(pid_table(best))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
