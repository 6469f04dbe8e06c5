"""Checks of the handshake and the duplicate memory: H-1 .. H-5, D-1 .. D-3.

The run's first HELLO (``handshake``) answers H-1 and H-2. H-3 sends a HELLO of major 2, then
commands (an unknown type and one cut short among them: VERSION_MISMATCH before any other NAK),
and always ends with a matching HELLO, whatever the device did. H-4 sends a HELLO while the device
streams flow against a reference. H-5 and D-1 .. D-3 use SET_PARAM of a harmless parameter
(``Session.probe_param``): whether a command was carried out shows in GET_PARAM afterwards.
"""

from __future__ import annotations

import contextlib

from eyes_of_gui.conformance.checks_commands import UNKNOWN_TYPE
from eyes_of_gui.conformance.host import Exchange, Outgoing, Received
from eyes_of_gui.conformance.session import Cases, Session, shows
from eyes_of_gui.protocol import framing
from eyes_of_gui.protocol import messages as m

HOST_NAME = "eyes-of-conformance"
RETRANSMIT = framing.FLAG_RETRANSMIT
REMEMBERED = 8
"""Commands a device must remember answers of (D-2)."""
FLOW_FLAGS = (m.StatusFlags.RUNNING | m.StatusFlags.FLOW_ON | m.StatusFlags.TRACKING_ON
              | m.StatusFlags.REFERENCE_SET)


def hello(session: Session, major: int = m.PROTOCOL_MAJOR, name: str = HOST_NAME) -> Exchange:
    return session.exchange(m.Hello(major, m.PROTOCOL_MINOR, name))


def handshake(session: Session) -> Exchange:
    """The run's first HELLO; what it learns goes to ``session.device``."""
    with contextlib.suppress(OSError, ValueError):
        session.host.port.reset_input_buffer()
    session.host.run_for(0.05)
    exchange = hello(session)
    reply = exchange.reply
    if isinstance(reply, m.HelloReply):
        session.device.hello = reply
    session.hello_exchange = exchange
    return exchange


def other_major(session: Session) -> str | None:
    """The line to say when the handshake shows a device of another major version (its
    HELLO_REPLY, or its NAK VERSION_MISMATCH carrying its version), else None."""
    exchange = session.hello_exchange
    reply = session.device.hello
    answer = exchange.answer.message if exchange is not None and exchange.answer else None
    if reply is not None and reply.protocol_major != m.PROTOCOL_MAJOR:
        major, minor = reply.protocol_major, reply.protocol_minor
    elif isinstance(answer, m.Nak) and answer.code == m.NakCode.VERSION_MISMATCH \
            and answer.device_major not in (None, m.PROTOCOL_MAJOR):
        major, minor = answer.device_major, answer.device_minor
    else:
        return None
    return (f"the device speaks protocol {major}.{minor}, another major version: this tester "
            f"checks protocol {m.PROTOCOL_MAJOR}.x devices (update the tester or the device)")


def check_hello(session: Session) -> None:
    """H-1 and H-2 from the handshake."""
    exchange = session.hello_exchange
    if exchange is None:
        session.skip("H-1", "no handshake was made")
        return
    reply = session.device.hello
    cases = Cases()
    answer = exchange.answer.message if exchange.answer is not None else None
    cases.add(isinstance(answer, m.Ack) and answer.command_type == m.MessageType.HELLO,
              f"HELLO seq {exchange.seq}: {exchange.outcome}, expected HELLO_REPLY then ACK",
              shows(exchange))
    cases.add(len(exchange.replies) == 1 and reply is not None,
              f"{len(exchange.replies)} HELLO_REPLY before the answer, expected 1",
              shows(exchange))
    if reply is not None and session.minor >= 1:
        cases.add(reply.command_seq == exchange.seq,
                  f"HELLO_REPLY.command_seq {reply.command_seq}, the HELLO's seq is "
                  f"{exchange.seq}", shows(exchange))
    cases.record(session, "H-1", "HELLO_REPLY, then ACK of the HELLO's seq")
    if reply is None:
        session.record("H-2", False, "no HELLO_REPLY to read protocol_major from",
                       shows(exchange))
    else:
        session.record("H-2", reply.protocol_major == m.PROTOCOL_MAJOR,
                       f"protocol {reply.protocol_major}.{reply.protocol_minor}",
                       shows(exchange)[-2:])


