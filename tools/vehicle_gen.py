#!/usr/bin/env python3
"""Vehicle generator: turns a vehicle file (board_configs/<vehicle>/vehicle.toml) and the reference of a scenario
file (sim_host/scenarios/<name>.toml) into a C++ header with the image's configuration as a `constexpr
task::TaskConfig`, for firmware images.

This script only parses: the fields it knows, their types (numbers, integers, strings, flags), array lengths,
unknown keys refused; a file that fails that gets one line naming the file, the field and the value, exit status 1
and no header. The ranges and cross-checks are the firmware's (firmware/task/include/funnelfc/task/
config_validation.hpp): the header static_asserts task::validateConfig() on the configuration, so a value that
breaks a rule fails the image's build with an error naming the files, and a note naming the field, the rule and
the value (task::ConfigAccepted<...>).

Usage: tools/vehicle_gen.py <vehicle.toml> --scenario <scenario.toml> -o <vehicle.hpp> [--rate-header <rate.hpp>]
       [--scenario-settings]
"""

import argparse
import math
import os
import re
import struct
import sys
import tomllib

CHANNELS = ("x", "y", "z", "roll", "pitch", "yaw")


class VehicleFileError(Exception):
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


class Table:
    """One TOML table; every key asked for becomes known, finish() refuses the others."""

    def __init__(self, data, path, file):
        self.data, self.path, self.file, self.known = data, path, file, []

    def field(self, key):
        return f"{self.path}.{key}" if self.path else key

    def fail(self, key, what):
        raise VehicleFileError(f"{self.file}: field '{self.field(key)}': {what}")

    def _get(self, key):
        if key not in self.known:
            self.known.append(key)
        return self.data.get(key)

    def has(self, key):
        """Whether the table sets @p key (which becomes known)."""
        return self._get(key) is not None

    def number(self, key, default=None):
        """Any number (also inf and nan): its range is task::validateConfig()'s."""
        v = self._get(key)
        if v is None:
            if default is None:
                self.fail(key, "missing (expected a number)")
            return float(default)
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            self.fail(key, f"value {show(v)} has the wrong type (expected a number)")
        return float(v)

    def numbers(self, key, count, default=None):
        v = self._get(key)
        expected = f"an array of {count} numbers"
        if v is None:
            if default is not None:
                return list(default)
            self.fail(key, f"missing (expected {expected})")
        if not isinstance(v, list) or len(v) != count:
            self.fail(key, f"value {show(v)} is not allowed (expected {expected})")
        out = []
        for i, item in enumerate(v):
            if isinstance(item, bool) or not isinstance(item, (int, float)):
                self.fail(key, f"element {i} {show(item)} has the wrong type (expected a number)")
            out.append(float(item))
        return out

    def integer(self, key, default=None):
        """An integer that fits a std::uint32_t: its range is task::validateConfig()'s."""
        v = self._get(key)
        expected = "an integer in [0, 4294967295]"
        if v is None:
            if default is None:
                self.fail(key, f"missing (expected {expected})")
            return default
        if isinstance(v, bool) or not isinstance(v, int):
            self.fail(key, f"value {show(v)} has the wrong type (expected {expected})")
        if v < 0 or v > 0xFFFFFFFF:
            self.fail(key, f"value {v} is not allowed (expected {expected})")
        return v

    def flag(self, key, default=None):
        v = self._get(key)
        if v is None:
            if default is not None:
                return default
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

    def choice(self, key, allowed, default=None):
        expected = "one of " + ", ".join(f'"{a}"' for a in allowed)
        v = self._get(key)
        if v is None:
            if default is not None:
                return default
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


def read_toml(path):
    try:
        with open(path, "rb") as f:
            return tomllib.load(f)
    except FileNotFoundError:
        raise VehicleFileError(f"{path}: cannot read the file (no such file)") from None
    except IsADirectoryError:
        raise VehicleFileError(f"{path}: cannot read the file (not a regular file)") from None
    except tomllib.TOMLDecodeError as e:
        raise VehicleFileError(f"{path}: not valid TOML ({e})") from None


