"""Write the golden frames (tests/data/golden.json) and the generated parts of docs/protocol.md.

    .venv/bin/python tests/data/make_golden.py          rewrite both from the code
    .venv/bin/python tests/data/make_golden.py --check  exit 1 if either is out of date

The golden messages below are fixed; their bytes come from ``encode`` once and are then checked
by tests/test_protocol_golden.py, so a change to the wire format shows up as a failing test and a
diff of golden.json. The spec's message tables, code tables, parameter table and worked examples
are rendered from the same code, between ``<!-- BEGIN GENERATED: name -->`` markers.
"""

from __future__ import annotations

import argparse
import enum
import json
import re
import struct
import sys
import zlib
from dataclasses import fields, is_dataclass
from pathlib import Path
from typing import Any

import numpy as np

from eyes_of_gui.protocol import framing
from eyes_of_gui.protocol import messages as m
from eyes_of_gui.protocol.layout import field_size, fixed_size, split_payload

ROOT = Path(__file__).resolve().parents[2]
GOLDEN_PATH = ROOT / "tests" / "data" / "golden.json"
DOC_PATH = ROOT / "docs" / "protocol.md"

MINI = np.array([[0, 1, 2, 3], [10, 20, 30, 40], [63, 62, 61, 60]], dtype=np.uint8)
FULL = ((np.arange(18)[:, None] * 3 + np.arange(18)[None, :] * 2) % 64).astype(np.uint8)

# (seq, message, shown in the spec)
GOLDEN: list[tuple[int, m.Message, bool]] = [
    (0, m.Hello(1, 0, "eyes-of-gui"), False),
    (1, m.Ping(), True),
    (2, m.Start(), True),
    (3, m.Stop(), True),
    (4, m.SetReference(), True),
    (5, m.Calibrate(), True),
    (6, m.Move(m.Direction.E, 250), True),
    (7, m.SetTracking(True), True),
    (8, m.SetPid(m.Axis.PITCH, 400, 100, 500), True),
    (9, m.GetPid(m.Axis.YAW), True),
    (10, m.GetParam(m.ParamId.SPEED_LIMIT_DPS), True),
    (11, m.SetParam(m.ParamId.SPEED_LIMIT_DPS, 60), True),
    (0, m.HelloReply(1, 0, "1.0.0", 18, 18, 6, 2, 0x7F, 1024, "Eyes OF"), False),
    (1, m.Ack(0, m.MessageType.HELLO), True),
    (2, m.Nak(7, m.MessageType.SET_TRACKING, m.NakCode.BAD_STATE), False),
    (3, m.PidValues(m.Axis.PITCH, 400, 100, 500), False),
    (4, m.ParamValue(m.ParamId.SPEED_LIMIT_DPS, 60), False),
    (5, m.Status(1_000_000, m.DeviceMode.STREAMING, m.StatusFlags.RUNNING, 0, 4, 0, 3, 211_300),
     True),
    (6, m.Attitude(1_010_000, 1.0, 0.0, 0.0, 0.0, 150, -25, 9000, (131, -262, 0),
                   (0, 0, 16384)), True),
    (7, m.StereoFrame(4, 845_200, 1_056_500, m.SensorFrame(MINI, 48, 3, 3),
                      m.SensorFrame(MINI[::-1].copy(), 45, 3, 3)), True),
    (8, m.FlowReport(4, 1_056_900, 256, -64, 230, -90, 243, -77, 26,
                     m.FlowValid.LEFT_VALID | m.FlowValid.RIGHT_VALID | m.FlowValid.FUSED_VALID
                     | m.FlowValid.REFERENCE_SET, -243, 77, 43, 136), True),
    (9, m.StereoFrame(5, 1_056_500, 1_267_800, m.SensorFrame(FULL, 52, 120, 3),
                      m.SensorFrame(FULL.T.copy(), 50, 118, 3)), False),
    (0xFFFF, m.Status(0xFFFF_FFFF_FFFF, m.DeviceMode.TRACKING, 0x1F, 0x1F, 0xFFFF_FFFF, 1, 2,
                      211_300), False),
    # Protocol 1.1: replies name their command's seq, NAK says the device's version.
    (12, m.Hello(1, 1, "eyes-of-gui"), True),
    (13, m.Move(m.Direction.CW, 500), False),
    (14, m.GetParamInfo(2), True),
    (15, m.ParamStorage(m.StorageAction.STORE), True),
    (10, m.HelloReply(1, 1, "1.1.0", 18, 18, 6, 2, 0x3FF, 1024, "Eyes OF", 12), True),
    (11, m.Nak(7, m.MessageType.SET_TRACKING, m.NakCode.BAD_STATE, 1, 1), True),
    (12, m.PidValues(m.Axis.PITCH, 400, 100, 500, 8), True),
    (13, m.ParamValue(m.ParamId.SPEED_LIMIT_DPS, 60, 11), True),
    (14, m.ParamInfo(14, 2, 23, m.ParamId.SPEED_LIMIT_DPS, m.ParamKind.INT, 0, 100, 40, 60,
                     "SPEED_LIMIT_DPS", "deg/s", "largest gimbal setpoint speed"), True),
    (15, m.Nak(0, m.MessageType.HELLO, m.NakCode.VERSION_MISMATCH, 1, 1), False),
]


