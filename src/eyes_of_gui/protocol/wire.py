"""How a message is declared once, and what the declaration gives it.

A message class declares each payload field with ``wire(kind, meaning, unit)`` (``kind`` is
``"u8"`` ... ``"i64"``, ``"f32"``, ``"bool"``, ``"text"`` or an array such as ``"i16[3]"``).
``@message(type_id, reply=...)`` makes it a frozen, slotted dataclass, registers it in
``MESSAGE_TYPES`` and derives everything else from those declarations (``install_codec``):
``LAYOUT`` (the fields in wire order; the spec's tables are rendered from it), ``STRUCT`` (one
precompiled little-endian ``struct.Struct`` of the fixed-size fields), ``encode_payload``,
``decode_payload`` and a float property for each field declared ``scaled``.

Wire order: the fixed-size fields first, in declaration order, then the text fields, in
declaration order (a text field's size is known only once it is read). A class may so declare a
text field where its callers pass it positionally, and ``LAYOUT`` still says where it travels.
Fields declared ``since=N`` were appended by minor version N: they travel last, and a payload
from an older peer that ends before them decodes them as None (encoding None leaves them out).

The codec's functions are written out as Python source and compiled once per class (as
``dataclasses`` makes ``__init__``), so decoding runs the code one would write by hand. Runs at
import time; what it makes is pure and safe from any thread.
"""

from __future__ import annotations

import dataclasses
import re
import struct
import sys
from collections.abc import Callable
from typing import Any, ClassVar, NamedTuple, TypeVar

if sys.version_info >= (3, 11):
    from typing import dataclass_transform
else:  # pragma: no cover - only type checkers read it
    def dataclass_transform(**_kwargs: object) -> Callable[[Callable], Callable]:
        return lambda decorator: decorator

MAX_TEXT_BYTES = 64
"""Longest UTF-8 text field (firmware version, device and host names)."""

KINDS: dict[str, tuple[str, str]] = {
    "u8": ("uint8_t", "B"), "i8": ("int8_t", "b"), "u16": ("uint16_t", "H"),
    "i16": ("int16_t", "h"), "u32": ("uint32_t", "I"), "i32": ("int32_t", "i"),
    "u64": ("uint64_t", "Q"), "i64": ("int64_t", "q"), "f32": ("float", "f"),
    "bool": ("uint8_t", "?"), "text": ("text", ""),
}
"""Wire kinds: the C type the spec names and the ``struct`` code ('' when the size varies).
``bool`` travels as a uint8_t, 1 or 0; any non-zero byte reads as True."""
_ARRAY = re.compile(r"^(\w+)\[(\d+|H\*W)\]$")
_M = TypeVar("_M", bound="Message")


class PayloadError(ValueError):
    """A payload that does not hold the message its type id announces (too short, bad text)."""


class Unit(NamedTuple):
    """A wire unit that is a fraction of a whole one: ``Unit("0.01 deg", 100)``."""

    label: str
    """As the spec's tables print it."""
    steps: int
    """Wire steps per whole unit; a ``scaled`` property divides by it."""


class Field(NamedTuple):
    """One payload field as the spec lists it: name, C type, unit and meaning.

    ``ctype`` is a C99 fixed-width type (``uint8_t`` ... ``uint64_t``, ``int8_t`` ...,
    ``float`` = IEEE 754 binary32), an array of one (``int16_t[3]``, ``uint8_t[H*W]``) or
    ``text`` (a uint8_t byte count followed by that many UTF-8 bytes). All little-endian.
    ``code`` is its ``struct`` code (``"B"``, ``"3h"``), empty when its size varies.
    """

    name: str
    ctype: str
    unit: str
    meaning: str
    code: str = ""
    since: int = 0
    """The minor version that appended the field (0: there from the start)."""

    @classmethod
    def of(cls, name: str, kind: str, meaning: str, unit: str | Unit = "",
           since: int = 0) -> Field:
        """The field of a wire ``kind`` (``"u16"``, ``"i16[3]"``, ``"u8[H*W]"``, ...)."""
        ctype, code, _count = _parse_kind(kind)
        return cls(name, ctype, unit.label if isinstance(unit, Unit) else unit, meaning, code,
                   since)


