"""The flash interface (RM0351 3.3, 3.7): ACR, the key lock, page erase and double-word program.

Modelled: FLASH_ACR (latency read back, handed to the RCC model for its wait-state check),
the KEYR unlock sequence (a wrong key locks until reset), CR's PG/PER/BKER/PNB/STRT/LOCK,
SR's BSY during an erase (22 ms) or a double-word program (82 us), EOP when EOPIE is set, and
the errors: PGSERR when an operation starts with an error flag still set (OPTVERR included,
which a virgin part has set after its first power-on), PROGERR for a double word not erased,
PGAERR for a misaligned one, WRPERR-free writes otherwise. The CPU reads and writes the last
4 KB of flash (bank 2, pages 254 and 255, the parameter page among them) through this model;
the rest of the flash is plain read-only memory. The data cache (RM0351 3.3.4: 8 lines of
32 bytes, filled by data reads while ACR.DCEN is set) is modelled for those pages: an erase or
a program does not update it, so reads give the old contents until software resets it
(ACR.DCRST written while DCEN is clear). One thread.
"""

from __future__ import annotations

from eyes_of_gui.sim.twin import stm32l476 as st
from eyes_of_gui.sim.twin.clocks import Rcc
from eyes_of_gui.sim.twin.machine import CLOCK_HZ, Machine

FLASH_CR_EOPIE = 1 << 24
FLASH_ACR_DCEN, FLASH_ACR_DCRST = 1 << 10, 1 << 12
CACHE_LINE = 32
CACHE_LINES = 8


