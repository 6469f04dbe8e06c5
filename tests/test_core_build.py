"""The build backend's C core: which compiler it takes, what it says when there is none, that
pip is asked for ziglang then, that the source archive carries what a wheel is built from,
and that the library the install compiled is the one the emulator loads
(``build_backend/eyes_of_build``, ``sim.device.library``)."""

from __future__ import annotations

import ctypes
import os
import re
import shutil
import subprocess
import sys
import tarfile
import zipfile
from pathlib import Path

import pytest

import eyes_of_build
from eyes_of_build import core_library
from eyes_of_gui.sim.device import library

ROOT = Path(__file__).resolve().parents[1]
PLATFORMS = ("linux", "darwin", "win32", "freebsd14")


def _env() -> dict[str, str]:
    return {key: value for key, value in os.environ.items() if key != library.LIBRARY_ENV}


def _on_path(*names: str):
    return lambda name: f"/usr/bin/{name}" if name in names else None


def _names(compilers: list[core_library.Compiler]) -> list[str]:
    return [compiler.name.split(" (")[0] for compiler in compilers]


def test_the_system_compiler_comes_first_and_pypi_zig_last():
    every = _on_path("cc", "gcc", "clang", "zig", "cl")
    assert _names(core_library.candidates({}, every, True, "linux")) == [
        "cc", "gcc", "clang", "zig cc", "zig cc"]
    assert core_library.candidates({}, every, True, "linux")[-1].command == (
        sys.executable, "-m", "ziglang", "cc")
    assert _names(core_library.candidates({}, _on_path("clang"), False, "darwin")) == ["clang"]
    # Windows: MinGW's gcc and zig export the core's functions from the DLL, MSVC's cl would not
    assert _names(core_library.candidates({}, every, True, "win32")) == ["gcc", "zig cc", "zig cc"]
    assert core_library.candidates({}, _on_path(), False, "linux") == []


def test_cc_set_is_the_only_compiler_tried():
    (only,) = core_library.candidates({"CC": "ccache gcc -m64"}, _on_path("gcc"), True, "linux")
    assert only.command == ("ccache", "gcc", "-m64")
    with pytest.raises(core_library.BuildError, match=r"CC=tcc, which does not compile") as err:
        core_library.find_compiler(env={"CC": "tcc"}, which=_on_path("gcc"),
                                   probe=lambda compiler: False)
    assert "\n" not in str(err.value)


def test_the_first_compiler_that_works_is_taken(monkeypatch):
    monkeypatch.setattr(core_library.importlib.util, "find_spec", lambda name: None)
    tried: list[str] = []

    def probe(compiler: core_library.Compiler) -> bool:
        tried.append(compiler.name)
        return "clang" in compiler.name

    found = core_library.find_compiler(env={}, which=_on_path("cc", "gcc", "clang"), probe=probe)
    assert found.command == ("/usr/bin/clang",)
    assert tried == ["cc (/usr/bin/cc)", "gcc (/usr/bin/gcc)", "clang (/usr/bin/clang)"]


def test_no_compiler_is_one_line_saying_what_to_install(monkeypatch):
    monkeypatch.setattr(core_library.importlib.util, "find_spec", lambda name: None)
    with pytest.raises(core_library.BuildError) as err:
        core_library.find_compiler(env={}, which=_on_path("gcc"), probe=lambda compiler: False)
    message = str(err.value)
    assert "\n" not in message
    assert message == ("the C core needs a C compiler and none works here (tried gcc "
                       "(/usr/bin/gcc)): install gcc (Debian/Ubuntu: sudo apt-get install gcc) "
                       "or ziglang (pip install ziglang)")


def test_pip_is_asked_for_ziglang_only_when_no_compiler_works(monkeypatch):
    monkeypatch.delenv("CC", raising=False)
    monkeypatch.setattr(eyes_of_build._setuptools, "get_requires_for_build_wheel",
                        lambda config_settings=None: ["wheel-of-setuptools"])
    monkeypatch.setattr(eyes_of_build._setuptools, "get_requires_for_build_editable",
                        lambda config_settings=None: [])

    def no_compiler(**kwargs):
        raise core_library.BuildError("none")

    monkeypatch.setattr(core_library, "find_compiler", no_compiler)
    assert eyes_of_build.get_requires_for_build_wheel() == ["wheel-of-setuptools",
                                                            core_library.ZIGLANG_REQUIREMENT]
    assert eyes_of_build.get_requires_for_build_editable() == [core_library.ZIGLANG_REQUIREMENT]
    monkeypatch.setenv("CC", "tcc")  # the user's own choice: no zig instead, and one line
    with pytest.raises(SystemExit, match=r"^error: none$"):
        eyes_of_build.get_requires_for_build_editable()
    monkeypatch.delenv("CC")
    monkeypatch.setattr(core_library, "find_compiler", lambda **kwargs: "gcc")
    assert eyes_of_build.get_requires_for_build_wheel() == ["wheel-of-setuptools"]


def _make_variable(makefile: str, name: str) -> list[str]:
    match = re.search(rf"^{name} = ((?:.*\\\n)*.*)$", makefile, re.MULTILINE)
    assert match, name
    return match.group(1).replace("\\\n", " ").split()


