"""One conformance run: handshake, save the settings, the checks in order, restore, report.

``run(port, ...)`` takes an open pyserial port (the CLI opens it; a test hands one over) and
returns the ``Report``. The checks run in the order of ``CHECKS``, each setting up the mode it
needs, so one failure does not cascade; the ones that only look at what arrived run last. At the
end the device is stopped, its parameters and PIDs are set back to what they were (unless
``keep_settings``) and the mode it was in is brought back (FLOW and TRACKING with a new
reference); also when the run is interrupted (Ctrl-C: ``InterruptedRunError`` is raised after the
restore, and a second Ctrl-C skips the restore, saying so). A device that stops answering, or
a port that fails, ends the active checks early; what is left is skipped with the reason. A
device whose HELLO_REPLY (or VERSION_MISMATCH NAK) gives another major version is checked on
nothing but H-2: one line says so.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Collection
from dataclasses import dataclass, field

import serial

from eyes_of_gui.conformance import (
    checks_commands,
    checks_framing,
    checks_modes,
    checks_params,
    checks_passive,
    checks_session,
    checks_streams,
    checks_timing,
)
from eyes_of_gui.conformance.host import DeviceSilentError, Host, PortLostError
from eyes_of_gui.conformance.report import Report
from eyes_of_gui.conformance.rules import HOST_ONLY, RULE_IDS, RULES
from eyes_of_gui.conformance.session import Session, shows
from eyes_of_gui.protocol import messages as m

DEFAULT_BAUD = 921_600
RUN_STATUS_PERIOD_MS = 200
"""STATUS_PERIOD_MS for the run when the device has it at 0 (set back at the end)."""
RUN_STREAMS = {m.ParamId.ATTITUDE_PERIOD_MS: 10, m.ParamId.FRAME_STREAM_DIVIDER: 1}
"""What a stream switched off (0, a legal setting) gets for the run (set back at the end)."""


class InterruptedRunError(Exception):
    """The run was stopped by Ctrl-C; ``note`` says what was restored (or that it was not)."""

    def __init__(self, note: str) -> None:
        super().__init__(note)
        self.note = note


@dataclass(frozen=True)
class Check:
    ids: tuple[str, ...]
    run: Callable[[Session], None]


CHECKS: tuple[Check, ...] = (
    Check(("H-1", "H-2"), checks_session.check_hello),
    Check(("S-2", "C-2", "C-3"), checks_framing.check_texts),
    Check(("F-4",), checks_framing.check_other_version),
    Check(("F-5", "F-6"), checks_framing.check_broken_frames),
    Check(("A-1",), checks_commands.check_one_answer),
    Check(("A-2", "A-3"), checks_commands.check_replies),
    Check(("A-5",), checks_commands.check_unknown),
    Check(("A-6",), checks_commands.check_short_payloads),
    Check(("A-7",), checks_commands.check_out_of_range),
    Check(("A-8",), checks_commands.check_extra_bytes),
    Check(("P-1",), checks_params.check_unknown_param),
    Check(("P-2",), checks_params.check_set_get),
    Check(("P-3",), checks_params.check_param_list),
    Check(("D-1", "D-2", "D-3"), checks_session.check_duplicates),
    Check(("H-3",), checks_session.check_version_mismatch),
    Check(("H-5",), checks_session.check_hello_forgets),
    Check(("M-1", "M-2"), checks_modes.check_start),
    Check(("M-3",), checks_modes.check_stop),
    Check(("M-4",), checks_modes.check_set_reference),
    Check(("M-5", "M-6"), checks_modes.check_tracking),
    Check(("M-7",), checks_modes.check_move),
    Check(("A-10",), checks_modes.check_nak_order),
    Check(("M-8",), checks_modes.check_calibrate),
    Check(("H-4",), checks_session.check_hello_keeps_state),
    Check(("A-9",), checks_commands.check_counter),
    Check(("T-1", "T-2", "V-1"), checks_streams.check_streams),
    Check(("T-3",), checks_timing.check_period_changes),
    Check(("T-4",), checks_timing.check_error_status),
    Check(("T-5",), checks_timing.check_overload),
    Check(("A-4",), checks_streams.check_answer_time),
    Check(("P-4",), checks_params.check_storage),
)
PASSIVE = Check(("F-1", "F-2", "F-3", "Q-1", "Q-3", "S-1", "S-5", "V-4"),
                checks_passive.check_passive)


@dataclass
class Saved:
    """What the device had at the start, to set back at the end."""

    mode: int | None = None
    params: dict[int, int] = field(default_factory=dict)
    pids: dict[int, tuple[int, int, int]] = field(default_factory=dict)


def run(port: serial.SerialBase, *, name: str = "", baud: int = DEFAULT_BAUD,
        keep_settings: bool = False, only: Collection[str] | None = None,
        say: Callable[[str], None] | None = None) -> Report:
    """Check the device on ``port`` against the rules ``only`` names (all by default).

    ``say`` gets a line at once when a Ctrl-C starts the restore (the CLI prints it).
    """
    started = time.monotonic()
    selected = set(only) if only else set(RULE_IDS)
    session = Session(Host(port), selected)
    session.baud = baud
    notes: list[str] = []
    ended: str | None = None
    saved = Saved()
    try:
        checks_session.handshake(session)
        other = checks_session.other_major(session)
        if other is not None:
            return _other_major(session, name, other, started)
        _save(session, saved)
        for check in CHECKS:
            if ended is None and session.wants(*check.ids):
                ended = _attempt(session, check)
            if ended is not None:
                for rule_id in check.ids:
                    session.skip(rule_id, ended)
        notes.append(_restore(session, saved, keep_settings) if ended is None else
                     f"settings not restored: {ended}")
    except KeyboardInterrupt:
        try:
            if say is not None:
                say("interrupted: restoring what the device had (Ctrl-C again to skip that)")
            note = _restore(session, saved, keep_settings)
        except KeyboardInterrupt:
            note = "interrupted again: settings not restored; the device may be left stopped " \
                   "or changed"
        except (PortLostError, DeviceSilentError) as exc:
            note = f"interrupted: settings not restored: {exc}"
        raise InterruptedRunError(note) from None
    except PortLostError as exc:
        ended = f"the port failed: {exc}"
        notes.append(ended)
        for check in CHECKS:
            for rule_id in check.ids:
                session.skip(rule_id, ended)
    except DeviceSilentError as exc:
        ended = f"the device stopped answering ({exc})"
        notes.append(ended)
    if session.wants(*PASSIVE.ids):
        PASSIVE.run(session)
    for rule_id, reason in HOST_ONLY.items():
        session.skip(rule_id, reason)
    for entry in RULES:
        session.skip(entry.rule_id, ended or "not checked", entry.level)
    lost = ended is not None and ended.startswith("the port failed")
    return Report(name, session.device.summary(), session.results, time.monotonic() - started,
                  notes, lost)


def _other_major(session: Session, name: str, line: str, started: float) -> Report:
    """The report of a device of another major version: H-2 fails, nothing else is checked."""
    hello = session.hello_exchange
    session.record("H-2", False, line, shows(hello) if hello is not None else [])
    for rule_id in RULE_IDS:
        session.skip(rule_id, line)
    for entry in RULES:
        session.skip(entry.rule_id, line, entry.level)
    report = Report(name, session.device.summary(), session.results,
                    time.monotonic() - started, [line])
    report.other_major = line
    return report


def _attempt(session: Session, check: Check) -> str | None:
    """Run one check; why the run can't go on, or None."""
    try:
        check.run(session)
    except DeviceSilentError as exc:
        return f"the device stopped answering ({exc})"
    return None


