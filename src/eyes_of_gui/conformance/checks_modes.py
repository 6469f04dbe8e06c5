"""Checks of the mode table of section 8: M-1 .. M-8.

Each case puts the device in the mode it starts from (``Session.go``, always from STOP), sends
one command and reads the answer and the STATUS after it (``Session.status_after``): its mode
and flags. MOVE is sent with a step of 0, so a device that wrongly carries it out does not
move; CALIBRATE re-zeroes the IMU's attitude reference, as the app's Calibrate does.
"""

from __future__ import annotations

from eyes_of_gui.conformance.frames import flag_names
from eyes_of_gui.conformance.host import Outgoing
from eyes_of_gui.conformance.session import Cases, Session, show, shows
from eyes_of_gui.protocol import messages as m

F = m.StatusFlags
D = m.DeviceMode
NAK_BAD_STATE = "NAK BAD_STATE"
NOT_RUNNING = F.RUNNING | F.FLOW_ON | F.TRACKING_ON | F.REFERENCE_SET


def _step(session: Session, cases: Cases, command: m.Command, where: D,
          expect: tuple[str, D], *, need: int = 0, clear: int = 0) -> bool:
    """Send ``command`` (the device being in ``where``) and check its answer and the mode and
    flags of the STATUS after it against ``expect``: (answer, mode)."""
    answer, mode = expect
    exchange = session.exchange(command)
    frame = session.status_after(exchange)
    status = frame.message if frame is not None else None
    what = f"{_name(command)} in {where.name}: {exchange.outcome}"
    if not isinstance(status, m.Status):
        return cases.add(False, what + ", then no STATUS", shows(exchange))
    flags_ok = status.flags & need == need and not status.flags & clear
    ok = exchange.outcome == answer and status.mode == mode and flags_ok
    text = f"{what}, then {_mode(status.mode)} {flag_names(status.flags)}"
    if not ok:
        wanted = f"{answer}, then {mode.name}"
        if need:
            wanted += f" with {flag_names(need)}"
        if clear:
            wanted += f" without {flag_names(clear & status.flags)}"
        text += f"; expected {wanted}"
    return cases.add(ok, text, [*shows(exchange), show(frame)])  # type: ignore[arg-type]


def _name(command: m.Command) -> str:
    if isinstance(command, m.SetTracking):
        return f"SET_TRACKING({int(command.enabled)})"
    if isinstance(command, m.Move):
        return f"MOVE({command.direction}, {command.step_cdeg})"
    return m.MessageType(command.TYPE_ID).name


def _mode(mode: int) -> str:
    try:
        return D(mode).name
    except ValueError:
        return f"mode {mode}"


def _from(session: Session, cases: Cases, mode: D) -> bool:
    """Put the device in ``mode``; a case that fails when it can't be done."""
    why = session.go(mode)
    if why is not None:
        cases.add(False, f"setting up {mode.name}: {why}", [])
    return why is None


def check_start(session: Session) -> None:
    """M-1 and M-2."""
    if session.wants("M-1"):
        cases = Cases()
        if _from(session, cases, D.IDLE):
            _step(session, cases, m.Start(), D.IDLE, ("ACK", D.STREAMING), need=F.RUNNING)
        cases.record(session, "M-1", "START in IDLE: ACK, then STREAMING")
    if session.wants("M-2"):
        cases = Cases()
        if _from(session, cases, D.STREAMING):
            _step(session, cases, m.Start(), D.STREAMING, ("ACK", D.STREAMING), need=F.RUNNING)
        if _from(session, cases, D.FLOW):
            _step(session, cases, m.Start(), D.FLOW, ("ACK", D.FLOW), need=F.REFERENCE_SET)
        if session.has(m.Capability.TRACKING) and _from(session, cases, D.TRACKING):
            _step(session, cases, m.Start(), D.TRACKING, ("ACK", D.TRACKING),
                  need=F.TRACKING_ON | F.REFERENCE_SET)
        cases.record(session, "M-2", "START elsewhere: ACK, mode and reference kept")


