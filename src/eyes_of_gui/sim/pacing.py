"""Running the clock-injected emulator against the wall clock, for real-time hosts.

A ``WallClockDevice`` maps wall time to device time (``speed`` device seconds per wall second),
catches the emulator up whenever it is asked for bytes, says how long to wait for the next one,
kills a sensor after ``dead_after`` and pulls the cable after ``unplug_after`` device seconds
(both counted from opening). ``speed=max`` (infinite) drives the device as fast as the host
consumes: when nothing is left to read, device time jumps to the next output. The wall clock
is ``time.monotonic_ns`` unless another is given. Used by the ``emulator://`` transport and by
the pty and TCP servers; it belongs to one thread at a time (callers lock).
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable

from eyes_of_gui.sim.config import EmulatorConfig
from eyes_of_gui.sim.core import NS_PER_S, Emulator, build_platform

logger = logging.getLogger(__name__)

BOOT_BEFORE_OPEN_NS = 1_000_250_000
"""The device has been running this long when the host attaches (in the middle of a frame)."""

MAX_CATCH_UP_NS = 100_000_000
"""At most this much device time is run per call: a profile the machine can't run in real time
(say 1000 frames/s on a loaded core) then falls behind the wall clock smoothly instead of each
call taking longer than the last, so a host's reader stays responsive and can be stopped."""


class UnpluggedError(Exception):
    """The emulated cable has been pulled."""


class WallClockDevice:
    """An ``Emulator`` that keeps up with the wall clock."""

    def __init__(self, config: EmulatorConfig, *, boot_ns: int = BOOT_BEFORE_OPEN_NS,
                 wall_clock_ns: Callable[[], int] = time.monotonic_ns) -> None:
        self.config = config
        self.emulator: Emulator = build_platform(config)
        self.emulator.advance_to(boot_ns)
        self.emulator.read()
        self._wall_clock_ns = wall_clock_ns
        self._device_origin_ns = self.emulator.t_ns
        self._wall_origin_ns = wall_clock_ns()
        self._slip_ns = 0
        self._sensors_dead = False
        self.unplugged = False

    @property
    def as_fast_as_possible(self) -> bool:
        return math.isinf(self.config.speed)

    def device_now_ns(self) -> int:
        """Device time that corresponds to the wall clock now."""
        if self.as_fast_as_possible:
            return self.emulator.t_ns
        elapsed = self._wall_clock_ns() - self._wall_origin_ns
        return self._device_origin_ns + round(elapsed * self.config.speed) - self._slip_ns

    @property
    def slip_s(self) -> float:
        """Device seconds lost to the wall clock because the machine couldn't keep up."""
        return self._slip_ns / NS_PER_S

    def sync(self) -> Emulator:
        """Advance to the wall clock; ``UnpluggedError`` once the cable is (or was) pulled."""
        if self.unplugged:
            raise UnpluggedError
        emulator = self.emulator
        target_ns = self.device_now_ns()
        if target_ns - emulator.t_ns > MAX_CATCH_UP_NS:
            self._slip_ns += target_ns - emulator.t_ns - MAX_CATCH_UP_NS
            target_ns = emulator.t_ns + MAX_CATCH_UP_NS
        emulator.advance_to(max(emulator.t_ns, target_ns))
        faults = self.config.faults
        if (faults.dead_sensor is not None and not self._sensors_dead
                and emulator.t_ns - self._device_origin_ns >= faults.dead_after_s * NS_PER_S):
            self._sensors_dead = True
            for side in faults.dead_sides:
                emulator.fail_sensor(side)
            logger.info("emulator %s sensor dead after %.3f device seconds", faults.dead_sensor,
                        (emulator.t_ns - self._device_origin_ns) / NS_PER_S)
        unplug = faults.unplug_after_s
        if unplug is not None and emulator.t_ns - self._device_origin_ns >= unplug * NS_PER_S:
            self.unplugged = True
            logger.info("emulator cable pulled after %.3f device seconds", unplug)
            raise UnpluggedError
        return emulator

    def read(self, max_bytes: int | None = None) -> bytes:
        """Bytes received by the host by now; at ``speed=max`` the device runs until some are."""
        emulator = self.sync()
        if self.as_fast_as_possible and emulator.in_waiting == 0:
            emulator.run_until_output()
            self.sync()
        return emulator.read(max_bytes)

    def in_waiting(self) -> int:
        emulator = self.sync()
        if self.as_fast_as_possible and emulator.in_waiting == 0:
            emulator.run_until_output()
        return emulator.in_waiting

    def write(self, data: bytes) -> int:
        return self.sync().write(data)

    def wait_s(self) -> float:
        """Wall seconds until the host will have its next byte (0 at ``speed=max``)."""
        if self.as_fast_as_possible:
            return 0.0
        emulator = self.emulator
        return max(0.0, (emulator.next_output_ns() - emulator.t_ns) / NS_PER_S / self.config.speed)
