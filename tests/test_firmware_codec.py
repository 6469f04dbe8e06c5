"""The C core's framing and messages against the Python host's: golden vectors, CRC-32, COBS,
the stream decoder and the generated tables."""

from __future__ import annotations

import json
import subprocess
import sys
import zlib
from pathlib import Path

import numpy as np
import pytest
from cobs import cobs

from eyes_of_gui.protocol import framing
from eyes_of_gui.protocol import messages as m
from eyes_of_gui.protocol.layout import split_payload
from eyes_of_gui.sim.device import pure

ROOT = Path(__file__).parents[1]
GOLDEN = json.loads((ROOT / "tests" / "data" / "golden.json").read_text(encoding="utf-8"))


pytestmark = pytest.mark.usefixtures("c_core")


def _entry_id(entry: dict) -> str:
    return f"{entry['type']}-seq{entry['seq']}"


def _fields(entry: dict) -> dict:
    """host_encode's arguments from a golden entry: its fields in layout order, as integers,
    floats, texts and images (the generated host_encode takes them so); the sender's version
    is the core's own, and a 1.0 entry (appended fields None) is encoded with minor 0."""
    f = dict(entry["fields"])
    if "left" in f:  # STEREO_FRAME: its images give W and H
        f["height"], f["width"] = np.asarray(f["left"]["pixels"]).shape
    ints, floats, texts, images, minor = [], [], [], [], 1
    for field in m.MESSAGE_TYPES[m.MessageType[entry["type"]]].LAYOUT:
        group, _, name = field.name.rpartition(".")
        value = (f[group] if group else f)[name]
        if field.name in ("device_major", "device_minor"):
            minor = 0 if value is None else minor
        elif field.since and value is None:
            minor = 0
            ints.append(0)  # left out by minor 0, but host_encode reads every field
        elif field.ctype == "text":
            texts.append(value)
        elif field.ctype == "float":
            floats.append(value)
        elif field.ctype.endswith("[H*W]"):
            images.append(np.asarray(value, np.uint8).tobytes())
        else:
            ints += value if isinstance(value, list) else [value]
    return {"fields": ints, "floats": tuple(floats), "texts": tuple(texts),
            "pixels": b"".join(images), "minor": minor}


DEVICE_ENTRIES = [e for e in GOLDEN if m.MessageType[e["type"]] >= 0x80]
COMMAND_ENTRIES = [e for e in GOLDEN if m.MessageType[e["type"]] < 0x80]


@pytest.mark.parametrize("entry", DEVICE_ENTRIES, ids=_entry_id)
def test_the_core_encodes_every_device_message_as_the_golden_frame(entry):
    type_id = int(m.MessageType[entry["type"]])
    payload = pure.encode(type_id, **_fields(entry))
    assert pure.frame(type_id, entry["seq"], payload).hex() == entry["frame_hex"]


@pytest.mark.parametrize("entry", COMMAND_ENTRIES, ids=_entry_id)
def test_the_core_decodes_every_golden_command(entry):
    frames = pure.decode_stream(bytes.fromhex(entry["frame_hex"]))
    ((type_id, seq, flags, length),) = frames.frames
    assert (type_id, seq, flags) == (int(m.MessageType[entry["type"]]), entry["seq"], 0)
    body = cobs.decode(bytes.fromhex(entry["frame_hex"]).strip(b"\x00"))
    payload = body[4:-4]
    assert length == len(payload)
    result, *values = pure.decode_command(type_id, payload)
    assert result == pure.DECODE_OK
    expected, offset = [], 0
    for field, chunk in split_payload(m.COMMAND_TYPES[type_id], payload):
        if field.ctype == "text":
            expected += [len(chunk) - 1, offset + 1]  # its count, where its bytes start
        else:
            expected.append(int(entry["fields"][field.name]))  # a bool decodes as 0 or 1
        offset += len(chunk)
    assert values == expected + [0] * (len(values) - len(expected))


def test_commands_cut_short_are_bad_payloads_and_bytes_after_the_layout_are_ignored():
    sizes = {m.Move: 3, m.SetTracking: 1, m.SetPid: 7, m.GetPid: 1, m.GetParam: 2,
             m.SetParam: 6, m.GetParamInfo: 2, m.ParamStorage: 1}
    for cls, size in sizes.items():
        assert pure.decode_command(cls.TYPE_ID, bytes(size - 1))[0] == pure.DECODE_BAD_PAYLOAD
        assert pure.decode_command(cls.TYPE_ID, bytes(size + 5))[0] == pure.DECODE_OK
    assert pure.decode_command(m.Ping.TYPE_ID, b"extra")[0] == pure.DECODE_OK
    for payload in (b"", b"\x01", b"\x01\x01", b"\x01\x01\x05abc"):
        assert pure.decode_command(m.Hello.TYPE_ID, payload)[0] == pure.DECODE_BAD_PAYLOAD
    # C-2: a text over 64 bytes is refused even when the payload holds it.
    assert pure.decode_command(m.Hello.TYPE_ID, b"\x01\x01\x41" + b"x" * 65)[0] == 2
    assert pure.decode_command(m.Hello.TYPE_ID, b"\x01\x01\x40" + b"x" * 64)[0] == 0
    assert pure.decode_command(m.Ack.TYPE_ID, b"\x00\x00\x01")[0] == pure.DECODE_NOT_COMMAND
    assert pure.decode_command(0x7E, b"")[0] == pure.DECODE_NOT_COMMAND