@dataclasses.dataclass(frozen=True)
class WireSpec:
    """What ``wire`` records in a dataclass field's metadata."""

    kind: str
    meaning: str
    unit: str | Unit
    scaled: str | None
    since: int = 0

    @property
    def count(self) -> int:
        """Elements of an array kind (travels as a tuple), 0 for a scalar or text."""
        return _parse_kind(self.kind)[2]


def wire(kind: str, meaning: str, unit: str | Unit = "", *, scaled: str | None = None,
         default: Any = dataclasses.MISSING, since: int = 0) -> Any:
    """A dataclass field that travels as ``kind``; ``scaled`` names a property for its value in
    whole units (``unit`` must then be a ``Unit``). ``since=N``: appended by minor version N, of
    fixed size, None when absent (its default)."""
    _, code, _ = _parse_kind(kind)
    if scaled is not None and not isinstance(unit, Unit):
        raise TypeError(f"scaled field {scaled!r} needs a Unit, not {unit!r}")
    if since:
        if not code or _parse_kind(kind)[2]:
            raise TypeError("a field appended by a minor version must be a fixed-size scalar")
        default = None
    spec = WireSpec(kind, meaning, unit, scaled, since)
    return dataclasses.field(default=default, metadata={"wire": spec})


def _parse_kind(kind: str) -> tuple[str, str, int]:
    """(C type, struct code, array count) of a wire kind."""
    if kind in KINDS:
        return (*KINDS[kind], 0)
    match = _ARRAY.match(kind)
    if match is None or match.group(1) not in KINDS or match.group(1) in ("text", "bool"):
        raise ValueError(f"unknown wire kind {kind!r}")
    ctype, code = KINDS[match.group(1)]
    size = match.group(2)
    if not size.isdigit():
        return f"{ctype}[{size}]", "", 0
    return f"{ctype}[{size}]", size + code, int(size)


def fixed_struct(fields: tuple[Field, ...] | list[Field]) -> struct.Struct:
    """The little-endian ``struct`` of fixed-size ``fields``, in their order."""
    if not all(f.code for f in fields):
        raise ValueError("fixed_struct needs fixed-size fields only")
    return struct.Struct("<" + "".join(f.code for f in fields))


def pack_text(text: str, name: str) -> bytes:
    """A text field's bytes: a uint8_t count, then the UTF-8 (``ValueError`` if too long)."""
    raw = text.encode("utf-8")
    if len(raw) > MAX_TEXT_BYTES:
        raise ValueError(f"{name} is {len(raw)} bytes in UTF-8, at most {MAX_TEXT_BYTES}")
    return bytes((len(raw),)) + raw


def unpack_text(payload: bytes, offset: int) -> tuple[str, int]:
    """The text field at ``offset`` and the offset after it (``PayloadError`` if cut short or
    longer than ``MAX_TEXT_BYTES``); invalid UTF-8 reads as U+FFFD."""
    if offset >= len(payload):
        raise PayloadError("text field missing")
    if payload[offset] > MAX_TEXT_BYTES:
        raise PayloadError(f"text field of {payload[offset]} bytes, at most {MAX_TEXT_BYTES}")
    end = offset + 1 + payload[offset]
    if end > len(payload):
        raise PayloadError("text field longer than the payload")
    return payload[offset + 1:end].decode("utf-8", errors="replace"), end


