"""The process a command runs in: interrupts (SIGINT, SIGTERM) and the death of a parent.

:func:`install` (called by :func:`ssto_cli.cli.main`) makes SIGINT (Ctrl-C) and SIGTERM (a
batch scheduler's stop) end any command within a second or two with exit code 130, one line
on stderr and no result written (an existing result file is left as it was, since results are
written to a temporary file and renamed only when complete):

- the first signal asks a running IPOPT solve to stop at its next iteration
  (:func:`ssto_cli.ocp.nlp.request_stop`; CasADi would otherwise swallow the interrupt and
  return a failed solve, which a multi-start drops and the final solve reports as a failed
  result), and raises :class:`Interrupted` (a ``KeyboardInterrupt``) in the main thread;
- a second signal while the first is being handled ends the process at once.

A case process of ``ssto sweep`` is started with :data:`PARENT_ENV` naming its parent; it
then stops (as on SIGTERM) when that parent dies, even by SIGKILL, instead of running on as
an orphan that keeps writing into the sweep directory.
"""

from __future__ import annotations

import contextlib
import gc
import os
import signal
import sys
import threading
from typing import Any, Final

__all__ = [
    "EXIT_INTERRUPTED",
    "PARENT_ENV",
    "Interrupted",
    "install",
    "interrupt_message",
    "mark_reported",
    "pause_collection",
    "raise_if_interrupted",
    "received",
    "resume_collection",
]

EXIT_INTERRUPTED: Final[int] = 130
"""Exit code of a command stopped by SIGINT or SIGTERM (128 + SIGINT, the shell's usage)."""

PARENT_ENV: Final[str] = "SSTO_PARENT_PID"
"""Environment variable naming the process whose death stops this one."""

_SIGNALS: Final[tuple[int, ...]] = (signal.SIGINT, signal.SIGTERM)
_state: dict[str, Any] = {"signal": None, "reported": False}


class Interrupted(KeyboardInterrupt):
    """A command stopped by a signal (SIGINT or SIGTERM)."""

    def __init__(self, signum: int) -> None:
        self.signum = signum
        super().__init__(signal.Signals(signum).name)


def _handle(signum: int, frame: object) -> None:
    if _state["signal"] is not None:  # a second signal: the first is being handled; stop now
        os._exit(EXIT_INTERRUPTED)
    _state["signal"] = signum
    nlp = sys.modules.get("ssto_cli.ocp.nlp")  # loaded only by commands that solve NLPs
    if nlp is not None:
        nlp.request_stop()
    raise Interrupted(signum)


def received() -> int | None:
    """The signal that interrupted this process, or None."""
    return _state["signal"]


def raise_if_interrupted() -> None:
    """Raise :class:`Interrupted` again if a signal came and its exception was lost.

    Python cannot raise the handler's exception where it arrives inside a weakref callback
    or a ``__del__`` (it prints "Exception ignored in ..." and goes on): a command that waits
    on workers calls this after each wait (at most a second apart), so that a lost interrupt
    still stops it.
    """
    if _state["signal"] is not None:
        raise Interrupted(_state["signal"])


def mark_reported() -> None:
    """Say that the command has reported its interruption itself (no generic line then)."""
    _state["reported"] = True


def interrupt_message() -> str | None:
    """The one line to print for an interrupted command.

    None when the process was not interrupted or the command has reported it itself.
    """
    signum = _state["signal"]
    if signum is None or _state["reported"]:
        return None
    return (f"ssto: interrupted ({signal.Signals(signum).name}); stopped, no result written "
            "(an existing one is left as it was)")


def pause_collection() -> None:
    """Switch Python's cyclic garbage collector off for a command's start-up.

    The start-up (the modules a command imports, its options parsed, its case loaded and
    checked) makes hundreds of thousands of objects, nearly all kept for the whole run; the
    collector, run every 700 allocations, traversed them about 140 times in a warm
    ``optimize`` or a ``reduce`` (50-70 ms of CPU, docs/benchmarks.md) and freed next to
    nothing. :func:`resume_collection` switches it back on. No effect when the collector is
    already off.
    """
    if gc.isenabled():
        gc.disable()
        _state["gc_paused"] = True


def resume_collection() -> None:
    """End :func:`pause_collection`: what start-up made is frozen, the collector switched on.

    ``gc.freeze`` moves every object alive now out of the collector's generations, so the
    collections of the run do not traverse them again. Does nothing unless the collector
    was paused by :func:`pause_collection` (a command run in-process by a test or from
    Python leaves the collector as it was); calling it twice is harmless.
    """
    if _state.pop("gc_paused", False):
        gc.freeze()
        gc.enable()


def _parent_alive(pid: int) -> bool:
    return os.getppid() == pid


def _watch_parent(pid: int, period: float = 0.5) -> None:
    stop = threading.Event()
    while not stop.wait(period):
        if not _parent_alive(pid):
            with contextlib.suppress(OSError):
                os.kill(os.getpid(), signal.SIGTERM)
            return


def _parent_death_signal() -> None:
    """Ask Linux to send SIGTERM when the parent dies (prctl PR_SET_PDEATHSIG), if it can."""
    if not sys.platform.startswith("linux"):
        return
    with contextlib.suppress(Exception):
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, int(signal.SIGTERM), 0, 0, 0)  # 1: PR_SET_PDEATHSIG


def install() -> None:
    """Install the SIGINT and SIGTERM handlers; follow the parent named by :data:`PARENT_ENV`.

    Call from the main thread. The parent is followed twice over: the kernel's parent-death
    signal where there is one, and a thread that checks every half second that the parent
    is still this process's parent (a dead parent's children are re-parented).
    """
    for signum in _SIGNALS:
        signal.signal(signum, _handle)
    parent = os.environ.get(PARENT_ENV, "")
    if parent.isdigit():
        pid = int(parent)
        _parent_death_signal()
        if not _parent_alive(pid):  # died before the request was made
            os.kill(os.getpid(), signal.SIGTERM)
        threading.Thread(target=_watch_parent, args=(pid,), name="ssto-parent-watch",
                         daemon=True).start()
