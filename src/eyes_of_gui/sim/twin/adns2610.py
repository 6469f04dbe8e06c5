"""The ADNS-2610 on its two-wire serial port, bit by bit, with the datasheet's pixel grabber.

The serial port (ADNS-2610 datasheet, "Synchronous Serial Port"): SCK idles high and is driven
by the MCU; SDIO changes on SCK's falling edges and is sampled on its rising edges, MSB first.
A command is an address byte (bit 7 set: write) and a data byte. In a read the MCU releases
SDIO after the address's last bit; the sensor drives the data from the next falling edge on
and holds D0 until the falling edge that starts the next command. Checked, each violation
counted by name in ``violations``:

- ``tSWW`` / ``tSWR``: 100 us from the last SCK rising edge of a write to the first rising
  edge of the next write / read;
- ``tSRW/tSRR``: 250 ns from the last rising edge of a read to the next command's first
  falling edge;
- ``tSRAD``: 100 us from the address's last rising edge to the first data falling edge;
- ``SDIO contention``: the MCU drives SDIO while the sensor does (after the address of a read,
  or while the sensor still holds D0);
- ``power-up``: a command started less than ``POWER_UP_S`` after power-on (it is ignored).

Registers: Configuration 0x00 (bit 0 forced awake, bit 7 reset: back to defaults and the
power-up time again), Status 0x01 (product id 0 in bits 7-5, bit 0 awake), SQUAL 0x04,
Maximum_Pixel 0x05, Minimum_Pixel 0x06, Pixel_Sum 0x07, Pixel_Data 0x08. The pixel grabber:
writing Pixel_Data starts a dump at pixel 0; the sensor captures one pixel per frame (1500
frames/s), from the first frame that starts after the grabber was armed by the last access
to Pixel_Data (a write, or a read's address: read or not, it arms again); a read returns
the captured pixel with Data_Valid (bit 6) and, for pixel 0, Start-of-Frame (bit 7), or
without Data_Valid if no frame has captured it yet. Pixels come from ``PixelSource``: the
project's scene through the camera and the sensor electronics (``sim/sensor.py``).

SCK is held high by the sensor's input until the MCU drives it. An unplugged sensor is simply
absent: its SDIO reads what the pull-up gives (0xFF). One thread.
"""

from __future__ import annotations

from collections import Counter
from typing import Protocol

from eyes_of_gui.sim.twin.gpio import GpioPort
from eyes_of_gui.sim.twin.machine import CLOCK_HZ, NS_PER_TICK, Machine

FRAME_RATE_HZ = 1500
FRAME_TICKS = CLOCK_HZ // FRAME_RATE_HZ
T_SWW_TICKS = T_SWR_TICKS = T_SRAD_TICKS = 100 * CLOCK_HZ // 1_000_000
T_SRW_TICKS = 250 * CLOCK_HZ // 1_000_000_000
POWER_UP_S = 0.0031
"""Power-up to a usable serial port (the datasheet's power-up timing, 3.1 ms)."""
POWER_UP_TICKS = int(POWER_UP_S * CLOCK_HZ)

REG_CONFIGURATION, REG_STATUS, REG_SQUAL = 0x00, 0x01, 0x04
REG_MAXIMUM_PIXEL, REG_MINIMUM_PIXEL, REG_PIXEL_SUM, REG_PIXEL_DATA = 0x05, 0x06, 0x07, 0x08
CONFIG_RESET, CONFIG_FORCE_AWAKE = 0x80, 0x01
PIXEL_SOF, PIXEL_VALID = 0x80, 0x40


class PixelFeed(Protocol):
    """Where a sensor's pixels come from."""

    pixel_count: int

    def pixel(self, side: int, index: int, t_ns: int) -> int: ...
    def registers(self, side: int, t_ns: int) -> tuple[int, int, int, int]: ...
    """SQUAL, Maximum_Pixel, Minimum_Pixel, Pixel_Sum of the latest frame."""