# ------------------------------------------------------------------ JSON <-> messages


def to_jsonable(value: Any) -> Any:
    """Field values as JSON: SensorFrame -> dict with nested pixel lists, tuples -> lists."""
    if isinstance(value, m.SensorFrame):
        return {"pixels": value.pixels.tolist(), "squal": value.squal,
                "pixel_sum": value.pixel_sum, "flags": value.flags}
    if is_dataclass(value):
        return {f.name: to_jsonable(getattr(value, f.name)) for f in fields(value)}
    if isinstance(value, tuple):
        return [to_jsonable(v) for v in value]
    if isinstance(value, enum.Enum):
        return int(value.value)
    return value


def from_jsonable(class_name: str, values: dict[str, Any]) -> m.Message:
    """The message that ``to_jsonable`` turned into ``values``."""
    cls = next(c for c in m.MESSAGE_TYPES.values() if c.__name__ == class_name)

    def convert(value: Any) -> Any:
        if isinstance(value, dict):
            return m.SensorFrame(np.array(value["pixels"], dtype=np.uint8), value["squal"],
                                 value["pixel_sum"], value["flags"])
        if isinstance(value, list):
            return tuple(value)
        return value

    return cls(**{k: convert(v) for k, v in values.items()})


def golden_entries() -> list[dict[str, Any]]:
    entries = []
    for seq, message, in_doc in GOLDEN:
        entries.append({
            "type": m.MessageType(message.TYPE_ID).name,
            "class": type(message).__name__,
            "seq": seq,
            "in_doc": in_doc,
            "fields": to_jsonable(message),
            "frame_hex": framing.encode(message, seq).hex(),
        })
    return entries


def golden_text() -> str:
    return json.dumps(golden_entries(), indent=1) + "\n"


# ------------------------------------------------------------------ spec sections


def _hex(data: bytes) -> str:
    return " ".join(f"{b:02X}" for b in data)


def _wrapped_hex(data: bytes, indent: str, per_line: int = 16) -> str:
    rows = [_hex(data[i:i + per_line]) for i in range(0, len(data), per_line)] or ["(none)"]
    return ("\n" + indent).join(rows)


def _cls_name(cls: type[m.Message]) -> str:
    return m.MessageType(cls.TYPE_ID).name


def render_index() -> str:
    rows = ["| id | message | direction | answered by | payload bytes |",
            "| --- | --- | --- | --- | --- |"]
    for type_id in sorted(m.MESSAGE_TYPES):
        cls = m.MESSAGE_TYPES[type_id]
        if issubclass(cls, m.Command):
            direction = "host -> device"
            answer = (f"{_cls_name(cls.REPLY_TYPE)}, then ACK" if cls.REPLY_TYPE
                      else "ACK") + " / NAK"
        else:
            direction, answer = "device -> host", "-"
        size = _payload_size_text(cls)
        rows.append(f"| 0x{type_id:02X} | [{_cls_name(cls)}](#{_anchor(cls)}) | {direction} | "
                    f"{answer} | {size} |")
    return "\n".join(rows)


