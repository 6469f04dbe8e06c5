"""eyes-of-emulator --pty / --tcp in a subprocess, opened like hardware; the CLI's arguments."""

from __future__ import annotations

import selectors
import signal
import subprocess
import sys
import time

import pytest
import serial

from eyes_of_gui.protocol import framing
from eyes_of_gui.protocol import messages as m
from eyes_of_gui.sim.__main__ import main

pytestmark = pytest.mark.skipif(sys.platform == "win32", reason="pseudo-terminals are Unix")


def _start(*args: str) -> tuple[subprocess.Popen, str]:
    proc = subprocess.Popen(
        [sys.executable, "-m", "eyes_of_gui.sim", *args],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )
    with selectors.DefaultSelector() as selector:
        selector.register(proc.stdout, selectors.EVENT_READ)
        if not selector.select(timeout=20.0):
            proc.kill()
            proc.wait()
            proc.stdout.close()
            proc.stderr.close()
            pytest.fail("the emulator did not announce where it serves")
    line = proc.stdout.readline().strip()
    if not line:
        proc.wait(5)
        errors = proc.stderr.read()
        proc.stdout.close()
        proc.stderr.close()
        pytest.fail(f"the emulator exited: {errors}")
    return proc, line


def _stop(proc: subprocess.Popen, sig: int) -> int:
    proc.send_signal(sig)
    try:
        return proc.wait(10)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        proc.stdout.close()
        proc.stderr.close()


def _collect(port: serial.SerialBase, want: type, count: int, limit_s: float = 10.0
             ) -> tuple[list[m.Message], framing.StreamDecoder]:
    decoder = framing.StreamDecoder(max_payload=4096)
    messages: list[m.Message] = []
    deadline = time.monotonic() + limit_s
    while time.monotonic() < deadline:
        messages += [d.message for d in decoder.feed(port.read(port.in_waiting or 1))]
        if sum(isinstance(msg, want) for msg in messages) >= count:
            break
    return messages, decoder


def test_pty_server_is_opened_by_its_device_path():
    proc, path = _start("--pty", "--seed", "2", "--timing", "fast", "--fps", "20")
    try:
        assert path.startswith("/dev/")
        with serial.Serial(path, 921600, timeout=0.1) as port:
            port.write(framing.encode(m.Hello(1, 0, "pty test"), 9))
            messages, decoder = _collect(port, m.StereoFrame, 3)
            assert sum(isinstance(x, m.StereoFrame) for x in messages) >= 3
            replies = [x for x in messages if isinstance(x, (m.HelloReply, m.Ack))]
            assert [type(x) for x in replies[:2]] == [m.HelloReply, m.Ack]
            assert decoder.stats.crc_errors == 0
        # The host closes the port and opens it again: the device is still there.
        with serial.Serial(path, 921600, timeout=0.1) as port:
            messages, _ = _collect(port, m.Attitude, 20)
            assert sum(isinstance(x, m.Attitude) for x in messages) >= 20
    finally:
        assert _stop(proc, signal.SIGINT) == 0


def test_tcp_server_serves_socket_urls():
    proc, url = _start("--tcp", "127.0.0.1:0", "--seed", "3", "--speed", "4")
    try:
        assert url.startswith("socket://127.0.0.1:")
        port = serial.serial_for_url(url, timeout=0.1)
        try:
            port.write(framing.encode(m.GetParam(m.ParamId.SPEED_LIMIT_DPS), 4))
            messages, _ = _collect(port, m.StereoFrame, 2)
        finally:
            port.close()
        values = [x for x in messages if isinstance(x, m.ParamValue)]
        assert values and values[0].value == 40
        # One client at a time, and the next one is served after the first has gone.
        port = serial.serial_for_url(url, timeout=0.1)
        try:
            messages, _ = _collect(port, m.Attitude, 10)
            assert sum(isinstance(x, m.Attitude) for x in messages) >= 10
        finally:
            port.close()
    finally:
        assert _stop(proc, signal.SIGTERM) == 0


def test_cli_argument_errors_are_usage_errors(capsys):
    for argv in ([], ["--pty", "--tcp", "127.0.0.1:1"], ["--pty", "--scene", "moon"],
                 ["--tcp", "nowhere"], ["experiment", "nonsense", "--out", "x"],
                 ["experiment", "step"], ["--pty", "--timing", "fast", "--width", "0"],
                 ["--pty", "--timing", "fast", "--height", "0"]):
        with pytest.raises(SystemExit) as info:
            main(argv)
        assert info.value.code == 2
    assert "usage" in capsys.readouterr().err


@pytest.mark.parametrize("where", [["--pty"], ["--tcp", "127.0.0.1:0"]])
def test_a_bad_panorama_is_a_one_line_error_before_serving(tmp_path, where):
    square = tmp_path / "square.pgm"
    square.write_bytes(b"P5 30 30 255\n" + bytes(900))
    done = subprocess.run([sys.executable, "-m", "eyes_of_gui.sim", *where, "--panorama",
                           str(square)], check=False, capture_output=True, text=True,
                          timeout=60)
    assert done.returncode == 1
    assert done.stdout == "", "nothing was announced"
    assert done.stderr.strip().splitlines() == [
        f"eyes-of-emulator: {square}: panorama must be (H, 2H) equirectangular, got (30, 30)"]
