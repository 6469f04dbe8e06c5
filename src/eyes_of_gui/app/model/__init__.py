"""The app's logic that needs no Qt (any thread unless a module says otherwise): the telemetry
hand-over and device clock, the display's snapshot, the words of commands and messages, the
parameter list, jobs and profiles, the emulator endpoints. Kept free of Qt by an import
contract (pyproject.toml), so it is tested and reused without a display."""
