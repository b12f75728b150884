#!/usr/bin/env python3
"""Board generator: turns a vehicle file (board_configs/<vehicle>/board.toml) into a C++ header of constexpr
data plus a function that builds the control task's TaskConfig from it, for firmware images.

The file is validated exactly as the host's loader does (sim_host/src/scenario.cpp, loadBoard): the same fields,
ranges and cross-checks, unknown keys refused. A bad file gets one line naming the file, the field, the value and
what is allowed, and exit status 1; no header is written.

Usage: tools/board_gen.py <board.toml> -o <header.hpp>
"""

import argparse
import math
import os
import sys
import tomllib

CHANNELS = ("x", "y", "z", "roll", "pitch", "yaw")


class BoardError(Exception):
    """A problem with the file; str() is the one line shown to the user."""


def show(v):
    """A value as the user wrote it (TOML syntax)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return '"' + v.encode("unicode_escape").decode("ascii") + '"'
    if isinstance(v, dict):
        return "a table"
    if isinstance(v, list):
        return "[" + ", ".join(show(x) for x in v) + "]"
    if isinstance(v, float):
        text = repr(v)  # shortest round-trip form, as the host prints it: 2.0 shows as 2
        return text[:-2] if text.endswith(".0") else text
    return str(v)


class Range:
    def __init__(self, lo, hi, lo_open, hi_open, text):
        self.lo, self.hi, self.lo_open, self.hi_open, self.text = lo, hi, lo_open, hi_open, text

    def contains(self, v):
        if not math.isfinite(v):
            return False
        above = v > self.lo if self.lo_open else v >= self.lo
        below = v < self.hi if self.hi_open else v <= self.hi
        return above and below


POSITIVE = Range(0.0, 1e300, True, False, "a finite number > 0")
NON_NEGATIVE = Range(0.0, 1e300, False, False, "a finite number >= 0")
OPEN_UNIT = Range(0.0, 1.0, True, True, "a number in (0, 1)")
HALF_OPEN_UNIT = Range(0.0, 1.0, True, False, "a number in (0, 1]")
TILT = Range(0.0, math.pi / 2.0, True, True, "an angle in (0, pi/2) rad")


class Table:
    """One TOML table; every key asked for becomes known, finish() refuses the others."""

    def __init__(self, data, path, file):
        self.data, self.path, self.file, self.known = data, path, file, []

    def field(self, key):
        return f"{self.path}.{key}" if self.path else key

    def fail(self, key, what):
        raise BoardError(f"{self.file}: field '{self.field(key)}': {what}")

    def _get(self, key):
        if key not in self.known:
            self.known.append(key)
        return self.data.get(key)

    def number(self, key, rng, default=None):
        v = self._get(key)
        if v is None:
            if default is None:
                self.fail(key, f"missing (expected {rng.text})")
            return float(default)
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            self.fail(key, f"value {show(v)} has the wrong type (expected {rng.text})")
        if not rng.contains(float(v)):
            self.fail(key, f"value {show(v)} is not allowed (expected {rng.text})")
        return float(v)

    def numbers(self, key, rng, count):
        v = self._get(key)
        expected = f"an array of {count} numbers, each {rng.text}"
        if v is None:
            self.fail(key, f"missing (expected {expected})")
        if not isinstance(v, list) or len(v) != count:
            self.fail(key, f"value {show(v)} is not allowed (expected {expected})")
        out = []
        for i, item in enumerate(v):
            if isinstance(item, bool) or not isinstance(item, (int, float)):
                self.fail(key, f"element {i} {show(item)} has the wrong type (expected {rng.text})")
            if not rng.contains(float(item)):
                self.fail(key, f"element {i} value {show(item)} is not allowed (expected {rng.text})")
            out.append(float(item))
        return out

    def integer(self, key, lo, hi, default=None):
        v = self._get(key)
        expected = f"an integer in [{lo}, {hi}]"
        if v is None:
            if default is None:
                self.fail(key, f"missing (expected {expected})")
            return default
        if isinstance(v, bool) or not isinstance(v, int):
            self.fail(key, f"value {show(v)} has the wrong type (expected {expected})")
        if v < lo or v > hi:
            self.fail(key, f"value {v} is not allowed (expected {expected})")
        return v

    def flag(self, key):
        v = self._get(key)
        if v is None:
            self.fail(key, "missing (expected true or false)")
        if not isinstance(v, bool):
            self.fail(key, f"value {show(v)} has the wrong type (expected true or false)")
        return v

    def text(self, key, default=None):
        v = self._get(key)
        if v is None:
            if default is None:
                self.fail(key, "missing (expected a string)")
            return default
        if not isinstance(v, str):
            self.fail(key, f"value {show(v)} has the wrong type (expected a string)")
        return v

    def choice(self, key, allowed):
        expected = "one of " + ", ".join(f'"{a}"' for a in allowed)
        v = self._get(key)
        if v is None:
            self.fail(key, f"missing (expected {expected})")
        if not isinstance(v, str):
            self.fail(key, f"value {show(v)} has the wrong type (expected {expected})")
        if v not in allowed:
            self.fail(key, f"value {show(v)} is not allowed (expected {expected})")
        return v

    def table(self, key, what=None):
        v = self._get(key)
        if v is None:
            if what is not None:
                self.fail(key, f"missing (expected {what})")
            return None
        if not isinstance(v, dict):
            self.fail(key, f"value {show(v)} has the wrong type (expected a table)")
        return Table(v, self.field(key), self.file)

    def finish(self):
        for key in self.data:
            if key not in self.known:
                self.fail(key, "unknown key (allowed here: " + ", ".join(self.known) + ")")


def load(path):
    """Reads and validates @p path; returns a dict of the configuration."""
    try:
        with open(path, "rb") as f:
            root = tomllib.load(f)
    except FileNotFoundError:
        raise BoardError(f"{path}: cannot read the file (no such file)") from None
    except IsADirectoryError:
        raise BoardError(f"{path}: cannot read the file (not a regular file)") from None
    except tomllib.TOMLDecodeError as e:
        raise BoardError(f"{path}: not valid TOML ({e})") from None
    top = Table(root, "", path)
    c = {}

    meta = top.table("board", "a [board] table with name")
    c["name"] = meta.text("name")
    if not c["name"].isidentifier():
        meta.fail("name", f"value {show(c['name'])} is not allowed (expected a C++ identifier: letters, digits, _)")
    meta.text("description", "")
    meta.finish()

    v = top.table("vehicle", "a [vehicle] table")
    c["mass_kg"] = v.number("mass_kg", POSITIVE)
    c["gravity"] = v.number("gravity_m_s2", POSITIVE)
    c["inertia"] = v.numbers("inertia_kg_m2", POSITIVE, 3)
    c["arm_m"] = v.number("arm_m", POSITIVE)
    c["thrust_coeff"] = v.number("thrust_coeff", POSITIVE)
    c["drag_torque_coeff"] = v.number("drag_torque_coeff", POSITIVE)
    c["linear_drag"] = v.numbers("linear_drag", NON_NEGATIVE, 3)
    c["angular_drag"] = v.numbers("angular_drag", NON_NEGATIVE, 3)
    v.finish()

    r = top.table("rotors", "a [rotors] table")
    c["omega_min"] = r.number("omega_min_rad_s", NON_NEGATIVE)
    c["omega_max"] = r.number("omega_max_rad_s", POSITIVE)
    c["motor_time_constant_s"] = r.number("motor_time_constant_s", NON_NEGATIVE)
    if c["omega_max"] <= c["omega_min"]:
        r.fail("omega_max_rad_s", f"value {show(c['omega_max'])} is not allowed "
                                  f"(expected > omega_min_rad_s = {show(c['omega_min'])})")
    c["efficiency"] = r.numbers("efficiency_estimate", HALF_OPEN_UNIT, 4)
    max_thrust = 4.0 * c["thrust_coeff"] * c["omega_max"] ** 2
    weight = c["mass_kg"] * c["gravity"]
    if max_thrust <= weight:
        r.fail("omega_max_rad_s", f"value {show(c['omega_max'])} cannot lift the vehicle (4·b·Ω_max² = "
                                  f"{max_thrust:g} N, need more than m·g = {weight:g} N)")
    r.finish()

    lim = top.table("limits", "a [limits] table")
    c["accel_max"] = lim.numbers("accel_max_m_s2", POSITIVE, 3)
    c["torque_max"] = lim.numbers("torque_max_nm", POSITIVE, 3)
    c["tilt_max"] = lim.number("tilt_max_rad", TILT)
    c["min_vertical_accel"] = lim.number("min_vertical_accel_m_s2", POSITIVE)
    lim.finish()

    ctl = top.table("controller", "a [controller] table")
    c["switching"] = ctl.choice("switching", ("sign", "sat", "tanh"))
    c["epsilon"] = ctl.number("epsilon", POSITIVE)
    c["funnel_guard"] = ctl.number("funnel_guard", OPEN_UNIT)
    c["recovery_ratio"] = ctl.number("funnel_recovery_ratio", OPEN_UNIT)
    if c["recovery_ratio"] >= c["funnel_guard"]:
        ctl.fail("funnel_recovery_ratio", f"value {show(c['recovery_ratio'])} is not allowed "
                                          f"(expected < funnel_guard = {show(c['funnel_guard'])})")
    c["widen_initial_funnel"] = ctl.flag("widen_initial_funnel")
    c["filter_natural_frequency"] = ctl.number("filter_natural_frequency_rad_s", POSITIVE)
    c["filter_damping"] = ctl.number("filter_damping", POSITIVE)
    rate = ctl.integer("control_rate_hz", 250, 8000)
    if 1_000_000 % rate != 0:
        ctl.fail("control_rate_hz", f"value {rate} is not allowed (expected a rate in [250, 8000] Hz whose period "
                                    "is a whole number of microseconds)")
    c["rate_hz"] = rate
    c["position_divider"] = ctl.integer("position_divider", 1, 8, 1)
    ctl.finish()

    gains = top.table("gains", "a table with one sub-table per channel: x, y, z, roll, pitch, yaw")
    c["gains"] = []
    for ch in CHANNELS:
        g = gains.table(ch, "a table of channel gains")
        d = {k: g.number(k, POSITIVE) for k in ("delta0", "delta_inf", "rate", "alpha", "beta")}
        d["gamma"] = g.number("gamma", OPEN_UNIT)
        for k in ("k_s", "k_robust", "boundary"):
            d[k] = g.number(k, POSITIVE)
        if d["delta_inf"] > d["delta0"]:
            g.fail("delta_inf", f"value {show(d['delta_inf'])} is not allowed (expected <= delta0 = {show(d['delta0'])})")
        g.finish()
        c["gains"].append(d)
    gains.finish()

    fs = top.table("failsafe")
    fs_data = {"max_position_m": 1000.0, "max_speed_m_s": 50.0, "max_tilt_rad": 1.3, "max_rate_rad_s": 35.0,
               "stale_timeout_us": 0}
    if fs is not None:
        fs_data["max_position_m"] = fs.number("max_position_m", POSITIVE, 1000.0)
        fs_data["max_speed_m_s"] = fs.number("max_speed_m_s", POSITIVE, 50.0)
        fs_data["max_tilt_rad"] = fs.number("max_tilt_rad", TILT, 1.3)
        fs_data["max_rate_rad_s"] = fs.number("max_rate_rad_s", POSITIVE, 35.0)
        fs_data["stale_timeout_us"] = fs.integer("stale_timeout_us", 0, 1_000_000, 0)
        fs.finish()
    c["failsafe"] = fs_data
    top.finish()
    return c


def f(v):
    """A float literal with the host's rounding: the double the TOML holds, cast to float."""
    return f"static_cast<float>({float(v)!r})"