def _payload_size_text(cls: type[m.Message]) -> str:
    size = fixed_size(cls)
    if size is not None:
        return str(size)
    if cls is m.StereoFrame:
        head = sum(field_size(f, b"", 0, {}) for f in cls.LAYOUT if f.code and "." not in f.name)
        sensor = sum(field_size(f, b"", 0, {}) for f in cls.LAYOUT
                     if f.code and f.name.startswith("left."))
        return (f"{head} + 2 * ({sensor} + H*W) = {m.stereo_frame_payload_bytes(18, 18)} "
                "for 18x18")
    return "variable (text)"


def _anchor(cls: type[m.Message]) -> str:
    return f"{_cls_name(cls).lower().replace('_', '-')}-0x{cls.TYPE_ID:02x}"


def render_layouts() -> str:
    out = []
    for type_id in sorted(m.MESSAGE_TYPES):
        cls = m.MESSAGE_TYPES[type_id]
        out.append(f"### {_cls_name(cls)} (0x{type_id:02X})")
        out.append("")
        out.append(" ".join((cls.__doc__ or "").split("\n\n")[0].split()))
        out.append("")
        if not cls.LAYOUT:
            out.append("Empty payload (0 bytes).")
            out.append("")
            continue
        out.append("| offset | type | field | unit | meaning |")
        out.append("| --- | --- | --- | --- | --- |")
        offset: int | None = 0
        for field in cls.LAYOUT:
            where = str(offset) if offset is not None else "..."
            unit = field.unit or "-"
            since = f" (from 1.{field.since})" if field.since else ""
            out.append(f"| {where} | `{field.ctype}` | {field.name} | {unit} | "
                       f"{field.meaning}{since} |")
            if offset is not None:
                if field.ctype == "text" or "*" in field.ctype:
                    offset = None
                else:
                    offset += field_size(field, b"", 0, {})
        out.append("")
    return "\n".join(out).rstrip()


def render_codes() -> str:
    out = []
    for enum_cls in (m.DeviceMode, m.StatusFlags, m.ErrorBits, m.FlowValid, m.SensorFlags,
                     m.Capability, m.NakCode, m.Axis, m.Direction, m.StorageAction,
                     m.ParamKind):
        out.append(f"**{enum_cls.__name__}**: " + " ".join((enum_cls.__doc__ or "").split()))
        out.append("")
        out.append("| value | name | meaning |")
        out.append("| --- | --- | --- |")
        for member in enum_cls:
            value = f"0x{member.value:02X}" if issubclass(enum_cls, enum.IntFlag) else str(
                member.value)
            meaning = _member_doc(enum_cls, member.name)
            out.append(f"| {value} | {member.name} | {meaning} |")
        out.append("")
    return "\n".join(out).rstrip()


