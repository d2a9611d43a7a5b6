"""``ssto optimize``: the full-order minimum-fuel ascent, solved and checked.

Ties :mod:`ssto_cli.optimal.ascent` (the problem) to :mod:`ssto_cli.ocp` (the solver): builds the
problem and its automatic initial guess from a case, solves it with mesh refinement, verifies
the result by re-integration, and gathers the key figures. The command-line layer writes the
result file and the tables.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import lru_cache, partial
from pathlib import Path
from typing import Any

import numpy as np

from ssto_cli import ocp
from ssto_cli.model import orbit
from ssto_cli.model.atmosphere import standard_atmosphere
from ssto_cli.model.case import Case
from ssto_cli.model.dynamics import AscentModel
from ssto_cli.optimal import ascent
from ssto_cli.optimal.verification import verified
from ssto_cli.results.figures import ConstraintArc

__all__ = [
    "InfeasibleCase",
    "OptimizeOutcome",
    "check_initial_state",
    "PATH_TOLERANCE",
    "REFINEMENT_IPOPT",
    "REFINEMENT_WARM_IPOPT",
    "STATE_TOLERANCE",
    "initial_meshes",
    "nlp_point_groups",
    "run_optimize",
    "solver_options",
    "warm_start_guesses",
    "warm_start_meshes",
    "warm_start_point",
    "verification_tolerances",
]

STATE_TOLERANCE = 1e-3
"""Largest re-integrated state error (relative to each state's scale) a verified optimum may
have at the paper cases' mesh tolerance 1e-5; the re-integration restarts from the collocated
state at every node. For another mesh tolerance it scales with it: 100 x tolerance, within
[1e-4, 5e-2] (:func:`verification_tolerances`)."""

PATH_TOLERANCE = 5e-3
"""Largest violation of a limit between the collocation points (relative to the limit) that
a verified optimum may have: 0.5 % at mesh tolerance 1e-5 or finer; 500 x tolerance, up to
2 %, on coarser meshes. Mesh refinement aims at a fifth of it."""


def verification_tolerances(mesh_tolerance: float) -> tuple[float, float]:
    """(state, path) tolerances of the verification for a case's mesh tolerance."""
    state = min(max(100.0 * mesh_tolerance, 1e-4), 5e-2)
    path = min(max(500.0 * mesh_tolerance, PATH_TOLERANCE), 2e-2)
    return state, path


RAMJET_SHARE = 0.2
"""Share of the first mesh's segments given to the ramjet phase (it covers M 3 to about M 5,
the first 80 s of a 1000-1500 s ascent, with the sharpest transients)."""


class InfeasibleCase(Exception):
    """A case whose limits cannot be met from its own initial state (no solve is tried)."""


def check_initial_state(case: Case, model: AscentModel) -> None:
    """Raise :class:`InfeasibleCase` if a state-only limit is already exceeded at the start.

    The initial state is fixed, and dynamic pressure (Eq. 5) and heating (Eq. 7) depend on the
    state alone, so no control can bring them under a limit they already exceed.
    """
    ic = case.initial
    r = model.earth_radius + ic.altitude
    checks = (
        (
            "dynamic pressure",
            case.constraints.dynamic_pressure,
            float(model.flight_condition(ic.velocity, r).dynamic_pressure),
            "Pa",
        ),
        ("heating", case.constraints.heating, float(model.heating_rate(ic.velocity, r)), "W/m^2"),
    )
    for name, c, value, unit in checks:
        if c.enabled and value > c.limit * (1.0 + 1e-9):
            raise InfeasibleCase(
                f"the {name} limit cannot be met: the initial state already has {name} "
                f"{value:.6g} {unit}, above the limit {c.limit:.6g} {unit} "
                f"(by {100 * (value / c.limit - 1):.3g} %)"
            )


@dataclass
class OptimizeOutcome:
    """What one optimization produced."""

    ascent: ascent.AscentProblem
    solution: ocp.Solution
    verification: ocp.VerificationReport
    arrays: dict[str, np.ndarray]
    success: bool
    message: str
    mass_in_orbit: float
    final_time: float
    arcs: list[ConstraintArc]
    wall_time: float
    options: dict[str, Any] = field(default_factory=dict)
    starts: list[dict[str, float]] = field(default_factory=list)
    build_time: float = 0.0
    """Seconds building the NLPs (expressions and solver objects), all starts and passes."""
    solve_time: float = 0.0
    """Seconds inside IPOPT, all starts and passes."""
    verify_time: float = 0.0
    """Seconds of the re-integration check."""
    verification_reused: bool = False
    """The check's report was this solution's, read back (:mod:`ssto_cli.optimal.verification`)."""


@lru_cache(maxsize=8)
def _point_compiler(directory: Path | None) -> Callable[[Any], Any] | None:
    """Machine code for the optimizer's per-point derivative functions, kept in ``directory``.

    One object per directory, so that the functions compiled (or loaded) once are reused by
    every later solve of the process (:func:`ssto_cli.ocp.hessian.point_functions`, which
    finds their libraries by a key before building them: ``NativeCompiler.load``).
    """
    if directory is None:
        return None
    from ssto_cli.numerics.compiled import NativeCompiler

    return NativeCompiler(directory)


def solver_options(case: Case, print_level: int = 0) -> ocp.SolverOptions:
    """IPOPT's settings for a case: the exact Hessian and Jacobian assembled from per-point ones.

    The point functions' derivatives are compiled to machine code in the cache's directory
    of compiled functions (:func:`ssto_cli.reduced.cache.native_directory`; CasADi's virtual
    machine when the cache is off). Same derivatives as CasADi's own, so the same iterates to
    rounding (docs/models.md, "assembled derivatives").
    """
    from ssto_cli.reduced.cache import native_directory

    return ocp.SolverOptions(
        max_iterations=case.numerics.max_iterations, print_level=print_level,
        hessian="assembled", point_compiler=_point_compiler(native_directory()),
    )


REFINEMENT_IPOPT = {"nlp_scaling_method": "none"}
"""IPOPT options of the mesh passes (the refinement from the best start), beyond
:func:`solver_options`: no gradient-based scaling of the NLP, whose variables and rows the
transcription scales already by their nominal values (docs/models.md, "scaling"). IPOPT's
default scaling divides the rows whose gradient exceeds 100 at the starting point; without
it passes 2-4 of ``paper-qaQ`` took 75, 75 and 42 iterations instead of 98, 78 and 45, to
the same optimum. The starts keep it: on the first mesh, from the marched guesses, it saves
iterations (211 against 237 without; docs/benchmarks.md)."""

REFINEMENT_WARM_IPOPT = {"mu_strategy": "monotone", "mu_init": 1e-9}
"""IPOPT options of the warm-started mesh passes (``SolverOptions.warm_extra``): the barrier
parameter started at 1e-9, near the tolerance that the carried point nearly meets, and
lowered by the monotone strategy (the adaptive one ignores ``mu_init`` and starts from the
point's complementarity, as far from an optimum). On ``paper-qaQ`` the warm passes took 14,
35 and 5 IPOPT iterations instead of 20, 36, 9 and 28 (one pass fewer, fuel to M 21 -1.6e-5
of itself); from 1e-6 they went astray, the mesh error back to 5.4e-4 (docs/benchmarks.md)."""


def _diagnose_propellant(case: Case, meshes: list, options: ocp.SolverOptions) -> str:
    """Tell, after a failed solve, whether the orbit is reached if the dry mass does not bind.

    Solves the same ascent on the first mesh without the dry-mass floor. If that succeeds
    with a mass in orbit below the dry mass, the propellant is what cannot be met.
    """
    free = dataclasses.replace(case, vehicle=dataclasses.replace(case.vehicle, dry_mass=0.0))
    model = AscentModel(free.vehicle, standard_atmosphere())
    ap = ascent.build_ascent(free, model)
    best = None
    march = ascent.q_boundary_march(ap)
    for climb, rocket in ascent.TERMINAL_GUESSES:
        trial = ocp.solve(
            ap.problem,
            ascent.guess_with_climb(ap, *march, climb_deg=climb, rocket=rocket),
            transcription=free.numerics.transcription,
            meshes=meshes,
            max_refinements=0,
            tolerance=1.0,
            options=options,
        )
        if trial.status == "Solve_Succeeded" and (best is None or trial.objective < best.objective):
            best = trial
    if best is None:
        return "the orbit is not reached even without the dry-mass floor"
    m_orbit = -(best.objective - ascent.TIME_PENALTY * best.final_time)
    dry = case.vehicle.dry_mass
    if m_orbit < dry:
        return (
            f"the propellant cannot reach this orbit: without the dry-mass floor the best "
            f"ascent puts {m_orbit:,.0f} kg into orbit, {dry - m_orbit:,.0f} kg below the dry "
            f"mass {dry:,.0f} kg"
        )
    return f"without the dry-mass floor the orbit is reached with {m_orbit:,.0f} kg"


REDUCED_START_STEPS = 120
"""Energy steps of the first-order slow trajectory used as one of the optimizer's starts."""


def _starting_guesses(case: Case, model: AscentModel, ap: ascent.AscentProblem
                      ) -> list[tuple[str, Callable[[], list[ocp.PhaseGuess] | None]]]:
    """The optimizer's starts: three terminal-climb guesses, then the slow trajectory.

    Each a label and a function making its guess when called (None: no guess). The slow
    trajectory (first order, ``REDUCED_START_STEPS`` energy steps, plus a straight climb)
    is the best start on two of the paper's three cases; on the third a terminal-climb
    guess is. It gives no guess if the march does not reach the final Mach number. The
    three climbs share one q-boundary march, made by the first of them to be called.
    """
    marched: list[ascent.March] = []

    def climb(climb_deg: float, rocket: bool) -> list[ocp.PhaseGuess]:
        if not marched:
            marched.append(ascent.q_boundary_march(ap))
        t, v, gam, h, m, alpha, mode = marched[0]
        return ascent.guess_with_climb(ap, t, v, gam, h, m, alpha, mode, climb_deg=climb_deg,
                                       rocket=rocket)

    def slow() -> list[ocp.PhaseGuess] | None:
        from ssto_cli.reduced.reduce import reduced_trajectory

        rt = reduced_trajectory(case, model, order=1, steps=REDUCED_START_STEPS)
        if not rt.success:
            return None
        a = rt.arrays
        return ascent.guess_with_climb(
            ap, a["time"], a["speed"], a["flight_path_angle"], a["altitude"], a["mass"],
            a["alpha"], a["mode"],
        )

    plan: list[tuple[str, Callable[[], list[ocp.PhaseGuess] | None]]] = [
        (f"climb {c:g} deg" + (", rocket" if r else ""), partial(climb, c, r))
        for c, r in ascent.TERMINAL_GUESSES
    ]
    plan.append(("slow trajectory", slow))
    return plan


Start = tuple[str, list[ocp.PhaseGuess], ocp.Solution]
"""A start solved: its label, its guess and its solve on the first mesh."""


class _Superseded(Exception):
    """A start solved in the child beats the one whose refinement has begun."""


def _best(starts: list[Start]) -> Start | None:
    """The start to refine: the first of least objective among those IPOPT solved."""
    best = None
    for st in starts:
        ok = st[2].status == "Solve_Succeeded"
        if ok and (best is None or st[2].objective < best[2].objective):
            best = st
    return best


def _solve_starts(plan: list[tuple[str, Callable[[], list[ocp.PhaseGuess] | None]]],
                  solve_start: Callable[[list[ocp.PhaseGuess]], ocp.Solution],
                  jobs: int = 1,
                  report: Callable[[int, int, Start], None] | None = None,
                  prepare: Callable[[], None] | None = None,
                  speculate: Callable[[Start, Callable[[], bool]], ocp.Solution] | None = None,
                  ) -> tuple[list[Start], ocp.Solution | None]:
    """The starts of ``plan`` solved, in its order (those without a guess left out).

    One process (``jobs`` 1) makes every guess, then solves them one by one, calling
    ``report(k, n, start)`` as the k-th of n ends. With ``jobs`` 2 the plan is split: this
    process makes the guesses of its part and calls ``prepare`` (so that the child shares
    their march and the NLP's solver that ``prepare`` builds), then forks a child
    (:mod:`ssto_cli.optimal.forked`) that makes and solves the rest while this process
    solves its own; ``report`` is called for each start once the child's are in. The
    child's solves come back without their phase trajectories (:func:`_portable`), which
    the refinement does not read: it starts from the NLP point and multipliers on the same
    mesh. Should the child fail, this process solves its starts too.

    With ``speculate`` (and 2 jobs) this process takes the first start alone and, once it
    is solved, refines it while the child solves the others: ``speculate(start, check)``,
    whose ``check()``, called between mesh passes, says whether the child's starts are in
    (True) and raises :class:`_Superseded` when one of them is the better start. The
    refinement is then the second value, or None when it was superseded (or the first
    start failed): the caller refines :func:`_best` of the starts itself. Either way the
    starts and the refinement are those one process makes, bit for bit.
    """

    def made(items: list) -> list[tuple[str, list[ocp.PhaseGuess]]]:
        return [(label, g) for label, make in items if (g := make()) is not None]

    def solved(items: list[tuple[str, list[ocp.PhaseGuess]]], count: int = 0) -> list[Start]:
        out: list[Start] = []
        for label, guess in items:
            out.append((label, guess, solve_start(guess)))
            if count and report is not None:
                report(len(out), count, out[-1])
        return out

    if jobs < 2 or len(plan) < 2:
        guesses = made(plan)
        return solved(guesses, len(guesses)), None
    from ssto_cli.optimal.forked import fork_call

    split = 1 if speculate is not None else (len(plan) + 1) // 2
    mine = made(plan[:split])
    if prepare is not None:
        prepare()
    child = fork_call(lambda: [(lab, g, _portable(t)) for lab, g, t in solved(made(plan[split:]))])
    everything: list[Start] = []
    collected: list[bool] = []

    def collect(wait: bool) -> bool:
        """The child's starts appended to this process's, once it has them (or ``wait``)."""
        if collected:
            return True
        if child is not None and not wait and not child.ready():
            return False
        ok, theirs = child.result() if child is not None else (False, [])
        rest: list[Start] = list(theirs) if ok else solved(made(plan[split:]))
        everything.extend(out + rest)
        collected.append(True)
        if report is not None:
            for k, st in enumerate(everything, 1):
                report(k, len(everything), st)
        return True

    refined = None
    try:
        out = solved(mine)
        if speculate is not None and out and _best(out) is out[0]:

            def check() -> bool:
                if not collect(False):
                    return False
                if _best(everything) is not out[0]:
                    raise _Superseded
                return True

            try:
                refined = speculate(out[0], check)
            except _Superseded:
                refined = None
        collect(True)
    finally:
        if child is not None:
            child.cancel()
    if refined is not None and _best(everything) is not out[0]:  # refined before the child ended
        refined = None
    return everything, refined


def _start_record(st: Start) -> dict[str, Any]:
    """A start as the outcome's ``starts`` and the progress report give it."""
    label, _, trial = st
    return {"start": label, "objective": trial.objective,
            "ipopt_success": float(trial.status == "Solve_Succeeded"),
            "iterations": float(trial.iterations)}


def _portable(sol: ocp.Solution) -> ocp.Solution:
    """``sol`` without what does not pickle or cross processes: its phases and spikes."""
    return dataclasses.replace(sol, phases=[], control_spikes=[])


def initial_meshes(case: Case, n_phases: int) -> list[np.ndarray]:
    """First meshes: ``numerics.mesh_nodes`` nodes shared among the phases."""
    segments = max(case.numerics.mesh_nodes - n_phases, 2 * n_phases)
    if n_phases == 1:
        return [ocp.uniform_mesh(segments)]
    first = max(4, round(RAMJET_SHARE * segments))
    rest = max(4, segments - first)
    per_phase = [first] + [max(4, rest // (n_phases - 1))] * (n_phases - 1)
    return [ocp.uniform_mesh(n) for n in per_phase]


WARM_START_ARRAYS = ("time", "speed", "flight_path_angle", "altitude", "mass", "alpha",
                     "throttle_airbreather", "throttle_rocket", "mode")
"""Trajectory arrays of an optimize result that :func:`warm_start_guesses` reads."""


def warm_start_guesses(arrays: dict[str, np.ndarray], n_phases: int) -> list[ocp.PhaseGuess]:
    """Phase guesses from the trajectory of a solved neighbour (continuation).

    The trajectory (as :func:`ssto_cli.optimal.ascent.trajectory_arrays` writes it into a result
    file) is split where its ``mode`` changes; each later phase starts at the last sample of
    the one before, where the phases meet. The optimizer then starts from this guess alone,
    without the multi-start.

    Parameters
    ----------
    arrays
        The arrays of :data:`WARM_START_ARRAYS`.
    n_phases
        Phases of the problem to start (one per air-breathing mode).

    Raises
    ------
    ValueError
        When an array is missing or the trajectory does not have ``n_phases`` modes.
    """
    missing = [k for k in WARM_START_ARRAYS if k not in arrays]
    if missing:
        raise ValueError(f"the trajectory lacks {', '.join(missing)}; expected the result of "
                         "ssto optimize")
    mode = np.asarray(arrays["mode"])
    starts = [0, *(np.flatnonzero(np.diff(mode) != 0) + 1).tolist(), mode.size]
    if len(starts) - 1 != n_phases:
        raise ValueError(f"the trajectory has {len(starts) - 1} engine phases; the case has "
                         f"{n_phases}")
    t = np.asarray(arrays["time"])
    x = np.vstack([arrays[k] for k in ("speed", "flight_path_angle", "altitude", "mass")])
    u = np.vstack([arrays[k] for k in ("alpha", "throttle_airbreather", "throttle_rocket")])
    guesses = []
    for k in range(n_phases):
        a, b = max(starts[k] - 1, 0), starts[k + 1]
        guesses.append(ocp.PhaseGuess(t[a:b] - t[a], x[:, a:b], u[:, a:b]))
    return guesses


def warm_start_meshes(arrays: dict[str, np.ndarray], n_phases: int) -> list[np.ndarray] | None:
    """The meshes a trajectory was solved on, from its samples; None when they cannot be read.

    :func:`ssto_cli.optimal.ascent.trajectory_arrays` samples each segment at its start and
    middle (and the phase's last node), so every other sample of a phase is a node. With
    these meshes a warm start on the same case begins where the converged solve ended.
    """
    try:
        guesses = warm_start_guesses(arrays, n_phases)
    except ValueError:
        return None
    meshes = []
    for g in guesses:
        t = np.asarray(g.t, float)
        if t.size < 3 or t.size % 2 == 0 or t[-1] <= 0.0:
            return None
        nodes, mids = t[::2], t[1::2]
        if not np.allclose(mids, 0.5 * (nodes[:-1] + nodes[1:]), rtol=0.0,
                           atol=1e-9 * t[-1]) or np.any(np.diff(nodes) <= 0.0):
            return None
        tau = (nodes - nodes[0]) / (nodes[-1] - nodes[0])
        tau[0], tau[-1] = 0.0, 1.0
        meshes.append(tau)
    return meshes


NLP_GROUPS = {"nlp_variables": ("z", "lam_x"), "nlp_constraints": ("lam_g",)}
"""Result groups holding the solve's NLP point (scaled variables) and its multipliers."""


def nlp_point_groups(sol: ocp.Solution) -> dict[str, dict[str, Any]]:
    """The groups of :data:`NLP_GROUPS` for a result file, empty when ``sol`` has no point.

    A later ``--warm-start`` from the result on the same case and mesh gives them to IPOPT
    (:func:`warm_start_point`), which then starts at the optimum instead of re-discovering
    its multipliers from the trajectory alone.
    """
    from ssto_cli.results.record import Series

    if sol.z is None or sol.lam_g is None or sol.lam_x is None:
        return {}
    what = {"z": "the NLP's variables, scaled (states, controls and duration per phase)",
            "lam_x": "IPOPT's multipliers of the variables' bounds",
            "lam_g": "IPOPT's multipliers of the constraints"}
    return {group: {k: Series(np.asarray(getattr(sol, k), float), "1", what[k]) for k in keys}
            for group, keys in NLP_GROUPS.items()}


def warm_start_point(groups: dict[str, dict[str, Any]]) -> dict[str, np.ndarray] | None:
    """The NLP point and multipliers of a result (:func:`nlp_point_groups`), or None."""
    try:
        return {k: np.asarray(groups[g][k].values, float)
                for g, keys in NLP_GROUPS.items() for k in keys}
    except KeyError:
        return None


def run_optimize(
    case: Case,
    *,
    guesses: list[ocp.PhaseGuess] | None = None,
    meshes: list[np.ndarray] | None = None,
    warm: ocp.Solution | None = None,
    progress: Callable[[dict[str, float]], None] | None = None,
    print_level: int = 0,
    jobs: int = 1,
) -> OptimizeOutcome:
    """Solve the minimum-fuel ascent of ``case`` and verify it.

    Parameters
    ----------
    case
        The case (vehicle, initial state, limits, target, numerics).
    guesses
        Initial guess per phase; default: :func:`ssto_cli.optimal.ascent.initial_guess`.
    meshes
        First meshes (normalized node times per phase), e.g. :func:`warm_start_meshes`;
        default :func:`initial_meshes`.
    warm
        A solution of the same problem on the first mesh, to warm-start IPOPT from (its
        point and multipliers; ``guesses`` is the start should they not fit the NLP).
    progress
        Called after each mesh pass.
    print_level
        IPOPT's print level.
    jobs
        Processes the automatic starts are solved on: 1 (this one) or 2 (the first start in
        this one and refined at once, the others in a forked child, :func:`_solve_starts`;
        the refinement is dropped for that of the best start should a child's be better).
        The same starts, refinement and optimum either way. With 2 the starts are reported
        to ``progress`` when all have ended, the passes after them.

    Returns
    -------
    OptimizeOutcome
        ``success`` requires IPOPT's success, the mesh error under ``numerics.tolerance``
        (when ``numerics.max_refinements`` > 0; on a fixed mesh the mesh error is reported,
        not judged) and the verification within :func:`verification_tolerances`.
    """
    start = time.perf_counter()
    state_tol, path_tol = verification_tolerances(case.numerics.tolerance)
    model = AscentModel(case.vehicle, standard_atmosphere())
    check_initial_state(case, model)
    ap = ascent.build_ascent(case, model)
    if warm is not None:
        meshes = warm.meshes
    elif meshes is None:
        meshes = initial_meshes(case, len(ap.problem.phases))
    options = solver_options(case, print_level)
    solve = partial(
        ocp.solve,
        ap.problem,
        transcription=case.numerics.transcription,
        tolerance=case.numerics.tolerance,
        path_tolerance=path_tol / 5.0,
        max_nodes=case.numerics.mesh_nodes * 20,
        options=options,
    )
    starts: list[dict[str, float]] = []
    build_time = solve_time = 0.0
    failed_default: ocp.Solution | None = None
    refined: ocp.Solution | None = None
    refine_options = dataclasses.replace(
        options, extra={**options.extra, **REFINEMENT_IPOPT}, warm_extra=REFINEMENT_WARM_IPOPT)
    if warm is None and guesses is None:
        # several starts on the first mesh (terminal-climb guesses, the slow trajectory);
        # refine the best
        best = None
        best_guess: list[ocp.PhaseGuess] | None = None

        def reported(k: int, n: int, st: Start) -> None:
            if progress is not None:  # "start k of n"
                progress({**_start_record(st), "index": float(k), "count": float(n),
                          "wall_time": st[2].wall_time})

        def prepare() -> None:  # the first mesh's NLP and solver, shared by the starts
            nonlocal build_time
            build_time += ocp.prepare(ap.problem, transcription=case.numerics.transcription,
                                      meshes=meshes, options=options)

        held: list[dict[str, float]] = []  # the passes of a refinement begun before the verdict

        def speculate(st: Start, check: Callable[[], bool]) -> ocp.Solution:
            def passes(h: dict[str, float]) -> None:
                if not check():
                    held.append(h)
                elif progress is not None:
                    for h_ in [*held, h]:
                        progress(h_)
                    held.clear()

            held.clear()
            return solve(st[1], options=refine_options, meshes=meshes,
                         max_refinements=case.numerics.max_refinements, warm=st[2],
                         progress=passes)

        solved, refined = _solve_starts(
            _starting_guesses(case, model, ap), partial(solve, meshes=meshes, max_refinements=0),
            jobs, reported, prepare, speculate if jobs >= 2 else None)
        if refined is not None and progress is not None:
            for h_ in held:
                progress(h_)
        for st in solved:
            _, guess, trial = st
            build_time += trial.build_time
            solve_time += trial.solve_time
            starts.append(_start_record(st))
            if trial.status == "Solve_Succeeded" and (
                best is None or trial.objective < best.objective
            ):
                best, best_guess = trial, guess
            if len(starts) == 1 and ascent.TERMINAL_GUESSES[0] == (ascent.CLIMB_GUESS_DEG, False):
                failed_default = trial  # the first start is the default guess
        warm = best
        # the refinement starts from the best start's point on the same mesh; its guess
        # stands in only should that point not fit (the default guess is not marched again)
        guesses = best_guess
    if refined is not None:  # the first start's, refined while the others were solved
        sol = refined
        build_time += sol.build_time
        solve_time += sol.solve_time
    elif warm is None and failed_default is not None:
        # every start failed: the default guess's solve, on the same mesh with the same
        # options, is the first start's; it is not run twice
        sol = failed_default
        if progress is not None and sol.history:
            progress(sol.history[-1])
    else:
        sol = solve(
            guesses if guesses is not None else ascent.initial_guess(ap),
            options=refine_options,
            meshes=meshes,
            max_refinements=case.numerics.max_refinements,
            warm=warm,
            progress=progress,
        )
        build_time += sol.build_time
        solve_time += sol.solve_time
    if starts:
        start_iterations = int(sum(s_["iterations"] for s_ in starts))
        sol.iterations = start_iterations + (0 if sol is failed_default else sol.iterations)
    verify_start = time.perf_counter()
    # the check of this very solution, read back if it was made (a warm start on its mesh)
    report, reused = verified(ap.problem, sol, case, state_tol, path_tol)
    verify_time = time.perf_counter() - verify_start
    arrays = ascent.trajectory_arrays(ap, sol)
    last = sol.phases[-1]
    v_e, g_e, m_e = (last.x[i, -1] for i in (0, 1, 3))
    re = model.earth_radius
    m_orbit = float(
        orbit.mass_in_orbit(
            m_e,
            v_e,
            g_e,
            re + case.target.atmosphere_edge,
            re + case.target.orbit_altitude,
            case.vehicle.rocket.specific_impulse,
            model.mu,
            model.g0,
        )
    )
    success = sol.success and report.passed
    message = sol.message + "; " + report.message
    if sol.status != "Solve_Succeeded" and case.vehicle.dry_mass > 0:
        message = _diagnose_propellant(case, meshes, options) + "; " + message
    return OptimizeOutcome(
        ascent=ap,
        solution=sol,
        verification=report,
        arrays=arrays,
        success=success,
        message=message,
        mass_in_orbit=m_orbit,
        final_time=sol.final_time,
        arcs=ascent.constraint_arcs(arrays, case),
        wall_time=time.perf_counter() - start,
        options={
            "transcription": case.numerics.transcription,
            "mesh_tolerance": case.numerics.tolerance,
            "verification_path_tolerance": path_tol,
            "verification_state_tolerance": state_tol,
            "ipopt_tol": options.tolerance,
            "ipopt_max_iter": options.max_iterations,
            "time_penalty_kg_per_s": ascent.TIME_PENALTY,
            "control_smoothing": ascent.CONTROL_SMOOTHING,
        },
        starts=starts,
        build_time=build_time,
        solve_time=solve_time,
        verify_time=verify_time,
        verification_reused=reused,
    )
