"""``ssto sweep``: many cases from one base case, run in parallel, each through the real CLI.

A sweep file (YAML) names a base case, the command to run and the swept fields::

    base: ../small/quick.yaml          # the base case, relative to the sweep file
    command: reduce                    # optimize | reduce | guide
    options: ["--steps", "60"]         # further options of the command (optional)
    combine: product                   # product (every combination; default) or zip
    parameters:                        # dotted paths into the case file
      constraints.dynamic_pressure.limit: ["1500 lbf/ft**2", "2000 lbf/ft**2"]
      constraints.heating.limit: {from: "300 BTU/ft**2/s", to: "500 BTU/ft**2/s", steps: 3}
    tie:                               # target: source (set after the parameters)
      initial.dynamic_pressure: constraints.dynamic_pressure.limit
    continuation: true                 # optimize: warm start from a solved neighbour

A parameter is a list of values, written as in a case file (``"1500 lbf/ft**2"``, a bare
number for a dimensionless field), or a range: ``{from: A, to: B, steps: N}`` (N values,
both ends included) or ``{from: A, to: B, step: S}`` (from A by S while not past B). The ends
and the step of a range carry units like any case value, in any unit of the same dimension;
the values are written in the unit of ``from``. A tie copies a field's value (as written)
into another field after the parameters are set.

The file is checked by the pydantic model :class:`SweepFile`: a parameter is a discriminated
union of a list and a :class:`SweepRange` (expanded to its list as it is validated), the paths
are walked through the case schema (``ssto schema --sweep`` prints its JSON Schema). The
options and the ties, which need the command's parser or the base case, are checked by
:meth:`SweepFile.problems`; a missing base case is named by the case reader. The number of
cases is counted before any is built (at most 10,000; range ends and steps finite), and values
quoted in messages are shortened. Every expanded case is checked with the case schema and
resolved (vehicle, initial altitude) before anything runs; a bad sweep file raises
:class:`ssto_cli.io.cases.CaseError` naming the file and the field, and nothing is written.

Each case is written as a resolved case file ``cases/<id>.yaml`` into the sweep directory
(the vehicle file as an absolute path) and run as ``python -m ssto_cli <command> <case>
--out results/<id>.h5`` in a subprocess of its own, so that a crash in one case cannot take
the others with it; its output goes to ``logs/<id>.log``. The exit code gives the case's
status: 0 ok, 1 failed (result written, marked failed), 2 bad input, anything else crashed.
``<id>`` is the first 16 hex digits of the case digest: the SHA-256 of the canonical checked
case (SI values; names, descriptions and values at their defaults left out; the vehicle by
the digest of its checked configuration; :mod:`ssto_cli.io.digest`) with the command and its
options. It does not
depend on file paths or on how a unit is spelt, so a rerun of the sweep finds the cases that
have a result file and does not run them again (a failed one included: delete its result
file to run it again).

Cases run on a local pool of ``jobs`` worker slots, each slot driving one subprocess at a
time, or on a Dask distributed cluster (``scheduler`` address; the workers must see the sweep
directory at the same path and have ssto-cli installed). For ``optimize`` with continuation,
each case is started (``--warm-start``) from the result of the nearest case already solved
(by grid distance: cases are numbered in snake order, so consecutive cases are neighbours);
a warm-started case that fails is run once more from the automatic starts (the failed run's
result and log are kept as ``<id>.warm-failed.h5`` and ``.log``; a rerun of the sweep starts
such a case cold at once).
"""

from __future__ import annotations

import contextlib
import copy
import math
import os
import re
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from functools import reduce
from pathlib import Path
from typing import Annotated, Any, Final, Literal

import numpy as np
import yaml
from pydantic import (
    AfterValidator,
    BaseModel,
    ConfigDict,
    Discriminator,
    Field,
    StrictBool,
    StrictInt,
    Tag,
    ValidationError,
    ValidationInfo,
    WithJsonSchema,
    field_validator,
    model_validator,
)

from ssto_cli.batch.lock import sweep_lock
from ssto_cli.io.cases import CaseError, parse_case_text, read_yaml_file
from ssto_cli.io.digest import canonical_case, canonical_digest, case_digest
from ssto_cli.io.outputs import remove_stale_temporaries, temporary_path
from ssto_cli.io.schema import CaseConfig, _allowed_keys, short_repr, validation_problems
from ssto_cli.model.units import magnitude_in
from ssto_cli.runtime import PARENT_ENV, raise_if_interrupted

__all__ = [
    "COMMANDS",
    "STATUS_BY_EXIT_CODE",
    "CaseOutcome",
    "CaseTask",
    "OptionsChecker",
    "Sweep",
    "SweepCase",
    "SweepFile",
    "SweepRange",
    "load_sweep",
    "run_case",
    "run_sweep",
]

COMMANDS: Final[tuple[str, ...]] = ("optimize", "reduce", "guide")
"""Commands a sweep can run."""

STATUS_BY_EXIT_CODE: Final[dict[int, str]] = {0: "ok", 1: "failed", 2: "bad-input"}
"""Status of a case from the exit code of its run; any other code (or a signal) is crashed."""

