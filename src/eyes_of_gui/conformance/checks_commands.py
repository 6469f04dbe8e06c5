"""Checks of how commands are answered: A-1 .. A-3 and A-5 .. A-9 (A-4 is with the streams).

Unknown types, device -> host types, payloads cut short or with bytes after their layout, and
values out of range are sent by hand (``Outgoing`` with a made-up payload). Whether a refused
command changed something is read back with GET_PID / GET_PARAM; STATUS.commands_received is
read from the STATUS a mode change sends at once, so that it counts exactly the frames between.
"""

from __future__ import annotations

import struct

from eyes_of_gui.conformance import frames as wire
from eyes_of_gui.conformance.host import Exchange, Outgoing
from eyes_of_gui.conformance.session import Cases, Session, show, shows
from eyes_of_gui.protocol import framing
from eyes_of_gui.protocol import messages as m

UNKNOWN_TYPE = 0x7F
"""A command type id no version of the protocol has used."""
EXTRA = b"\xa5\x5a\x01"
"""Bytes after a command's layout (A-8)."""


def _raw(type_id: int, payload: bytes, what: str) -> Outgoing:
    return Outgoing(type_id, payload, what)


def _status_payload() -> bytes:
    return m.Status(0, 0, 0, 0, 0, 0, 0, 0).encode_payload()


def check_one_answer(session: Session) -> None:
    """A-1: one ACK or NAK with the seq and type, for known, unknown and broken commands."""
    outgoing = [Outgoing.of(m.Ping()), Outgoing.of(m.GetPid(0)),
                Outgoing.of(m.GetParam(m.ParamId.SPEED_LIMIT_DPS)),
                _raw(UNKNOWN_TYPE, b"", f"type 0x{UNKNOWN_TYPE:02X}"),
                _raw(m.MessageType.STATUS, _status_payload(), "STATUS (a device type)"),
                _raw(m.MessageType.GET_PARAM, b"\x03", "GET_PARAM, 1 byte")]
    exchanges = [session.host.exchange(o) for o in outgoing]
    session.host.run_for(0.15)
    cases = Cases()
    for exchange in exchanges:
        first = exchange.sends[0]
        answers = [f for f in session.host.since(first.index - 1)
                   if isinstance(f.message, (m.Ack, m.Nak)) and f.message.command_seq
                   == exchange.seq]
        types = {f.message.command_type for f in answers}  # type: ignore[union-attr]
        count_ok = len(answers) == 1 or 1 <= len(answers) <= len(exchange.sends)
        text = (f"{exchange.outgoing.what} seq {exchange.seq}: {len(answers)} answers to "
                f"{len(exchange.sends)} transmission(s)")
        if types - {exchange.outgoing.type_id}:
            text += f", naming type(s) {sorted(types)} instead of {exchange.outgoing.type_id}"
        cases.add(count_ok and types == {exchange.outgoing.type_id}, text, shows(exchange))
    cases.record(session, "A-1", f"{len(exchanges)} commands (known, unknown, device type, cut "
                 "short), one ACK or NAK each with its seq and type")


