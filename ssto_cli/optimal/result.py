"""The :class:`~ssto_cli.results.record.Result` of an optimize run, built where it is solved.

:func:`optimize_result` solves a case (:func:`ssto_cli.optimal.optimize.run_optimize`) and
returns the result ``ssto optimize`` writes: the trajectory, the key figures, the mesh
history and the provenance. From Python::

    from ssto_cli.io.cases import load_case
    from ssto_cli.io.results import CaseRecord, write_result
    from ssto_cli.optimal.result import optimize_result

    loaded = load_case("configs/paper-qaQ.yaml")
    write_result("qaQ.h5", optimize_result(loaded.case, record=CaseRecord.from_loaded(loaded)))
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ssto_cli import ocp
from ssto_cli.model.case import Case
from ssto_cli.optimal.optimize import (
    InfeasibleCase,
    OptimizeOutcome,
    nlp_point_groups,
    run_optimize,
)
from ssto_cli.results.figures import constraint_sequence, trajectory_key_figures
from ssto_cli.results.quantities import MESH_HISTORY, figure, series
from ssto_cli.results.record import CaseRecord, Result, Series, Stopwatch, SummaryValue

__all__ = ["optimize_result", "outcome_result"]


def optimize_result(
    case: Case,
    *,
    record: CaseRecord | None = None,
    guesses: list[ocp.PhaseGuess] | None = None,
    meshes: list[np.ndarray] | None = None,
    warm_start: str = "",
    warm_point: dict[str, np.ndarray] | None = None,
    progress: Callable[[dict[str, float]], None] | None = None,
    jobs: int = 1,
) -> Result:
    """Solve the minimum-fuel ascent of ``case``; its result as ``ssto optimize`` writes it.

    Parameters
    ----------
    case
        The resolved case.
    record
        The case file that produced ``case`` (:meth:`CaseRecord.from_loaded`), kept in the
        result.
    guesses
        Initial guess per phase (a warm start); default: the automatic starts.
    meshes
        First meshes of the solve (a warm start on the mesh it was solved on); default the
        case's first meshes.
    warm_start
        The file ``guesses`` came from, recorded in the summary.
    warm_point
        The NLP point and multipliers of a solve of this same case on ``meshes``
        (:func:`ssto_cli.optimal.optimize.warm_start_point`): IPOPT starts from them.
    progress
        Called after each mesh pass (:func:`ssto_cli.optimal.optimize.run_optimize`).
    jobs
        Processes the automatic starts are solved on (1 or 2; the same optimum either way).

    Returns
    -------
    Result
        ``success`` False (status ``Infeasible_Initial_State``, no trajectory) when a limit is
        already exceeded at the initial state.
    """
    clock = Stopwatch()
    try:
        warm = None
        if warm_point is not None and meshes is not None:
            warm = ocp.Solution(phases=[], success=True, status="", message="",
                                objective=float("nan"), iterations=0, wall_time=0.0,
                                meshes=[np.asarray(m, float) for m in meshes],
                                z=warm_point["z"], lam_g=warm_point["lam_g"],
                                lam_x=warm_point["lam_x"])
        outcome = run_optimize(case, guesses=guesses, meshes=meshes, warm=warm,
                               progress=progress, jobs=jobs)
    except InfeasibleCase as exc:
        return Result("optimize", False, str(exc), {}, {}, record, clock.provenance(),
                      status="Infeasible_Initial_State")
    return outcome_result(outcome, case, record=record, clock=clock, warm_start=warm_start)


def outcome_result(outcome: OptimizeOutcome, case: Case, *, record: CaseRecord | None = None,
                   clock: Stopwatch | None = None, warm_start: str = "") -> Result:
    """The result of a solved optimization (:func:`run_optimize`'s outcome)."""
    arrays = series(outcome.arrays)
    summary: dict[str, SummaryValue] = dict(trajectory_key_figures(arrays,
                                                                   case.target.final_mach))
    sol, ver = outcome.solution, outcome.verification
    a = outcome.arrays
    summary.update(
        mass_in_orbit_kg=figure("mass_in_orbit_kg", outcome.mass_in_orbit),
        final_time_s=figure("final_time_s", outcome.final_time),
        ipopt_iterations=figure("ipopt_iterations", int(sol.iterations)),
        ipopt_converged=figure("ipopt_converged", bool(sol.ipopt_success)),
        mesh_converged=figure("mesh_converged", bool(sol.mesh_converged)),
        control_spikes=figure("control_spikes", len(sol.control_spikes)),
        build_time_s=figure("build_time_s", outcome.build_time),
        solve_time_s=figure("solve_time_s", outcome.solve_time),
        verify_time_s=figure("verify_time_s", outcome.verify_time),
        verification_reused=figure("verification_reused", bool(outcome.verification_reused)),
        mesh_nodes=figure("mesh_nodes", int(sum(len(m) for m in sol.meshes))),
        mesh_error=figure("mesh_error", float(sol.stats.get("max_mesh_error", np.nan))),
        verification_max_state_error=figure("verification_max_state_error",
                                            ver.max_state_error),
        verification_max_path_violation=figure("verification_max_path_violation",
                                               ver.max_path_violation),
        verification_open_loop_drift=figure("verification_open_loop_drift",
                                            ver.open_loop_drift),
        ramjet_to_scramjet_mach=figure(
            "ramjet_to_scramjet_mach",
            float(np.interp(sol.phases[0].tf, a["time"], a["mach"]))),
        constraint_sequence=constraint_sequence(outcome.arcs),
        warm_start=figure("warm_start", str(warm_start)),
    )
    history = {key: Series(np.array([h[key] for h in sol.history]), q.units, q.description)
               for key, q in MESH_HISTORY.items()}
    clock = clock or Stopwatch()
    return Result(
        "optimize", outcome.success, outcome.message, arrays, summary, record,
        clock.provenance(extra=outcome.options), status=sol.status,
        groups={"mesh_history": history, **nlp_point_groups(sol)},
    )
