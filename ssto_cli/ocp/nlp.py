"""Transcribe a :class:`~ssto_cli.ocp.problem.Problem` into an NLP and solve it with IPOPT.

The NLP works with scaled variables: each state, control and phase duration is divided by
its nominal scale, each defect by its state's scale and each path or boundary constraint by
its own scale. Every row of the constraint vector is labelled (kind, name, phase, time), so
that a failed solve can say which constraints are violated and where.
"""

from __future__ import annotations

import threading
import time as _time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from ssto_cli.ocp.problem import PhaseEnds, Problem
from ssto_cli.ocp.solution import PhaseSolution, Solution, Violation
from ssto_cli.ocp.transcription import Transcription

__all__ = [
    "PhaseGuess",
    "SolveInterrupted",
    "SolverOptions",
    "TranscribedProblem",
    "clear_stop",
    "request_stop",
    "solve_nlp",
    "stop_requested",
    "transcribe",
]


# --- stopping a solve from outside ---------------------------------------------------------
class SolveInterrupted(KeyboardInterrupt):
    """An IPOPT solve ended early because :func:`request_stop` was called.

    A ``KeyboardInterrupt``, so that ``except Exception`` around a solve (a multi-start
    dropping a failed start, say) lets it through.
    """


_STOP = threading.Event()


def request_stop() -> None:
    """Ask the running solve (and every later one) to stop at IPOPT's next iteration.

    Safe to call from a signal handler or another thread. CasADi catches exceptions raised
    inside IPOPT (a ``KeyboardInterrupt`` included) and returns a failed solve, so a signal
    handler that only raised would be taken for a solver failure; with this flag set,
    :func:`solve_nlp` raises :class:`SolveInterrupted` instead.
    """
    _STOP.set()


def clear_stop() -> None:
    """Withdraw :func:`request_stop` (solves run again)."""
    _STOP.clear()


def stop_requested() -> bool:
    """Whether :func:`request_stop` was called (and not withdrawn)."""
    return _STOP.is_set()


class _StopCallback(ca.Callback):
    """IPOPT's intermediate callback (CasADi ``iteration_callback``): stop when asked.

    It returns 1, which makes IPOPT end with ``User_Requested_Stop``, once :func:`request_stop`
    was called; its inputs (the iterate) are not read.
    """

    def __init__(self, nx: int, ng: int) -> None:
        ca.Callback.__init__(self)
        self._sizes = {"x": nx, "lam_x": nx, "g": ng, "lam_g": ng, "f": 1}
        self.construct("ocp_stop", {})

    def get_n_in(self) -> int:
        return ca.nlpsol_n_out()

    def get_n_out(self) -> int:
        return 1

    def get_name_in(self, i: int) -> str:
        return ca.nlpsol_out(i)

    def get_name_out(self, i: int) -> str:
        return "stop"

    def get_sparsity_in(self, i: int) -> ca.Sparsity:
        n = self._sizes.get(ca.nlpsol_out(i), 0)
        return ca.Sparsity.dense(n, 1) if n else ca.Sparsity(0, 0)

    def eval(self, arg: list[Any]) -> list[Any]:
        return [1 if _STOP.is_set() else 0]


