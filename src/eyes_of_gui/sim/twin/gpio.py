"""GPIO ports (RM0351 8.4): mode, pull, output data, BSRR/BRR, alternate functions, pins.

A pin the MCU drives (output mode) shows ODR; otherwise what a part on the board drives
(``drive``), else its pull-up or pull-down, else it floats (read as 0). Parts watch pins with
``watch(pin, callback(level))``: called on every change of the level seen on the pin, at the
machine's current time. Both sides driving one pin at once is a bus fight, counted by the part
that cares (``mcu_drives``). One thread.
"""

from __future__ import annotations

from collections.abc import Callable

from eyes_of_gui.sim.twin import stm32l476 as st
from eyes_of_gui.sim.twin.machine import Machine


class GpioPort:
    """One port, 16 pins."""

    def __init__(self, machine: Machine, name: str) -> None:
        self.machine = machine
        self.name = name
        reset = st.GPIO_RESET[name]
        self.moder = reset[st.GPIO_MODER]
        self.pupdr = reset[st.GPIO_PUPDR]
        self.regs = {st.GPIO_OTYPER: 0, st.GPIO_OSPEEDR: reset[st.GPIO_OSPEEDR],
                     st.GPIO_AFRL: 0, st.GPIO_AFRH: 0}
        self.odr = 0
        self.external: dict[int, int] = {}
        """Pin -> level a part on the board drives it to."""
        self._watchers: dict[int, list[Callable[[int], None]]] = {}
        self._levels = self._compute_levels()

    # ---------------------------------------------------------------- pins

    def mode(self, pin: int) -> int:
        return (self.moder >> (2 * pin)) & 3

    def alternate(self, pin: int) -> int:
        register = self.regs[st.GPIO_AFRL if pin < 8 else st.GPIO_AFRH]
        return (register >> (4 * (pin % 8))) & 0xF

    def mcu_drives(self, pin: int) -> bool:
        return self.mode(pin) == st.GPIO_MODE_OUTPUT

    def _level(self, pin: int) -> int:
        if self.mode(pin) == st.GPIO_MODE_OUTPUT:
            return (self.odr >> pin) & 1
        if pin in self.external:
            return self.external[pin]
        pull = (self.pupdr >> (2 * pin)) & 3
        return 1 if pull == 1 else 0

    def _compute_levels(self) -> int:
        return sum(self._level(pin) << pin for pin in range(16))

    def level(self, pin: int) -> int:
        return (self._levels >> pin) & 1

    def watch(self, pin: int, callback: Callable[[int], None]) -> None:
        self._watchers.setdefault(pin, []).append(callback)

    def unwatch(self, pin: int, callback: Callable[[int], None]) -> None:
        self._watchers.get(pin, []).remove(callback)

    def drive(self, pin: int, level: int | None) -> None:
        """A part drives ``pin`` to ``level`` (None: releases it)."""
        if level is None:
            self.external.pop(pin, None)
        else:
            self.external[pin] = level
        self._update(1 << pin)

    def _update(self, pins: int = 0xFFFF) -> None:
        """Recompute the levels of ``pins`` (a mask) and tell the watchers of those changed."""
        old = self._levels
        new = old
        rest = pins
        while rest:
            bit = rest & -rest
            rest ^= bit
            pin = bit.bit_length() - 1
            new = (new & ~bit) | (self._level(pin) << pin)
        if new == old:
            return
        self._levels = new
        changed = old ^ new
        watchers = self._watchers
        while changed:
            bit = changed & -changed
            changed ^= bit
            callbacks = watchers.get(bit.bit_length() - 1)
            if callbacks:
                level = 1 if new & bit else 0
                for callback in callbacks:
                    callback(level)

    # ---------------------------------------------------------------- registers

    def read(self, offset: int) -> int:
        if offset == st.GPIO_IDR:
            self.machine.touch()
            return self._levels
        if offset == st.GPIO_ODR:
            return self.odr
        if offset == st.GPIO_MODER:
            return self.moder
        if offset == st.GPIO_PUPDR:
            return self.pupdr
        return self.regs.get(offset, 0)

    def write(self, offset: int, value: int) -> None:
        if offset == st.GPIO_BSRR:
            odr = (self.odr | (value & 0xFFFF)) & ~(value >> 16)
            changed = odr ^ self.odr
            self.odr = odr
        elif offset == st.GPIO_BRR:
            odr = self.odr & ~value & 0xFFFF
            changed = odr ^ self.odr
            self.odr = odr
        elif offset == st.GPIO_ODR:
            changed = (value & 0xFFFF) ^ self.odr
            self.odr = value & 0xFFFF
        elif offset == st.GPIO_MODER:
            changed = _pins_of_pairs(value ^ self.moder)
            self.moder = value
        elif offset == st.GPIO_PUPDR:
            changed = _pins_of_pairs(value ^ self.pupdr)
            self.pupdr = value
        else:
            self.regs[offset] = value
            return
        if changed:
            self.machine.touch()
            self._update(changed)


def _pins_of_pairs(bits: int) -> int:
    """The pins whose 2-bit field in a MODER/PUPDR-like word has a bit set in ``bits``."""
    return sum(1 << pin for pin in range(16) if bits >> (2 * pin) & 3)