def vec(values):
    return "{" + ", ".join(f(x) for x in values) + "}"


def render(c, source):
    name = c["name"]
    switching = {"sign": "Sign", "sat": "Sat", "tanh": "Tanh"}[c["switching"]]
    lines = []
    w = lines.append
    w("#pragma once")
    w("/// @file")
    w(f"/// Vehicle '{name}' for firmware images: generated by tools/board_gen.py from {source}.")
    w("/// Do not edit; edit the TOML. The values are constexpr; TaskConfig itself holds Eigen vectors, which are not")
    w("/// literal types, so taskConfig() assembles it from them at run time (no heap, no I/O).")
    w("")
    w("#include <array>")
    w("#include <cstdint>")
    w("")
    w('#include "funnelfc/task/task_config.hpp"')
    w("")
    w("namespace funnelfc::vehicle {")
    w("")
    w(f'inline constexpr const char* kName = "{name}";')
    w(f"inline constexpr std::uint32_t kFileControlRateHz = {c['rate_hz']};  ///< control_rate_hz of the file (SITL)")
    w(f"inline constexpr std::uint32_t kPositionDivider = {c['position_divider']};")
    w(f"inline constexpr float kMassKg = {f(c['mass_kg'])};")
    w(f"inline constexpr float kGravity = {f(c['gravity'])};")
    w(f"inline constexpr std::array<float, 3> kInertia = {vec(c['inertia'])};")
    w(f"inline constexpr std::array<float, 3> kLinearDrag = {vec(c['linear_drag'])};")
    w(f"inline constexpr std::array<float, 3> kAngularDrag = {vec(c['angular_drag'])};")
    w(f"inline constexpr float kArmM = {f(c['arm_m'])};")
    w(f"inline constexpr float kThrustCoeff = {f(c['thrust_coeff'])};")
    w(f"inline constexpr float kDragTorqueCoeff = {f(c['drag_torque_coeff'])};")
    w(f"inline constexpr float kOmegaMin = {f(c['omega_min'])};")
    w(f"inline constexpr float kOmegaMax = {f(c['omega_max'])};")
    w(f"inline constexpr float kMotorTimeConstantS = {f(c['motor_time_constant_s'])};  ///< plant only")
    w(f"inline constexpr std::array<float, 4> kEfficiencyEstimate = {vec(c['efficiency'])};")
    w(f"inline constexpr std::array<float, 3> kAccelMax = {vec(c['accel_max'])};")
    w(f"inline constexpr std::array<float, 3> kTorqueMax = {vec(c['torque_max'])};")
    w(f"inline constexpr float kTiltMaxRad = {f(c['tilt_max'])};")
    w(f"inline constexpr float kMinVerticalAccel = {f(c['min_vertical_accel'])};")
    w(f"inline constexpr control::Switching kSwitching = control::Switching::{switching};")
    w(f"inline constexpr float kEpsilon = {f(c['epsilon'])};")
    w(f"inline constexpr float kFunnelGuard = {f(c['funnel_guard'])};")
    w(f"inline constexpr float kRecoveryRatio = {f(c['recovery_ratio'])};")
    w(f"inline constexpr bool kWidenInitialFunnel = {'true' if c['widen_initial_funnel'] else 'false'};")
    w(f"inline constexpr float kFilterNaturalFrequency = {f(c['filter_natural_frequency'])};")
    w(f"inline constexpr float kFilterDamping = {f(c['filter_damping'])};")
    w("")
    w("/// Gains of one channel, in ChannelGains' order.")
    w("struct GainsData {")
    w("  float delta0, delta_inf, rate, alpha, beta, gamma, k_s, k_robust, boundary;")
    w("};")
    w("/// x, y, z, roll, pitch, yaw.")
    w("inline constexpr std::array<GainsData, 6> kGains = {{")
    for ch, g in zip(CHANNELS, c["gains"]):
        vals = ", ".join(f(g[k]) for k in ("delta0", "delta_inf", "rate", "alpha", "beta", "gamma", "k_s",
                                            "k_robust", "boundary"))
        w(f"    {{{vals}}},  // {ch}")
    w("}};")
    fs = c["failsafe"]
    w("")
    w(f"inline constexpr float kFailsafeMaxPositionM = {f(fs['max_position_m'])};")
    w(f"inline constexpr float kFailsafeMaxSpeedMS = {f(fs['max_speed_m_s'])};")
    w(f"inline constexpr float kFailsafeMaxTiltRad = {f(fs['max_tilt_rad'])};")
    w(f"inline constexpr float kFailsafeMaxRateRadS = {f(fs['max_rate_rad_s'])};")
    w(f"inline constexpr std::uint32_t kFailsafeStaleTimeoutUs = {fs['stale_timeout_us']};")
    w("")
    w("/// The task configuration of this vehicle at @p rate_hz (the board's loop rate); trajectory at its default.")
    w("[[nodiscard]] inline task::TaskConfig taskConfig(std::uint32_t rate_hz) {")
    w("  task::TaskConfig t{};")
    w("  control::ControllerConfig& c = t.controller;")
    w("  c.vehicle.mass_kg = kMassKg;")
    w("  c.vehicle.gravity = kGravity;")
    w("  c.vehicle.inertia = {kInertia[0], kInertia[1], kInertia[2]};")
    w("  c.vehicle.linear_drag = {kLinearDrag[0], kLinearDrag[1], kLinearDrag[2]};")
    w("  c.vehicle.angular_drag = {kAngularDrag[0], kAngularDrag[1], kAngularDrag[2]};")
    w("  c.mixer.arm_m = kArmM;")
    w("  c.mixer.thrust_coeff = kThrustCoeff;")
    w("  c.mixer.drag_torque_coeff = kDragTorqueCoeff;")
    w("  c.mixer.omega_min = kOmegaMin;")
    w("  c.mixer.omega_max = kOmegaMax;")
    w("  c.mixer.efficiency = kEfficiencyEstimate;")
    w("  c.limits.accel_max = {kAccelMax[0], kAccelMax[1], kAccelMax[2]};")
    w("  c.limits.torque_max = {kTorqueMax[0], kTorqueMax[1], kTorqueMax[2]};")
    w("  c.limits.tilt_max_rad = kTiltMaxRad;")
    w("  c.limits.min_vertical_accel = kMinVerticalAccel;")
    w("  for (std::size_t i = 0; i < kGains.size(); ++i) {")
    w("    const GainsData& g = kGains[i];")
    w("    c.gains[i].funnel = {g.delta0, g.delta_inf, g.rate};")
    w("    c.gains[i].alpha = g.alpha;")
    w("    c.gains[i].beta = g.beta;")
    w("    c.gains[i].gamma = g.gamma;")
    w("    c.gains[i].k_s = g.k_s;")
    w("    c.gains[i].k_robust = g.k_robust;")
    w("    c.gains[i].boundary = g.boundary;")
    w("  }")
    w("  c.settings.switching = kSwitching;")
    w("  c.settings.epsilon = kEpsilon;")
    w("  c.settings.funnel_guard = kFunnelGuard;")
    w("  c.settings.recovery_ratio = kRecoveryRatio;")
    w("  c.settings.widen_initial_funnel = kWidenInitialFunnel;")
    w("  c.filter_natural_frequency = kFilterNaturalFrequency;")
    w("  c.filter_damping = kFilterDamping;")
    w("  t.rate_hz = rate_hz;")
    w("  t.position_divider = kPositionDivider;")
    w("  t.sensor_limits = {kFailsafeMaxPositionM, kFailsafeMaxSpeedMS, kFailsafeMaxTiltRad, kFailsafeMaxRateRadS,")
    w("                     kFailsafeStaleTimeoutUs};")
    w("  return t;")
    w("}")
    w("")
    w("}  // namespace funnelfc::vehicle")
    return "\n".join(lines) + "\n"


def main(argv):
    parser = argparse.ArgumentParser(description="Vehicle TOML -> constexpr C++ header for firmware images")
    parser.add_argument("toml", help="board_configs/<vehicle>/board.toml")
    parser.add_argument("-o", "--output", required=True, help="header to write")
    parser.add_argument("--source-name", help="how the header names its source (default: the path given)")
    args = parser.parse_args(argv)
    try:
        config = load(args.toml)
    except BoardError as e:
        print(f"board_gen: {e}", file=sys.stderr)
        return 1
    text = render(config, args.source_name or args.toml)
    # Written through a temporary file: a failed run never leaves a partial header behind.
    directory = os.path.dirname(os.path.abspath(args.output))
    os.makedirs(directory, exist_ok=True)
    tmp = args.output + ".tmp"
    with open(tmp, "w", encoding="utf-8") as out:
        out.write(text)
    os.replace(tmp, args.output)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
