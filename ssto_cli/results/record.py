"""What a run produces: a :class:`Result` of named arrays and key figures with units.

A run (optimize, reduce, guide, ...) returns a :class:`Result`: what kind of run it was,
whether it met its success criteria and why not, named 1-D arrays with units
(:class:`Series`), scalar key figures (:class:`Scalar`), the case that produced it
(:class:`CaseRecord`) and how (:class:`Provenance`). The drivers of the three methods build
it; :mod:`ssto_cli.io.results` writes it to an HDF5 file and reads it back.
"""

from __future__ import annotations

import ctypes
import glob
import hashlib
import importlib.metadata
import os
import platform
import shlex
import sys
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from datetime import UTC, datetime
from functools import lru_cache
from pathlib import Path
from typing import Any, Final

import numpy as np

__all__ = [
    "RESERVED_GROUPS",
    "CaseRecord",
    "Provenance",
    "Result",
    "Scalar",
    "Series",
    "Stopwatch",
    "SummaryValue",
    "code_digest",
    "collect_provenance",
    "ipopt_version",
    "package_digest",
]

RESERVED_GROUPS: Final[frozenset[str]] = frozenset({"case", "provenance", "trajectory", "summary"})
"""Names a result's further groups may not take (the file's own groups)."""


@dataclass(frozen=True)
class Series:
    """A named 1-D array with its units.

    Parameters
    ----------
    values
        The samples (converted to a 1-D float64 array).
    units
        SI unit string (``"m"``, ``"Pa"``), ``"g0"`` or ``"1"``.
    description
        What the array is, in words.
    """

    values: np.ndarray
    units: str
    description: str = ""

    def __post_init__(self) -> None:
        arr = np.asarray(self.values, dtype=np.float64)
        if arr.ndim != 1:
            raise ValueError(f"a Series holds a 1-D array; got shape {arr.shape}")
        object.__setattr__(self, "values", arr)


@dataclass(frozen=True)
class Scalar:
    """A key figure of a run: one value with its units.

    Parameters
    ----------
    value
        A number, a truth value or a short text.
    units
        SI unit string, ``"g0"``, ``"1"`` for dimensionless, ``""`` for text and truth values.
    description
        What the figure is.
    """

    value: float | int | bool | str
    units: str = "1"
    description: str = ""


SummaryValue = Scalar | dict[str, Scalar]


@dataclass(frozen=True)
class CaseRecord:
    """The case that produced a result, as it was read.

    Parameters
    ----------
    name
        The case's name.
    sha256
        Hex SHA-256 of the case file's bytes.
    yaml
        The case file's text, verbatim.
    path
        Where the case file was read from (as given on the command line).
    digest
        ``sha256:<hex>`` of the resolved case with every default filled in
        (:func:`ssto_cli.io.digest.case_digest`): what was computed, however it was spelt. A
        changed default gives another digest; ``""`` when unknown (older files).
    vehicle
        ``sha256:<hex>`` of the vehicle as it was flown, its file's content checked
        (:func:`ssto_cli.io.digest.vehicle_digest`): what ``ssto compare`` tells vehicles
        apart by, whatever became of the file since; ``""`` when unknown (older files).
    """

    name: str
    sha256: str
    yaml: str
    path: str = ""
    digest: str = ""
    vehicle: str = ""

    @classmethod
    def from_loaded(cls, loaded: Any) -> CaseRecord:
        """Build from a :class:`ssto_cli.io.cases.LoadedCase`."""
        return cls(name=loaded.name, sha256=loaded.sha256, yaml=loaded.text,
                   path=str(loaded.path), digest=str(getattr(loaded, "digest", "")),
                   vehicle=str(getattr(loaded, "vehicle_digest", "")))