WARM_FAILED: Final[str] = ".warm-failed"
"""Suffix of the result and log of a failed warm-started run, kept beside the cold rerun's."""

_RESERVED_OPTIONS: Final = frozenset("--out -o --plot --quiet -q --warm-start --help -h".split())
_MAX_CASES: Final[int] = 10_000
_NUMBER = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*(.*?)\s*$")


# --- the sweep file -------------------------------------------------------------------------
@dataclass(frozen=True)
class SweepCase:
    """One expanded case of a sweep.

    Parameters
    ----------
    index
        Position in the sweep (0-based; snake order of the grid).
    grid
        Index of each parameter's value (for the neighbour distance).
    parameters
        Dotted path -> value as written, of the swept and tied fields.
    data
        The resolved case mapping (vehicle file made absolute, name set).
    digest
        Hex SHA-256 of the canonical case with the command and options.
    resolved
        The digest of the resolved case with its defaults
        (:func:`ssto_cli.io.digest.case_digest`), which its result records: a result that
        records another was computed for another case (a default changed).
    """

    index: int
    grid: tuple[int, ...]
    parameters: dict[str, Any]
    data: dict[str, Any]
    digest: str
    resolved: str = ""

    @property
    def id(self) -> str:
        """The case's file stem: the first 16 hex digits of its digest."""
        return self.digest[:16]

    def label(self) -> str:
        """``path=value`` pairs, for messages."""
        return ", ".join(f"{k}={v}" for k, v in self.parameters.items())

def _file_name(text: str, fallback: str, taken: set[str]) -> str:
    """``text`` as a case name (letters, digits, '.', '_', '-'; 64 at most), not yet taken."""
    name = re.sub(r"[^A-Za-z0-9._-]+", "_", text.replace(" = ", "-").replace("**", ""))
    name = re.sub(r"_+", "_", name).strip("_.-")[:64].rstrip("_.-")
    if not name or name in taken or not name[0].isalnum():
        name = fallback
    taken.add(name)
    return name


_GENERIC: Final[frozenset[str]] = frozenset({"limit", "enabled", "value", "start"})
"""Last parts of a field path that say little alone (``limit``: of which constraint?)."""


def swept_title(parameters: dict[str, Any]) -> str:
    """``key = value`` of each swept field, keyed by the shortest unambiguous path ending.

    ``omega_n = 1.03 rad/s`` for ``guidance.dynamic_pressure.omega_n``; a generic last part
    keeps its section: ``dynamic_pressure.limit = 1500 lbf/ft**2``.
    """
    paths = list(parameters)

    def short(path: str) -> str:
        parts = path.split(".")
        first = 2 if parts[-1] in _GENERIC and len(parts) > 1 else 1
        for n in range(first, len(parts) + 1):
            tail = ".".join(parts[-n:])
            if sum(1 for p in paths if p.split(".")[-n:] == parts[-n:]) == 1:
                return tail
        return path

    return ", ".join(f"{short(p)} = {v}" for p, v in parameters.items())


@dataclass(frozen=True)
class Sweep:
    """A checked sweep file and its expanded cases."""

    path: Path
    name: str
    base: Path
    command: str
    options: tuple[str, ...]
    combine: str
    parameters: dict[str, list[Any]]
    ties: dict[str, str]
    continuation: bool
    cases: list[SweepCase]


def _get(data: Any, dotted: str) -> Any:
    """The value at ``dotted`` in ``data``; None where it is not set."""
    return reduce(lambda d, k: d.get(k) if isinstance(d, dict) else None, dotted.split("."), data)


def _set(data: dict[str, Any], dotted: str, value: Any) -> None:
    *parents, last = dotted.split(".")
    for part in parents:  # (data[part] is set before data is rebound)
        data[part] = data = data[part] if isinstance(data.get(part), dict) else {}
    data[last] = copy.deepcopy(value)


def _snake(shape: Sequence[int]) -> list[tuple[int, ...]]:
    """Grid indices in snake order: consecutive entries differ by one step in one index."""
    if not shape:
        return [()]
    inner = _snake(shape[1:])
    return [(i, *s) for i in range(shape[0]) for s in (inner if i % 2 == 0 else inner[::-1])]


OptionsChecker = Callable[[str, list[str]], str | None]
"""``check(command, options)``: why the command does not accept the options, or None (the
command line passes its own parser's check)."""


# --- the sweep file as a pydantic model -----------------------------------------------------
def _in_unit_of(start: Any, value: Any) -> float:
    """``value`` as a finite number in the unit of a range's ``start`` (``ValueError`` if not).

    A bare ``start`` takes bare numbers; a ``start`` with a unit, any unit of its dimension.
    """
    unit = (m.group(2) if (m := _NUMBER.match(start)) else "") if isinstance(start, str) else None
    if isinstance(value, bool) or not isinstance(value, int | float | str) or unit == "":
        raise ValueError("expected a number, or a number with a unit such as '1500 lbf/ft**2'; "
                         f"got {short_repr(value)}")
    try:
        number = magnitude_in(str(value), unit) if unit else float(value)
    except ValueError as exc:  # a UnitError too
        raise ValueError(f"{exc}; expected the dimension of from ({short_repr(start)})"
                         if unit else "expected a bare number, as from is") from None
    if not math.isfinite(number):
        raise ValueError(f"expected a finite value; got {short_repr(value)}")
    return number