def load(path):
    """Parses @p path (types, lengths, unknown keys); returns a dict of the configuration, its values unchecked."""
    root = read_toml(path)
    top = Table(root, "", path)
    c = {}

    v = top.table("vehicle", "a [vehicle] table with name")
    c["name"] = v.text("name")
    if not c["name"].isidentifier():
        v.fail("name", f"value {show(c['name'])} is not allowed (expected a C++ identifier: letters, digits, _)")
    v.text("description", "")
    c["mass_kg"] = v.number("mass_kg")
    c["gravity"] = v.number("gravity_m_s2")
    c["inertia"] = v.numbers("inertia_kg_m2", 3)
    c["arm_m"] = v.number("arm_m")
    c["thrust_coeff"] = v.number("thrust_coeff")
    c["drag_torque_coeff"] = v.number("drag_torque_coeff")
    c["linear_drag"] = v.numbers("linear_drag", 3)
    c["angular_drag"] = v.numbers("angular_drag", 3)
    v.finish()

    r = top.table("rotors", "a [rotors] table")
    c["omega_min"] = r.number("omega_min_rad_s")
    c["omega_max"] = r.number("omega_max_rad_s")
    r.number("motor_time_constant_s")  # the plant's (SITL) alone: not part of the image
    c["efficiency"] = r.numbers("efficiency_estimate", 4)
    r.finish()

    read_limits(top.table("limits", "a [limits] table"), c, override=False)
    read_controller(top.table("controller", "a [controller] table"), c, override=False)
    read_gains(top, c, override=False)
    c["failsafe"] = {"max_position_m": 1000.0, "max_speed_m_s": 50.0, "max_tilt_rad": 1.3, "max_rate_rad_s": 35.0,
                     "stale_timeout_us": 0}
    c["raw_failsafe"] = {}
    read_failsafe(top.table("failsafe"), c)
    c["state_source"] = "truth"
    c["estimator"] = {}
    read_estimator(top.table("estimator"), c)
    c["pid"] = px4_default_gains(c)
    read_pid(top.table("pid_cascade"), c)
    top.finish()
    return c


# The sections a vehicle file and a scenario's settings share, read as the host reads them
# (sim_host/config/src/scenario.cpp): a vehicle file's required (override=False), a scenario's each an override of
# the value before (override=True; a key left out keeps it).

def read_limits(t, c, override):
    if t is None:
        return
    keep = (lambda k: c[k]) if override else (lambda k: None)
    c["accel_max"] = t.numbers("accel_max_m_s2", 3, keep("accel_max"))
    c["torque_max"] = t.numbers("torque_max_nm", 3, keep("torque_max"))
    c["tilt_max"] = t.number("tilt_max_rad", keep("tilt_max"))
    c["min_vertical_accel"] = t.number("min_vertical_accel_m_s2", keep("min_vertical_accel"))
    # Optional everywhere: the configured limits unless a file says otherwise.
    c["accel_from_thrust"] = t.flag("accel_from_thrust", c.get("accel_from_thrust", False))
    c["thrust_reserve"] = t.number("thrust_reserve", c.get("thrust_reserve", 0.25))
    t.finish()


def read_controller(t, c, override):
    if t is None:
        return
    keep = (lambda k: c[k]) if override else (lambda k: None)
    # Optional everywhere: the paper's law unless a file says otherwise.
    c["kind"] = t.choice("kind", ("ppc_nftsmc", "nftsmc", "pid_cascade"), c.get("kind", "ppc_nftsmc"))
    # Optional everywhere: the robust variant unless a file says otherwise (as the host's loader).
    c["variant"] = t.choice("variant", ("paper", "robust"), c.get("variant", "robust"))
    c["switching"] = t.choice("switching", ("sign", "sat", "tanh"), keep("switching"))
    c["epsilon"] = t.number("epsilon", keep("epsilon"))
    c["funnel_guard"] = t.number("funnel_guard", keep("funnel_guard"))
    c["recovery_ratio"] = t.number("funnel_recovery_ratio", keep("recovery_ratio"))
    c["widen_initial_funnel"] = t.flag("widen_initial_funnel", keep("widen_initial_funnel"))
    # Optional everywhere: the paper's tilt about the desired heading unless a file says otherwise.
    c["measured_heading"] = t.flag("measured_heading", c.get("measured_heading", False))
    c["yaw_rebase_rad"] = t.number("yaw_rebase_rad", c.get("yaw_rebase_rad", 0.0))
    c["yaw_return_rad_s"] = t.number("yaw_return_rad_s", c.get("yaw_return_rad_s", 0.1))
    c["filter_natural_frequency"] = t.number("filter_natural_frequency_rad_s", keep("filter_natural_frequency"))
    c["filter_damping"] = t.number("filter_damping", keep("filter_damping"))
    c["rate_hz"] = t.integer("control_rate_hz", keep("rate_hz"))
    # Optional everywhere: 1 (the position loop at the control rate) unless a file says otherwise.
    c["position_divider"] = t.integer("position_divider", c.get("position_divider", 1))
    t.finish()