def check_stop(session: Session) -> None:
    """M-3: STOP from FLOW and TRACKING, then a START without a reference."""
    cases = Cases()
    if _from(session, cases, D.FLOW):
        _step(session, cases, m.Stop(), D.FLOW, ("ACK", D.IDLE), clear=NOT_RUNNING)
        _step(session, cases, m.Start(), D.IDLE, ("ACK", D.STREAMING),
              clear=F.REFERENCE_SET | F.FLOW_ON)
        since = session.host.received[-1].index if session.host.received else 0
        session.host.run_for(2 * session.frame_period_s)
        later = session.host.since(since)
        flows = [f for f in later if isinstance(f.message, m.FlowReport)]
        stale = [f for f in later if isinstance(f.message, m.Status)
                 and f.message.flags & F.REFERENCE_SET]
        bad = flows or stale
        cases.add(not bad, "after STOP and START: " + (
            f"{len(flows)} FLOW, {len(stale)} STATUS with REFERENCE_SET" if bad else
            "no FLOW, no REFERENCE_SET"), [show(f) for f in bad[:2]])
    if session.has(m.Capability.TRACKING) and _from(session, cases, D.TRACKING):
        _step(session, cases, m.Stop(), D.TRACKING, ("ACK", D.IDLE), clear=NOT_RUNNING)
    cases.record(session, "M-3", "STOP: IDLE, no reference; a START after it has none")


def check_set_reference(session: Session) -> None:
    """M-4 in each mode, and REFERENCE_SET clear until the new reference is read."""
    cases = Cases()
    if _from(session, cases, D.IDLE):
        _step(session, cases, m.SetReference(), D.IDLE, (NAK_BAD_STATE, D.IDLE))
    if _from(session, cases, D.STREAMING):
        _step(session, cases, m.SetReference(), D.STREAMING, ("ACK", D.FLOW), need=F.FLOW_ON)
    if _from(session, cases, D.FLOW):
        exchange = session.exchange(m.SetReference())
        cases.expect(exchange, "ACK", note="SET_REFERENCE in FLOW")
        if exchange.answer is not None:
            limit = session.status_period_s + 0.3
            cleared = session.wait_status(lambda s: not s.flags & F.REFERENCE_SET,
                                          exchange.answer.index, limit)
            cases.add(cleared is not None, "REFERENCE_SET " + (
                "clear until the new reference is read" if cleared is not None else
                "never cleared after SET_REFERENCE in FLOW"), shows(exchange))
            back = session.wait_status(lambda s: bool(s.flags & F.REFERENCE_SET),
                                       exchange.answer.index, 3 * session.frame_period_s + limit)
            mode_ok = back is not None and back.message.mode == D.FLOW  # type: ignore[union-attr]
            cases.add(mode_ok, "then FLOW with the new reference" if mode_ok else
                      "no STATUS in FLOW with REFERENCE_SET after it", [])
    if session.has(m.Capability.TRACKING) and _from(session, cases, D.TRACKING):
        _step(session, cases, m.SetReference(), D.TRACKING, ("ACK", D.TRACKING),
              need=F.TRACKING_ON)
    cases.record(session, "M-4", "SET_REFERENCE: IDLE refused, STREAMING and FLOW give FLOW, "
                 "TRACKING stays")


def check_tracking(session: Session) -> None:
    """M-5 and M-6."""
    if not session.has(m.Capability.TRACKING):
        for rule_id in ("M-5", "M-6"):
            session.skip(rule_id, "no TRACKING capability")
        return
    if session.wants("M-5"):
        cases = Cases()
        for where in (D.IDLE, D.STREAMING):
            for enabled in (False, True):
                if _from(session, cases, where):
                    _step(session, cases, m.SetTracking(enabled), where, (NAK_BAD_STATE, where),
                          clear=F.TRACKING_ON)
        cases.record(session, "M-5", "SET_TRACKING(0) and (1) NAKed BAD_STATE in IDLE and "
                     "STREAMING, mode kept")
    if session.wants("M-6"):
        cases = Cases()
        if _from(session, cases, D.FLOW):
            _step(session, cases, m.SetTracking(False), D.FLOW, ("ACK", D.FLOW))
            if _step(session, cases, m.SetTracking(True), D.FLOW, ("ACK", D.TRACKING),
                     need=F.TRACKING_ON):
                _step(session, cases, m.SetTracking(True), D.TRACKING, ("ACK", D.TRACKING))
                _step(session, cases, m.SetTracking(False), D.TRACKING, ("ACK", D.FLOW),
                      clear=F.TRACKING_ON)
        cases.record(session, "M-6", "FLOW <-> TRACKING by SET_TRACKING, the same value "
                     "changing nothing")