def _end(value: Any, info: ValidationInfo) -> Any:
    """A range's end or step, checked in the unit of its ``from`` (if ``from`` itself passed)."""
    if "start" in info.data or info.field_name == "start":  # else from is reported
        _in_unit_of(info.data.get("start", value), value)
    return value


_End = Annotated[Any, AfterValidator(_end), WithJsonSchema(
    {"type": ["number", "string"], "description": "a number, or a number with a unit"})]


class SweepRange(BaseModel):
    """A range of values of a swept field (see the module doc).

    ``{from, to, steps}``: N values, both ends included; ``{from, to, step}``: from ``from``
    by ``step`` while not past ``to``. The number of values is known before any is made.
    """

    model_config = ConfigDict(extra="forbid", frozen=True)

    start: _End = Field(alias="from")
    to: _End
    steps: StrictInt | None = Field(None, ge=1, le=_MAX_CASES)
    step: _End | None = None

    @model_validator(mode="after")
    def _count(self) -> SweepRange:
        if (self.steps is None) == (self.step is None):
            raise ValueError("a range needs from, to and one of steps (the number of values) or "
                             "step; such as {from: '1500 lbf/ft**2', to: '2500 lbf/ft**2', "
                             "steps: 3}")
        self.values()  # a step of the wrong sign, or too small
        return self

    def values(self) -> list[Any]:
        """The values, in the unit of ``from`` (whole numbers if the ends and all values are)."""
        lo, hi = _in_unit_of(self.start, self.start), _in_unit_of(self.start, self.to)
        step = _in_unit_of(self.start, self.step) if self.steps is None else (hi - lo) / max(
            self.steps - 1, 1)
        if self.steps is None and (step == 0.0 or not 0 <= (hi - lo) / step < _MAX_CASES):
            raise ValueError(f"step: expected a step of the sign of to - from giving at most "
                             f"{_MAX_CASES} values; got {short_repr(self.step)}")
        values = lo + step * np.arange(self.steps or int((hi - lo) / step * (1 + 1e-12)) + 1)
        unit = m.group(2) if (m := _NUMBER.match(str(self.start))) else ""  # "" if bare
        whole = all(isinstance(v, int) for v in (self.start, self.to, self.step or 0)) and all(
            v.is_integer() for v in values.tolist())
        return [f"{v:.12g} {unit}" if unit else round(v) if whole else float(f"{v:.12g}")
                for v in values.tolist()]


def _case_field(dotted: str) -> str:
    """``dotted`` if it names a field of a case file (``ValueError`` saying why not).

    Each part must be a field of the section before it (:func:`ssto_cli.io.schema._allowed_keys`,
    the case schema's own list), and the last must not be a section.
    """
    parts = tuple(dotted.split("."))
    for k, part in enumerate(parts):
        if part not in (keys := _allowed_keys(CaseConfig, parts[:k]) or []):
            where = ".".join(parts[:k]) or "a case file"
            raise ValueError(f"unknown path: no field {part!r} in {where}"
                             + (f"; expected one of {', '.join(keys)}" if keys else ""))
    if fields := _allowed_keys(CaseConfig, parts):  # a section: its fields are the fields
        raise ValueError("names a section, not a field; expected one of " + ", ".join(
            f"{dotted}.{f}" for f in fields))
    return dotted


_CaseField = Annotated[str, AfterValidator(_case_field)]
_Values = Annotated[
    Annotated[list[Any], Field(min_length=1), Tag("sweep-list")]
    | Annotated[SweepRange, AfterValidator(SweepRange.values), Tag("sweep-range")],
    Discriminator(lambda v: {dict: "sweep-range", list: "sweep-list"}.get(type(v)),
                  custom_error_type="sweep_parameter",
                  custom_error_message="expected a list of values or a range {from, to, steps}"),
]
"""A swept field's values: a list, or a range expanded to its list."""