def read_gains(parent, c, override):
    gains = parent.table("gains", None if override else
                         "a table with one sub-table per channel: x, y, z, roll, pitch, yaw")
    if gains is None:
        return
    if not override:
        c["gains"] = [{} for _ in CHANNELS]
    for ch, current in zip(CHANNELS, c["gains"]):
        g = gains.table(ch, None if override else "a table of channel gains")
        if g is None:
            continue
        for k in GAIN_FIELDS:
            current[k] = g.number(k, current[k] if override else None)
        # Optional everywhere: the paper's law (nothing learned) unless a file says otherwise.
        for k, default in ADAPTATION_FIELDS:
            current[k] = g.number(k, current.get(k, default))
        g.finish()
    gains.finish()


RAW_FAILSAFE_FIELDS = (("max_gyro_rad_s", "number"), ("max_accel_m_s2", "number"), ("fix_timeout_us", "integer"),
                       ("max_rejected_fixes", "integer"))
ESTIMATOR_FIELDS = ("gyro_noise_density", "accel_noise_density", "gyro_bias_walk", "accel_bias_walk",
                    "fix_horizontal_sigma_m", "fix_vertical_sigma_m", "fix_yaw_sigma_rad", "fix_velocity_sigma_m_s",
                    "gate_sigma", "initial_tilt_sigma_rad", "initial_yaw_sigma_rad", "initial_velocity_sigma_m_s",
                    "initial_gyro_bias_sigma_rad_s", "initial_accel_bias_sigma_m_s2", "output_time_constant_s")


def read_failsafe(t, c):
    """[failsafe]: optional, every field an override. The raw-sensor limits are kept only when given (the
    firmware's defaults stand for the others)."""
    if t is None:
        return
    fs = c["failsafe"]
    for k in ("max_position_m", "max_speed_m_s", "max_tilt_rad", "max_rate_rad_s"):
        fs[k] = t.number(k, fs[k])
    fs["stale_timeout_us"] = t.integer("stale_timeout_us", fs["stale_timeout_us"])
    for k, kind in RAW_FAILSAFE_FIELDS:
        if t.has(k):
            c["raw_failsafe"][k] = t.number(k) if kind == "number" else t.integer(k)
    t.finish()


def read_estimator(t, c):
    """[estimator]: what the task flies on and the filter's tuning; optional, every field an override, kept only
    when given (EstimatorConfig's defaults stand for the others)."""
    if t is None:
        return
    c["state_source"] = t.choice("source", ("truth", "estimator"), c["state_source"])
    for k in ESTIMATOR_FIELDS + ("covariance_divider",):
        if t.has(k):
            c["estimator"][k] = t.integer(k) if k == "covariance_divider" else t.number(k)
    t.finish()


PID_HEADER = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))),
                          "firmware/control/include/funnelfc/control/pid_cascade.hpp")
PID_FIELD = re.compile(r"^\s*(float|Vec3)\s+(\w+)\s*(?:=\s*([^;{}]+?)F;|\{([^}]*)\};)", re.M)


def read_pid_fields(header=PID_HEADER):
    """[pid_cascade]: the fields of PidCascadeGains and their defaults (PX4's), read from its declaration so that
    the struct is the one list: ((key, count), ...) in declaration order and {key: default}."""
    with open(header, encoding="utf-8") as f:
        text = f.read()
    start = text.index("struct PidCascadeGains {")
    body = text[start:text.index("\n};", start)]
    fields, defaults = [], {}
    for m in PID_FIELD.finditer(body):
        kind, key, scalar, vector = m.groups()
        if kind == "float":
            fields.append((key, 1))
            defaults[key] = float(scalar)
        else:
            values = [float(v.strip().rstrip("F")) for v in vector.split(",")]
            if len(values) != 3:
                raise SystemExit(f"vehicle_gen: {header}: PidCascadeGains::{key} has {len(values)} values, expected 3")
            fields.append((key, 3))
            defaults[key] = values
    return tuple(fields), defaults


