"""The ``ssto`` command: a Typer application over the package.

The command-line contract (commands, exit codes, streams, JSON keys) is in ``docs/cli.md``.
Tables and JSON go to stdout; progress, logs and warnings to stderr. Exit codes: 0 success;
1 the solver or simulation fell short of its success criteria (the result is still written,
marked failed); 2 bad input (a message naming the file and field on stderr, no traceback,
nothing written); 3 an internal error (a bug: the traceback is printed); 130 interrupted
(SIGINT or SIGTERM: nothing written, an existing result left as it was).

Commands that run something reuse three helpers: :func:`load_case_or_exit`,
:func:`default_output_path` and :func:`write_result_and_exit`.
"""

from __future__ import annotations

import json
import os
import re
import sys
import traceback
from datetime import UTC, datetime
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any, NoReturn

import typer
from typer.core import TyperArgument, TyperCommand

from ssto_cli import __version__
from ssto_cli.runtime import EXIT_INTERRUPTED, resume_collection

if TYPE_CHECKING:
    from rich.console import Console, RenderableType

    from ssto_cli.batch.sweep import CaseRow
    from ssto_cli.io.cases import LoadedCase
    from ssto_cli.io.results import Result
    from ssto_cli.model.dynamics import AscentModel
    from ssto_cli.reduced.reduce import ReducedTrajectory

__all__ = [
    "EXIT_BAD_INPUT",
    "EXIT_FELL_SHORT",
    "EXIT_INTERNAL_ERROR",
    "EXIT_INTERRUPTED",
    "EXIT_OK",
    "app",
    "default_output_path",
    "fail",
    "info",
    "load_case_or_exit",
    "main",
    "write_result_and_exit",
]

EXIT_OK = 0
"""The run met its success criteria."""
EXIT_FELL_SHORT = 1
"""The solver or the simulation fell short; the result is written and marked failed."""
EXIT_BAD_INPUT = 2
"""Bad input: a message names the file and field; nothing is written."""
EXIT_INTERNAL_ERROR = 3
"""An unexpected exception (a bug): the traceback is printed."""

RUNS_DIR = Path("runs")
"""Where a run writes when no ``--out`` is given (relative to the working directory)."""

_HELP = """\
Minimum-fuel ascent and guidance of an air-breathing single-stage-to-orbit vehicle.

Implements "Aerospace Plane Guidance Using Time-Scale Decomposition and Feedback
Linearization": the full-order minimum-fuel ascent from Mach 3 to orbit (direct
collocation), the reduced-order solution on the slow manifold, and composite guidance with
feedback-linearized fast controllers that track the dynamic-pressure, axial-load and heating
limits.

A run is described by a case file (YAML; the paper's case is configs/paper.yaml; every
dimensional value carries its unit, e.g. "2000 lbf/ft**2"). Check one with
'ssto validate configs/paper.yaml'. A run writes one HDF5 result file; read it back with
'ssto show RESULT.h5' (or '--json' for scripts).

Exit codes: 0 success; 1 the solver or simulation fell short of its success criteria (the
result is still written, marked failed); 2 bad input (the message names the file and the
field; nothing is written); 3 internal error (a bug; a traceback is printed); 130 interrupted
(Ctrl-C or SIGTERM; no result is written and an existing one is left as it was).

Tables and JSON go to stdout; progress and warnings go to stderr.
"""

class _MetavarArgument(TyperArgument):
    """An argument shown by its metavar alone (``RESULT.h5...``).

    Typer prints an argument's Python type beside its metavar in the help (``<path>``,
    ``<list[Path]>``) and braces it in the usage line (``{CASE.yaml}``); the metavar already
    says what to give.
    """

    def display_type_rich(self, ctx: Any) -> str | None:  # noqa: D102
        return None if self.metavar is not None else super().display_type_rich(ctx)

    def _usage_display_name(self) -> str:
        name = self.display_name_raw
        if self.nargs != 1 and not name.endswith("..."):
            name += "..."
        return name if self.required else f"[{name}]"


_LOADS_A_CASE = frozenset({"validate", "optimize", "reduce", "guide", "montecarlo"})
"""The commands whose start-up ends when :func:`load_case_or_exit` has loaded their case."""


class _Command(TyperCommand):
    """A command whose arguments are :class:`_MetavarArgument`.

    A command that loads no case (:data:`_LOADS_A_CASE`) ends the start-up's pause of the
    garbage collector (:func:`ssto_cli.runtime.pause_collection`) as its body starts.
    """

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        for param in self.params:
            if type(param) is TyperArgument:
                param.__class__ = _MetavarArgument

    def invoke(self, ctx: Any) -> Any:  # noqa: D102
        if self.name not in _LOADS_A_CASE:
            resume_collection()
        return super().invoke(ctx)


class _App(typer.Typer):
    """``typer.Typer`` whose commands are :class:`_Command` unless told otherwise."""

    def command(self, *args: Any, cls: type[TyperCommand] | None = None,
                **kwargs: Any) -> Any:  # noqa: D102
        return super().command(*args, cls=cls or _Command, **kwargs)


app = _App(
    name="ssto",
    help=_HELP,
    no_args_is_help=True,
    add_completion=True,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,
    context_settings={"help_option_names": ["-h", "--help"]},
)


# --- helpers for every command --------------------------------------------------------------
def info(message: str, *, quiet: bool = False) -> None:
    """Write a progress or log line to stderr (nothing when ``quiet``)."""
    if not quiet:
        typer.echo(message, err=True)


def fail(message: str, code: int = EXIT_BAD_INPUT) -> NoReturn:
    """Print ``ssto: error: ...`` lines to stderr and exit with ``code`` (2: bad input)."""
    for line in str(message).splitlines() or [""]:
        typer.echo(f"ssto: error: {line}", err=True)
    raise typer.Exit(code)


def load_case_or_exit(path: Path) -> LoadedCase:
    """Load and resolve a case file, or report every problem and exit with code 2.

    Parameters
    ----------
    path
        The case file given on the command line.

    Returns
    -------
    ssto_cli.io.cases.LoadedCase
        Verbatim text, SHA-256, checked configuration and SI domain case.
    """
    from ssto_cli.io.cases import CaseError, load_case

    try:
        return load_case(path)
    except CaseError as exc:
        fail(str(exc))
    finally:
        resume_collection()  # the start-up ends with the case (main)