class FlashInterface:
    """FLASH registers and the pages they program."""

    def __init__(self, machine: Machine, rcc: Rcc, *, virgin: bool = True,
                 contents: bytes | None = None) -> None:
        self.machine = machine
        self.rcc = rcc
        self.base = machine.flash_io_base
        self.data = bytearray(contents if contents is not None else b"\xFF" * 0x1000)
        self.regs = dict(st.FLASH_RESET)
        if virgin:
            self.regs[st.FLASH_SR] |= st.FLASH_SR_OPTVERR
        self._key_stage = 0
        self._keys_refused = False
        self._first_word: tuple[int, int] | None = None
        self.erases = 0
        self.programs = 0
        self._cache: dict[int, bytes] = {}  # line offset -> its bytes when read, oldest first
        self.stale_reads = 0

    # ---------------------------------------------------------------- registers

    def read(self, offset: int) -> int:
        if offset == st.FLASH_SR:
            self.machine.poll()
        return self.regs.get(offset, 0)

    def write(self, offset: int, value: int) -> None:
        machine = self.machine
        machine.touch()
        regs = self.regs
        if offset == st.FLASH_ACR:
            if value & FLASH_ACR_DCRST and not value & FLASH_ACR_DCEN:
                self._cache.clear()
            regs[offset] = value
            self.rcc.flash_latency = value & st.FLASH_ACR_LATENCY_MASK
        elif offset == st.FLASH_KEYR:
            self._key(value)
        elif offset == st.FLASH_SR:
            regs[offset] &= ~(value & st.FLASH_SR_CLEARABLE)
        elif offset == st.FLASH_CR:
            if regs[offset] & st.FLASH_CR_LOCK:
                return
            regs[offset] = value & ~st.FLASH_CR_STRT
            if value & st.FLASH_CR_STRT:
                self._start_erase(value)
        else:
            regs[offset] = value

    def _key(self, value: int) -> None:
        if self._keys_refused or not self.regs[st.FLASH_CR] & st.FLASH_CR_LOCK:
            return
        if self._key_stage == 0 and value == st.FLASH_KEY1:
            self._key_stage = 1
        elif self._key_stage == 1 and value == st.FLASH_KEY2:
            self._key_stage = 0
            self.regs[st.FLASH_CR] &= ~st.FLASH_CR_LOCK
        else:
            self._keys_refused = True  # a wrong sequence locks the flash until reset

    def _busy_for(self, seconds: float, done: callable) -> None:
        self.regs[st.FLASH_SR] |= st.FLASH_SR_BSY
        machine = self.machine

        def finish() -> None:
            self.regs[st.FLASH_SR] &= ~st.FLASH_SR_BSY
            if self.regs[st.FLASH_CR] & FLASH_CR_EOPIE:
                self.regs[st.FLASH_SR] |= st.FLASH_SR_EOP
            done()
            machine.touch()

        machine.schedule(machine.now + int(seconds * CLOCK_HZ), finish)

    def _errors_pending(self) -> bool:
        sr = self.regs[st.FLASH_SR]
        if sr & (st.FLASH_SR_PROGRAM_ERRORS | st.FLASH_SR_OPTVERR):
            self.regs[st.FLASH_SR] |= st.FLASH_SR_PGSERR
            return True
        return False

    def _start_erase(self, cr: int) -> None:
        if self.regs[st.FLASH_SR] & st.FLASH_SR_BSY or self._errors_pending():
            return
        if not cr & st.FLASH_CR_PER:
            self.regs[st.FLASH_SR] |= st.FLASH_SR_PGSERR
            return
        page = (cr & st.FLASH_CR_PNB_MASK) >> st.FLASH_CR_PNB_POS
        bank2 = bool(cr & st.FLASH_CR_BKER)
        address = st.FLASH_BASE + (st.FLASH_SIZE // 2 if bank2 else 0) + page * st.FLASH_PAGE
        offset = address - self.base

        def erased() -> None:
            if 0 <= offset < len(self.data):
                self.data[offset:offset + st.FLASH_PAGE] = b"\xFF" * st.FLASH_PAGE
            self.erases += 1

        self._busy_for(st.FLASH_PAGE_ERASE_S, erased)

    # ---------------------------------------------------------------- the pages

    def read_page(self, offset: int) -> int:
        line = offset - offset % CACHE_LINE
        cached = self._cache.get(line)
        if cached is None and self.regs[st.FLASH_ACR] & FLASH_ACR_DCEN:
            if len(self._cache) >= CACHE_LINES:
                del self._cache[next(iter(self._cache))]
            cached = self._cache[line] = bytes(self.data[line:line + CACHE_LINE])
        if cached is not None:
            word = cached[offset - line:offset - line + 4]
            if word != self.data[offset:offset + 4]:
                self.stale_reads += 1
            return int.from_bytes(word, "little")
        return int.from_bytes(self.data[offset:offset + 4], "little")

    def write_page(self, offset: int, value: int) -> None:
        """A CPU write into the modelled pages: half of a double-word program."""
        machine = self.machine
        machine.touch()
        regs = self.regs
        if not regs[st.FLASH_CR] & st.FLASH_CR_PG or regs[st.FLASH_SR] & st.FLASH_SR_BSY:
            regs[st.FLASH_SR] |= st.FLASH_SR_PGSERR
            return
        if self._first_word is None:
            if offset & 7:
                regs[st.FLASH_SR] |= st.FLASH_SR_PGAERR
                return
            self._first_word = (offset, value)
            return
        first_offset, first_value = self._first_word
        self._first_word = None
        if offset != first_offset + 4:
            regs[st.FLASH_SR] |= st.FLASH_SR_PGAERR
            return
        if self._errors_pending():
            return
        if self.data[first_offset:first_offset + 8] != b"\xFF" * 8:
            regs[st.FLASH_SR] |= st.FLASH_SR_PROGERR
            return
        word = first_value.to_bytes(4, "little") + value.to_bytes(4, "little")

        def programmed() -> None:
            self.data[first_offset:first_offset + 8] = word
            self.programs += 1

        self._busy_for(st.FLASH_DOUBLE_WORD_S, programmed)


class FlashPages:
    """The CPU's view of the modelled pages (mapped at ``FlashInterface.base``)."""

    def __init__(self, interface: FlashInterface) -> None:
        self.interface = interface

    def read(self, offset: int) -> int:
        return self.interface.read_page(offset)

    def write(self, offset: int, value: int) -> None:
        self.interface.write_page(offset, value)