def check_version_mismatch(session: Session) -> None:
    """H-3: a HELLO of major 2, commands while refused, then a HELLO of major 1."""
    cases = Cases()
    probe = session.probe_param()
    try:
        refused = hello(session, m.PROTOCOL_MAJOR + 1, "conformance-major-2")
        cases.expect(refused, "NAK VERSION_MISMATCH")
        cases.add(not refused.replies, f"{len(refused.replies)} HELLO_REPLY to a HELLO of "
                  "major 2, expected none", shows(refused))
        nak = refused.answer.message if refused.answer is not None else None
        hello_reply = session.device.hello
        if session.minor >= 1 and isinstance(nak, m.Nak) and hello_reply is not None:
            mine = (hello_reply.protocol_major, hello_reply.protocol_minor)
            cases.add((nak.device_major, nak.device_minor) == mine,
                      f"NAK carries device version {nak.device_major}.{nak.device_minor}, "
                      f"HELLO_REPLY said {mine[0]}.{mine[1]}", shows(refused))
        cases.expect(session.exchange(m.Ping()), "NAK VERSION_MISMATCH",
                     note="a PING while refused")
        if probe is not None:
            param_id, _now, a, _b = probe
            cases.expect(session.exchange(m.SetParam(param_id, a)), "NAK VERSION_MISMATCH",
                         note="a SET_PARAM while refused")
        for broken in (Outgoing(UNKNOWN_TYPE, b"", f"type 0x{UNKNOWN_TYPE:02X}"),
                       Outgoing(m.MessageType.GET_PARAM, b"\x03", "GET_PARAM, 1 byte")):
            cases.expect(session.exchange(broken), "NAK VERSION_MISMATCH",
                         note="while refused, VERSION_MISMATCH comes first of all NAKs (A-10)")
    finally:
        back = hello(session)
    cases.add(back.ack and len(back.replies) == 1,
              f"HELLO of major 1 after: {back.outcome}, expected HELLO_REPLY and ACK",
              shows(back))
    cases.expect(session.exchange(m.Ping()), "ACK", note="a PING after the matching HELLO")
    if probe is not None:
        param_id, now, _a, _b = probe
        value = session.get_param(param_id)
        cases.add(value == now, f"parameter {param_id} is {value} after, was {now}: the refused "
                  "SET_PARAM was carried out" if value != now else
                  f"parameter {param_id} unchanged", [])
    cases.record(session, "H-3", "NAK VERSION_MISMATCH to the HELLO and the commands after it, "
                 "nothing carried out, until a HELLO of major 1")


def check_hello_keeps_state(session: Session) -> None:
    """H-4: a HELLO in FLOW (a reference taken) changes nothing the host can see."""
    why = session.go(m.DeviceMode.FLOW)
    if why is not None:
        session.skip("H-4", why)
        return
    probe = session.probe_param()
    before_value = session.get_param(probe[0]) if probe is not None else None
    before = _status(session.status_after(session.exchange(m.Ping()), settle_s=0.0))
    frames = [f.message.frame_id for f in session.host.received
              if isinstance(f.message, m.StereoFrame)]
    again = hello(session)
    after = _status(session.status_after(again))
    cases = Cases()
    cases.add(again.ack, f"HELLO: {again.outcome}", shows(again))
    if before is not None and after is not None:
        same = before.mode == after.mode and before.flags & FLOW_FLAGS == after.flags & FLOW_FLAGS
        cases.add(same, f"mode {before.mode} flags 0x{before.flags:02X} before the HELLO, mode "
                  f"{after.mode} flags 0x{after.flags:02X} after", shows(again))
    else:
        cases.add(False, "no STATUS around the HELLO", shows(again))
    if probe is not None:
        value = session.get_param(probe[0])
        cases.add(value == before_value, f"parameter {probe[0]}: {before_value} before, "
                  f"{value} after", [])
    if session.has(m.Capability.STEREO_FRAMES) and frames:
        later = session.host.wait_for(lambda f: isinstance(f.message, m.StereoFrame),
                                      3 * session.frame_period_s)
        ok = later is not None and later.message.frame_id > frames[-1]  # type: ignore[union-attr]
        cases.add(ok, f"STEREO_FRAME {frames[-1]} before the HELLO, "
                  + (f"{later.message.frame_id} after" if later is not None  # type: ignore
                     else "none after"), [])
    cases.record(session, "H-4", "mode, flags, a parameter and the frame stream the same "
                 "across a HELLO")


def _status(frame: Received | None) -> m.Status | None:
    return frame.message if frame is not None and isinstance(frame.message, m.Status) else None


def check_hello_forgets(session: Session) -> None:
    """H-5: a retransmission, after a HELLO, of a SET_PARAM sent before it is carried out."""
    probe = session.probe_param()
    if probe is None:
        session.skip("H-5", "needs GET_PARAM / SET_PARAM (PARAMS capability)")
        return
    param_id, _now, a, b = probe
    first = session.exchange(m.SetParam(param_id, a))
    session.exchange(m.SetParam(param_id, b))
    hello(session)
    again = session.exchange(m.SetParam(param_id, a), seq=first.seq, flags=RETRANSMIT)
    value = session.get_param(param_id)
    evidence = [*shows(first)[:1], *shows(again)]
    session.record("H-5", value == a,
                   f"SET_PARAM({param_id}, {a}) retransmitted after a HELLO: value now {value}"
                   + ("" if value == a else f", expected {a} (answered from the memory, not "
                      "carried out)"), evidence)