def test_crc32_is_zlibs_in_every_implementation():
    rng = np.random.default_rng(1)
    assert pure.crc32(b"123456789") == 0xCBF43926
    for length in [*range(0, 20), 100, 255, 256, 1000, 4099]:
        data = rng.integers(0, 256, length, dtype=np.uint8).tobytes()
        expected = zlib.crc32(data)
        for impl in (pure.CRC_BITWISE, pure.CRC_TABLE, pure.CRC_SLICE4, pure.CRC_DEFAULT):
            assert pure.crc32(data, impl=impl) == expected
        # and in pieces, as zlib.crc32(data, crc)
        assert pure.crc32(data[length // 3:], pure.crc32(data[:length // 3])) == expected


def test_cobs_matches_the_host_package_on_random_and_hostile_bodies():
    rng = np.random.default_rng(2)
    for trial in range(3000):
        length = int(rng.integers(0, 800))
        zeros = rng.random() < 0.5
        data = rng.integers(0, 3 if zeros else 256, length, dtype=np.uint8).tobytes()
        if trial % 7 == 0:
            data = bytes(length)  # all zeros
        encoded = pure.cobs_encode(data)
        assert encoded == cobs.encode(data)
        assert pure.cobs_decode(encoded) == data
        junk = rng.integers(1, 256, int(rng.integers(1, 60)), dtype=np.uint8).tobytes()
        try:
            expected = cobs.decode(junk)
        except cobs.DecodeError:
            expected = None
        assert pure.cobs_decode(junk) == expected


def _random_stream(rng: np.random.Generator, frames: int) -> bytes:
    out = bytearray()
    for i in range(frames):
        pick = rng.random()
        if pick < 0.5:
            message = m.SetParam(int(rng.integers(1, 16)), int(rng.integers(-5, 5000)))
            wire = bytearray(framing.encode(message, i, flags=int(rng.integers(0, 2))))
        elif pick < 0.6:
            wire = bytearray(framing.encode(m.Status(i, 1, 1, 0, i, 0, 3, 211300), i))
        elif pick < 0.7:
            wire = bytearray(rng.integers(0, 256, int(rng.integers(1, 80)), dtype=np.uint8))
        elif pick < 0.75:
            wire = bytearray(rng.integers(1, 256, int(rng.integers(2060, 2300)), dtype=np.uint8))
        else:
            wire = bytearray(framing.encode(m.Hello(1, 1, "x" * int(rng.integers(0, 65))), i))
        if rng.random() < 0.3 and len(wire) > 2:
            position = int(rng.integers(0, len(wire)))
            wire[position] ^= 1 << int(rng.integers(0, 8))
        if rng.random() < 0.1:
            del wire[int(rng.integers(0, len(wire))):]
        out += wire
    return bytes(out)


def test_the_stream_decoder_counts_and_delivers_as_the_hosts_does():
    """Same frames, same counters as StreamDecoder (a device sees at most a 2048-byte payload;
    the host counts unknown types and bad payloads apart, the core leaves that to the NAKs)."""
    rng = np.random.default_rng(3)
    for _ in range(40):
        data = bytes(rng.integers(0, 256, int(rng.integers(0, 40)), dtype=np.uint8))
        data += _random_stream(rng, 200)
        got = pure.decode_stream(data)
        rejected = []
        host = framing.StreamDecoder(track_seq=False, on_rejected=rejected.append)
        cut = int(rng.integers(0, len(data)))
        delivered = host.feed(data[:cut]) + host.feed(data[cut:])
        s = host.stats
        assert got.bytes == s.bytes == len(data)
        assert got.crc_errors == s.crc_errors
        assert got.framing_errors == s.framing_errors
        assert got.oversize == s.oversize
        assert got.sync_bytes == s.sync_bytes
        intact = sorted([(d.message.TYPE_ID, d.seq) for d in delivered]
                        + [(r.type_id, r.seq) for r in rejected])
        assert sorted((f[0], f[1]) for f in got.frames) == intact
        assert got.delivered == s.frames + s.unknown_types + s.bad_payloads


def test_the_generated_tables_are_up_to_date():
    result = subprocess.run([sys.executable, str(ROOT / "firmware" / "tools" / "gen_tables.py"),
                             "--check"], capture_output=True, text=True, check=False)
    assert result.returncode == 0, result.stderr