def check_move(session: Session) -> None:
    """M-7: MOVE (step 0) is refused in TRACKING only."""
    if not session.has(m.Capability.TRACKING):
        session.skip("M-7", "no TRACKING capability")
        return
    cases = Cases()
    for where in (D.IDLE, D.STREAMING, D.FLOW):
        if _from(session, cases, where):
            _step(session, cases, m.Move(m.Direction.N, 0), where, ("ACK", where))
    if _from(session, cases, D.TRACKING):
        _step(session, cases, m.Move(m.Direction.N, 0), D.TRACKING, (NAK_BAD_STATE, D.TRACKING))
    cases.record(session, "M-7", "MOVE ACKed in IDLE, STREAMING and FLOW, NAKed BAD_STATE in "
                 "TRACKING")


def check_nak_order(session: Session) -> None:
    """A-10: the fields' NAK before the mode's: MOVE out of range in TRACKING is OUT_OF_RANGE,
    SET_TRACKING cut short in IDLE BAD_PAYLOAD."""
    cases = Cases()
    if session.has(m.Capability.TRACKING) and _from(session, cases, D.TRACKING):
        for command, note in ((m.Move(9, 0), "direction 9 in TRACKING"),
                              (m.Move(m.Direction.N, 9001), "step 9001 in TRACKING")):
            cases.expect(session.exchange(command), "NAK OUT_OF_RANGE", note=note)
    if _from(session, cases, D.IDLE):
        short = Outgoing(m.MessageType.SET_TRACKING, b"", "SET_TRACKING, 0 of 1 byte")
        cases.expect(session.host.exchange(short), "NAK BAD_PAYLOAD", note="in IDLE")
    cases.record(session, "A-10", "out-of-range and short commands NAKed for their fields "
                 "before the mode")


def check_calibrate(session: Session) -> None:
    """M-8: CALIBRATE refused in IDLE; in STREAMING and FLOW it sets CALIBRATED and a reference."""
    cases = Cases()
    if _from(session, cases, D.IDLE):
        _step(session, cases, m.Calibrate(), D.IDLE, (NAK_BAD_STATE, D.IDLE))
    if _from(session, cases, D.STREAMING):
        exchange = session.exchange(m.Calibrate())
        cases.expect(exchange, "ACK", note="CALIBRATE in STREAMING")
        if exchange.answer is not None:
            limit = 3 * session.frame_period_s + session.status_period_s + 0.3
            found = session.wait_status(
                lambda s: bool(s.flags & F.CALIBRATED and s.flags & F.REFERENCE_SET),
                exchange.answer.index, limit)
            mode = found.message.mode if found is not None else None  # type: ignore[union-attr]
            cases.add(found is not None and mode == D.STREAMING,
                      "then STREAMING with CALIBRATED and REFERENCE_SET" if mode == D.STREAMING
                      else f"no STATUS with CALIBRATED and REFERENCE_SET in STREAMING (mode "
                           f"{mode})", shows(exchange) + ([show(found)] if found else []))
    if _from(session, cases, D.FLOW):
        _step(session, cases, m.Calibrate(), D.FLOW, ("ACK", D.FLOW), need=F.CALIBRATED)
    cases.record(session, "M-8", "CALIBRATE: IDLE refused; STREAMING and FLOW kept, "
                 "CALIBRATED and a reference taken")
