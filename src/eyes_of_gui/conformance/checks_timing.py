"""Checks of the stream schedule under changes and load: T-3, T-4 and T-5.

T-3 changes STATUS_PERIOD_MS and ATTITUDE_PERIOD_MS (to 0 and back, from a long period to a
short one) and looks at what follows on the device's clock: the first message of the new period
at most one period after the change, no burst making up the periods missed, no stamp going back.
T-4 clamps the pitch setpoint at a 1-degree limit (S 9000, wherever it was), steps to 0
(GIMBAL_LIMIT clears), to the limit again (it sets) and back to 0 (it clears), at
STATUS_PERIOD_MS 0 where the device has it. T-5 sets the shortest ATTITUDE period while
STREAMING and counts the bytes that arrive between each PING and its ACK: an answer may wait
behind the frame on the wire and 20 ms of line, not behind a queue of stream frames.
Every parameter changed is set back before the check ends.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterator
from contextlib import contextmanager

from eyes_of_gui.conformance.host import DeviceSilentError, Exchange, Received
from eyes_of_gui.conformance.session import Cases, Session, show, shows
from eyes_of_gui.protocol import messages as m

P = m.ParamId
BITS_PER_BYTE = 10
PERIOD_TOLERANCE = 0.1
CHANGE_S = 0.050
"""STATUS within this of a change (section 9)."""
RC_FRAME_S = 0.020
"""A MOVE reaches the gimbal on the next 50 Hz RC frame: the limit is hit up to this late."""
ANSWER_S = 0.020
HOST_S = 0.010
PINGS = 8
SHORT_MS = 200
LONG_MS = 5000
ATTITUDE_MS = 10


def _wire_s(session: Session, size: int) -> float:
    return size * BITS_PER_BYTE / session.baud


def _largest(session: Session) -> int:
    return max((len(f.wire) for f in session.host.received), default=0)


def _of(frames: list[Received], kind: type) -> list[Received]:
    return [f for f in frames if isinstance(f.message, kind)]


@contextmanager
def _param_set(session: Session, param_id: int) -> Iterator[int | None]:
    """The parameter's value now (None: the device lacks it), set back on the way out."""
    before = session.get_param(param_id) if param_id in session.device.params else None
    try:
        yield before
    finally:
        if before is not None:
            session.exchange(m.SetParam(param_id, before))


def _backwards(frames: list[Received], kind: type) -> Received | None:
    """The first message of ``kind`` stamped earlier than the one before it."""
    last = None
    for frame in _of(frames, kind):
        stamp = frame.message.t_us  # type: ignore[union-attr]
        if last is not None and stamp < last:
            return frame
        last = stamp
    return None


def _after_change(session: Session, cases: Cases, change: Exchange, kind: type, *,
                  period_ms: int, seconds: float) -> None:
    """What follows a change of ``kind``'s period to ``period_ms``: the first one in time, no
    made-up ones (none stamped before the change, none closer than the period allows)."""
    if change.answer is None or change.answer.dev_us is None:
        cases.add(False, f"{change.outgoing.what}: {change.outcome}", shows(change))
        return
    t0 = change.answer.dev_us
    frames = [*change.frames, *session.host.run_for(seconds)]
    got = [f for f in _of(frames, kind) if f.index > change.sends[0].index]
    slack_ms = _wire_s(session, _largest(session)) * 1e3 + CHANGE_S * 1e3
    name = kind.__name__.upper()
    stamps = [f.message.t_us for f in got]  # type: ignore[union-attr]
    if not stamps:
        cases.add(False, f"no {name} in {seconds:.1f} s after {change.outgoing.what}",
                  shows(change))
        return
    first_ms = (stamps[0] - t0) / 1e3
    cases.add(first_ms <= period_ms * (1 + PERIOD_TOLERANCE) + slack_ms,
              f"after {change.outgoing.what} the first {name} {first_ms:.1f} ms later "
              f"(a period is {period_ms} ms)", [*shows(change)[-1:], show(got[0])])
    stale = [f for f in got if f.message.t_us < t0 - slack_ms * 1e3]  # type: ignore[union-attr]
    cases.add(not stale, f"{len(stale)} {name} stamped before {change.outgoing.what} "
              "(missed periods made up)", [show(f) for f in stale[:2]])
    gaps = [(b - a) / 1e3 for a, b in itertools.pairwise(stamps)]
    low = period_ms * (1 - PERIOD_TOLERANCE) - slack_ms
    close = [g for g in gaps if g < low]
    cases.add(not close, f"{len(close)} of {len(gaps)} {name} intervals under {low:.1f} ms "
              f"after {change.outgoing.what} (shortest {min(gaps, default=0):.1f} ms)",
              [show(f) for f in got[:2]])
    went_back = _backwards(frames, kind)
    cases.add(went_back is None, f"{name} t_us went back after {change.outgoing.what}",
              [show(went_back)] if went_back is not None else [])