_UNSAFE = re.compile(r"[^A-Za-z0-9._-]+")


def default_output_path(
    kind: str,
    case_name: str,
    runs_dir: Path | None = None,
    now: datetime | None = None,
) -> Path:
    """Name the result file of a run given no ``--out``.

    The name says what the run is: ``runs/<kind>-<case>-<UTC time>.h5``, for example
    ``runs/optimize-paper-20240501T120000Z.h5``. If that file exists, ``-2``, ``-3``, ... is
    appended, so an earlier run is never overwritten (and :func:`write_result_and_exit` writes
    without replacing, should another run take the name first).

    Parameters
    ----------
    kind
        The command (``optimize``, ``reduce``, ``guide``).
    case_name
        The case's name.
    runs_dir
        The directory; :data:`RUNS_DIR` by default.
    now
        The time to stamp; the current UTC time by default.

    Returns
    -------
    Path
        A path that did not exist when it was chosen.
    """
    directory = RUNS_DIR if runs_dir is None else Path(runs_dir)
    stamp = (now or datetime.now(UTC)).astimezone(UTC).strftime("%Y%m%dT%H%M%SZ")
    stem = f"{_UNSAFE.sub('_', kind)}-{_UNSAFE.sub('_', case_name)}-{stamp}"
    candidate = directory / f"{stem}.h5"
    counter = 2
    while candidate.exists():
        candidate = directory / f"{stem}-{counter}.h5"
        counter += 1
    return candidate


def write_result_and_exit(
    result: Result,
    out: Path | None,
    *,
    case_name: str,
    quiet: bool = False,
    runs_dir: Path | None = None,
) -> NoReturn:
    """Write a run's result and exit: 0 if it succeeded, 1 if it fell short.

    With ``out`` the file is written there (an existing file is replaced: it was asked for).
    Without, it goes to :func:`default_output_path` and never replaces a file. The path is
    reported on stderr; a failed run's message too.

    Parameters
    ----------
    result
        The run's result (its ``success`` decides the exit code).
    out
        ``--out`` as given, or None.
    case_name
        For the default name.
    quiet
        Suppress the report on stderr (errors are still printed).
    runs_dir
        Directory for the default name (:data:`RUNS_DIR` by default).
    """
    from ssto_cli.io.results import write_result

    try:
        if out is not None:
            from ssto_cli.io.outputs import OutputPathError, check_output_file

            try:  # checked before the run too; again here, as the path may have changed since
                check_output_file(out)
            except OutputPathError as exc:
                fail(str(exc))
            path = write_result(out, result, overwrite=True)
        else:
            directory = RUNS_DIR if runs_dir is None else Path(runs_dir)
            directory.mkdir(parents=True, exist_ok=True)
            while True:
                try:
                    path = write_result(default_output_path(result.kind, case_name, directory),
                                        result, overwrite=False)
                    break
                except FileExistsError:
                    continue
    except OSError as exc:
        target = out if out is not None else (RUNS_DIR if runs_dir is None else runs_dir)
        fail(f"{target}: cannot write the result file ({exc.strerror or exc})")
    # a path the user did not choose is reported even with --quiet: else nobody knows it
    told = quiet and out is not None
    if result.success:
        info(f"wrote {path}", quiet=told)
        raise typer.Exit(EXIT_OK)
    typer.echo(f"ssto: {result.kind} fell short: {result.message}", err=True)
    info(f"wrote {path} (marked failed)", quiet=told)
    raise typer.Exit(EXIT_FELL_SHORT)


def _stdout_console() -> Console:
    from ssto_cli.report.console import stdout_console

    return stdout_console()


# --- commands -------------------------------------------------------------------------------
def _version_callback(value: bool) -> None:
    if value:
        typer.echo(f"ssto-cli {__version__}")
        raise typer.Exit(EXIT_OK)


@app.callback()
def _root(
    version: Annotated[
        bool,
        typer.Option("--version", callback=_version_callback, is_eager=True,
                     help="Print the version and exit."),
    ] = False,
) -> None:
    pass


@app.command(short_help="Check a case file; print it resolved, in SI and paper units.")
def validate(
    case: Annotated[Path, typer.Argument(metavar="CASE.yaml", help="The case file to check.",
                                         show_default=False)],
    quiet: Annotated[
        bool, typer.Option("--quiet", "-q", help="Print nothing; only the exit code tells.")
    ] = False,
) -> None:
    """Check a case file and print the resolved case (SI and the paper's units).

    Every problem is reported with the file and the field (exit code 2). The table shows, for
    example, the initial altitude implied by the initial dynamic pressure and Mach number.
    """
    loaded = load_case_or_exit(case)
    if quiet:
        return
    from ssto_cli.report.tables import case_table

    console = _stdout_console()
    console.print(case_table(loaded.case, source=str(case)))
    info(f"{case}: valid case (sha256 {loaded.sha256[:16]}...)")


@app.command(short_help="Print a result's trajectory or summary as CSV or JSON.")
def export(
    result_file: Annotated[Path, typer.Argument(metavar="RESULT.h5", show_default=False,
                                                help="A result file written by a run.")],
    as_csv: Annotated[bool, typer.Option(
        "--csv", help="CSV (the default): the trajectory, one column per array headed "
                      "'name [units]'; with --summary the key figures instead.")] = False,
    as_json: Annotated[bool, typer.Option(
        "--json", help="One JSON object: the summary and the trajectory, each value with "
                       "its units.")] = False,
    summary: Annotated[bool, typer.Option(
        "--summary", help="With --csv: the summary (name, value, units, description) instead "
                          "of the trajectory.")] = False,
) -> None:
    """Print a result as plain tables (SI values with units), for readers without HDF5.

    Example: ssto export runs/qaQ.h5 --csv > qaQ.csv; ssto export runs/qaQ.h5 --json | jq
    """
    if as_csv and as_json:
        fail("--csv and --json: give one of them")
    if summary and as_json:
        fail("--summary goes with --csv (the JSON object holds the summary already)")
    from ssto_cli.io.export import result_json, summary_csv, trajectory_csv
    from ssto_cli.io.results import ResultFileError, read_result

    try:
        result = read_result(result_file)
    except ResultFileError as exc:
        fail(str(exc))
    if as_json:
        typer.echo(json.dumps(result_json(result), allow_nan=False))
    else:
        typer.echo(summary_csv(result) if summary else trajectory_csv(result), nl=False)


