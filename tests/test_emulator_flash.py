"""The parameter flash file: ours or untouched, whatever is at its path; what the device takes
from a well-formed record with values it does not accept; a flipped bit never boots with other
settings; a killed STORE leaves no temporary file."""

from __future__ import annotations

import os
import signal
import struct
import subprocess
import sys
import zlib

import pytest

from eyes_of_gui.protocol import framing
from eyes_of_gui.protocol import messages as m
from eyes_of_gui.protocol.transports import PortOpenError, open_transport
from eyes_of_gui.sim.config import EmulatorConfig
from eyes_of_gui.sim.core import Emulator
from eyes_of_gui.sim.parameter_flash import FILE_BYTES, ParameterFlash, StorageError

SPEED = m.ParamId.SPEED_LIMIT_DPS
DEFAULT_PIDS = [(200, 20, 500), (200, 20, 500), (200, 20, 575)]


def _emulator(flash: os.PathLike | str) -> Emulator:
    return Emulator(EmulatorConfig.from_query(f"seed=1&mode=idle&flash={flash}"))


def _answers(emu: Emulator, *commands: m.Command) -> list[m.Message]:
    for seq, command in enumerate(commands, 1):
        emu.write(framing.encode(command, seq))
    emu.step(0.05)
    decoder = framing.StreamDecoder(max_payload=framing.ABSOLUTE_MAX_PAYLOAD)
    return [d.message for d in decoder.feed(emu.read()) if isinstance(d.message, (m.Ack, m.Nak))]


def _store(emu: Emulator, speed: int = 77) -> m.Message:
    answers = _answers(emu, m.SetParam(SPEED, speed), m.SetPid(m.Axis.ROLL, 300, 30, 600),
                       m.ParamStorage(m.StorageAction.STORE))
    return answers[-1]


def _record(params: dict[int, int], pids: list[tuple[int, int, int]]) -> bytes:
    """A record in the core's layout (firmware/core/src/storage.c), CRC and all."""
    body = struct.pack("<IHH", 0x50464F45, 1, len(params))
    body += b"".join(struct.pack("<Hi", pid, value) for pid, value in params.items())
    body += b"".join(struct.pack("<HHH", *gains) for gains in pids)
    return body + zlib.crc32(body).to_bytes(4, "little")


def test_a_stored_file_boots_with_what_was_stored(tmp_path):
    flash = tmp_path / "flash.bin"
    assert isinstance(_store(_emulator(flash)), m.Ack)
    rebooted = _emulator(flash)
    assert rebooted.param(SPEED) == 77 and rebooted.pid(m.Axis.ROLL) == (300, 30, 600)
    assert flash.stat().st_size == FILE_BYTES


# ---------------------------------------------------------------- ours or untouched

def test_a_file_made_at_the_path_after_the_start_is_not_overwritten(tmp_path):
    flash = tmp_path / "flash.bin"
    emu = _emulator(flash)
    flash.write_text("someone else's notes\n")
    nak = _store(emu)
    assert isinstance(nak, m.Nak) and nak.code == m.NakCode.STORAGE_ERROR
    assert flash.read_text() == "someone else's notes\n"


def test_a_file_replaced_after_the_start_is_not_overwritten(tmp_path):
    flash = tmp_path / "flash.bin"
    _store(_emulator(flash))
    emu = _emulator(flash)
    flash.unlink()
    flash.write_bytes(b"x" * FILE_BYTES)
    assert isinstance(_store(emu, 55), m.Nak)
    assert flash.read_bytes() == b"x" * FILE_BYTES


@pytest.mark.parametrize("kind", ["device", "fifo", "folder"])
def test_what_is_not_a_regular_file_is_refused_at_once_in_one_line(tmp_path, kind):
    if kind == "device":
        path = "/dev/zero"
    elif kind == "fifo":
        path = str(tmp_path / "pipe")
        os.mkfifo(path)
    else:
        path = str(tmp_path)
    with pytest.raises(StorageError, match="not a regular file"):
        ParameterFlash(path)
    with pytest.raises(PortOpenError) as error:
        open_transport(f"emulator://?flash={path}")
    assert "\n" not in str(error.value) and "not a regular file" in str(error.value)


@pytest.mark.parametrize("kind", ["device", "fifo"])
def test_the_pty_server_refuses_them_before_printing_a_path(tmp_path, kind):
    path = "/dev/zero" if kind == "device" else str(tmp_path / "pipe")
    if kind == "fifo":
        os.mkfifo(path)
    result = subprocess.run([sys.executable, "-m", "eyes_of_gui.sim", "--pty", "--flash", path],
                            capture_output=True, text=True, timeout=60, check=False)
    assert result.returncode == 1 and result.stdout == ""
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "not a regular file" in lines[0], result.stderr


def test_a_symlink_stays_a_symlink_and_its_target_is_written(tmp_path):
    (tmp_path / "real").mkdir()
    target = tmp_path / "real" / "flash.bin"
    link = tmp_path / "flash.bin"
    link.symlink_to(target)
    assert isinstance(_store(_emulator(link)), m.Ack)
    assert link.is_symlink() and target.is_file()
    assert isinstance(_store(_emulator(link), 66), m.Ack)
    assert link.is_symlink() and link.readlink() == target
    assert _emulator(target).param(SPEED) == 66