def check_replies(session: Session) -> None:
    """A-2 and A-3: a reply then the ACK, naming the command's seq; no reply before a NAK."""
    a2, a3 = Cases(), Cases()
    exchanges: list[Exchange] = []
    if session.hello_exchange is not None:
        exchanges.append(session.hello_exchange)
    if session.has(m.Capability.PID):
        got = session.exchange(m.GetPid(0))
        exchanges.append(got)
        if isinstance(got.reply, m.PidValues):
            r = got.reply
            exchanges.append(session.exchange(m.SetPid(0, r.kp_centi, r.ki, r.kd_tenthousandths)))
    probe = session.probe_param()
    if probe is not None:
        param_id, now, _a, _b = probe
        exchanges.append(session.exchange(m.GetParam(param_id)))
        exchanges.append(session.exchange(m.SetParam(param_id, now)))
    if session.has(m.Capability.PARAM_INFO):
        exchanges.append(session.exchange(m.GetParamInfo(0)))
    for exchange in exchanges:
        a2.add(exchange.ack and len(exchange.replies) == 1,
               f"{exchange.outgoing.what}: {len(exchange.replies)} reply before "
               f"{exchange.outcome}, expected 1 before ACK", shows(exchange))
        reply = exchange.reply
        if reply is not None:
            seq = getattr(reply, "command_seq", None)
            a3.add(seq == exchange.seq, f"{type(reply).__name__} answering seq {exchange.seq} "
                   f"names command_seq {seq}", shows(exchange))
    refused = [m.GetParam(session.unknown_param_id()), m.GetPid(3)]
    for command in refused:
        exchange = session.exchange(command)
        a2.add(exchange.nak_code is not None and not exchange.replies,
               f"{exchange.outgoing.what} (refused): {len(exchange.replies)} reply before "
               f"{exchange.outcome}, expected a NAK alone", shows(exchange))
    a2.record(session, "A-2", f"{len(exchanges)} replies before their ACK, no reply before "
              f"{len(refused)} NAKs")
    if not session.before_1_1("A-3"):
        a3.record(session, "A-3", f"{len(a3.items)} replies name their command's seq")


def check_unknown(session: Session) -> None:
    """A-5: an unknown type, and device -> host type ids, are NAKed UNKNOWN_COMMAND."""
    cases = Cases()
    outgoing = [_raw(UNKNOWN_TYPE, b"", f"type 0x{UNKNOWN_TYPE:02X}"),
                _raw(m.MessageType.STATUS, _status_payload(), "STATUS (a device type)"),
                _raw(m.MessageType.ACK, struct.pack("<HB", 1, m.MessageType.PING),
                     "ACK (a device type)")]
    if session.device.hello is not None and session.minor < 1:
        outgoing.append(Outgoing.of(m.GetParamInfo(0)))  # section 14: new in 1.1
    for item in outgoing:
        cases.expect(session.host.exchange(item), "NAK UNKNOWN_COMMAND")
    cases.record(session, "A-5", f"{len(outgoing)} frames NAKed UNKNOWN_COMMAND")


def check_short_payloads(session: Session) -> None:
    """A-6: each known command cut short is NAKed BAD_PAYLOAD."""
    cases = Cases()
    outgoing = [_raw(m.MessageType.MOVE, b"\x00\x00", "MOVE, 2 of 3 bytes"),
                _raw(m.MessageType.HELLO, b"\x01", "HELLO, 1 byte")]
    if session.has(m.Capability.TRACKING):
        outgoing.append(_raw(m.MessageType.SET_TRACKING, b"", "SET_TRACKING, 0 of 1 byte"))
    if session.has(m.Capability.PARAM_INFO):
        outgoing.append(_raw(m.MessageType.GET_PARAM_INFO, b"\x00", "GET_PARAM_INFO, 1 of 2 "
                             "bytes"))
    if session.has(m.Capability.PID):
        pid = session.get_pid(0) or (0, 0, 0)
        full = m.SetPid(0, *pid).encode_payload()
        outgoing += [_raw(m.MessageType.SET_PID, full[:-1], "SET_PID, 6 of 7 bytes"),
                     _raw(m.MessageType.GET_PID, b"", "GET_PID, 0 of 1 byte")]
    probe = session.probe_param()
    if probe is not None:
        full = m.SetParam(probe[0], probe[1]).encode_payload()
        outgoing += [_raw(m.MessageType.SET_PARAM, full[:-1], "SET_PARAM, 5 of 6 bytes"),
                     _raw(m.MessageType.GET_PARAM, full[:1], "GET_PARAM, 1 of 2 bytes")]
    for item in outgoing:
        cases.expect(session.host.exchange(item), "NAK BAD_PAYLOAD")
    cases.record(session, "A-6", f"{len(outgoing)} commands cut short NAKed BAD_PAYLOAD")


