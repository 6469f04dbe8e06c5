"""The STM32 firmware of the platform, event by event (paper IV-B, Fig. 5).

SENSOR RESET, then per frame TRIGGER FRAME (t3), REQ READ FRAME / READING FRAME for every
pixel, and PROCESSING, where the flow sums accumulated during the readout are solved in
integers, the two cameras fused, and the control law turns the fused flow into the gimbal
correction, sent to the STorM32 on its next 50 Hz RC frame. Every command of the protocol is
answered; STEREO_FRAME, FLOW, ATTITUDE and STATUS stream through the UART model.

One module per job, wired together by ``Firmware`` (``device``: modes, counters, parameters,
the event schedule): ``acquisition`` (the readout of both sensors), ``flow_pipeline`` (the
reference and the pipelined flow), ``control`` (tracking law, RC line, gimbal parameters),
``commands`` (the handler table, NAKs, the retransmission cache), ``telemetry`` (sequence
numbers, transmit buffer, ATTITUDE), ``identity`` (HELLO_REPLY), ``units`` (rounding). Runs on
the thread that drives the emulator core; no threads, no clock of its own.
"""

from eyes_of_gui.sim.firmware.device import Firmware

__all__ = ["Firmware"]
