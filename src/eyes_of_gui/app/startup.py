"""Which device the app opens at start, and why (no Qt; called once on the GUI thread).

An explicit ``--port`` wins, then ``--emulator``; otherwise a plugged-in board that looks like the
platform (ST-Link VID 0x0483), preferring the one used last time; otherwise the built-in
emulator, and the window says so.
"""

from __future__ import annotations

from dataclasses import dataclass

from eyes_of_gui.protocol.ports import PortInfo
from eyes_of_gui.sim.config import DEFAULT_TIMING, emulator_url

DEMO_SCENE = "walker"
"""The scene the app's emulator looks at unless told otherwise: one that moves, so the demo
shows flow at once (the emulator's own default is ``sim.config.DEFAULT_SCENE``)."""


@dataclass(frozen=True)
class StartTarget:
    """The URL to open, a sentence saying why, and whether it is the emulator."""

    url: str
    reason: str
    emulator: bool
    fallback: bool = False
    """True when the emulator was chosen because no hardware was found."""


def choose_start_target(
    *,
    port: str | None,
    emulator: bool,
    scene: str | None,
    timing: str | None,
    remembered_url: str | None,
    ports: list[PortInfo],
) -> StartTarget:
    scene = scene or DEMO_SCENE
    timing = timing or DEFAULT_TIMING
    if port:
        is_emulator = port.startswith("emulator://")
        return StartTarget(port, f"opening {port} as asked", is_emulator)
    if emulator:
        url = emulator_url(scene, timing)
        return StartTarget(url, f"emulator as asked ({scene}, {timing} timing)", True)
    likely = [p for p in ports if p.likely_platform]
    if likely:
        chosen = next((p for p in likely if p.device == remembered_url), likely[0])
        return StartTarget(chosen.device, f"found the platform on {chosen.label()}", False)
    url = emulator_url(scene, timing)
    return StartTarget(
        url, f"no platform found: running the built-in emulator ({scene}, {timing} timing)",
        True, fallback=True,
    )
