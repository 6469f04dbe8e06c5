"""The emulated firmware through the protocol: encoded commands in, decoded messages out."""

from __future__ import annotations

import pytest

from eyes_of_gui.protocol import framing
from eyes_of_gui.protocol import messages as m
from eyes_of_gui.sim.config import EmulatorConfig
from eyes_of_gui.sim.core import Emulator
from eyes_of_gui.sim.timing import FsmState
from message_factories import raw_frame


class Host:
    """Drives an emulator with encoded commands and decodes everything it sends."""

    def __init__(self, query: str = "seed=1") -> None:
        self.emu = Emulator(EmulatorConfig.from_query(query))
        self.decoder = framing.StreamDecoder(max_payload=framing.ABSOLUTE_MAX_PAYLOAD)
        self.seq = 100
        self.received: list[framing.Decoded] = []

    def send(self, command: m.Command, *, seq: int | None = None, flags: int = 0) -> int:
        if seq is None:
            self.seq += 1
            seq = self.seq
        self.emu.write(framing.encode(command, seq, flags=flags))
        return seq

    def run(self, seconds: float) -> list[m.Message]:
        self.emu.step(seconds)
        decoded = self.decoder.feed(self.emu.read())
        self.received += decoded
        return [d.message for d in decoded]

    def answer(self, command: m.Command) -> list[m.Message]:
        """Send and return the replies to it, up to its ACK or NAK (streams left out)."""
        seq = self.send(command)
        replies: list[m.Message] = []
        for _ in range(50):
            for msg in self.run(0.002):
                if isinstance(msg, (m.HelloReply, m.PidValues, m.ParamValue)):
                    replies.append(msg)
                elif isinstance(msg, (m.Ack, m.Nak)) and msg.command_seq == seq:
                    return [*replies, msg]
        raise AssertionError(f"no answer to {command}")

    def nak(self, command: m.Command) -> int:
        """Send and return the code of the NAK that answers it (anything else fails)."""
        nak = self.answer(command)[-1]
        assert isinstance(nak, m.Nak), f"{command} got {nak}"
        return nak.code


@pytest.fixture
def host() -> Host:
    return Host()


def of_type(messages: list[m.Message], kind: type) -> list:
    return [msg for msg in messages if isinstance(msg, kind)]


def test_the_platform_streams_from_power_on(host):
    out = host.run(1.0)
    attitude = of_type(out, m.Attitude)
    frames = of_type(out, m.StereoFrame)
    status = of_type(out, m.Status)
    assert len(attitude) == 100
    assert all(a.t_us % 10_000 == 0 for a in attitude)
    assert len(frames) == 4
    assert all(f.t_end_us - f.t_start_us == 211_300 for f in frames)
    assert [f.frame_id for f in frames] == [0, 1, 2, 3]
    assert frames[0].shape == (18, 18)
    assert frames[0].left.pixels.max() <= 63
    assert status and status[0].mode == m.DeviceMode.STREAMING
    assert status[0].frame_period_us == 211_300
    assert not of_type(out, m.FlowReport)
    assert host.decoder.stats.crc_errors == host.decoder.stats.seq_gaps == 0


def test_hello_is_answered_with_the_device_identity_then_an_ack(host):
    hello, ack = host.answer(m.Hello(m.PROTOCOL_MAJOR, m.PROTOCOL_MINOR, "test"))
    assert isinstance(hello, m.HelloReply) and isinstance(ack, m.Ack)
    assert (hello.protocol_major, hello.sensor_width, hello.sensor_height) == (1, 18, 18)
    assert (hello.sensor_bits, hello.sensor_count) == (6, 2)
    assert hello.capabilities & m.Capability.TRACKING
    assert hello.max_payload >= m.stereo_frame_payload_bytes(18, 18)


