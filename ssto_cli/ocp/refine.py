"""Solve with mesh refinement driven by the local error estimate."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import replace

import numpy as np

from ssto_cli.ocp.multipliers import carried_multipliers
from ssto_cli.ocp.nlp import (
    PhaseGuess,
    SolverOptions,
    TranscribedProblem,
    build_solver,
    solve_nlp,
    transcribe,
)
from ssto_cli.ocp.problem import Problem
from ssto_cli.ocp.solution import Solution
from ssto_cli.ocp.spikes import SPIKE_THRESHOLD, control_spikes, spike_segments, without_spikes
from ssto_cli.ocp.transcription import TRANSCRIPTIONS, Transcription
from ssto_cli.ocp.verify import mesh_errors, segment_path_violations

__all__ = ["prepare", "uniform_mesh", "refine_mesh", "solve"]


CARRY_BELOW = 10.0
"""Default of :func:`solve`'s ``carry_multipliers``: a pass starts from the previous pass's
multipliers (IPOPT warm-started) once that pass's mesh error is within ten times the
tolerance. On the ascent (``paper-qaQ``) the passes there took 17-37 IPOPT iterations
instead of 37-68 from the primal alone, to the same optimum; carried from the first passes,
where the error is 25-50 times the tolerance, they saved nothing (74 and 80 iterations
against 58 and 72) and kept the solve near the coarse mesh's optimum, another point of the
nearly flat terminal arc (docs/benchmarks.md)."""


def uniform_mesh(segments: int) -> np.ndarray:
    """``segments`` equal segments on [0, 1]."""
    if segments < 1:
        raise ValueError("a mesh needs at least one segment")
    return np.linspace(0.0, 1.0, segments + 1)


def refine_mesh(
    mesh: np.ndarray,
    errors: np.ndarray,
    tolerance: float,
    order: int,
    path_violations: np.ndarray | None = None,
    path_tolerance: float = np.inf,
) -> np.ndarray:
    """Split each segment whose error exceeds ``tolerance``.

    A segment of error e is split into ceil((e/tol)^(1/(order+1))) equal parts, at least two
    and at most eight: the local error of a scheme of global order p falls as h^(p+1). The
    neighbours of a segment whose error is over ten times the tolerance are halved too: such
    an error is usually a switch of the controls (a rocket burn starting, say), which moves by
    up to a segment when the problem is solved again on the finer mesh; without the
    neighbours it lands in a coarse segment and the error comes back.

    A segment whose path constraint is violated between its points by v > ``path_tolerance``
    (``path_violations``, relative) is split into ceil(v / path_tolerance) parts, two to
    eight, and its neighbours are halved. Such an overshoot is a corner of the controls (the
    entry to or exit from a constrained arc) inside the segment, which the quadratic control
    interpolant rounds: its overshoot falls only as h, not as h^(p+1), and the corner moves
    to the next segment as often as not when the problem is solved again.

    The refined mesh is then graded (:func:`graded`, no segment over :data:`GRADING` times a
    neighbour).
    """
    errors = np.asarray(errors, float)
    parts = _parts(errors, tolerance, 1.0 / (order + 1), 10.0 * tolerance)
    if path_violations is not None:
        parts = np.maximum(
            parts, _parts(np.asarray(path_violations, float), path_tolerance, 1.0, 0.0)
        )
    return graded(_split(np.asarray(mesh, float), parts), GRADING)


GRADING = 4.0
"""Largest ratio of a refined mesh's segment to its neighbour (:func:`graded`)."""


def _split(mesh: np.ndarray, parts: np.ndarray) -> np.ndarray:
    new = [mesh[0]]
    for k in range(len(parts)):
        a, b = mesh[k], mesh[k + 1]
        new.extend(a + (b - a) * np.arange(1, parts[k]) / parts[k])
        new.append(b)
    return np.asarray(new)