class Message:
    """Base of every message: a type id and a payload codec.

    Subclasses are frozen dataclasses. Decoders accept payloads longer than the layout they know
    (a newer minor version may append fields) and reject shorter ones with ``PayloadError`` (or
    ``struct.error``).
    """

    __slots__ = ()
    TYPE_ID: ClassVar[int]
    SINCE: ClassVar[int] = 0
    """The minor version that added the message type (0: there from 1.0)."""
    LAYOUT: ClassVar[tuple[Field, ...]]
    """The payload's fields in wire order (the spec's table is generated from it)."""

    def encode_payload(self) -> bytes:
        """The payload bytes of this message (without header, CRC or COBS)."""
        raise NotImplementedError

    @classmethod
    def decode_payload(cls: type[_M], payload: bytes) -> _M:
        """The message held by ``payload``; ``PayloadError`` (or ``struct.error``) if it can't."""
        raise NotImplementedError


class Command(Message):
    """A host -> device message; the device answers each with ACK or NAK carrying its seq.

    ``REPLY_TYPE`` names the message the device sends just before the ACK, when there is one.
    """

    __slots__ = ()
    REPLY_TYPE: ClassVar[type[Message] | None] = None


MESSAGE_TYPES: dict[int, type[Message]] = {}


@dataclass_transform(frozen_default=True, field_specifiers=(wire,))
def message(type_id: int, *, reply: type[Message] | None = None, since: int = 0,
            registry: dict[int, type[Message]] | None = None) -> Callable[[type[_M]], type[_M]]:
    """Make the class a frozen, slotted dataclass with the codec of its ``wire`` fields (unless
    it defines ``encode_payload``, ``decode_payload`` and ``LAYOUT`` itself) and register it
    under ``type_id`` in ``registry`` (``MESSAGE_TYPES``; ids must be unique). ``since=N``: the
    type was added by minor version N (a device answering as an older minor does not know it)."""
    types = MESSAGE_TYPES if registry is None else registry

    def build(cls: type[_M]) -> type[_M]:
        if type_id in types:
            raise ValueError(f"type id 0x{type_id:02X} used twice")
        if reply is not None and not issubclass(cls, Command):
            raise TypeError(f"{cls.__name__} answers no command, so it has no reply")
        own = [name for name in ("encode_payload", "decode_payload", "LAYOUT") if name in vars(cls)]
        if own and len(own) < 3:
            raise TypeError(f"{cls.__name__} defines {', '.join(own)} but not all three of "
                            "encode_payload, decode_payload and LAYOUT")
        cls = dataclasses.dataclass(frozen=True, slots=True)(cls)
        if not own:
            install_codec(cls)
        cls.TYPE_ID = type_id
        cls.SINCE = since
        if reply is not None:
            cls.REPLY_TYPE = reply
        types[type_id] = cls
        return cls

    return build


def install_codec(cls: type) -> None:
    """Give the dataclass ``cls``, whose fields are all ``wire`` fields, its ``LAYOUT``,
    ``STRUCT`` (the fixed-size fields), ``encode_payload``, ``decode_payload`` and scaled
    properties."""
    specs: list[tuple[str, WireSpec]] = []
    for f in dataclasses.fields(cls):
        spec = f.metadata.get("wire")
        if not isinstance(spec, WireSpec):
            raise TypeError(f"{cls.__name__}.{f.name} is not declared with wire()")
        specs.append((f.name, spec))
    fixed = [(name, spec) for name, spec in specs if spec.kind != "text" and not spec.since]
    texts = [(name, spec) for name, spec in specs if spec.kind == "text"]
    appended = [(name, spec) for name, spec in specs if spec.since]
    layout = tuple(Field.of(name, spec.kind, spec.meaning, spec.unit, spec.since)
                   for name, spec in fixed + texts + appended)
    if not all(f.code for f in layout[:len(fixed)]):
        raise TypeError(f"{cls.__name__}: a field of variable size needs a codec of its own")
    packer = fixed_struct(layout[:len(fixed)])
    tail = fixed_struct(layout[len(fixed) + len(texts):])
    namespace: dict[str, Any] = {
        "pack": packer.pack, "unpack_from": packer.unpack_from, "pack_text": pack_text,
        "unpack_text": unpack_text, "PayloadError": PayloadError, "pack_tail": tail.pack,
        "unpack_tail": tail.unpack_from,
    }
    cls.LAYOUT = layout
    cls.STRUCT = packer
    cls.encode_payload = _compile(_encode_source(fixed, texts, appended), "encode_payload",
                                  namespace, cls)
    cls.decode_payload = classmethod(_compile(
        _decode_source(cls.__name__, specs, fixed=fixed, texts=texts, appended=appended,
                       fixed_size=packer.size, tail_size=tail.size),
        "decode_payload", namespace, cls,
    ))
    for name, spec in specs:
        if spec.scaled is not None:
            _add_scaled_property(cls, name, spec)


