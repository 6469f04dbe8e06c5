"""Checks over everything the device sent during the run: F-1 .. F-3, Q-1, Q-3, S-1, S-5, V-4.

Nothing is sent for these: every frame received since the port was opened is looked at once
the other checks are done (so the restore's traffic counts too). Sequence numbers allow a gap
only where the host received a run it could not read (a frame damaged on the way). Without
frames to judge (a silent port, or one flooding bytes without a zero) each rule is skipped,
never passed; intact frames larger than the host's decoder takes count as intact.
"""

from __future__ import annotations

import math

from eyes_of_gui.conformance.host import TOO_LARGE, Received
from eyes_of_gui.conformance.rules import MUST, SHOULD
from eyes_of_gui.conformance.session import Session, show
from eyes_of_gui.protocol import messages as m

INTACT = (None, "unknown type", "bad payload", TOO_LARGE)
"""Problems of frames whose CRC and version are right (the device numbered them)."""
EULER_TOLERANCE_DEG = 0.5
NORM_TOLERANCE = 1e-3


def check_passive(session: Session) -> None:
    frames = session.host.received
    if not frames:
        for rule_id in ("F-1", "F-2"):
            session.skip(rule_id, f"no frame arrived ({session.host.sync_bytes} bytes without "
                         "a zero): nothing to judge")
    if not any(f.problem in INTACT for f in frames):
        for rule_id in ("F-3", "Q-1", "Q-3"):
            session.skip(rule_id, "no intact frame arrived: nothing to judge")
    _delimiters(session, frames)
    _crc(session, frames)
    _reserved_bits(session, frames)
    _sequence(session, frames)
    _direction(session, frames)
    _max_payload(session, frames)
    _stereo_frames(session, frames)
    _attitude(session, frames)


def _delimiters(session: Session, frames: list[Received]) -> None:
    bad = [f for f in frames if f.leading_zero is False]
    judged = sum(1 for f in frames if f.leading_zero is not None)
    if not judged:
        session.skip("F-1", "fewer than two frames arrived: nothing to judge")
        return
    session.record("F-1", not bad, f"{len(bad)} of {judged} frames not between two zeros"
                   if bad else f"{judged} frames, each between zero bytes",
                   [show(f) for f in bad[:2]])


def _crc(session: Session, frames: list[Received]) -> None:
    bad = [f for f in frames if f.problem not in INTACT and f.problem != "oversize"]
    kinds = sorted({f.problem for f in bad})  # type: ignore[type-var]
    session.record("F-2", not bad, f"{len(bad)} of {len(frames)} frames unreadable: "
                   + ", ".join(kinds) if bad else f"{len(frames)} frames, every CRC right",
                   [show(f) for f in bad[:2]])


def _reserved_bits(session: Session, frames: list[Received]) -> None:
    bad = [f for f in frames if f.problem in INTACT and f.flags is not None and f.flags & 0x0E]
    session.record("F-3", not bad, f"{len(bad)} frames with reserved bits set" if bad else
                   f"{len(frames)} frames, reserved bits 0", [show(f) for f in bad[:2]])


def _sequence(session: Session, frames: list[Received]) -> None:
    previous: Received | None = None
    unreadable = 0
    bad: list[tuple[Received, Received]] = []
    intact = 0
    for frame in frames:
        if frame.problem not in INTACT or frame.seq is None:
            unreadable += 1
            continue
        intact += 1
        if previous is not None:
            step = (frame.seq - previous.seq) & 0xFFFF  # type: ignore[operator]
            if not 1 <= step <= 1 + unreadable:
                bad.append((previous, frame))
        previous, unreadable = frame, 0
    if intact < 2:
        session.skip("Q-1", f"{intact} intact frame(s): no sequence to judge")
    elif bad:
        first, second = bad[0]
        session.record("Q-1", False, f"{len(bad)} jumps in the device's seq, the first "
                       f"{first.seq} -> {second.seq}", [show(first), show(second)])
    else:
        session.record("Q-1", True, f"{intact} frames numbered one after the other", [])


def _direction(session: Session, frames: list[Received]) -> None:
    bad = [f for f in frames if f.problem in INTACT and f.type_id is not None
           and f.type_id < 0x80]
    session.record("Q-3", not bad, f"{len(bad)} frames with a command type id" if bad else
                   f"{len(frames)} frames, every type id 0x80 or above",
                   [show(f) for f in bad[:2]])