def test_hello_declares_a_payload_large_enough_for_the_sensors_stereo_frame():
    host = Host("seed=1&timing=fast&fps=100&width=64&height=48")
    hello, _ack = host.answer(m.Hello(m.PROTOCOL_MAJOR, m.PROTOCOL_MINOR, "test"))
    assert (hello.sensor_width, hello.sensor_height) == (64, 48)
    assert hello.max_payload == m.stereo_frame_payload_bytes(64, 48) > framing.DEFAULT_MAX_PAYLOAD


def test_a_host_of_another_major_version_is_refused_until_it_says_hello_in_ours(host):
    version = (m.PROTOCOL_MAJOR, m.PROTOCOL_MINOR)
    refused = host.answer(m.Hello(m.PROTOCOL_MAJOR + 1, 0, "future"))
    assert refused == [m.Nak(host.seq, m.Hello.TYPE_ID, m.NakCode.VERSION_MISMATCH, *version)]
    stop = host.answer(m.Stop())
    assert stop == [m.Nak(host.seq, m.Stop.TYPE_ID, m.NakCode.VERSION_MISMATCH, *version)]
    assert host.emu.firmware.running, "a refused host's commands are not carried out"
    hello, ack = host.answer(m.Hello(m.PROTOCOL_MAJOR, m.PROTOCOL_MINOR, "test"))
    assert isinstance(hello, m.HelloReply) and isinstance(ack, m.Ack)
    assert isinstance(host.answer(m.Stop())[-1], m.Ack)
    assert not host.emu.firmware.running


def test_ping_and_a_message_that_is_not_a_command(host):
    assert isinstance(host.answer(m.Ping())[-1], m.Ack)
    host.seq += 1
    host.emu.write(framing.encode(m.Ack(1, 2), host.seq))
    nak = of_type(host.run(0.001), m.Nak)
    assert nak and nak[0].code == m.NakCode.UNKNOWN_COMMAND


def test_frames_it_cannot_decode_are_naked_with_the_reason(host):
    """Another client's unknown command, or a command cut short, gets a NAK, not silence."""
    host.run(0.01)
    for type_id, payload, code in ((0x7E, b"", m.NakCode.UNKNOWN_COMMAND),
                                   (m.Move.TYPE_ID, b"\x01", m.NakCode.BAD_PAYLOAD)):
        host.seq += 1
        host.emu.write(raw_frame(type_id, payload, host.seq))
        naks = of_type(host.run(0.001), m.Nak)
        assert naks == [m.Nak(host.seq, type_id, code, m.PROTOCOL_MAJOR, m.PROTOCOL_MINOR)]
    assert isinstance(host.answer(m.Ping())[-1], m.Ack)


def test_stop_and_start(host):
    host.run(0.5)
    assert isinstance(host.answer(m.Stop())[-1], m.Ack)
    assert host.emu.mode is m.DeviceMode.IDLE
    assert host.emu.fsm_state is FsmState.SENSOR_RESET
    out = host.run(1.0)
    assert not of_type(out, m.StereoFrame)
    assert of_type(out, m.Attitude)
    assert all(s.mode == m.DeviceMode.IDLE for s in of_type(out, m.Status))
    assert host.nak(m.SetReference()) == m.NakCode.BAD_STATE
    assert isinstance(host.answer(m.Start())[-1], m.Ack)
    assert host.emu.mode is m.DeviceMode.STREAMING
    frames = of_type(host.run(0.5), m.StereoFrame)
    assert len(frames) == 2


def test_state_machine_phases_during_a_frame(host):
    start = host.emu.firmware.frame_start_ns
    assert host.emu.fsm_state is FsmState.TRIGGER_FRAME
    host.emu.advance_to(start + 700_000 + 10_000)
    assert host.emu.fsm_state is FsmState.REQ_READ_FRAME
    host.emu.advance_to(start + 700_000 + 60_000)
    assert host.emu.fsm_state is FsmState.READING_FRAME
    host.emu.advance_to(start + 210_600_000)
    assert host.emu.firmware.pixels_read == 324 - 1
    host.emu.advance_to(start + 211_300_000)
    assert host.emu.fsm_state is FsmState.TRIGGER_FRAME
    assert host.emu.firmware.frame_start_ns == start + 211_300_000


