"""Eyes OF: monitor, drive and emulate the Eyes OF optical-flow gimbal platform.

Sub-packages, each importing only those below it (import-linter checks it; only ``app``
imports Qt): ``app`` (the desktop application) on top; ``sim`` (the platform emulator) and
``recording`` (recordings, replay, export) and ``conformance`` (the protocol tester);
``step_fit`` (the step-response fit shared by both); ``flow`` (the optical-flow algorithms)
and ``protocol`` (the UART protocol, links and ports) at the bottom. ``docs/architecture.md``
draws it.
"""

__version__ = "0.1.0"