@dataclass(frozen=True)
class Provenance:
    """How and with what a result was produced.

    Parameters
    ----------
    package_version, python, numpy, scipy, casadi, ipopt, h5py
        Versions of the package and of the software that computed and wrote the result.
    platform
        ``platform.platform()`` of the machine.
    command_line
        The command line, shell-quoted.
    start_time
        When the run started, ISO 8601 in UTC.
    wall_time_s
        Wall-clock duration of the run, s.
    extra
        Further text attributes (solver options and the like).
    code_digest
        ``sha256:<hex>`` of the package's code that computed the result (:func:`code_digest`);
        ``""`` when unknown (older files).
    """

    package_version: str
    python: str
    numpy: str
    scipy: str
    casadi: str
    ipopt: str
    h5py: str
    platform: str
    command_line: str
    start_time: str
    wall_time_s: float
    extra: dict[str, str] = field(default_factory=dict)
    code_digest: str = ""


@dataclass(frozen=True)
class Result:
    """Everything a run produced.

    Parameters
    ----------
    kind
        The run kind: ``optimize``, ``reduce``, ``guide``, ``validate``, ...
    success
        Whether the run met its success criteria (exit code 0 if so, 1 if not).
    message
        Why it succeeded or, above all, why not.
    arrays
        The trajectory: named 1-D arrays on one time grid (names from
        :data:`ssto_cli.results.quantities.QUANTITIES`).
    summary
        Scalar key figures, or groups of them (per constraint, say).
    case
        The case that produced the result.
    provenance
        Versions, command line and times.
    status
        A solver's own status word (``"Solve_Succeeded"``), if any.
    groups
        Further named groups of 1-D arrays (a re-simulation, a mesh history).
    """

    kind: str
    success: bool
    message: str
    arrays: dict[str, Series] = field(default_factory=dict)
    summary: dict[str, SummaryValue] = field(default_factory=dict)
    case: CaseRecord | None = None
    provenance: Provenance | None = None
    status: str = ""
    groups: dict[str, dict[str, Series]] = field(default_factory=dict)

    def check(self) -> None:
        """Raise ``ValueError`` if the result cannot be written in the layout."""
        if not self.kind:
            raise ValueError("a result needs a kind")
        lengths = {name: s.values.size for name, s in self.arrays.items()}
        if len(set(lengths.values())) > 1:
            raise ValueError(f"trajectory arrays differ in length: {lengths}")
        clash = RESERVED_GROUPS & set(self.groups)
        if clash:
            raise ValueError(f"group names {sorted(clash)} are reserved")
        for name in [*self.arrays, *self.summary, *self.groups]:
            if not name or "/" in name or name.startswith("."):
                raise ValueError(f"{name!r} is not usable as an HDF5 name")


# --- provenance -----------------------------------------------------------------------------
def ipopt_version() -> str:
    """Return the version of the IPOPT library CasADi loads, as ``"3.14.19"``.

    IPOPT (3.14 and later) exports ``GetIpoptVersion`` from its C interface; the library is
    the one shipped in CasADi's package directory. If it cannot be loaded, the version CasADi
    was built against (``CasadiMeta.feature_list()``, ``BUILD_IPOPT_VERSION=``) is used, marked
    as such; failing that, ``"unknown (<reason>)"``.
    """
    try:
        import casadi
    except ImportError as exc:  # pragma: no cover - casadi is a dependency
        return f"unknown (casadi not importable: {exc})"
    directory = os.path.dirname(casadi.__file__)
    patterns = ("libipopt.so*", "libipopt*.dylib", "libipopt*.dll", "ipopt*.dll")
    candidates = sorted({p for pat in patterns for p in glob.glob(os.path.join(directory, pat))})
    reason = "no IPOPT library in the casadi package directory"
    for candidate in candidates:
        try:
            lib = ctypes.CDLL(candidate)
            major, minor, release = ctypes.c_int(), ctypes.c_int(), ctypes.c_int()
            lib.GetIpoptVersion(ctypes.byref(major), ctypes.byref(minor), ctypes.byref(release))
        except (OSError, AttributeError) as exc:
            reason = f"GetIpoptVersion not available ({exc})"
            continue
        return f"{major.value}.{minor.value}.{release.value}"
    try:
        features = casadi.CasadiMeta.feature_list()
    except Exception:  # noqa: BLE001 - a metadata call; any failure means "no answer"
        features = ""
    marker = "BUILD_IPOPT_VERSION="
    if marker in features:
        built = features.split(marker, 1)[1].split(")", 1)[0].split()[0]
        return f"{built} (CasADi build metadata)"
    return f"unknown ({reason})"