def graded(mesh: np.ndarray, ratio: float) -> np.ndarray:
    """``mesh`` with every segment halved until none is over ``ratio`` times a neighbour.

    A refinement that cuts one segment in eight leaves its neighbours eight times as long or
    more; a control corner the next solve moves by a segment then lands in a coarse one and
    its error or overshoot comes back (seen on the terminal climb: a corner of the rocket's
    throttle at the 1 g limit moving out of 0.12 s segments into a 3.5 s one). Grading the
    mesh bounds what that move can cost.
    """
    mesh = np.asarray(mesh, float)
    while True:
        h = np.diff(mesh)
        if len(h) < 2:
            return mesh
        nearest = np.minimum(np.append(h[1:], np.inf), np.insert(h[:-1], 0, np.inf))
        over = h > ratio * nearest * (1.0 + 1e-9)
        if not over.any():
            return mesh
        mesh = _split(mesh, np.where(over, 2, 1))


def _parts(
    errors: np.ndarray, tolerance: float, power: float, neighbours_over: float
) -> np.ndarray:
    """Parts of each segment: ceil((e/tol)^power), 2 to 8, where e > tol.

    The neighbours of a segment with e over both ``neighbours_over`` and tol get two at least.
    """
    parts = np.ones(len(errors), dtype=int)
    over = errors > tolerance
    parts[over] = np.clip(np.ceil((errors[over] / tolerance) ** power), 2, 8).astype(int)
    big = np.flatnonzero(over & (errors > neighbours_over))
    for k in np.concatenate([big - 1, big + 1]):
        if 0 <= k < len(errors):
            parts[k] = max(parts[k], 2)
    return parts


def _solve_warm(tp: TranscribedProblem, warm: Solution, options: SolverOptions) -> Solution:
    """IPOPT from an earlier solve's point and multipliers on the same mesh.

    First a check with no iteration allowed, built without the exact Hessian of the
    Lagrangian (IPOPT's ``limited-memory`` approximation, which iteration 0's convergence
    test does not use): at the optimum already, IPOPT converges at iteration 0 on the same
    point and multipliers as the full solver would, without the cost of CasADi's Hessian.
    Otherwise the full solve from the same point, its times including the check's.
    """
    assert warm.z is not None
    check = replace(options, max_iterations=0, hessian="exact",
                    extra={**options.extra, "hessian_approximation": "limited-memory"})
    first = solve_nlp(tp, warm.z, check, warm.lam_g, warm.lam_x)
    if first.success and first.iterations == 0:
        return first
    sol = solve_nlp(tp, warm.z, options, warm.lam_g, warm.lam_x)
    sol.wall_time += first.wall_time
    sol.solve_time += first.solve_time
    sol.build_time += first.build_time
    return sol