class SweepFile(BaseModel):
    """A sweep file (YAML): a base case, the command to run and the swept fields.

    Each swept or tied path must name a field of a case file; ``combine: zip`` takes lists of
    one length, ``product`` at most 10,000 cases (counted before any is made). A number
    written as an option (``["--steps", 40]``) is taken as its text.
    """

    model_config = ConfigDict(extra="forbid", frozen=True, coerce_numbers_to_str=True)

    name: str | None = Field(None, pattern=r"^[A-Za-z0-9][A-Za-z0-9._-]{0,40}$", description=(
        "a name of at most 41 letters, digits, '.', '_' or '-', starting with a letter or digit"))
    description: str = ""
    base: str = Field(min_length=1, description="the base case file, relative to the sweep file")
    command: Literal["optimize", "reduce", "guide"]
    options: list[Annotated[str, WithJsonSchema({"type": ["string", "number"]})]] = []
    combine: Literal["product", "zip"] = "product"
    parameters: dict[_CaseField, _Values] = Field(min_length=1)
    tie: dict[_CaseField, _CaseField] = {}
    continuation: StrictBool = True

    @field_validator("parameters")
    @classmethod
    def _cases(cls, parameters: dict[str, list[Any]], info: ValidationInfo) -> Any:
        lengths = [len(v) for v in parameters.values()]
        if info.data.get("combine") == "zip" and len(set(lengths)) > 1:
            raise ValueError("combine: zip needs lists of one length; got " + ", ".join(
                f"{n}: {len(v)}" for n, v in parameters.items()))
        if info.data.get("combine") == "product" and math.prod(lengths) > _MAX_CASES:
            raise ValueError(f"{math.prod(lengths)} cases; expected at most {_MAX_CASES}")
        return parameters

    def problems(self, base: dict[str, Any], check: OptionsChecker | None) -> list[tuple[str, str]]:
        """``(field, message)`` of what needs the base case or the command's parser to check."""
        problems = [("options", f"{o} is set by the sweep itself; expected only the command's "
                     "other options") for o in self.options if o.split("=")[0] in _RESERVED_OPTIONS]
        if not problems and check and (why := check(self.command, self.options)):
            problems.append(("options", why))
        for target, source in self.tie.items():
            why = ("the field is also swept; expected either a parameter or a tie"
                   if target in self.parameters else f"its source {source} is itself tied; "
                   "expected a parameter or a field of the base case" if source in self.tie
                   else f"its source {source} is neither swept nor set in the base case"
                   if source not in self.parameters and _get(base, source) is None else None)
            problems += [(f"tie.{target}", why)] if why else []
        return problems


def load_sweep(path: Path | str, check_options: OptionsChecker | None = None) -> Sweep:
    """Read a sweep file, expand its cases and check every one of them.

    ``check_options`` checks the command and its extra options against the command's own
    parser (``ssto sweep`` passes it); without it only the options the sweep sets itself are
    refused.

    Raises
    ------
    CaseError
        Naming the sweep file (or the base case file) and the field: an unknown key or path,
        an empty list, lists of different lengths under ``combine: zip``, a bad range or tie,
        more than 10,000 cases, options the command does not accept, or an expanded case that
        does not validate.
    """
    path = Path(path)
    try:
        spec = SweepFile.model_validate(read_yaml_file(path, "a sweep file")[0])
    except ValidationError as exc:
        raise CaseError(path, validation_problems(exc, SweepFile)) from None
    base = (path.parent / spec.base).resolve()
    base_data, base_text, _ = read_yaml_file(base, "a case file")  # (a missing one named)
    parse_case_text(base_text, base)  # the base case itself must be good
    if problems := spec.problems(base_data, check_options):
        raise CaseError(path, problems)
    name = spec.name or path.stem
    # the ranges are lists by now (_Values)
    parameters: dict[str, list[Any]] = dict(spec.parameters)  # type: ignore[arg-type]
    lengths = [len(v) for v in parameters.values()]
    # product: in snake order (consecutive cases are neighbours); zip: the lists' diagonal
    grid = _snake(lengths) if spec.combine == "product" else [(i,) * len(lengths) for i in range(
        lengths[0])]
    seen: dict[str, SweepCase] = {}  # the cases by their digests
    taken: set[str] = set()
    for index, idx in enumerate(grid):
        data = copy.deepcopy(base_data)
        chosen = {n: v[i] for (n, v), i in zip(parameters.items(), idx, strict=True)}
        chosen |= {t: chosen.get(s, _get(base_data, s)) for t, s in spec.tie.items()}
        for n, v in chosen.items():  # the ties after the parameters
            _set(data, n, v)
        if isinstance(file := _get(data, "vehicle.file"), str):  # made absolute
            data["vehicle"]["file"] = str((base.parent / file).resolve())
        label = ", ".join(f"{k}={short_repr(v) if not isinstance(v, str) else v[:60]}"
                          for k, v in chosen.items())
        try:
            config, _ = parse_case_text(yaml.safe_dump(data, sort_keys=False), path)
        except CaseError as exc:
            raise CaseError(path, [(f"case {index + 1} ({label})" + (f": {f}" if f else ""), m)
                                   for f, m in exc.problems]) from None
        digest = canonical_digest({"command": spec.command, "options": spec.options,
                                   "case": canonical_case(config, path, defaults=False)})
        if (first := seen.get(digest)) is not None:
            raise CaseError(path, [("parameters", f"cases {first.index + 1} and {index + 1} are "
                                    f"the same case ({label}); expected distinct values")])
        # named by what was swept: legends and tables say gains-omega_n-1.03_rad_s
        title = swept_title({n: chosen[n] for n in parameters})
        data["name"] = _file_name(f"{name}-{title}", f"{name}-{index + 1}", taken)
        data["description"] = f"{name} sweep, case {index + 1}: {title}"
        seen[digest] = SweepCase(index, tuple(idx), chosen, data, digest, case_digest(config, path))
    return Sweep(path, name, base, spec.command, tuple(spec.options), spec.combine, parameters,
                 dict(spec.tie), spec.continuation, list(seen.values()))


# --- running one case -----------------------------------------------------------------------
PYTHON: Final[str] = "{python}"
"""Placeholder for the interpreter in a :class:`CaseTask`'s command line: :func:`run_case`
puts the Python of the process it runs in (a Dask worker's, on a cluster) in its place."""