def _same_answers(first: Exchange, again: Exchange) -> bool:
    def fields(exchange: Exchange) -> list[object]:
        return [f.message for f in exchange.replies] + [
            exchange.answer.message if exchange.answer is not None else None]
    return again.answer is not None and fields(first) == fields(again)


def _hello_duplicate(session: Session, cases: Cases, param_id: int, a: int, b: int) -> None:
    """A retransmitted HELLO is a duplicate (section 6): the same answers, and the duplicate
    memory it would empty if carried out again still answers SET_PARAM(b)'s retransmission."""
    first = hello(session)
    put = session.exchange(m.SetParam(param_id, b))
    again = session.exchange(m.Hello(m.PROTOCOL_MAJOR, m.PROTOCOL_MINOR, HOST_NAME),
                             seq=first.seq, flags=RETRANSMIT)
    cases.add(_same_answers(first, again), f"retransmitted HELLO seq {first.seq}: "
              + ("the same answers" if _same_answers(first, again) else "other answers"),
              [*shows(first), *shows(again)])
    session.exchange(m.SetParam(param_id, a), seq=put.seq, flags=RETRANSMIT)
    value = session.get_param(param_id)
    cases.add(value == b, f"value {value} after the HELLO's retransmission and SET_PARAM("
              f"{param_id}, {a}) retransmitted as seq {put.seq} (SET_PARAM({param_id}, {b}))"
              + ("" if value == b else ": the HELLO was carried out again, emptying the "
                 "duplicate memory"), shows(again))


def check_duplicates(session: Session) -> None:
    """D-1, D-2 and D-3 on SET_PARAM of one parameter."""
    probe = session.probe_param()
    if probe is None:
        for rule_id in ("D-1", "D-2", "D-3"):
            session.skip(rule_id, "needs GET_PARAM / SET_PARAM (PARAMS capability) to see what "
                         "was carried out")
        return
    param_id, _now, a, b = probe
    if session.wants("D-1"):
        cases = Cases()
        first = session.exchange(m.SetParam(param_id, a))
        last = session.exchange(m.SetParam(param_id, b))
        for original in (last, first):
            again = session.exchange(m.SetParam(param_id, a if original is first else b),
                                     seq=original.seq, flags=RETRANSMIT)
            cases.add(_same_answers(original, again), f"retransmitted seq {original.seq}: "
                      + ("the same answers" if _same_answers(original, again) else
                         "answers differ from the first ones"), [*shows(original), *shows(again)])
        value = session.get_param(param_id)
        cases.add(value == b, f"value {value} after retransmitting SET_PARAM({param_id}, {a}) "
                  f"behind SET_PARAM({param_id}, {b})" + ("" if value == b else
                                                          ": carried out a second time"), [])
        _hello_duplicate(session, cases, param_id, a, b)
        cases.record(session, "D-1", "the same answers again, not carried out again (a "
                     "retransmitted HELLO too)")
    if session.wants("D-2") and not session.before_1_1("D-2"):
        sent = [session.exchange(m.SetParam(param_id, a if n % 2 == 0 else b))
                for n in range(REMEMBERED)]
        oldest = sent[0]
        again = session.exchange(m.SetParam(param_id, a), seq=oldest.seq, flags=RETRANSMIT)
        value = session.get_param(param_id)
        same = _same_answers(oldest, again)
        ok = same and value == b
        session.record("D-2", ok, f"retransmission of the 8th-last command (seq {oldest.seq})"
                       f": {'same answers' if same else 'other answers'}, value {value}"
                       + ("" if value == b else f", expected {b} (carried out again)"),
                       [*shows(oldest)[:1], *shows(again)])
    if session.wants("D-3"):
        first = session.exchange(m.SetParam(param_id, a))
        second = session.exchange(m.SetParam(param_id, b), seq=first.seq)
        reply = second.reply
        value = session.get_param(param_id)
        ok = second.ack and isinstance(reply, m.ParamValue) and reply.value == b and value == b
        session.record("D-3", ok, f"SET_PARAM({param_id}, {b}) with seq {first.seq} again, no "
                       f"RETRANSMIT: {second.outcome}, value {value}"
                       + ("" if ok else f", expected {b} (taken for a duplicate)"),
                       [*shows(first)[:1], *shows(second)])