# px4_default_gains() is px4DefaultGains(): PX4's defaults, the torque scale the vehicle's torque limits, the
# velocity integrator limit its gravity. The generated image checks the count (PID_FIELDS' floats = the struct's).
PID_FIELDS, PX4_DEFAULTS = read_pid_fields()


def px4_default_gains(c):
    g = dict(PX4_DEFAULTS)
    g["torque_scale_nm"] = list(c["torque_max"])
    g["vel_i_limit"] = [c["gravity"]] * 3
    return g


def read_pid(t, c):
    """[pid_cascade]: optional everywhere, every key an override of the value before."""
    if t is None:
        return
    for k, n in PID_FIELDS:
        if t.has(k):
            c["pid"][k] = t.number(k) if n == 1 else t.numbers(k, n)
    t.finish()


GAIN_FIELDS = ("delta0", "delta_inf", "rate", "alpha", "beta", "gamma", "k_s", "k_robust", "boundary")
# control::ChannelAdaptation, in declaration order, with its defaults.
ADAPTATION_FIELDS = (("bias_rate", 0.0), ("k_rate", 0.0), ("k_leak", 0.5))
AXES = ("x", "y", "z", "yaw")
AXIS_FIELDS = (("offset", "offset"), ("slope", "slope"), ("amplitude", "amplitude"), ("omega", "omega_rad_s"),
               ("phase", "phase_rad"))
# What of a scenario the image takes: the reference it flies and the true efficiencies of its first fault (the
# on-board model's). Sections that would change the controller are refused, the image flies the vehicle file's;
# unless the image is generated with the scenario's settings (--scenario-settings), which then override the
# vehicle file's as they do in SITL. The scenario's other sections ([plant], [sensors], [initial], disturbances)
# are the host's alone.
SCENARIO_SETTINGS = ("controller", "gains", "limits", "failsafe", "estimator", "pid_cascade")


def apply_scenario_settings(path, c):
    """Overrides @p c with the settings sections of scenario @p path (types and unknown keys checked)."""
    top = Table(read_toml(path), "", path)
    read_controller(top.table("controller"), c, override=True)
    read_gains(top, c, override=True)
    read_limits(top.table("limits"), c, override=True)
    read_failsafe(top.table("failsafe"), c)
    read_estimator(top.table("estimator"), c)
    read_pid(top.table("pid_cascade"), c)


def load_reference(path, settings=False):
    """The reference and the first fault's efficiencies of scenario @p path (types and unknown keys checked);
    @p settings: its settings sections are taken (apply_scenario_settings), else refused."""
    root = read_toml(path)
    top = Table(root, "", path)
    for section in () if settings else SCENARIO_SETTINGS:
        if section in root:
            top.fail(section, "not possible in the image's scenario (the image flies the vehicle file's "
                              f"[{section}]: change it there, give the image a scenario without it, or generate "
                              "it with --scenario-settings)")
    axes = []
    reference = top.table("reference")
    for axis in AXES:
        t = reference.table(axis) if reference is not None else None
        a = {}
        for name, key in AXIS_FIELDS:
            a[name] = t.number(key, 0.0) if t is not None else 0.0
        if t is not None:
            t.finish()
        axes.append(a)
    if reference is not None:
        reference.finish()
    fault = [1.0, 1.0, 1.0, 1.0]
    faults = root.get("faults", [])
    if not isinstance(faults, list) or any(not isinstance(x, dict) for x in faults):
        top.fail("faults", f"value {show(faults)} has the wrong type (expected an array of tables, [[faults]])")
    if faults:
        first = min(faults, key=lambda x: x.get("time_s", 0.0) if isinstance(x.get("time_s"), (int, float)) else 0.0)
        ft = Table(first, "faults[0]", path)
        ft.number("time_s")
        fault = ft.numbers("efficiency", 4)
        ft.finish()
    return {"axes": axes, "fault_efficiency": fault}


FLT_MAX = 3.4028234663852886e38


def f(v):
    """A float literal with the host's rounding: the double the TOML holds, cast to float (inf and nan as such)."""
    v = float(v)
    if math.isnan(v):
        return "std::numeric_limits<float>::quiet_NaN()"
    try:
        struct.pack("<f", v)  # OverflowError when the double is beyond the float range
    except OverflowError:
        v = math.inf if v > 0 else -math.inf
    if math.isinf(v):
        return ("-" if v < 0 else "") + "std::numeric_limits<float>::infinity()"
    return f"static_cast<float>({v!r})"


