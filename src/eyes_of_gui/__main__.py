"""``python -m eyes_of_gui`` and the ``eyes-of-gui`` command: start the desktop app.

Ctrl-C is caught before anything heavy is imported: whenever it comes (importing Qt, building
the window, or later) the app ends quietly with exit status 130, closing its window as by its
close button once there is one (``app.cli``).
"""

from __future__ import annotations

import signal
import sys
import threading
from collections.abc import Sequence

EXIT_INTERRUPTED = 130


def main(argv: Sequence[str] | None = None) -> int:
    interrupted = threading.Event()
    signal.signal(signal.SIGINT, lambda *_: interrupted.set())
    try:
        from eyes_of_gui.app import cli  # noqa: PLC0415 - after the Ctrl-C handler is in place

        return cli.main(argv, interrupted=interrupted)
    except KeyboardInterrupt:
        return EXIT_INTERRUPTED
    finally:
        if interrupted.is_set():
            sys.stderr.write("eyes-of-gui: interrupted\n")


__all__ = ["main"]

if __name__ == "__main__":
    sys.exit(main())
