"""emulator:// through pyserial and the protocol's transports and Link; faults on the wire."""

from __future__ import annotations

import errno
import threading

import numpy as np
import pytest
import serial
from hypothesis import given, settings
from hypothesis import strategies as st

from eyes_of_gui.protocol import framing
from eyes_of_gui.protocol import messages as m
from eyes_of_gui.protocol.errors import PortOpenError, PortProblem
from eyes_of_gui.protocol.link import Link
from eyes_of_gui.protocol.transports import open_transport
from eyes_of_gui.sim.config import SCENES, TIMINGS, EmulatorConfig, FaultConfig, emulator_url
from eyes_of_gui.sim.core import Emulator
from eyes_of_gui.sim.uart import Uart


def _decode(port: serial.SerialBase, count: int) -> tuple[list[m.Message], framing.StreamDecoder]:
    decoder = framing.StreamDecoder(max_payload=framing.ABSOLUTE_MAX_PAYLOAD)
    messages: list[m.Message] = []
    for _ in range(10_000):
        messages += [d.message for d in decoder.feed(port.read(port.in_waiting or 1))]
        if len(messages) >= count:
            break
    return messages, decoder


def _stream(url: str, count: int) -> tuple[list[m.Message], framing.StreamDecoder, Emulator]:
    """Open the URL, decode at least ``count`` messages, close it; also gives its emulator."""
    port = serial.serial_for_url(url, timeout=1)
    try:
        return (*_decode(port, count), port.emulator)
    finally:
        port.close()


def test_open_transport_gives_a_streaming_platform():
    port = open_transport("emulator://?seed=1&speed=max")
    try:
        messages, decoder = _decode(port, 150)
        kinds = {type(msg) for msg in messages}
        assert {m.Attitude, m.StereoFrame, m.Status} <= kinds
        # The port opens while the device is already talking: the first frame is cut short.
        assert decoder.stats.framing_errors + decoder.stats.crc_errors <= 1
        assert port.emulator is not None
        assert port.emulator.t_s > 1.0
    finally:
        port.close()
    assert port.emulator is None


def test_bad_options_are_a_clear_open_error():
    with pytest.raises(PortOpenError) as info:
        open_transport("emulator://?sede=1")
    assert info.value.problem is PortProblem.INVALID
    assert "sede" in str(info.value) and "seed" in str(info.value)
    with pytest.raises(PortOpenError, match="timing"):
        open_transport("emulator://?timing=slow")
    for size in ("width=0", "height=0", "width=1&height=1", "width=255&height=255"):
        with pytest.raises(PortOpenError) as info:
            open_transport(f"emulator://?timing=fast&{size}")
        assert info.value.problem is PortProblem.INVALID
        assert "sensor" in str(info.value) or "stereo frame" in str(info.value)


def test_link_handshake_and_commands_in_real_time():
    received: list[m.Message] = []
    got_frame = threading.Event()

    def on_message(message: m.Message) -> None:
        received.append(message)
        if isinstance(message, m.StereoFrame):
            got_frame.set()

    link = Link("emulator://?seed=2", on_message=on_message, host_name="test")
    info = link.open()
    try:
        assert info is not None
        assert (info.sensor_width, info.sensor_height, info.sensor_count) == (18, 18, 2)
        result = link.request(m.Ping(), timeout_s=2.0)
        assert result.outcome == "ack"
        result = link.request(m.SetParam(m.ParamId.SPEED_LIMIT_DPS, 10), timeout_s=2.0)
        assert result.outcome == "ack"
        result = link.request(m.SetPid(m.Axis.ROLL, 9999, 0, 0), timeout_s=2.0)
        assert result.outcome == "nak" and result.code == m.NakCode.OUT_OF_RANGE
        assert got_frame.wait(2.0)
    finally:
        link.close()
    assert any(isinstance(msg, m.Attitude) for msg in received)


def test_corrupted_bytes_are_caught_by_the_crc_and_the_stream_goes_on():
    messages, decoder, _ = _stream("emulator://?seed=3&speed=max&corrupt=0.002", 400)
    assert decoder.stats.crc_errors + decoder.stats.framing_errors > 3
    assert len(messages) >= 400


def test_garbage_between_frames_is_skipped_and_every_frame_survives():
    messages, decoder, emulator = _stream("emulator://?seed=3&speed=max&garbage=0.3", 600)
    assert emulator.uart.bytes_garbage > 1000
    assert decoder.stats.seq_gaps == 0, "no frame was lost to the noise"
    attitudes = [msg.t_us for msg in messages if isinstance(msg, m.Attitude)]
    assert attitudes == sorted(attitudes) and len(attitudes) > 300


def test_dropped_frames_show_as_sequence_gaps():
    _, decoder, _ = _stream("emulator://?seed=3&speed=max&drop=0.1", 300)
    assert decoder.stats.seq_gaps > 10
    assert decoder.stats.crc_errors == 0


def test_a_stall_holds_the_bytes_back_then_delivers_them():
    emu = Emulator(EmulatorConfig.from_query("seed=1&stall=0.5&stall_every=2"))
    emu.step(1.55)
    before = len(emu.read())
    emu.step(0.4)
    assert emu.read() == b""
    emu.step(0.1)
    after = emu.read()
    assert before > 0 and after
    decoder = framing.StreamDecoder(max_payload=4096)
    stamps = [d.message.t_us for d in decoder.feed(after) if isinstance(d.message, m.Attitude)]
    assert stamps[0] <= 1_510_000 and stamps == sorted(stamps)
    # While the line is held the device thins its streams instead of queueing them (T-5): the
    # ATTITUDE of the stall's 0.5 s, one every 10 ms, are not all delivered after it.
    assert sum(1 for t in stamps if t < 2_000_000) < 10