def test_the_install_compiles_what_and_as_the_makefile_does():
    makefile = (core_library.FIRMWARE_DIR / "Makefile").read_text()
    assert _make_variable(makefile, "WARN") == [*core_library.WARN, "-Werror"]
    assert _make_variable(makefile, "FP") == list(core_library.FP)
    assert _make_variable(makefile, "CSTD") == list(core_library.CSTD)
    assert _make_variable(makefile, "INCLUDES") == list(core_library.INCLUDES)
    made = {*_make_variable(makefile, "CORE_SRC"), *_make_variable(makefile, "HOST_SRC")}
    assert {str(path.as_posix()) for path in core_library.sources()} == made
    gcc = core_library.Compiler(("gcc",), "gcc")
    assert "-fPIC" in core_library.flags(gcc, "linux")
    assert "-fPIC" not in core_library.flags(gcc, "win32")  # a warning there, and pointless
    zig = core_library.Compiler(("zig", "cc"), "zig cc")
    assert "-mcpu=baseline" in core_library.flags(zig)  # not this machine's CPU only


def test_the_build_and_the_loader_agree_on_the_library_and_its_package():
    for platform in PLATFORMS:
        assert core_library.library_name(platform) == library.library_name(platform)
    assert library.__package__ == core_library.PACKAGE
    assert library.LIBRARY_PATH.parent == Path(library.__file__).resolve().parent


def test_a_compiler_error_is_one_line_naming_the_compiler(tmp_path):
    if sys.platform == "win32":
        pytest.skip("the fake compiler is a shell script")
    fake = tmp_path / "fakecc"
    fake.write_text("#!/bin/sh\necho 'In file included from x.c:1:' >&2\n"
                    "echo 'core/src/flow.c:3:10: fatal error: stdint.h: No such file' >&2\n"
                    "exit 1\n")
    fake.chmod(0o755)
    output = tmp_path / "lib" / core_library.library_name()
    with pytest.raises(core_library.BuildError) as err:
        core_library.compile_library(core_library.Compiler((str(fake),), "fakecc"), output)
    assert str(err.value) == ("fakecc could not build the C core: core/src/flow.c:3:10: fatal "
                              "error: stdint.h: No such file")
    assert not output.exists()


def test_the_library_the_install_compiled_is_loaded_from_the_package(monkeypatch):
    monkeypatch.delenv(library.LIBRARY_ENV, raising=False)
    monkeypatch.setattr(library, "_loaded", {})
    assert library.LIBRARY_PATH.is_file(), "the install did not compile the C core"
    loaded = library.load()
    assert Path(loaded._name) == library.LIBRARY_PATH
    max_width, max_height, core_bytes, _dup = library.build_info(loaded)
    assert max_width >= 18 and max_height >= 18 and core_bytes > 0


def test_eyes_of_firmware_lib_names_another_build(tmp_path, monkeypatch):
    copy = tmp_path / library.library_name()
    shutil.copy2(library.LIBRARY_PATH, copy)
    monkeypatch.setattr(library, "_loaded", {})
    monkeypatch.setenv(library.LIBRARY_ENV, str(copy))
    assert Path(library.load()._name) == copy
    monkeypatch.setattr(library, "_loaded", {})
    monkeypatch.setenv(library.LIBRARY_ENV, str(tmp_path / "nowhere.so"))
    with pytest.raises(library.FirmwareUnavailableError, match=r"^EYES_OF_FIRMWARE_LIB names"):
        library.load()


def test_without_the_library_the_error_says_to_install_again(tmp_path, monkeypatch):
    monkeypatch.delenv(library.LIBRARY_ENV, raising=False)
    monkeypatch.setattr(library, "_loaded", {})
    monkeypatch.setattr(library, "LIBRARY_PATH", tmp_path / library.library_name())
    with pytest.raises(library.FirmwareUnavailableError) as err:
        library.load()
    assert "\n" not in str(err.value)
    assert "is missing): install the project again, which compiles it" in str(err.value)


def test_a_real_build_with_the_compiler_found_here_loads(tmp_path):
    try:
        compiler = core_library.find_compiler()
    except core_library.BuildError as exc:
        pytest.skip(str(exc))  # no compiler in this environment (the CI run without one)
    output = tmp_path / core_library.library_name()
    core_library.compile_library(compiler, output)
    built = ctypes.CDLL(str(output))
    built.host_instance_size.restype = ctypes.c_size_t
    assert built.host_instance_size() == library.load().host_instance_size()


@pytest.mark.slow
def test_a_wheel_built_from_the_source_archive_holds_the_library(tmp_path):
    """The source archive made by the backend carries the C sources and the backend; pip
    builds a wheel from it (in its isolated environment, with ziglang where there is no
    compiler) and the wheel holds the library in the package, tagged for this platform."""
    made = subprocess.run(
        [sys.executable, "-c", f"import eyes_of_build; print(eyes_of_build.build_sdist("
                               f"{str(tmp_path)!r}))"],
        cwd=ROOT, env={**_env(), "PYTHONPATH": str(ROOT / "build_backend")},
        capture_output=True, text=True, check=False, timeout=300)
    assert made.returncode == 0, made.stderr[-2000:]
    archive = tmp_path / made.stdout.split()[-1]
    with tarfile.open(archive) as sdist:
        names = {name.split("/", 1)[1] for name in sdist.getnames() if "/" in name}
    for source in core_library.sources():
        assert f"firmware/{source.as_posix()}" in names
    assert "build_backend/eyes_of_build/core_library.py" in names
    assert not [name for name in names if library.library_name() in name]
    wheels = tmp_path / "wheels"
    built = subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "--disable-pip-version-check", "-q",
         "-w", str(wheels), str(archive)],
        env=_env(), capture_output=True, text=True, check=False, timeout=900)
    assert built.returncode == 0, built.stderr[-2000:]
    (wheel,) = wheels.glob("*.whl")
    assert re.fullmatch(r"eyes_of_gui-[\d.]+-py3-none-\w+\.whl", wheel.name)
    inside = f"{core_library.PACKAGE.replace('.', '/')}/{library.library_name()}"
    assert inside in zipfile.ZipFile(wheel).namelist()
