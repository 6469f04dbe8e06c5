"""Commands: the host's frames decoded, each command run by its handler and answered.

Every command is answered with ACK or NAK (by seq), after its reply message if it has one. The
handlers are looked up by type id in one table; a handler refuses by raising
``CommandRefusedError(code)``, and ``_answer`` is the one place that turns a refusal into the NAK.
A frame with the retransmit flag whose (seq, type) was already answered is answered again from
a cache of 32 without running the command twice. An intact frame that is not a command the
device runs is refused too: UNKNOWN_COMMAND (a device -> host type, an unknown type) or
BAD_PAYLOAD (a command whose payload does not decode). After a HELLO of another protocol major
version every command is refused with VERSION_MISMATCH until a HELLO that matches (spec
section 6). Runs on the emulator core's thread, at the device time of the host's write.
"""

from __future__ import annotations

import logging
from collections import OrderedDict
from collections.abc import Callable
from typing import TYPE_CHECKING, Any, NoReturn

from eyes_of_gui.protocol import framing
from eyes_of_gui.protocol import messages as m
from eyes_of_gui.sim.firmware.identity import hello_reply
from eyes_of_gui.sim.gimbal import GimbalAxis, PidGains

if TYPE_CHECKING:
    from eyes_of_gui.sim.firmware.device import Firmware

logger = logging.getLogger(__name__)

REPLY_CACHE = 32
"""How many answered commands are remembered to answer their retransmissions."""

MOVE_DIRECTIONS: dict[int, tuple[GimbalAxis, float]] = {
    m.Direction.N: (GimbalAxis.PITCH, 1.0), m.Direction.S: (GimbalAxis.PITCH, -1.0),
    m.Direction.E: (GimbalAxis.YAW, 1.0), m.Direction.W: (GimbalAxis.YAW, -1.0),
}
"""MOVE: the axis each direction turns, and which way."""

Handler = Callable[[Any], list[m.Message]]
"""Runs one command; its replies to send before the ACK."""


class CommandRefusedError(Exception):
    """A command the device does not carry out: answered with NAK ``code``."""

    def __init__(self, code: m.NakCode) -> None:
        super().__init__(code.name)
        self.code = code


def _refuse(code: m.NakCode) -> NoReturn:
    raise CommandRefusedError(code)