def test_a_dead_sensor_reads_zeros_and_is_reported():
    messages, _, _ = _stream("emulator://?seed=2&speed=max&mode=flow&dead_sensor=left", 400)
    frames = [msg for msg in messages if isinstance(msg, m.StereoFrame)][1:]
    assert frames
    for frame in frames:
        assert frame.left.flags == m.SensorFlags.TIMEOUT and not frame.left.pixels.any()
        assert frame.right.flags & m.SensorFlags.ALL_VALID and frame.right.pixels.any()
    # The first STATUS may have left before the port opened (the device was already running).
    statuses = [msg for msg in messages if isinstance(msg, m.Status)][1:]
    assert statuses and all(s.error_bits & m.ErrorBits.SENSOR_LEFT for s in statuses)
    assert not any(s.error_bits & m.ErrorBits.SENSOR_RIGHT for s in statuses)
    flows = [msg for msg in messages if isinstance(msg, m.FlowReport)]
    assert flows and not any(f.valid_flags & m.FlowValid.LEFT_VALID for f in flows)
    assert any(f.valid_flags & m.FlowValid.RIGHT_VALID for f in flows)


def test_a_sensor_can_die_mid_run():
    url = "emulator://?seed=2&speed=max&timing=fast&fps=50&dead_sensor=both&dead_after=1"
    messages, _, _ = _stream(url, 1500)
    frames = [msg for msg in messages if isinstance(msg, m.StereoFrame)]
    dead = [f.left.flags == f.right.flags == m.SensorFlags.TIMEOUT for f in frames]
    assert dead[1] is False and dead[-1] is True
    first_dead = dead.index(True)
    assert all(dead[first_dead:]), "a dead sensor stays dead"
    alive_s = (frames[first_dead].t_end_us - frames[0].t_end_us) / 1e6
    assert 0.9 <= alive_s <= 1.1
    with pytest.raises(PortOpenError, match="dead_sensor"):
        open_transport("emulator://?dead_sensor=middle")


def test_a_pulled_cable_raises_and_the_same_device_comes_back():
    url = "emulator://?seed=4&speed=max&unplug_after=0.5&replug_after=0"
    port = serial.serial_for_url(url, timeout=1)
    with pytest.raises(serial.SerialException, match="disconnected"):
        for _ in range(1000):
            port.read(100)
    with pytest.raises(serial.SerialException):
        port.write(b"\x00")
    port.close()
    again = serial.serial_for_url(url, timeout=1)
    try:
        assert len(again.read(200)) == 200
    finally:
        again.close()


def test_an_unplugged_device_is_missing_until_replugged():
    url = "emulator://?seed=5&speed=max&unplug_after=0.2&replug_after=3600"
    port = serial.serial_for_url(url, timeout=1)
    with pytest.raises(serial.SerialException):
        for _ in range(1000):
            port.read(100)
    port.close()
    with pytest.raises(serial.SerialException) as info:
        serial.serial_for_url(url)
    assert info.value.errno == errno.ENOENT
    with pytest.raises(PortOpenError) as opened:
        open_transport(url)
    assert opened.value.problem is PortProblem.MISSING


def test_real_time_pacing_delivers_bytes_as_they_are_sent():
    port = serial.serial_for_url("emulator://?seed=6", timeout=0.5)
    try:
        start = port.emulator.t_ns
        data = port.read(2000)
        elapsed_device_s = (port.emulator.t_ns - start) / 1e9
    finally:
        port.close()
    assert len(data) == 2000
    # About 9 kB/s at paper timing: 2000 bytes take a good fraction of a second of device time.
    assert 0.05 < elapsed_device_s < 0.5


@settings(deadline=None, max_examples=25)
@given(st.lists(st.integers(min_value=1, max_value=700), min_size=1, max_size=40),
       st.integers(min_value=0, max_value=2**16))
def test_reading_the_uart_in_any_chunks_gives_the_same_bytes(chunks, seed):
    rng = np.random.default_rng(seed)
    frames = [bytes(rng.integers(1, 256, int(n), dtype=np.uint8)) for n in rng.integers(5, 300, 20)]

    def fill() -> Uart:
        uart = Uart(115_200, FaultConfig(), np.random.default_rng(0))
        for index, frame in enumerate(frames):
            uart.send(index * 3_000_000, frame)
        return uart

    whole = fill().read(10**12)
    uart = fill()
    t = 0
    parts = []
    for size in chunks:
        t += 1_000_000
        parts.append(uart.read(t, size))
    parts.append(uart.read(10**12))
    assert b"".join(parts) == whole == b"".join(frames)


@settings(deadline=None, max_examples=25)
@given(seed=st.integers(0, 10**6), scene=st.sampled_from(SCENES),
       speed=st.sampled_from(["1.0", "2.5", "max"]), corrupt=st.floats(0, 0.01),
       timing=st.sampled_from(TIMINGS))
def test_options_survive_a_round_trip_through_the_url(seed, scene, speed, corrupt, timing):
    config = EmulatorConfig.from_query(
        f"seed={seed}&scene={scene}&speed={speed}&corrupt={corrupt!r}&timing={timing}")
    assert EmulatorConfig.from_query(config.to_query()) == config


@pytest.mark.parametrize("scene", SCENES)
@pytest.mark.parametrize("timing", TIMINGS)
def test_emulator_url_opens_the_scene_and_timing_it_names(scene, timing):
    url = emulator_url(scene, timing, seed=4)
    assert url == f"emulator://?seed=4&timing={timing}&scene={scene}"
    config = EmulatorConfig.from_url(url)
    assert (config.scene.name, config.timing, config.seed) == (scene, timing, 4)
    assert EmulatorConfig.from_url(emulator_url()) == EmulatorConfig()