@dataclass(frozen=True)
class CaseTask:
    """What a worker needs to run one case: the command line and where its output goes."""

    case_id: str
    argv: tuple[str, ...]
    log: str
    result: str
    warm_start: str = ""


@dataclass(frozen=True)
class CaseOutcome:
    """How one run of a case ended."""

    case_id: str
    status: str
    exit_code: int
    wall_time_s: float
    warm_start: str = ""
    tail: str = ""


_RUNNING: set[subprocess.Popen] = set()
_RUNNING_LOCK = threading.Lock()


def run_case(task: CaseTask) -> CaseOutcome:
    """Run one case's command line in a subprocess; the exit code gives the status.

    Output (stdout and stderr) goes to ``task.log``. Runs on a local worker thread or on a
    Dask worker; never raises for a failing case. The subprocess stops (exit 130, no result)
    when the process that started it dies, even by SIGKILL (:data:`ssto_cli.runtime.PARENT_ENV`).
    """
    t0 = time.perf_counter()
    try:
        with open(task.log, "w", encoding="utf-8") as log:
            argv = [sys.executable if a == PYTHON else a for a in task.argv]
            proc = subprocess.Popen(argv, stdout=log, stderr=subprocess.STDOUT,
                                    stdin=subprocess.DEVNULL,
                                    env={**os.environ, PARENT_ENV: str(os.getpid())})
            with _RUNNING_LOCK:
                _RUNNING.add(proc)
            try:
                code = proc.wait()
            finally:
                with _RUNNING_LOCK:
                    _RUNNING.discard(proc)
    except OSError as exc:
        return CaseOutcome(task.case_id, "crashed", -1, time.perf_counter() - t0,
                           task.warm_start, f"could not start: {exc}")
    status = STATUS_BY_EXIT_CODE.get(code, "crashed")
    tail = ""
    if status != "ok":
        with contextlib.suppress(OSError):
            lines = Path(task.log).read_text(encoding="utf-8", errors="replace").splitlines()
            tail = " | ".join(line.strip() for line in lines[-3:] if line.strip())
        if code < 0:
            tail = f"killed by signal {-code}" + (f"; {tail}" if tail else "")
    return CaseOutcome(task.case_id, status, code, time.perf_counter() - t0, task.warm_start,
                       tail)


def stop_running_cases() -> int:
    """Terminate the case subprocesses of this process (on an interrupt); how many."""
    with _RUNNING_LOCK:
        procs = list(_RUNNING)
    for proc in procs:
        with contextlib.suppress(OSError):
            proc.terminate()
    for proc in procs:
        with contextlib.suppress(subprocess.TimeoutExpired):
            proc.wait(timeout=10)
    return len(procs)


# --- pools ----------------------------------------------------------------------------------
_WAIT_S: Final[float] = 1.0
"""Longest wait for a case before the sweep looks for a lost interrupt
(:func:`ssto_cli.runtime.raise_if_interrupted`)."""


class _LocalPool:
    """``jobs`` worker threads, each driving one case subprocess at a time."""

    def __init__(self, jobs: int) -> None:
        from concurrent.futures import ThreadPoolExecutor

        self.slots = jobs
        self.description = f"local pool of {jobs} worker{'s' if jobs != 1 else ''}"
        self._pool = ThreadPoolExecutor(max_workers=jobs)

    def submit(self, task: CaseTask) -> Any:
        return self._pool.submit(run_case, task)

    def wait_any(self, futures: Iterable[Any]) -> set[Any]:
        from concurrent.futures import FIRST_COMPLETED, wait

        return set(wait(list(futures), timeout=_WAIT_S, return_when=FIRST_COMPLETED).done)

    def cancel(self, futures: Iterable[Any]) -> None:
        for f in futures:
            f.cancel()

    def close(self) -> None:
        self._pool.shutdown(wait=False, cancel_futures=True)


class _DaskPool:
    """The cases as tasks on a Dask distributed cluster."""

    def __init__(self, address: str, jobs: int | None) -> None:
        from distributed import Client

        self._client = Client(address)  # timeout: distributed.comm.timeouts.connect
        threads = sum(self._client.nthreads().values()) or 1
        self.slots = jobs or threads
        self.description = f"Dask scheduler {address} ({threads} worker threads)"

    def submit(self, task: CaseTask) -> Any:
        return self._client.submit(run_case, task, pure=False, key=f"ssto-case-{task.case_id}-"
                                   f"{time.monotonic_ns()}")

    def wait_any(self, futures: Iterable[Any]) -> set[Any]:
        from distributed import wait

        try:
            return set(wait(list(futures), timeout=_WAIT_S, return_when="FIRST_COMPLETED").done)
        except TimeoutError:  # none done yet
            return set()

    def cancel(self, futures: Iterable[Any]) -> None:
        self._client.cancel(list(futures))

    def close(self) -> None:
        self._client.close()