@app.command(short_help="Print the JSON Schema of a case file (for editors).")
def schema(
    sweep_file: Annotated[bool, typer.Option(
        "--sweep", help="The sweep file's schema instead (ssto sweep SWEEP.yaml).")] = False,
) -> None:
    """Print the JSON Schema of a case file, for editors that check YAML as it is typed.

    Dimensional fields are strings with a unit of their dimension ("2000 lbf/ft**2"), as case
    files write them. Save it and point the editor's YAML support at it, for example a first
    line '# yaml-language-server: $schema=case.schema.json' in the case file. With --sweep,
    the schema of a sweep file (base case, command, swept parameters, ties).

    Example: ssto schema > case.schema.json; ssto schema --sweep > sweep.schema.json
    """
    if sweep_file:
        from ssto_cli.batch.sweep import SweepFile
        from ssto_cli.io.json_schema import file_json_schema

        typer.echo(json.dumps(file_json_schema(SweepFile, "ssto-cli sweep file"), indent=2))
        return
    from ssto_cli.io.json_schema import case_json_schema

    typer.echo(json.dumps(case_json_schema(), indent=2))


@app.command(short_help="Summarize a result file: outcome, case, key figures.")
def show(
    result_file: Annotated[Path, typer.Argument(metavar="RESULT.h5", show_default=False,
                                                help="A result file written by a run.")],
    as_json: Annotated[
        bool, typer.Option("--json", help="Print one JSON object (SI values) and nothing else.")
    ] = False,
) -> None:
    """Summarize a result file: outcome, case, key figures, trajectory arrays."""
    from ssto_cli.io.results import ResultFileError, read_result, summary_json

    try:
        result = read_result(result_file)
    except ResultFileError as exc:
        fail(str(exc))
    if as_json:
        typer.echo(json.dumps(summary_json(result, result_file), allow_nan=False))
        return
    from ssto_cli.report.tables import result_table, trajectory_table

    # into a pipe or a file at the tables' natural width: no number broken across lines
    _print_wide(result_table(result, source=str(result_file)))
    if result.arrays:
        _print_wide(trajectory_table(result.arrays))
    for name, group in result.groups.items():
        _print_wide(trajectory_table(group, title=name))


_PLOT_HELP = "Also write PNG figures into this directory (created if missing)."


def check_outputs_or_exit(loaded: LoadedCase, out: Path | None, plot: Path | None,
                          *inputs: Path | None) -> None:
    """Before any work: exit 2 unless the run can write ``--out`` and ``--plot``.

    ``--out`` must not be an input of the run (the case, its vehicle file and decks, and
    ``inputs`` such as ``--warm-start``) nor anything but a regular file, and its directory
    must exist and be writable; ``--plot`` (or, without ``--out``, the runs directory) must be
    a writable directory or creatable.
    """
    from ssto_cli.io.outputs import (
        OutputPathError,
        check_output_directory,
        check_output_file,
        run_inputs,
    )

    try:
        if out is not None:
            sources = [*run_inputs(loaded.path, loaded.config), *(p for p in inputs if p)]
            check_output_file(out, sources)
        else:
            check_output_directory(RUNS_DIR, option="the runs directory")
        if plot is not None:
            check_output_directory(plot)
    except OutputPathError as exc:
        fail(str(exc))


def _plot_dir(plot: Path | None) -> Path | None:
    if plot is None:
        return None
    try:
        plot.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        fail(f"{plot}: cannot create the plot directory ({exc.strerror or exc})")
    return plot


def _finish_run(result: Result, out: Path | None, loaded: LoadedCase, plot_dir: Path | None,
                label: str, title: str, quiet: bool) -> NoReturn:
    """Write a run command's figures (with ``--plot``), print its summary, write the result."""
    if plot_dir is not None and result.arrays:
        from ssto_cli.report import plots
        from ssto_cli.results.figures import enabled_limits

        lim = enabled_limits(loaded.case)
        run = (label, {k: s.values for k, s in result.arrays.items()})
        plots.plot_altitude_speed(plot_dir / "altitude_speed.png", [run],
                                     lim["dynamic_pressure"], lim["heating"], title=title)
        plots.plot_constraints(plot_dir / "constraints.png", [run], lim)
        plots.plot_controls(plot_dir / "controls.png", [run])
        info(f"wrote figures to {plot_dir}", quiet=quiet)
    if not quiet and result.arrays:
        from ssto_cli.report.tables import result_table

        _stdout_console().print(result_table(result, source=str(out or "runs/")))
    write_result_and_exit(result, out, case_name=loaded.name, quiet=quiet)


def _start_jobs() -> int:
    """``ssto optimize``'s default ``--jobs``: 2 where a second core is free, else 1.

    Free: 2 cores or more and a load average over the last minute below the cores. A forked
    solve gains only on a core that nothing else wants: on this project's machine of 2
    cores, at load average 1.8 two jobs took 0.74 of one job's time, at 2-3 and more the
    same or longer (docs/benchmarks.md). A case process of ``ssto sweep``
    (started with :data:`ssto_cli.runtime.PARENT_ENV`) takes 1: the sweep's other cases take
    the cores. The same optimum either way.
    """
    from ssto_cli.runtime import PARENT_ENV

    cores = os.cpu_count() or 1
    if os.environ.get(PARENT_ENV) or cores < 2:
        return 1
    try:
        load = os.getloadavg()[0]
    except OSError:  # no load average on this system: the cores alone decide
        return 2
    return 2 if load < cores else 1


