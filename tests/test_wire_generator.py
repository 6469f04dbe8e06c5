"""The C wire code generated from the Python declarations (firmware/tools/gen_wire.py): the
committed files are current, ``--check`` fails when a declaration changes without regenerating,
and a command declared only in Python is decoded by the generated C."""

from __future__ import annotations

import ctypes
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from eyes_of_gui.protocol import messages as m

ROOT = Path(__file__).parents[1]
GENERATOR = ROOT / "firmware" / "tools" / "gen_wire.py"
PROTOCOL = ROOT / "src" / "eyes_of_gui" / "protocol"


def _run(*arguments: str | Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, str(GENERATOR), *map(str, arguments)],
                          capture_output=True, text=True, check=False)


def _copy_declarations(tmp_path: Path) -> Path:
    """A copy of eyes_of_gui.protocol under tmp_path/src; returns its protocol directory."""
    package = tmp_path / "src" / "eyes_of_gui"
    shutil.copytree(PROTOCOL, package / "protocol", ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copy(PROTOCOL.parent / "__init__.py", package / "__init__.py")
    return package / "protocol"


def _edit(path: Path, old: str, new: str) -> None:
    text = path.read_text(encoding="utf-8")
    assert text.count(old) == 1, old
    path.write_text(text.replace(old, new), encoding="utf-8")


def test_the_committed_wire_code_is_what_the_declarations_generate():
    result = _run("--check")
    assert result.returncode == 0, result.stderr


def test_check_fails_when_a_declaration_changes_without_regeneration(tmp_path):
    protocol = _copy_declarations(tmp_path)
    src = protocol.parents[1]
    assert _run("--check", "--declarations", src).returncode == 0  # the copy as it is: current

    _edit(protocol / "messages.py", 'step_cdeg: int = wire("u16"', 'step_cdeg: int = wire("u32"')
    result = _run("--check", "--declarations", src)
    assert result.returncode == 1
    assert "stale generated wire code" in result.stderr
    stale = result.stderr.split(": ", 1)[1].strip().split(", ")
    assert stale == ["firmware/core/include/eyes/messages.h", "firmware/core/src/messages.c"]


def test_check_fails_when_a_code_is_added_without_regeneration(tmp_path):
    protocol = _copy_declarations(tmp_path)
    _edit(protocol / "codes.py", "    STORAGE_ERROR = 10\n",
          "    STORAGE_ERROR = 10\n    LOW_BATTERY = 11\n")
    result = _run("--check", "--declarations", protocol.parents[1])
    assert result.returncode == 1
    assert result.stderr.strip().endswith(": firmware/core/include/eyes/protocol.h")


def test_a_declaration_the_c_code_cannot_hold_is_refused_in_one_line(tmp_path):
    protocol = _copy_declarations(tmp_path)
    _edit(protocol / "messages.py", 'param_id: int = wire("u16", "ParamId")\n\n\n'
          '@message(MessageType.SET_PARAM',
          'param_id: int = wire("u16", "ParamId")\n    when: int = wire("u64", "t")\n\n\n'
          '@message(MessageType.SET_PARAM')
    result = _run("--check", "--declarations", protocol.parents[1])
    assert result.returncode == 2
    assert result.stderr.strip() == "gen_wire.py: GET_PARAM.when: codec.h reads no uint64_t"


NEW_COMMAND = '''@message(MessageType.SET_LED, since=1)
class SetLed(Command):
    """Set the status LED."""

    level: int = wire("u8", "brightness, 0..255")
    label: str = wire("text", "what the LED means now")
    blink_ms: int = wire("u16", "blink period, 0 for steady", "ms")


'''


@pytest.mark.skipif(shutil.which("cc") is None, reason="needs a C compiler")
def test_a_command_declared_only_in_python_is_decoded_by_the_generated_c(tmp_path):
    """The walk-through of docs/architecture.md: a new command's wire code is its declaration."""
    protocol = _copy_declarations(tmp_path)
    _edit(protocol / "codes.py", "    PARAM_STORAGE = 0x0E\n",
          "    PARAM_STORAGE = 0x0E\n    SET_LED = 0x0F\n")
    _edit(protocol / "messages.py", "COMMAND_TYPES: dict", NEW_COMMAND + "COMMAND_TYPES: dict")
    generated = tmp_path / "firmware"
    result = _run("--declarations", protocol.parents[1], "--output", generated)
    assert result.returncode == 0, result.stderr
    firmware = ROOT / "firmware"
    library = tmp_path / "libwire.so"
    subprocess.run(["cc", "-std=c99", "-Wall", "-Wextra", "-Wconversion", "-Wsign-conversion",
                    "-Wmissing-prototypes", "-Werror", "-shared", "-fPIC",
                    f"-I{generated / 'core' / 'include'}", f"-I{firmware / 'core' / 'include'}",
                    f"-I{firmware / 'core' / 'src'}", f"-I{firmware / 'port' / 'host'}",
                    "-o", str(library), str(firmware / "core" / "src" / "codec.c"),
                    str(generated / "core" / "src" / "messages.c"),
                    str(generated / "port" / "host" / "host_messages.c")], check=True)
    lib = ctypes.CDLL(str(library))

    def decode(payload: bytes) -> list[int]:
        out = (ctypes.c_int64 * 8)()
        buffer = (ctypes.c_uint8 * max(1, len(payload))).from_buffer_copy(payload or b"\0")
        lib.host_decode_command(0x0F, buffer, len(payload), out)
        return list(out)

    payload = bytes((200,)) + (500).to_bytes(2, "little") + bytes((3,)) + b"low"
    assert decode(payload) == [0, 200, 500, 3, 4, 0, 0, 0]  # OK, level, blink, label at 4
    assert decode(payload[:3] + bytes((4,)) + b"low")[0] == 2  # the text runs past the end
    assert decode(payload[:3])[0] == 2  # no text count
    assert lib.eyes_command_since(0x0F) == 1
    assert lib.eyes_command_since(m.MessageType.SET_PARAM) == 0