def open_pool(jobs: int | None, scheduler: str | None) -> Any:
    """A local pool, or a client of the Dask scheduler at ``scheduler``.

    Raises
    ------
    RuntimeError
        When ``scheduler`` is given but dask.distributed is not installed, or the scheduler
        does not answer.
    """
    if scheduler is None:
        return _LocalPool(jobs or os.cpu_count() or 1)
    try:
        import distributed  # noqa: F401 - only to tell whether it is installed
    except ImportError:
        raise RuntimeError("--scheduler needs dask.distributed, which is not installed; install "
                           "it with: pip install 'ssto-cli[cluster]'") from None
    try:
        return _DaskPool(scheduler, jobs)
    except (OSError, TimeoutError, ValueError) as exc:
        raise RuntimeError(f"cannot connect to the Dask scheduler at {scheduler} ({exc})") from None


# --- the sweep ------------------------------------------------------------------------------
@dataclass
class CaseRow:
    """The summary line of one case (see :func:`summary_columns`)."""

    case: SweepCase
    status: str = "pending"
    exit_code: int | None = None
    reused: bool = False
    stale: str = ""
    """Why the reused result is stale (computed for another resolved case or by other code),
    kept with ``reuse_stale``; '' if it is current."""
    start: str = ""
    wall_time_s: float = math.nan
    message: str = ""
    figures: dict[str, Any] = field(default_factory=dict)


def _grid_distance(a: SweepCase, b: SweepCase) -> int:
    return sum(abs(i - j) for i, j in zip(a.grid, b.grid, strict=True))


@dataclass(frozen=True)
class _Found:
    """A case's result file from an earlier run: its outcome, figures and digests."""

    success: bool
    message: str
    figures: dict[str, Any]
    case_digest: str
    code_digest: str


def stale_reason(case: SweepCase, case_digest: str, code_digest: str) -> str:
    """Why a result recording these digests is stale for ``case`` ('' if it is not)."""
    from ssto_cli.results.record import code_digest as current_code

    reasons = []
    if case.resolved and case_digest != case.resolved:
        reasons.append("another resolved case (a default changed)" if case_digest
                       else "no case digest (an older version)")
    if code_digest != current_code():
        reasons.append("other code" if code_digest else "no code digest (an older version)")
    return "; ".join(reasons)


def _read_figures(result_path: Path) -> _Found | str | None:
    """Outcome, message, figures and digests of a case's result.

    None if there is no result file; why not, as text, if it cannot be read (a damaged
    file: the case is not finished).
    """
    from ssto_cli.io.results import ResultFileError, read_result, summary_json

    if not result_path.exists():
        return None
    try:
        result = read_result(result_path)
    except ResultFileError as exc:
        return exc.message
    def number(v: Any) -> bool:
        return isinstance(v, int | float) and not isinstance(v, bool)

    doc = summary_json(result)
    figures: dict[str, Any] = {}
    for key, value in doc.items():
        if number(value):
            figures[key] = value
        elif isinstance(value, dict) and key != "case":  # a group: max_overshoot.heating, ...
            figures.update({f"{key}.{k}": v for k, v in value.items() if number(v)})
    figures["wall_time_s"] = doc.get("wall_time_s")
    return _Found(bool(result.success), str(result.message), figures,
                  result.case.digest if result.case is not None else "",
                  result.provenance.code_digest if result.provenance is not None else "")


@dataclass
class SweepReport:
    """What :func:`run_sweep` did."""

    rows: list[CaseRow]
    directory: Path
    pool: str
    interrupted: bool = False
    summaries: tuple[Path, ...] = ()
    """``summary.csv`` and ``summary.h5``, once :func:`run_sweep` has written them."""

    def count(self, status: str) -> int:
        """Number of cases with ``status``."""
        return sum(1 for r in self.rows if r.status == status)

    @property
    def exit_code(self) -> int:
        """0 if every case is ok, 1 if any is not."""
        return 0 if all(r.status == "ok" for r in self.rows) else 1


def _argv(sweep: Sweep, case_file: Path, result: Path, warm: Path | None) -> tuple[str, ...]:
    argv = [PYTHON, "-m", "ssto_cli", sweep.command, str(case_file), "--out",
            str(result), "--quiet", *sweep.options]
    if warm is not None:
        argv += ["--warm-start", str(warm)]
    return tuple(argv)


