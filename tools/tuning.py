"""The gain search both tuners share (tools/tune_pid.py for the cascade, tools/tune_robust.py for the robust variant
of the law): one tuning campaign per candidate, one order of candidates, one coordinate search.

The tuning campaign is the default campaign's dispersions with a seed of its own (never the default campaign's
20261218) and fewer runs, flown by one controller kind on a scenario the tuner writes (the paper scenario with the
candidate's tables appended). A candidate is better when it contains more runs (no funnel event on x, y, z, yaw, no
failsafe), ties broken by fewer lost runs (the campaign's count: failed safe, or a post-fault RMS above its
lost_rms_m; and a row that did not fly), then by a p50 post-fault RMS lower by 1 % at
least. The search moves one parameter at a time by a factor (times and divided by the step: 1.5 first); a move is
kept when it is better; after a pass with no kept move the step shrinks (1.5, 1.25, 1.1) and the search ends after
the last.
"""

import argparse
import json
import os
import re
import shutil
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
VEHICLE = os.path.join(ROOT, "board_configs/paper_quad/vehicle.toml")
SCENARIO = os.path.join(ROOT, "sim_host/scenarios/paper.toml")
CAMPAIGN = os.path.join(ROOT, "sim_host/campaigns/paper_faults.toml")
CAMPAIGN_SEED = 20261218
STEPS = (1.5, 1.25, 1.1)
MIN_GAIN = 0.01
FAILED = (-1, 0, float("inf"))  # a candidate the campaign refused (an invalid setting): worse than any flown one


def parser(description, out):
    """The arguments both tuners take (--build, --out with default runs/@p out, --runs, --seed, --start, --steps)."""
    p = argparse.ArgumentParser(description=description)
    p.add_argument("--build", default=os.path.join(ROOT, "build/host"))
    p.add_argument("--out", default=os.path.join(ROOT, "runs", out))
    p.add_argument("--runs", type=int, default=60)
    p.add_argument("--seed", type=int, default=7)
    p.add_argument("--start", choices=("first", "current"), default="first",
                   help="first: the search's documented starting point; current: what flies today (its result)")
    p.add_argument("--steps", type=steps_list, default=STEPS,
                   help="the factors, largest first, comma-separated (default 1.5,1.25,1.1)")
    return p


def steps_list(text):
    """--steps: factors above 1, largest first."""
    try:
        values = tuple(float(v) for v in text.split(","))
    except ValueError:
        values = ()
    if not values or any(not v > 1.0 for v in values) or list(values) != sorted(values, reverse=True):
        raise argparse.ArgumentTypeError(f"value '{text}' is not allowed (expected factors above 1, largest first, "
                                         "comma-separated)")
    return values


def arguments(p, argv, tool):
    """@p argv parsed by @p p (parser() and a tuner's own options), or None after the one-line refusal of a seed or
    build a tuner may not use."""
    a = p.parse_args(argv)
    refused = refusal(tool, a.build, a.seed)
    if refused:
        print(refused, file=sys.stderr)
        return None
    return a


def scenario_text(path):
    """Scenario @p path's text with its vehicle named by absolute path, so that it can be written anywhere."""
    with open(path, encoding="utf-8") as f:
        return re.sub(r'^vehicle = .*$', f'vehicle = "{VEHICLE}"', f.read(), flags=re.M)


def refusal(tool, build, seed):
    """The one-line refusal of a tuner's arguments, or None when they are good."""
    if seed == CAMPAIGN_SEED:
        return f"{tool}: --seed: value {CAMPAIGN_SEED} is not allowed (the default campaign's own seed)"
    if not os.access(os.path.join(build, "sim_host/funnel-campaign"), os.X_OK):
        return f"{tool}: {build}/sim_host/funnel-campaign missing (build the host preset first)"
    return None