def _save(session: Session, saved: Saved) -> None:
    """What the device has now into ``saved`` (filled as it is read, so that an interrupted
    run restores what it had read). A STATUS_PERIOD_MS of 0 (STATUS only on a change, a legal
    setting) is set to ``RUN_STATUS_PERIOD_MS`` for the run: the checks read modes from STATUS.
    ATTITUDE_PERIOD_MS and FRAME_STREAM_DIVIDER of 0 get ``RUN_STREAMS``: the device's clock is
    read from the stamps of its streams (in IDLE at STATUS_PERIOD_MS 0, T-4, ATTITUDE is the only
    one), and S-5 and T-2 judge STEREO_FRAMEs."""
    saved.params.update(checks_params.discover(session))
    for param_id, value in RUN_STREAMS.items():
        if saved.params.get(param_id) == 0:
            session.exchange(m.SetParam(param_id, value))
    period = saved.params.get(m.ParamId.STATUS_PERIOD_MS)
    if period == 0 and session.exchange(m.SetParam(m.ParamId.STATUS_PERIOD_MS,
                                                   RUN_STATUS_PERIOD_MS)).ack:
        period = RUN_STATUS_PERIOD_MS
    if period:
        session.status_period_s = min(period, 2000) / 1000
    status = _last_status(session)
    if status is None:
        found = session.host.wait_for(lambda f: isinstance(f.message, m.Status),
                                      max(1.5, 2 * session.status_period_s))
        status = found.message if found is not None else None  # type: ignore[assignment]
    if status is not None:
        saved.mode = status.mode
    if session.has(m.Capability.PID):
        for axis in range(3):
            gains = session.get_pid(axis)
            if gains is not None:
                saved.pids[axis] = gains


def _last_status(session: Session) -> m.Status | None:
    for frame in reversed(session.host.received):
        if isinstance(frame.message, m.Status):
            return frame.message
    return None


def _restore(session: Session, saved: Saved, keep_settings: bool) -> str:
    """Stop, set back what was saved, bring back the mode; a line saying what was done."""
    session.exchange(m.Stop())
    done = []
    if not keep_settings:
        refused = [pid for pid, value in saved.params.items()
                   if not session.exchange(m.SetParam(pid, value)).ack]
        axes = [axis for axis, gains in saved.pids.items()
                if not session.exchange(m.SetPid(axis, *gains)).ack]
        done.append(f"{len(saved.params) - len(refused)} of {len(saved.params)} parameters and "
                    f"{len(saved.pids) - len(axes)} of {len(saved.pids)} PID axes set back"
                    + (f"; refused: parameters {refused}" if refused else "")
                    + (f"; refused: PID axes {axes}" if axes else ""))
    else:
        done.append("parameters and PIDs left as the checks left them (--keep-settings)")
    if saved.mode in (m.DeviceMode.STREAMING, m.DeviceMode.FLOW, m.DeviceMode.TRACKING):
        mode = m.DeviceMode(saved.mode)
        why = session.go(mode)
        done.append(f"mode {mode.name} again" + (" (a new reference)" if mode >= 2 else "")
                    if why is None else f"mode {mode.name} not restored: {why}")
    elif saved.mode is None:
        done.append("mode unknown at the start (no STATUS): left IDLE")
    else:
        done.append("left IDLE, as found")
    return "restored: " + "; ".join(done)