def run_sweep(
    sweep: Sweep,
    directory: Path,
    *,
    jobs: int | None = None,
    scheduler: str | None = None,
    continuation: bool | None = None,
    on_event: Callable[[str, CaseRow], None] | None = None,
    pool: Any = None,
    reuse_stale: bool = False,
) -> SweepReport:
    """Run the cases of ``sweep`` that have no result in ``directory`` yet; write the summaries.

    The summaries (:func:`write_summaries`) are written after an interruption too. The
    directory is locked meanwhile, the summaries' writing included
    (:func:`ssto_cli.batch.lock.sweep_lock`): a sweep running there already raises
    :class:`ssto_cli.batch.lock.SweepLocked`.

    Parameters
    ----------
    sweep
        The checked sweep (:func:`load_sweep`).
    directory
        The sweep directory (``cases/``, ``results/``, ``logs/`` and the summaries).
    jobs
        Local worker slots (default: the number of CPUs), or cases in flight on Dask
        (default: the cluster's worker threads).
    scheduler
        Address of a Dask scheduler; None for the local pool.
    continuation
        Override the sweep file's ``continuation`` (optimize warm starts).
    on_event
        Called with ``("start" | "done" | "reused", row)`` as cases start and end, and with
        ``("unreadable", row)`` for a case whose result file is damaged (``row.message``
        says how; the case is run again).
    pool
        A pool to use instead of opening one (for tests and benchmarks).
    reuse_stale
        Keep a result whose recorded case or code digest differs from the current one
        (flagged ``stale`` in its row) instead of running the case again.

    Returns
    -------
    SweepReport
        A row per case; ``interrupted`` if a KeyboardInterrupt stopped the sweep (the cases
        still running were terminated; finished results stay).
    """
    with sweep_lock(directory):
        report = _run_sweep(sweep, Path(directory).resolve(), jobs=jobs, scheduler=scheduler,
                            continuation=continuation, on_event=on_event, pool=pool,
                            reuse_stale=reuse_stale)
        report.summaries = write_summaries(report, sweep)
        return report


def _run_sweep(sweep: Sweep, directory: Path, *, jobs: int | None, scheduler: str | None,
               continuation: bool | None, on_event: Callable[[str, CaseRow], None] | None,
               pool: Any, reuse_stale: bool) -> SweepReport:
    # the directory is absolute: the command lines hold absolute paths, and a Dask worker
    # runs them from a directory of its own
    for sub in ("cases", "results", "logs"):
        (directory / sub).mkdir(parents=True, exist_ok=True)
    warm_starts = (sweep.continuation if continuation is None else continuation) and (
        sweep.command == "optimize")
    rows = [CaseRow(c) for c in sweep.cases]
    notify = on_event or (lambda _kind, _row: None)
    todo: list[CaseRow] = []
    for row in rows:
        c = row.case
        header = (f"# case {c.index + 1} of the sweep {sweep.path} ({c.label()}), resolved; "
                  f"digest {c.digest}\n")
        case_file = directory / "cases" / f"{c.id}.yaml"
        case_file.write_text(header + yaml.safe_dump(c.data, sort_keys=False), encoding="utf-8")
        found = _read_figures(directory / "results" / f"{c.id}.h5")
        if isinstance(found, str):  # damaged: run again (the new result replaces it)
            row.message = f"results/{c.id}.h5 {found}; running the case again"
            notify("unreadable", row)
            row.message = ""
            found = None
        stale = "" if found is None else stale_reason(c, found.case_digest, found.code_digest)
        if found is None or (stale and not reuse_stale):
            row.stale = stale  # run again: the row says why
            todo.append(row)
            continue
        row.status, row.reused, row.message, row.figures = (
            "ok" if found.success else "failed", True, found.message, found.figures)
        row.stale = stale
        row.exit_code = 0 if found.success else 1
        row.wall_time_s = float(found.figures.get("wall_time_s") or math.nan)
        row.start = "earlier run (stale: kept)" if stale else "earlier run"
        notify("reused", row)
    own_pool = pool is None
    if own_pool:
        pool = open_pool(jobs, scheduler)
    report = SweepReport(rows, directory, pool.description)
    by_id = {r.case.id: r for r in rows}
    running: dict[Any, CaseRow] = {}
    # cases whose warm start failed, in this run or an earlier one: they run cold
    retried: set[str] = {r.case.id for r in rows
                         if (directory / "results" / f"{r.case.id}{WARM_FAILED}.h5").exists()}

    def submit(row: CaseRow, warm_from: CaseRow | None) -> None:
        c = row.case
        warm = directory / "results" / f"{warm_from.case.id}.h5" if warm_from else None
        task = CaseTask(c.id, _argv(sweep, directory / "cases" / f"{c.id}.yaml",
                                    directory / "results" / f"{c.id}.h5", warm),
                        str(directory / "logs" / f"{c.id}.log"),
                        str(directory / "results" / f"{c.id}.h5"),
                        warm_from.case.id if warm_from else "")
        row.status = "running"
        row.start = f"warm start from {warm_from.case.id}" if warm_from else (
            "cold (after a failed warm start)" if c.id in retried else "cold")
        if row.stale:  # the earlier result was stale: this run replaces it
            row.start += f" (earlier result stale: {row.stale})"
            row.stale = ""
        running[pool.submit(task)] = row
        notify("start", row)

    def neighbour(row: CaseRow) -> CaseRow | None:
        if not warm_starts or row.case.id in retried:
            return None
        solved = [r for r in rows if r.status == "ok"]
        if not solved:
            return None
        return min(solved, key=lambda r: (_grid_distance(r.case, row.case), -r.case.index))

    queue = list(todo)
    try:
        while queue or running:
            while queue and len(running) < pool.slots:
                row = queue.pop(0)
                submit(row, neighbour(row))
            done = pool.wait_any(running)
            raise_if_interrupted()
            for fut in done:
                row = running.pop(fut)
                try:
                    outcome: CaseOutcome = fut.result()
                except Exception as exc:  # noqa: BLE001 - a worker lost: the case crashed
                    outcome = CaseOutcome(row.case.id, "crashed", -1, math.nan, "",
                                          f"the worker failed: {exc}")
                row = by_id[outcome.case_id]
                if outcome.status == "failed" and outcome.warm_start and \
                        row.case.id not in retried:
                    retried.add(row.case.id)
                    for sub, ext in (("results", ".h5"), ("logs", ".log")):
                        with contextlib.suppress(OSError):  # kept apart, not taken as done
                            os.replace(directory / sub / f"{row.case.id}{ext}",
                                       directory / sub / f"{row.case.id}{WARM_FAILED}{ext}")
                    queue.insert(0, row)
                    row.message = f"failed from the warm start {outcome.warm_start}; rerun cold"
                    continue
                row.status, row.exit_code = outcome.status, outcome.exit_code
                row.wall_time_s = outcome.wall_time_s
                found = _read_figures(directory / "results" / f"{row.case.id}.h5")
                if isinstance(found, _Found):
                    row.message, row.figures = found.message, found.figures
                else:
                    row.message = outcome.tail or f"exit code {outcome.exit_code}, no result"
                notify("done", row)
    except KeyboardInterrupt:
        report.interrupted = True
        pool.cancel(running)
        stop_running_cases()
        for row in running.values():
            row.status, row.message = "interrupted", "stopped by an interrupt"
        for row in queue:
            row.status = "not run"
    finally:
        if own_pool:
            pool.close()
    return report