def test_set_reference_starts_flow_against_the_next_frame():
    host = Host("seed=2&scene=lab")
    host.run(0.3)
    assert isinstance(host.answer(m.SetReference())[-1], m.Ack)
    assert host.emu.mode is m.DeviceMode.FLOW
    out = host.run(1.5)
    flows = of_type(out, m.FlowReport)
    assert len(flows) >= 4
    status = of_type(out, m.Status)
    assert status[-1].flags & m.StatusFlags.REFERENCE_SET
    assert status[-1].flags & m.StatusFlags.FLOW_ON
    for report in flows:
        assert report.valid_flags == (m.FlowValid.LEFT_VALID | m.FlowValid.RIGHT_VALID
                                      | m.FlowValid.FUSED_VALID | m.FlowValid.REFERENCE_SET)
        # Nothing moves: the flow against the reference is noise, well under a tenth of a pixel.
        assert abs(report.fused_dx) < 0.1 and abs(report.fused_dy) < 0.1
        assert report.correction_pitch_cdeg == report.correction_yaw_cdeg == 0
        assert report.fused_dx_q == pytest.approx((report.left_dx_q + report.right_dx_q) / 2,
                                                  abs=0.5)
        assert report.rotation_q == report.left_dy_q - report.right_dy_q


def test_moves_turn_the_gimbal_and_the_flow_shows_it():
    host = Host("seed=3&scene=lab")
    host.run(0.3)
    host.answer(m.SetReference())
    host.run(0.6)
    assert isinstance(host.answer(m.Move(m.Direction.E, 300))[-1], m.Ack)
    assert isinstance(host.answer(m.Move(m.Direction.N, 200))[-1], m.Ack)
    out = host.run(1.0)
    assert host.emu.targets_deg()["yaw"] == pytest.approx(3.0)
    assert host.emu.targets_deg()["pitch"] == pytest.approx(2.0)
    assert host.emu.angles_deg()["yaw"] == pytest.approx(3.0, abs=0.3)
    last = of_type(out, m.FlowReport)[-1]
    # Turning right moves the content left (-dx); looking up moves it down (+dy).
    assert -0.8 < last.fused_dx < -0.3
    assert 0.15 < last.fused_dy < 0.6
    # The green arrow is the correction that would bring the reference back.
    assert last.correction_dx_q > 0 > last.correction_dy_q
    attitude = of_type(out, m.Attitude)[-1]
    assert attitude.yaw_deg == pytest.approx(3.0, abs=0.3)
    assert attitude.pitch_deg == pytest.approx(2.0, abs=0.3)
    assert host.nak(m.Move(7, 100)) == m.NakCode.OUT_OF_RANGE


def test_moves_beyond_the_limits_are_clamped_and_flagged(host):
    assert host.nak(m.Move(m.Direction.N, 9001)) == m.NakCode.OUT_OF_RANGE
    for _ in range(14):
        host.answer(m.Move(m.Direction.N, 9000))
    out = host.run(0.3)
    assert host.emu.targets_deg()["pitch"] == pytest.approx(120.0)
    assert of_type(out, m.Status)[-1].error_bits & m.ErrorBits.GIMBAL_LIMIT


def test_gimbal_limit_stays_while_any_axis_is_clamped(host):
    """A MOVE on another axis leaves GIMBAL_LIMIT set while pitch sits clamped (section 11)."""
    host.answer(m.SetParam(m.ParamId.PITCH_LIMIT_DEG, 1))
    host.answer(m.Move(m.Direction.N, 9000))
    assert of_type(host.run(0.1), m.Status)[-1].error_bits & m.ErrorBits.GIMBAL_LIMIT
    host.answer(m.Move(m.Direction.E, 100))
    host.run(0.3)
    assert host.answer(m.Ping()) and of_type(host.run(0.3), m.Status)[-1].error_bits & (
        m.ErrorBits.GIMBAL_LIMIT
    )
    host.answer(m.Move(m.Direction.S, 100))
    assert not of_type(host.run(0.3), m.Status)[-1].error_bits & m.ErrorBits.GIMBAL_LIMIT


