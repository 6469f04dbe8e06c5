"""The NUCLEO-L476RG as the port wires it: the MCU's peripherals at ST's addresses, and the
parts on its pins (the ST-Link's virtual COM port on USART2, the two ADNS-2610 on GPIO, the
STorM32 on USART1 and TIM3's PWM).

``Nucleo(image)`` powers the board on with the image in flash; ``run_until_ns`` runs it in
virtual time, ``write`` hands host bytes to USART2's RX line (they arrive at the line's rate),
``read`` returns the bytes USART2 has finished sending by now. Pins and alternate functions
from the STM32L476 datasheet (DS10198, table 16): USART2 TX/RX PA2/PA3 AF7, USART1 TX/RX
PA9/PA10 AF7, TIM3_CH1/CH2 PA6/PA7 AF2, TIM3_CH3 PB0 AF2. One thread.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field

from eyes_of_gui.sim.twin import stm32l476 as st
from eyes_of_gui.sim.twin.adns2610 import Adns2610
from eyes_of_gui.sim.twin.clocks import Pwr, Rcc
from eyes_of_gui.sim.twin.dma import Dma
from eyes_of_gui.sim.twin.flash import FlashInterface, FlashPages
from eyes_of_gui.sim.twin.gpio import GpioPort
from eyes_of_gui.sim.twin.machine import NS_PER_TICK, Machine
from eyes_of_gui.sim.twin.storm32 import Storm32
from eyes_of_gui.sim.twin.timers import GeneralTimer
from eyes_of_gui.sim.twin.usart import Usart


@dataclass(frozen=True)
class PinFunction:
    port: str
    pin: int
    alternate: int


USART2_TX = PinFunction("A", 2, 7)
USART2_RX = PinFunction("A", 3, 7)
USART1_TX = PinFunction("A", 9, 7)
USART1_RX = PinFunction("A", 10, 7)
SENSOR_PINS = {0: (PinFunction("B", 10, 0), PinFunction("B", 4, 0)),
               1: (PinFunction("B", 3, 0), PinFunction("B", 5, 0))}
"""The README's wiring: left SCK PB10 / SDIO PB4, right SCK PB3 / SDIO PB5 (plain GPIO)."""
TIM3_PINS = {1: PinFunction("A", 6, 2), 2: PinFunction("A", 7, 2), 3: PinFunction("B", 0, 2)}


@dataclass
class HostLink:
    """The ST-Link's side of USART2: bytes the board sent, with the time each arrived."""

    received: deque[tuple[int, int]] = field(default_factory=deque)  # (t_ns, byte)
    sent_total: int = 0


class Nucleo:
    """The board: MCU and parts, in one virtual time."""

    def __init__(self, image: bytes, *, flash_virgin: bool = True,
                 flash_contents: bytes | None = None) -> None:
        machine = Machine(image)
        self.machine = machine
        self.rcc = Rcc(machine)
        self.pwr = Pwr(machine, self.rcc)
        self.flash = FlashInterface(machine, self.rcc, virgin=flash_virgin,
                                    contents=flash_contents)
        self.gpio = {name: GpioPort(machine, name) for name in st.GPIO_PORTS}
        self.host = HostLink()
        self.usart2 = Usart(machine, self.rcc, st.IRQ_USART2, "USART2", self._to_host)
        self.usart1 = Usart(machine, self.rcc, st.IRQ_USART1, "USART1", self._to_storm32)
        self.dma = Dma(machine)
        self.usart2.dma_request = self.dma.connect("USART2_TX", self._usart2_dma_ready)
        self.tim2 = GeneralTimer(machine, self.rcc, st.TIM2_BASE, st.IRQ_TIM2)
        self.tim3 = GeneralTimer(machine, self.rcc, st.TIM3_BASE, st.IRQ_TIM3)
        machine.attach(st.RCC_BASE, self.rcc)
        machine.attach(st.PWR_BASE, self.pwr)
        machine.attach(st.FLASH_R_BASE, self.flash)
        machine.attach(machine.flash_io_base, FlashPages(self.flash), size=0x1000)
        for name, base in st.GPIO_PORTS.items():
            machine.attach(base, self.gpio[name])
        machine.attach(st.USART2_BASE, self.usart2)
        machine.attach(st.USART1_BASE, self.usart1)
        machine.attach(st.DMA1_BASE, self.dma)
        machine.attach(st.TIM2_BASE, self.tim2)
        machine.attach(st.TIM3_BASE, self.tim3)
        self.storm32_sink: list = []
        self.wiring_faults: set[str] = set()
        self.sensors: list = []
        self.storm32 = None

    def attach_parts(self, feed, gimbal, imu_raw, sensors: tuple[int, ...] = (0, 1)) -> None:
        """Plug in the sensors listed in ``sensors`` (0 left, 1 right) and the STorM32."""
        for side in sensors:
            sck, sdio = SENSOR_PINS[side]
            self.sensors.append(Adns2610(self.machine, side, (self.gpio[sck.port], sck.pin),
                                         (self.gpio[sdio.port], sdio.pin), feed))
        self.storm32 = Storm32(self.machine, self.usart1, gimbal, imu_raw)
        self.storm32_sink.append(self.storm32.byte_from_mcu)
        self.tim3.on_period.append(self._rc_period)

    def _rc_period(self, widths_us: dict[int, float]) -> None:
        routed = {channel: self.pin_routed(function) for channel, function in TIM3_PINS.items()}
        if self.storm32 is not None:
            self.storm32.on_pwm_period(widths_us, routed)

    def sensor_violations(self) -> dict[str, int]:
        """Datasheet-timing violations counted by the sensor models, by name."""
        total: dict[str, int] = {}
        for sensor in self.sensors:
            for name, count in sensor.violations.items():
                total[name] = total.get(name, 0) + count
        return total

    # ---------------------------------------------------------------- wiring

    def pin_routed(self, function: PinFunction) -> bool:
        """The pin is in alternate mode with the function's AF number."""
        port = self.gpio[function.port]
        return (port.mode(function.pin) == st.GPIO_MODE_AF
                and port.alternate(function.pin) == function.alternate)

    def _usart2_dma_ready(self) -> bool:
        return self.usart2.dma_ready()

    def _to_host(self, byte: int, tick: int) -> None:
        if not self.pin_routed(USART2_TX) or not self.rcc.enabled(
                st.RCC_APB1ENR1, st.RCC_APB1ENR1_USART2EN):
            self.wiring_faults.add("USART2 TX not on PA2 AF7 with its clock on")
            return
        self.host.received.append((int(tick * NS_PER_TICK), byte))
        self.host.sent_total += 1

    def _to_storm32(self, byte: int, tick: int) -> None:
        if not self.pin_routed(USART1_TX):
            self.wiring_faults.add("USART1 TX not on PA9 AF7")
            return
        for sink in self.storm32_sink:
            sink(byte, tick)

    # ---------------------------------------------------------------- time and bytes

    @property
    def t_ns(self) -> int:
        return self.machine.t_ns

    def run_until_ns(self, t_ns: int) -> None:
        self.machine.run_until(int(t_ns / NS_PER_TICK))

    def write(self, data: bytes) -> None:
        """Host -> board bytes, put on USART2's RX line now."""
        if self.pin_routed(USART2_RX):
            self.usart2.receive(data)

    def read(self, max_bytes: int | None = None) -> bytes:
        """Board -> host bytes received by now."""
        now = self.t_ns
        out = bytearray()
        received = self.host.received
        while received and received[0][0] <= now and (max_bytes is None or len(out) < max_bytes):
            out.append(received.popleft()[1])
        return bytes(out)