class CommandProcessor:
    """Decodes the host's bytes and answers every frame, on behalf of one ``Firmware``."""

    def __init__(self, firmware: Firmware) -> None:
        self._fw = firmware
        self._decoder = framing.StreamDecoder(track_seq=False, on_rejected=self._reject)
        self._replies: OrderedDict[tuple[int, int], list[m.Message]] = OrderedDict()
        self._host_refused = False
        """The last HELLO had another protocol major version."""
        self._handlers: dict[int, Handler] = {
            m.MessageType.HELLO: self._hello,
            m.MessageType.PING: self._ping,
            m.MessageType.START: self._start,
            m.MessageType.STOP: self._stop,
            m.MessageType.SET_REFERENCE: self._set_reference,
            m.MessageType.CALIBRATE: self._calibrate,
            m.MessageType.MOVE: self._move,
            m.MessageType.SET_TRACKING: self._set_tracking,
            m.MessageType.SET_PID: self._set_pid,
            m.MessageType.GET_PID: self._get_pid,
            m.MessageType.GET_PARAM: self._get_param,
            m.MessageType.SET_PARAM: self._set_param,
        }

    def receive(self, data: bytes) -> None:
        """Bytes from the host, at the firmware's current time."""
        for decoded in self._decoder.feed(data):
            self._dispatch(decoded)

    # ------------------------------------------------------------------ answering

    def _dispatch(self, decoded: framing.Decoded) -> None:
        message, seq = decoded.message, decoded.seq
        key = (seq, message.TYPE_ID)
        if decoded.flags & framing.FLAG_RETRANSMIT and key in self._replies:
            for reply in self._replies[key]:
                self._fw.emit(reply)
            return
        if not isinstance(message, m.Command):
            self._answer(seq, message.TYPE_ID, lambda: _refuse(m.NakCode.UNKNOWN_COMMAND))
            return
        fw = self._fw
        fw.commands_received += 1
        state_before = (fw.mode, fw.status_flags)
        replies = self._answer(seq, message.TYPE_ID, lambda: self._execute(message))
        self._remember(key, replies)
        if (fw.mode, fw.status_flags) != state_before:
            fw.send_status()

    def _reject(self, frame: framing.Rejected) -> None:
        """An intact frame the decoder could not turn into a message (called while decoding)."""
        kind = m.MESSAGE_TYPES.get(frame.type_id)
        is_command = kind is not None and issubclass(kind, m.Command)
        code = m.NakCode.BAD_PAYLOAD if is_command else m.NakCode.UNKNOWN_COMMAND
        self._answer(frame.seq, frame.type_id, lambda: _refuse(code))

    def _answer(self, seq: int, type_id: int,
                run: Callable[[], list[m.Message]]) -> list[m.Message]:
        """Send ``run``'s replies and the ACK, or the NAK of its refusal; what was sent."""
        try:
            replies = [*run(), m.Ack(seq, type_id)]
        except CommandRefusedError as refusal:
            logger.debug("refused type 0x%02X seq %d: %s", type_id, seq, refusal.code.name)
            replies = [m.Nak(seq, type_id, int(refusal.code))]
        for reply in replies:
            self._fw.emit(reply)
        return replies

    def _remember(self, key: tuple[int, int], replies: list[m.Message]) -> None:
        self._replies[key] = replies
        self._replies.move_to_end(key)
        while len(self._replies) > REPLY_CACHE:
            self._replies.popitem(last=False)

    def _execute(self, command: m.Command) -> list[m.Message]:
        if self._host_refused and not isinstance(command, m.Hello):
            raise CommandRefusedError(m.NakCode.VERSION_MISMATCH)
        handler = self._handlers.get(command.TYPE_ID)
        if handler is None:
            raise CommandRefusedError(m.NakCode.UNKNOWN_COMMAND)
        return handler(command)

    def _require_running(self) -> None:
        if not self._fw.running:
            raise CommandRefusedError(m.NakCode.BAD_STATE)

    # ------------------------------------------------------------------ handlers

    def _hello(self, command: m.Hello) -> list[m.Message]:
        # Another major version gets NAK VERSION_MISMATCH instead of the reply.
        self._host_refused = command.protocol_major != m.PROTOCOL_MAJOR
        if self._host_refused:
            logger.info("hello from %r speaks protocol %d: refused", command.host_name,
                        command.protocol_major)
            raise CommandRefusedError(m.NakCode.VERSION_MISMATCH)
        logger.debug("hello from %r", command.host_name)
        return [hello_reply(self._fw.timing)]

    def _ping(self, _command: m.Ping) -> list[m.Message]:
        return []

    def _start(self, _command: m.Start) -> list[m.Message]:
        if not self._fw.running:
            self._fw.start()
        return []

    def _stop(self, _command: m.Stop) -> list[m.Message]:
        self._fw.stop()
        return []

    def _set_reference(self, _command: m.SetReference) -> list[m.Message]:
        self._require_running()
        self._fw.flow_on = True
        self._fw.arm_reference()
        return []

    def _calibrate(self, _command: m.Calibrate) -> list[m.Message]:
        self._require_running()
        self._fw.gimbal.calibrate_imu()
        self._fw.calibrated = True
        self._fw.arm_reference()
        return []

    def _move(self, command: m.Move) -> list[m.Message]:
        if command.direction not in MOVE_DIRECTIONS:
            raise CommandRefusedError(m.NakCode.OUT_OF_RANGE)
        axis, sign = MOVE_DIRECTIONS[command.direction]
        rc_line = self._fw.rc_line
        rc_line.command(self._fw.t_ns, axis,
                        rc_line.commanded_deg(axis) + sign * command.step_cdeg / 100.0)
        return []

    def _set_tracking(self, command: m.SetTracking) -> list[m.Message]:
        if command.enabled:
            self._require_running()
            self._fw.start_tracking()
        else:
            self._fw.tracking = False
        return []

    def _set_pid(self, command: m.SetPid) -> list[m.Message]:
        axis = self._axis(command.axis)
        try:
            gains = PidGains(command.kp_centi, command.ki, command.kd_tenthousandths)
        except ValueError:
            raise CommandRefusedError(m.NakCode.OUT_OF_RANGE) from None
        self._fw.gimbal.set_gains(axis, gains)
        return [self._pid_values(axis)]

    def _get_pid(self, command: m.GetPid) -> list[m.Message]:
        return [self._pid_values(self._axis(command.axis))]

    def _get_param(self, command: m.GetParam) -> list[m.Message]:
        params = self._fw.params
        if command.param_id not in params:
            raise CommandRefusedError(m.NakCode.UNKNOWN_PARAM)
        return [m.ParamValue(command.param_id, params[command.param_id])]

    def _set_param(self, command: m.SetParam) -> list[m.Message]:
        spec = m.PARAMS.get(command.param_id)
        if spec is None:
            raise CommandRefusedError(m.NakCode.UNKNOWN_PARAM)
        if not spec.contains(command.value):
            raise CommandRefusedError(m.NakCode.OUT_OF_RANGE)
        self._fw.set_param(command.param_id, command.value)
        return [m.ParamValue(command.param_id, command.value)]

    @staticmethod
    def _axis(value: int) -> GimbalAxis:
        if value not in tuple(GimbalAxis):
            raise CommandRefusedError(m.NakCode.OUT_OF_RANGE)
        return GimbalAxis(value)

    def _pid_values(self, axis: GimbalAxis) -> m.PidValues:
        gains = self._fw.gimbal.gains(axis)
        return m.PidValues(int(axis), gains.kp_centi, gains.ki, gains.kd_tenthousandths)