def test_a_lowered_limit_clamps_the_setpoint_at_once(host):
    """PITCH_LIMIT_DEG below the pitch setpoint pulls it to the limit and sets GIMBAL_LIMIT."""
    host.answer(m.Move(m.Direction.N, 2000))
    host.run(0.1)
    host.answer(m.SetParam(m.ParamId.PITCH_LIMIT_DEG, 10))
    out = host.run(0.3)
    assert host.emu.targets_deg()["pitch"] == pytest.approx(10.0)
    assert of_type(out, m.Status)[-1].error_bits & m.ErrorBits.GIMBAL_LIMIT
    host.answer(m.SetParam(m.ParamId.PITCH_LIMIT_DEG, 120))
    out = host.run(0.3)
    assert host.emu.targets_deg()["pitch"] == pytest.approx(10.0)
    assert not of_type(out, m.Status)[-1].error_bits & m.ErrorBits.GIMBAL_LIMIT


def test_tracking_follows_a_walking_person():
    host = Host("seed=1&scene=walker&target_speed=4&amplitude=30&start=2")
    host.answer(m.SetReference())
    host.run(1.0)
    assert isinstance(host.answer(m.SetTracking(True))[-1], m.Ack)
    assert host.emu.mode is m.DeviceMode.TRACKING
    out = host.run(5.0)
    person_az, _ = host.emu.target_direction_deg()
    assert person_az > 10.0
    assert host.emu.angles_deg()["yaw"] == pytest.approx(person_az, abs=6.0)
    corrections = [f.correction_yaw_cdeg for f in of_type(out, m.FlowReport)]
    assert sum(corrections) > 500
    status = of_type(out, m.Status)[-1]
    assert status.mode == m.DeviceMode.TRACKING
    assert status.flags & m.StatusFlags.TRACKING_ON
    host.answer(m.SetTracking(False))
    assert host.emu.mode is m.DeviceMode.FLOW


def test_tracking_needs_a_running_platform(host):
    host.answer(m.Stop())
    assert host.nak(m.SetTracking(True)) == m.NakCode.BAD_STATE


def test_calibrate_stores_a_reference_and_marks_the_platform_calibrated(host):
    assert isinstance(host.answer(m.Calibrate())[-1], m.Ack)
    out = host.run(0.7)
    status = of_type(out, m.Status)[-1]
    assert status.flags & m.StatusFlags.CALIBRATED
    assert status.flags & m.StatusFlags.REFERENCE_SET
    assert status.mode == m.DeviceMode.STREAMING
    assert not of_type(out, m.FlowReport)


def test_pid_gains_are_read_and_written_in_storm32_steps(host):
    values, ack = host.answer(m.GetPid(m.Axis.YAW))
    assert isinstance(ack, m.Ack)
    assert (values.kp_centi, values.ki, values.kd_tenthousandths) == host.emu.pid(m.Axis.YAW)
    values, ack = host.answer(m.SetPid(m.Axis.PITCH, 450, 30, 600))
    assert isinstance(ack, m.Ack)
    assert (values.axis, values.kp_centi, values.ki, values.kd_tenthousandths) == (0, 450, 30, 600)
    assert host.emu.pid(m.Axis.PITCH) == (450, 30, 600)
    for bad in (m.SetPid(m.Axis.ROLL, 3001, 0, 0), m.SetPid(m.Axis.ROLL, 0, 3201, 0),
                m.SetPid(m.Axis.ROLL, 0, 0, 8001), m.SetPid(5, 100, 0, 0), m.GetPid(3)):
        assert host.nak(bad) == m.NakCode.OUT_OF_RANGE
    assert host.emu.pid(m.Axis.PITCH) == (450, 30, 600)


