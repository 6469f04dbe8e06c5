"""The Cortex-M4 of the twin: unicorn's CPU, the memory map, the NVIC, SysTick and virtual time.

Unicorn runs the Thumb-2 code natively (JIT) and calls Python only on memory-mapped I/O: each
peripheral owns 1 KB blocks of the address space and answers ``read(offset)`` and
``write(offset, value)``. Unicorn models no NVIC, so exception entry is done here (the 8-word
frame pushed on the main stack, IPSR, LR = EXC_RETURN) between runs of instructions, and the
exception return (a branch to EXC_RETURN, which unicorn reports as interrupt 8) pops it.

Virtual time counts ticks of an 80 MHz clock. Instructions cost ``80 MHz / SYSCLK`` ticks each
(run in chunks of a counted number of instructions) and every I/O access ``ACCESS_TICKS``.
A read of a timer counter or of a status register while nothing has happened since the last
such read is a poll of a busy-wait: time jumps forward, twice as far at each consecutive idle
poll up to ``MAX_IDLE_SKIP_TICKS``, never past the next scheduled peripheral event, so delay
loops and an idle main loop cost a few I/O calls instead of thousands of instructions.
Peripherals schedule their events (a byte shifted out, a pin edge due, an erase finished) with
``schedule``. One thread: the twin's owner.
"""

from __future__ import annotations

import heapq
import struct
from collections.abc import Callable
from typing import Protocol

from unicorn import (
    UC_ARCH_ARM,
    UC_HOOK_INTR,
    UC_MODE_MCLASS,
    UC_MODE_THUMB,
    UC_PROT_EXEC,
    UC_PROT_READ,
    Uc,
    UcError,
)
from unicorn import arm_const as arm
from unicorn.unicorn_py3.unicorn import MMIO_READ_CFUNC as _MMIO_READ
from unicorn.unicorn_py3.unicorn import MMIO_WRITE_CFUNC as _MMIO_WRITE
from unicorn.unicorn_py3.unicorn import uclib as _uclib

from eyes_of_gui.sim.twin import stm32l476 as st

CLOCK_HZ = 80_000_000
"""The tick of virtual time: the port's SYSCLK, whatever the clock tree is doing."""
NS_PER_TICK = 12.5
ACCESS_TICKS = 2
"""Cost of one peripheral access (an APB access is a few bus cycles at 80 MHz)."""
MAX_IDLE_SKIP_TICKS = 8 * 80
"""Longest jump of one idle poll (8 us): the most a busy-wait overshoots its end."""
CHUNK_INSTRUCTIONS = 4000
"""Instructions run between checks for interrupts when nothing is scheduled sooner."""
EXC_RETURN_THREAD_MSP = 0xFFFF_FFF9
EXC_RETURN_HANDLER_MSP = 0xFFFF_FFF1
EXCP_EXCEPTION_EXIT = 8
"""QEMU's number for a branch to EXC_RETURN in handler mode (unicorn's interrupt hook)."""
_FRAME_REGS = (arm.UC_ARM_REG_R0, arm.UC_ARM_REG_R1, arm.UC_ARM_REG_R2, arm.UC_ARM_REG_R3,
               arm.UC_ARM_REG_R12, arm.UC_ARM_REG_LR)
_ENTRY_READ = (*_FRAME_REGS, arm.UC_ARM_REG_MSP, arm.UC_ARM_REG_XPSR, arm.UC_ARM_REG_CONTROL)


class FirmwareFaultError(RuntimeError):
    """The firmware did something the part would fault on (or the twin cannot go on)."""


class Peripheral(Protocol):
    def read(self, offset: int) -> int: ...
    def write(self, offset: int, value: int) -> None: ...


class _Unmapped:
    """Reserved peripheral space: reads 0, writes ignored, both counted."""

    def __init__(self, machine: Machine, base: int) -> None:
        self.machine = machine
        self.base = base

    def read(self, offset: int) -> int:
        self.machine.unmodelled.add(self.base + offset)
        return 0

    def write(self, offset: int, value: int) -> None:
        self.machine.unmodelled.add(self.base + offset)


