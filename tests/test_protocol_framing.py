"""Framing: CRC, chunking, resync after garbage, exact counters, bounded buffers."""

from __future__ import annotations

import zlib

from cobs import cobs

from eyes_of_gui.protocol import framing
from eyes_of_gui.protocol import messages as m
from message_factories import raw_frame


def _frames(count: int, start_seq: int = 0) -> tuple[list[m.Message], bytes]:
    msgs: list[m.Message] = [
        m.Attitude(i * 10_000, 1.0, 0.0, 0.0, 0.0, i, -i, 2 * i, (i, 0, 0), (0, 0, 16384))
        for i in range(count)
    ]
    wire = b"".join(framing.encode(msg, start_seq + i) for i, msg in enumerate(msgs))
    return msgs, wire


def test_crc_check_value():
    assert zlib.crc32(b"123456789") == 0xCBF43926


def test_frame_layout_is_delimited_cobs():
    wire = framing.encode(m.Ping(), 0x0102)
    assert wire[0] == 0 and wire[-1] == 0
    assert 0 not in wire[1:-1]


def test_one_byte_at_a_time_equals_all_at_once():
    msgs, wire = _frames(20)
    decoder = framing.StreamDecoder()
    got = [d.message for byte in wire for d in decoder.feed(bytes([byte]))]
    assert got == msgs
    assert decoder.stats.bytes == len(wire)
    assert decoder.stats.frames == 20


def test_partial_says_whether_a_feed_ended_inside_a_frame():
    wire = framing.encode(m.Ping(), 7)
    decoder = framing.StreamDecoder()
    assert not decoder.partial
    decoder.feed(wire[: len(wire) // 2])
    assert decoder.partial
    assert [d.message for d in decoder.feed(wire[len(wire) // 2:])] == [m.Ping()]
    assert not decoder.partial


def test_garbage_between_frames_costs_nothing():
    msgs, _ = _frames(3)
    wire = (
        b"boot v1.2\r\n"
        + framing.encode(msgs[0], 0)
        + b"\xff\xfe\x01"
        + framing.encode(msgs[1], 1)
        + framing.encode(msgs[2], 2)
    )
    decoder = framing.StreamDecoder()
    assert [d.message for d in decoder.feed(wire)] == msgs
    assert decoder.stats.seq_gaps == 0
    assert decoder.stats.dropped == 1
    assert decoder.stats.sync_bytes == len(b"boot v1.2\r\n")


def test_bytes_before_the_first_delimiter_are_sync_not_errors():
    msgs, _ = _frames(2)
    mid_frame = framing.encode(msgs[0], 0)[5:]
    wire = mid_frame + framing.encode(msgs[1], 1)
    decoder = framing.StreamDecoder()
    assert [d.message for d in decoder.feed(wire)] == [msgs[1]]
    assert decoder.stats.dropped == 0
    assert decoder.stats.sync_bytes == len(mid_frame) - 1
    decoder.reset()
    assert decoder.feed(mid_frame[:3]) == []
    assert decoder.stats.sync_bytes == len(mid_frame) - 1 + 3


def test_corrupted_frame_is_counted_and_skipped():
    msgs, _ = _frames(3)
    bad = bytearray(framing.encode(msgs[1], 1))
    bad[10] ^= 0x01 if bad[10] != 1 else 0x03
    wire = framing.encode(msgs[0], 0) + bytes(bad) + framing.encode(msgs[2], 2)
    decoder = framing.StreamDecoder()
    assert [d.message for d in decoder.feed(wire)] == [msgs[0], msgs[2]]
    assert decoder.stats.crc_errors + decoder.stats.framing_errors == 1
    assert decoder.stats.seq_gaps == 1


def test_seq_wraps_without_a_gap():
    _, wire = _frames(4, start_seq=0xFFFE)
    decoder = framing.StreamDecoder()
    assert [d.seq for d in decoder.feed(wire)] == [0xFFFE, 0xFFFF, 0, 1]
    assert decoder.stats.seq_gaps == 0
    assert decoder.stats.seq_rewinds == 0


def test_unknown_type_is_counted():
    body = bytes([0x10, 0x7E, 0, 0])
    body += zlib.crc32(body).to_bytes(4, "little")
    decoder = framing.StreamDecoder()
    assert decoder.feed(b"\x00" + cobs.encode(body) + b"\x00") == []
    assert decoder.stats.unknown_types == 1


def test_intact_frames_that_cannot_be_delivered_are_reported_in_order():
    rejected: list[framing.Rejected] = []
    decoder = framing.StreamDecoder(on_rejected=rejected.append)
    wire = (raw_frame(0x7E, b"", 7) + framing.encode(m.Ping(), 8)
            + raw_frame(m.Move.TYPE_ID, b"\x01", 9, framing.FLAG_RETRANSMIT))
    delivered = decoder.feed(wire)
    assert [d.message for d in delivered] == [m.Ping()]
    assert rejected == [framing.Rejected(7, 0x7E, 0, "unknown type"),
                        framing.Rejected(9, m.Move.TYPE_ID, framing.FLAG_RETRANSMIT,
                                         "bad payload")]
    assert (decoder.stats.unknown_types, decoder.stats.bad_payloads) == (1, 1)


def test_oversize_run_is_discarded_not_accumulated():
    decoder = framing.StreamDecoder(max_payload=64)
    decoder.feed(b"\x00")
    for _ in range(100):
        assert decoder.feed(b"\x01" * 1000) == []
    assert decoder.stats.oversize == 1
    msgs, wire = _frames(1)
    assert [d.message for d in decoder.feed(wire)] == msgs
    assert len(decoder._pending) == 0