def test_a_damaged_or_foreign_file_is_refused_and_left_alone(tmp_path):
    notes = tmp_path / "notes.json"
    notes.write_text('{"format": "eyes-of-emulator-flash", "version": 1}')
    with pytest.raises(PortOpenError, match="not a flash file of the emulator"):
        open_transport(f"emulator://?flash={notes}")
    assert notes.read_text() == '{"format": "eyes-of-emulator-flash", "version": 1}'
    flash = tmp_path / "flash.bin"
    _store(_emulator(flash))
    data = bytearray(flash.read_bytes())
    data[20] ^= 0xFF
    data[20 + 256] ^= 0xFF  # both copies spoiled
    flash.write_bytes(bytes(data))
    with pytest.raises(PortOpenError, match="damaged"):
        open_transport(f"emulator://?flash={flash}")
    assert flash.read_bytes() == bytes(data)


# ---------------------------------------------------------------- flipped bits

def test_no_single_bit_flip_boots_with_other_settings(tmp_path):
    """Every bit of a stored file flipped in turn: the file is refused at start (one line), or
    reads the record that was stored (the other copy), never another one."""
    flash = tmp_path / "flash.bin"
    _store(_emulator(flash))
    good = flash.read_bytes()
    stored = ParameterFlash(flash).stored
    assert stored is not None
    refused = same = other = 0
    for bit in range(len(good) * 8):
        data = bytearray(good)
        data[bit // 8] ^= 1 << (bit % 8)
        flash.write_bytes(bytes(data))
        try:
            record = ParameterFlash(flash).stored
        except StorageError as exc:
            assert "\n" not in str(exc)
            refused += 1
            continue
        if record == stored:
            same += 1
        else:
            other += 1
        if bit % 151 == 0:  # and the device booted from it has the settings stored
            emu = _emulator(flash)
            assert emu.param(SPEED) == 77 and emu.pid(m.Axis.ROLL) == (300, 30, 600)
    assert other == 0
    assert refused + same == FILE_BYTES * 8 and refused == 64  # the magic's 8 bytes


# ---------------------------------------------------------------- killed STOREs

_STORE_LOOP = """
import sys
from eyes_of_gui.sim.parameter_flash import ParameterFlash
flash = ParameterFlash(sys.argv[1])
n = 0
while True:
    n += 1
    flash.store(n.to_bytes(4, "little") * 40)
    print(n, flush=True)
"""


def test_killed_stores_leave_no_temporary_file_and_an_old_one_is_left_alone(tmp_path):
    flash = tmp_path / "flash.bin"
    leftover = tmp_path / ".flash.bin.tmp"
    leftover.write_bytes(b"left by an earlier crash")
    for round_ in range(8):
        with subprocess.Popen([sys.executable, "-c", _STORE_LOOP, str(flash)],
                              stdout=subprocess.PIPE, text=True) as child:
            for _ in range(3 + 7 * round_):
                assert child.stdout.readline()
            child.send_signal(signal.SIGKILL)
            child.wait(timeout=10)
        assert sorted(p.name for p in tmp_path.iterdir()) == [".flash.bin.tmp", "flash.bin"]
        record = ParameterFlash(flash).stored
        assert record is not None and record == record[:4] * 40
    assert leftover.read_bytes() == b"left by an earlier crash"


# ---------------------------------------------------------------- values the device refuses

def test_a_well_formed_record_with_values_out_of_range_boots_with_the_valid_part(tmp_path):
    """The device takes what it accepts and keeps the defaults for the rest (protocol.md
    section 12, persistence): a PID gain or a parameter out of range, an unknown id."""
    flash = tmp_path / "flash.bin"
    ParameterFlash(flash).store(_record(
        {SPEED: 77, m.ParamId.TRACK_GAIN_PERMILLE: 9000, 999: 5},
        [(300, 30, 600), (250, 25, 9000), (210, 21, 580)]))
    emu = _emulator(flash)
    assert emu.param(SPEED) == 77
    assert emu.param(m.ParamId.TRACK_GAIN_PERMILLE) == m.PARAMS[
        m.ParamId.TRACK_GAIN_PERMILLE].default
    assert [emu.pid(axis) for axis in range(3)] == [(300, 30, 600), DEFAULT_PIDS[1],
                                                    (210, 21, 580)]


def test_a_record_with_missing_parameters_boots_with_those_it_has(tmp_path):
    flash = tmp_path / "flash.bin"
    ParameterFlash(flash).store(_record({SPEED: 12}, [(300, 30, 600)] * 3))
    emu = _emulator(flash)
    assert emu.param(SPEED) == 12 and emu.pid(m.Axis.YAW) == (300, 30, 600)
    assert all(emu.param(pid) == spec.default for pid, spec in m.PARAMS.items() if pid != SPEED)
    ParameterFlash(tmp_path / "none.bin").store(_record({}, DEFAULT_PIDS))
    assert _emulator(tmp_path / "none.bin").param(SPEED) == m.PARAMS[SPEED].default


def test_a_record_too_large_for_the_flash_is_refused_not_raised(tmp_path):
    with pytest.raises(StorageError, match="does not fit"):
        ParameterFlash(tmp_path / "big.bin").store(_record(dict.fromkeys(range(10_000), 1), []))
    assert not (tmp_path / "big.bin").exists()
