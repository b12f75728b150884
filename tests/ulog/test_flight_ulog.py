#!/usr/bin/python3
"""flight.ulg of real runs, read by the tests' own ULog reader (ulog_check.py, independent of funnelfc's writer and
reader): the paper run in SITL (lockstep) and a real-time run keep every rule and pass `funnel-log check`; their
vehicle_local_position and vehicle_attitude equal telemetry.csv's position and attitude after the documented frame
conversion (x, -y, -z; roll, -pitch, -yaw) to float precision, one sample per row; the PX4 and funnelfc topics
and the parameters are there; `funnel-log export` writes one CSV per topic, timestamp first, unique columns, the
same values; `funnel-log info` names the topics; truncated and corrupt copies are refused by both readers with one
line, exit 2.

Usage: test_flight_ulog.py FUNNEL_SIM FUNNEL_LOG SOURCE_DIR"""

import csv
import math
import os
import struct
import subprocess
import sys
import tempfile
import unittest
import zlib

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import ulog_check  # noqa: E402

SIM, LOG, SRC = sys.argv[1:4] if len(sys.argv) >= 4 else ("", "", "")
PX4_TOPICS = ("vehicle_local_position", "vehicle_attitude", "vehicle_angular_velocity",
              "vehicle_local_position_setpoint", "actuator_motors", "vehicle_status")
OWN_TOPICS = ("funnelfc_channel", "funnelfc_control", "funnelfc_rotor_efficiency", "funnelfc_loop", "funnelfc_truth")


def run(*args, timeout=600):
    return subprocess.run(list(args), capture_output=True, text=True, timeout=timeout, check=False)


def rows(path):
    with open(path, newline="", encoding="utf-8") as f:
        return list(csv.DictReader(f))


def euler_ned(q):
    w, x, y, z = q
    roll = math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2 * (w * y - z * x))))
    yaw = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return roll, pitch, yaw


def angle_diff(a, b):
    return abs(math.remainder(a - b, 2 * math.pi))