def test_parameters(host):
    for param in m.PARAMS.values():
        value, ack = host.answer(m.GetParam(param.param_id))
        assert isinstance(ack, m.Ack) and value.value == param.default
    value, ack = host.answer(m.SetParam(m.ParamId.SPEED_LIMIT_DPS, 80))
    assert value.value == 80 and host.emu.gimbal.speed_limit_dps == 80.0
    assert host.nak(m.SetParam(m.ParamId.SPEED_LIMIT_DPS, 101)) == m.NakCode.OUT_OF_RANGE
    assert host.nak(m.GetParam(999)) == m.NakCode.UNKNOWN_PARAM
    assert host.nak(m.SetParam(999, 1)) == m.NakCode.UNKNOWN_PARAM


def test_stream_parameters_change_what_is_sent(host):
    host.answer(m.SetParam(m.ParamId.FRAME_STREAM_DIVIDER, 2))
    host.answer(m.SetParam(m.ParamId.ATTITUDE_PERIOD_MS, 50))
    out = host.run(1.3)
    frames = of_type(out, m.StereoFrame)
    assert frames and all(f.frame_id % 2 == 0 for f in frames)
    attitude = of_type(out, m.Attitude)
    assert 24 <= len(attitude) <= 27
    host.answer(m.SetParam(m.ParamId.FRAME_STREAM_DIVIDER, 0))
    host.answer(m.SetParam(m.ParamId.ATTITUDE_PERIOD_MS, 0))
    out = host.run(1.0)
    assert not of_type(out, m.StereoFrame) and not of_type(out, m.Attitude)
    assert of_type(out, m.Status)


def test_a_retransmitted_command_is_answered_again_but_run_once(host):
    seq = host.send(m.Move(m.Direction.E, 100))
    host.send(m.Move(m.Direction.E, 100), seq=seq, flags=framing.FLAG_RETRANSMIT)
    acks = of_type(host.run(0.05), m.Ack)
    assert [a.command_seq for a in acks] == [seq, seq]
    assert host.emu.targets_deg()["yaw"] == pytest.approx(1.0)
    assert host.emu.firmware.commands_received == 2, "duplicates are counted too"


def _param(host: Host, param_id: int) -> int:
    reply, ack = host.answer(m.GetParam(param_id))
    assert isinstance(ack, m.Ack)
    return reply.value


def test_any_of_the_last_commands_retransmitted_is_answered_again_not_run_again(host):
    first = host.send(m.SetParam(m.ParamId.SPEED_LIMIT_DPS, 10))
    for value in (20, 30, 40, 50, 60, 70, 80):
        host.answer(m.SetParam(m.ParamId.SPEED_LIMIT_DPS, value))
    host.send(m.SetParam(m.ParamId.SPEED_LIMIT_DPS, 10), seq=first, flags=framing.FLAG_RETRANSMIT)
    out = host.run(0.01)
    answers = [msg for msg in out if isinstance(msg, (m.ParamValue, m.Ack))]
    assert answers[-2:] == [m.ParamValue(m.ParamId.SPEED_LIMIT_DPS, 10, first),
                            m.Ack(first, m.SetParam.TYPE_ID)]
    assert _param(host, m.ParamId.SPEED_LIMIT_DPS) == 80


def test_hello_empties_the_duplicate_memory(host):
    first = host.send(m.SetParam(m.ParamId.SPEED_LIMIT_DPS, 10))
    host.answer(m.SetParam(m.ParamId.SPEED_LIMIT_DPS, 20))
    host.answer(m.Hello())
    host.send(m.SetParam(m.ParamId.SPEED_LIMIT_DPS, 10), seq=first, flags=framing.FLAG_RETRANSMIT)
    host.run(0.01)
    assert _param(host, m.ParamId.SPEED_LIMIT_DPS) == 10