_MEMBER_DOCS: dict[tuple[str, str], str] = {
    ("DeviceMode", "IDLE"): "not acquiring; STATUS and ATTITUDE still stream",
    ("DeviceMode", "STREAMING"): "acquiring and sending frames, no flow",
    ("DeviceMode", "FLOW"): "computing flow against the reference, gimbal not following",
    ("DeviceMode", "TRACKING"): "computing flow and turning the gimbal to follow it",
    ("StatusFlags", "RUNNING"): "acquisition is on (START received)",
    ("StatusFlags", "FLOW_ON"): "flow is computed (SET_REFERENCE received)",
    ("StatusFlags", "TRACKING_ON"): "the gimbal follows the flow",
    ("StatusFlags", "REFERENCE_SET"): "a reference frame is stored",
    ("StatusFlags", "CALIBRATED"): "CALIBRATE has run since boot",
    ("ErrorBits", "SENSOR_LEFT"): "left sensor does not answer or reports invalid pixels",
    ("ErrorBits", "SENSOR_RIGHT"): "right sensor does not answer or reports invalid pixels",
    ("ErrorBits", "IMU"): "no IMU data",
    ("ErrorBits", "GIMBAL_LIMIT"): "an axis is at its limit (last set-point clamped or on it)",
    ("ErrorBits", "OVERRUN"): "a frame was not sent (queue full), latched until a STATUS",
    ("FlowValid", "LEFT_VALID"): "left dx, dy are meaningful (denominator not near zero)",
    ("FlowValid", "RIGHT_VALID"): "right dx, dy are meaningful",
    ("FlowValid", "FUSED_VALID"): "fused dx, dy are meaningful (at least one sensor valid)",
    ("FlowValid", "REFERENCE_SET"): "flow is measured against a stored reference frame",
    ("SensorFlags", "SOF_SEEN"): "first pixel carried start-of-frame (Pixel_Data bit 7)",
    ("SensorFlags", "ALL_VALID"): "every pixel carried data-valid (Pixel_Data bit 6)",
    ("SensorFlags", "TIMEOUT"): "the sensor did not answer in time; pixels are stale or zero",
    ("Capability", "STEREO_FRAMES"): "sends STEREO_FRAME",
    ("Capability", "FLOW"): "sends FLOW",
    ("Capability", "ATTITUDE"): "sends ATTITUDE",
    ("Capability", "TRACKING"): "accepts SET_TRACKING",
    ("Capability", "PID"): "accepts SET_PID / GET_PID",
    ("Capability", "PARAMS"): "accepts GET_PARAM / SET_PARAM",
    ("Capability", "REFINED_FLOW"): "FLOW_METHOD 1 is available",
    ("Capability", "PARAM_INFO"): "accepts GET_PARAM_INFO (1.1)",
    ("Capability", "PARAM_STORAGE"): "accepts PARAM_STORAGE (1.1)",
    ("Capability", "ROLL_MOVE"): "MOVE accepts CW / CCW (1.1)",
    ("NakCode", "UNKNOWN_COMMAND"): "type id not a command this device knows",
    ("NakCode", "BAD_PAYLOAD"): "payload shorter than the command's layout, or a text too long",
    ("NakCode", "OUT_OF_RANGE"): "a value outside its documented range",
    ("NakCode", "BAD_STATE"): "not allowed in the current mode",
    ("NakCode", "BUSY"): "a previous command is still being carried out",
    ("NakCode", "UNKNOWN_PARAM"): "no parameter with that id",
    ("NakCode", "VERSION_MISMATCH"): "HELLO with another protocol major version",
    ("NakCode", "NOT_SUPPORTED"): "known command, not implemented by this device",
    ("NakCode", "INTERNAL_ERROR"): "the device failed to carry it out",
    ("NakCode", "STORAGE_ERROR"): "the parameter flash is blank (LOAD) or can't be written (1.1)",
    ("Axis", "PITCH"): "pitch motor",
    ("Axis", "ROLL"): "roll motor",
    ("Axis", "YAW"): "yaw motor",
    ("Direction", "N"): "cameras up (pitch +)",
    ("Direction", "S"): "cameras down (pitch -)",
    ("Direction", "E"): "cameras right (yaw +)",
    ("Direction", "W"): "cameras left (yaw -)",
    ("Direction", "CW"): "cameras roll clockwise, seen from behind them (roll +) (1.1)",
    ("Direction", "CCW"): "cameras roll counter-clockwise (roll -) (1.1)",
    ("StorageAction", "STORE"): "write the parameters and PIDs in force to the flash",
    ("StorageAction", "LOAD"): "put the stored values in force (NAK STORAGE_ERROR if blank)",
    ("StorageAction", "DEFAULTS"): "put the defaults in force (the flash keeps what it has)",
    ("ParamKind", "INT"): "an integer in min..max, in the unit given",
    ("ParamKind", "BOOL"): "0 off, 1 on",
    ("ParamKind", "ENUM"): "one of min..max, named in the description",
}


def _member_doc(enum_cls: type[enum.Enum], name: str) -> str:
    return _MEMBER_DOCS[(enum_cls.__name__, name)]


