"""Where a run may write: output paths checked before any work, and stale temporaries.

A run writes its result with :func:`ssto_cli.io.results.write_result` (a temporary file
renamed into place) and its figures into a directory. Both are checked here before the
computation starts, so that a run that cannot write its output stops at once with exit code 2
instead of computing for minutes and then failing, and so that ``--out`` can never replace an
input of the run (the case file, the vehicle file, a deck) or something that is not a regular
file (a FIFO, a device node, a directory).

A process killed while it writes leaves its temporary file ``.<name>.tmp-<host>-<pid>``
behind; :func:`remove_stale_temporaries` removes those of processes that are gone, and every
write calls it for its own target.
"""

from __future__ import annotations

import contextlib
import os
import socket
import stat
import tempfile
from collections.abc import Iterable
from pathlib import Path

__all__ = [
    "OutputPathError",
    "check_output_directory",
    "check_output_file",
    "remove_stale_temporaries",
    "run_inputs",
    "temporary_path",
]


class OutputPathError(Exception):
    """An output path the run must not or cannot write (the message names it)."""


def _kind(mode: int) -> str:
    for test, name in ((stat.S_ISDIR, "a directory"), (stat.S_ISFIFO, "a FIFO"),
                       (stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"),
                       (stat.S_ISSOCK, "a socket")):
        if test(mode):
            return name
    return "not a regular file"


def _same_file(a: Path, b: Path) -> bool:
    try:
        return os.path.samefile(a, b)
    except OSError:
        return False


def _cannot_create_in(directory: Path) -> str | None:
    """Why no file can be created in ``directory`` (a read-only file system, say), or None.

    ``os.access`` answers yes to a process that may write anywhere (root) and knows nothing of
    read-only mounts or of ``/proc``: a hidden file is created and removed to be sure.
    """
    try:
        fd, probe = tempfile.mkstemp(prefix=".ssto-write-check-", dir=directory)
    except OSError as exc:
        return exc.strerror or str(exc)
    os.close(fd)
    with contextlib.suppress(OSError):
        os.unlink(probe)
    return None


def _writable_directory(directory: Path, option: str, what: str) -> None:
    if not directory.is_dir():
        if directory.exists():
            raise OutputPathError(f"{what}: {directory} is not a directory; expected {option} "
                                  "in an existing directory")
        raise OutputPathError(f"{what}: the directory {directory} does not exist; expected "
                              f"{option} to name a file in an existing directory")
    if not os.access(directory, os.W_OK | os.X_OK):
        raise OutputPathError(f"{what}: the directory {directory} is not writable; expected "
                              f"{option} in a directory you can write to")
    if why := _cannot_create_in(directory):
        raise OutputPathError(f"{what}: cannot create a file in {directory} ({why}); expected "
                              f"{option} in a directory you can write to")


def check_output_file(path: Path, inputs: Iterable[Path] = (), option: str = "--out") -> None:
    """Check that a run may write its result file at ``path``; raise if not.

    Parameters
    ----------
    path
        The result file to be written (it may exist: a regular file is replaced).
    inputs
        Files the run reads (:func:`run_inputs`); ``path`` must be none of them.
    option
        The option that gave ``path``, for the message.

    Raises
    ------
    OutputPathError
        When ``path`` exists and is not a regular file, is one of ``inputs`` (also through a
        link), or its directory is missing or not writable.
    """
    path = Path(path)
    try:
        mode = os.stat(path).st_mode
    except FileNotFoundError:
        mode = None
    except OSError as exc:
        raise OutputPathError(f"{option} {path}: cannot be checked ({exc.strerror or exc})"
                              ) from None
    if mode is not None and not stat.S_ISREG(mode):
        raise OutputPathError(f"{option} {path}: is {_kind(mode)}; expected the path of a result "
                              "file (.h5) to create or replace")
    for source in inputs:
        if mode is not None and _same_file(path, source):
            raise OutputPathError(f"{option} {path}: is {source}, an input of this run; expected "
                                  "another path for the result")
    _writable_directory(path.parent, option, f"{option} {path}")


def check_output_directory(directory: Path, option: str = "--plot") -> None:
    """Check that ``directory`` exists and is writable, or can be created; raise if not.

    Nothing is created: the nearest existing ancestor must be a writable directory.
    """
    directory = Path(directory)
    if directory.exists():
        if not directory.is_dir():
            raise OutputPathError(f"{option} {directory}: exists and is not a directory; "
                                  "expected a directory for the output")
        if not os.access(directory, os.W_OK | os.X_OK):
            raise OutputPathError(f"{option} {directory}: the directory is not writable")
        if why := _cannot_create_in(directory):
            raise OutputPathError(f"{option} {directory}: cannot create a file in it ({why})")
        return
    ancestor = directory.absolute().parent
    while not ancestor.exists():
        ancestor = ancestor.parent
    if not ancestor.is_dir():
        raise OutputPathError(f"{option} {directory}: {ancestor} is not a directory; cannot "
                              "create the directory")
    if not os.access(ancestor, os.W_OK | os.X_OK):
        raise OutputPathError(f"{option} {directory}: cannot be created ({ancestor} is not "
                              "writable)")
    if why := _cannot_create_in(ancestor):
        raise OutputPathError(f"{option} {directory}: cannot be created in {ancestor} ({why})")


def run_inputs(case_path: Path, config: object) -> list[Path]:
    """The files a case run reads: the case file, its vehicle file and the vehicle's decks.

    ``config`` is the checked :class:`ssto_cli.io.schema.CaseConfig` of the case.
    """
    inputs = [Path(case_path)]
    vehicle = getattr(config, "vehicle_path", lambda _p: None)(Path(case_path))
    if vehicle is None:
        return inputs
    inputs.append(vehicle)
    from ssto_cli.io.vehicle_config import AERO_MODELS, load_vehicle_file

    try:
        vc = load_vehicle_file(vehicle)
    except Exception:  # noqa: BLE001 - a vehicle that loaded once; only its decks are wanted
        return inputs
    if vc.aero.model not in AERO_MODELS:
        inputs.append(vehicle.parent / vc.aero.model)
    deck = getattr(vc.engine, "deck", None)
    if deck:
        inputs.append(vehicle.parent / deck)
    return inputs


# --- temporaries ----------------------------------------------------------------------------
_HOST = socket.gethostname().replace("-", "_") or "host"


def temporary_path(path: Path) -> Path:
    """The temporary name a file is written under before it is renamed to ``path``.

    ``.<name>.tmp-<host>-<pid>``: hidden, and naming the process, so that a later write can
    tell a temporary of a process that is gone (:func:`remove_stale_temporaries`).
    """
    path = Path(path)
    return path.with_name(f".{path.name}.tmp-{_HOST}-{os.getpid()}")


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def remove_stale_temporaries(path: Path) -> list[Path]:
    """Remove the temporaries of ``path`` left by processes of this host that are gone.

    Temporaries of other hosts (a shared file system) and of live processes are kept.

    Returns
    -------
    list of Path
        The files removed.
    """
    path = Path(path)
    prefix = f".{path.name}.tmp-"
    removed = []
    with contextlib.suppress(OSError):
        for entry in os.scandir(path.parent):
            if not entry.name.startswith(prefix):
                continue
            host, _, pid = entry.name[len(prefix):].rpartition("-")
            if host not in (_HOST, ""):  # "": the name of earlier versions, .NAME.tmp-PID
                continue
            if not pid.isdigit() or _alive(int(pid)):
                continue
            with contextlib.suppress(OSError):
                os.unlink(entry.path)
                removed.append(Path(entry.path))
    return removed
