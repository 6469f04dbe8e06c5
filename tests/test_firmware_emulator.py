"""The emulator is the C core: ``emulator://`` and ``eyes-of-emulator`` through the transports,
the Link and the conformance tester; no compiler is needed at run time (the install compiled
the core), and a missing library is one line."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from eyes_of_gui.conformance.report import FAIL
from eyes_of_gui.conformance.runner import run
from eyes_of_gui.protocol import framing
from eyes_of_gui.protocol import messages as m
from eyes_of_gui.protocol.link import Link
from eyes_of_gui.protocol.transports import PortOpenError, open_transport
from eyes_of_gui.sim.config import EmulatorConfig
from eyes_of_gui.sim.core import Emulator
from eyes_of_gui.sim.device import library
from eyes_of_gui.sim.device.binding import CFirmware

pytestmark = pytest.mark.usefixtures("c_core")


def test_the_emulator_runs_the_c_core_and_has_no_other_firmware():
    emu = Emulator(EmulatorConfig.from_query("seed=1"))
    assert isinstance(emu.firmware, CFirmware)
    with pytest.raises(ValueError, match="firmware"):
        EmulatorConfig.from_query("firmware=c")


def test_a_link_handshakes_and_commands_the_c_core():
    link = Link("emulator://?seed=2&speed=max", on_message=lambda message: None)
    try:
        device = link.open()
        assert device is not None and device.firmware_version.endswith("(C core)")
        assert (device.sensor_width, device.sensor_height) == (18, 18)
        result = link.send(m.GetParam(m.ParamId.SPEED_LIMIT_DPS)).result(timeout=5)
        assert result.outcome == "ack" and result.reply.value == 40
        assert link.send(m.SetReference()).result(timeout=5).outcome == "ack"
    finally:
        link.close()


def test_the_conformance_tester_passes_the_c_core():
    port = open_transport("emulator://?seed=1&speed=max")
    try:
        report = run(port, name="emulator://")
    finally:
        port.close()
    assert not [r.rule_id for r in report.results if r.outcome == FAIL]
    assert len(report.results) > 40


def test_the_c_core_streams_through_the_emulator_core():
    emu = Emulator(EmulatorConfig.from_query("seed=3&mode=tracking&scene=walker"))
    emu.step(2.0)
    decoded = framing.StreamDecoder(max_payload=4096).feed(emu.read())
    kinds = {type(d.message) for d in decoded}
    assert {m.StereoFrame, m.FlowReport, m.Attitude, m.Status} <= kinds
    assert emu.mode is m.DeviceMode.TRACKING and emu.firmware.last_flow is not None
    assert emu.firmware.last_frame.frame_id == emu.frame_id - 1
    assert emu.firmware.pixels_read <= 324 and emu.fsm_state is not None


@pytest.mark.parametrize(("width", "height"), [(64, 64), (64, 3), (3, 64), (3, 3), (40, 17)])
def test_sensors_of_every_size_the_build_takes_stream_their_frames(width, height):
    """The transmit buffer is sized from the geometry: at 64x64 a STEREO_FRAME (8,222 bytes of
    payload, as HELLO_REPLY's max_payload says) goes out every frame at 5 frames/s."""
    emu = Emulator(EmulatorConfig.from_query(
        f"seed=1&timing=fast&fps=5&width={width}&height={height}"))
    emu.write(framing.encode(m.Hello(1, 1, "test"), 1))
    emu.step(2.0)
    decoded = framing.StreamDecoder(max_payload=framing.ABSOLUTE_MAX_PAYLOAD).feed(emu.read())
    hello = next(d.message for d in decoded if isinstance(d.message, m.HelloReply))
    frames = [d.message for d in decoded if isinstance(d.message, m.StereoFrame)]
    assert hello.max_payload >= m.stereo_frame_payload_bytes(width, height)
    assert len(frames) >= 9 and emu.firmware.frames_dropped == 0
    assert frames[-1].left.pixels.shape == (height, width)


@pytest.mark.parametrize("size", ["width=65&height=64", "width=64&height=65",
                                  "width=100&height=100"])
def test_too_large_a_sensor_for_the_build_is_one_line(size):
    with pytest.raises(library.FirmwareUnavailableError, match="built for sensors up to 64x64"
                       ) as error:
        Emulator(EmulatorConfig.from_query(f"timing=fast&{size}&fps=20"))
    assert "\n" not in str(error.value)


def _open_in_a_fresh_process(env: dict[str, str]) -> list[str]:
    code = ("from eyes_of_gui.protocol.transports import open_transport\n"
            "from eyes_of_gui.sim.device import library\n"
            "try:\n"
            "    transport = open_transport('emulator://?speed=max')\n"
            "    print('opened', library.load()._name)\n"
            "    transport.close()\n"
            "except Exception as exc:\n"
            "    print(type(exc).__name__, exc)\n")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                            env=env, timeout=60, check=False)
    lines = result.stdout.strip().splitlines()
    assert len(lines) == 1, result.stdout + result.stderr
    return lines[0].split(" ", 1)


def test_without_a_c_compiler_or_make_the_emulator_runs_the_installed_core(tmp_path):
    """A fresh process whose PATH has no compiler or make: the core the install compiled is
    loaded from the package; nothing is built at run time."""
    env = {k: v for k, v in os.environ.items() if k not in ("CC", library.LIBRARY_ENV)}
    env["PATH"] = str(tmp_path)
    assert _open_in_a_fresh_process(env) == ["opened", str(library.LIBRARY_PATH)]


def test_a_missing_core_library_is_one_line_saying_what_to_do(tmp_path):
    env = {**os.environ, library.LIBRARY_ENV: str(tmp_path / library.library_name())}
    kind, message = _open_in_a_fresh_process(env)
    assert kind == PortOpenError.__name__
    assert f"EYES_OF_FIRMWARE_LIB names {tmp_path}" in message


def test_the_emulator_command_line_serves_the_c_core():
    """eyes-of-emulator --tcp: a socket:// client gets the C core's HELLO_REPLY."""
    with subprocess.Popen(
            [sys.executable, "-m", "eyes_of_gui.sim", "--tcp", "127.0.0.1:0"],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) as process:
        try:
            url = process.stdout.readline().strip()
            assert url.startswith("socket://"), process.stderr.read()
            link = Link(url, on_message=lambda message: None)
            try:
                device = link.open()
                assert device is not None and "(C core)" in device.firmware_version
            finally:
                link.close()
        finally:
            process.terminate()
            process.wait(timeout=10)