def _version(distribution: str) -> str:
    """The installed version of a distribution, read from its metadata.

    Nothing is imported: recording the HDF5 library's version does not load it into a
    solver's process.
    """
    try:
        return importlib.metadata.version(distribution)
    except importlib.metadata.PackageNotFoundError:
        return "not installed"


SOURCE_SUFFIXES: Final[tuple[str, ...]] = (".py", ".csv", ".yaml", ".json", ".npz")
"""The files of the package whose content is its code (sources and data tables)."""


@lru_cache(maxsize=8)
def package_digest(packages: tuple[str, ...] | None = None, root: Path | None = None) -> str:
    """Hex SHA-256 of the package's code: the sources and data files of ``ssto_cli``.

    Parameters
    ----------
    packages
        Subpackages to hash (``("model", "reduced")``); None for the whole package. Files are
        hashed with their paths relative to the package, in sorted order, so the digest does
        not depend on where the package is installed.
    root
        The package's directory (default: this ``ssto_cli``; another copy of it, to see what
        a changed source does to a digest).
    """
    root = Path(__file__).resolve().parents[1] if root is None else root
    tops = [root] if packages is None else [root / p for p in packages]
    h = hashlib.sha256()
    for top in tops:
        for path in sorted(top.rglob("*")):
            if path.is_file() and path.suffix in SOURCE_SUFFIXES \
                    and "__pycache__" not in path.parts:
                h.update(path.relative_to(root).as_posix().encode() + b"\0")
                h.update(path.read_bytes() + b"\0")
    return h.hexdigest()


def code_digest() -> str:
    """``sha256:<hex>`` of the whole package's code (:func:`package_digest`).

    Provenance records it: a result computed by other code than the installed one is stale.
    """
    return "sha256:" + package_digest()


def collect_provenance(
    start_time: datetime,
    wall_time_s: float,
    command_line: Sequence[str] | None = None,
    extra: Mapping[str, Any] | None = None,
) -> Provenance:
    """Gather versions and run facts.

    Parameters
    ----------
    start_time
        When the run started (converted to UTC).
    wall_time_s
        How long it took, s.
    command_line
        The argument vector; ``sys.argv`` by default.
    extra
        Further facts to record (values are stored as text).

    Returns
    -------
    Provenance
    """
    from ssto_cli import __version__

    argv = list(sys.argv if command_line is None else command_line)
    if argv:
        argv[0] = os.path.basename(argv[0])
    return Provenance(
        package_version=__version__,
        python=platform.python_version(),
        numpy=_version("numpy"),
        scipy=_version("scipy"),
        casadi=_version("casadi"),
        ipopt=ipopt_version(),
        h5py=_version("h5py"),
        platform=platform.platform(),
        command_line=shlex.join(argv),
        start_time=start_time.astimezone(UTC).isoformat(timespec="seconds"),
        wall_time_s=float(wall_time_s),
        extra={str(k): str(v) for k, v in (extra or {}).items()},
        code_digest=code_digest(),
    )


class Stopwatch:
    """Start time (UTC) and elapsed wall time of a run.

    Examples
    --------
    >>> clock = Stopwatch()
    >>> clock.elapsed() >= 0.0
    True
    """

    def __init__(self) -> None:
        self.started_at = datetime.now(UTC)
        self._t0 = time.perf_counter()

    def elapsed(self) -> float:
        """Seconds since the stopwatch was made."""
        return time.perf_counter() - self._t0

    def provenance(
        self, command_line: Sequence[str] | None = None, extra: Mapping[str, Any] | None = None
    ) -> Provenance:
        """Provenance stamped with this stopwatch's start and the time elapsed so far."""
        return collect_provenance(self.started_at, self.elapsed(), command_line, extra)