def check_out_of_range(session: Session) -> None:
    """A-7: PID gains, axes, parameter values, MOVE directions and steps. PARAM_STORAGE
    actions are not probed: a firmware that took an unknown action for STORE would write its
    flash (section 16)."""
    cases = Cases()
    why = session.go(m.DeviceMode.IDLE)
    if why is not None:
        session.skip("A-7", why)
        return
    if session.has(m.Capability.PID):
        pid = session.get_pid(0)
        if pid is not None:
            kp, ki, kd = pid
            limits = m.PID_LIMITS
            for gains in ((limits.kp_centi_max + 1, ki, kd), (kp, limits.ki_max + 1, kd),
                          (kp, ki, limits.kd_tenthousandths_max + 1)):
                cases.expect(session.exchange(m.SetPid(0, *gains)), "NAK OUT_OF_RANGE")
            after = session.get_pid(0)
            cases.add(after == pid, f"PID of axis 0 {pid} before, {after} after", [])
            cases.expect(session.exchange(m.SetPid(3, kp, ki, kd)), "NAK OUT_OF_RANGE",
                         note="axis 3")
        cases.expect(session.exchange(m.GetPid(3)), "NAK OUT_OF_RANGE", note="axis 3")
    for param_id in _range_params(session):
        spec = session.device.params[param_id]
        before = session.get_param(param_id)
        for value in (spec.maximum + 1, spec.minimum - 1):
            if -(2 ** 31) <= value < 2 ** 31:
                cases.expect(session.exchange(m.SetParam(param_id, value)), "NAK OUT_OF_RANGE",
                             note=f"{spec.name} {spec.minimum}..{spec.maximum}")
        after = session.get_param(param_id)
        cases.add(after == before, f"{spec.name} {before} before, {after} after", [])
    directions = 6 if session.minor >= 1 else 4
    cases.expect(session.exchange(m.Move(directions, 0)), "NAK OUT_OF_RANGE",
                 note=f"direction {directions}")
    cases.expect(session.exchange(m.Move(m.Direction.N, 9001)), "NAK OUT_OF_RANGE",
                 note="step 9001")
    cases.record(session, "A-7", f"{len(cases.items)} values out of range refused, nothing "
                 "changed")


def _range_params(session: Session) -> list[int]:
    probe = session.probe_param()
    wanted = [probe[0]] if probe is not None else []
    wanted += [m.ParamId.FLOW_METHOD, m.ParamId.MOTOR_PITCH_ON]
    return [p for p in dict.fromkeys(wanted) if p in session.device.params]


