"""DeviceIdentity: whether a reopened port answers with the device that was lost."""

from __future__ import annotations

from eyes_of_gui.protocol import messages as m
from eyes_of_gui.protocol.identity import DeviceIdentity, device_change
from eyes_of_gui.protocol.ports import PortInfo

BOARD = m.HelloReply(1, 0, "1.0.0", 18, 18, 6, 2, 0x3F, 1024, "Eyes OF")
USB = PortInfo("/dev/ttyACM0", "STM32 STLink", 0x0483, 0x374B, "066DFF", True)


def _usb(serial_number: str | None) -> PortInfo:
    return PortInfo(USB.device, USB.description, USB.vid, USB.pid, serial_number, True)


def test_the_same_board_is_no_change():
    lost = DeviceIdentity.of(BOARD, USB)
    assert device_change(lost, DeviceIdentity.of(BOARD, USB)) is None


def test_another_firmware_or_name_is_another_device():
    lost = DeviceIdentity.of(BOARD, None)
    newer = DeviceIdentity.of(m.HelloReply(1, 0, "1.2.0", 18, 18, 6, 2, 0x3F, 1024, "Eyes OF"),
                              None)
    assert device_change(lost, newer) == "Eyes OF firmware 1.2.0 (was Eyes OF firmware 1.0.0)"
    other = DeviceIdentity.of(m.HelloReply(1, 0, "1.0.0", 18, 18, 6, 2, 0x3F, 1024, "logger"),
                              None)
    assert device_change(lost, other) == "logger firmware 1.0.0 (was Eyes OF firmware 1.0.0)"


def test_another_usb_serial_number_is_another_device():
    change = device_change(DeviceIdentity.of(BOARD, USB), DeviceIdentity.of(BOARD, _usb("0A1")))
    assert change == ("Eyes OF firmware 1.0.0, USB SN 0A1 "
                      "(was Eyes OF firmware 1.0.0, USB SN 066DFF)")


def test_a_device_that_no_longer_answers_hello_is_not_taken_for_the_one_lost():
    change = device_change(DeviceIdentity.of(BOARD, None), DeviceIdentity.of(None, None))
    assert change == "a device that did not answer HELLO (was Eyes OF firmware 1.0.0)"


def test_what_was_not_known_of_the_lost_device_proves_nothing():
    silent = DeviceIdentity.of(None, _usb(None))
    assert device_change(silent, DeviceIdentity.of(BOARD, USB)) is None
    assert device_change(None, DeviceIdentity.of(BOARD, USB)) is None