def vec(values):
    return "{" + ", ".join(f(x) for x in values) + "}"


def render(c, ref, source, scenario_source):
    name = c["name"]
    switching = {"sign": "Sign", "sat": "Sat", "tanh": "Tanh"}[c["switching"]]
    lines = []
    w = lines.append
    w("#pragma once")
    w("/// @file")
    w(f"/// Vehicle '{name}' for firmware images: generated by tools/vehicle_gen.py from {source} and the reference")
    w(f"/// of {scenario_source}. Do not edit; edit the TOML. The configuration is constexpr and checked at compile")
    w("/// time by the firmware's own rules (task::validateConfig).")
    w("")
    w("#include <array>")
    w("#include <cstdint>")
    w("#include <limits>")
    w("")
    w('#include "funnelfc/control/robust_variant.hpp"')
    w('#include "funnelfc/generated/vehicle_rate.hpp"')
    w('#include "funnelfc/task/config_validation.hpp"')
    w('#include "funnelfc/task/task_config.hpp"')
    w("")
    w("namespace funnelfc::vehicle {")
    w("")
    w(f'inline constexpr const char* kName = "{name}";')
    w("")
    w("/// What the image flies: the vehicle file's model, limits, gains, rate, failsafe limits and state source, the")
    w("/// scenario's reference (and its settings, with --scenario-settings). One aggregate initializer, no")
    w("/// assignments: GCC 12's constant evaluation of an assignment to an element of a default-initialized")
    w("/// std::array member can corrupt that default for the whole translation unit.")
    w("inline constexpr task::TaskConfig kTaskConfig{")
    robust = c["variant"] == "robust" and c["kind"] == "ppc_nftsmc"  # the variant is of the paper's law
    if robust:
        w("    // [controller] variant = \"robust\": the numbers below as control::robustVariant() flies them.")
    w("    .controller =" + (" control::robustVariant(control::ControllerConfig" if robust else ""))
    w("        {")
    kind = {"ppc_nftsmc": "PpcNftsmc", "nftsmc": "Nftsmc", "pid_cascade": "PidCascade"}[c["kind"]]
    w(f"            .kind = control::ControllerKind::{kind},")
    w(f"            .vehicle = {{.mass_kg = {f(c['mass_kg'])},")
    w(f"                        .gravity = {f(c['gravity'])},")
    w(f"                        .inertia = {vec(c['inertia'])},")
    w(f"                        .linear_drag = {vec(c['linear_drag'])},")
    w(f"                        .angular_drag = {vec(c['angular_drag'])}}},")
    w(f"            .mixer = {{.arm_m = {f(c['arm_m'])},")
    w(f"                      .thrust_coeff = {f(c['thrust_coeff'])},")
    w(f"                      .drag_torque_coeff = {f(c['drag_torque_coeff'])},")
    w(f"                      .omega_min = {f(c['omega_min'])},")
    w(f"                      .omega_max = {f(c['omega_max'])},")
    w(f"                      .efficiency = {vec(c['efficiency'])}}},")
    w(f"            .limits = {{.accel_max = {vec(c['accel_max'])},")
    w(f"                       .torque_max = {vec(c['torque_max'])},")
    w(f"                       .tilt_max_rad = {f(c['tilt_max'])},")
    w(f"                       .min_vertical_accel = {f(c['min_vertical_accel'])},")
    w(f"                       .accel_from_thrust = {'true' if c.get('accel_from_thrust', False) else 'false'},")
    w(f"                       .thrust_reserve = {f(c.get('thrust_reserve', 0.25))}}},")
    w("            .gains = {{")
    for ch, g in zip(CHANNELS, c["gains"]):
        w(f"                {{{{{f(g['delta0'])}, {f(g['delta_inf'])}, {f(g['rate'])}}},  // {ch}")
        w(f"                 {f(g['alpha'])}, {f(g['beta'])}, {f(g['gamma'])},")
        w(f"                 {f(g['k_s'])}, {f(g['k_robust'])}, {f(g['boundary'])}}},")
    w("            }},")
    w(f"            .settings = {{.switching = control::Switching::{switching},")
    w(f"                         .epsilon = {f(c['epsilon'])},")
    w(f"                         .funnel_guard = {f(c['funnel_guard'])},")
    w(f"                         .recovery_ratio = {f(c['recovery_ratio'])},")
    w(f"                         .widen_initial_funnel = {'true' if c['widen_initial_funnel'] else 'false'}}},")
    w(f"            .filter_natural_frequency = {f(c['filter_natural_frequency'])},")
    w(f"            .filter_damping = {f(c['filter_damping'])},")
    pid = ", ".join(f"{'.' + k} = {f(c['pid'][k]) if n == 1 else vec(c['pid'][k])}" for k, n in PID_FIELDS)
    w(f"            .pid = {{{pid}}},")
    w(f"            .measured_heading = {'true' if c.get('measured_heading', False) else 'false'},")
    w("            .adaptation = {{")
    for ch, g in zip(CHANNELS, c["gains"]):
        vals = ", ".join(f(g.get(k, default)) for k, default in ADAPTATION_FIELDS)
        w(f"                {{{vals}}},  // {ch}")
    w("            }},")
    w(f"            .yaw_rebase_rad = {f(c.get('yaw_rebase_rad', 0.0))},")
    w(f"            .yaw_return_rad_s = {f(c.get('yaw_return_rad_s', 0.1))},")
    w("        }" + (")," if robust else ","))
    w("    .trajectory = {.axes = {{")
    for axis, a in zip(AXES, ref["axes"]):
        vals = ", ".join(f(a[k]) for k, _ in AXIS_FIELDS)
        w(f"                       {{{vals}}},  // {axis}")
    w("                   }}},")
    w("    .rate_hz = kControlRateHz,")
    w(f"    .position_divider = {c['position_divider']}U,")
    fs = c["failsafe"]
    w(f"    .sensor_limits = {{.max_position_m = {f(fs['max_position_m'])},")
    w(f"                      .max_speed_m_s = {f(fs['max_speed_m_s'])},")
    w(f"                      .max_tilt_rad = {f(fs['max_tilt_rad'])},")
    w(f"                      .max_rate_rad_s = {f(fs['max_rate_rad_s'])},")
    raw = c["raw_failsafe"]
    raw_lines = [f"                      .{k} = {f(raw[k]) if kind == 'number' else str(raw[k]) + 'U'}"
                 for k, kind in RAW_FAILSAFE_FIELDS if k in raw]
    w(f"                      .stale_timeout_us = {fs['stale_timeout_us']}U" + ("," if raw_lines else "},"))
    for i, line in enumerate(raw_lines):
        w(line + ("," if i + 1 < len(raw_lines) else "},"))
    state_source = {"truth": "Truth", "estimator": "Estimator"}[c["state_source"]]
    w(f"    .state_source = task::StateSource::{state_source},")
    e = c["estimator"]
    given = [k for k in ESTIMATOR_FIELDS + ("covariance_divider",) if k in e]
    if given:
        w("    .estimator = {")
        for k in given:
            w(f"        .{k} = {str(e[k]) + 'U' if k == 'covariance_divider' else f(e[k])},")
        w("    },")
    w("};")
    w("/// Every gain of the cascade was written above: the fields tools/vehicle_gen.py read from the declaration.")
    w(f"static_assert(sizeof(control::PidCascadeGains) == {sum(n for _, n in PID_FIELDS)} * sizeof(float),")
    w('              "tools/vehicle_gen.py read every field of control::PidCascadeGains");')
    w("")
    w("/// The law's variant the configuration above was built with (`[controller] variant`).")
    w(f"inline constexpr control::LawVariant kLawVariant = control::LawVariant::{'Robust' if robust else 'Paper'};")
    w("")
    w("/// The true rotor efficiencies of the scenario's first fault (the on-board model's, after the image's fault).")
    w(f"inline constexpr std::array<float, 4> kFaultEfficiency = {vec(ref['fault_efficiency'])};")
    w("")
    w("/// The firmware's verdict on kTaskConfig: a refused configuration fails the build, the compiler's note")
    w("/// naming the field, the rule and the value (task::ConfigAccepted).")
    w("inline constexpr task::ConfigCheck kConfigCheck = task::validateConfig(kTaskConfig);")
    w("static_assert(task::ConfigAccepted<task::fieldText(kConfigCheck), task::expectedText(kConfigCheck),")
    w("                                   kConfigCheck.value, kConfigCheck.integer, kConfigCheck.bound>::ok,")
    w(f'              "vehicle {name}: {source} with the reference of {scenario_source} breaks a rule of "')
    w('              "task::validateConfig (field, rule and value: ConfigAccepted<...> above)");')
    w("")
    w("}  // namespace funnelfc::vehicle")
    return "\n".join(lines) + "\n"