def _values(fields: list[tuple[str, WireSpec]]) -> str:
    return ", ".join(f"*self.{name}" if spec.count else f"self.{name}" for name, spec in fields)


def _encode_source(fixed: list[tuple[str, WireSpec]], texts: list[tuple[str, WireSpec]],
                   appended: list[tuple[str, WireSpec]]) -> str:
    parts = [f"pack({_values(fixed)})"] if fixed else ['b""']
    parts += [f"pack_text(self.{name}, {name!r})" for name, _ in texts]
    body = f"    payload = {' + '.join(parts)}\n"
    if appended:
        # Appended fields go out together, or not at all (as an older version sends them).
        body += (f"    if self.{appended[0][0]} is not None:\n"
                 f"        payload += pack_tail({_values(appended)})\n")
    return f"def encode_payload(self):\n{body}    return payload\n"


def _decode_source(class_name: str, specs: list[tuple[str, WireSpec]], *,
                   fixed: list[tuple[str, WireSpec]], texts: list[tuple[str, WireSpec]],
                   appended: list[tuple[str, WireSpec]], fixed_size: int, tail_size: int) -> str:
    head = "def decode_payload(cls, payload):\n"
    if not specs:
        return head + "    return cls()\n"
    if not texts and not appended and not any(spec.count for _, spec in fixed):
        return head + "    return cls(*unpack_from(payload))\n"
    lines = []
    if texts or appended:
        lines += [f"if len(payload) < {fixed_size}:",
                  f"    raise PayloadError(f'{class_name} payload is {{len(payload)}} bytes, "
                  f"needs {fixed_size}')"]
    argument: dict[str, str] = {}
    if fixed:
        lines.append("v = unpack_from(payload)")
        index = 0
        for name, spec in fixed:
            width = spec.count or 1
            argument[name] = f"v[{index}:{index + width}]" if spec.count else f"v[{index}]"
            index += width
    lines.append(f"offset = {fixed_size}")
    for name, _ in texts:
        lines.append(f"{name}, offset = unpack_text(payload, offset)")
        argument[name] = name
    if appended:
        lines += [f"t = unpack_tail(payload, offset) if len(payload) >= offset + {tail_size} "
                  f"else (None,) * {len(appended)}"]
        for index, (name, _) in enumerate(appended):
            argument[name] = f"t[{index}]"
    lines.append(f"return cls({', '.join(argument[name] for name, _ in specs)})")
    return head + "".join(f"    {line}\n" for line in lines)


def _add_scaled_property(cls: type, name: str, spec: WireSpec) -> None:
    unit = spec.unit
    assert isinstance(unit, Unit) and spec.scaled is not None  # checked by wire()
    if hasattr(cls, spec.scaled):
        raise TypeError(f"{cls.__name__}.{spec.scaled} exists already")
    getter = _compile(f"def {spec.scaled}(self):\n    return self.{name} / {unit.steps}\n",
                      spec.scaled, {}, cls)
    getter.__doc__ = f"``{name} / {unit.steps}``: {spec.meaning}"
    setattr(cls, spec.scaled, property(getter))


def _compile(source: str, name: str, namespace: dict[str, Any], owner: type) -> Callable[..., Any]:
    scope = dict(namespace)
    exec(source, scope)  # the source is made above from field names only
    function = scope[name]
    function.__qualname__ = f"{owner.__qualname__}.{name}"
    function.__module__ = owner.__module__
    return function
