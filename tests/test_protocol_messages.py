"""Messages: every type round-trips through its payload and through a whole wire frame."""

from __future__ import annotations

import numpy as np
import pytest

from eyes_of_gui.protocol import framing
from eyes_of_gui.protocol import messages as m


def _pixels(seed: int) -> np.ndarray:
    return (np.arange(18 * 18, dtype=np.uint8).reshape(18, 18) * (seed + 1)) % 64


SAMPLES: list[m.Message] = [
    m.HelloReply(1, 0, "1.2.3", 18, 18, 6, 2, 0x7F, 2048, "Eyes OF"),
    m.StereoFrame(
        7, 1_000_000, 1_211_300,
        m.SensorFrame(_pixels(0), 40, 120, 3), m.SensorFrame(_pixels(1), 35, 99, 3),
    ),
    m.FlowReport(7, 1_211_300, 256, -128, 300, -100, 278, -114, -28, 15, -278, 114, -50, 70),
    m.Attitude(10_000, 1.0, 0.0, 0.5, -0.25, 1234, -50, 9000, (131, -2, 0), (0, 16, 16384)),
    m.Status(20_000, m.DeviceMode.TRACKING, 0x0F, m.ErrorBits.OVERRUN, 100, 2, 17, 211_300),
    m.Ack(5, m.MessageType.START),
    m.Nak(6, m.MessageType.SET_PARAM, m.NakCode.OUT_OF_RANGE),
    m.PidValues(m.Axis.PITCH, 400, 100, 500),
    m.ParamValue(m.ParamId.SPEED_LIMIT_DPS, 40),
    m.Hello(1, 0, "eyes-of-gui"),
    m.Ping(), m.Start(), m.Stop(), m.SetReference(), m.Calibrate(),
    m.Move(m.Direction.W, 250),
    m.SetTracking(True),
    m.SetPid(m.Axis.YAW, 3000, 3200, 8000),
    m.GetPid(m.Axis.ROLL),
    m.GetParam(m.ParamId.FLOW_METHOD),
    m.SetParam(m.ParamId.TRACK_GAIN_PERMILLE, -1),
    m.GetParamInfo(3),
    m.ParamStorage(m.StorageAction.DEFAULTS),
    m.ParamInfo(9, 3, 15, m.ParamId.PITCH_LIMIT_DEG, m.ParamKind.INT, 0, 120, 120, 90,
                "PITCH_LIMIT_DEG", "deg", "pitch setpoint is clamped to +-this"),
    m.PidValues(m.Axis.YAW, 1, 2, 3, command_seq=0xFFFF),
    m.Nak(6, m.MessageType.HELLO, m.NakCode.VERSION_MISMATCH, 1, 1),
]


def test_a_1_0_payload_decodes_with_the_1_1_fields_absent_and_encodes_back_to_itself():
    reply = m.ParamValue(m.ParamId.FLOW_DREF, 2, command_seq=77)
    old = reply.encode_payload()[:-2]
    assert m.ParamValue.decode_payload(old) == m.ParamValue(m.ParamId.FLOW_DREF, 2)
    assert m.ParamValue(m.ParamId.FLOW_DREF, 2).encode_payload() == old
    hello_reply = m.HelloReply(1, 0, "1.0", 18, 18, 6, 2, 0x7F, 1024, "old board")
    assert m.HelloReply.decode_payload(hello_reply.encode_payload()).command_seq is None


def test_every_type_id_has_its_message_class():
    """A type's own round trip is its golden frame's (tests/test_protocol_golden.py requires
    one per type); the samples here add edge values."""
    assert set(m.MESSAGE_TYPES) == {int(t) for t in m.MessageType}


@pytest.mark.parametrize("message", SAMPLES, ids=lambda s: type(s).__name__)
def test_payload_round_trip(message: m.Message):
    payload = message.encode_payload()
    assert type(message).decode_payload(payload) == message


@pytest.mark.parametrize("message", SAMPLES, ids=lambda s: type(s).__name__)
def test_frame_round_trip(message: m.Message):
    decoder = framing.StreamDecoder()
    (decoded,) = decoder.feed(framing.encode(message, 0x1234))
    assert decoded.seq == 0x1234
    assert decoded.message == message
    assert decoder.stats.frames == 1