def check_period_changes(session: Session) -> None:
    """T-3: STATUS 0 -> 200 and 5000 -> 200 ms, ATTITUDE 0 -> 10 ms."""
    params = session.device.params
    if P.STATUS_PERIOD_MS not in params and P.ATTITUDE_PERIOD_MS not in params:
        session.skip("T-3", "the device has neither STATUS_PERIOD_MS nor ATTITUDE_PERIOD_MS")
        return
    cases = Cases()
    with _param_set(session, P.STATUS_PERIOD_MS) as status_ms:
        if status_ms is not None:
            for old in (0, LONG_MS):
                session.exchange(m.SetParam(P.STATUS_PERIOD_MS, old))
                session.host.run_for(1.0 if old == 0 else 0.5)
                change = session.exchange(m.SetParam(P.STATUS_PERIOD_MS, SHORT_MS))
                _after_change(session, cases, change, m.Status, period_ms=SHORT_MS, seconds=0.8)
    has_attitude = session.has(m.Capability.ATTITUDE)
    with _param_set(session, P.ATTITUDE_PERIOD_MS) as attitude_ms:
        if attitude_ms is not None and has_attitude:
            session.exchange(m.SetParam(P.ATTITUDE_PERIOD_MS, 0))
            session.host.run_for(1.0)
            change = session.exchange(m.SetParam(P.ATTITUDE_PERIOD_MS, ATTITUDE_MS))
            _after_change(session, cases, change, m.Attitude, period_ms=ATTITUDE_MS,
                          seconds=0.3)
    cases.record(session, "T-3", f"STATUS 0 -> {SHORT_MS} and {LONG_MS} -> {SHORT_MS} ms, "
                 f"ATTITUDE 0 -> {ATTITUDE_MS} ms: each new period at once, nothing made up, "
                 "no stamp going back")


def _limit_status(session: Session, cases: Cases, move: Exchange, wanted: bool) -> None:
    """A STATUS with GIMBAL_LIMIT as ``wanted``, within the RC frame and 50 ms of the MOVE."""
    what = "set" if wanted else "clear"
    if move.answer is None or move.answer.dev_us is None:
        cases.add(False, f"{move.outgoing.what}: {move.outcome}", shows(move))
        return
    t0 = move.answer.dev_us
    bound_s = RC_FRAME_S + CHANGE_S + _wire_s(session, _largest(session))

    def shows_it(status: m.Status) -> bool:
        return bool(status.error_bits & m.ErrorBits.GIMBAL_LIMIT) == wanted

    found = session.wait_status(shows_it, move.answer.index, bound_s + 0.5)
    if found is None:
        cases.add(False, f"{move.outgoing.what}: no STATUS with GIMBAL_LIMIT {what} after it",
                  shows(move))
        return
    delay_ms = (found.message.t_us - t0) / 1e3  # type: ignore[union-attr]
    cases.add(delay_ms <= bound_s * 1e3, f"{move.outgoing.what}: STATUS with GIMBAL_LIMIT "
              f"{what} {delay_ms:.1f} ms after its ACK (allowed {bound_s * 1e3:.0f} ms: the RC "
              "frame, 50 ms, the largest frame)", [*shows(move)[-1:], show(found)])