class Adns2610:
    """One sensor wired to an SCK pin and an SDIO pin."""

    def __init__(self, machine: Machine, side: int, sck: tuple[GpioPort, int],
                 sdio: tuple[GpioPort, int], feed: PixelFeed) -> None:
        self.machine = machine
        self.side = side
        self.sck_port, self.sck_pin = sck
        self.sdio_port, self.sdio_pin = sdio
        self.feed = feed
        self.violations: Counter[str] = Counter()
        self.configuration = 0
        self._powered_at = 0
        self._phase = "address"
        self._bits = 0
        self._count = 0
        self._address = 0
        self._ignoring = False
        self._last_write_end: int | None = None
        self._last_read_end: int | None = None
        self._address_end = 0
        self._out = 0
        self._driving = False
        self._holding_d0 = False
        self._dump_index: int | None = None
        self._armed_at = 0
        self._grab = 0
        self.reads = 0
        self.invalid_pixel_reads = 0
        self.pixel_reads = 0
        # SCK idles high: the sensor's input holds it up until the MCU drives the pin
        self.sck_port.drive(self.sck_pin, 1)
        self.sck_port.watch(self.sck_pin, self._sck)

    def unplug(self) -> None:
        """Taken off the board: SCK edges go nowhere, SDIO is left to the pull-up."""
        self.sck_port.unwatch(self.sck_pin, self._sck)
        self.sck_port.drive(self.sck_pin, None)
        self._drive(None)

    # ---------------------------------------------------------------- the wire

    def _sdio_in(self) -> int:
        return self.sdio_port.level(self.sdio_pin)

    def _drive(self, level: int | None) -> None:
        self._driving = level is not None
        self.sdio_port.drive(self.sdio_pin, level)

    def _check_contention(self) -> None:
        if self._driving and self.sdio_port.mcu_drives(self.sdio_pin):
            self.violations["SDIO contention"] += 1

    def _sck(self, level: int) -> None:
        now = self.machine.now
        if level == 0:
            self._falling(now)
        else:
            self._rising(now)

    def _falling(self, now: int) -> None:
        if self._holding_d0:
            self._check_contention()
            self._holding_d0 = False
            self._drive(None)
        if self._phase == "address" and self._count == 0:
            if self._last_read_end is not None and now - self._last_read_end < T_SRW_TICKS:
                self.violations["tSRW/tSRR"] += 1
            self._ignoring = now - self._powered_at < POWER_UP_TICKS
            if self._ignoring:
                self.violations["power-up"] += 1
        elif self._phase == "read":
            if self._count == 0:
                if now - self._address_end < T_SRAD_TICKS:
                    self.violations["tSRAD"] += 1
                self._out = self._register(self._address)
            self._check_contention()
            self._drive((self._out >> (7 - self._count)) & 1)
            self._check_contention()

    def _rising(self, now: int) -> None:
        if self._phase == "read":
            self._count += 1
            if self._count == 8:
                self._last_read_end = now
                self._phase = "address"
                self._count = 0
                self._holding_d0 = True
            return
        bit = self._sdio_in()
        if self._phase == "address" and self._count == 0 and self._last_write_end is not None:
            since = now - self._last_write_end
            if bit and since < T_SWW_TICKS:
                self.violations["tSWW"] += 1
            elif not bit and since < T_SWR_TICKS:
                self.violations["tSWR"] += 1
        self._bits = ((self._bits << 1) | bit) & 0xFF
        self._count += 1
        if self._count < 8:
            return
        self._count = 0
        if self._phase == "address":
            self._address = self._bits
            if self._address & 0x80:
                self._phase = "write"
            else:
                self._phase = "read"
                self._address_end = now
                if self._ignoring:
                    self._phase = "address"
                elif self._address == REG_PIXEL_DATA:
                    self._grab = self._grab_pixel(now)
        else:
            self._phase = "address"
            self._last_write_end = now
            if not self._ignoring:
                self._write(self._address & 0x7F, self._bits)

    # ---------------------------------------------------------------- registers

    def _write(self, address: int, value: int) -> None:
        if address == REG_CONFIGURATION:
            if value & CONFIG_RESET:
                self.configuration = 0
                self._dump_index = None
                self._powered_at = self.machine.now
            else:
                self.configuration = value & 0x7F
        elif address == REG_PIXEL_DATA:
            self._dump_index = 0
            self._armed_at = self.machine.now

    def _register(self, address: int) -> int:
        self.reads += 1
        t_ns = self.machine.t_ns
        if address == REG_CONFIGURATION:
            return self.configuration
        if address == REG_STATUS:
            return 0x01  # product id 0, awake
        if address in (REG_SQUAL, REG_MAXIMUM_PIXEL, REG_MINIMUM_PIXEL, REG_PIXEL_SUM):
            squal, maximum, minimum, total = self.feed.registers(self.side, t_ns)
            return {REG_SQUAL: squal, REG_MAXIMUM_PIXEL: maximum, REG_MINIMUM_PIXEL: minimum,
                    REG_PIXEL_SUM: total}[address]
        if address == REG_PIXEL_DATA:
            return self._grab
        return 0

    def _grab_pixel(self, now: int) -> int:
        """A Pixel_Data read, decided when its address has come in (and the grabber re-armed)."""
        self.pixel_reads += 1
        index = self._dump_index
        if index is None:
            self.invalid_pixel_reads += 1
            return 0
        # the first frame that starts after the grabber was armed captures the pixel
        frame = (self._armed_at - self._powered_at) // FRAME_TICKS + 1
        captured = self._powered_at + frame * FRAME_TICKS
        if captured > now:
            self.invalid_pixel_reads += 1
            self._armed_at = now
            return 0
        value = self.feed.pixel(self.side, index, int(captured * NS_PER_TICK)) & 0x3F
        flags = PIXEL_VALID | (PIXEL_SOF if index == 0 else 0)
        self._dump_index = (index + 1) % self.feed.pixel_count
        self._armed_at = now
        return flags | value