def test_payload_may_grow_in_a_minor_version():
    payload = m.Status(1, 0, 0, 0, 0, 0, 0, 0).encode_payload() + b"\x01\x02"
    assert m.Status.decode_payload(payload) == m.Status(1, 0, 0, 0, 0, 0, 0, 0)


def test_short_payload_is_rejected():
    with pytest.raises(m.PayloadError):
        m.StereoFrame.decode_payload(SAMPLES[1].encode_payload()[:-1])
    with pytest.raises(m.PayloadError):
        m.HelloReply.decode_payload(SAMPLES[0].encode_payload()[:-1])


def test_decoded_pixels_are_hw_uint8_and_read_only():
    frame = m.StereoFrame.decode_payload(SAMPLES[1].encode_payload())
    assert frame.left.pixels.shape == (18, 18)
    assert frame.left.pixels.dtype == np.uint8
    assert not frame.left.pixels.flags.writeable
    np.testing.assert_array_equal(frame.right.pixels, _pixels(1))


def test_sensor_frame_takes_array_likes_and_rejects_1d():
    frame = m.SensorFrame([[1, 2], [3, 4]], 0, 0, 0)
    assert frame.pixels.dtype == np.uint8
    with pytest.raises(ValueError, match="H, W"):
        m.SensorFrame(np.zeros(4, np.uint8), 0, 0, 0)


def test_scaled_properties():
    flow = SAMPLES[2]
    assert isinstance(flow, m.FlowReport)
    assert flow.left_dx == 1.0
    assert flow.left_dy == -0.5
    assert flow.correction_pitch_deg == -0.5
    assert flow.left_valid and flow.right_valid and flow.fused_valid
    att = SAMPLES[3]
    assert isinstance(att, m.Attitude)
    assert att.pitch_deg == 12.34
    assert att.yaw_deg == 90.0
    pid = m.SetPid.from_gains(m.Axis.PITCH, 4.0, 100, 0.05)
    assert (pid.kp_centi, pid.ki, pid.kd_tenthousandths) == (400, 100, 500)
    values = m.PidValues(0, 400, 100, 500)
    assert (values.kp, values.ki, values.kd) == (4.0, 100, 0.05)


def test_out_of_range_field_is_a_value_error():
    with pytest.raises(ValueError, match="Move"):
        framing.encode(m.Move(m.Direction.N, 70_000), 0)
    with pytest.raises(ValueError, match="host_name"):
        framing.encode(m.Hello(1, 0, "x" * 65), 0)


def test_params_table_is_consistent():
    for param_id, param in m.PARAMS.items():
        assert param_id == param.param_id
        assert param.minimum <= param.default <= param.maximum
        assert m.PARAMS_BY_NAME[param.name] is param
    speed = m.PARAMS_BY_NAME["SPEED_LIMIT_DPS"]
    assert (speed.minimum, speed.maximum, speed.default) == (0, 100, 40)


def test_commands_and_replies():
    assert m.GetParam.REPLY_TYPE is m.ParamValue
    assert m.Ping.REPLY_TYPE is None
    assert all(t < 0x80 for t in m.COMMAND_TYPES)
    assert all(issubclass(c, m.Command) for c in m.COMMAND_TYPES.values())
    # every command, also one declared after COMMAND_TYPES was built
    assert set(m.COMMAND_TYPES.values()) == {
        c for c in m.MESSAGE_TYPES.values() if issubclass(c, m.Command)}


def test_the_emulated_gimbal_takes_the_protocols_pid_limits():
    from eyes_of_gui.sim.gimbal import PidGains

    limits = m.PID_LIMITS
    PidGains(limits.kp_centi_max, limits.ki_max, limits.kd_tenthousandths_max)
    with pytest.raises(ValueError, match=str(limits.kp_centi_max)):
        PidGains(limits.kp_centi_max + 1, 0, 0)
    kp_field = next(f for f in m.SetPid.LAYOUT if f.name == "kp_centi")
    assert f"0..{limits.kp_centi_max}" in kp_field.meaning


def test_a_text_count_over_64_is_a_bad_payload_and_invalid_utf8_reads_as_replacement():
    with pytest.raises(m.PayloadError, match="at most 64"):
        m.Hello.decode_payload(bytes((1, 1, 65)) + b"x" * 65)
    assert m.Hello.decode_payload(bytes((1, 1, 2)) + b"\xff\xfe").host_name == "\ufffd\ufffd"