def _max_payload(session: Session, frames: list[Received]) -> None:
    hello = session.device.hello
    if hello is None:
        session.skip("S-1", "no HELLO_REPLY", MUST)
        session.skip("S-1", "no HELLO_REPLY", SHOULD)
        return
    stereo = m.stereo_frame_payload_bytes(hello.sensor_width, hello.sensor_height)
    sized = [f for f in frames if f.body is not None and f.problem in INTACT]
    biggest = max(sized, key=lambda f: len(f.body), default=None)  # type: ignore[arg-type]
    largest = len(biggest.body) - 8 if biggest is not None else 0  # type: ignore[arg-type]
    needed = max(stereo, largest)
    replies = session.hello_exchange.replies if session.hello_exchange is not None else []
    evidence = [show(f) for f in (*replies[:1], *([biggest] if biggest is not None else []))]
    session.record("S-1", hello.max_payload >= needed,
                   f"max_payload {hello.max_payload}, largest payload sent {largest}, a "
                   f"STEREO_FRAME of {hello.sensor_width}x{hello.sensor_height} is {stereo}",
                   evidence, MUST)
    session.record("S-1", hello.max_payload >= 1024, f"max_payload {hello.max_payload}", [],
                   SHOULD)


def _stereo_frames(session: Session, frames: list[Received]) -> None:
    hello = session.device.hello
    stereo = [f for f in frames if f.problem in INTACT and f.type_id == m.MessageType.STEREO_FRAME]
    if hello is None or not stereo:
        session.skip("S-5", "no HELLO_REPLY" if hello is None else "no STEREO_FRAME arrived")
        return
    width, height, bits = hello.sensor_width, hello.sensor_height, hello.sensor_bits
    size = m.stereo_frame_payload_bytes(width, height)
    top = (1 << bits) - 1
    later = hello.protocol_minor > m.PROTOCOL_MINOR  # may append fields (section 14)
    bad = []
    for frame in stereo:
        payload = frame.body[4:-4]  # type: ignore[index]
        problems = []
        if len(payload) < size or (len(payload) > size and not later):
            problems.append(f"payload {len(payload)} bytes, expected {size}"
                            + (" or more" if later else ""))
        if len(payload) >= 22 and (payload[20], payload[21]) != (width, height):
            problems.append(f"{payload[20]}x{payload[21]}, HELLO_REPLY says {width}x{height}")
        pixels = width * height
        if len(payload) >= size:
            image = payload[26:26 + pixels] + payload[30 + pixels:30 + 2 * pixels]
            if max(image) > top:
                problems.append(f"a pixel of {max(image)} > {top} ({bits} bits)")
        if problems:
            bad.append((frame, "; ".join(problems)))
    session.record("S-5", not bad, bad[0][1] if bad else
                   f"{len(stereo)} STEREO_FRAMEs of {width}x{height}, {size} bytes, pixels <= "
                   f"{top}", [show(bad[0][0] if bad else stereo[0])])


def euler_quaternion(yaw_deg: float, pitch_deg: float, roll_deg: float
                     ) -> tuple[float, float, float, float]:
    """``qz(yaw) * qy(pitch) * qx(roll)`` as (w, x, y, z), the spec's Z-Y-X rotation."""
    cy, sy = math.cos(math.radians(yaw_deg) / 2), math.sin(math.radians(yaw_deg) / 2)
    cp, sp = math.cos(math.radians(pitch_deg) / 2), math.sin(math.radians(pitch_deg) / 2)
    cr, sr = math.cos(math.radians(roll_deg) / 2), math.sin(math.radians(roll_deg) / 2)
    return (cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy)


def attitude_problem(report: m.Attitude) -> str | None:
    """Why one ATTITUDE breaks V-4 (None: it keeps it)."""
    q = (report.quat_w, report.quat_x, report.quat_y, report.quat_z)
    norm = math.sqrt(sum(c * c for c in q))
    if not abs(norm - 1.0) <= NORM_TOLERANCE:
        return f"|q| = {norm:.5f}"
    e = euler_quaternion(report.yaw_cdeg / 100, report.pitch_cdeg / 100, report.roll_cdeg / 100)
    dot = min(1.0, abs(sum(a * b for a, b in zip(q, e, strict=True))) / norm)
    angle = math.degrees(2 * math.acos(dot))
    if angle > EULER_TOLERANCE_DEG:
        return f"Euler angles {angle:.2f} deg from the quaternion"
    return None


def _attitude(session: Session, frames: list[Received]) -> None:
    reports = [f for f in frames if isinstance(f.message, m.Attitude)]
    if not reports:
        session.skip("V-4", "no ATTITUDE arrived")
        return
    bad = [(f, p) for f in reports if (p := attitude_problem(f.message)) is not None]  # type: ignore
    session.record("V-4", not bad, f"{len(bad)} of {len(reports)} ATTITUDE: {bad[0][1]}" if bad
                   else f"{len(reports)} ATTITUDE, quaternion and Euler angles agree",
                   [show(bad[0][0] if bad else reports[0])])
