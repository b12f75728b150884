#!/usr/bin/python3
"""A ULog reader of the tests' own, written from PX4's specification (docs.px4.io, "ULog File Format") and sharing
no code with funnelfc's writer or reader: it parses a file and checks the rules funnelfc's logs must keep (the
16-byte header; the flag-bits message first and exactly 40 bytes; formats whose first field is `uint64_t
timestamp`, of basic types only; the info messages sys_name, ver_sw and ver_hw; parameters; at least one
subscription; data payloads of exactly their format's size, timestamps rising per subscription).

As a module: parse(bytes) -> Ulog, raising UlogError. As a program: ulog_check.py FILE prints "ok" or the rule,
exit 0 or 2."""

import struct
import sys

MAGIC = b"ULog\x01\x12\x35"
SIZES = {"int8_t": 1, "uint8_t": 1, "int16_t": 2, "uint16_t": 2, "int32_t": 4, "uint32_t": 4, "int64_t": 8,
         "uint64_t": 8, "float": 4, "double": 8, "bool": 1, "char": 1}
CODES = {"int8_t": "b", "uint8_t": "B", "int16_t": "h", "uint16_t": "H", "int32_t": "i", "uint32_t": "I",
         "int64_t": "q", "uint64_t": "Q", "float": "f", "double": "d", "bool": "?", "char": "c"}


class UlogError(Exception):
    pass


class Ulog:
    def __init__(self):
        self.timestamp = 0
        self.formats = {}       # name -> [(type, count, field name)]
        self.info = {}          # name -> value (str for char[])
        self.parameters = {}    # name -> float or int
        self.subscriptions = {}  # msg_id -> (format name, multi_id)
        self.data = {}          # msg_id -> [dict field -> value or list]

    def topic(self, name, multi_id=0):
        for msg_id, (fmt, multi) in self.subscriptions.items():
            if fmt == name and multi == multi_id:
                return self.data.get(msg_id, [])
        raise KeyError(f"{name}/{multi_id}")


def _fields(name, text, at):
    fields = []
    if not text.endswith(";"):
        raise UlogError(f"byte {at}: format {name} does not end with ';'")
    for item in text[:-1].split(";"):
        kind, _, field = item.partition(" ")
        count = 1
        if "[" in kind:
            base, _, rest = kind.partition("[")
            if not rest.endswith("]") or not rest[:-1].isdigit():
                raise UlogError(f"byte {at}: format {name}: bad array type {kind}")
            kind, count = base, int(rest[:-1])
        if kind not in SIZES:
            raise UlogError(f"byte {at}: format {name}: field {field} of type {kind}, not a basic type")
        if not field:
            raise UlogError(f"byte {at}: format {name}: a field without a name")
        fields.append((kind, count, field))
    if not fields or fields[0] != ("uint64_t", 1, "timestamp"):
        raise UlogError(f"byte {at}: format {name}: the first field is not uint64_t timestamp")
    return fields


def _decode(fields, payload):
    out = {}
    pos = 0
    for kind, count, field in fields:
        size = SIZES[kind] * count
        values = struct.unpack("<" + CODES[kind] * count, payload[pos:pos + size])
        out[field] = values[0] if count == 1 else list(values)
        pos += size
    return out


def parse(data):
    log = Ulog()
    if len(data) < 16:
        raise UlogError(f"truncated: {len(data)} bytes, less than the header")
    if data[:7] != MAGIC:
        raise UlogError("no ULog magic")
    if data[7] != 1:
        raise UlogError(f"version {data[7]}")
    log.timestamp = struct.unpack_from("<Q", data, 8)[0]
    pos = 16
    count = 0
    last = {}
    while pos < len(data):
        if pos + 3 > len(data):
            raise UlogError(f"byte {pos}: truncated message header")
        size, kind = struct.unpack_from("<HB", data, pos)
        body = data[pos + 3:pos + 3 + size]
        if len(body) != size:
            raise UlogError(f"byte {pos}: truncated message ({size} bytes announced, {len(body)} there)")
        kind = chr(kind)
        if count == 0 and kind != "B":
            raise UlogError(f"byte {pos}: the first message is {kind!r}, not the flag bits")
        if kind == "B":
            if count != 0:
                raise UlogError(f"byte {pos}: flag bits again")
            if size != 40:
                raise UlogError(f"byte {pos}: flag bits of {size} bytes, not 40")
        elif kind == "F":
            name, _, text = body.decode("ascii").partition(":")
            log.formats[name] = _fields(name, text, pos)
        elif kind in "IP":
            key_len = body[0]
            key = body[1:1 + key_len].decode("ascii")
            kind_name, _, name = key.partition(" ")
            value = body[1 + key_len:]
            if kind == "I":
                log.info[name] = value.decode("utf-8") if kind_name.startswith("char[") else value
            elif kind_name == "float" and len(value) == 4:
                log.parameters[name] = struct.unpack("<f", value)[0]
            elif kind_name == "int32_t" and len(value) == 4:
                log.parameters[name] = struct.unpack("<i", value)[0]
            else:
                raise UlogError(f"byte {pos}: parameter {name} of type {kind_name}")
        elif kind == "A":
            multi, msg_id = struct.unpack_from("<BH", body, 0)
            name = body[3:].decode("ascii")
            if name not in log.formats:
                raise UlogError(f"byte {pos}: subscription to {name} without a format")
            log.subscriptions[msg_id] = (name, multi)
        elif kind == "D":
            msg_id = struct.unpack_from("<H", body, 0)[0]
            if msg_id not in log.subscriptions:
                raise UlogError(f"byte {pos}: data of msg_id {msg_id} without a subscription")
            fields = log.formats[log.subscriptions[msg_id][0]]
            payload = body[2:]
            expected = sum(SIZES[k] * n for k, n, _ in fields)
            if len(payload) != expected:
                raise UlogError(f"byte {pos}: payload of {len(payload)} bytes, its format has {expected}")
            sample = _decode(fields, payload)
            if msg_id in last and sample["timestamp"] <= last[msg_id]:
                raise UlogError(f"byte {pos}: timestamp {sample['timestamp']} does not rise")
            last[msg_id] = sample["timestamp"]
            log.data.setdefault(msg_id, []).append(sample)
        elif kind not in "LCMQSOR":
            raise UlogError(f"byte {pos}: unknown message type {kind!r}")
        count += 1
        pos += 3 + size
    for key in ("sys_name", "ver_sw", "ver_hw"):
        if key not in log.info:
            raise UlogError(f"no info {key}")
    if not log.subscriptions:
        raise UlogError("no subscription")
    if not log.parameters:
        raise UlogError("no parameter")
    return log


def main():
    if len(sys.argv) != 2:
        print("usage: ulog_check.py FILE", file=sys.stderr)
        return 2
    try:
        with open(sys.argv[1], "rb") as f:
            parse(f.read())
    except (OSError, UlogError, UnicodeDecodeError, struct.error) as e:
        print(f"ulog_check: {e}", file=sys.stderr)
        return 2
    print("ok")
    return 0


if __name__ == "__main__":
    sys.exit(main())
