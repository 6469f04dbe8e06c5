"""The board twin: the unchanged NUCLEO-L476RG image on the emulated STM32L476 with its parts.

Each test boots the real image (``firmware/build/nucleo/eyes-of-nucleo.bin``, built by make)
and talks to it through USART2 as the ST-Link's virtual COM port would. Skipped in one line
without the ARM tools or unicorn.
"""

from __future__ import annotations

import pytest

from eyes_of_gui.protocol import framing
from eyes_of_gui.protocol import messages as m
from eyes_of_gui.sim.config import EmulatorConfig

pytest.importorskip("unicorn", reason="the board twin needs unicorn (pip install unicorn)")

from eyes_of_gui.sim.twin.image import TwinUnavailableError, nucleo_image
from eyes_of_gui.sim.twin.platform import NucleoTwin

NS_PER_MS = 1_000_000


@pytest.fixture(scope="module")
def image() -> bytes:
    try:
        return nucleo_image()
    except TwinUnavailableError as error:
        pytest.skip(str(error))


class Host:
    """The PC's end of the virtual COM port: commands out, decoded messages back."""

    def __init__(self, twin: NucleoTwin) -> None:
        self.twin = twin
        self.decoder = framing.StreamDecoder(max_payload=framing.ABSOLUTE_MAX_PAYLOAD)
        self.seq = 0
        self.messages: list[m.Message] = []

    def run_ms(self, ms: float) -> list[m.Message]:
        self.twin.advance_to(self.twin.t_ns + round(ms * NS_PER_MS))
        fresh = [d.message for d in self.decoder.feed(self.twin.read())]
        self.messages += fresh
        return fresh

    def command(self, command: m.Command, within_ms: float = 100.0) -> list[m.Message]:
        """Send ``command`` and return what came back until its ACK or NAK (or the time)."""
        self.seq += 1
        seq = self.seq
        self.twin.write(framing.encode(command, seq))
        seen: list[m.Message] = []
        for _ in range(round(within_ms)):
            seen += self.run_ms(1.0)
            if any(isinstance(x, (m.Ack, m.Nak)) and x.command_seq == seq for x in seen):
                break
        return seen


def _answer(seen: list[m.Message], seq: int) -> m.Message | None:
    return next((x for x in seen if isinstance(x, (m.Ack, m.Nak)) and x.command_seq == seq), None)


def test_the_image_boots_and_answers_hello_ping_and_stop(image):
    twin = NucleoTwin(EmulatorConfig(), image=image)
    host = Host(twin)
    booted = host.run_ms(500)
    assert twin.board.rcc.sysclk_hz == 80_000_000
    assert not twin.board.rcc.violations and not twin.board.wiring_faults
    assert any(isinstance(x, m.StereoFrame) for x in booted)  # STREAMING from power-on
    seen = host.command(m.Hello(host_name="twin test"))
    reply = next(x for x in seen if isinstance(x, m.HelloReply))
    assert reply.firmware_version == "eyes-of-nucleo 1.1"
    assert (reply.sensor_width, reply.sensor_height, reply.sensor_count) == (18, 18, 2)
    assert isinstance(_answer(seen, host.seq), m.Ack)
    assert isinstance(_answer(host.command(m.Ping()), host.seq), m.Ack)
    assert isinstance(_answer(host.command(m.Stop()), host.seq), m.Ack)
    host.run_ms(300)
    assert not any(isinstance(x, m.StereoFrame) for x in host.run_ms(500))
    assert twin.board.machine.nvic.taken > 0  # USART2 receive and DMA interrupts ran
    assert twin.board.dma.transfers > 1000 and twin.board.dma.errors == 0
