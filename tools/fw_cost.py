#!/usr/bin/env python3
"""Cost of one control step on the target, in instructions: boots the benchmark image in QEMU with
`-icount shift=0,sleep=off` and writes fw_cost.json (the chain, its parts, the estimator and its parts, the task's
step, and the chain and its parts of each other controller kind, nftsmc and pid_cascade; min, mean, max and
samples of each).

How a count is obtained: the benchmark image reads the board's cycle counter (a free-running 32-bit timer, TIM5)
before and after each measured section, with interrupts masked. QEMU's STM32 timer model counts at a fixed 1 GHz
of virtual time, and with -icount shift=0 virtual time advances exactly 1 ns per guest instruction, so one tick is
one instruction. The image checks this itself: a block of 1000 NOPs must read 1000 ticks (after the 1-tick read
overhead is subtracted), or the run fails. These are instruction counts, not cycles: on a real Cortex-M4F, loads,
branches and VDIV take more than one cycle each.

The image runs the closed loop once per controller kind or variant (ppc_nftsmc, the vehicle's, then nftsmc,
pid_cascade, the robust variant ppc_robust and its two learning laws alone, ppc_integral and ppc_adaptive),
restarted from rest at the same phase of the clock, so every kind's chain is fed the same inputs (checked: a
fingerprint of them per pass, input_mismatch=0); the parts named <part>_<kind> are the other kinds'.

Usage: tools/fw_cost.py --elf build/fw-netduinoplus2/funnelfc-netduinoplus2-bench.elf --output fw_cost.json
       [--build-info KEY=VALUE ...] [--require-target]
"""

import argparse
import datetime
import json
import os
import re
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import qemu_run  # noqa: E402

