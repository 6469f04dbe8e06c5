"""RCC and the flash interface's access control: the clock tree's ready bits and SYSCLK.

RCC (RM0351 6.4): each oscillator's ready bit rises a start-up time after its ON bit (MSI
6 us, HSI16 3.8 us, PLL lock 40 us, LSE 1 s with its crystal's low drive), SWS follows SW
once the source is ready, and SYSCLK follows SWS: the machine's instructions cost 80 MHz /
SYSCLK ticks, so code run from the 4 MHz MSI after reset is 20 times slower than at 80 MHz.
PWR's DBP gates writes to BDCR (the LSE's controls). FLASH_ACR's LATENCY reads back what was
written; running at more than the range-1 limit for
the latency set (RM0351 table 12: 16 MHz per wait state) counts a violation. One thread.
"""

from __future__ import annotations

from eyes_of_gui.sim.twin import stm32l476 as st
from eyes_of_gui.sim.twin.machine import CLOCK_HZ, Machine

START_UP_S = {"MSI": 6e-6, "HSI16": 3.8e-6, "PLL": 40e-6, "LSE": 1.0}
"""Start-up times; the LSE's depends on its crystal and drive (datasheets give up to 2 s)."""
LSE_HZ = 32_768
MHZ_PER_WAIT_STATE = 16_000_000


class Pwr:
    """PWR_CR1's DBP (RM0351 5.4.1): it opens the backup domain to writes; PWREN clocks PWR."""

    def __init__(self, machine: Machine, rcc: Rcc) -> None:
        self.machine = machine
        self.rcc = rcc
        self.cr1 = st.PWR_CR1_RESET

    def read(self, offset: int) -> int:
        return self.cr1 if offset == st.PWR_CR1 else 0

    def write(self, offset: int, value: int) -> None:
        if offset != st.PWR_CR1 or not self.rcc.enabled(st.RCC_APB1ENR1, st.RCC_APB1ENR1_PWREN):
            return
        self.machine.touch()
        self.cr1 = value
        self.rcc.backup_writable = bool(value & st.PWR_CR1_DBP)


