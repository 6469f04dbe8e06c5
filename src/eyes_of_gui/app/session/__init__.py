"""The session with one source (a device, the emulator or a recording), behind the widgets.

``bridge`` owns the ``Link`` and its connect worker; ``telemetry`` hands messages from the
link's reader thread to the GUI thread; ``display`` drains them into the views once per tick;
``command_queue`` and ``command_sender`` send commands in order, off the GUI thread.
"""
