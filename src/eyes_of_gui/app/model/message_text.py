"""The console's words for one message in or out, or one link event: a line of text (no Qt).

A ``LogEntry`` is what the message log keeps, as cheaply as the link's reader can hand it on:
the wall-clock time, the direction (``RX`` from the device, ``TX`` to it, ``EVENT`` for the
link) and the COBS-encoded frame as it crossed the wire (or the event's text). ``parse`` opens
the frame (COBS, CRC, header) only when the console shows it; ``describe`` names a message's
fields with their units and their codes' names. Pure functions, any thread.

Both are plain tuples of plain values, on purpose: Python's garbage collector stops tracking
such a tuple, so the thousands the log and the console keep, renewed 2000 times a second at
1000 frames/s, cost it nothing; tuple subclasses (a NamedTuple) stay tracked, and made its full
collections, 40-80 ms each, several times more frequent.
"""

from __future__ import annotations

import dataclasses
import enum
import functools
import math
import struct
import time
import zlib
from collections.abc import Callable
from typing import Any

from cobs import cobs

from eyes_of_gui.protocol import codes
from eyes_of_gui.protocol.framing import CRC_SIZE, FLAG_RETRANSMIT, FRAME_VERSION, HEADER_SIZE
from eyes_of_gui.protocol.messages import MESSAGE_TYPES, Message, MessageType, ParamId, StereoFrame
from eyes_of_gui.protocol.wire import Unit

RX, TX, EVENT = "rx", "tx", "event"
EVENT_TYPE = "link event"
"""The filter's name for link events (connected, lost, reconnected, handshake)."""
BAD_TYPE = "bad frame"
"""The filter's name for frames that can't be read (COBS, CRC, version, unknown type)."""
TYPE_WIDTH = 14
"""Type names are padded to this width (GET_PARAM_INFO), so the fields line up."""
_HEADER = struct.Struct("<BBH")
_CRC_RESIDUE = 0x2144DF1C
_ENUMS: dict[str, type[enum.Enum]] = {
    name: cls for name, cls in vars(codes).items()
    if isinstance(cls, type) and issubclass(cls, enum.Enum) and cls is not enum.Enum
} | {"ParamId": ParamId}
"""Codes a field's meaning starts with (``"DeviceMode"``, ``"StatusFlags bits"``...)."""


LogEntry = tuple[float, str, "bytes | str"]
"""One line of the console as the log keeps it: the wall-clock time (s since the epoch) the
bytes were read or written, or the event's; ``RX``, ``TX`` or ``EVENT``; the frame between its
zero delimiters, still COBS-encoded, or the event's text."""
Parsed = tuple[float, str, "bytes | str", str, "int | None", int, bytes, str]
"""A log entry opened: the entry's three values, then the type's name (``EVENT_TYPE`` or
``BAD_TYPE`` for those: what the filter selects), seq, ver_flags' low nibble, payload, and why
the frame can't be read ("" when it can). Index it with the names below."""
T_S, KIND, DATA, TYPE, SEQ, FLAGS, PAYLOAD, PROBLEM = range(8)


def _parsed(entry: LogEntry, type_name: str, seq: int | None = None, *, flags: int = 0,
            payload: bytes = b"", problem: str = "") -> Parsed:
    return (entry[T_S], entry[KIND], entry[DATA], type_name, seq, flags, payload, problem)


def type_names() -> tuple[str, ...]:
    """Every name the filter offers: the message types in wire order, events, bad frames."""
    return (*(t.name for t in MessageType), EVENT_TYPE, BAD_TYPE)


def type_name(type_id: int) -> str:
    try:
        return MessageType(type_id).name
    except ValueError:
        return f"type 0x{type_id:02X}"


def parse(entry: LogEntry) -> Parsed:
    """Open ``entry``'s frame: COBS, CRC-32, version and type (the payload is decoded later)."""
    data = entry[DATA]
    if entry[KIND] == EVENT or isinstance(data, str):
        return _parsed(entry, EVENT_TYPE)
    try:
        body = cobs.decode(data)
    except cobs.DecodeError:
        return _parsed(entry, BAD_TYPE, problem=f"not COBS ({len(data)} bytes)")
    if len(body) < HEADER_SIZE + CRC_SIZE:
        return _parsed(entry, BAD_TYPE, problem=f"too short ({len(body)} bytes)")
    ver_flags, type_id, seq = _HEADER.unpack_from(body)
    if zlib.crc32(body) != _CRC_RESIDUE:
        return _parsed(entry, BAD_TYPE, seq, problem=f"CRC error ({type_name(type_id)}?, "
                                                     f"{len(body)} bytes)")
    if ver_flags >> 4 != FRAME_VERSION:
        return _parsed(entry, BAD_TYPE, seq, problem=f"frame version {ver_flags >> 4}")
    if type_id not in MESSAGE_TYPES:
        return _parsed(entry, BAD_TYPE, seq, problem=f"unknown {type_name(type_id)}")
    return _parsed(entry, MessageType(type_id).name, seq, flags=ver_flags & 0x0F,
                   payload=body[HEADER_SIZE:-CRC_SIZE])


def clock_text(t_s: float) -> str:
    """``HH:MM:SS.mmm``, local time."""
    whole = int(t_s)
    return time.strftime("%H:%M:%S", time.localtime(whole)) + f".{int((t_s - whole) * 1e3):03d}"


