"""Wire declarations: what ``@message`` and ``wire()`` derive from a class, on classes made here
(registered in a registry of the test's own, not in MESSAGE_TYPES)."""

from __future__ import annotations

import struct

import pytest

from eyes_of_gui.protocol import framing
from eyes_of_gui.protocol import messages as m
from eyes_of_gui.protocol.wire import Unit, wire

REGISTRY: dict[int, type[m.Message]] = {}
TENTHS = Unit("0.1 V", 10)


@m.message(0x70, registry=REGISTRY)
class Probe(m.Command):
    """A command with every kind of field, a text field declared among the fixed ones."""

    channel: int = wire("u8", "probe channel")
    label: str = wire("text", "what the probe is")
    volts_tenths: int = wire("i16", "reading", TENTHS, scaled="volts")
    history: tuple[int, int] = wire("u16[2]", "last two readings")
    armed: bool = wire("bool", "1 armed")
    note: str = wire("text", "free text", default="")


def test_fixed_fields_travel_first_then_the_texts_in_declaration_order():
    probe = Probe(3, "ab", -25, (7, 8), True, "z")
    assert probe.encode_payload() == (struct.pack("<Bh2H?", 3, -25, 7, 8, True)
                                      + b"\x02ab" + b"\x01z")
    assert [f.name for f in Probe.LAYOUT] == [
        "channel", "volts_tenths", "history", "armed", "label", "note"]
    assert Probe.STRUCT.format == "<Bh2H?"


def test_the_layout_says_what_the_spec_prints():
    channel, volts, history, armed, label, _ = Probe.LAYOUT
    assert (channel.ctype, channel.unit, channel.meaning) == ("uint8_t", "", "probe channel")
    assert (volts.ctype, volts.unit) == ("int16_t", "0.1 V")
    assert (history.ctype, history.code) == ("uint16_t[2]", "2H")
    assert (armed.ctype, label.ctype) == ("uint8_t", "text")


def test_decode_gives_back_the_message_with_arrays_as_tuples():
    probe = Probe(3, "ab", -25, (7, 8), True)
    decoded = Probe.decode_payload(probe.encode_payload())
    assert decoded == probe
    assert decoded.history == (7, 8)


def test_a_scaled_field_has_a_property_in_whole_units():
    assert Probe(0, "", -25, (0, 0), False).volts == -2.5
    assert "reading" in Probe.volts.__doc__


def test_any_non_zero_byte_is_true():
    payload = bytearray(Probe(0, "", 0, (0, 0), False).encode_payload())
    payload[7] = 5
    assert Probe.decode_payload(bytes(payload)).armed is True


def test_a_payload_cut_short_is_a_payload_error():
    payload = Probe(1, "abc", 0, (0, 0), False).encode_payload()
    for cut in (3, len(payload) - 2):
        with pytest.raises(m.PayloadError):
            Probe.decode_payload(payload[:cut])


def test_the_type_id_and_reply_are_set_and_registered():
    assert Probe.TYPE_ID == 0x70
    assert REGISTRY[0x70] is Probe
    assert 0x70 not in m.MESSAGE_TYPES
    assert Probe.REPLY_TYPE is None
    assert m.SetPid.REPLY_TYPE is m.PidValues


def test_messages_are_frozen():
    with pytest.raises(AttributeError):
        Probe(0, "", 0, (0, 0), False).channel = 1  # type: ignore[misc]


def test_a_type_id_can_be_registered_once():
    with pytest.raises(ValueError, match="0x70 used twice"):
        @m.message(0x70, registry=REGISTRY)
        class Again(m.Command):
            pass


def test_every_field_must_be_declared_with_wire():
    with pytest.raises(TypeError, match=r"Bare\.value is not declared with wire"):
        @m.message(0x71, registry={})
        class Bare(m.Message):
            value: int


def test_an_image_needs_a_codec_of_its_own():
    with pytest.raises(TypeError, match="codec of its own"):
        @m.message(0x72, registry={})
        class Picture(m.Message):
            pixels: bytes = wire("u8[H*W]", "image")


def test_unknown_kinds_and_unscaled_units_are_refused():
    with pytest.raises(ValueError, match="u24"):
        wire("u24", "no such kind")
    with pytest.raises(TypeError, match="needs a Unit"):
        wire("i32", "angle", "deg", scaled="angle")


def test_only_a_command_has_a_reply():
    with pytest.raises(TypeError, match="answers no command"):
        @m.message(0xF0, reply=m.Ack, registry={})
        class Lonely(m.Message):
            pass


def test_hello_reply_keeps_its_constructor_order_and_its_wire_order():
    reply = m.HelloReply(1, 0, "1.0.0", 18, 18, 6, 2, 0x7F, 1024, "Eyes OF")
    assert reply.firmware_version == "1.0.0"
    assert reply.encode_payload()[:12] == struct.pack("<6BIH", 1, 0, 18, 18, 6, 2, 0x7F, 1024)
    (decoded,) = framing.StreamDecoder().feed(framing.encode(reply, 0))
    assert decoded.message == reply