COST = re.compile(r"^FUNNELFC COST part=(\S+) min=(\d+) mean=(\d+) max=(\d+) samples=(\d+) unit=ticks$")
PARTS_DOC = {
    "task_step": "task::ControlTask::step: HAL reads/writes, input checks, the chain, telemetry snapshot, loop stats",
    "chain": "control::ControlChain::update: the whole control chain of the vehicle's kind, ppc_nftsmc (position "
             "loop, attitude reference, attitude loop, mixer)",
    "position_loop": "3 x ChannelLaw::update on x, y, z with the trajectory and the acceleration limits",
    "attitude_reference": "thrustAttitude (eqs. 8-9), the roll/pitch command filters, the yaw reference",
    "attitude_loop": "3 x ChannelLaw::update on roll, pitch, yaw with the model drift and the torque limits",
    "mixer": "Mixer::mix: allocation, rotor-range priority, normalized commands",
    "estimator": "estimation::Eskf::predict plus, on a step with a new fix, Eskf::fuse (the sum of the two parts "
                 "below), on a second filter fed the task's IMU sample and fix",
    "estimator_predict": "Eskf::predict: IMU integration, covariance propagation every covariance_divider samples, "
                         "history entry, output predictor",
    "estimator_fuse": "Eskf::fuse on the steps with a new fix (100 Hz): delayed position and yaw updates, gates, "
                      "injection",
    "chain_nftsmc": "control::ControlChain::update of kind nftsmc (the vehicle's controller, only the kind changed): "
                    "the same sliding-mode law on the error itself, no funnel transform, fed the task's inputs",
    "position_loop_nftsmc": "kind nftsmc: 3 x ChannelLaw::update on x, y, z (LawInput::Raw) with the trajectory and "
                            "the acceleration limits",
    "attitude_reference_nftsmc": "kind nftsmc: thrustAttitude (eqs. 8-9), the roll/pitch command filters, the yaw "
                                 "reference",
    "attitude_loop_nftsmc": "kind nftsmc: 3 x ChannelLaw::update on roll, pitch, yaw (LawInput::Raw) with the model "
                            "drift and the torque limits",
    "mixer_nftsmc": "kind nftsmc: Mixer::mix",
    "chain_pid_cascade": "control::ControlChain::update of kind pid_cascade (the vehicle's controller, only the kind "
                         "changed; gains of [pid_cascade]): the PX4-style cascade, the funnels monitoring it, the "
                         "mixer, fed the task's inputs",
    "cascade_pid_cascade": "kind pid_cascade: PidCascade::update (position P, velocity PID, thrust and attitude "
                           "setpoint, attitude P, body-rate PID)",
    "funnel_monitor_pid_cascade": "kind pid_cascade: 6 x ChannelLaw::monitor, the funnels on the cascade's position "
                                  "and attitude errors",
    "mixer_pid_cascade": "kind pid_cascade: Mixer::mix of the cascade's wrench",
    "chain_ppc_robust": "control::ControlChain::update of the robust variant (control::robustVariant() of the "
                        "vehicle's controller: integral action, adaptive K, measured heading, yaw given up, limits "
                        "from the thrust margin), fed the task's inputs; the whole chain only",
    "chain_ppc_integral": "control::ControlChain::update of the robust variant's gains with integral action alone "
                          "(control::robustPart(IntegralOnly), the campaign's ppc_integral), fed the task's inputs; "
                          "the whole chain only",
    "chain_ppc_adaptive": "control::ControlChain::update of the robust variant's gains with adaptive K alone "
                          "(control::robustPart(AdaptiveOnly), the campaign's ppc_adaptive), fed the task's inputs; "
                          "the whole chain only",
}
# The chain and its parts of each controller kind other than the vehicle's (ppc_nftsmc: chain and the parts above),
# and of the robust variant and its two learning laws alone (their chains only).
KIND_PARTS = {
    "nftsmc": ("chain_nftsmc", "position_loop_nftsmc", "attitude_reference_nftsmc", "attitude_loop_nftsmc",
               "mixer_nftsmc"),
    "pid_cascade": ("chain_pid_cascade", "cascade_pid_cascade", "funnel_monitor_pid_cascade", "mixer_pid_cascade"),
    "ppc_robust": ("chain_ppc_robust",),
    "ppc_integral": ("chain_ppc_integral",),
    "ppc_adaptive": ("chain_ppc_adaptive",),
}
# The parts the benchmark must report (the targets are the image's, chain_target and estimator_target, on the
# vehicle's kind; the other kinds' chains have none).
REQUIRED_PARTS = ("chain", "estimator", "estimator_predict", "estimator_fuse") + tuple(
    name for names in KIND_PARTS.values() for name in names)