def solve(
    problem: Problem,
    guesses: Sequence[PhaseGuess],
    *,
    transcription: str | Transcription = "hermite-simpson",
    segments: int | Sequence[int] = 20,
    meshes: Sequence[np.ndarray] | None = None,
    tolerance: float = 1e-6,
    path_tolerance: float = 1e-3,
    max_refinements: int = 5,
    max_nodes: int = 2000,
    options: SolverOptions | None = None,
    warm: Solution | None = None,
    progress: Callable[[dict[str, float]], None] | None = None,
    spike_threshold: float | None = SPIKE_THRESHOLD,
    carry_multipliers: float | None = CARRY_BELOW,
) -> Solution:
    """Solve an optimal-control problem by direct collocation with mesh refinement.

    Parameters
    ----------
    problem
        The statement.
    guesses
        One :class:`PhaseGuess` per phase.
    transcription
        ``"hermite-simpson"`` (default, compressed), ``"hermite-simpson-separated"``,
        ``"trapezoid"``, or a :class:`Transcription`.
    segments
        Segments of the first (uniform) mesh, one number for all phases or one per phase.
    meshes
        Explicit first meshes (normalized node times), instead of ``segments``.
    tolerance
        Target relative local error of every segment; refinement stops below it.
    path_tolerance
        Largest relative path-constraint violation between collocation points; segments
        above it are split too, in proportion to the violation (:func:`refine_mesh`).
    max_refinements
        Refinement passes after the first solve (0: no refinement, but errors are measured).
    max_nodes
        Refinement stops before a mesh would exceed this many nodes in any phase.
    options
        IPOPT settings.
    warm
        A solution of the same problem on the same meshes to warm-start from (primal and
        dual); ignored if the meshes differ.
    progress
        Called after each pass with that pass's record (pass, nodes, iterations, max_error,
        max_path_violation, spikes, wall_time, build_time).
    spike_threshold
        Smallest excursion of an isolated control spike, as a fraction of the control's
        span (:func:`ssto_cli.ocp.control_spikes`); the segments around a spike are refined
        as if their error were twice ``tolerance``. None turns the check off.
    carry_multipliers
        Once a pass's mesh error is within this multiple of ``tolerance``, the next pass
        starts from its multipliers carried onto the refined mesh
        (:func:`ssto_cli.ocp.multipliers.carried_multipliers`) as well as from its states
        and controls, IPOPT warm-started; should that solve fail, the pass is solved again
        from the states and controls alone. None: every pass starts from the states and
        controls alone.

    Returns
    -------
    Solution
        The last solve, or, when the last pass is not converged, the pass within the mesh
        tolerance (no spike) with the least path violation between points, if its violation
        is smaller than the last's (the message says so); ``history`` lists each pass. Two
        flags: ``ipopt_success`` (IPOPT converged on the returned pass's mesh) and
        ``mesh_converged`` (that mesh's error under ``tolerance``, no control spike left).
        ``success`` is ``ipopt_success`` and, when refinement was allowed
        (``max_refinements`` > 0), ``mesh_converged``: a fixed-mesh solve
        (``max_refinements=0``) succeeds when IPOPT converges, its mesh verdict being
        reported by the second flag and in the message.

    Examples
    --------
    The double integrator x'' = u from rest at 0 to rest at 1 in unit time, minimizing the
    integral of u^2 / 2 (optimal u = 6 - 12 t, cost 6):

    >>> import numpy as np
    >>> from ssto_cli import ocp
    >>> phase = ocp.Phase(
    ...     "move",
    ...     states=(ocp.Variable("x"), ocp.Variable("v")),
    ...     controls=(ocp.Variable("u", scale=6.0),),
    ...     dynamics=lambda x, u: [x[1], u[0]],
    ...     duration=(1.0, 1.0),
    ...     initial_bounds={"x": (0, 0), "v": (0, 0)},
    ...     final_bounds={"x": (1, 1), "v": (0, 0)},
    ...     lagrange=lambda x, u: 0.5 * u[0] ** 2,
    ... )
    >>> problem = ocp.Problem((phase,), objective=lambda ends: 0)
    >>> guess = ocp.PhaseGuess(np.array([0.0, 1.0]), np.array([[0.0, 1.0], [0.0, 0.0]]),
    ...                        np.zeros((1, 2)))
    >>> sol = ocp.solve(problem, [guess], segments=10)
    >>> round(sol.objective, 6)
    6.0
    """
    tr = TRANSCRIPTIONS[transcription]() if isinstance(transcription, str) else transcription
    options = options or SolverOptions()
    if meshes is None:
        segs = [segments] * len(problem.phases) if isinstance(segments, int) else list(segments)
        meshes = [uniform_mesh(s) for s in segs]
    meshes = [np.asarray(m, float) for m in meshes]
    history: list[dict[str, float]] = []
    total_iter, total_wall, total_build = 0, 0.0, 0.0
    current = list(guesses)
    sol: Solution | None = None
    kept: tuple[float, int, Solution] | None = None
    previous: tuple[TranscribedProblem, Solution] | None = None
    for it in range(max_refinements + 1):
        tp = _transcription(problem, tr, meshes, options.map_threads)
        carried = None
        if previous is not None and carry_multipliers is not None and \
                history[-1]["max_error"] <= carry_multipliers * tolerance:
            old_tp, old = previous
            if old.lam_g is not None and old.lam_x is not None:
                carried = carried_multipliers(old_tp, old.lam_g, old.lam_x, tp)
        if it == 0 and warm is not None and warm.z is not None and _fits(warm, tp) \
                and _same_meshes(warm.meshes, meshes):
            sol = _solve_warm(tp, warm, options)
        elif carried is not None:
            sol = solve_nlp(tp, tp.initial_point(current), options, *carried)
            if not sol.success:  # the warm start went astray: the pass again from the primal
                first = sol
                sol = solve_nlp(tp, tp.initial_point(current), options)
                sol.iterations += first.iterations
                sol.wall_time += first.wall_time
                sol.solve_time += first.solve_time
                sol.build_time += first.build_time
        else:
            sol = solve_nlp(tp, tp.initial_point(current), options)
        total_iter += sol.iterations
        total_wall += sol.wall_time
        total_build += sol.build_time
        previous = (tp, sol)
        errors = [mesh_errors(ps) for ps in sol.phases]
        max_err = float(max(e.max() for e in errors))
        path_viol = [segment_path_violations(ps) for ps in sol.phases]
        max_path = float(max(v.max() for v in path_viol))
        spikes = [
            control_spikes(ps, spike_threshold) if spike_threshold is not None else []
            for ps in sol.phases
        ]
        sol.control_spikes = [s_ for ph in spikes for s_ in ph]
        history.append(
            {
                "pass": it,
                "nodes": float(sum(len(m) for m in meshes)),
                "iterations": float(sol.iterations),
                "max_error": max_err,
                "max_path_violation": max_path,
                "spikes": float(len(sol.control_spikes)),
                "wall_time": sol.wall_time,
                "build_time": sol.build_time,
            }
        )
        if progress is not None:
            progress(history[-1])
        converged = (
            max_err <= tolerance and max_path <= path_tolerance and not sol.control_spikes
        )
        if sol.success and max_err <= tolerance and not sol.control_spikes \
                and (kept is None or max_path < kept[0]):
            kept = (max_path, it, sol)
        if not sol.success or converged or it == max_refinements:
            break
        errors = [
            np.where(spike_segments(ps, sp), np.maximum(e, 2.0 * tolerance), e)
            for e, ps, sp in zip(errors, sol.phases, spikes, strict=True)
        ]
        new = [
            refine_mesh(m, e, tolerance, tr.order, v, path_tolerance)
            for m, e, v in zip(meshes, errors, path_viol, strict=True)
        ]
        if max(len(m) for m in new) > max_nodes:
            sol.message += f"; mesh refinement stopped at the {max_nodes}-node limit"
            break
        current = [
            PhaseGuess.from_phase_solution(without_spikes(ps, sp))
            for ps, sp in zip(sol.phases, spikes, strict=True)
        ]
        meshes = new
    assert sol is not None
    chosen = len(history) - 1
    if sol.success and kept is not None and kept[1] != chosen and (
        kept[0] < history[-1]["max_path_violation"]
        or history[-1]["max_error"] > tolerance or sol.control_spikes
    ):
        # the corner of a control on a limit can move from pass to pass: keep the pass within
        # the mesh tolerance whose limits hold best between the nodes, not merely the last
        _, chosen, sol = kept
        sol.message += (
            f"; pass {chosen} of {len(history) - 1} kept (of the passes within the mesh "
            f"tolerance, the least limit overshoot between nodes, "
            f"{100 * kept[0]:.3g} % against {100 * history[-1]['max_path_violation']:.3g} % "
            "on the last)"
        )
    sol.history = history
    sol.iterations = total_iter
    sol.wall_time = sol.solve_time = total_wall
    sol.build_time = total_build
    final_err = history[chosen]["max_error"]
    sol.stats["max_mesh_error"] = final_err
    sol.stats["max_path_violation_between_nodes"] = history[chosen]["max_path_violation"]
    sol.mesh_converged = final_err <= tolerance and not sol.control_spikes
    if sol.control_spikes:
        n = len(sol.control_spikes)
        sol.message += (
            f"; {n} isolated control spike{'s' if n > 1 else ''} (a local optimum of the "
            f"discretized problem, not of the continuous one; refine the mesh): "
            + "; ".join(s_.describe() for s_ in sol.control_spikes[:3])
        )
    if not sol.ipopt_success:
        pass  # no mesh verdict on a point IPOPT did not converge to
    elif final_err > tolerance:
        done = (
            "on a fixed mesh (no refinement asked)"
            if max_refinements == 0
            else f"after {len(history) - 1} refinements"
        )
        sol.message += f"; mesh error {final_err:.2e} above the tolerance {tolerance:.1e} {done}"
    else:
        sol.message += (
            f"; mesh error {final_err:.2e} <= {tolerance:.1e} after {len(history)} pass(es)"
        )
    sol.success = sol.ipopt_success and (sol.mesh_converged or max_refinements == 0)
    return sol


