#!/usr/bin/env python3
"""Tunes the robust variant of the law (control::robustVariant()) by coordinate search on a tuning campaign.

The same procedure and the same campaign as the cascade's search (tools/tune_pid.py, tools/tuning.py): the default
campaign's dispersions with a seed of its own (--seed, default 7; never the default campaign's 20261218), --runs
runs (default 60), one candidate per flight of the campaign, the same order of candidates and steps. What it moves
are the constants of the variant's rule (firmware/control/include/funnelfc/control/robust_variant.hpp), per
channel group (xy, z, roll and pitch, yaw): the integral share s_d (γ_d = s_d·(k_s + K/φ)²), the gain-rate share
s_K (γ_K = s_K·K/φ) and the scales of the sliding-mode gains k_s, K and φ against the vehicle file's; and, for all
channels, the leak σ, the yaw rebase limit and the thrust reserve. The funnels (δ0, δ∞, rate) are never moved: they
are what containment is judged against. It starts from s_d = 1/16 (a quarter of critical damping),
s_K = 0.2, scales 1, σ 0.5, rebase 1 rad, reserve 0.25. Every candidate is one line of OUT/tuning.log; the best
constants are printed for robust_variant.hpp.

A candidate flies the tuning campaign only after the gate: the ideal paper run and the realistic one
(sim_host/scenarios/paper.toml, paper_realistic.toml) flown with it must hold every funnel, roll and pitch included
(no event, max |e/δ| < 0.9), with no failsafe, a position RMS over [45, 80) s within 5 and 10 mm (what the variant
must do on those runs) and every SPEC §4 criterion met (what the paper's law does on both). The campaign's
containment leaves roll and pitch out, and its draws fly ideal sensors: without the gate the search trades the
attitude funnels at the start and the realistic run (its nominal RMS, through noise-driven torque) for RMS.
A candidate the gate refuses scores below every flown one.

With --start current the search starts from the rule that flies today (read from robust_variant.hpp); --steps sets
the factors (a finer last step: --steps 1.05).

Usage: /usr/bin/python3 tools/tune_robust.py [--build build/host] [--out runs/robust_tuning] [--runs 60] [--seed 7]
                                             [--start first|current] [--steps 1.5,1.25,1.1]
"""

import json
import os
import re
import shutil
import subprocess
import sys
import tomllib

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import tuning  # noqa: E402

GROUPS = {"xy": ("x", "y"), "z": ("z",), "rp": ("roll", "pitch"), "yaw": ("yaw",)}
PER_GROUP = ("bias_share", "k_share", "k_s", "k_robust", "boundary")
SEARCH = [f"{p}_{g}" for g in GROUPS for p in PER_GROUP] + ["leak", "rebase", "reserve"]
# Moves stay where the configuration is valid and the rule means something: the reserve in the validation's [0, 1)
# with room for a vertical margin, the rebase limit below π (beyond it the wrapped error flips), scales within 4x.
BOUNDS = {"reserve": (0.02, 0.6), "rebase": (0.1, 3.0)}
BOUNDS.update({f"{p}_{g}": (0.25, 4.0) for g in GROUPS for p in ("k_s", "k_robust", "boundary")})
GATE = (("paper.toml", 0.005), ("paper_realistic.toml", 0.010))
START = {**{f"bias_share_{g}": 1.0 / 16.0 for g in GROUPS}, **{f"k_share_{g}": 0.2 for g in GROUPS},
         **{f"{p}_{g}": 1.0 for g in GROUPS for p in ("k_s", "k_robust", "boundary")},
         "leak": 0.5, "rebase": 1.0, "reserve": 0.25}


RULE_HEADER = os.path.join(tuning.ROOT, "firmware/control/include/funnelfc/control/robust_variant.hpp")
HEADER_GROUPS = {"Xy": "xy", "Z": "z", "RollPitch": "rp", "Yaw": "yaw"}


def constant(text):
    """A float constant of the rule's header, a literal or literals multiplied and divided ("1.0F / 16.0F")."""
    parts = re.split(r"\s*([*/])\s*", text.strip())
    try:
        value = float(parts[0].rstrip("fF"))
        for op, literal in zip(parts[1::2], parts[2::2]):
            value = value * float(literal.rstrip("fF")) if op == "*" else value / float(literal.rstrip("fF"))
    except (ValueError, ZeroDivisionError):
        raise ValueError(f"{RULE_HEADER}: '{text.strip()}' is not a float constant") from None
    return value


def current_rule(header=RULE_HEADER):
    """The rule that flies today: kRobustXy .. kRobustYaw and kRobustRule's leak, rebase and reserve, read from
    robust_variant.hpp (the one place they are written), by the names of START."""
    with open(header, encoding="utf-8") as f:
        text = f.read()
    rule = {}
    for name, group in HEADER_GROUPS.items():
        m = re.search(r"inline constexpr RobustChannelRule kRobust" + name + r"\{([^}]*)\};", text)
        values = [constant(v) for v in m.group(1).split(",")]
        rule.update({f"{p}_{group}": v for p, v in zip(PER_GROUP, values, strict=True)})
    m = re.search(r"inline constexpr RobustRule kRobustRule\{\s*\{[^}]*\},([^}]*)\};", text)
    rule.update(zip(("leak", "rebase", "reserve"), (constant(v) for v in m.group(1).split(",")), strict=True))
    return rule


