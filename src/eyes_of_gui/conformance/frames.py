"""Wire frames built by hand, and frames written out for a report.

``raw_frame`` makes a frame of any type id and payload with a correct CRC (COBS of header,
payload and CRC-32, between zero bytes), which ``framing.encode`` refuses to do for payloads no
message has; ``bad_crc``, ``bad_cobs`` and ``other_version`` spoil one thing of a frame each.
``short_hex`` and ``describe`` turn bytes and messages into the few words of evidence a report
row has room for. Pure functions.
"""

from __future__ import annotations

import struct
import zlib
from collections.abc import Callable
from dataclasses import fields
from typing import Any

from cobs import cobs

from eyes_of_gui.protocol import messages as m

FRAME_VERSION = 1
HEX_BYTES = 24
"""Bytes of a frame a report shows before cutting it short."""


def body(type_id: int, payload: bytes, seq: int, flags: int = 0, version: int = FRAME_VERSION
         ) -> bytes:
    """Header, payload and CRC-32: the bytes COBS encodes."""
    head = struct.pack("<BBH", ((version & 0x0F) << 4) | (flags & 0x0F), type_id, seq & 0xFFFF)
    data = head + payload
    return data + zlib.crc32(data).to_bytes(4, "little")


def raw_frame(type_id: int, payload: bytes, seq: int, flags: int = 0) -> bytes:
    """A whole wire frame for any type id and payload, with a correct CRC."""
    return b"\x00" + cobs.encode(body(type_id, payload, seq, flags)) + b"\x00"


def other_version(type_id: int, payload: bytes, seq: int, version: int = 2) -> bytes:
    """A frame whose version nibble is ``version`` (not 1), with a good CRC."""
    return b"\x00" + cobs.encode(body(type_id, payload, seq, version=version)) + b"\x00"


def version_zero(type_id: int, payload: bytes, seq: int) -> bytes:
    """A frame whose version nibble is 0, with a good CRC."""
    return other_version(type_id, payload, seq, version=0)


def bad_crc(type_id: int, payload: bytes, seq: int) -> bytes:
    """A frame whose CRC-32 has its lowest bit flipped."""
    data = bytearray(body(type_id, payload, seq))
    data[-4] ^= 0x01
    return b"\x00" + cobs.encode(bytes(data)) + b"\x00"


def bad_cobs(type_id: int, payload: bytes, seq: int) -> bytes:
    """A frame whose last COBS code byte promises two bytes more than follow: invalid COBS."""
    encoded = bytearray(cobs.encode(body(type_id, payload, seq)))
    last_code, position = 0, 0
    while position < len(encoded):
        last_code = position
        position += encoded[position]
    encoded[last_code] = min(0xFF, encoded[last_code] + 2)
    return b"\x00" + bytes(encoded) + b"\x00"


def decode_body(run: bytes) -> bytes | None:
    """The body of a COBS run (zeros stripped), or None when it is not valid COBS."""
    try:
        return cobs.decode(run.strip(b"\x00"))
    except cobs.DecodeError:
        return None


def short_hex(data: bytes, limit: int = HEX_BYTES) -> str:
    """``00 04 10 02 ... 6B 00 (88 B)``: the first and last bytes of a long frame."""
    if len(data) <= limit:
        return data.hex(" ").upper()
    head = data[: limit - 6].hex(" ").upper()
    tail = data[-4:].hex(" ").upper()
    return f"{head} .. {tail} ({len(data)} B)"


def type_name(type_id: int) -> str:
    try:
        return m.MessageType(type_id).name
    except ValueError:
        return f"type 0x{type_id:02X}"


def describe(message: m.Message) -> str:
    """One message in a few words: its type and the fields that tell it apart."""
    name = type_name(message.TYPE_ID)
    described = _DESCRIBERS.get(type(message))
    if described is not None:
        return described(message)
    parts = [f"{f.name}={getattr(message, f.name)}" for f in fields(message)]
    return " ".join([name, *parts])


def _seq(message: m.Message) -> str:
    seq = getattr(message, "command_seq", None)
    return "" if seq is None else f" (seq {seq})"


_DESCRIBERS: dict[type, Callable[[Any], str]] = {
    m.Ack: lambda a: f"ACK seq {a.command_seq} {type_name(a.command_type)}",
    m.Nak: lambda n: (f"NAK seq {n.command_seq} {type_name(n.command_type)} "
                      f"{_code_name(n.code)}"
                      + ("" if n.device_major is None else
                         f" device {n.device_major}.{n.device_minor}")),
    m.Status: lambda s: (f"STATUS t={s.t_us}us {_mode_name(s.mode)} {flag_names(s.flags)} "
                         f"commands_received={s.commands_received}"),
    m.StereoFrame: lambda f: (f"STEREO_FRAME {f.frame_id} t={f.t_start_us}..{f.t_end_us}us "
                              f"{f.shape[1]}x{f.shape[0]}"),
    m.HelloReply: lambda h: (f"HELLO_REPLY {h.protocol_major}.{h.protocol_minor} "
                             f"{h.sensor_width}x{h.sensor_height}x{h.sensor_bits} caps "
                             f"0x{h.capabilities:X} max_payload {h.max_payload}" + _seq(h)),
    m.PidValues: lambda p: (f"PID_VALUES axis {p.axis} P {p.kp_centi} I {p.ki} D "
                            f"{p.kd_tenthousandths}" + _seq(p)),
    m.ParamValue: lambda p: f"PARAM_VALUE {p.param_id} = {p.value}" + _seq(p),
    m.ParamInfo: lambda p: (f"PARAM_INFO {p.index}/{p.count} id {p.param_id} {p.name} "
                            f"{p.minimum}..{p.maximum} default {p.default} value {p.value}"
                            + _seq(p)),
    m.FlowReport: lambda f: (f"FLOW {f.frame_id} t={f.t_us}us valid 0x{f.valid_flags:X} L "
                             f"({f.left_dx_q},{f.left_dy_q}) R ({f.right_dx_q},{f.right_dy_q}) "
                             f"fused ({f.fused_dx_q},{f.fused_dy_q}) rot {f.rotation_q} setpoint "
                             f"({f.correction_pitch_cdeg},{f.correction_yaw_cdeg})"),
    m.Attitude: lambda a: (f"ATTITUDE t={a.t_us}us q ({a.quat_w:.4f},{a.quat_x:.4f},"
                           f"{a.quat_y:.4f},{a.quat_z:.4f}) pitch {a.pitch_cdeg} roll "
                           f"{a.roll_cdeg} yaw {a.yaw_cdeg}"),
}


def printable(text: str) -> str:
    """``text`` safe for a terminal: control characters (an ANSI escape's ESC included) and
    other unprintable ones as ``\\xNN`` / ``\\uNNNN``, so a device's name can't drive it."""
    if text.isprintable():
        return text
    return "".join(c if c.isprintable() else ascii(c)[1:-1] for c in text)


def _code_name(code: int) -> str:
    try:
        return m.NakCode(code).name
    except ValueError:
        return f"code {code}"


def _mode_name(mode: int) -> str:
    try:
        return m.DeviceMode(mode).name
    except ValueError:
        return f"mode {mode}"


def flag_names(flags: int) -> str:
    """STATUS flags by name, ``RUNNING|FLOW_ON`` (``-`` for none)."""
    names = [flag.name for flag in m.StatusFlags if flags & flag and flag.name]
    return "|".join(names) or "-"
