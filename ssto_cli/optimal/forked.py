"""A function run in a forked copy of this process, its value read back through a pipe.

The optimizer's starts on the first mesh are independent solves of one NLP from different
guesses (:func:`ssto_cli.optimal.optimize.run_optimize`); on a machine with a second core,
half of them are solved in a forked child while this process solves the others. The child
is a copy of this process at the fork (the problem, its transcription and the compiled
per-point derivatives already loaded), so it computes what this process would, bit for bit
(a test compares the two); only the values it returns cross the pipe, pickled.

POSIX only (``os.fork``): elsewhere :func:`fork_call` returns None and the caller does the
work itself. The child dies with its parent (Linux's parent-death signal), ends on SIGINT
and SIGTERM at once (the default action: the parent reports the interruption), and never
returns into the parent's code (``os._exit``).
"""

from __future__ import annotations

import contextlib
import os
import pickle
import select
import signal
import sys
from collections.abc import Callable
from typing import Any

__all__ = ["ForkedCall", "fork_call"]


class ForkedCall:
    """A call running in a forked child: :meth:`result` waits for its value."""

    def __init__(self, pid: int, fd: int) -> None:
        self.pid = pid
        self._fd: int | None = fd

    def ready(self) -> bool:
        """Whether :meth:`result` would not wait for the child's work (written, or ended)."""
        if self._fd is None:
            return True
        return bool(select.select([self._fd], [], [], 0.0)[0])

    def result(self) -> tuple[bool, Any]:
        """Wait for the child; (True, value), or (False, what went wrong in it)."""
        chunks = []
        assert self._fd is not None
        try:
            while chunk := os.read(self._fd, 1 << 20):
                chunks.append(chunk)
        finally:
            self._close()
        _, status = os.waitpid(self.pid, 0)
        self.pid = 0
        if not chunks:
            return False, f"the child ended without a value (wait status {status})"
        try:
            ok, value = pickle.loads(b"".join(chunks))
        except Exception as exc:  # a child killed while writing: a truncated pickle
            return False, f"the child's value could not be read: {exc!r}"
        return bool(ok), value

    def cancel(self) -> None:
        """End the child if it is still running (SIGKILL) and reap it; idempotent."""
        self._close()
        if self.pid:
            with contextlib.suppress(OSError):
                os.kill(self.pid, signal.SIGKILL)
            with contextlib.suppress(OSError):
                os.waitpid(self.pid, 0)
            self.pid = 0

    def _close(self) -> None:
        if self._fd is not None:
            with contextlib.suppress(OSError):
                os.close(self._fd)
            self._fd = None


def _die_with_parent() -> None:
    """Ask Linux to SIGKILL this process when its parent dies (PR_SET_PDEATHSIG)."""
    if not sys.platform.startswith("linux"):
        return
    with contextlib.suppress(Exception):
        import ctypes

        ctypes.CDLL(None, use_errno=True).prctl(1, int(signal.SIGKILL), 0, 0, 0)


def fork_call(fn: Callable[[], Any]) -> ForkedCall | None:
    """Run ``fn()`` in a forked child; None where this system cannot fork.

    The value of ``fn`` must pickle. An exception in the child comes back as
    ``(False, its repr)`` from :meth:`ForkedCall.result`, as does a child that died.
    """
    if not hasattr(os, "fork"):
        return None
    read_fd, write_fd = os.pipe()
    for stream in (sys.stdout, sys.stderr):  # nothing buffered is written twice
        with contextlib.suppress(Exception):
            stream.flush()
    try:
        pid = os.fork()
    except OSError:
        os.close(read_fd)
        os.close(write_fd)
        return None
    if pid == 0:  # the child: never returns
        code = 0
        try:
            os.close(read_fd)
            for signum in (signal.SIGINT, signal.SIGTERM):
                signal.signal(signum, signal.SIG_DFL)
            _die_with_parent()
            try:
                data = pickle.dumps((True, fn()), protocol=pickle.HIGHEST_PROTOCOL)
            except BaseException as exc:  # reported to the parent, which does the work
                data = pickle.dumps((False, repr(exc)))
            view = memoryview(data)
            while view:
                view = view[os.write(write_fd, view):]
        except BaseException:
            code = 1
        finally:
            os._exit(code)
    os.close(write_fd)
    return ForkedCall(pid, read_fd)
