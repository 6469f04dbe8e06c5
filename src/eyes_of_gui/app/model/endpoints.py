"""Where a running emulator can be opened: the pseudo-terminals and TCP ports that
``eyes-of-emulator --pty`` / ``--tcp`` processes of this user serve (no Qt; Linux's /proc).

A pty server keeps its terminal's slave side open, so its path is one of the process's file
descriptors (after stdin, stdout and stderr, which may be the user's own terminal); a TCP
server's address is on its command line. Elsewhere (no /proc) there are none to offer.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

PROC = Path("/proc")
_EMULATOR_MARKS = ("eyes-of-emulator", "eyes_of_gui.sim")
_FIRST_OWN_FD = 3


@dataclass(frozen=True)
class Endpoint:
    """A URL to open and the words for it in the port list."""

    url: str
    label: str


def running_emulators(proc: Path = PROC) -> list[Endpoint]:
    """The endpoints of the emulators running now, by process id."""
    found: list[Endpoint] = []
    try:
        pids = sorted(int(entry.name) for entry in proc.iterdir() if entry.name.isdigit())
    except OSError:
        return found
    for pid in pids:
        args = _command_line(proc / str(pid))
        if not args or not any(mark in arg for arg in args[:3] for mark in _EMULATOR_MARKS):
            continue
        if "--tcp" in args[:-1]:
            address = args[args.index("--tcp") + 1]
            found.append(Endpoint(f"socket://{address}", f"Emulator on TCP {address} "
                                                         f"(pid {pid})"))
        elif "--pty" in args:
            found.extend(Endpoint(path, f"Emulator on {path} (pid {pid})")
                         for path in _own_terminals(proc / str(pid)))
    return found


def _command_line(process: Path) -> list[str]:
    try:
        raw = (process / "cmdline").read_bytes()
    except OSError:
        return []
    return [part.decode(errors="replace") for part in raw.split(b"\0") if part]


def _own_terminals(process: Path) -> list[str]:
    """The pseudo-terminals the process holds open itself (not its stdin/out/err)."""
    paths = []
    try:
        fds = sorted(int(fd.name) for fd in (process / "fd").iterdir() if fd.name.isdigit())
    except OSError:
        return paths
    for fd in fds:
        if fd < _FIRST_OWN_FD:
            continue
        try:
            target = str((process / "fd" / str(fd)).readlink())
        except OSError:
            continue
        if target.startswith("/dev/pts/") and target not in paths:
            paths.append(target)
    return paths

