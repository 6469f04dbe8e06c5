"""The device's firmware in the emulator: the C core of ``firmware/`` through its host port.

``binding.CFirmware`` is the device ``sim.core.Emulator`` runs; ``library`` builds and loads
the core's host library on first use (a machine without a C compiler gets a one-line
``FirmwareUnavailableError``, a ``ValueError`` saying what to install); ``pure`` calls the
core's pure functions (codec, flow, fusion, tracking law) for the tests and benchmarks.
"""
