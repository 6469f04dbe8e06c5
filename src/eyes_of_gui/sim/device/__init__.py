"""The device's firmware in the emulator: the C core of ``firmware/`` through its host port.

``binding.CFirmware`` is the device ``sim.core.Emulator`` runs; ``library`` loads the core's
host library, which the install compiled into this package (an install without it gets a
one-line ``FirmwareUnavailableError``, a ``ValueError`` saying what to do); ``pure`` calls the
core's pure functions (codec, flow, fusion, tracking law) for the tests and benchmarks.
"""