def line(parsed: Parsed) -> str:
    """The console's line: time, direction, seq, type and fields."""
    t_s, kind, data, name, number, flags, payload, problem = parsed
    stamp = clock_text(t_s)
    if name == EVENT_TYPE:
        return f"{stamp}  --  {data}"
    seq = "     " if number is None else f"{number:5d}"
    if problem:
        return f"{stamp}  {kind}  #{seq}  {BAD_TYPE}: {problem}"
    again = " (again)" if flags & FLAG_RETRANSMIT else ""
    try:
        message = MESSAGE_TYPES[MessageType[name]].decode_payload(payload)
    except (ValueError, struct.error) as exc:
        return f"{stamp}  {kind}  #{seq}  {name}{again}: bad payload ({exc})"
    return f"{stamp}  {kind}  #{seq}  {name + again:<{TYPE_WIDTH}}  {describe(message)}".rstrip()


def describe(message: Message) -> str:
    """A message's fields, ``name=value unit``, scaled to whole units, codes by name."""
    return _describer(type(message))(message)


@functools.cache
def _describer(cls: type) -> Callable[[Any], str]:
    """How a message of ``cls`` is said: one formatter per field, worked out once per type."""
    special = _SPECIAL.get(cls)
    if special is not None:
        return special
    parts = [_field_formatter(field) for field in dataclasses.fields(cls)]
    return lambda message: " ".join([part(message) for part in parts])


def _field_formatter(field: dataclasses.Field) -> Callable[[Any], str]:
    name = field.name
    spec = field.metadata.get("wire")
    if spec is None:
        return lambda m: f"{name}={getattr(m, name)}"
    if isinstance(spec.unit, Unit):
        whole = spec.unit.label.split()[-1]
        whole = "" if whole[:1].isdigit() else f" {whole}"
        places = math.ceil(math.log10(spec.unit.steps))
        sign = "+" if spec.kind.startswith("i") else ""
        steps = spec.unit.steps
        if spec.scaled:
            scaled = spec.scaled
            label = scaled.removesuffix("_deg") if whole == " deg" else scaled
            return lambda m: f"{label}={getattr(m, scaled):{sign}.{places}f}{whole}"
        return lambda m: f"{name}={getattr(m, name)} ({getattr(m, name) / steps:{sign}.{places}f}" \
                         f"{whole})"
    if spec.unit == "us" and name.endswith("_us"):
        label = name[:-3]
        return lambda m: f"{label}={getattr(m, name) / 1e6:.6f} s"
    if name == "command_type":
        return lambda m: f"{name}={type_name(getattr(m, name))}"
    code = _ENUMS.get(spec.meaning.split(" ", 1)[0])
    if code is not None:
        return lambda m: _optional(m, name, lambda v: code_text(code, v))
    unit = f" {spec.unit}" if spec.unit not in ("", "1") else ""
    return lambda m: _optional(m, name, lambda v: _plain(v, unit))


def _optional(message: Any, name: str, text: Callable[[Any], str]) -> str:
    """``name=...`` of a field, ``name=None`` for a field a 1.0 device doesn't send."""
    value = getattr(message, name)
    return f"{name}=None" if value is None else f"{name}={text(value)}"


def _plain(value: Any, unit: str) -> str:
    if isinstance(value, float):
        return f"{value:.4f}"
    if isinstance(value, str):
        return repr(value)
    return f"{value}{unit}"


@functools.lru_cache(maxsize=1024)
def code_text(code: type[enum.Enum], value: int) -> str:
    """A code's name (``STREAMING``), flag bits joined (``RUNNING|FLOW_ON``, ``-`` for none)."""
    if issubclass(code, enum.IntFlag):
        names = [bit.name for bit in code if value & bit and bit.name]
        rest = value & ~sum(int(bit) for bit in code)
        if rest:
            names.append(f"0x{rest:X}")
        return "|".join(names) or "-"
    try:
        return code(value).name
    except ValueError:
        return str(value)


def _stereo(frame: StereoFrame) -> str:
    parts = [f"frame_id={frame.frame_id}", f"t_start={frame.t_start_us / 1e6:.6f} s",
             f"t_end={frame.t_end_us / 1e6:.6f} s", f"{frame.shape[1]}x{frame.shape[0]} px"]
    for side, sensor in (("left", frame.left), ("right", frame.right)):
        pixels = sensor.pixels
        parts.append(f"{side}: squal={sensor.squal} sum={sensor.pixel_sum} flags="
                     f"{code_text(codes.SensorFlags, sensor.flags)} min={int(pixels.min())} "
                     f"mean={float(pixels.mean()):.1f} max={int(pixels.max())}")
    return " ".join(parts)


def _answer(message: Any) -> str:
    text = f"to #{message.command_seq} {type_name(message.command_type)}"
    if hasattr(message, "code"):
        text += f" {code_text(codes.NakCode, message.code)}"
        if message.device_major is not None:
            text += f" (device {message.device_major}.{message.device_minor})"
    return text


_SPECIAL: dict[type, Callable[[Any], str]] = {
    StereoFrame: _stereo,
    MESSAGE_TYPES[MessageType.ACK]: _answer,
    MESSAGE_TYPES[MessageType.NAK]: _answer,
}
