"""One sweep at a time in a sweep directory: an advisory lock on ``DIR/.sweep.lock``.

Two ``ssto sweep`` runs on one directory would both run every case and overwrite each
other's logs, results and summaries. :func:`sweep_lock` takes an exclusive ``flock`` on the
lock file for as long as the sweep runs; a second sweep finds it held and is refused with the
holder named (process id, host, start time and command line, which the holder writes into
the file). The kernel releases the lock when the holder exits, however it ends (SIGKILL
included), so a stale lock file never blocks a later sweep. ``flock`` is local to a machine:
on a network file system two hosts may not see each other's lock.
"""

from __future__ import annotations

import contextlib
import os
import shlex
import socket
import sys
from collections.abc import Iterator
from datetime import UTC, datetime
from pathlib import Path
from typing import Final

__all__ = ["LOCK_NAME", "SweepLocked", "sweep_lock"]

LOCK_NAME: Final[str] = ".sweep.lock"
"""The lock file in a sweep directory."""


class SweepLocked(RuntimeError):
    """The sweep directory is in use by another sweep (the message names it)."""


@contextlib.contextmanager
def sweep_lock(directory: Path) -> Iterator[Path]:
    """Hold the lock of a sweep directory (created if missing) while the block runs.

    Only :func:`ssto_cli.batch.sweep.run_sweep` takes it. Not re-entrant: a second take,
    even from the same process, is refused like another sweep's.

    Raises
    ------
    SweepLocked
        When another sweep holds it.
    """
    import fcntl

    directory = Path(directory).resolve()
    directory.mkdir(parents=True, exist_ok=True)
    path = directory / LOCK_NAME
    fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.pread(fd, 2000, 0).decode("utf-8", "replace").strip() or "unknown"
            raise SweepLocked(f"{directory}: in use by another sweep ({holder}); wait for it "
                              "to finish or stop it, or give another --out") from None
        stamp = datetime.now(UTC).strftime("%Y-%m-%dT%H:%M:%SZ")
        text = (f"pid {os.getpid()} on {socket.gethostname()} since {stamp}: "
                f"{shlex.join(sys.argv)[:300]}\n").encode()
        os.ftruncate(fd, 0)
        os.pwrite(fd, text, 0)
        try:
            yield path
        finally:
            with contextlib.suppress(OSError):
                os.ftruncate(fd, 0)
    finally:
        os.close(fd)  # releases the lock
