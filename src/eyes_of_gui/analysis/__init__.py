"""Analysis shared by the emulator and the app: numpy only, no Qt, no device.

- ``step_fit``: the first-order fit of a gimbal step response (paper Fig. 14), used by the
  emulator's ``step`` experiment and by the app's PID-panel step test, so both report the same
  time constant for the same response.
"""
