"""The setuptools commands that put the C core's host library into the package.

``build_core_library`` compiles it (``core_library``) into the package that loads it
(``core_library.PACKAGE``): into the build folder for a wheel, into the source tree for an
editable install (as ``build_ext --inplace`` does: the editable install serves ``src/``).
``build`` runs it with its other steps, and ``bdist_wheel`` tags the wheel for this platform
(``py3-none-linux_x86_64``: a binary inside, no CPython ABI: the library is loaded with
``ctypes``). Registered in ``pyproject.toml``'s ``[tool.setuptools.cmdclass]``; run in pip's
build environment, in the build backend's process.
"""

from __future__ import annotations

from pathlib import Path

from setuptools import Command
from setuptools.command.bdist_wheel import bdist_wheel
from setuptools.command.build import build
from setuptools.errors import CompileError

from eyes_of_build import core_library
from eyes_of_build.core_library import PACKAGE


class BuildCoreLibrary(Command):
    """Compile the C core's host library into ``PACKAGE``, the package that loads it."""

    description = "compile the C firmware core's host library into the package"
    user_options: list[tuple[str, str | None, str]] = []  # noqa: RUF012 (distutils' protocol)

    def initialize_options(self) -> None:
        self.build_lib: str | None = None
        self.editable_mode = False

    def finalize_options(self) -> None:
        self.set_undefined_options("build", ("build_lib", "build_lib"))

    def _relative_target(self) -> Path:
        return Path(*PACKAGE.split("."), core_library.library_name())

    def _built_path(self) -> Path:
        return Path(self.build_lib or "build/lib") / self._relative_target()

    def _source_tree_path(self) -> Path:
        build_py = self.get_finalized_command("build_py")
        return Path(build_py.get_package_dir(PACKAGE), core_library.library_name())

    def run(self) -> None:
        target = self._source_tree_path() if self.editable_mode else self._built_path()
        try:
            compiler = core_library.find_compiler()
            core_library.compile_library(compiler, target.resolve())
        except core_library.BuildError as exc:
            raise CompileError(str(exc)) from None
        self.announce(f"built the C core's host library {target} with {compiler.name}", level=2)

    def get_outputs(self) -> list[str]:
        return [] if self.editable_mode else [str(self._built_path())]

    def get_output_mapping(self) -> dict[str, str]:
        if not self.editable_mode:
            return {}
        return {str(self._built_path()): str(self._source_tree_path())}

    def get_source_files(self) -> list[str]:
        firmware = core_library.FIRMWARE_DIR.relative_to(core_library.PROJECT_DIR)
        return [str(firmware / source) for source in core_library.sources()]


class Build(build):
    """setuptools' ``build``, with the host library among its steps."""

    sub_commands = [*build.sub_commands, ("build_core_library", None)]  # noqa: RUF012


class PlatformWheel(bdist_wheel):
    """A wheel for this platform and any Python 3: it holds a shared library, no extension."""

    def finalize_options(self) -> None:
        # The distribution has no extension modules to say so itself: then setuptools would
        # build into the pure-Python folder and file the whole package under .data/purelib.
        self.distribution.has_ext_modules = lambda: True
        super().finalize_options()

    def get_tag(self) -> tuple[str, str, str]:
        return "py3", "none", super().get_tag()[2]