@app.command(short_help="Full-order minimum-fuel ascent by direct collocation.")
def optimize(
    case: Annotated[Path, typer.Argument(metavar="CASE.yaml", show_default=False,
                                         help="The case file.")],
    out: Annotated[Path | None, typer.Option("--out", "-o", metavar="RESULT.h5",
                                             help="Result file (default: under runs/).")] = None,
    plot: Annotated[Path | None, typer.Option("--plot", metavar="DIR", help=_PLOT_HELP)] = None,
    quiet: Annotated[bool, typer.Option("--quiet", "-q",
                                        help="No progress or tables; only the exit code and "
                                             "errors.")] = False,
    warm_start: Annotated[Path | None, typer.Option(
        "--warm-start", metavar="RESULT.h5",
        help="Start from the trajectory of this optimize result (a solved neighbour case) "
             "instead of the automatic starts; on its final mesh if it is a result of this "
             "same case.")] = None,
    jobs: Annotated[int | None, typer.Option(
        "--jobs", "-j", min=1, max=2, metavar="N", show_default="2 where a second core is "
        "free (load average below the cores), else 1; 1 in a case process of ssto sweep",
        help="Processes the automatic starts on the first mesh are solved on (1 or 2): with 2, "
             "the first start here, refined while a forked copy of this process solves the "
             "others (the refinement dropped should one of them be better). The same optimum "
             "either way.")
    ] = None,
) -> None:
    """Solve the full-order minimum-fuel ascent (paper Eqs. 1-7) by direct collocation.

    From the case's initial state to the edge of the atmosphere on the insertion condition
    (Eq. 3), maximizing the mass in orbit (Eq. 4), with the case's dynamic-pressure, axial
    and normal load and heating limits. Hermite-Simpson collocation (the OTIS method) on
    CasADi + IPOPT, a ramjet and a scramjet phase with a free switch, an automatic initial
    guess, mesh refinement to numerics.tolerance, then an independent re-integration of the
    optimal controls. Exit 1 (result written, marked failed) if IPOPT fails, the mesh error
    is still over numerics.tolerance after refinement (with numerics.max_refinements > 0; on
    a fixed mesh it is reported, not judged), or the verification misses its tolerance.

    Example: ssto optimize configs/paper-qaQ.yaml --out runs/qaQ.h5 --plot runs/qaQ
    """
    loaded = load_case_or_exit(case)
    check_outputs_or_exit(loaded, out, plot, warm_start)
    plot_dir = _plot_dir(plot)
    from ssto_cli.io.results import CaseRecord
    from ssto_cli.optimal.result import optimize_result
    from ssto_cli.results.record import Stopwatch

    clock, total = Stopwatch(), [0]

    def progress(h: dict) -> None:
        total[0] += int(h["iterations"])
        if "start" in h:  # a start of the multi-start, on the first mesh
            outcome = "converged" if h["ipopt_success"] else "did not converge"
            info(f"  start {int(h['index'])}/{int(h['count'])} ({h['start']}): "
                 f"{int(h['iterations'])} IPOPT iterations, {outcome}, objective "
                 f"{h['objective']:.6g}; {total[0]} iterations in all, "
                 f"{clock.elapsed():.0f} s", quiet=quiet)
            return
        info(
            f"  mesh pass {int(h['pass'])}: {int(h['nodes'])} nodes, {int(h['iterations'])} "
            f"IPOPT iterations, mesh error {h['max_error']:.2e}, worst limit overshoot "
            f"between nodes {100 * h['max_path_violation']:.3g} %; {total[0]} iterations "
            f"in all, {clock.elapsed():.0f} s",
            quiet=quiet,
        )

    c = loaded.case
    guesses = meshes = warm_point = None
    if warm_start is not None:
        from ssto_cli.io.results import ResultFileError, read_result
        from ssto_cli.optimal.optimize import (
            warm_start_guesses,
            warm_start_meshes,
            warm_start_point,
        )

        try:
            start = read_result(warm_start)
            if start.kind != "optimize":
                fail(f"{warm_start}: --warm-start: a {start.kind} result; expected the result "
                     "of ssto optimize")
            arrays = {k: s.values for k, s in start.arrays.items()}
            guesses = warm_start_guesses(arrays, len(c.vehicle.engine.modes))
            digest = str(getattr(loaded, "digest", ""))
            if digest and start.case is not None and start.case.digest == digest:
                # the same case: start on the mesh its solve ended on, from its NLP point
                meshes = warm_start_meshes(arrays, len(c.vehicle.engine.modes))
                warm_point = warm_start_point(start.groups) if meshes is not None else None
        except ResultFileError as exc:
            fail(f"--warm-start: {exc}")
        except ValueError as exc:
            fail(f"{warm_start}: --warm-start: {exc}")
        info(f"optimize {case}: warm start from {warm_start}", quiet=quiet)
    info(f"optimize {case}: {len(c.vehicle.engine.modes)} phases, "
         f"{c.numerics.mesh_nodes} nodes, tolerance {c.numerics.tolerance:g}", quiet=quiet)
    result = optimize_result(c, record=CaseRecord.from_loaded(loaded), guesses=guesses,
                             meshes=meshes, warm_start=str(warm_start or ""),
                             warm_point=warm_point, progress=progress,
                             jobs=jobs if jobs is not None else _start_jobs())
    _finish_run(result, out, loaded, plot_dir, c.name,
                f"Full-order optimum: {c.name}", quiet)