def main(argv):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--elf", required=True)
    p.add_argument("--output", required=True)
    p.add_argument("--machine", default="netduinoplus2")
    p.add_argument("--timeout", type=float, default=60.0)
    p.add_argument("--build-info", action="append", default=[], metavar="KEY=VALUE")
    p.add_argument("--require-target", action="store_true",
                   help="exit 1 when the chain's max or the estimator's mean exceeds its target")
    a = p.parse_args(argv)
    if not os.path.isfile(a.elf):
        print(f"fw_cost: {a.elf}: no such image (build it: cmake --build --preset fw-netduinoplus2)", file=sys.stderr)
        return 1

    run_args = argparse.Namespace(qemu="qemu-system-arm", machine=a.machine, elf=a.elf, timeout=a.timeout)
    with open(os.devnull, "w", encoding="utf-8") as quiet:
        result, fields, status, lines = qemu_run.run_once(run_args, quiet)
    parts = {}
    for line in lines:
        m = COST.match(line)
        if m:
            parts[m.group(1)] = {"min": int(m.group(2)), "mean": int(m.group(3)), "max": int(m.group(4)),
                                 "samples": int(m.group(5)), "what": PARTS_DOC.get(m.group(1), "")}
    problems = []
    if result != "PASS":
        problems.append(f"benchmark result {result or 'missing'} (reason: mismatch, calibration or mode; "
                        f"fields {fields})")
    for name in REQUIRED_PARTS:
        if name not in parts:
            problems.append(f"no cost line for {name}")
    for key in ("estimator_target", "input_mismatch"):
        if key not in fields:
            problems.append(f"the result line has no {key}")
    nops = int(fields.get("nop1000", "0"))
    if nops != 1000:
        problems.append(f"calibration: 1000 NOPs read {nops} ticks, so a tick is not an instruction")
    if problems:
        for line in lines:
            print(line)
        for problem in problems:
            print(f"fw_cost: {a.elf}: {problem}", file=sys.stderr)
        return 1

    qemu_version = subprocess.run(["qemu-system-arm", "--version"], capture_output=True, text=True).stdout
    target = int(fields.get("chain_target", "4000"))
    estimator_target = int(fields["estimator_target"])
    chain_met = parts["chain"]["max"] <= target
    estimator_met = parts["estimator"]["mean"] <= estimator_target
    report = {
        "board": fields.get("board"),
        "image": os.path.basename(a.elf),
        "unit": "instructions",
        "method": (f"qemu-system-arm -M {a.machine} -icount shift=0,sleep=off: one instruction per ns of virtual "
                   "time; cycle counter = TIM5 free-running at QEMU's 1 GHz timer clock, so 1 tick = 1 "
                   "instruction (checked: 1000 NOPs = 1000 ticks); read overhead subtracted; interrupts masked "
                   "during each section; inputs: the closed loop of the flight image, on the estimator (paper "
                   "reference from rest, rotor fault at half time; the on-board model's IMU at 1 kHz and pose fix at "
                   "100 Hz, 10 ms late); one pass of that closed loop per controller kind, restarted from rest at "
                   "the same phase of the clock, each kind's chain fed the task's inputs (the ppc_nftsmc chain's "
                   "estimate)"),
        "qemu": qemu_version.splitlines()[0] if qemu_version else "unknown",
        "steps": int(fields.get("steps", "0")),
        "passes": int(fields.get("passes", "0")),
        "kinds": {"ppc_nftsmc": ["chain", "position_loop", "attitude_reference", "attitude_loop", "mixer"],
                  **{kind: list(names) for kind, names in KIND_PARTS.items()}},
        "read_overhead_ticks": int(fields.get("read_overhead", "0")),
        "calibration_nop1000_ticks": nops,
        "checks": {"chain_equals_task_chain_every_step": fields.get("chain_mismatch") == "0",
                   "parts_equal_chain_every_step": fields.get("parts_mismatch") == "0",
                   "estimator_equals_task_estimator_every_step": fields.get("estimator_mismatch") == "0",
                   "every_kind_fed_the_same_inputs": fields.get("input_mismatch") == "0"},
        "target": {"chain_max_instructions": target, "met": chain_met,
                   "estimator_mean_instructions": estimator_target, "estimator_met": estimator_met},
        "parts": parts,
        "build": dict(kv.split("=", 1) for kv in a.build_info if "=" in kv),
        "generated": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"),
    }
    with open(a.output, "w", encoding="utf-8") as f:
        json.dump(report, f, indent=2)
        f.write("\n")
    print(f"fw_cost: {a.output}")
    print(f"{'part':<28} {'min':>7} {'mean':>7} {'max':>7}   [instructions per step, {report['steps']} steps]")
    for name, c in parts.items():
        print(f"{name:<28} {c['min']:>7} {c['mean']:>7} {c['max']:>7}")
    print(f"chain max {parts['chain']['max']} vs target {target}: {'met' if chain_met else 'NOT met'}")
    print(f"estimator mean {parts['estimator']['mean']} vs target {estimator_target}: "
          f"{'met' if estimator_met else 'NOT met'}")
    failed = False
    if a.require_target and not chain_met:
        print(f"fw_cost: {a.elf}: the chain takes up to {parts['chain']['max']} instructions per step, over the "
              f"target of {target}", file=sys.stderr)
        failed = True
    if a.require_target and not estimator_met:
        print(f"fw_cost: {a.elf}: the estimator takes {parts['estimator']['mean']} instructions per step on mean, "
              f"over the target of {estimator_target}", file=sys.stderr)
        failed = True
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