# --- summaries ------------------------------------------------------------------------------
_FIXED: Final[tuple[str, ...]] = ("index", "id", "status", "exit_code", "reused", "stale",
                                  "start", "run_wall_time_s")
_FIRST_FIGURES: Final[tuple[str, ...]] = (
    "fuel_to_mach21_kg", "mass_in_orbit_kg", "max_dynamic_pressure_pa", "max_heating_w_m2",
    "max_axial_load_g", "max_normal_load_g", "ipopt_iterations", "wall_time_s")


def summary_columns(report: SweepReport, sweep: Sweep) -> list[str]:
    """Columns of the summary: case facts, parameters, key figures, result file, message."""
    figures: list[str] = list(_FIRST_FIGURES)
    for row in report.rows:
        figures += [k for k in row.figures if k not in figures]
    params = list(sweep.parameters) + list(sweep.ties)
    return [*_FIXED, *params, *figures, "result", "message"]


def summary_table(report: SweepReport, sweep: Sweep) -> tuple[list[str], list[list[Any]]]:
    """Header and rows of the summary (None where a figure is not defined).

    The rows go in the order of the swept values as the sweep file lists them (the grid, the
    first parameter slowest), not in the run's snake order.
    """
    header = summary_columns(report, sweep)
    n_fixed, n_params = len(_FIXED), len(sweep.parameters) + len(sweep.ties)
    out = []
    for row in sorted(report.rows, key=lambda r: r.case.grid):
        c = row.case
        values: list[Any] = [c.index + 1, c.id, row.status, row.exit_code, row.reused,
                             row.stale, row.start,
                             None if math.isnan(row.wall_time_s) else row.wall_time_s]
        values += [c.parameters.get(p) for p in header[n_fixed:n_fixed + n_params]]
        values += [row.figures.get(k) for k in header[n_fixed + n_params:-2]]
        result = report.directory / "results" / f"{c.id}.h5"
        values += [str(result.relative_to(report.directory)) if result.exists() else "",
                   row.message]
        out.append(values)
    return header, out


def write_summaries(report: SweepReport, sweep: Sweep) -> tuple[Path, Path]:
    """Write ``summary.csv`` and ``summary.h5`` into the sweep directory (atomically)."""
    import csv

    import h5py
    import numpy as np

    header, rows = summary_table(report, sweep)
    csv_path = report.directory / "summary.csv"
    remove_stale_temporaries(csv_path)
    tmp = temporary_path(csv_path)
    with open(tmp, "w", newline="", encoding="utf-8") as fh:
        writer = csv.writer(fh)
        writer.writerow(header)
        writer.writerows([["" if v is None else v for v in r] for r in rows])
    os.replace(tmp, csv_path)

    h5_path = report.directory / "summary.h5"
    remove_stale_temporaries(h5_path)
    tmp = temporary_path(h5_path)
    from ssto_cli import __version__

    with h5py.File(tmp, "w") as h5:
        h5.attrs.update({"kind": "sweep", "sweep_file": str(sweep.path), "base": str(sweep.base),
                         "command": sweep.command, "options": " ".join(sweep.options),
                         "combine": sweep.combine, "package_version": __version__,
                         "pool": report.pool, "interrupted": bool(report.interrupted)})
        group = h5.create_group("cases")
        for k, name in enumerate(header):
            column = [r[k] for r in rows]
            numeric = all(v is None or (isinstance(v, int | float) and not isinstance(v, bool))
                          for v in column) and any(v is not None for v in column)
            if numeric:
                group.create_dataset(name, data=np.array(
                    [np.nan if v is None else float(v) for v in column], dtype=np.float64))
            else:
                group.create_dataset(name, data=["" if v is None else str(v) for v in column],
                                     dtype=h5py.string_dtype())
    os.replace(tmp, h5_path)
    return csv_path, h5_path
