"""TIM2/TIM3, the general-purpose timers (RM0351 31): up-counting, prescaler, update, PWM 1.

The counter runs from virtual time at TIMxCLK / (PSC + 1) (TIMxCLK = SYSCLK: the APB1
prescaler is 1). PSC, and ARR with ARPE, and CCRx with OCxPE are preloaded: they take effect
at the next update event (overflow or EGR.UG), which also sets UIF (an interrupt with UIE).
Reading CNT is a poll (a busy-wait on the timer fast-forwards, see ``machine``). At each
update the PWM mode 1 outputs' high times of the period just ended go to ``on_period``
observers, as channel -> microseconds, for the outputs enabled in CCER. One thread.
"""

from __future__ import annotations

from collections.abc import Callable

from eyes_of_gui.sim.twin import stm32l476 as st
from eyes_of_gui.sim.twin.clocks import Rcc
from eyes_of_gui.sim.twin.machine import CLOCK_HZ, Machine


class GeneralTimer:
    """One of TIM2 (32 bit) and TIM3 (16 bit)."""

    def __init__(self, machine: Machine, rcc: Rcc, base: int, irq: int) -> None:
        self.machine = machine
        self.rcc = rcc
        self.base = base
        self.irq = irq
        self.mask = (1 << st.TIM_WIDTH[base]) - 1
        self.cr1 = self.dier = self.sr = 0
        self.ccmr = [0, 0]
        self.ccer = 0
        self.psc = 0
        self.arr = st.TIM_ARR_RESET[base]
        self.ccr = [0, 0, 0, 0]
        self._psc_active = 0
        self._arr_active = self.arr
        self._ccr_active = [0, 0, 0, 0]
        self._origin = 0  # tick at which the counter had the value _origin_count
        self._origin_count = 0
        self._generation = 0
        self.on_period: list[Callable[[dict[int, float]], None]] = []
        self._ticks_per_count = self._compute_ticks_per_count()
        rcc.clock_listeners.append(self._clock_changed)

    # ---------------------------------------------------------------- counting

    def _compute_ticks_per_count(self) -> int:
        return max(1, (self._psc_active + 1) * CLOCK_HZ // max(self.rcc.sysclk_hz, 1))

    def ticks_per_count(self) -> int:
        return self._ticks_per_count

    def _clock_changed(self) -> None:
        count = self.count()
        self._ticks_per_count = self._compute_ticks_per_count()
        self._rebase(count)

    def count(self) -> int:
        if not self.cr1 & st.TIM_CR1_CEN:
            return self._origin_count
        elapsed = (self.machine.now - self._origin) // self.ticks_per_count()
        return (self._origin_count + elapsed) % (self._arr_active + 1)

    def _rebase(self, count: int) -> None:
        self._origin = self.machine.now
        self._origin_count = count
        self._schedule_update()

    def _schedule_update(self) -> None:
        self._generation += 1
        if not self.cr1 & st.TIM_CR1_CEN:
            return
        generation = self._generation
        remaining = self._arr_active + 1 - self._origin_count
        when = self._origin + remaining * self.ticks_per_count()
        self.machine.schedule(when, lambda: self._overflow(generation))

    def _overflow(self, generation: int) -> None:
        if generation != self._generation:
            return
        self._update_event()

    def _update_event(self) -> None:
        widths = self._pwm_widths_us()
        self._psc_active = self.psc
        self._ticks_per_count = self._compute_ticks_per_count()
        if self.cr1 & st.TIM_CR1_ARPE:
            self._arr_active = self.arr
        for index in range(4):
            if self._preloaded(index):
                self._ccr_active[index] = self.ccr[index]
        self.sr |= st.TIM_SR_UIF
        self._update_line()
        self.machine.touch()
        self._rebase(0)
        for observer in self.on_period:
            observer(widths)

    def _preloaded(self, index: int) -> bool:
        return bool((self.ccmr[index // 2] >> (8 * (index % 2))) & 0x08)  # OCxPE

    def _output_mode(self, index: int) -> int:
        return (self.ccmr[index // 2] >> (8 * (index % 2) + 4)) & 0x7

    def _pwm_widths_us(self) -> dict[int, float]:
        widths: dict[int, float] = {}
        us_per_count = self.ticks_per_count() / (CLOCK_HZ / 1e6)
        for index in range(4):
            if self.ccer >> (4 * index) & 1 and self._output_mode(index) == st.TIM_OCM_PWM1:
                high = min(self._ccr_active[index], self._arr_active + 1)
                widths[index + 1] = high * us_per_count
        return widths

    def _update_line(self) -> None:
        self.machine.nvic.set_line(self.irq, bool(self.sr & self.dier & st.TIM_SR_UIF))

    # ---------------------------------------------------------------- registers

    def read(self, offset: int) -> int:
        if offset == st.TIM_CNT:
            machine = self.machine
            if machine.activity:  # poll(), inlined for the busiest read of all
                machine.activity = False
                machine._skip = 0
            else:
                machine.poll()
            if not self.cr1 & st.TIM_CR1_CEN:
                return self._origin_count
            elapsed = (machine.now - self._origin) // self._ticks_per_count
            return (self._origin_count + elapsed) % (self._arr_active + 1)
        if offset == st.TIM_SR:
            self.machine.poll()
            return self.sr
        if st.TIM_CCR1 <= offset < st.TIM_CCR1 + 16:
            return self.ccr[(offset - st.TIM_CCR1) // 4]
        return {st.TIM_CR1: self.cr1, st.TIM_DIER: self.dier, st.TIM_CCMR1: self.ccmr[0],
                st.TIM_CCMR2: self.ccmr[1], st.TIM_CCER: self.ccer, st.TIM_PSC: self.psc,
                st.TIM_ARR: self.arr}.get(offset, 0)

    def write(self, offset: int, value: int) -> None:
        self.machine.touch()
        if offset == st.TIM_CR1:
            count = self.count()
            self.cr1 = value & 0x3FF
            if not self.cr1 & st.TIM_CR1_ARPE:
                self._arr_active = self.arr
            self._rebase(count)
        elif offset == st.TIM_DIER:
            self.dier = value
            self._update_line()
        elif offset == st.TIM_SR:
            self.sr &= value  # rc_w0: writing 0 clears
            self._update_line()
        elif offset == st.TIM_EGR:
            if value & st.TIM_EGR_UG:
                self._update_event()
        elif offset == st.TIM_CCMR1:
            self.ccmr[0] = value
        elif offset == st.TIM_CCMR2:
            self.ccmr[1] = value
        elif offset == st.TIM_CCER:
            self.ccer = value
        elif offset == st.TIM_CNT:
            self._rebase(value & self.mask)
        elif offset == st.TIM_PSC:
            self.psc = value & 0xFFFF
        elif offset == st.TIM_ARR:
            self.arr = value & self.mask
            if not self.cr1 & st.TIM_CR1_ARPE:
                self._arr_active = self.arr
                self._rebase(self.count())
        elif st.TIM_CCR1 <= offset < st.TIM_CCR1 + 16:
            index = (offset - st.TIM_CCR1) // 4
            self.ccr[index] = value & self.mask
            if not self._preloaded(index):
                self._ccr_active[index] = self.ccr[index]