class FlightUlog:
    """One run's folder, made once per class."""
    args = ()

    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory()
        cls.run_dir = os.path.join(cls.tmp.name, "run")
        r = run(SIM, "--scenario", os.path.join(SRC, "sim_host/scenarios/paper.toml"), "--out", cls.run_dir,
                "--quiet", *cls.args)
        assert r.returncode == 0, r.stderr
        cls.ulg = os.path.join(cls.run_dir, "flight.ulg")
        with open(cls.ulg, "rb") as f:
            cls.bytes = f.read()
        cls.log = ulog_check.parse(cls.bytes)
        cls.csv = rows(os.path.join(cls.run_dir, "telemetry.csv"))

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def test_the_file_keeps_every_rule_and_funnel_log_check_agrees(self):
        self.assertEqual(self.bytes[:7], ulog_check.MAGIC)
        self.assertEqual(self.bytes[18:19], b"B")
        r = run(LOG, "check", self.ulg)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("ok", r.stdout)
        self.assertFalse(os.path.exists(self.ulg + ".partial"))

    def test_the_px4_and_funnelfc_topics_info_and_parameters_are_there(self):
        names = {name for name, _ in self.log.subscriptions.values()}
        for topic in PX4_TOPICS + OWN_TOPICS:
            self.assertIn(topic, names)
            self.assertGreater(len(self.log.topic(topic)), 0, topic)
        channels = sorted(multi for name, multi in self.log.subscriptions.values() if name == "funnelfc_channel")
        self.assertEqual(channels, [0, 1, 2, 3, 4, 5])
        self.assertEqual(self.log.info["sys_name"], "funnelfc")
        self.assertEqual(self.log.info["ver_hw"], self.ver_hw)
        self.assertEqual(self.log.parameters["FFC_RATE_HZ"], 1000)
        self.assertGreater(self.log.parameters["FFC_X_KS"], 0.0)
        self.assertIn("MC_ROLLRATE_P", self.log.parameters)

    def test_position_and_attitude_equal_telemetry_csv_after_the_frame_conversion(self):
        position = self.log.topic("vehicle_local_position")
        attitude = self.log.topic("vehicle_attitude")
        self.assertEqual(len(position), len(self.csv))
        self.assertEqual(len(attitude), len(self.csv))
        for row, p, a in zip(self.csv, position, attitude):
            # telemetry.csv keeps 8 significant digits: equal to float precision, not bit for bit
            tol = lambda v: 1e-6 + 2e-7 * abs(v)  # noqa: E731
            x, y, z = float(row["x_m"]), float(row["y_m"]), float(row["z_m"])
            self.assertLessEqual(abs(p["x"] - x), tol(x))
            self.assertLessEqual(abs(p["y"] + y), tol(y))
            self.assertLessEqual(abs(p["z"] + z), tol(z))
            roll, pitch, yaw = euler_ned(a["q"])
            self.assertLess(angle_diff(roll, float(row["roll_rad"])), 2e-6)
            self.assertLess(angle_diff(pitch, -float(row["pitch_rad"])), 2e-6)
            self.assertLess(angle_diff(yaw, -float(row["yaw_rad"])), 2e-6)
            self.assertLess(angle_diff(p["heading"], yaw), 2e-6)
            self.assertAlmostEqual(sum(c * c for c in a["q"]), 1.0, places=6)

    def test_the_replay_records_are_one_per_period_with_crcs_as_documented(self):
        # flight_log.hpp: funnelfc_replay holds the schema's log fields and a CRC-32 (zlib's) of the bytes before it;
        # funnelfc_replay_end counts the records. Checked here from the format text alone.
        records = self.log.topic("funnelfc_replay")
        position = self.log.topic("vehicle_local_position")
        self.assertEqual(len(records), len(self.csv))
        fields = self.log.formats["funnelfc_replay"]
        self.assertEqual(fields[-1], ("uint32_t", 1, "crc"))
        self.assertEqual(sum(ulog_check.SIZES[k] * c for k, c, _ in fields), 188)
        for r, p in zip(records, position):
            raw = b"".join(struct.pack("<" + ulog_check.CODES[k] * c, *(r[f] if c > 1 else [r[f]]))
                           for k, c, f in fields[:-1])
            self.assertEqual(zlib.crc32(raw), r["crc"])
            self.assertEqual(r["timestamp"], p["timestamp"])
            self.assertEqual(r["position_m"], [p["x"], -p["y"], -p["z"]])  # the same floats, bit for bit
        (end,) = self.log.topic("funnelfc_replay_end")
        self.assertEqual(end["record_count"], len(records))
        (header,) = self.log.topic("funnelfc_replay_header")
        self.assertLessEqual(header["timestamp"], records[0]["timestamp"])
        self.assertEqual(self.log.info["replay_scenario"], "paper")

    def test_the_channels_carry_the_funnels_of_telemetry_csv(self):
        for multi, axis in enumerate(("x", "y", "z", "roll", "pitch", "yaw")):
            samples = self.log.topic("funnelfc_channel", multi)
            self.assertEqual(len(samples), len(self.csv))
            for row, s in list(zip(self.csv, samples))[::97]:
                for field, column in (("error", f"e_{axis}"), ("delta", f"delta_{axis}"), ("xi", f"xi_{axis}"),
                                      ("surface", f"s_{axis}")):
                    v = float(row[column])
                    self.assertLessEqual(abs(s[field] - v), 1e-6 + 2e-7 * abs(v), (axis, field))

    def test_export_writes_one_csv_per_topic_with_the_same_values(self):
        out = os.path.join(self.tmp.name, "export_" + type(self).__name__)
        r = run(LOG, "export", self.ulg, "--out", out)
        self.assertEqual(r.returncode, 0, r.stderr)
        files = sorted(os.listdir(out))
        self.assertIn("vehicle_local_position_0.csv", files)
        self.assertIn("funnelfc_channel_5.csv", files)
        self.assertIn("funnelfc_replay_0.csv", files)
        for name in files:
            with open(os.path.join(out, name), newline="", encoding="utf-8") as f:
                header = next(csv.reader(f))
            self.assertEqual(header[0], "timestamp", name)
            self.assertEqual(len(header), len(set(header)), name)
            self.assertFalse([c for c in header if c.startswith("_padding")], name)  # PX4: padding is not data
        exported = rows(os.path.join(out, "vehicle_attitude_0.csv"))
        samples = self.log.topic("vehicle_attitude")
        self.assertEqual(len(exported), len(samples))
        for row, s in list(zip(exported, samples))[::501]:
            self.assertEqual(int(row["timestamp"]), s["timestamp"])
            for i in range(4):
                # %.9g gives back the float bit for bit
                self.assertEqual(struct.pack("<f", float(row[f"q[{i}]"])), struct.pack("<f", s["q"][i]))
        again = run(LOG, "export", self.ulg, "--out", out)
        self.assertEqual(again.returncode, 2)  # an existing folder is kept unless --force
        self.assertEqual(len(again.stderr.strip().splitlines()), 1, again.stderr)
        r = run(LOG, "info", self.ulg)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("vehicle_local_position", r.stdout)
        self.assertIn("FFC_RATE_HZ", r.stdout)

    def test_truncated_and_corrupt_copies_are_refused_by_both_readers(self):
        # a cut inside a data message half-way through the file
        pos, middle = 16, None
        while pos < len(self.bytes):
            size = self.bytes[pos] | (self.bytes[pos + 1] << 8)
            if self.bytes[pos + 2] == ord("D") and pos > len(self.bytes) // 2:
                middle = pos + 5
                break
            pos += 3 + size
        self.assertIsNotNone(middle)
        cases = {"header": self.bytes[:10], "flag_bits": self.bytes[:30], "last_byte": self.bytes[:-1],
                 "middle": self.bytes[:middle],
                 "magic": b"X" + self.bytes[1:], "type": self.bytes[:18] + b"Z" + self.bytes[19:]}
        for name, data in cases.items():
            with self.subTest(case=name):
                path = os.path.join(self.tmp.name, f"bad_{name}.ulg")
                with open(path, "wb") as f:
                    f.write(data)
                r = run(LOG, "check", path)
                self.assertEqual(r.returncode, 2, (name, r.stdout))
                self.assertEqual(len(r.stderr.strip().splitlines()), 1, r.stderr)
                self.assertIn(path, r.stderr)
                with self.assertRaises(ulog_check.UlogError):
                    ulog_check.parse(data)
        r = run(LOG, "check", os.path.join(self.tmp.name, "missing.ulg"))
        self.assertEqual(r.returncode, 2)
        self.assertEqual(len(r.stderr.strip().splitlines()), 1, r.stderr)


class PaperRunInSitl(FlightUlog, unittest.TestCase):
    args = ()
    ver_hw = "SITL"


class RealTimeRun(FlightUlog, unittest.TestCase):
    args = ("--realtime", "--duration", "2")
    ver_hw = "SITL real time"


if __name__ == "__main__":
    unittest.main(argv=sys.argv[:1], verbosity=2)
