#!/usr/bin/python3
"""ros2/funnelfc_msgs, the ROS 2 interface package, against sim_host/dds/idl/funnelfc.idl: every struct is a .msg
with the same fields in the same order, of the same types (IDL to ROS 2: unsigned long long uint64, unsigned long
uint32, unsigned short uint16, octet uint8, float float32, boolean bool, string<N> string<=N, arrays, the nested
LoopStats), and the IDL's constants are the messages' (the enum CommandKind as uint32 constants of Command, the
same 32-bit value on the wire). The messages are parsed by Debian's rosidl tools (python3-rosidl's
rosidl_adapter), and `rosidl translate --to idl` (rosidl-tools, the first step of rosidl_generate_interfaces)
turns the package into IDL that rosidl_parser reads. package.xml and CMakeLists.txt name every message."""

import os
import re
import subprocess
import sys
import tempfile
import unittest

from rosidl_adapter.parser import parse_message_file
from rosidl_parser.parser import parse_idl_file
from rosidl_parser.definition import IdlLocator, Message

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
IDL = os.path.join(ROOT, "sim_host", "dds", "idl", "funnelfc.idl")
PKG = os.path.join(ROOT, "ros2", "funnelfc_msgs")
TYPES = {"unsigned long long": "uint64", "unsigned long": "uint32", "unsigned short": "uint16", "octet": "uint8",
         "float": "float32", "double": "float64", "boolean": "bool", "long": "int32", "long long": "int64",
         "short": "int16"}


def idl_model():
    """(structs, constants, enums) of funnelfc.idl: structs name -> [(type, name, array size, string bound)]."""
    text = re.sub(r"//[^\n]*", "", open(IDL, encoding="utf-8").read())
    structs = {}
    for name, body in re.findall(r"struct (\w+) \{(.*?)\};", text, re.S):
        fields = []
        for decl in filter(None, (d.strip() for d in body.split(";"))):
            m = re.fullmatch(r"([\w <>]+?)\s+(\w+)(?:\[(\d+)\])?", decl)
            assert m, decl
            kind, field, size = m.group(1), m.group(2), m.group(3)
            bound = None
            s = re.fullmatch(r"string<(\d+)>", kind)
            if s:
                kind, bound = "string", int(s.group(1))
            fields.append((kind, field, int(size) if size else None, bound))
        structs[name] = fields
    constants = {name: (TYPES[kind], int(value))
                 for kind, name, value in re.findall(r"const ([\w ]+?) (\w+) = (\d+);", text)}
    enums = {name: [m.strip() for m in members.split(",")] for name, members in re.findall(r"enum (\w+) \{(.*?)\};",
                                                                                           text, re.S)}
    return structs, constants, enums


class FunnelfcMsgs(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.structs, cls.constants, cls.enums = idl_model()
        cls.msgs = {}
        for name in cls.structs:
            path = os.path.join(PKG, "msg", name + ".msg")
            cls.msgs[name] = parse_message_file("funnelfc_msgs", path)

    def test_every_struct_is_a_message_and_every_message_a_struct(self):
        self.assertEqual(sorted(self.structs), ["Command", "LoopStats", "Status", "Telemetry"])
        files = sorted(f[:-4] for f in os.listdir(os.path.join(PKG, "msg")) if f.endswith(".msg"))
        self.assertEqual(files, sorted(self.structs))

    def test_fields_have_the_same_names_types_and_order(self):
        for name, fields in self.structs.items():
            msg = self.msgs[name]
            with self.subTest(struct=name):
                self.assertEqual([f.name for f in msg.fields], [f[1] for f in fields])
                for (kind, field, size, bound), f in zip(fields, msg.fields):
                    if kind in self.enums:
                        expected = "uint32"  # CDR carries an enum as 32 bits
                    elif kind == "string":
                        expected = "string"
                    else:
                        expected = TYPES.get(kind, kind)
                    got = f.type.type if f.type.pkg_name in (None, "funnelfc_msgs") else None
                    self.assertEqual(got, expected, field)
                    if f.type.pkg_name is not None:
                        self.assertEqual(f.type.pkg_name, "funnelfc_msgs", field)
                    self.assertEqual(f.type.array_size if f.type.is_array else None, size, field)
                    self.assertFalse(f.type.is_upper_bound, field)  # fixed arrays, as in the IDL
                    self.assertEqual(f.type.string_upper_bound, bound, field)

    def test_the_idls_constants_and_enum_are_the_messages_constants(self):
        msg_constants = {}
        for name, msg in self.msgs.items():
            for c in msg.constants:
                msg_constants.setdefault(c.name, set()).add((c.type, c.value, name))
        for name, (kind, value) in self.constants.items():
            with self.subTest(constant=name):
                self.assertIn(name, msg_constants)
                self.assertEqual({(k, v) for k, v, _ in msg_constants[name]}, {(kind, value)})
        modes = {c.name: c.value for c in self.msgs["Telemetry"].constants}
        self.assertEqual(modes, {k: v for k, (_, v) in self.constants.items() if k.startswith("MODE_")})
        kinds = [(c.name, c.type, c.value) for c in self.msgs["Command"].constants]
        self.assertEqual(kinds, [(m, "uint32", i) for i, m in enumerate(self.enums["CommandKind"])])
        known = set(self.constants) | set(self.enums["CommandKind"])
        self.assertLessEqual(set(msg_constants), known)

    def test_rosidl_translates_the_package_to_idl_that_rosidl_parser_reads(self):
        with tempfile.TemporaryDirectory() as out:
            files = [f"{PKG}:msg/{name}.msg" for name in sorted(self.structs)]
            r = subprocess.run(["rosidl", "translate", "--to", "idl", "-o", out, "funnelfc_msgs", *files],
                               capture_output=True, text=True, timeout=120, check=False)
            self.assertEqual(r.returncode, 0, r.stderr)
            for name in self.structs:
                idl = os.path.join(out, "msg", name + ".idl")
                self.assertTrue(os.path.isfile(idl), idl)
                content = parse_idl_file(IdlLocator(out, os.path.join("msg", name + ".idl"))).content
                messages = content.get_elements_of_type(Message)
                self.assertEqual(len(messages), 1)
                members = [m.name for m in messages[0].structure.members]
                self.assertEqual(members, [f[1] for f in self.structs[name]])

    def test_package_xml_and_cmakelists_name_every_message(self):
        with open(os.path.join(PKG, "CMakeLists.txt"), encoding="utf-8") as f:
            cmake = f.read()
        self.assertIn("rosidl_generate_interfaces", cmake)
        for name in self.structs:
            self.assertIn(f'"msg/{name}.msg"', cmake)
        with open(os.path.join(PKG, "package.xml"), encoding="utf-8") as f:
            xml = f.read()
        self.assertIn("<name>funnelfc_msgs</name>", xml)
        self.assertIn("<member_of_group>rosidl_interface_packages</member_of_group>", xml)


if __name__ == "__main__":
    unittest.main(verbosity=2)