@dataclass(frozen=True)
class PhaseGuess:
    """An initial guess for one phase, interpolated linearly onto the mesh.

    Parameters
    ----------
    t
        Times (n,), starting at the phase's start; the phase duration guess is t[-1] - t[0].
    x
        States (nx, n).
    u
        Controls (nu, n).
    """

    t: np.ndarray
    x: np.ndarray
    u: np.ndarray

    @classmethod
    def from_phase_solution(cls, ps: PhaseSolution, per_segment: int = 4) -> PhaseGuess:
        """A guess sampled from a solved phase (for mesh refinement and continuation)."""
        t, x, u = ps.sample(per_segment)
        return cls(t, x, u)

    def at(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """States and controls at times ``t`` (linear interpolation, held at the ends)."""
        x = np.vstack([np.interp(t, self.t, row) for row in np.atleast_2d(self.x)])
        u = np.vstack([np.interp(t, self.t, row) for row in np.atleast_2d(self.u)])
        return x, u


def _is_casadi_option(name: str) -> bool:
    """Whether ``name`` is an option of CasADi's IPOPT interface (``expand``, ``jit``, ...)."""
    try:
        ca.nlpsol_option_type("ipopt", name)
    except RuntimeError:
        return False
    return True


@dataclass(frozen=True)
class SolverOptions:
    """Solver settings.

    Parameters
    ----------
    tolerance
        IPOPT's ``tol`` (on the scaled NLP).
    constraint_tolerance
        IPOPT's ``constr_viol_tol``.
    max_iterations
        IPOPT's ``max_iter``.
    print_level
        IPOPT's ``print_level`` (0 silent, 5 verbose).
    map_threads
        Threads over which each phase's point-wise model evaluations are spread (CasADi
        ``map`` with the ``"thread"`` parallelization); 1, the default, is serial.
    extra
        Further options, passed through: a name CasADi's IPOPT interface knows (``expand``,
        ``jit``, ``hess_lag``, ...; ``casadi.nlpsol_option_type("ipopt", name)``) goes to
        CasADi, any other name to IPOPT (``linear_solver``, ``hessian_approximation``, ...).
    hessian
        ``"exact"``: CasADi's automatic Hessian of the Lagrangian; ``"assembled"``: the same
        exact Hessian assembled from per-point Hessians (:mod:`ssto_cli.ocp.hessian`) where
        the transcription allows it (separated Hermite-Simpson, trapezoid), else CasADi's.
    warm_extra
        Further IPOPT options of a warm-started solve (multipliers given, :func:`solve_nlp`),
        over the warm start's own (bound pushes of 1e-9); ``{"mu_strategy": "monotone",
        "mu_init": 1e-9}`` starts the barrier parameter near the tolerance, which IPOPT's
        adaptive strategy does not (it ignores ``mu_init``).
    point_compiler
        With ``hessian="assembled"``: a function taking each per-point derivative function
        (a ``casadi.Function`` of one collocation point, the same for every mesh) and returning
        an equivalent one to evaluate instead, such as its machine code
        (``ssto_cli.numerics.compiled.native``); None evaluates them in CasADi's virtual
        machine.
    """

    tolerance: float = 1e-8
    constraint_tolerance: float = 1e-8
    max_iterations: int = 3000
    print_level: int = 0
    map_threads: int = 1
    hessian: str = "exact"
    extra: dict[str, Any] = field(default_factory=dict)
    warm_extra: dict[str, Any] = field(default_factory=dict)
    point_compiler: Callable[[ca.Function], ca.Function] | None = None

    def __post_init__(self) -> None:
        if self.map_threads < 1:
            raise ValueError(f"map_threads must be at least 1; got {self.map_threads}")
        if self.hessian not in ("exact", "assembled"):
            raise ValueError(f"hessian must be 'exact' or 'assembled'; got {self.hessian!r}")

    def casadi(self) -> dict[str, Any]:
        """The options for ``casadi.nlpsol`` itself (without the ``ipopt`` mapping)."""
        opts: dict[str, Any] = {"print_time": False}
        opts.update({k: v for k, v in self.extra.items() if _is_casadi_option(k)})
        return opts

    def ipopt(self) -> dict[str, Any]:
        """The ``ipopt.*`` option mapping."""
        opts = {
            "tol": self.tolerance,
            "constr_viol_tol": self.constraint_tolerance,
            "max_iter": self.max_iterations,
            "print_level": self.print_level,
            "sb": "yes",
            "mu_strategy": "adaptive",
        }
        opts.update({k: v for k, v in self.extra.items() if not _is_casadi_option(k)})
        return opts


@dataclass
class _Block:
    kind: str
    name: str
    phase: int
    start: int
    stop: int
    tau: np.ndarray
    scale: float
    units: str = ""


@dataclass
class _Layout:
    x: slice
    u: slice
    t: int
    nx: int
    n_nodes: int
    """State points (NLP variables) of the phase: nodes, and midpoints if separated."""
    nu: int
    n_controls: int


class TranscribedProblem:
    """A problem transcribed on given meshes: the NLP, its bounds and its labels.

    Parameters
    ----------
    problem
        The statement.
    transcription
        The scheme.
    meshes
        Node times normalized to [0, 1], one increasing array per phase (first 0, last 1).
    map_threads
        Threads of the point-wise evaluations (see :class:`SolverOptions`).

    Attributes
    ----------
    build_time
        Seconds spent building the NLP's expressions.
    """

    def __init__(
        self,
        problem: Problem,
        transcription: Transcription,
        meshes: list[np.ndarray],
        map_threads: int = 1,
    ) -> None:
        start = _time.perf_counter()
        if len(meshes) != len(problem.phases):
            raise ValueError("one mesh per phase is needed")
        self.problem = problem
        self.transcription = transcription
        self.meshes = [np.asarray(m, float) for m in meshes]
        for m in self.meshes:
            if m[0] != 0.0 or m[-1] != 1.0 or np.any(np.diff(m) <= 0):
                raise ValueError("a mesh must increase strictly from 0 to 1")
        self.map_threads = map_threads
        self.solvers: dict[str, tuple[Any, ...]] = {}
        """IPOPT solvers built on this NLP, by their options (:func:`solve_nlp`)."""
        self.functions = [ph.functions() for ph in problem.phases]
        self._evaluate: Any = None
        self.z: Any = None
        self._build()
        self.build_time = _time.perf_counter() - start

    def point_form(self, evaluate: Any) -> tuple[Any, Any]:
        """(objective, constraints) as MX with the point functions evaluated by ``evaluate``.

        ``evaluate(fn, n, X, U)`` stands for ``fn.map(n)(X, U)`` (see
        :meth:`Transcription.expressions`); the result shares :attr:`z` and the row layout
        of :attr:`nlp`, which is left as it is.
        """
        keep = {k: getattr(self, k) for k in ("nlp", "_objective_value", "_unpack", "ends")}
        self._evaluate = evaluate
        try:
            self._build()
            out = self.nlp["f"], self.nlp["g"]
        finally:
            self._evaluate = None
            for k, v in keep.items():
                setattr(self, k, v)
        return out

    # -- construction ------------------------------------------------------------------------
    def _build(self) -> None:
        prob, tr = self.problem, self.transcription
        layouts: list[_Layout] = []
        n = 0
        for ph, mesh in zip(prob.phases, self.meshes, strict=True):
            nn = len(tr.state_tau(mesh))
            nc = len(tr.control_tau(mesh))
            xs = slice(n, n + ph.nx * nn)
            n = xs.stop
            us = slice(n, n + ph.nu * nc)
            n = us.stop
            layouts.append(_Layout(xs, us, n, ph.nx, nn, ph.nu, nc))
            n += 1
        self.layouts = layouts
        z = self.z if self.z is not None else ca.MX.sym("z", n)
        self.z = z
        lbz = np.full(n, -np.inf)
        ubz = np.full(n, np.inf)
        g_parts: list[Any] = []
        lbg: list[np.ndarray] = []
        ubg: list[np.ndarray] = []
        blocks: list[_Block] = []
        row = 0
        ends: list[PhaseEnds] = []
        t0: Any = 0.0
        cost: Any = 0.0
        smoothing: Any = 0.0

        def add(kind, name, p, expr, lo, hi, tau, scale, units="", rows=None):
            # expr None: its ``rows`` rows were appended to g_parts already
            nonlocal row
            m = expr.numel() if expr is not None else rows
            if expr is not None:
                g_parts.append(ca.vec(expr))
            lbg.append(np.broadcast_to(np.asarray(lo, float), (m,)).copy())
            ubg.append(np.broadcast_to(np.asarray(hi, float), (m,)).copy())
            blocks.append(_Block(kind, name, p, row, row + m, np.asarray(tau, float), scale, units))
            row += m

        self._x_expr: list[Any] = []
        self._u_expr: list[Any] = []
        self._t_expr: list[Any] = []
        for p, (ph, mesh, lay) in enumerate(zip(prob.phases, self.meshes, layouts, strict=True)):
            sx = np.array([v.scale for v in ph.states])
            su = np.array([v.scale for v in ph.controls])
            xs = ca.reshape(z[lay.x], ph.nx, lay.n_nodes)
            us = ca.reshape(z[lay.u], ph.nu, lay.n_controls)
            x = xs * ca.repmat(ca.DM(sx), 1, lay.n_nodes)
            u = us * ca.repmat(ca.DM(su), 1, lay.n_controls)
            dur = z[lay.t] * ph.time_scale
            self._x_expr.append(x)
            self._u_expr.append(u)
            self._t_expr.append(dur)
            # simple bounds, scaled; column-major: state i at node k is index i + nx k
            lo = np.repeat(np.array([v.lower for v in ph.states])[:, None], lay.n_nodes, 1)
            hi = np.repeat(np.array([v.upper for v in ph.states])[:, None], lay.n_nodes, 1)
            for name, (a, b) in ph.initial_bounds.items():
                i = ph.state_names.index(name)
                lo[i, 0], hi[i, 0] = max(a, lo[i, 0]), min(b, hi[i, 0])
            for name, (a, b) in ph.final_bounds.items():
                i = ph.state_names.index(name)
                lo[i, -1], hi[i, -1] = max(a, lo[i, -1]), min(b, hi[i, -1])
            lbz[lay.x] = (lo / sx[:, None]).ravel(order="F")
            ubz[lay.x] = (hi / sx[:, None]).ravel(order="F")
            ulo = np.array([v.lower for v in ph.controls]) / su
            uhi = np.array([v.upper for v in ph.controls]) / su
            lbz[lay.u] = np.tile(ulo, lay.n_controls)
            ubz[lay.u] = np.tile(uhi, lay.n_controls)
            lbz[lay.t] = ph.duration[0] / ph.time_scale
            ubz[lay.t] = ph.duration[1] / ph.time_scale

            ex = self.transcription.expressions(
                self.functions[p], x, u, dur, mesh, sx, threads=self.map_threads,
                evaluate=self._evaluate,
            )
            dtau = mesh[:-1] if ex.defect_tau is None else ex.defect_tau
            # one expression for the phase's defects, state by state (the rows' order)
            g_parts.append(ca.vec(ex.defects.T))
            for v in ph.states:
                add("defect", v.name, p, None, 0.0, 0.0, dtau, v.scale, v.units,
                    rows=ex.defects.shape[1])
            if ph.path:
                for gv, taus in ex.path_points:
                    for j, c in enumerate(ph.path):
                        add(
                            "path",
                            c.name,
                            p,
                            gv[j, :].T / c.scale,
                            c.lower / c.scale,
                            c.upper / c.scale,
                            taus,
                            c.scale,
                            c.units,
                        )
            cost = cost + ex.running_cost
            if ph.control_smoothing > 0.0 and lay.n_controls > 1:
                du = us[:, 1:] - us[:, :-1]
                smoothing = smoothing + ph.control_smoothing * ca.sumsqr(du)
            tf = t0 + dur
            ends.append(PhaseEnds(x[:, 0], x[:, -1], t0, tf, ph.state_names))
            t0 = tf
        if prob.link_states:
            for p in range(1, len(prob.phases)):
                gap = (ends[p].x0 - ends[p - 1].xf) / ca.DM(
                    [v.scale for v in prob.phases[p].states]
                )
                add(
                    "boundary",
                    f"continuity {prob.phases[p - 1].name}->{prob.phases[p].name}",
                    p,
                    gap,
                    0.0,
                    0.0,
                    np.zeros(gap.numel()),
                    1.0,
                )
        for bc in prob.boundary:
            add(
                "boundary",
                bc.name,
                len(prob.phases) - 1,
                ca.vec(bc.fn(ends)) / bc.scale,
                bc.lower / bc.scale,
                bc.upper / bc.scale,
                np.array([np.nan]),
                bc.scale,
            )
        self.ends = ends
        # the smoothing term is in scaled units already; it is not part of the reported objective
        objective = (prob.objective(ends) + cost) / prob.objective_scale + smoothing
        if self._evaluate is not None:  # the point form: no functions of z alone
            self.nlp = {"x": z, "f": objective, "g": ca.vertcat(*g_parts)}
            return
        self._objective_value = ca.Function("objective", [z], [prob.objective(ends) + cost])
        self.nlp = {"x": z, "f": objective, "g": ca.vertcat(*g_parts)}
        self.lbz, self.ubz = lbz, ubz
        self.lbg = np.concatenate(lbg) if lbg else np.zeros(0)
        self.ubg = np.concatenate(ubg) if ubg else np.zeros(0)
        self.blocks = blocks
        self._unpack = ca.Function("unpack", [z], [*self._x_expr, *self._u_expr, *self._t_expr])

    # -- guesses and unpacking ---------------------------------------------------------------
    def initial_point(self, guesses: list[PhaseGuess]) -> np.ndarray:
        """Scaled NLP vector from one guess per phase."""
        z0 = np.zeros(self.z.numel())
        for ph, mesh, lay, g in zip(
            self.problem.phases, self.meshes, self.layouts, guesses, strict=True
        ):
            dur = float(g.t[-1] - g.t[0])
            sx = np.array([v.scale for v in ph.states])
            su = np.array([v.scale for v in ph.controls])
            xg, _ = g.at(g.t[0] + self.transcription.state_tau(mesh) * dur)
            _, ug = g.at(g.t[0] + self.transcription.control_tau(mesh) * dur)
            z0[lay.x] = (xg / sx[:, None]).ravel(order="F")
            z0[lay.u] = (ug / su[:, None]).ravel(order="F")
            z0[lay.t] = dur / ph.time_scale
        return np.clip(z0, self.lbz, self.ubz)

    def unpack(self, zval: np.ndarray) -> list[PhaseSolution]:
        """Phase solutions from an NLP vector."""
        out = self._unpack(zval)
        n = len(self.problem.phases)
        xs, us, ts = out[:n], out[n : 2 * n], out[2 * n :]
        phases = []
        t0 = 0.0
        for p, ph in enumerate(self.problem.phases):
            mesh = self.meshes[p]
            x = np.array(xs[p], float).reshape(ph.nx, -1)
            x = x[:, np.searchsorted(self.transcription.state_tau(mesh), mesh)]
            u = np.array(us[p], float).reshape(ph.nu, -1)
            dur = float(ts[p])
            f = np.array(self.functions[p]["f"].map(x.shape[1])(x, u[:, self._node_cols(mesh)]))
            phases.append(
                PhaseSolution(
                    phase=ph,
                    transcription=self.transcription,
                    t=t0 + mesh * dur,
                    x=x,
                    xdot=np.asarray(f, float).reshape(ph.nx, -1),
                    t_controls=t0 + self.transcription.control_tau(mesh) * dur,
                    u=u,
                )
            )
            t0 += dur
        return phases

    def _node_cols(self, mesh: np.ndarray) -> np.ndarray:
        ct = self.transcription.control_tau(mesh)
        return np.searchsorted(ct, mesh)

    # -- diagnosis ---------------------------------------------------------------------------
    def active_limits(self, g: np.ndarray, phases: list[PhaseSolution]) -> list[str]:
        """Inequality boundary constraints and phase-end states sitting on a bound.

        At a point where IPOPT gave up for infeasibility these are what the problem runs
        into (a mass at its floor, say), which the residuals alone do not show.
        """
        out: list[str] = []
        for b in self.blocks:
            if b.kind != "boundary":
                continue
            lo, hi = self.lbg[b.start : b.stop], self.ubg[b.start : b.stop]
            gv = g[b.start : b.stop]
            if np.all(lo == hi):
                continue
            if np.any(np.isfinite(lo) & (gv <= lo + 1e-6)):
                out.append(f"{b.name} (at its lower bound {lo[0] * b.scale:.6g})")
            elif np.any(np.isfinite(hi) & (gv >= hi - 1e-6)):
                out.append(f"{b.name} (at its upper bound {hi[0] * b.scale:.6g})")
        for ps in phases:
            for i, v in enumerate(ps.phase.states):
                x_end = ps.x[i, -1]
                fixed = v.name in ps.phase.final_bounds
                for bound, side in ((v.lower, "lower"), (v.upper, "upper")):
                    if not fixed and np.isfinite(bound) and abs(x_end - bound) <= 1e-6 * v.scale:
                        out.append(
                            f"{v.name} at its {side} bound {bound:.6g} {v.units} at the end of "
                            f"phase {ps.phase.name!r}"
                        )
        return out

    def violations(self, g: np.ndarray, phases: list[PhaseSolution], tol: float) -> list[Violation]:
        """The worst violation of each labelled constraint block, largest first."""
        out: list[Violation] = []
        for b in self.blocks:
            gv = g[b.start : b.stop]
            lo, hi = self.lbg[b.start : b.stop], self.ubg[b.start : b.stop]
            over, under = gv - hi, lo - gv
            v = np.maximum(over, under)
            k = int(np.argmax(v))
            if v[k] <= tol:
                continue
            side = "upper" if over[k] >= under[k] else "lower"
            ph = phases[b.phase]
            tau = b.tau[k % len(b.tau)] if len(b.tau) else np.nan
            t = ph.t0 + tau * (ph.tf - ph.t0) if np.isfinite(tau) else np.nan
            bound = hi[k] if side == "upper" else lo[k]
            rel = v[k] / abs(bound) if bound not in (0.0,) and np.isfinite(bound) else v[k]
            out.append(
                Violation(
                    b.kind,
                    b.name,
                    ph.phase.name,
                    v[k] * b.scale,
                    float(rel),
                    float(t),
                    b.units,
                    side,
                )
            )
        out.sort(key=lambda w: -w.relative)
        return out


def transcribe(
    problem: Problem,
    transcription: Transcription,
    meshes: list[np.ndarray],
    map_threads: int = 1,
) -> TranscribedProblem:
    """Transcribe ``problem`` on ``meshes`` (one normalized node array per phase)."""
    return TranscribedProblem(problem, transcription, meshes, map_threads)


def _ipopt_options(options: SolverOptions, warm: bool) -> dict[str, Any]:
    """IPOPT's options of a solve, a warm-started one's (multipliers given) when ``warm``."""
    ipopt = options.ipopt()
    if warm:
        ipopt.update(
            warm_start_init_point="yes",
            warm_start_bound_push=1e-9,
            warm_start_mult_bound_push=1e-9,
            warm_start_slack_bound_push=1e-9,
            mu_init=1e-6,
        )
        ipopt.update(options.warm_extra)
    return ipopt


def _solver(tp: TranscribedProblem, options: SolverOptions, ipopt: dict[str, Any]
            ) -> tuple[tuple[Any, ...], bool]:
    """``tp``'s IPOPT solver for these options, kept on ``tp``; and whether it was built now."""
    key = repr((sorted(options.casadi().items()), sorted(ipopt.items()), options.hessian,
                options.point_compiler))
    built = tp.solvers.get(key)
    if built is not None:
        return built, False
    stop = _StopCallback(int(tp.nlp["x"].numel()), int(tp.nlp["g"].numel()))
    casadi_opts = {**options.casadi(), "ipopt": ipopt, "iteration_callback": stop}
    hess = None
    if options.hessian == "assembled":
        from ssto_cli.ocp.hessian import assembled_hessian, assembled_jacobian

        hess = assembled_hessian(tp, options.point_compiler)
        if hess is not None:
            casadi_opts["hess_lag"] = hess
            jac = assembled_jacobian(tp, options.point_compiler)
            casadi_opts["jac_g"] = jac
            hess = (hess, jac)
    # the callbacks are kept referenced with the solver, for its lifetime
    built = (ca.nlpsol("ocp", "ipopt", tp.nlp, casadi_opts), stop, hess)
    tp.solvers[key] = built
    return built, True


def build_solver(tp: TranscribedProblem, options: SolverOptions) -> float:
    """Build ``tp``'s IPOPT solver for a solve from a point alone (no multipliers) now.

    :func:`solve_nlp` with the same options then uses it, as it uses the one it built for
    an earlier solve of ``tp``; so does a forked copy of this process. Returns the seconds
    spent (0 when it was built already).
    """
    start = _time.perf_counter()
    _, fresh = _solver(tp, options, _ipopt_options(options, False))
    return _time.perf_counter() - start if fresh else 0.0


def solve_nlp(
    tp: TranscribedProblem,
    z0: np.ndarray,
    options: SolverOptions,
    lam_g0: np.ndarray | None = None,
    lam_x0: np.ndarray | None = None,
) -> Solution:
    """Solve a transcribed problem with IPOPT from the scaled point ``z0``.

    With ``lam_g0``/``lam_x0`` (multipliers of an earlier solve on the same mesh) IPOPT is
    warm-started, with ``options.warm_extra`` over the warm start's options.

    Raises
    ------
    SolveInterrupted
        When :func:`request_stop` was called before or during the solve (IPOPT then stops at
        its next iteration).
    """
    ipopt = _ipopt_options(options, lam_g0 is not None and lam_x0 is not None)
    kwargs: dict[str, Any] = {}
    if lam_g0 is not None and lam_x0 is not None:
        kwargs.update(lam_g0=lam_g0, lam_x0=lam_x0)
    if _STOP.is_set():
        raise SolveInterrupted("stop requested before the IPOPT solve")
    start = _time.perf_counter()
    built, fresh = _solver(tp, options, ipopt)
    build = (tp.build_time if fresh else 0.0) + _time.perf_counter() - start
    solver = built[0]
    start = _time.perf_counter()
    res = solver(x0=z0, lbx=tp.lbz, ubx=tp.ubz, lbg=tp.lbg, ubg=tp.ubg, **kwargs)
    wall = _time.perf_counter() - start
    stats = solver.stats()
    if _STOP.is_set():
        raise SolveInterrupted(f"IPOPT stopped on request after {stats.get('iter_count', 0)} "
                               "iterations")
    zval = np.array(res["x"], float).ravel()
    g = np.array(res["g"], float).ravel()
    phases = tp.unpack(zval)
    success = bool(stats.get("success", False))
    status = str(stats.get("return_status", "unknown"))
    viol = tp.violations(g, phases, tol=max(10 * options.constraint_tolerance, 1e-6))
    if success:
        message = f"IPOPT: {status} in {stats.get('iter_count', 0)} iterations"
    else:
        worst = "; ".join(v.describe() for v in viol[:3]) or "no constraint violated"
        message = f"IPOPT failed ({status}); worst constraints: {worst}"
        pinned = tp.active_limits(g, phases)
        if pinned:
            message += "; held at their limits: " + "; ".join(pinned[:4])
    return Solution(
        phases=phases,
        success=success,
        status=status,
        message=message,
        objective=float(tp._objective_value(res["x"])),
        iterations=int(stats.get("iter_count", 0)),
        wall_time=wall,
        build_time=build,
        solve_time=wall,
        ipopt_success=success,
        meshes=[m.copy() for m in tp.meshes],
        violations=viol,
        z=zval,
        lam_g=np.array(res["lam_g"], float).ravel(),
        lam_x=np.array(res["lam_x"], float).ravel(),
        stats={k: v for k, v in stats.items() if isinstance(v, (int, float, str, bool))},
    )
