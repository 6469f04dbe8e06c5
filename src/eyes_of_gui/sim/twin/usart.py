"""USART1/2 without FIFO (RM0351 40): a one-byte data register each way, at the BRR's rate.

Transmit: TDR -> shift register; TXE while TDR is free, TC once the last byte's stop bit is
out; each byte reaches ``sink(byte, tick)`` when its stop bit ends (10 bit times of 8N1).
With CR3.DMAT a free TDR is a DMA request (``dma_request``). Receive: ``receive(data)``
queues bytes on the line, one every 10 bit times; a byte arriving while RXNE is still set is
lost and sets ORE (counted in ``overruns``), RDR keeping the older byte; reading RDR clears
RXNE, ICR.ORECF clears ORE. The interrupt line (RXNE or ORE with RXNEIE, TXE with TXEIE, TC
with TCIE) goes to the NVIC. Nothing moves unless UE and TE/RE are set. One thread.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable

from eyes_of_gui.sim.twin import stm32l476 as st
from eyes_of_gui.sim.twin.clocks import Rcc
from eyes_of_gui.sim.twin.machine import CLOCK_HZ, Machine

BITS_PER_BYTE = 10


class Usart:
    """One USART and its TX and RX pins' other end."""

    def __init__(self, machine: Machine, rcc: Rcc, irq: int, name: str,
                 sink: Callable[[int, int], None]) -> None:
        self.machine = machine
        self.rcc = rcc
        self.irq = irq
        self.name = name
        self.sink = sink
        self.cr1 = self.cr2 = self.cr3 = 0
        self.brr = 0
        self.isr = st.USART_ISR_RESET
        self.rdr = 0
        self._tdr: int | None = None
        self._shifting = False
        self._rx_queue: deque[int] = deque()
        self._rx_busy = False
        self.dma_request: Callable[[], None] | None = None
        self.overruns = 0
        self.received = 0

    def byte_ticks(self) -> int:
        """Ticks of one 8N1 byte at the current BRR and kernel clock (PCLK = SYSCLK here)."""
        brr = max(self.brr, 16)
        return BITS_PER_BYTE * brr * CLOCK_HZ // max(self.rcc.sysclk_hz, 1)

    # ---------------------------------------------------------------- interrupt line

    def _update_line(self) -> None:
        isr, cr1 = self.isr, self.cr1
        high = bool((isr & (st.USART_ISR_RXNE | st.USART_ISR_ORE) and cr1 & st.USART_CR1_RXNEIE)
                    or (isr & st.USART_ISR_TXE and cr1 & st.USART_CR1_TXEIE)
                    or (isr & st.USART_ISR_TC and cr1 & st.USART_CR1_TCIE))
        self.machine.nvic.set_line(self.irq, high)

    # ---------------------------------------------------------------- transmit

    def _transmitting(self) -> bool:
        return bool(self.cr1 & st.USART_CR1_UE and self.cr1 & st.USART_CR1_TE)

    def _start_shift(self) -> None:
        byte = self._tdr
        self._tdr = None
        self._shifting = True
        self.isr |= st.USART_ISR_TXE
        self.isr &= ~st.USART_ISR_TC
        machine = self.machine
        machine.schedule(machine.now + self.byte_ticks(), lambda: self._shifted(byte))
        self._update_line()
        self._request_dma()

    def _shifted(self, byte: int) -> None:
        self._shifting = False
        self.sink(byte, self.machine.now)
        if self._tdr is not None:
            self._start_shift()
        else:
            self.isr |= st.USART_ISR_TC
            self._update_line()
        self.machine.touch()

    def _request_dma(self) -> None:
        if self.cr3 & st.USART_CR3_DMAT and self.isr & st.USART_ISR_TXE and self.dma_request:
            self.dma_request()

    def dma_ready(self) -> bool:
        return bool(self.cr3 & st.USART_CR3_DMAT and self.isr & st.USART_ISR_TXE
                    and self._transmitting())

    def _write_tdr(self, value: int) -> None:
        if not self._transmitting():
            return
        if self._tdr is not None:
            return  # TDR full: the byte written over a full TDR is lost, as on the part
        self._tdr = value & 0xFF
        self.isr &= ~st.USART_ISR_TXE
        if not self._shifting:
            self._start_shift()
        else:
            self._update_line()

    # ---------------------------------------------------------------- receive

    def receive(self, data: bytes) -> None:
        """Bytes from the other end, arriving one after the other from now on."""
        self._rx_queue.extend(data)
        if not self._rx_busy and self._rx_queue:
            self._rx_busy = True
            machine = self.machine
            machine.schedule(machine.now + self.byte_ticks(), self._arrive)

    def rx_pending(self) -> int:
        return len(self._rx_queue)

    def _arrive(self) -> None:
        byte = self._rx_queue.popleft()
        if self.cr1 & st.USART_CR1_UE and self.cr1 & st.USART_CR1_RE:
            self.received += 1
            if self.isr & st.USART_ISR_RXNE:
                self.isr |= st.USART_ISR_ORE
                self.overruns += 1
            else:
                self.rdr = byte
                self.isr |= st.USART_ISR_RXNE
            self._update_line()
        self.machine.touch()
        if self._rx_queue:
            machine = self.machine
            machine.schedule(machine.now + self.byte_ticks(), self._arrive)
        else:
            self._rx_busy = False

    # ---------------------------------------------------------------- registers

    def read(self, offset: int) -> int:
        if offset == st.USART_ISR:
            self.machine.poll()
            isr = self.isr
            if self.cr1 & st.USART_CR1_UE:
                isr |= (st.USART_ISR_TEACK if self.cr1 & st.USART_CR1_TE else 0) | (
                    st.USART_ISR_REACK if self.cr1 & st.USART_CR1_RE else 0)
            return isr
        if offset == st.USART_RDR:
            self.machine.touch()
            self.isr &= ~st.USART_ISR_RXNE
            self._update_line()
            return self.rdr
        return {st.USART_CR1: self.cr1, st.USART_CR2: self.cr2, st.USART_CR3: self.cr3,
                st.USART_BRR: self.brr}.get(offset, 0)

    def write(self, offset: int, value: int) -> None:
        self.machine.touch()
        if offset == st.USART_TDR:
            self._write_tdr(value)
        elif offset == st.USART_ICR:
            if value & st.USART_ICR_ORECF:
                self.isr &= ~st.USART_ISR_ORE
            if value & st.USART_ICR_TCCF:
                self.isr &= ~st.USART_ISR_TC
            self._update_line()
        elif offset == st.USART_RQR:
            if value & st.USART_RQR_RXFRQ:
                self.isr &= ~st.USART_ISR_RXNE
                self._update_line()
        elif offset == st.USART_CR1:
            self.cr1 = value
            self._update_line()
            self._request_dma()
        elif offset == st.USART_CR2:
            self.cr2 = value
        elif offset == st.USART_CR3:
            self.cr3 = value
            self._request_dma()
        elif offset == st.USART_BRR:
            self.brr = value & 0xFFFF
