"""How a command and its outcome are said: words for the status bar and the panels (no Qt).

The same words serve the status bar, the last-command line under the pad and the PID panel's
tooltips; the colour of each outcome is ``theme.OUTCOME_LEVELS``'.
"""

from __future__ import annotations

from typing import Any

from eyes_of_gui.protocol.messages import Message, NakCode


def command_name(command: Message) -> str:
    """``Move N 1.00°`` style name for a command, as a user would call it."""
    name = type(command).__name__
    if name == "Move":
        direction = "NSEW"[command.direction] if 0 <= command.direction < 4 else "?"
        return f"Move {direction} {command.step_cdeg / 100:.2f}°"
    if name == "SetTracking":
        return f"Tracking {'on' if command.enabled else 'off'}"
    if name == "SetPid":
        return f"SetPid axis {command.axis}"
    if name == "GetPid":
        return f"GetPid axis {command.axis}"
    return name


def nak_reason(code: int | None) -> str:
    if code is None:
        return "no code"
    try:
        return NakCode(code).name
    except ValueError:
        return f"code {code}"


def describe_result(result: Any) -> str:
    """One line for a ``CommandResult``: outcome, round trip, attempts."""
    name = command_name(result.command)
    if result.outcome == "ack":
        rtt = ""
        if result.rtt_s is not None:
            rtt_ms = result.rtt_s * 1e3
            rtt = f" in {rtt_ms:.0f} ms" if rtt_ms >= 1.0 else f" in {rtt_ms:.1f} ms"
        retries = f" after {result.attempts} attempts" if result.attempts > 1 else ""
        return f"{name}: ACK{rtt}{retries}"
    if result.outcome == "nak":
        return f"{name}: NAK ({nak_reason(result.code)})"
    if result.outcome == "closed":
        return f"{name}: not sent, no device connected" if result.attempts == 0 else (
            f"{name}: the link closed before an answer"
        )
    return f"{name}: no answer after {result.attempts} attempts"