class Machine:
    """An STM32L476's core with its memories; peripherals attach with ``attach``."""

    def __init__(self, image: bytes) -> None:
        if len(image) > st.FLASH_SIZE:
            raise ValueError(f"the image has {len(image)} bytes, more than the 1 MB flash")
        uc = Uc(UC_ARCH_ARM, UC_MODE_THUMB | UC_MODE_MCLASS)
        self.uc = uc
        self.image = image
        # Flash is read-only to the CPU; its last 4 KB (pages 510 and 511, the parameter page
        # among them) belong to the flash interface model, which programs and erases it.
        self.flash_io_base = st.FLASH_BASE + st.FLASH_SIZE - 0x1000
        uc.mem_map(st.FLASH_BASE, st.FLASH_SIZE - 0x1000, UC_PROT_READ | UC_PROT_EXEC)
        uc.mem_write(st.FLASH_BASE, image[:st.FLASH_SIZE - 0x1000])
        # Boot from flash: address 0 aliases it (BOOT0 low).
        uc.mem_map(0, 0x10_0000, UC_PROT_READ | UC_PROT_EXEC)
        uc.mem_write(0, image[:0x10_0000])
        uc.mem_map(st.SRAM1_BASE, st.SRAM1_SIZE)
        uc.mem_map(st.SRAM2_BASE, st.SRAM2_SIZE)
        self.now = 0
        """Virtual time in ticks of ``CLOCK_HZ``."""
        self.ticks_per_instruction = CLOCK_HZ // 4_000_000  # MSI 4 MHz out of reset
        self.activity = True
        self._skip = 0
        self._events: list[tuple[int, int, Callable[[], None]]] = []
        self._sequence = 0
        self._stop_requested = False
        self._blocks: dict[int, Peripheral] = {}
        self.unmodelled: set[int] = set()
        self.instructions = 0
        self._callbacks: list[tuple[object, object]] = []
        self.callback_error: Exception | None = None
        self.nvic = Nvic(self)
        self._map_io(0x4000_0000, 0x3_0000)  # APB1, APB2, AHB1
        self._map_io(0x4800_0000, 0x2000)  # AHB2: GPIO
        self._map_io(st.SCS_BASE, 0x1000)
        self._map_io(self.flash_io_base, 0x1000)
        self.attach(st.SCS_BASE, self.nvic, size=0x1000)
        uc.hook_add(UC_HOOK_INTR, self._on_interrupt)
        vector = struct.unpack_from("<II", image, 0)
        uc.reg_write(arm.UC_ARM_REG_MSP, vector[0])
        uc.reg_write(arm.UC_ARM_REG_SP, vector[0])
        self._pc = vector[1] | 1
        self.fault: str | None = None

    # ------------------------------------------------------------------ memory map

    def _map_io(self, base: int, size: int) -> None:
        blocks = self._blocks
        for block in range(base, base + size, 0x400):
            blocks.setdefault(block, _Unmapped(self, block))

        def read(handle: int, offset: int, width: int, user: int) -> int:
            try:
                self.now += ACCESS_TICKS
                address = base + offset
                if width == 4:
                    return blocks[address & ~0x3FF].read(address & 0x3FC)
                word = blocks[address & ~0x3FF].read(address & 0x3FC)
                return (word >> ((address & 3) * 8)) & ((1 << (8 * width)) - 1)
            except Exception as error:
                self._callback_failed(error)
                return 0

        def write(handle: int, offset: int, width: int, value: int, user: int) -> None:
            try:
                self.now += ACCESS_TICKS
                address = base + offset
                if width != 4:
                    value = (value & ((1 << (8 * width)) - 1)) << ((address & 3) * 8)
                blocks[address & ~0x3FF].write(address & 0x3FC, value)
            except Exception as error:
                self._callback_failed(error)

        # The C callbacks straight to uc_mmio_map: unicorn's Python wrapper adds two Python
        # calls per access, a third of the cost of an I/O access here.
        callbacks = (_MMIO_READ(read), _MMIO_WRITE(write))
        self._callbacks.append(callbacks)
        status = _uclib.uc_mmio_map(self.uc._uch, base, size, callbacks[0], None, callbacks[1],
                                    None)
        if status != 0:
            raise UcError(status)

    def _callback_failed(self, error: Exception) -> None:
        if self.callback_error is None:
            self.callback_error = error
        self.fault = f"{type(error).__name__} in a peripheral model: {error}"
        self.uc.emu_stop()
        self._stop_requested = True

    def attach(self, base: int, device: Peripheral, size: int = 0x400) -> None:
        """``device`` answers the ``size`` bytes at ``base`` (whole 1 KB blocks)."""
        self._blocks[base] = device
        for block in range(base + 0x400, base + size, 0x400):
            self._blocks[block] = _PeripheralWindow(device, block - base)

    def io_write(self, address: int, value: int) -> None:
        """A bus master other than the CPU (DMA) writes a peripheral register."""
        self._blocks[address & ~0x3FF].write(address & 0x3FC, value << ((address & 3) * 8))

    # ------------------------------------------------------------------ time

    def schedule(self, tick: int, action: Callable[[], None]) -> None:
        """Run ``action`` when virtual time reaches ``tick``."""
        self._sequence += 1
        heapq.heappush(self._events, (tick, self._sequence, action))
        if tick <= self.now:
            self._stop_requested = True

    def next_event(self) -> int | None:
        return self._events[0][0] if self._events else None

    def run_due(self) -> None:
        """Run every event whose time has come (in time order)."""
        events = self._events
        while events and events[0][0] <= self.now:
            _, _, action = heapq.heappop(events)
            action()

    def poll(self) -> None:
        """A read that a busy-wait loop would repeat: fast-forward if nothing happened."""
        if self.activity:
            self.activity = False
            self._skip = 0
            return
        skip = self._skip * 2 if self._skip else 80
        skip = min(skip, MAX_IDLE_SKIP_TICKS)
        self._skip = skip
        target = self.now + skip
        events = self._events
        if events and events[0][0] < target:
            self.now = max(events[0][0], self.now)
            self.run_due()
        else:
            self.now = target

    def touch(self) -> None:
        """Something observable changed: the next poll is not idle."""
        self.activity = True

    def request_stop(self) -> None:
        """End the current run of instructions (an interrupt became pending)."""
        self._stop_requested = True
        self.uc.emu_stop()

    # ------------------------------------------------------------------ running

    def run_until(self, tick: int) -> None:
        """Run the firmware until virtual time ``tick``."""
        uc = self.uc
        while self.now < tick:
            if self.fault is not None:
                raise FirmwareFaultError(self.fault)
            self.run_due()
            self.nvic.take_pending()
            limit = tick
            upcoming = self.next_event()
            if upcoming is not None and upcoming < limit:
                limit = upcoming
            count = (limit - self.now) // self.ticks_per_instruction
            count = max(1, min(count, CHUNK_INSTRUCTIONS))
            self._stop_requested = False
            try:
                uc.emu_start(self._pc, 0xFFFF_FFFF, count=count)
            except UcError as error:
                pc = uc.reg_read(arm.UC_ARM_REG_PC)
                self.fault = f"{error} at pc 0x{pc:08X}"
                raise FirmwareFaultError(self.fault) from None
            if self.callback_error is not None:
                raise FirmwareFaultError(self.fault) from self.callback_error
            self._pc = uc.reg_read(arm.UC_ARM_REG_PC) | 1
            if not self._stop_requested:
                self.now += count * self.ticks_per_instruction
                self.instructions += count

    def _on_interrupt(self, uc: Uc, number: int, user: object) -> None:
        del user
        if number == EXCP_EXCEPTION_EXIT:
            self.nvic.exception_return()
            return
        pc = uc.reg_read(arm.UC_ARM_REG_PC)
        self.fault = f"CPU exception {number} at pc 0x{pc:08X}"
        uc.emu_stop()
        self._stop_requested = True

    # ------------------------------------------------------------------ inspection

    def symbol_pc(self) -> int:
        return self.uc.reg_read(arm.UC_ARM_REG_PC)

    @property
    def t_ns(self) -> int:
        return int(self.now * NS_PER_TICK)