def render_rate(c, source):
    return "\n".join([
        "#pragma once",
        "/// @file",
        f"/// The control rate of vehicle '{c['name']}' (controller.control_rate_hz of {source}): generated by",
        "/// tools/vehicle_gen.py, apart from the vehicle's configuration so that a board manifest can set its control",
        "/// timer from it without the controller's headers. Do not edit; edit the TOML.",
        "",
        "#include <cstdint>",
        "",
        "namespace funnelfc::vehicle {",
        f"inline constexpr std::uint32_t kControlRateHz = {c['rate_hz']}U;  ///< [Hz]",
        "}  // namespace funnelfc::vehicle",
        "",
    ])


def write_atomically(path, text):
    # Written through a temporary file: a failed run never leaves a partial header behind.
    directory = os.path.dirname(os.path.abspath(path))
    os.makedirs(directory, exist_ok=True)
    tmp = path + ".tmp"
    with open(tmp, "w", encoding="utf-8") as out:
        out.write(text)
    os.replace(tmp, path)


def check_variant(c, source):
    """The robust variant's rule sets the learning rates, the heading, the yaw rebase and the thrust-margin limits: a
    value of the file's own for any of them would be lost, so it is refused with the variant (as the host's loader
    does). Only where the rule applies (kind ppc_nftsmc)."""
    if c["variant"] != "robust" or c["kind"] != "ppc_nftsmc":
        return
    key = None
    for ch, g in zip(CHANNELS, c["gains"]):
        for name, default in ADAPTATION_FIELDS:
            if key is None and g.get(name, default) != default:
                key = f"gains.{ch}.{name}"
    for name, field, default in (("controller.measured_heading", "measured_heading", False),
                                 ("controller.yaw_rebase_rad", "yaw_rebase_rad", 0.0),
                                 ("limits.accel_from_thrust", "accel_from_thrust", False),
                                 ("limits.thrust_reserve", "thrust_reserve", 0.25)):
        if key is None and c.get(field, default) != default:
            key = name
    if key is not None:
        raise VehicleFileError(f"{source}: field 'controller.variant': value \"robust\" is not allowed with {key} "
                               "set (expected variant = \"paper\" with settings of the file's own, or none: the "
                               "variant's rule sets them)")


