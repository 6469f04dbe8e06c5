"""Compile the C firmware core's host library: find a C compiler, run it, say what is missing.

The library is the core (``firmware/core/src/*.c``) and its host port
(``firmware/port/host/*.c``) as one plain shared library that the emulator loads with
``ctypes`` (not a CPython extension): ``libeyes_host.so`` on Linux, ``libeyes_host.dylib`` on
macOS, ``eyes_host.dll`` on Windows. The compiler is the first of these that builds a small
shared library here: ``$CC`` when it is set (then only it); else ``cc``, ``gcc``, ``clang``
(on Windows only MinGW's ``gcc``: the core's headers mark no exports, which only MinGW-style
linkers then export all of), a ``zig`` on ``PATH``, and last ``python -m ziglang cc``, the
Zig toolchain that installs from PyPI (``ziglang``), which the build backend asks pip for when
none of the others is here. Flags are ``firmware/Makefile``'s, without ``-Werror``: the
developers' ``make`` keeps warnings as errors, an install must not fail on a newer compiler's
new warning. Imports nothing outside the standard library (it runs in pip's build environment).
"""

from __future__ import annotations

import importlib.util
import os
import shlex
import shutil
import subprocess
import sys
import tempfile
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

PROJECT_DIR = Path(__file__).resolve().parents[2]
FIRMWARE_DIR = PROJECT_DIR / "firmware"
PACKAGE = "eyes_of_gui.sim.device"
"""The package the library is installed in: its ``library`` module loads it from its folder."""
ZIGLANG_REQUIREMENT = "ziglang>=0.17"
"""What the build backend adds to the build requirements when no other compiler is here."""

CSTD = ("-std=c99",)
WARN = ("-Wall", "-Wextra", "-Wconversion", "-Wsign-conversion", "-Wshadow",
        "-Wstrict-prototypes", "-Wmissing-prototypes", "-Wcast-align", "-Wvla")
FP = ("-ffp-contract=off", "-fno-fast-math")
"""No fused multiply-add: the float arithmetic rounds as Python's does (bit-exact tests)."""
INCLUDES = ("-Icore/include", "-Icore/src", "-Iport/host")
OPTIMIZE = ("-O2",)
BUILD_TIMEOUT_S = 600
PROBE_SOURCE = ('#include <stdint.h>\n#include <string.h>\n'
                'uint32_t eyes_probe(const char *text);\n'
                'uint32_t eyes_probe(const char *text) { return (uint32_t)strlen(text); }\n')
NO_COMPILER = ("the C core needs a C compiler and none works here (tried {tried}): install "
               "gcc (Debian/Ubuntu: sudo apt-get install gcc) or ziglang (pip install ziglang)")


class BuildError(Exception):
    """The core could not be built; the message says in one line what is missing and how to
    get it."""


@dataclass(frozen=True)
class Compiler:
    """A C compiler as a command line (``("gcc",)``, ``(python, "-m", "ziglang", "cc")``) and
    the name messages give it."""

    command: tuple[str, ...]
    name: str

    @property
    def is_zig(self) -> bool:
        return "zig" in self.name


def library_name(platform: str = sys.platform) -> str:
    """The host library's file name on ``platform`` (a ``sys.platform`` value)."""
    if platform == "win32":
        return "eyes_host.dll"
    if platform == "darwin":
        return "libeyes_host.dylib"
    return "libeyes_host.so"


def sources(firmware_dir: Path = FIRMWARE_DIR) -> list[Path]:
    """The core's sources and the host port's, relative to ``firmware_dir``."""
    return [path.relative_to(firmware_dir)
            for folder in ("core/src", "port/host")
            for path in sorted((firmware_dir / folder).glob("*.c"))]


def flags(compiler: Compiler, platform: str = sys.platform) -> list[str]:
    """Everything but the sources and the output: the Makefile's, as a shared library."""
    position_independent = [] if platform == "win32" else ["-fPIC"]
    portable = ["-mcpu=baseline"] if compiler.is_zig else []  # zig's default is this CPU's
    return [*CSTD, *WARN, *FP, *INCLUDES, *OPTIMIZE, *portable, *position_independent, "-shared"]