_LAST: list[tuple[Problem, type, list[np.ndarray], int, TranscribedProblem]] = []


def _transcription(
    problem: Problem, tr: Transcription, meshes: list[np.ndarray], threads: int
) -> TranscribedProblem:
    """The problem transcribed on ``meshes``; the last one again if nothing differs.

    A multi-start solves one NLP from several guesses: the transcription and its IPOPT solver
    (kept by :func:`solve_nlp` on the transcribed problem, per set of options) are then built
    once. The solves themselves are independent.
    """
    for p, kind, m, n, tp in _LAST:
        if p is problem and kind is type(tr) and n == threads and len(m) == len(meshes) \
                and all(np.array_equal(a, b) for a, b in zip(m, meshes, strict=True)):
            return tp
    tp = transcribe(problem, tr, meshes, threads)
    _LAST[:] = [(problem, type(tr), [np.array(x) for x in meshes], threads, tp)]
    return tp


def prepare(
    problem: Problem,
    *,
    transcription: str | Transcription = "hermite-simpson",
    meshes: Sequence[np.ndarray],
    options: SolverOptions | None = None,
) -> float:
    """Transcribe ``problem`` on ``meshes`` and build its IPOPT solver, ahead of :func:`solve`.

    A :func:`solve` on the same meshes without refinement and without a warm start
    (a multi-start's solves) then finds both built, as it finds those of the solve before
    it; so does a forked copy of this process, which is why one would prepare. Returns the
    seconds of the transcription and of the build (0 for what was built already).
    """
    tr = TRANSCRIPTIONS[transcription]() if isinstance(transcription, str) else transcription
    options = options or SolverOptions()
    before = _LAST[0][4] if _LAST else None
    tp = _transcription(problem, tr, [np.asarray(m, float) for m in meshes], options.map_threads)
    transcribed = tp.build_time if tp is not before else 0.0
    return transcribed + build_solver(tp, options)


def _fits(warm: Solution, tp: TranscribedProblem) -> bool:
    """Whether ``warm`` has a point and multipliers of the sizes of ``tp``'s NLP."""
    return (warm.z is not None and warm.lam_g is not None and warm.lam_x is not None
            and warm.z.size == tp.lbz.size == warm.lam_x.size
            and warm.lam_g.size == tp.lbg.size)


def _same_meshes(a: Sequence[np.ndarray], b: Sequence[np.ndarray]) -> bool:
    return len(a) == len(b) and all(
        len(x) == len(y) and np.allclose(x, y) for x, y in zip(a, b, strict=True)
    )
