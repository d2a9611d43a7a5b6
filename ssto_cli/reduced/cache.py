"""A disk cache of slow trajectories, keyed by the digest of everything they depend on.

A guided flight follows the reduced-order trajectory of its case (:func:`reduced_trajectory`),
which takes longer to compute than to read. :func:`cached_reduced_trajectory` stores each one
under the SHA-256 of

* what the march reads: the case's initial state, limits, target and vehicle, and the model
  (vehicle with its aerodynamic and engine decks, atmosphere, constants), as their pickled
  bytes;
* the order and the number of energy steps;
* the code: every source and data file of the ``ssto_cli`` package (more than the march
  imports, so that an import added later cannot be missed: the slow control reads
  ``ssto_cli.results``), and the versions of Python, numpy, scipy and CasADi.

A changed input, default or line of that code gives another digest, so a stored trajectory is
never returned for anything but the computation that produced it. Objects that cannot be
pickled are not cached (computed each time). A damaged or unreadable entry is computed again
and replaced. Entries are written to a temporary file in the cache directory and renamed into
place (``os.replace``), so a reader never sees a partial file and concurrent writers of the same
entry leave one complete copy.

Where: ``$SSTO_CACHE_DIR`` if set, else ``$XDG_CACHE_HOME/ssto-cli/slow`` (by default
``~/.cache/ssto-cli/slow``; :func:`ssto_cli.numerics.cachedir.cache_directory`).
``SSTO_CACHE_DIR=off`` switches the cache off. Entries are small (about 40 kB); deleting the
directory is always safe. Its ``native`` subdirectory holds the slow control's Eq. (21)
compiled to machine code (:func:`ssto_cli.numerics.compiled.native`), built by the first
process that needs it; its ``splines`` subdirectory the fitted splines' coefficients
(:mod:`ssto_cli.numerics.spline`).
"""

from __future__ import annotations

import hashlib
import os
import pickle
import platform
import tempfile
import zipfile
from collections.abc import Callable
from functools import lru_cache
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np
import scipy

from ssto_cli.model.case import Case
from ssto_cli.model.dynamics import AscentModel
from ssto_cli.numerics.cachedir import CACHE_ENV, cache_directory
from ssto_cli.reduced.reduce import ReducedTrajectory, reduced_trajectory
from ssto_cli.results.record import package_digest

__all__ = ["CACHE_ENV", "NATIVE_ENV", "cache_directory", "cached_reduced_trajectory",
           "native_directory",
           "trajectory_digest"]

NATIVE_ENV = "SSTO_NATIVE_DIR"
"""Environment variable naming the directory of the compiled functions (default: the cache
directory's ``native``)."""
FORMAT = "slow-trajectory-1"
"""Version of the entries' layout (part of the digest)."""
_PACKAGES: tuple[str, ...] | None = None
"""The subpackages of ``ssto_cli`` whose code is hashed (None: the whole package)."""


def native_directory() -> Path | None:
    """Where the compiled functions are kept: ``native`` in the cache directory.

    The slow control's Eq. (21) and the guided flight's functions
    (:mod:`ssto_cli.guidance.functions`). ``$SSTO_NATIVE_DIR``, if set, names another place
    (the libraries are named by the digest of their source, so any number of caches can share
    one). None when the cache is off (the functions then run in CasADi's virtual machine).
    """
    directory = cache_directory()
    if directory is None:
        return None
    other = os.environ.get(NATIVE_ENV)
    return Path(other) if other else directory / "native"


@lru_cache(maxsize=1)
def code_digest() -> str:
    """SHA-256 of the code the slow trajectory depends on (sources, data, library versions)."""
    h = hashlib.sha256()
    for name in (FORMAT, platform.python_version(), np.__version__, scipy.__version__,
                 ca.__version__, package_digest(_PACKAGES)):
        h.update(name.encode() + b"\0")
    return h.hexdigest()


def trajectory_digest(case: Case, model: AscentModel, order: int, steps: int) -> str | None:
    """Digest of one slow-trajectory computation, or None when its inputs cannot be pickled."""
    try:
        inputs = pickle.dumps((case.initial, case.constraints, case.target, case.vehicle, model,
                               int(order), int(steps)), protocol=4)
    except (pickle.PicklingError, TypeError, AttributeError):
        return None
    h = hashlib.sha256(code_digest().encode())
    h.update(inputs)
    return h.hexdigest()


def _read(path: Path) -> ReducedTrajectory | None:
    try:
        with np.load(path, allow_pickle=False) as f:
            arrays = {k[2:]: np.array(f[k]) for k in f.files if k.startswith("a/")}
            return ReducedTrajectory(arrays, bool(f["success"]), str(f["message"]),
                                     int(f["order"]))
    except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile):
        return None


def _write(path: Path, rt: ReducedTrajectory) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=path.stem, suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            entries: dict[str, Any] = {f"a/{k}": v for k, v in rt.arrays.items()}
            np.savez(f, success=rt.success, message=rt.message, order=rt.order, **entries)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def cached_reduced_trajectory(
    case: Case, model: AscentModel, order: int = 0, steps: int = 240,
    progress: Callable[[int, int], None] | None = None, directory: Path | None = None,
) -> tuple[ReducedTrajectory, Path | None]:
    """:func:`reduced_trajectory`, read from the cache when this computation is stored there.

    Parameters
    ----------
    directory
        The cache directory; default :func:`cache_directory` (None there: no cache).

    Returns
    -------
    tuple
        The trajectory, and the entry it was read from (None when it was computed).
    """
    where = directory if directory is not None else cache_directory()
    digest = None if where is None else trajectory_digest(case, model, order, steps)
    path = None if where is None or digest is None else where / f"{digest}.npz"
    if path is not None and path.is_file():
        hit = _read(path)
        if hit is not None:
            return hit, path
    rt = reduced_trajectory(case, model, order=order, steps=steps, progress=progress)
    if path is not None:
        try:
            _write(path, rt)
        except OSError:
            pass  # an unwritable cache only costs the next run the computation
    return rt, None
