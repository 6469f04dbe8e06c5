"""Whether a reopened link found the device it lost, or another one that took its port.

After an unplug, whatever answers on the freed path is reopened: the same board, or another board
or program. HELLO_REPLY carries no serial number, so a device is known by what it says of itself
(its name and firmware version) and, on a USB port, by the port's serial number. Used by the Link
on the thread that reopens it.
"""

from __future__ import annotations

from dataclasses import astuple, dataclass

from eyes_of_gui.protocol.messages import HelloReply
from eyes_of_gui.protocol.ports import PortInfo


@dataclass(frozen=True)
class DeviceIdentity:
    """What tells one device from another; None where it is not known."""

    device_name: str | None
    firmware_version: str | None
    usb_serial: str | None

    @classmethod
    def of(cls, device_info: HelloReply | None, port_info: PortInfo | None) -> DeviceIdentity:
        """The identity a handshake (None: no answer) and a port's USB identity give."""
        return cls(
            device_info.device_name if device_info is not None else None,
            device_info.firmware_version if device_info is not None else None,
            port_info.serial_number if port_info is not None else None,
        )

    def differs_from(self, lost: DeviceIdentity) -> bool:
        """Whether this is not the device ``lost``: something known of ``lost`` is different
        here (also when this device doesn't tell it); what wasn't known of it proves nothing."""
        return any(was is not None and now != was
                   for was, now in zip(astuple(lost), astuple(self), strict=True))

    def describe(self) -> str:
        """One phrase: ``Eyes OF firmware 1.0.0, USB SN 066DFF``."""
        if self.device_name is None:
            who = "a device that did not answer HELLO"
        else:
            who = f"{self.device_name} firmware {self.firmware_version}"
        return f"{who}, USB SN {self.usb_serial}" if self.usb_serial else who


def device_change(lost: DeviceIdentity | None, found: DeviceIdentity) -> str | None:
    """``found``, and what ``lost`` was, in one phrase when they are different devices; None
    when ``found`` may be ``lost`` (or nothing was known of the device lost)."""
    if lost is None or not found.differs_from(lost):
        return None
    return f"{found.describe()} (was {lost.describe()})"
