"""The optimum's re-integration check, kept on disk by the digest of all it is computed from.

:func:`ssto_cli.ocp.verify` is a function of the problem and the solution alone: the same
case, code and solution give the same report, to the bit. A ``--warm-start`` on the mesh its
starting result converged on ends where that result ended (IPOPT accepts the starting point
at iteration 0, the NLP point unchanged to the bit), so its check is the one the starting
run made; re-integrating the 240 segments again took 0.45 s of a 2.3 s warm run on a quiet
machine (docs/benchmarks.md). :func:`verified` finds the report by a key of what determines
it, :func:`verification_key`, in the cache directory's ``verification`` subdirectory
(:func:`ssto_cli.numerics.cachedir.cache_directory`; none when the cache is off), and runs
the check only when it is not there. The result says which (``verification_reused``).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import pickle
import platform
import shutil
import tempfile
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np

from ssto_cli import ocp
from ssto_cli.numerics.cachedir import cache_directory
from ssto_cli.results.record import code_digest

__all__ = ["KEY_FORMAT", "forget_checks", "verification_key", "verified"]

KEY_FORMAT = "ascent-verification-1"
"""Version of :func:`verification_key`'s layout and of the stored report's (part of the key)."""


def _directory() -> Path | None:
    base = cache_directory()
    return base / "verification" if base is not None else None


def forget_checks() -> None:
    """Remove the kept reports: the next check of any solution runs (a benchmark's cold run)."""
    directory = _directory()
    if directory is not None:
        shutil.rmtree(directory, ignore_errors=True)


def verification_key(
    problem_data: Any, solution: ocp.Solution, state_tolerance: float, path_tolerance: float
) -> str | None:
    """Hex SHA-256 of what :func:`ssto_cli.ocp.verify`'s report is computed from.

    The package's code (:func:`ssto_cli.results.record.code_digest`: the problem's functions,
    the transcription's interpolants, the check itself), the versions of Python, numpy and
    CasADi (its CVODES) and the machine; ``problem_data`` pickled (what the problem is posed
    from: the case, with its vehicle and limits); the tolerances; each phase's name,
    transcription and arrays (node times, states, their rates, control times, controls).
    None when ``problem_data`` cannot be pickled.
    """
    try:
        posed = pickle.dumps(problem_data, protocol=4)
    except (pickle.PicklingError, TypeError, AttributeError):
        return None
    h = hashlib.sha256()
    for part in (KEY_FORMAT, code_digest(), platform.python_version(), np.__version__,
                 ca.__version__, platform.machine(), repr(float(state_tolerance)),
                 repr(float(path_tolerance))):
        h.update(part.encode() + b"\0")
    h.update(hashlib.sha256(posed).digest())
    for ps in solution.phases:
        h.update(f"{ps.phase.name}\0{ps.transcription.name}\0".encode())
        for a in (ps.t, ps.x, ps.xdot, ps.t_controls, ps.u):
            a = np.ascontiguousarray(a, dtype=float)
            h.update(repr(a.shape).encode() + b"\0" + a.tobytes())
    return h.hexdigest()


def _stored(path: Path) -> ocp.VerificationReport | None:
    try:
        data = json.loads(path.read_text())
        violations = [ocp.Violation(**v) for v in data.pop("path_violations")]
        return ocp.VerificationReport(**data, path_violations=violations)
    except (OSError, ValueError, TypeError, KeyError, AttributeError):
        return None


def _store(path: Path, report: ocp.VerificationReport) -> None:
    """Write ``report`` whole under ``path`` (a temporary file renamed into place)."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=".tmp-", suffix=".json")
        with os.fdopen(fd, "w") as f:
            json.dump(dataclasses.asdict(report), f)
        os.replace(tmp, path)
    except OSError:
        pass  # a cache that cannot be written is a cache miss next time, nothing worse


def verified(
    problem: ocp.Problem,
    solution: ocp.Solution,
    problem_data: Any,
    state_tolerance: float,
    path_tolerance: float,
    directory: Path | None = None,
) -> tuple[ocp.VerificationReport, bool]:
    """(report, reused): :func:`ssto_cli.ocp.verify`'s report, read back when it was made.

    Parameters
    ----------
    problem, solution
        What :func:`ssto_cli.ocp.verify` checks.
    problem_data
        What ``problem`` is posed from, picklable (the case): part of the key.
    state_tolerance, path_tolerance
        The check's tolerances.
    directory
        Where the reports are kept; default the cache directory's ``verification``
        subdirectory, none (always checked) when the cache is off.

    Returns
    -------
    tuple
        The report, and whether it was read from ``directory`` instead of computed.
    """
    if directory is None:
        directory = _directory()
    key = verification_key(problem_data, solution, state_tolerance, path_tolerance) \
        if directory is not None else None
    path = directory / f"{key}.json" if directory is not None and key is not None else None
    if path is not None and path.exists():
        report = _stored(path)
        if report is not None:
            return report, True
    report = ocp.verify(problem, solution, state_tolerance=state_tolerance,
                        path_tolerance=path_tolerance)
    if path is not None:
        _store(path, report)
    return report, False
