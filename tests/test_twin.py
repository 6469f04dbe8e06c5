"""The board twin: the unchanged NUCLEO-L476RG image on the emulated STM32L476 with its parts.

Each test boots the real image (``firmware/build/nucleo/eyes-of-nucleo.bin``, built by make)
and talks to it through USART2 as the ST-Link's virtual COM port would. Skipped in one line
without the ARM tools or unicorn.
"""

from __future__ import annotations

import pytest

from eyes_of_gui.protocol import framing
from eyes_of_gui.protocol import messages as m
from eyes_of_gui.protocol.codes import ErrorBits, SensorFlags
from eyes_of_gui.sim.config import EmulatorConfig, FaultConfig

pytest.importorskip("unicorn", reason="the board twin needs unicorn (pip install unicorn)")

from eyes_of_gui.conformance.report import FAIL
from eyes_of_gui.conformance.runner import run
from eyes_of_gui.protocol.transports import open_transport
from eyes_of_gui.sim.twin.image import TwinUnavailableError, nucleo_image
from eyes_of_gui.sim.twin.platform import NucleoTwin

NS_PER_MS = 1_000_000
try:
    IMAGE = nucleo_image()
except TwinUnavailableError as error:
    pytest.skip(str(error), allow_module_level=True)
BOUNDED_RULES = ("H-1", "H-2", "H-3", "A-1", "A-2", "A-3", "A-5", "F-2", "Q-1", "M-1", "M-5",
                 "P-4")
"""The conformance rules the suite checks on the twin (the whole tester takes about a minute
of CPU: README). A-4 is left out: it times answers by the wall clock, which on the twin
depends on how fast the machine runs it (the answers take 0.5-1 ms of device time)."""


@pytest.fixture(scope="module")
def image() -> bytes:
    return IMAGE


class Host:
    """The PC's end of the virtual COM port: commands out, decoded messages back."""

    def __init__(self, twin: NucleoTwin) -> None:
        self.twin = twin
        self.decoder = framing.StreamDecoder(max_payload=framing.ABSOLUTE_MAX_PAYLOAD)
        self.seq = 0
        self.messages: list[m.Message] = []

    def boot(self, within_ms: float = 3000.0) -> list[m.Message]:
        """Power on and run until the board's first message (the clock waits for the LSE)."""
        seen: list[m.Message] = []
        for _ in range(round(within_ms / 10)):
            seen += self.run_ms(10.0)
            if seen:
                break
        assert seen, "the board sent nothing"
        return seen + self.run_ms(300.0)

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
    booted = host.boot()
    assert twin.board.rcc.sysclk_hz == 80_000_000
    assert twin.board.rcc.msi_locked_to_lse  # MSI PLL mode on the NUCLEO's 32.768 kHz LSE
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


def _frames(messages: list[m.Message]) -> list[m.StereoFrame]:
    return [x for x in messages if isinstance(x, m.StereoFrame)]


def test_every_pixel_is_read_valid_and_the_dump_starts_at_its_start_of_frame(image):
    """Defect 1: a pixel was read once per 650 us slot and kept without Data_Valid; the
    grabber gives one pixel per 667 us sensor frame, so some reads came back invalid."""
    twin = NucleoTwin(EmulatorConfig(), image=image)
    host = Host(twin)
    host.boot()
    frames = _frames(host.run_ms(1200))[1:]  # the first frame may have started before boot
    assert len(frames) >= 4
    for frame in frames:
        for sensor in (frame.left, frame.right):
            assert sensor.flags & SensorFlags.SOF_SEEN, frame.frame_id
            assert sensor.flags & SensorFlags.ALL_VALID, frame.frame_id
            assert not sensor.flags & SensorFlags.TIMEOUT
    for sensor in twin.board.sensors:  # each pixel of the stream was taken once, in order
        assert sensor.pixel_reads - sensor.invalid_pixel_reads >= 324 * len(frames)


def test_the_attitude_comes_back_from_the_storm32_without_lost_bytes(image):
    """Defect 2: USART1 was polled from the main loop while a pixel pair blocked it for
    about 270 us; at 115200 baud a byte comes every 87 us, so replies were lost."""
    twin = NucleoTwin(EmulatorConfig(), image=image)
    host = Host(twin)
    host.boot()
    seen = host.run_ms(1500)
    assert twin.board.storm32.commands[6] > 50  # CMD_GETDATAFIELDS asked for, about 100/s
    assert twin.board.usart1.overruns == 0
    attitudes = [x for x in seen if isinstance(x, m.Attitude)]
    assert len(attitudes) > 50
    statuses = [x for x in seen if isinstance(x, m.Status)]
    assert statuses and not statuses[-1].error_bits & ErrorBits.IMU