def candidates(env: Mapping[str, str] = os.environ,
               which: Callable[[str], str | None] = shutil.which,
               ziglang_installed: bool | None = None,
               platform: str = sys.platform) -> list[Compiler]:
    """The compilers to try, in order (see the module docstring); ``ziglang_installed`` None
    looks whether the ``ziglang`` module is importable."""
    chosen = env.get("CC", "").strip()
    if chosen:
        return [Compiler(tuple(shlex.split(chosen, posix=platform != "win32")), f"CC={chosen}")]
    names = ("gcc", "zig") if platform == "win32" else ("cc", "gcc", "clang", "zig")
    found: list[Compiler] = []
    for name in names:
        path = which(name)
        if path is not None:
            found.append(Compiler((path, "cc") if name == "zig" else (path,),
                                  f"zig cc ({path})" if name == "zig" else f"{name} ({path})"))
    if ziglang_installed is None:
        ziglang_installed = importlib.util.find_spec("ziglang") is not None
    if ziglang_installed:
        found.append(Compiler((sys.executable, "-m", "ziglang", "cc"),
                              "zig cc (ziglang from PyPI)"))
    return found


def _run(command: Sequence[str], cwd: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run(list(command), cwd=cwd, capture_output=True, text=True,
                          timeout=BUILD_TIMEOUT_S, check=False)


def works(compiler: Compiler, platform: str = sys.platform) -> bool:
    """Whether ``compiler`` builds a small shared library with the headers the core uses."""
    with tempfile.TemporaryDirectory(prefix="eyes-of-probe-") as scratch:
        folder = Path(scratch)
        (folder / "probe.c").write_text(PROBE_SOURCE)
        command = [*compiler.command, *flags(compiler, platform), "-o",
                   library_name(platform), "probe.c"]
        try:
            result = _run(command, folder)
        except (OSError, subprocess.TimeoutExpired):
            return False
        return result.returncode == 0 and (folder / library_name(platform)).is_file()


def find_compiler(*, with_ziglang: bool = True, env: Mapping[str, str] = os.environ,
                  which: Callable[[str], str | None] = shutil.which,
                  probe: Callable[[Compiler], bool] = works) -> Compiler:
    """The first candidate that works; ``BuildError`` in one line when none does
    (``with_ziglang`` False: PyPI's zig is not considered, as before pip installed it)."""
    tried = candidates(env, which, None if with_ziglang else False)
    for compiler in tried:
        if probe(compiler):
            return compiler
    if env.get("CC", "").strip():
        raise BuildError(f"the C core is to be built with CC={env['CC']}, which does not "
                         "compile a C file here: install it, or unset CC to let the build "
                         "find gcc, clang or zig")
    names = ", ".join(compiler.name for compiler in tried) or "cc, gcc, clang, zig, ziglang"
    raise BuildError(NO_COMPILER.format(tried=names))


def build_requirements() -> list[str]:
    """What the build needs from PyPI for the core: ziglang when no compiler works here;
    ``BuildError`` at once when ``$CC`` names one that does not work (no zig instead of it)."""
    try:
        find_compiler()
    except BuildError:
        if os.environ.get("CC", "").strip():
            raise
        return [ZIGLANG_REQUIREMENT]
    return []


def first_error(output: str) -> str:
    """The compiler's first error line, or its last line of output."""
    lines = [line.strip() for line in output.splitlines() if line.strip()]
    errors = [line for line in lines if "error" in line.lower()]
    return (errors or lines or ["no output"])[0]


def compile_library(compiler: Compiler, output: Path, firmware_dir: Path = FIRMWARE_DIR,
                    platform: str = sys.platform) -> None:
    """Build the host library at ``output`` (replaced whole, never left half-written);
    ``BuildError`` in one line when the compiler fails."""
    with tempfile.TemporaryDirectory(prefix="eyes-of-core-") as scratch:
        built = Path(scratch) / library_name(platform)
        command = [*compiler.command, *flags(compiler, platform), "-o", str(built),
                   *map(str, sources(firmware_dir))]
        try:
            result = _run(command, firmware_dir)
        except (OSError, subprocess.TimeoutExpired) as exc:
            raise BuildError(f"{compiler.name} could not build the C core: {exc}") from None
        if result.returncode != 0 or not built.is_file():
            raise BuildError(f"{compiler.name} could not build the C core: "
                             f"{first_error(result.stderr + result.stdout)}")
        output.parent.mkdir(parents=True, exist_ok=True)
        staged = output.with_name(f".{output.name}.{os.getpid()}.tmp")
        shutil.copy2(built, staged)
        staged.replace(output)
