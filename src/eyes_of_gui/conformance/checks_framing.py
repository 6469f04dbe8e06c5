"""Checks of what the device does with the frames it receives: F-4 .. F-6, S-2, C-2, C-3.

Each broken frame (another version nibble, a bad CRC, invalid COBS, a frame cut short) carries
a SET_PARAM that would change a parameter, so that GET_PARAM shows whether it was carried out;
a PING follows it, whose ACK to its first transmission shows the device is listening again
(F-6: a PING answered only when retransmitted was lost), and the wait for that ACK also gives a
late answer to the broken frame time to show up. Frames of version 0 and 2 are both tried
(F-4). Garbage is seeded: the same bytes every run.
"""

from __future__ import annotations

import random

from eyes_of_gui.conformance import frames
from eyes_of_gui.conformance.host import Exchange, Outgoing, Received, Sent
from eyes_of_gui.conformance.session import Cases, Session, show, shows
from eyes_of_gui.protocol import messages as m

GARBAGE_SEED = 13
OVERLONG = 300
"""A run longer than any receive buffer: 4 x the 80 bytes that hold every command."""
TEXT_LIMIT = m.MAX_TEXT_BYTES


def _answers(session: Session, sent: Sent) -> list[Received]:
    return [f for f in session.host.since(sent.index)
            if isinstance(f.message, (m.Ack, m.Nak)) and f.message.command_seq == sent.seq]


def _listening(follow: Cases, after: str, ping: Exchange) -> None:
    """F-6's case: the PING after ``after`` ACKed at its first transmission."""
    first = ping.ack and len(ping.sends) == 1
    text = f"PING after {after}: {ping.outcome}"
    if ping.ack and not first:
        text += f" only at transmission {len(ping.sends)}: the first was lost"
    follow.add(first, text, shows(ping))


def _broken(session: Session, cases: Cases, follow: Cases | None, make: str,
            probe: tuple[int, int, int, int] | None) -> None:
    """Send one broken frame (``make`` names its ``frames`` builder), then a PING."""
    seq = session.host.next_seq()
    if probe is not None:
        type_id, payload = m.MessageType.SET_PARAM, m.SetParam(probe[0], probe[2]).encode_payload()
    else:
        type_id, payload = m.MessageType.PING, b""
    builder = {"version": frames.other_version, "version 0": frames.version_zero,
               "crc": frames.bad_crc, "cobs": frames.bad_cobs}[make]
    sent = session.host.send_wire(builder(type_id, payload, seq), seq, type_id, 0,
                                  f"{frames.type_name(type_id)} ({make} broken)")
    ping = session.exchange(m.Ping())
    session.host.run_for(0.05)
    answered = _answers(session, sent)
    evidence = [show(sent), *[show(a) for a in answered], *shows(ping)[-1:]]
    cases.add(not answered, f"{sent.what} seq {seq}: "
              + (f"answered {frames.describe(answered[0].message)}"  # type: ignore[arg-type]
                 if answered else "not answered"), evidence)
    if probe is not None:
        value = session.get_param(probe[0])
        cases.add(value == probe[1], f"{sent.what}: parameter {probe[0]} is {value}"
                  + ("" if value == probe[1] else f", was {probe[1]}: carried out"), evidence)
    if follow is not None:
        _listening(follow, sent.what, ping)


def check_other_version(session: Session) -> None:
    """F-4: good frames of version 2 and 0 are neither answered nor carried out."""
    cases = Cases()
    probe = session.probe_param()
    for make in ("version", "version 0"):
        _broken(session, cases, None, make, probe)
    cases.record(session, "F-4", "frames of version 2 and 0 with a good CRC were dropped")


def check_broken_frames(session: Session) -> None:
    """F-5 (bad CRC, invalid COBS) and F-6 (recovery after those, garbage, overlong runs)."""
    f5, f6 = Cases(), Cases()
    probe = session.probe_param()
    for make in ("crc", "cobs"):
        _broken(session, f5, f6, make, probe)
    rng = random.Random(GARBAGE_SEED)
    garbage = bytes(rng.randrange(256) for _ in range(48))
    overlong = bytes(rng.randrange(1, 256) for _ in range(OVERLONG))
    cut = m.SetParam(probe[0], probe[2]) if probe is not None else m.Ping()
    cut_seq = session.host.next_seq()
    cut_wire = frames.raw_frame(cut.TYPE_ID, cut.encode_payload(), cut_seq)
    junk: list[tuple[str, bytes, int | None]] = [
        ("48 bytes of garbage", garbage, None),
        (f"{OVERLONG} bytes without a zero", overlong, None),
        ("a frame cut short", cut_wire[: len(cut_wire) // 2], cut_seq)]
    for what, data, seq in junk:
        sent = session.host.send_wire(data, seq or 0, cut.TYPE_ID if seq else 0, 0, what)
        ping = session.exchange(m.Ping())
        _listening(f6, what, ping)
        if seq is not None:
            session.host.run_for(0.05)
            answered = _answers(session, sent)
            f5.add(not answered, f"{what} (seq {seq}): "
                   + ("answered" if answered else "not answered"), [show(sent)])
    f5.record(session, "F-5", "bad-CRC, invalid-COBS and cut frames neither answered nor "
              "carried out")
    f6.record(session, "F-6", f"{len(f6.items)} PINGs answered after bad CRC, invalid COBS, "
              "garbage, an overlong run and a cut frame")


def _hello_payload(name: bytes, count: int | None = None) -> bytes:
    return bytes([m.PROTOCOL_MAJOR, m.PROTOCOL_MINOR, len(name) if count is None else count]
                 ) + name


def check_texts(session: Session) -> None:
    """S-2 (a 64-byte host name), C-2 (a 65-byte one) and C-3 (invalid UTF-8)."""

    def hello(name: bytes, what: str, count: int | None = None) -> Exchange:
        return session.host.exchange(Outgoing(m.MessageType.HELLO, _hello_payload(name, count),
                                              what, m.MessageType.HELLO_REPLY))

    longest = hello(b"n" * TEXT_LIMIT, f"HELLO, {TEXT_LIMIT}-byte name")
    ok = longest.ack and len(longest.replies) == 1
    session.record("S-2", ok, f"HELLO with a {TEXT_LIMIT}-byte host name "
                   f"({len(longest.sends[0].wire)} bytes on the wire): {longest.outcome}",
                   shows(longest))
    too_long = hello(b"n" * (TEXT_LIMIT + 1), f"HELLO, {TEXT_LIMIT + 1}-byte name")
    cases = Cases()
    cases.expect(too_long, "NAK BAD_PAYLOAD")
    cases.add(not too_long.replies, "a HELLO_REPLY came before the NAK" if too_long.replies
              else "no HELLO_REPLY", shows(too_long))
    cases.record(session, "C-2", f"HELLO with a {TEXT_LIMIT + 1}-byte text NAKed BAD_PAYLOAD")
    invalid = hello(b"conformance \xff\xfe\xc3", "HELLO, name not UTF-8")
    ok = invalid.ack and len(invalid.replies) == 1
    session.record("C-3", ok, f"HELLO whose name is not UTF-8: {invalid.outcome}"
                   + ("" if ok else ", expected HELLO_REPLY and ACK"), shows(invalid))
