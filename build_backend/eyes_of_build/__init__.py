"""The project's build backend: setuptools' (``setuptools.build_meta``), plus the C core.

The core's host library is compiled by the ``build_core_library`` step (``commands``) during
``pip install .``, ``pip install -e .`` and ``pip wheel``. When no C compiler works here the
wheel and editable hooks also ask pip for ``ziglang`` (Zig's C compiler, from PyPI), which pip
installs into the isolated build environment before it builds. In ``pyproject.toml``:
``build-backend = "eyes_of_build"``, ``backend-path = ["build_backend"]``.
"""

from __future__ import annotations

from setuptools import build_meta as _setuptools
from setuptools.build_meta import (
    build_editable,
    build_sdist,
    build_wheel,
    get_requires_for_build_sdist,
    prepare_metadata_for_build_editable,
    prepare_metadata_for_build_wheel,
)

from eyes_of_build import core_library


def _core_requirements() -> list[str]:
    try:
        return core_library.build_requirements()
    except core_library.BuildError as exc:
        raise SystemExit(f"error: {exc}") from None  # pip shows this one line, no traceback


def get_requires_for_build_wheel(config_settings: dict | None = None) -> list[str]:
    """setuptools' requirements, and ``ziglang`` when no C compiler works here (looked at
    first, so that a failure is the only line of output)."""
    core = _core_requirements()
    return [*_setuptools.get_requires_for_build_wheel(config_settings), *core]


def get_requires_for_build_editable(config_settings: dict | None = None) -> list[str]:
    """As for a wheel: an editable install compiles the core too."""
    core = _core_requirements()
    return [*_setuptools.get_requires_for_build_editable(config_settings), *core]


__all__ = [
    "build_editable",
    "build_sdist",
    "build_wheel",
    "get_requires_for_build_editable",
    "get_requires_for_build_sdist",
    "get_requires_for_build_wheel",
    "prepare_metadata_for_build_editable",
    "prepare_metadata_for_build_wheel",
]