def base_gains(scenario):
    """The gains a scenario flies: the vehicle file's [gains] with the scenario's own [gains] tables over them."""
    with open(tuning.VEHICLE, "rb") as f:
        gains = tomllib.load(f)["gains"]
    with open(scenario, "rb") as f:
        for ch, table in tomllib.load(f).get("gains", {}).items():
            gains[ch] = {**gains[ch], **table}
    return gains


def rule_tables(rule, base):
    """The variant under @p rule as tables: name -> lines. Per channel the scaled sliding-mode gains and the rates
    derived from them."""
    t = {"controller": ["measured_heading = true", f"yaw_rebase_rad = {rule['rebase']:.9g}"],
         "limits": ["accel_from_thrust = true", f"thrust_reserve = {rule['reserve']:.9g}"]}
    for group, channels in GROUPS.items():
        for ch in channels:
            k_s = base[ch]["k_s"] * rule[f"k_s_{group}"]
            k = base[ch]["k_robust"] * rule[f"k_robust_{group}"]
            phi = base[ch]["boundary"] * rule[f"boundary_{group}"]
            loop = k_s + k / phi
            t[f"gains.{ch}"] = [f"k_s = {k_s:.9g}", f"k_robust = {k:.9g}", f"boundary = {phi:.9g}",
                                f"bias_rate = {rule[f'bias_share_{group}'] * loop * loop:.9g}",
                                f"k_rate = {rule[f'k_share_{group}'] * k / phi:.9g}", f"k_leak = {rule['leak']:.9g}"]
    return t


def render(tables):
    return "".join(f"[{name}]\n" + "".join(line + "\n" for line in lines) for name, lines in tables.items())


def merged(text, tables):
    """Scenario @p text with @p tables in it: a table the scenario has gets the lines (its own lines for the same
    keys dropped), the others are appended."""
    out, rest, current = [], dict(tables), None
    for line in text.splitlines():
        header = re.match(r"^\[([^\]]+)\]", line)
        if header:
            current = header.group(1)
            out.append(line)
            out.extend(rest.pop(current, []))
            continue
        key = re.match(r"^([A-Za-z_0-9]+)\s*=", line)
        if key and current in tables and any(l.startswith(key.group(1) + " =") for l in tables[current]):
            continue
        out.append(line)
    return "\n".join(out) + "\n" + render(rest)


def gate(build, d, rule):
    """The runs the variant must fly: the ideal paper run and the realistic one with every funnel held (no event,
    max |e/δ| < 0.9 on every channel, roll and pitch included), no failsafe, position RMS over [45, 80) s within 5
    and 10 mm, and every SPEC §4 criterion met (as the paper's law meets them). Returns the first failure, or None."""
    for name, bound in GATE:
        scenario = os.path.join(tuning.ROOT, "sim_host/scenarios", name)
        os.makedirs(d, exist_ok=True)
        path = os.path.join(d, "gate_" + name)
        with open(path, "w", encoding="utf-8") as f:
            f.write(merged(tuning.scenario_text(scenario), rule_tables(rule, base_gains(scenario))))
        out = os.path.join(d, "gate_" + name.removesuffix(".toml"))
        shutil.rmtree(out, ignore_errors=True)
        proc = subprocess.run([os.path.join(build, "sim_host/funnel-sim"), "--scenario", path, "--out", out, "--quiet",
                               "--no-csv", "--no-ulog"], capture_output=True, text=True)
        if proc.returncode != 0:
            return f"{name}: {proc.stderr.strip()}"
        with open(os.path.join(out, "metrics.json"), encoding="utf-8") as f:
            m = json.load(f)
        shutil.rmtree(out)
        for ch, c in m["channels"].items():
            if c["funnel_events"] > 0 or c["max_funnel_ratio"] >= 0.9:
                return f"{name}: {ch} {c['funnel_events']} events, max |e/delta| {c['max_funnel_ratio']:.3f}"
        rms = m["position_rms_m"]["post_fault_45_80"]
        if m["failsafe_steps"] > 0 or m["non_finite_steps"] > 0 or not rms <= bound:
            return f"{name}: RMS [45, 80) {rms:.4g} m, failsafe {m['failsafe_steps']}"
        if m["spec4_failures"]:
            return f"{name}: SPEC §4 not met: {m['spec4_failures'][0]}"
    return None


def main(argv):
    a = tuning.arguments(tuning.parser(__doc__.splitlines()[0], "robust_tuning"), argv, "tune_robust")
    if a is None:
        return 2
    note = tuning.open_log(a.out)
    base = base_gains(tuning.SCENARIO)

    def fly(rule, label):
        d = os.path.join(a.out, label)
        failed = gate(a.build, d, rule)
        if failed:
            note(f"{label} refused by the gate: {failed}")
            return tuning.FAILED
        return tuning.fly(a.build, d, render(rule_tables(rule, base)), a.seed, a.runs, "ppc_nftsmc",
                          f"robust_tuning_{label}")

    note(f"tuning campaign: seed {a.seed}, {a.runs} runs, the robust variant; "
         "candidate, move, contained, lost, p50 post-fault RMS (m)")
    start = current_rule() if a.start == "current" else dict(START)
    best, score, count = tuning.search(start, SEARCH, lambda r, n: r[n], lambda r, n, v: {**r, n: v}, BOUNDS, fly,
                                       note, a.steps)
    note(f"best after {count} candidates: contained {score[0]} of {a.runs}, lost {score[1]}, p50 {score[2]:.5g} m")
    note("rule: " + ", ".join(f"{n} = {best[n]:.6g}" for n in SEARCH))
    note(render(rule_tables(best, base)))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