def check_extra_bytes(session: Session) -> None:
    """A-8: PING, GET_PARAM, SET_PARAM, GET_PID, SET_PID and MOVE (step 0) with bytes after
    their layout."""
    cases = Cases()
    move = session.host.exchange(_raw(m.MessageType.MOVE, m.Move(m.Direction.N, 0)
                                      .encode_payload() + EXTRA, "MOVE(N, 0) + 3 bytes"))
    in_tracking = move.nak_code == m.NakCode.BAD_STATE and _tracking(session)
    cases.add(move.ack or in_tracking, f"MOVE(N, 0) + 3 bytes: {move.outcome}", shows(move))
    cases.expect(session.host.exchange(_raw(m.MessageType.PING, EXTRA, "PING + 3 bytes")), "ACK")
    probe = session.probe_param()
    if probe is not None:
        param_id, now, a, _b = probe
        got = session.host.exchange(_raw(m.MessageType.GET_PARAM,
                                         m.GetParam(param_id).encode_payload() + EXTRA,
                                         "GET_PARAM + 3 bytes"))
        reply = got.reply
        ok = got.ack and isinstance(reply, m.ParamValue) and reply.value == now
        cases.add(ok, f"GET_PARAM({param_id}) + 3 bytes: {got.outcome}, value "
                  f"{getattr(reply, 'value', None)} (is {now})", shows(got))
        put = session.host.exchange(_raw(m.MessageType.SET_PARAM,
                                         m.SetParam(param_id, a).encode_payload() + EXTRA,
                                         "SET_PARAM + 3 bytes"))
        value = session.get_param(param_id)
        cases.add(put.ack and value == a, f"SET_PARAM({param_id}, {a}) + 3 bytes: "
                  f"{put.outcome}, value now {value}", shows(put))
    if session.has(m.Capability.PID):
        pid = session.get_pid(0)
        got = session.host.exchange(_raw(m.MessageType.GET_PID, b"\x00" + EXTRA,
                                         "GET_PID + 3 bytes"))
        reply = got.reply
        ok = got.ack and isinstance(reply, m.PidValues) and reply.axis == 0 and \
            (reply.kp_centi, reply.ki, reply.kd_tenthousandths) == pid
        cases.add(ok, f"GET_PID(0) + 3 bytes: {got.outcome}", shows(got))
        if pid is not None:
            put = session.host.exchange(_raw(m.MessageType.SET_PID, m.SetPid(0, *pid)
                                             .encode_payload() + EXTRA, "SET_PID + 3 bytes"))
            reply = put.reply
            ok = put.ack and isinstance(reply, m.PidValues) and \
                (reply.kp_centi, reply.ki, reply.kd_tenthousandths) == pid
            cases.add(ok, f"SET_PID(0, {pid}) + 3 bytes: {put.outcome}", shows(put))
    cases.record(session, "A-8", f"{len(cases.items)} commands with 3 bytes more carried out "
                 "as without them")


def check_counter(session: Session) -> None:
    """A-9: commands_received between the STATUS of a START and the STATUS of a STOP."""
    why = session.go(m.DeviceMode.IDLE)
    if why is not None:
        session.skip("A-9", why)
        return
    start = session.exchange(m.Start())
    if start.answer is None:
        session.skip("A-9", f"START: {start.outcome}")
        return
    limit = session.status_period_s + 0.3
    first = session.wait_status(lambda s: s.mode == m.DeviceMode.STREAMING, start.answer.index,
                                limit)
    if first is None:
        session.skip("A-9", "no STATUS with mode STREAMING after START")
        return
    ping = session.exchange(m.Ping())
    dropped = m.GetParam(m.ParamId.SPEED_LIMIT_DPS).encode_payload()
    seq = session.host.next_seq()
    session.host.send_wire(wire.bad_crc(m.MessageType.GET_PARAM, dropped, seq), seq,
                           m.MessageType.GET_PARAM, 0, "GET_PARAM (bad CRC, not to count)")
    sent = [ping,
            session.exchange(m.Ping(), seq=ping.seq, flags=framing.FLAG_RETRANSMIT),
            session.host.exchange(_raw(UNKNOWN_TYPE, b"", f"type 0x{UNKNOWN_TYPE:02X}")),
            session.host.exchange(_raw(m.MessageType.GET_PARAM, b"\x03", "GET_PARAM, 1 byte"))]
    stop = session.exchange(m.Stop())
    sent.append(stop)
    last = session.wait_status(lambda s: s.mode == m.DeviceMode.IDLE,
                               (stop.answer or stop.sends[-1]).index, limit)
    if last is None:
        session.skip("A-9", "no STATUS with mode IDLE after STOP")
        return
    frames = sum(len(e.sends) for e in sent)
    counted = last.message.commands_received - first.message.commands_received  # type: ignore
    session.record("A-9", counted == frames,
                   f"commands_received went up by {counted} for {frames} answered frames (a "
                   "PING, its retransmission, an unknown type, a short GET_PARAM, STOP; a "
                   "bad-CRC frame not counted)",
                   [show(first), *shows(sent[1])[:1], show(last)])


def _tracking(session: Session) -> bool:
    """Whether the last STATUS says TRACKING (MOVE is refused there, section 8)."""
    for frame in reversed(session.host.received):
        if isinstance(frame.message, m.Status):
            return frame.message.mode == m.DeviceMode.TRACKING
    return False