def render_params() -> str:
    rows = ["| id | name | kind | unit | min | max | default | meaning |",
            "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for param in m.PARAMS.values():
        rows.append(f"| {param.param_id} | {param.name} | {param.kind.name} | {param.unit} | "
                    f"{param.minimum} | {param.maximum} | {param.default} | "
                    f"{param.description} |")
    return "\n".join(rows)


def _field_value_text(field: m.Field, chunk: bytes) -> str:
    if field.ctype == "text":
        return f"length {chunk[0]}, {chunk[1:].decode('utf-8')!r}"
    if len(field.code) == 1:
        # A bool shows the byte as sent, not True.
        (value,) = struct.unpack("<" + field.code.replace("?", "B"), chunk)
        unit = f" {field.unit}" if field.unit else ""
        return f"{value}{unit}"
    return field.ctype


def render_example(seq: int, message: m.Message) -> str:
    cls = type(message)
    wire = framing.encode(message, seq)
    body = framing.cobs.decode(wire[1:-1])
    payload = body[framing.HEADER_SIZE:-framing.CRC_SIZE]
    width = 30
    lines = [f"#### {_cls_name(cls)} (0x{cls.TYPE_ID:02X}), seq {seq}", "",
             f"`{_message_repr(message)}`", "", "```text",
             f"{'ver_flags':<{width}}{_hex(body[0:1]):<24}frame version 1, no flags",
             f"{'msg_type':<{width}}{_hex(body[1:2]):<24}{_cls_name(cls)}",
             f"{'seq':<{width}}{_hex(body[2:4]):<24}{seq}"]
    for field, chunk in split_payload(cls, payload):
        label = f"{field.name} ({field.ctype})"
        if len(chunk) <= 8:
            lines.append(f"{label:<{width}}{_hex(chunk):<24}{_field_value_text(field, chunk)}")
        else:
            lines.append(f"{label:<{width}}{_wrapped_hex(chunk, ' ' * width, 8)}")
    crc = zlib.crc32(body[:-framing.CRC_SIZE])
    lines.append(f"{'crc32':<{width}}{_hex(body[-4:]):<24}0x{crc:08X} over the "
                 f"{len(body) - 4} bytes above")
    lines.append("")
    lines.append(f"wire, {len(wire)} bytes (0x00, COBS of the {len(body)} bytes above, 0x00):")
    lines.append(_wrapped_hex(wire, ""))
    lines.append("```")
    return "\n".join(lines)


def _message_repr(message: m.Message) -> str:
    parts = []
    for f in fields(message):
        value = getattr(message, f.name)
        if isinstance(value, m.SensorFrame):
            text = (f"SensorFrame(pixels={value.pixels.tolist()}, squal={value.squal}, "
                    f"pixel_sum={value.pixel_sum}, flags={value.flags})")
        elif isinstance(value, enum.Enum):
            text = f"{type(value).__name__}.{value.name}"
        else:
            text = repr(value)
        parts.append(f"{f.name}={text}")
    return f"{type(message).__name__}({', '.join(parts)})"


def render_examples() -> str:
    return "\n\n".join(render_example(seq, msg) for seq, msg, in_doc in GOLDEN if in_doc)


SECTIONS = {
    "index": render_index,
    "layouts": render_layouts,
    "codes": render_codes,
    "params": render_params,
    "examples": render_examples,
}
_SECTION = re.compile(
    r"(<!-- BEGIN GENERATED: (\w+) -->\n)(.*?)(<!-- END GENERATED: \2 -->)", re.DOTALL
)


def render_doc(doc: str) -> str:
    """``doc`` with every generated section rendered again from the code."""
    def fill(match: re.Match[str]) -> str:
        return f"{match.group(1)}{SECTIONS[match.group(2)]()}\n{match.group(4)}"

    return _SECTION.sub(fill, doc)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="only report out-of-date files")
    options = parser.parse_args(argv)
    doc = DOC_PATH.read_text(encoding="utf-8")
    wanted = {GOLDEN_PATH: golden_text(), DOC_PATH: render_doc(doc)}
    stale = [path for path, text in wanted.items()
             if not path.exists() or path.read_text(encoding="utf-8") != text]
    if options.check:
        for path in stale:
            sys.stderr.write(f"{path.relative_to(ROOT)} is out of date\n")
        return 1 if stale else 0
    for path in stale:
        path.write_text(wanted[path], encoding="utf-8")
        sys.stdout.write(f"wrote {path.relative_to(ROOT)}\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