def check_error_status(session: Session) -> None:
    """T-4: GIMBAL_LIMIT set and cleared by MOVE, each shown by a STATUS at once."""
    if P.PITCH_LIMIT_DEG not in session.device.params:
        session.skip("T-4", "the device has no PITCH_LIMIT_DEG to reach a limit with")
        return
    why = session.go(m.DeviceMode.IDLE)
    if why is not None:
        session.skip("T-4", why)
        return
    cases = Cases()
    with _param_set(session, P.STATUS_PERIOD_MS) as status_ms, \
            _param_set(session, P.PITCH_LIMIT_DEG):
        if status_ms is not None:
            session.exchange(m.SetParam(P.STATUS_PERIOD_MS, 0))
        session.exchange(m.SetParam(P.PITCH_LIMIT_DEG, 1))
        # wherever the pitch setpoint was (a lowered limit clamps it at once, section 8),
        # S 9000 leaves it clamped at -1 and N 100 brings it to 0, clear of the limit
        session.exchange(m.Move(m.Direction.S, 9000))
        session.host.run_for(0.2)
        _limit_status(session, cases, session.exchange(m.Move(m.Direction.N, 100)), False)
        _limit_status(session, cases, session.exchange(m.Move(m.Direction.N, 9000)), True)
        _limit_status(session, cases, session.exchange(m.Move(m.Direction.S, 100)), False)
    period = "STATUS_PERIOD_MS 0" if status_ms is not None else "its STATUS period"
    cases.record(session, "T-4", f"at {period} and a 1-degree pitch limit, GIMBAL_LIMIT cleared "
                 "by MOVE N 100 from -1, set by N 9000, cleared by S 100, a STATUS at once each "
                 "time")


class _Pings(Cases):
    """T-5's cases and the bytes each answer waited behind."""

    def __init__(self) -> None:
        super().__init__()
        self.worst: list[int] = []


def check_overload(session: Session) -> None:
    """T-5: PINGs at the shortest ATTITUDE period while STREAMING, none behind a queue."""
    spec = session.device.params.get(P.ATTITUDE_PERIOD_MS)
    if spec is None or not session.has(m.Capability.ATTITUDE):
        session.skip("T-5", "the device has no ATTITUDE_PERIOD_MS to load the line with")
        return
    why = session.go(m.DeviceMode.STREAMING)
    if why is not None:
        session.skip("T-5", why)
        return
    fastest = max(1, spec.minimum)
    cases = _Pings()
    try:
        _pings(session, cases, fastest)
    except DeviceSilentError:
        cases.add(False, f"the device stopped answering at ATTITUDE_PERIOD_MS {fastest} "
                  f"and {session.baud} baud: a queue of stream frames stalled it", [])
        raise
    finally:
        cases.record(session, "T-5", f"{PINGS} PINGs at ATTITUDE_PERIOD_MS {fastest} while "
                     f"STREAMING at {session.baud} baud, each answered at once behind at most "
                     f"{max(cases.worst, default=0)} bytes")


def _pings(session: Session, cases: _Pings, fastest: int) -> None:
    with _param_set(session, P.ATTITUDE_PERIOD_MS):
        session.exchange(m.SetParam(P.ATTITUDE_PERIOD_MS, fastest))
        session.host.run_for(0.5)
        for n in range(PINGS):
            session.host.run_for(0.013 * (n + 1))
            ping = session.exchange(m.Ping())
            ahead = sum(len(f.wire) for f in ping.frames[:-1])
            allowed = _largest(session) + int((ANSWER_S + HOST_S) * session.baud
                                              / BITS_PER_BYTE)
            cases.worst.append(ahead)
            first = ping.ack and len(ping.sends) == 1
            cases.add(first and ahead <= allowed,
                      f"PING {n + 1} at ATTITUDE_PERIOD_MS {fastest}: {ping.outcome} at "
                      f"transmission {len(ping.sends)}, behind {ahead} bytes (allowed {allowed}: "
                      f"the largest frame and 30 ms at {session.baud} baud)", shows(ping))