def main(argv):
    parser = argparse.ArgumentParser(description="Vehicle TOML -> constexpr C++ header for firmware images")
    parser.add_argument("toml", help="board_configs/<vehicle>/vehicle.toml")
    parser.add_argument("--scenario", required=True, help="the scenario whose reference the image flies")
    parser.add_argument("-o", "--output", required=True, help="header to write")
    parser.add_argument("--rate-header", help="also write the control-rate header here "
                                              "(default: vehicle_rate.hpp beside the output)")
    parser.add_argument("--source-name", help="how the header names its source (default: the path given)")
    parser.add_argument("--scenario-name", help="how the header names the scenario (default: the path given)")
    parser.add_argument("--scenario-settings", action="store_true",
                        help="take the scenario's [controller], [gains], [limits], [failsafe] and [estimator] over "
                             "the vehicle file's, as SITL does (default: refuse a scenario that has them)")
    args = parser.parse_args(argv)
    try:
        config = load(args.toml)
        check_variant(config, args.toml)  # the vehicle alone, as the host's loader checks it first
        reference = load_reference(args.scenario, args.scenario_settings)
        if args.scenario_settings:
            apply_scenario_settings(args.scenario, config)
            check_variant(config, args.scenario)
    except VehicleFileError as e:
        print(f"vehicle_gen: {e}", file=sys.stderr)
        return 1
    source = args.source_name or args.toml
    rate_header = args.rate_header or os.path.join(os.path.dirname(os.path.abspath(args.output)), "vehicle_rate.hpp")
    write_atomically(rate_header, render_rate(config, source))
    write_atomically(args.output, render(config, reference, source, args.scenario_name or args.scenario))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