class Rcc:
    """The reset and clock controller's CR, CFGR, PLLCFGR, enable registers and BDCR."""

    def __init__(self, machine: Machine) -> None:
        self.machine = machine
        self.regs: dict[int, int] = dict(st.RCC_RESET)
        for offset in (st.RCC_AHB1ENR, st.RCC_AHB2ENR, st.RCC_APB1ENR1, st.RCC_APB2ENR):
            self.regs[offset] = 0
        self.flash_latency = 0
        self.violations: list[str] = []
        self.sysclk_hz = self._sysclk_hz()
        self.backup_writable = False
        """PWR_CR1.DBP: the backup domain (BDCR, the LSE's controls) can be written."""
        self.clock_listeners: list = []
        """Called with no argument after SYSCLK changed (the timers rescale)."""

    def _sysclk_hz(self) -> int:
        sws = (self.regs[st.RCC_CFGR] >> st.RCC_CFGR_SWS_POS) & 3
        if sws == st.RCC_SW_HSI16:
            return st.HSI16_HZ
        if sws == st.RCC_SW_PLL:
            return self.pll_hz()
        return self.msi_hz()

    def msi_hz(self) -> int:
        cr = self.regs[st.RCC_CR]
        msirange = (cr >> 4) & 0xF if cr & (1 << 3) else 6  # MSIRGSEL picks CR's range
        return st.MSI_RANGE_HZ[min(msirange, len(st.MSI_RANGE_HZ) - 1)]

    def pll_hz(self) -> int:
        cfg = self.regs[st.RCC_PLLCFGR]
        source = (cfg >> st.RCC_PLLCFGR_PLLSRC_POS) & 3
        input_hz = {st.RCC_PLLSRC_MSI: self.msi_hz(), st.RCC_PLLSRC_HSI16: st.HSI16_HZ}.get(
            source, 0)
        m = ((cfg >> st.RCC_PLLCFGR_PLLM_POS) & 7) + 1
        n = (cfg >> st.RCC_PLLCFGR_PLLN_POS) & 0x7F
        r = 2 * (((cfg >> st.RCC_PLLCFGR_PLLR_POS) & 3) + 1)
        return input_hz * n // (m * r)

    def enabled(self, offset: int, bit: int) -> bool:
        return bool(self.regs[offset] & bit)

    def _ready_later(self, register: int, on_bit: int, ready_bit: int, name: str) -> None:
        machine = self.machine

        def ready() -> None:
            if self.regs[register] & on_bit:
                self.regs[register] |= ready_bit
                machine.touch()

        machine.schedule(machine.now + int(START_UP_S[name] * CLOCK_HZ), ready)

    def read(self, offset: int) -> int:
        if offset in (st.RCC_CR, st.RCC_CFGR, st.RCC_BDCR):
            self.machine.poll()
        return self.regs.get(offset, 0)

    def write(self, offset: int, value: int) -> None:
        machine = self.machine
        machine.touch()
        old = self.regs.get(offset, 0)
        if offset == st.RCC_CR:
            ready = st.RCC_CR_MSIRDY | st.RCC_CR_HSIRDY | st.RCC_CR_HSERDY | st.RCC_CR_PLLRDY
            value = (value & ~ready) | (old & ready)
            for on, rdy, name in ((st.RCC_CR_MSION, st.RCC_CR_MSIRDY, "MSI"),
                                  (st.RCC_CR_HSION, st.RCC_CR_HSIRDY, "HSI16"),
                                  (st.RCC_CR_PLLON, st.RCC_CR_PLLRDY, "PLL")):
                if value & on and not old & on:
                    self._ready_later(st.RCC_CR, on, rdy, name)
                elif not value & on:
                    value &= ~rdy
            self.regs[offset] = value
        elif offset == st.RCC_CFGR:
            self.regs[offset] = (value & ~(3 << st.RCC_CFGR_SWS_POS)) | (
                old & (3 << st.RCC_CFGR_SWS_POS))
            self._switch()
        elif offset == st.RCC_PLLCFGR:
            if self.regs[st.RCC_CR] & st.RCC_CR_PLLON:
                self.violations.append("PLLCFGR written while the PLL is on")
            self.regs[offset] = value
        elif offset == st.RCC_BDCR:
            if not self.backup_writable:
                self.violations.append("BDCR written with the backup domain write-protected")
                return
            value = (value & ~st.RCC_BDCR_LSERDY) | (old & st.RCC_BDCR_LSERDY)
            if value & st.RCC_BDCR_LSEON and not old & st.RCC_BDCR_LSEON:
                self._ready_later(st.RCC_BDCR, st.RCC_BDCR_LSEON, st.RCC_BDCR_LSERDY, "LSE")
            self.regs[offset] = value
        else:
            self.regs[offset] = value

    @property
    def msi_locked_to_lse(self) -> bool:
        """MSI in PLL mode with the LSE running: the clock as steady as the crystal."""
        return bool(self.regs[st.RCC_CR] & st.RCC_CR_MSIPLLEN
                    and self.regs[st.RCC_BDCR] & st.RCC_BDCR_LSERDY)

    def _switch(self) -> None:
        """SWS takes SW's source if it runs (at once: the switch takes a few cycles)."""
        sw = self.regs[st.RCC_CFGR] & 3
        cr = self.regs[st.RCC_CR]
        ready = {st.RCC_SW_MSI: cr & st.RCC_CR_MSIRDY, st.RCC_SW_HSI16: cr & st.RCC_CR_HSIRDY,
                 st.RCC_SW_HSE: cr & st.RCC_CR_HSERDY, st.RCC_SW_PLL: cr & st.RCC_CR_PLLRDY}[sw]
        if not ready:
            return
        self.regs[st.RCC_CFGR] = (self.regs[st.RCC_CFGR] & ~(3 << st.RCC_CFGR_SWS_POS)) | (
            sw << st.RCC_CFGR_SWS_POS)
        hz = self.sysclk_hz = self._sysclk_hz()
        for listener in self.clock_listeners:
            listener()
        if hz > MHZ_PER_WAIT_STATE * (self.flash_latency + 1):
            self.violations.append(f"SYSCLK {hz / 1e6:g} MHz with {self.flash_latency} flash "
                                   "wait states")
        self.machine.ticks_per_instruction = max(1, CLOCK_HZ // max(hz, 1))