@pytest.mark.parametrize("mode_query, command", [
    ("mode=idle", m.SetTracking(False)),
    ("mode=streaming", m.SetTracking(False)),
    ("mode=idle", m.SetTracking(True)),
    ("mode=streaming", m.SetTracking(True)),
    ("mode=tracking", m.Move(m.Direction.E, 100)),
    ("mode=idle", m.SetReference()),
    ("mode=idle", m.Calibrate()),
])
def test_commands_outside_the_modes_that_allow_them_are_refused(mode_query, command):
    host = Host(f"seed=1&{mode_query}")
    mode = host.emu.mode
    assert host.nak(command) == m.NakCode.BAD_STATE
    assert host.emu.mode is mode


def test_stop_forgets_the_reference_and_set_reference_in_tracking_keeps_tracking():
    host = Host("seed=1&mode=tracking")
    host.run(0.5)
    assert host.emu.firmware.status_flags & m.StatusFlags.REFERENCE_SET
    host.answer(m.SetReference())
    assert host.emu.mode is m.DeviceMode.TRACKING
    assert not host.emu.firmware.status_flags & m.StatusFlags.REFERENCE_SET
    host.run(0.5)
    assert host.emu.firmware.status_flags & m.StatusFlags.REFERENCE_SET
    host.answer(m.Stop())
    host.answer(m.Start())
    status = of_type(host.run(0.3), m.Status)[-1]
    assert status.mode == m.DeviceMode.STREAMING
    assert not status.flags & m.StatusFlags.REFERENCE_SET


def test_replies_name_their_command_and_a_1_0_device_leaves_that_out():
    for query, expected in (("seed=1", True), ("seed=1&protocol=1.0", False)):
        host = Host(query)
        hello, _ = host.answer(m.Hello())
        pid, _ = host.answer(m.GetPid(m.Axis.YAW))
        assert (hello.command_seq == host.seq - 1 and pid.command_seq == host.seq) is expected
        assert (hello.protocol_minor == 1) is expected
        answer = host.answer(m.GetParamInfo(0))[-1]
        assert isinstance(answer, m.Ack if expected else m.Nak)
        moved = host.answer(m.Move(m.Direction.CW, 100))[-1]
        assert isinstance(moved, m.Ack if expected else m.Nak)


def test_the_parameter_list_describes_every_parameter(host):
    entries = []
    for index in range(len(m.PARAMS)):
        host.seq += 1
        seq = host.send(m.GetParamInfo(index))
        info = next(msg for msg in host.run(0.01) if isinstance(msg, m.ParamInfo))
        assert info.command_seq == seq
        entries.append(info)
    assert [e.param_id for e in entries] == list(m.PARAMS)
    assert {e.count for e in entries} == {len(m.PARAMS)}
    assert all(e.minimum <= e.default <= e.maximum and e.value == e.default for e in entries)
    assert host.nak(m.GetParamInfo(len(m.PARAMS))) == m.NakCode.OUT_OF_RANGE


def test_several_frames_in_one_read_are_answered_in_arrival_order(host):
    """PING, a SET_PID two bytes long, PING, an unknown type, in one write: each answered in
    turn (protocol.md section 7, answer order)."""
    host.emu.write(raw_frame(int(m.MessageType.PING), b"", 1)
                   + raw_frame(int(m.MessageType.SET_PID), b"\x00\x01", 2)
                   + raw_frame(int(m.MessageType.PING), b"", 3) + raw_frame(0x7F, b"", 4))
    answers = [msg for msg in host.run(0.05) if isinstance(msg, (m.Ack, m.Nak))]
    assert [(type(a), a.command_seq) for a in answers] == [
        (m.Ack, 1), (m.Nak, 2), (m.Ack, 3), (m.Nak, 4)]
    assert [a.code for a in answers if isinstance(a, m.Nak)] == [
        m.NakCode.BAD_PAYLOAD, m.NakCode.UNKNOWN_COMMAND]