def test_an_unplugged_sensor_is_reported_and_its_frames_flagged(image):
    """Defect 3: an unplugged sensor's SDIO floats to the pull-up and reads 0xFF, which passed
    for SOF + Data_Valid + 63; nothing checked that the sensor was there."""
    twin = NucleoTwin(EmulatorConfig(faults=FaultConfig(dead_sensor="left")), image=image)
    host = Host(twin)
    host.boot()
    seen = host.run_ms(2500)
    statuses = [x for x in seen if isinstance(x, m.Status)]
    assert statuses[-1].error_bits & ErrorBits.SENSOR_LEFT
    assert not statuses[-1].error_bits & ErrorBits.SENSOR_RIGHT
    frames = _frames(seen)[1:]
    assert frames
    for frame in frames:
        assert frame.left.flags & SensorFlags.TIMEOUT
        assert not frame.left.flags & SensorFlags.ALL_VALID
        assert frame.left.squal <= 159  # never the pull-up's 255
        assert frame.right.flags & SensorFlags.ALL_VALID


def test_the_sensor_port_keeps_the_datasheet_timings(image):
    """No violation of tSWW, tSWR, tSRW/tSRR, tSRAD, power-up, and no SDIO contention: the MCU
    drives SDIO only once the sensor has let it go (after SCK falls)."""
    twin = NucleoTwin(EmulatorConfig(), image=image)
    host = Host(twin)
    host.boot()
    host.run_ms(800)
    assert twin.sensor_violations() == {}


def test_the_conformance_tester_passes_the_twin(image):
    port = open_transport("emulator://?board=nucleo&speed=max")
    try:
        report = run(port, name="board twin", only=BOUNDED_RULES)
    finally:
        port.close()
    assert not [r.rule_id for r in report.results if r.outcome == FAIL]
    assert {r.rule_id for r in report.results} >= set(BOUNDED_RULES)


def test_store_writes_the_parameter_page_of_a_virgin_part_and_load_reads_it_back(image):
    """A virgin STM32L476 leaves its first power-on with FLASH_SR.OPTVERR set; an erase or a
    program started with it set fails with PGSERR (RM0351 3.3.8), so it must be cleared. And
    the data cache, which kept the blank page's length word read at boot, must be reset after
    the program, or LOAD reads "no record"."""
    twin = NucleoTwin(EmulatorConfig(), image=image)
    host = Host(twin)
    host.boot()
    host.command(m.SetParam(m.ParamId.SPEED_LIMIT_DPS, 25))
    stored = host.command(m.ParamStorage(m.StorageAction.STORE), within_ms=200)
    assert isinstance(_answer(stored, host.seq), m.Ack)
    assert twin.board.flash.erases == 1 and twin.board.flash.programs > 2
    host.command(m.SetParam(m.ParamId.SPEED_LIMIT_DPS, 40))
    assert isinstance(_answer(host.command(m.ParamStorage(m.StorageAction.LOAD)), host.seq), m.Ack)
    seen = host.command(m.GetParam(m.ParamId.SPEED_LIMIT_DPS))
    assert next(x for x in seen if isinstance(x, m.ParamValue)).value == 25


def test_transmission_goes_on_after_a_dma_transfer_error(image):
    """A transfer error disables the DMA channel (RM0351 11.4.7); the host link must restart
    it instead of waiting for a transfer-complete that never comes."""
    twin = NucleoTwin(EmulatorConfig(), image=image)
    host = Host(twin)
    host.boot()
    twin.board.dma.fail_next_transfer()
    host.run_ms(100)
    assert twin.board.dma.errors == 1
    assert _frames(host.run_ms(700))
    assert isinstance(_answer(host.command(m.Ping()), host.seq), m.Ack)


def test_a_move_turns_the_gimbal_through_the_pwm_and_the_imu_reports_it(image):
    """MOVE E 5 deg: the port's TIM3 pulse on PB0 (yaw) changes, the STorM32 model turns the
    gimbal's physics to it, and the yaw of the IMU comes back in ATTITUDE over USART1."""
    twin = NucleoTwin(EmulatorConfig(), image=image)
    host = Host(twin)
    host.boot()
    before = twin.board.storm32.pulses_us[3]
    assert isinstance(_answer(host.command(m.Move(m.Direction.E, 500)), host.seq), m.Ack)
    seen = host.run_ms(1500)
    assert twin.board.storm32.pulses_us[3] != before
    yaws = [x.yaw_deg for x in seen if isinstance(x, m.Attitude)]
    assert abs(yaws[-1] - 5.0) < 0.5 and abs(yaws[0]) < abs(yaws[-1])
