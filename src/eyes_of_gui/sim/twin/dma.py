"""DMA1 (RM0351 11): seven channels, their request mapping (CSELR) and transfer flags.

A peripheral's request reaches a channel only through CSELR's selection (RM0351 table 41: for
instance USART2_TX is channel 7 with C7S = 2), and only while that channel is enabled with
a count left. Each request moves one byte memory -> peripheral (DIR = 1) and decrements
CNDTR; at zero the channel sets TCIF. A memory address outside RAM and flash is a transfer
error: TEIF set and the channel disabled by hardware, as on the part. ISR/IFCR carry the
flags, the channel's line goes to the NVIC when an enabled flag is set. One thread.
"""

from __future__ import annotations

from collections.abc import Callable

from unicorn import UcError

from eyes_of_gui.sim.twin import stm32l476 as st
from eyes_of_gui.sim.twin.machine import Machine

CHANNELS = 7


class _Channel:
    def __init__(self, number: int) -> None:
        self.number = number
        self.ccr = 0
        self.cndtr = 0
        self.cpar = 0
        self.cmar = 0
        self.memory = 0  # the address of the next byte (CMAR plus what was moved)


class Dma:
    """DMA1 and the requests wired to it."""

    def __init__(self, machine: Machine) -> None:
        self.machine = machine
        self.channels = [_Channel(n) for n in range(1, CHANNELS + 1)]
        self.isr = 0
        self.cselr = 0
        self._sources: dict[str, Callable[[], bool]] = {}
        self.transfers = 0
        self.errors = 0
        self._fail_next = False
        self._route()

    def fail_next_transfer(self) -> None:
        """Fault injection: the next transfer is a bus error (as a bad CMAR would give)."""
        self._fail_next = True

    def connect(self, request: str, ready: Callable[[], bool]) -> Callable[[], None]:
        """Wire a request line; returns what the peripheral calls when it requests."""
        self._sources[request] = ready
        return lambda: self._request(request)

    def _selected(self, channel: _Channel) -> str | None:
        selection = (self.cselr >> (4 * (channel.number - 1))) & 0xF
        return st.DMA1_REQUESTS.get((channel.number, selection))

    def _request(self, request: str) -> None:
        for channel in self._routes.get(request, ()):
            self._service(channel)

    def _route(self) -> None:
        """Which channels each request reaches, after a CSELR write."""
        self._routes: dict[str, list[_Channel]] = {}
        for channel in self.channels:
            request = self._selected(channel)
            if request is not None:
                self._routes.setdefault(request, []).append(channel)

    def _service(self, channel: _Channel) -> None:
        request = self._selected(channel)
        ready = self._sources.get(request) if request else None
        while (ready is not None and channel.ccr & st.DMA_CCR_EN and channel.cndtr
               and ready()):
            if not self._move(channel):
                return

    def _move(self, channel: _Channel) -> bool:
        machine = self.machine
        shift = 4 * (channel.number - 1)
        if not channel.ccr & st.DMA_CCR_DIR:
            return False  # peripheral -> memory: no request of this port uses it
        try:
            if self._fail_next:
                self._fail_next = False
                raise UcError(0)
            byte = machine.uc.mem_read(channel.memory, 1)[0]
        except UcError:
            self.isr |= (st.DMA_ISR_TEIF | st.DMA_ISR_GIF) << shift
            channel.ccr &= ~st.DMA_CCR_EN
            self.errors += 1
            self._update_line(channel)
            return False
        channel.cndtr -= 1
        if channel.ccr & st.DMA_CCR_MINC:
            channel.memory += 1
        self.transfers += 1
        if channel.cndtr == 0:
            self.isr |= (st.DMA_ISR_TCIF | st.DMA_ISR_GIF) << shift
            self._update_line(channel)
        machine.io_write(channel.cpar, byte)
        return True

    def _update_line(self, channel: _Channel) -> None:
        flags = (self.isr >> (4 * (channel.number - 1))) & 0xF
        enabled = ((st.DMA_ISR_TCIF if channel.ccr & st.DMA_CCR_TCIE else 0)
                   | (st.DMA_ISR_HTIF if channel.ccr & st.DMA_CCR_HTIE else 0)
                   | (st.DMA_ISR_TEIF if channel.ccr & st.DMA_CCR_TEIE else 0))
        self.machine.nvic.set_line(st.IRQ_DMA1_CHANNEL1 + channel.number - 1,
                                   bool(flags & enabled))

    # ---------------------------------------------------------------- registers

    def _channel_at(self, offset: int) -> tuple[_Channel, int] | None:
        if not 0x08 <= offset < 0x08 + CHANNELS * st.DMA_CHANNEL_STRIDE:
            return None
        index, register = divmod(offset - 0x08, st.DMA_CHANNEL_STRIDE)
        return self.channels[index], register + 0x08

    def read(self, offset: int) -> int:
        if offset == st.DMA_ISR:
            self.machine.poll()
            return self.isr
        if offset == st.DMA_CSELR:
            return self.cselr
        found = self._channel_at(offset)
        if found is None:
            return 0
        channel, register = found
        return {st.DMA_CCR: channel.ccr, st.DMA_CNDTR: channel.cndtr, st.DMA_CPAR: channel.cpar,
                st.DMA_CMAR: channel.cmar}[register]

    def write(self, offset: int, value: int) -> None:
        self.machine.touch()
        if offset == st.DMA_IFCR:
            for channel in self.channels:
                shift = 4 * (channel.number - 1)
                clear = (value >> shift) & 0xF
                if clear & st.DMA_ISR_GIF:
                    clear = 0xF
                self.isr &= ~(clear << shift)
                self._update_line(channel)
            return
        if offset == st.DMA_CSELR:
            self.cselr = value
            self._route()
            return
        found = self._channel_at(offset)
        if found is None:
            return
        channel, register = found
        if register == st.DMA_CCR:
            enabling = value & st.DMA_CCR_EN and not channel.ccr & st.DMA_CCR_EN
            channel.ccr = value & 0x7FFF
            if enabling:
                channel.memory = channel.cmar
            self._update_line(channel)
            if channel.ccr & st.DMA_CCR_EN:
                self._service(channel)
        elif channel.ccr & st.DMA_CCR_EN:
            return  # CNDTR, CPAR and CMAR are read-only while the channel is enabled
        elif register == st.DMA_CNDTR:
            channel.cndtr = value & 0xFFFF
        elif register == st.DMA_CPAR:
            channel.cpar = value
        elif register == st.DMA_CMAR:
            channel.cmar = value