def write_candidate(d, tables, seed, runs, controller, name):
    """Writes @p d/scenario.toml (the paper scenario with @p tables appended) and @p d/campaign.toml (the default
    campaign with its seed, runs, scenario and controllers replaced)."""
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, "scenario.toml"), "w", encoding="utf-8") as f:
        f.write(scenario_text(SCENARIO) + "\n" + tables)
    with open(CAMPAIGN, encoding="utf-8") as f:
        campaign = f.read()
    for key, value in (("scenario", '"scenario.toml"'), ("seed", str(seed)), ("runs", str(runs)),
                       ("controllers", f'["{controller}"]'), ("name", f'"{name}"')):
        # A value to the end of its line, or an array over as many lines as it takes (controllers).
        campaign = re.sub(rf"^{key} = (\[[^\]]*\]|.*$)", f"{key} = {value}", campaign, count=1, flags=re.M)
    with open(os.path.join(d, "campaign.toml"), "w", encoding="utf-8") as f:
        f.write(campaign)


def fly(build, d, tables, seed, runs, controller, name):
    """Flies the tuning campaign of one candidate; returns (contained, lost, p50 post-fault RMS), FAILED when the
    campaign refused the candidate."""
    write_candidate(d, tables, seed, runs, controller, name)
    result = os.path.join(d, "result")
    shutil.rmtree(result, ignore_errors=True)
    tool = os.path.join(build, "sim_host/funnel-campaign")
    proc = subprocess.run([tool, "--campaign", os.path.join(d, "campaign.toml"), "--out", result, "--quiet"],
                          stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    if proc.returncode != 0:
        with open(os.path.join(d, "refused.txt"), "w", encoding="utf-8") as f:
            f.write(proc.stderr)
        return FAILED
    with open(os.path.join(result, "summary.json"), encoding="utf-8") as f:
        s = json.load(f)["controllers"][controller]
    p50 = s["post_fault_rms_m"]["p50"]
    shutil.rmtree(result)
    return (s["containment"]["contained"], s["lost"] + s["failed"], p50 if p50 is not None else float("inf"))


def better(a, b):
    """a better than b: more contained, then fewer lost, then a p50 lower by at least MIN_GAIN (a smaller gain is
    noise of the draws, and would keep the search going for nothing)."""
    if a[0] != b[0]:
        return a[0] > b[0]
    if a[1] != b[1]:
        return a[1] < b[1]
    return a[2] < b[2] * (1.0 - MIN_GAIN)


def search(start, names, get, moved, bounds, fly_candidate, note, steps=STEPS):
    """Coordinate search from @p start over @p names: get(p, name) reads a parameter, moved(p, name, v) copies p
    with it set, bounds[name] = (low, high) limits a move, fly_candidate(p, label) scores a candidate and
    note(line) logs one; @p steps the factors, in turn. Returns (best, its score, candidates flown)."""
    best = start
    score = fly_candidate(best, "c0")
    count = 1
    note(f"c0 start {score[0]} {score[1]} {score[2]:.5g}")
    for step in steps:
        improved = True
        while improved:
            improved = False
            for name in names:
                for factor in (step, 1.0 / step):
                    value = get(best, name) * factor
                    low, high = bounds.get(name, (1e-6, 1e6))
                    if not low <= value <= high:
                        continue
                    cand = moved(best, name, value)
                    s = fly_candidate(cand, f"c{count}")
                    kept = better(s, score)
                    note(f"c{count} {name}x{factor:.3g}={value:.4g} {s[0]} {s[1]} {s[2]:.5g}{' kept' if kept else ''}")
                    count += 1
                    if kept:
                        best, score, improved = cand, s, True
                        break
    return best, score, count


def open_log(out):
    """The tuner's log OUT/tuning.log; returns note(line), which prints the line and appends it."""
    os.makedirs(out, exist_ok=True)
    log = open(os.path.join(out, "tuning.log"), "w", encoding="utf-8")

    def note(line):
        print(line, flush=True)
        log.write(line + "\n")
        log.flush()

    return note