class _PeripheralWindow:
    """A further 1 KB block of a peripheral larger than 1 KB."""

    def __init__(self, device: Peripheral, offset: int) -> None:
        self.device = device
        self.offset = offset

    def read(self, offset: int) -> int:
        return self.device.read(self.offset + offset)

    def write(self, offset: int, value: int) -> None:
        self.device.write(self.offset + offset, value)


class Nvic:
    """The NVIC, SysTick and the few SCB registers the port touches (ARMv7-M B3.2-B3.4).

    Peripheral interrupts are level lines (``set_line``): pending while high, pending again
    after their handler returns if still high. Priorities are the upper ``NVIC_PRIO_BITS`` of
    each IPR byte; PRIMASK masks all configurable ones. Exception entry pushes the basic 8-word
    frame on the main stack (with the 4-byte alignment pad and xPSR bit 9), saves CONTROL and
    clears its FPCA bit, so the handler's EXC_RETURN asks for no FP frame.
    """

    def __init__(self, machine: Machine) -> None:
        self.machine = machine
        self.enabled: set[int] = set()
        self.pending: set[int] = set()
        self.lines: set[int] = set()
        self.active: list[tuple[int, int]] = []  # (exception number, CONTROL before entry)
        self.priority = bytearray(st.IRQ_COUNT + 16)  # by exception number
        self.vtor = 0
        self.cpacr = 0
        self.systick_ctrl = 0
        self.systick_load = 0
        self._systick_start = 0
        self._systick_countflag = False
        self._systick_generation = 0
        self.taken = 0

    # ---------------------------------------------------------------- lines

    def set_line(self, irq: int, high: bool) -> None:
        """A peripheral's interrupt request line went ``high`` or low."""
        if high:
            if irq not in self.lines:
                self.lines.add(irq)
                self._pend(16 + irq)
        else:
            self.lines.discard(irq)

    def _pend(self, exception: int) -> None:
        self.pending.add(exception)
        if exception < 16 or exception - 16 in self.enabled:
            self.machine.request_stop()

    # ---------------------------------------------------------------- entry and return

    def _execution_priority(self) -> int:
        uc = self.machine.uc
        if uc.reg_read(arm.UC_ARM_REG_PRIMASK) & 1:
            return 0
        prio = 256
        for exception, _ in self.active:
            prio = min(prio, self.priority[exception] & 0xF0)
        return prio

    def _best_pending(self) -> int | None:
        best, best_prio = None, 256
        for exception in self.pending:
            if exception >= 16 and exception - 16 not in self.enabled:
                continue
            prio = self.priority[exception] & 0xF0
            if prio < best_prio or (prio == best_prio and best is not None and exception < best):
                best, best_prio = exception, prio
        return best

    def take_pending(self) -> None:
        """Enter the most urgent pending exception that the current priority lets in."""
        if not self.pending:
            return
        best = self._best_pending()
        if best is None or (self.priority[best] & 0xF0) >= self._execution_priority():
            return
        self._enter(best)

    def _enter(self, exception: int) -> None:
        machine = self.machine
        uc = machine.uc
        *values, sp, xpsr, control = uc.reg_read_batch(_ENTRY_READ)
        frame = sp - 32
        if frame & 4:
            frame -= 4
            xpsr |= 1 << 9
        else:
            xpsr &= ~(1 << 9)
        return_pc = machine._pc & ~1
        uc.mem_write(frame, struct.pack("<8I", *values, return_pc, xpsr | (1 << 24)))
        handler = struct.unpack("<I", uc.mem_read(self.vtor + 4 * exception, 4))[0]
        uc.reg_write_batch((
            (arm.UC_ARM_REG_CONTROL, control & ~0x4), (arm.UC_ARM_REG_MSP, frame),
            (arm.UC_ARM_REG_SP, frame),
            (arm.UC_ARM_REG_LR, EXC_RETURN_HANDLER_MSP if self.active else EXC_RETURN_THREAD_MSP),
            (arm.UC_ARM_REG_IPSR, exception), (arm.UC_ARM_REG_PC, handler | 1)))
        self.pending.discard(exception)
        self.active.append((exception, control))
        self.taken += 1
        machine._pc = handler | 1
        machine.touch()

    def exception_return(self) -> None:
        """The handler branched to EXC_RETURN: unstack, then tail-chain what is pending."""
        machine = self.machine
        uc = machine.uc
        if not self.active:
            machine.fault = "exception return in thread mode"
            uc.emu_stop()
            return
        exception, control = self.active.pop()
        sp = uc.reg_read(arm.UC_ARM_REG_MSP)
        values = struct.unpack("<8I", uc.mem_read(sp, 32))
        xpsr = values[7]
        sp += 32 + (4 if xpsr & (1 << 9) else 0)
        uc.reg_write_batch((
            *zip(_FRAME_REGS, values[:6], strict=True), (arm.UC_ARM_REG_MSP, sp),
            (arm.UC_ARM_REG_SP, sp), (arm.UC_ARM_REG_XPSR, xpsr & ~(1 << 9)),
            (arm.UC_ARM_REG_CONTROL, control), (arm.UC_ARM_REG_PC, values[6] | 1)))
        machine._pc = values[6] | 1
        if exception >= 16 and exception - 16 in self.lines:
            self.pending.add(exception)
        machine.touch()
        self.take_pending()

    # ---------------------------------------------------------------- SysTick

    def _systick_reload(self) -> int:
        return (self.systick_load & 0xFF_FFFF) + 1

    def _systick_ticks_per_count(self) -> int:
        return self.machine.ticks_per_instruction

    def _systick_arm(self) -> None:
        self._systick_generation += 1
        if not self.systick_ctrl & 1:
            return
        generation = self._systick_generation
        period = self._systick_reload() * self._systick_ticks_per_count()
        machine = self.machine

        def wrap() -> None:
            if generation != self._systick_generation:
                return
            self._systick_countflag = True
            if self.systick_ctrl & 2:
                self._pend(st.EXC_SYSTICK)
            self._systick_start = machine.now
            machine.schedule(machine.now + period, wrap)

        machine.schedule(self._systick_start + period, wrap)

    def _systick_value(self) -> int:
        if not self.systick_ctrl & 1:
            return 0
        counts = (self.machine.now - self._systick_start) // self._systick_ticks_per_count()
        return max(self._systick_reload() - 1 - counts, 0)

    # ---------------------------------------------------------------- registers

    def read(self, offset: int) -> int:
        address = st.SCS_BASE + offset
        if address == st.SYSTICK_CTRL:
            self.machine.poll()
            flag = self._systick_countflag
            self._systick_countflag = False
            return self.systick_ctrl | (1 << 16 if flag else 0)
        if address == st.SYSTICK_LOAD:
            return self.systick_load
        if address == st.SYSTICK_VAL:
            self.machine.poll()
            return self._systick_value()
        if st.NVIC_ISER0 <= address < st.NVIC_ISER0 + 12:
            return self._mask(self.enabled, address - st.NVIC_ISER0)
        if st.NVIC_ICER0 <= address < st.NVIC_ICER0 + 12:
            return self._mask(self.enabled, address - st.NVIC_ICER0)
        if st.NVIC_ISPR0 <= address < st.NVIC_ISPR0 + 12:
            return self._mask({e - 16 for e in self.pending if e >= 16}, address - st.NVIC_ISPR0)
        if st.NVIC_IPR0 <= address < st.NVIC_IPR0 + st.IRQ_COUNT:
            first = 16 + address - st.NVIC_IPR0
            return int.from_bytes(self.priority[first:first + 4], "little")
        if st.SCB_SHPR1 <= address < st.SCB_SHPR1 + 12:
            first = 4 + address - st.SCB_SHPR1
            return int.from_bytes(self.priority[first:first + 4], "little")
        if address == st.SCB_VTOR:
            return self.vtor
        if address == st.SCB_CPACR:
            return self.cpacr
        if address == st.SCB_ICSR:
            return self.active[-1][0] if self.active else 0
        self.machine.unmodelled.add(address)
        return 0

    @staticmethod
    def _mask(irqs: set[int], byte_offset: int) -> int:
        first = byte_offset * 8
        return sum(1 << (irq - first) for irq in irqs if first <= irq < first + 32)

    def write(self, offset: int, value: int) -> None:
        address = st.SCS_BASE + offset
        machine = self.machine
        machine.touch()
        if address == st.SYSTICK_CTRL:
            was = self.systick_ctrl & 1
            self.systick_ctrl = value & 0x7
            if value & 1 and not was:
                self._systick_start = machine.now
            self._systick_arm()
        elif address == st.SYSTICK_LOAD:
            self.systick_load = value & 0xFF_FFFF
        elif address == st.SYSTICK_VAL:
            self._systick_start = machine.now
            self._systick_countflag = False
            self._systick_arm()
        elif st.NVIC_ISER0 <= address < st.NVIC_ISER0 + 12:
            first = (address - st.NVIC_ISER0) * 8
            for bit in range(32):
                if value >> bit & 1:
                    self.enabled.add(first + bit)
                    if 16 + first + bit in self.pending:
                        machine.request_stop()
        elif st.NVIC_ICER0 <= address < st.NVIC_ICER0 + 12:
            first = (address - st.NVIC_ICER0) * 8
            self.enabled -= {first + bit for bit in range(32) if value >> bit & 1}
        elif st.NVIC_ISPR0 <= address < st.NVIC_ISPR0 + 12:
            first = (address - st.NVIC_ISPR0) * 8
            for bit in range(32):
                if value >> bit & 1:
                    self._pend(16 + first + bit)
        elif st.NVIC_ICPR0 <= address < st.NVIC_ICPR0 + 12:
            first = (address - st.NVIC_ICPR0) * 8
            self.pending -= {16 + first + bit for bit in range(32) if value >> bit & 1}
        elif st.NVIC_IPR0 <= address < st.NVIC_IPR0 + st.IRQ_COUNT:
            first = 16 + address - st.NVIC_IPR0
            self.priority[first:first + 4] = value.to_bytes(4, "little")
        elif st.SCB_SHPR1 <= address < st.SCB_SHPR1 + 12:
            first = 4 + address - st.SCB_SHPR1
            self.priority[first:first + 4] = value.to_bytes(4, "little")
        elif address == st.SCB_VTOR:
            self.vtor = value & 0xFFFF_FF80
        elif address == st.SCB_CPACR:
            self.cpacr = value
        else:
            machine.unmodelled.add(address)