def test_store_load_and_defaults_keep_parameters_and_pids(tmp_path):
    flash = tmp_path / "flash.json"
    host = Host(f"seed=1&flash={flash}")
    assert host.nak(m.ParamStorage(m.StorageAction.LOAD)) == m.NakCode.STORAGE_ERROR
    host.answer(m.SetParam(m.ParamId.SPEED_LIMIT_DPS, 77))
    host.answer(m.SetPid(m.Axis.ROLL, 300, 30, 600))
    assert isinstance(host.answer(m.ParamStorage(m.StorageAction.STORE))[-1], m.Ack)
    host.answer(m.ParamStorage(m.StorageAction.DEFAULTS))
    assert _param(host, m.ParamId.SPEED_LIMIT_DPS) == 40
    host.answer(m.ParamStorage(m.StorageAction.LOAD))
    assert _param(host, m.ParamId.SPEED_LIMIT_DPS) == 77
    rebooted = Host(f"seed=1&flash={flash}")
    assert _param(rebooted, m.ParamId.SPEED_LIMIT_DPS) == 77
    pid, _ = rebooted.answer(m.GetPid(m.Axis.ROLL))
    assert (pid.kp_centi, pid.ki, pid.kd_tenthousandths) == (300, 30, 600)
    assert rebooted.nak(m.ParamStorage(7)) == m.NakCode.OUT_OF_RANGE


def test_a_motor_switched_off_goes_limp():
    host = Host("seed=1&mode=idle")
    host.answer(m.SetParam(m.ParamId.MOTOR_YAW_ON, 0))
    host.answer(m.Move(m.Direction.E, 1000))
    host.run(1.0)
    assert abs(host.emu.angles_deg()["yaw"]) < 1.0
    host.answer(m.SetParam(m.ParamId.MOTOR_YAW_ON, 1))
    host.run(3.0)
    assert host.emu.angles_deg()["yaw"] == pytest.approx(10.0, abs=1.0)


def test_frame_to_frame_reference_measures_each_frame_against_the_one_before():
    query = "seed=1&mode=flow&scene=walker&target_speed=10&amplitude=40&start=0"
    fixed, moving = Host(query), Host(query)
    moving.answer(m.SetParam(m.ParamId.FLOW_REFERENCE, 1))
    flows = [of_type(h.run(3.0), m.FlowReport) for h in (fixed, moving)]
    assert len(flows[0]) == len(flows[1]) >= 10
    assert flows[0][-1].valid_flags != 0 and flows[0] != flows[1]


def test_status_counts_commands_and_frames(host):
    host.answer(m.Ping())
    host.answer(m.Ping())
    out = host.run(1.0)
    status = of_type(out, m.Status)[-1]
    assert status.commands_received == 2
    assert status.frames_captured == host.emu.frame_id
    assert status.frames_dropped == 0


def test_frames_that_do_not_fit_the_uart_are_dropped_and_reported():
    host = Host("seed=1&timing=fast&fps=400&width=30&height=30&baud=115200")
    out = host.run(2.0)
    frames = of_type(out, m.StereoFrame)
    status = of_type(out, m.Status)[-1]
    assert status.frames_captured > 400
    assert status.frames_dropped > 0
    assert len(frames) < status.frames_captured
    assert any(s.error_bits & m.ErrorBits.OVERRUN for s in of_type(out, m.Status))
    assert frames[0].shape == (30, 30)
    assert host.decoder.stats.seq_gaps == 0


def test_power_on_modes():
    host = Host("seed=1&mode=tracking&scene=walker")
    assert host.emu.mode is m.DeviceMode.TRACKING
    out = host.run(1.0)
    assert of_type(out, m.FlowReport)
    idle = Host("seed=1&mode=idle")
    out = idle.run(0.5)
    assert idle.emu.mode is m.DeviceMode.IDLE and not of_type(out, m.StereoFrame)