@app.command(short_help="Reduced-order trajectory on the slow manifold.")
def reduce(
    case: Annotated[Path, typer.Argument(metavar="CASE.yaml", show_default=False,
                                         help="The case file.")],
    out: Annotated[Path | None, typer.Option("--out", "-o", metavar="RESULT.h5",
                                             help="Result file (default: under runs/).")] = None,
    order: Annotated[int | None, typer.Option(
        "--order", metavar="0|1", min=0, max=1, show_default="the case's guidance.manifold_order",
        help="Slow-manifold order: 0 (gamma_s = 0) or 1 (gamma_s = gamma_1, Eq. 23a).")] = None,
    steps: Annotated[int, typer.Option("--steps", metavar="N", min=10, max=5000,
                                       help="Energy steps of the march.")] = 240,
    plot: Annotated[Path | None, typer.Option("--plot", metavar="DIR", help=_PLOT_HELP)] = None,
    quiet: Annotated[bool, typer.Option("--quiet", "-q",
                                        help="No progress or tables.")] = False,
) -> None:
    """Fly the reduced-order minimum-fuel trajectory on the slow manifold (Eqs. 8-23).

    At each energy the slow control maximizes Eq. (21) over altitude and throttles (coarse
    altitude grid, local refinement, best of the candidates of Eq. 22), with the limits
    bounding the altitude; the slow state (E, m) is marched in energy to past the case's
    final Mach number. Exit 1 if the march stops before it (result written).

    Example: ssto reduce configs/paper.yaml --order 1 --out runs/reduce.h5 --plot runs/reduce
    """
    loaded = load_case_or_exit(case)
    check_outputs_or_exit(loaded, out, plot)
    plot_dir = _plot_dir(plot)
    from ssto_cli.io.results import CaseRecord
    from ssto_cli.reduced.result import reduce_result

    c = loaded.case
    order = c.guidance.manifold_order if order is None else order
    info(f"reduce {case}: order {order}, {steps} energy steps", quiet=quiet)

    def progress(k: int, n: int) -> None:
        if k % max(1, n // 10) == 0:
            info(f"  step {k}/{n}", quiet=quiet)

    result = reduce_result(c, order=order, steps=steps, record=CaseRecord.from_loaded(loaded),
                           progress=progress)
    _finish_run(result, out, loaded, plot_dir, f"{c.name} (slow, order {order})",
                f"Reduced-order trajectory: {c.name}", quiet)


# --- compare and sweep ----------------------------------------------------------------------
def _slow_trajectory_for(path: Path, loaded: LoadedCase, model: AscentModel
                         ) -> ReducedTrajectory:
    """The slow trajectory of a reduce result, checked against the guide's case (exit 2)."""
    import math

    from ssto_cli.batch.compare import case_facts
    from ssto_cli.io.digest import vehicle_digest
    from ssto_cli.io.results import ResultFileError, read_result
    from ssto_cli.reduced.reduce import ReducedTrajectory

    try:
        r = read_result(path)
    except ResultFileError as exc:
        fail(f"--slow: {exc}")
    if r.kind != "reduce":
        fail(f"{path}: --slow: a {r.kind} result; expected the result of ssto reduce")
    c = loaded.case
    order = r.summary.get("order")
    if getattr(order, "value", None) != c.guidance.manifold_order:
        fail(f"{path}: --slow: a slow trajectory of order {getattr(order, 'value', '?')}; the "
             f"case's guidance.manifold_order is {c.guidance.manifold_order}")
    facts = case_facts(r)
    own = {n: (getattr(c.constraints, n).limit if getattr(c.constraints, n).enabled else None)
           for n in facts.limits}
    a = {k: s.values for k, s in r.arrays.items()}
    e0 = float(model.specific_energy(c.initial.velocity, model.earth_radius + c.initial.altitude))
    differs = []
    if facts.problem:
        differs.append(facts.problem)
    if facts.vehicle != vehicle_digest(loaded.config.vehicle, loaded.path):
        differs.append("the vehicle")
    for name, limit in own.items():
        theirs = facts.limits.get(name)
        if (limit is None) != (theirs is None) or (
                limit is not None and theirs is not None
                and not math.isclose(limit, theirs, rel_tol=1e-12)):
            differs.append(f"the {name} limit")
    try:
        from ssto_cli.io.cases import read_yaml_mapping
        from ssto_cli.io.schema import CaseConfig

        if r.case is None:
            raise ValueError("no case record")
        edge = CaseConfig.model_validate(
            read_yaml_mapping(r.case.yaml, r.case.path or "case")).target.atmosphere_edge
    except Exception:  # noqa: BLE001 - an unreadable record is reported by case_facts
        edge = math.nan
    if not math.isclose(edge, c.target.atmosphere_edge, rel_tol=1e-12):
        differs.append("the atmosphere edge")
    if "energy" not in a or not math.isclose(a["energy"][0], e0, rel_tol=1e-9) or \
            not math.isclose(a["mass"][0], c.initial.mass, rel_tol=1e-9):
        differs.append("the initial state")
    if differs:
        fail(f"{path}: --slow: computed for another case than {loaded.path}: "
             f"{', '.join(differs)} differ")
    return ReducedTrajectory(a, r.success, r.message, c.guidance.manifold_order)


@app.command(short_help="Fly the full model in closed loop under the guidance law.")
def guide(
    case: Annotated[Path, typer.Argument(metavar="CASE.yaml", show_default=False,
                                         help="The case file.")],
    out: Annotated[Path | None, typer.Option("--out", "-o", metavar="RESULT.h5",
                                             help="Result file (default: under runs/).")] = None,
    plot: Annotated[Path | None, typer.Option("--plot", metavar="DIR", help=_PLOT_HELP)] = None,
    steps: Annotated[int, typer.Option("--steps", metavar="N", min=10, max=5000,
                                       help="Energy steps of the slow trajectory the guidance "
                                            "follows.")] = 240,
    slow: Annotated[Path | None, typer.Option(
        "--slow", metavar="REDUCE.h5",
        help="Follow the slow trajectory of this reduce result instead of computing it (its "
             "case must have the same vehicle, initial state, limits and atmosphere edge, "
             "and its order the case's guidance.manifold_order).")] = None,
    quiet: Annotated[bool, typer.Option("--quiet", "-q",
                                        help="No progress or tables.")] = False,
) -> None:
    """Fly the full model (Eq. 1) in closed loop under the guidance law (Eqs. 20, 24-32).

    The case's guidance section chooses the law. composite: the slow control of the
    reduced-order solution (slow manifold of order guidance.manifold_order) plus a
    feedback-linearized fast controller (Eq. 27) on guidance.output (altitude,
    dynamic_pressure, heating, axial_load, or active: the slow solution's active limit).
    tracker: the active limit of the slow solution picks its controller, whose reference is
    the limit; full air-breathing thrust, ramjet to scramjet where their thrusts are equal.
    The law runs at guidance.update_rate (sample and hold, or continuous) until Mach
    target.final_mach. Exit 1 (result written, marked failed) if the flight ends otherwise:
    propellant exhausted, altitude out of bounds, or alpha saturated longer than
    guidance.saturation_timeout (an unstable or overdriven loop).

    Example: ssto guide configs/paper-tracker.yaml --out runs/tracker.h5 --plot runs/tracker
    """
    loaded = load_case_or_exit(case)
    check_outputs_or_exit(loaded, out, plot, slow)
    plot_dir = _plot_dir(plot)
    from ssto_cli.guidance.result import guide_result
    from ssto_cli.io.results import CaseRecord
    from ssto_cli.model.atmosphere import standard_atmosphere
    from ssto_cli.model.dynamics import AscentModel

    c = loaded.case
    g = c.guidance
    model = AscentModel(c.vehicle, standard_atmosphere())
    what = (f"composite law, output {g.output}" if g.law == "composite"
            else "constraint tracker")
    info(f"guide {case}: {what}, slow manifold of order {g.manifold_order}, "
         f"{g.update} at {g.update_rate:g} Hz", quiet=quiet)
    next_report = [0.0]

    def progress(stage: str, value: tuple) -> None:
        if stage == "manifold":
            k, n = value
            if k % max(1, n // 4) == 0:
                info(f"  slow manifold: step {k}/{n}", quiet=quiet)
        elif stage == "manifold_cache":
            info(f"  slow manifold: read from the cache, {value[0]}", quiet=quiet)
        elif value[0] >= next_report[0]:
            info(f"  flight: t = {value[0]:.0f} s, M {value[1]:.2f}", quiet=quiet)
            next_report[0] += 100.0

    trajectory = None if slow is None else _slow_trajectory_for(slow, loaded, model)
    result = guide_result(c, steps=steps, slow=trajectory, model=model,
                          record=CaseRecord.from_loaded(loaded), progress=progress)
    if plot_dir is not None and result.arrays:  # the guide's own: Figs. 4 and 5 for this flight
        from ssto_cli.batch.compare import compare_rows
        from ssto_cli.report.figures import (
            plot_dynamic_pressure_response,
            plot_slow_manifold_tracking,
        )

        run = compare_rows([(out or Path(f"{c.name}.h5"), result)])
        plot_dynamic_pressure_response(plot_dir / "dynamic_pressure.png", run)
        plot_slow_manifold_tracking(plot_dir / "slow_manifold.png", run)
    _finish_run(result, out, loaded, plot_dir, f"{c.name} (guided)",
                f"Guided flight: {c.name}", quiet)


@app.command(short_help="Compare results side by side; the paper's Figs. 2-6.")
def compare(
    result_files: Annotated[list[Path], typer.Argument(
        metavar="RESULT.h5...", show_default=False,
        help="Result files of optimize, reduce or guide runs; the first is the reference.")],
    plot: Annotated[Path | None, typer.Option(
        "--plot", metavar="DIR",
        help="Also write the paper's comparison figures (Figs. 2-6) as PNGs here.")] = None,
    as_json: Annotated[bool, typer.Option(
        "--json", help="Print one JSON object {\"rows\": [...]} (SI values) and nothing else."
    )] = False,
    as_csv: Annotated[bool, typer.Option("--csv", help="Print the rows as CSV.")] = False,
) -> None:
    """Compare results side by side: fuel, mass in orbit, time to M 21, limits and overshoots.

    Fuel to the final Mach number in kg and lbf with its difference from the first result,
    mass in orbit (optimize), time to the final Mach number, and for q, axial and normal load
    and heating the largest value, the limit, the overshoot and the time on the limit (within
    0.5 % of it), all up to the final Mach number. A result with another vehicle or final Mach
    number than the first is named on stderr and flagged, with no fuel difference.

    Example: ssto compare runs/qaQ.h5 runs/reduce1.h5 --plot runs/figures
    """
    if as_json and as_csv:
        fail("--json and --csv: give one of them")
    from ssto_cli.batch.compare import compare_rows, row_units, rows_csv
    from ssto_cli.io.results import ResultFileError, read_result
    from ssto_cli.report.batch_tables import comparison_table

    loaded = []
    for path in result_files:
        try:
            loaded.append((path, read_result(path)))
        except ResultFileError as exc:
            fail(str(exc))
    runs = compare_rows(loaded)
    for run in runs:
        if not run.row["comparable"]:
            typer.echo(f"ssto: warning: {run.path}: not comparable with {runs[0].path}: "
                       f"{run.row['incomparable_reason']}", err=True)
    figures: dict[str, object] = {}
    plot_dir = _plot_dir(plot)
    if plot_dir is not None:
        from ssto_cli.report.figures import comparison_figures

        written, skipped = comparison_figures(plot_dir, runs)
        for path in written.values():
            info(f"wrote {path}")
        for stem, reason in skipped.items():
            info(f"skipped {stem}: {reason}")
        figures = {"written": {k: str(v) for k, v in written.items()}, "skipped": skipped}
    rows = [run.row for run in runs]
    if as_json:
        from ssto_cli.io.results import _json_value

        doc: dict[str, object] = {"rows": [{k: _json_value(v) for k, v in r.items()}
                                           for r in rows], "units": row_units()}
        if figures:
            doc["figures"] = figures
        typer.echo(json.dumps(doc, allow_nan=False))
    elif as_csv:
        typer.echo(rows_csv(rows), nl=False)
    else:
        _print_wide(comparison_table(runs))


def _print_wide(table: RenderableType) -> None:
    """Print a table to stdout; into a file or a pipe at its natural width, one line a row."""
    from ssto_cli.report.console import print_wide

    print_wide(table)


def _check_command_options(command: str, options: list[str]) -> str | None:
    """Why this application's own parser refuses a sweep's extra options, or None."""
    try:
        typer.main.get_command(app).commands[command].make_context(  # type: ignore[attr-defined]
            command, ["case.yaml", *options])
    except typer.exceptions.TyperException as exc:  # the parser's usage errors
        return f"ssto {command} does not accept them: {exc.format_message()}"
    return None


@app.command(short_help="Run a base case over swept parameters, in parallel.")
def sweep(
    sweep_file: Annotated[Path, typer.Argument(
        metavar="SWEEP.yaml", show_default=False,
        help="The sweep file: base case, command, parameters (docs/cli.md).")],
    jobs: Annotated[int | None, typer.Option(
        "--jobs", "-j", min=1, metavar="N",
        help="Cases run at once (default: the number of CPUs; with --scheduler, the "
             "cluster's worker threads).")] = None,
    scheduler: Annotated[str | None, typer.Option(
        "--scheduler", metavar="ADDRESS",
        help="Run the cases on this Dask distributed scheduler (tcp://host:8786) instead of "
             "the local pool; needs the 'cluster' extra.")] = None,
    out: Annotated[Path | None, typer.Option(
        "--out", "-o", metavar="DIR",
        help="Sweep directory (default: runs/sweep-<name>); a rerun skips its finished "
             "cases.")] = None,
    no_continuation: Annotated[bool, typer.Option(
        "--no-continuation",
        help="optimize: start every case from the automatic starts, not from a solved "
             "neighbour.")] = False,
    dry_run: Annotated[bool, typer.Option(
        "--dry-run", help="Check and list the expanded cases; run nothing.")] = False,
    reuse_stale: Annotated[bool, typer.Option(
        "--reuse-stale",
        help="Keep the results of an earlier run that were computed by other code or for "
             "another resolved case (a changed default), flagged stale, instead of running "
             "those cases again.")] = False,
) -> None:
    """Run a base case over swept parameters, in parallel, each case through the real CLI.

    Every expanded case is checked before anything runs (exit 2 naming the file and field if
    one is bad). Each case runs as its own 'ssto <command>' subprocess; its result is
    DIR/results/<id>.h5, <id> a digest of the resolved case, so a rerun skips finished
    cases. A failure or crash in one case never stops the others. Writes DIR/summary.csv and
    DIR/summary.h5 with the key figures per case. Exit 0 if every case is ok, 1 if any failed
    or crashed, 2 for a bad sweep file, 130 if interrupted.

    Example: ssto sweep configs/sweeps/qmax.yaml --jobs 2
    """
    from ssto_cli.batch.sweep import load_sweep, run_sweep, summary_table
    from ssto_cli.io.cases import CaseError

    try:
        spec = load_sweep(sweep_file, check_options=_check_command_options)
    except CaseError as exc:
        fail(str(exc))
    directory = out if out is not None else RUNS_DIR / f"sweep-{spec.name}"
    info(f"sweep {sweep_file}: {len(spec.cases)} {spec.command} cases "
         f"({spec.combine} of {', '.join(spec.parameters)}) into {directory}")
    if dry_run:
        from ssto_cli.report.batch_tables import sweep_cases_table

        _print_wide(sweep_cases_table(spec, str(sweep_file)))
        return
    try:
        directory.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        fail(f"{directory}: cannot create the sweep directory ({exc.strerror or exc})")

    from ssto_cli.report.console import count_progress

    try:
        with count_progress(f"sweep {spec.name}", len(spec.cases)) as bar:
            def on_event(kind: str, row: CaseRow) -> None:
                if kind == "start":
                    return
                if kind == "unreadable":
                    bar.note(f"case {row.case.index + 1}: {row.message}")
                    return
                c = row.case
                done = (("done earlier" + (f", stale: {row.stale}" if row.stale else ""))
                        if kind == "reused" else f"{row.wall_time_s:.1f} s, {row.start}")
                line = (f"{row.status:9s} case {c.index + 1}/{len(spec.cases)} {c.id} "
                        f"({c.label()}; {done})")
                bar.advance(line if row.status == "ok" else f"{line}: {row.message}")

            report = run_sweep(spec, directory, jobs=jobs, scheduler=scheduler,
                               continuation=False if no_continuation else None,
                               on_event=on_event, reuse_stale=reuse_stale)
    except RuntimeError as exc:  # the directory in use, no Dask scheduler
        fail(str(exc))
    header, rows = summary_table(report, spec)
    if not report.interrupted:
        from ssto_cli.report.batch_tables import sweep_summary_table

        _print_wide(sweep_summary_table(spec, report, header, rows))
    info(f"wrote {' and '.join(map(str, report.summaries))}")
    counts = {s: report.count(s) for s in ("ok", "failed", "bad-input", "crashed")}
    info("cases: " + ", ".join(f"{v} {k}" for k, v in counts.items() if v)
         + (f" ({sum(r.reused for r in report.rows)} done in an earlier run)"
            if any(r.reused for r in report.rows) else ""))
    kept = sum(1 for r in report.rows if r.stale)
    if kept:
        typer.echo(f"ssto: warning: {kept} kept results are stale (--reuse-stale): computed by "
                   "other code or for another resolved case; run without --reuse-stale to "
                   "redo them", err=True)
    if report.interrupted:
        left = sum(1 for r in report.rows if r.status in ("interrupted", "not run"))
        typer.echo(f"ssto: sweep interrupted: {left} cases not finished; run the same command "
                   "again to finish them (finished cases are kept)", err=True)
        from ssto_cli import runtime

        runtime.mark_reported()
        raise typer.Exit(EXIT_INTERRUPTED)
    for r in report.rows:
        if r.status != "ok":
            typer.echo(f"ssto: sweep: case {r.case.index + 1} ({r.case.label()}) {r.status}: "
                       f"{r.message}", err=True)
    raise typer.Exit(report.exit_code)


@app.command()
def montecarlo(
    case: Annotated[Path, typer.Argument(metavar="CASE.yaml", show_default=False,
                                         help="The case file, with a dispersions: block.")],
    runs: Annotated[int, typer.Option("--runs", "-n", min=1, max=1_000_000, metavar="N",
                                      help="Runs of the campaign (a rerun with more reuses "
                                           "the finished ones).")] = 100,
    seed: Annotated[int, typer.Option("--seed", min=0, metavar="S",
                                      help="Campaign seed: run k draws from (S, k).")] = 0,
    jobs: Annotated[int, typer.Option("--jobs", "-j", min=1, max=256, metavar="N",
                                      help="Processes flying the runs: this one and N - 1 "
                                           "workers.")] = 1,
    scheduler: Annotated[str | None, typer.Option(
        "--scheduler", metavar="ADDRESS",
        help="Fly the runs on this Dask distributed scheduler (tcp://host:8786).")] = None,
    out: Annotated[Path | None, typer.Option(
        "--out", "-o", metavar="DIR",
        help="Campaign directory (default: runs/montecarlo-<case>-seed<S>); a rerun resumes "
             "it.")] = None,
    plot: Annotated[Path | None, typer.Option("--plot", metavar="DIR", help=_PLOT_HELP)] = None,
    steps: Annotated[int, typer.Option("--steps", metavar="N", min=10, max=5000,
                                       help="Energy steps of the slow trajectory the guidance "
                                            "follows.")] = 240,
    as_json: Annotated[bool, typer.Option("--json", help="Print the summary as one JSON "
                                                         "object.")] = False,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No progress.")] = False,
) -> None:
    """Fly a dispersion campaign of the case's guidance (its dispersions: block).

    The guidance keeps its nominal model; the flown vehicle, atmosphere, initial state and
    sensors are drawn. Each run's draws come from the seed and the run index, so run k is
    the same flight on any number of jobs or a Dask cluster. Every finished run is kept
    under DIR/runs/, so an interrupted campaign resumes and a larger --runs flies only the
    new runs. Writes DIR/runs.csv and runs.h5 (per run: drawn inputs and key figures), summary.csv,
    summary.json (success rate with its 95 % Clopper-Pearson interval, mean, sigma,
    percentiles) and sensitivity.csv (Spearman rank correlations). Exit 0 when every run
    was flown (whatever the flights' outcome), 1 if the slow manifold fails, 2 for bad
    input, 130 if interrupted.

    Example: ssto montecarlo configs/montecarlo/paper-tracker.yaml --runs 200 --jobs 2
    """
    loaded = load_case_or_exit(case)
    if loaded.case.dispersions is None:
        fail(f"{case}: dispersions: the case has no dispersions block; expected the "
             "uncertain inputs (see configs/montecarlo/paper-tracker.yaml)")
    from ssto_cli.batch.montecarlo import campaign_fingerprint, foreign_campaign, run_montecarlo

    directory = out if out is not None else RUNS_DIR / f"montecarlo-{loaded.name}-seed{seed}"
    from ssto_cli.io.outputs import OutputPathError, check_output_directory

    try:
        check_output_directory(directory, option="--out")
        if plot is not None:
            check_output_directory(plot)
    except OutputPathError as exc:
        fail(str(exc))
    foreign = foreign_campaign(directory, campaign_fingerprint(loaded, seed))
    if foreign:
        fail(foreign)
    plot_dir = _plot_dir(plot)

    step, shown = max(1, runs // 10), [0]

    def progress(stage: str, value: Any) -> None:
        if stage == "manifold":
            info(f"montecarlo {case}: {runs} runs, seed {seed}, "
                 f"{'Dask ' + scheduler if scheduler else f'{jobs} job(s)'}, into {directory}",
                 quiet=quiet)
        elif stage == "nominal":
            info(f"  nominal flight: fuel {value['fuel_to_mach21_kg']:.0f} kg", quiet=quiet)
        else:
            done, total, reused = value
            if done == reused and reused:
                info(f"  {reused} runs finished earlier, reused", quiet=quiet)
            elif done and (done == total or done // step > shown[0] // step):
                info(f"  runs: {done}/{total}", quiet=quiet)
            shown[0] = done

    try:
        report = run_montecarlo(loaded, directory, runs=runs, seed=seed, jobs=jobs,
                                scheduler=scheduler, steps=steps, progress=progress)
    except ValueError as exc:
        typer.echo(f"ssto: montecarlo: {exc}", err=True)
        raise typer.Exit(EXIT_FELL_SHORT) from None
    except KeyboardInterrupt:
        from ssto_cli import runtime

        typer.echo(f"ssto: montecarlo interrupted: the finished runs are kept in {directory}; "
                   "run the same command again to resume", err=True)
        runtime.mark_reported()
        raise typer.Exit(EXIT_INTERRUPTED) from None
    s = report.summary
    if plot_dir is not None:
        from ssto_cli.report.montecarlo import plot_campaign
        from ssto_cli.results.figures import enabled_limits

        lim = enabled_limits(loaded.case)
        plot_campaign(plot_dir, report.records, report.envelope_speeds, report.nominal_arrays,
                      s["nominal"]["fuel_to_mach21_kg"], s["drivers"],
                      lim["dynamic_pressure"], lim["heating"])
    if as_json:
        typer.echo(json.dumps(s, allow_nan=True))
    elif not quiet:
        from ssto_cli.report.montecarlo import campaign_table

        _print_wide(campaign_table(s))
    info(f"wrote {directory}/runs.csv, runs.h5, summary.csv, summary.json, sensitivity.csv"
         + (f" and figures in {plot_dir}" if plot_dir else ""), quiet=quiet)


def main() -> None:
    """Run the ``ssto`` command (the console-script entry point).

    An unexpected exception is a bug, not a run that fell short: its traceback is printed and
    the exit code is :data:`EXIT_INTERNAL_ERROR` (3), so that a script never takes a crash
    for exit code 1 ("result written, marked failed"). SIGINT and SIGTERM stop any command
    with exit code 130 and one line on stderr, writing no result (:mod:`ssto_cli.runtime`).
    """
    from ssto_cli import runtime

    try:
        runtime.install()
        runtime.pause_collection()  # until the command's case is loaded (load_case_or_exit)
        app(prog_name="ssto")
    except SystemExit as exc:  # Typer turns a KeyboardInterrupt into exit code 130
        if exc.code == EXIT_INTERRUPTED and runtime.interrupt_message():
            typer.echo(runtime.interrupt_message(), err=True)
        raise
    except KeyboardInterrupt:
        typer.echo(runtime.interrupt_message() or "ssto: interrupted", err=True)
        sys.exit(EXIT_INTERRUPTED)
    except Exception:  # noqa: BLE001 - the last line of defence, reported in full
        traceback.print_exc()
        typer.echo("ssto: internal error (a bug): please report the traceback above", err=True)
        sys.exit(EXIT_INTERNAL_ERROR)
