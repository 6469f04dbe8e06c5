"""Wall-clock pacing: a profile the machine can't keep up with falls behind, one bounded step
per call, instead of each call running longer than the last."""

from __future__ import annotations

import pytest

from eyes_of_gui.sim import pacing
from eyes_of_gui.sim.config import EmulatorConfig


class FakeWallClock:
    """A wall clock the test moves by hand (``now_ns``), given to the device it paces."""

    def __init__(self) -> None:
        self.now_ns = 1_000_000_000

    def __call__(self) -> int:
        return self.now_ns

    def device(self, query: str) -> pacing.WallClockDevice:
        return pacing.WallClockDevice(EmulatorConfig.from_query(query), wall_clock_ns=self)


@pytest.fixture
def wall():
    return FakeWallClock()


def test_keeps_up_with_the_wall_clock_when_it_can(wall):
    device = wall.device("seed=1&timing=paper")
    start_ns = device.emulator.t_ns
    wall.now_ns += 50_000_000
    device.sync()
    assert device.emulator.t_ns - start_ns == 50_000_000
    assert device.slip_s == 0.0


def test_a_long_stall_costs_one_bounded_step_and_is_counted_as_slip(wall):
    device = wall.device("seed=1&timing=paper")
    start_ns = device.emulator.t_ns
    wall.now_ns += 10_000_000_000
    device.sync()
    assert device.emulator.t_ns - start_ns == pacing.MAX_CATCH_UP_NS
    assert device.slip_s == pytest.approx(10.0 - pacing.MAX_CATCH_UP_NS / 1e9)
    wall.now_ns += 20_000_000
    device.sync()
    assert device.emulator.t_ns - start_ns == pacing.MAX_CATCH_UP_NS + 20_000_000


def test_unplug_counts_device_time_not_slipped_wall_time(wall):
    device = wall.device("seed=1&timing=paper&unplug_after=0.25")
    start_ns = device.emulator.t_ns
    wall.now_ns += 10_000_000_000
    device.sync()  # 0.1 device s, although 10 wall s went by
    wall.now_ns += 100_000_000
    device.sync()  # 0.2 device s
    wall.now_ns += 100_000_000
    with pytest.raises(pacing.UnpluggedError):
        device.sync()  # 0.3 device s: past 0.25
    assert device.emulator.t_ns - start_ns == 300_000_000
