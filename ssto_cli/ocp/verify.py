"""Checks of a solution that do not trust the transcription.

:func:`mesh_errors`
    The relative local error of each segment (Betts 2010, section 4.7.1): the integral over
    the segment of |x~'(t) - f(x~(t), u~(t))|, with x~, u~ the transcription's own
    interpolants, divided by (w_i + 1) where w_i is the largest scaled magnitude of state i and
    its rate; the maximum over states. It drives mesh refinement.
:func:`verify`
    Re-integrates the dynamics at tight tolerance under the interpolated optimal controls
    (SUNDIALS CVODES through CasADi, on the compiled right-hand side and its automatic
    Jacobian, all segments in one mapped call; ``scipy.integrate.solve_ivp`` for a
    transcription that does not state its controls symbolically), reports the largest state
    error (each state relative to its scale), and samples the path constraints densely
    *between* the nodes to report the worst violation by name, size and time.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from ssto_cli.ocp.problem import Problem
from ssto_cli.ocp.solution import PhaseSolution, Solution, Violation

__all__ = ["VerificationReport", "mesh_errors", "segment_path_violations", "verify"]

# The 5-point Gauss-Legendre rule on [-1, 1] (nodes +-sqrt(5 -+ 2 sqrt(10/7)) / 3 and 0), as
# numpy.polynomial.legendre.leggauss(5) gives it, to the last bit (tests/test_ocp.py): written
# out, so that importing the layer does not import numpy.polynomial (about 10 ms)
_GL_X = np.array([-0.906179845938664, -0.5384693101056831, 0.0, 0.5384693101056831,
                  0.906179845938664])
_GL_W = np.array([0.23692688505618928, 0.4786286704993663, 0.5688888888888887,
                  0.4786286704993663, 0.23692688505618928])
# on [0, 1]
_GL_X = 0.5 * (_GL_X + 1.0)
_GL_W = 0.5 * _GL_W

_SAMPLES = np.array([0.25, 0.5, 0.75, 1.0])
"""Where in each segment the re-integrated state is compared with the collocated one."""


def _phase_functions(ps: PhaseSolution):
    return ps.phase.functions()


def mesh_errors(ps: PhaseSolution) -> np.ndarray:
    """Relative local error of each segment of a phase solution, (N,)."""
    fns = _phase_functions(ps)
    t = ps.t
    h = np.diff(t)
    tq = (t[:-1, None] + h[:, None] * _GL_X[None, :]).ravel()
    x, u = ps.interpolate(tq)
    xdot = ps.transcription.state_rate(ps.t, ps.x, ps.xdot, tq)
    f = np.asarray(fns["f"].map(len(tq))(x, u), float)
    scale = np.array([v.scale for v in ps.phase.states])[:, None]
    resid = np.abs(xdot - f) / scale  # (nx, N*5)
    integral = (resid.reshape(ps.phase.nx, len(h), len(_GL_W)) * _GL_W).sum(axis=2) * h
    w = np.maximum(np.abs(ps.x).max(axis=1), (np.abs(ps.xdot) * (t[-1] - t[0])).max(axis=1))
    w = w / scale[:, 0]
    # the integral of a rate error is a state error; relative to (w + 1) as in Betts (4.159)
    return (integral / (w[:, None] + 1.0)).max(axis=0)


def segment_path_violations(ps: PhaseSolution, samples_per_segment: int = 10) -> np.ndarray:
    """Largest relative path-constraint violation inside each segment, (N,) (0 if none).

    Relative to the bound's magnitude (or the constraint's scale for a zero bound). Used by
    mesh refinement: a segment whose interpolated controls overshoot a limit between the
    collocation points is split even when its state error is small.
    """
    n = len(ps.t) - 1
    if not ps.phase.path:
        return np.zeros(n)
    g = ps.phase.functions()["g"]
    s = (np.arange(1, samples_per_segment) / samples_per_segment)[None, :]
    t = (ps.t[:-1, None] + np.diff(ps.t)[:, None] * s).ravel()
    x, u = ps.interpolate(t)
    gv = np.asarray(g.map(len(t))(x, u), float)
    worst = np.zeros(len(t))
    for j, c in enumerate(ps.phase.path):
        for bound, sign in ((c.upper, 1.0), (c.lower, -1.0)):
            if np.isfinite(bound):
                denom = abs(bound) if bound != 0 else c.scale
                worst = np.maximum(worst, sign * (gv[j] - bound) / denom)
    return worst.reshape(n, samples_per_segment - 1).max(axis=1).clip(min=0.0)


@dataclass
class VerificationReport:
    """What the independent re-integration found.

    Attributes
    ----------
    max_state_error
        Largest |x_simulated - x_collocated| / scale over all states and sample times, the
        simulation restarted from the collocated state at every node (the local error of the
        transcription, which open-loop instability does not amplify).
    worst_state
        Name of the state where it occurs, and ``worst_state_time`` when.
    max_state_error_abs
        That error in the state's own units.
    path_violations
        Worst violation of each path constraint between the nodes (empty when none).
    passed
        ``max_state_error <= state_tolerance`` and every path violation within
        ``path_tolerance``.
    message
        A sentence for the user.
    """

    max_state_error: float
    worst_state: str
    worst_state_time: float
    max_state_error_abs: float
    path_violations: list[Violation] = field(default_factory=list)
    passed: bool = True
    message: str = ""
    max_path_violation: float = 0.0
    open_loop_drift: float = float("nan")
    """Largest state error (of scale) when the whole trajectory is flown open loop from its
    initial state, without restarts: it includes the growth of errors by any unstable
    dynamics (for an ascent, the phugoid), so it is reported, not judged."""


def _simulate_phase(
    ps: PhaseSolution, x0: np.ndarray, rtol: float, atol_scale: float, restart: bool = False
):
    from scipy.integrate import solve_ivp  # its import costs more than the rest of ocp

    fns = _phase_functions(ps)
    f = fns["f"]
    scale = np.array([v.scale for v in ps.phase.states])

    def rhs(tt, xx):
        _, uu = ps.interpolate(tt)
        return np.asarray(f(xx, uu[:, 0]), float).ravel()

    ts, xs = [], []
    x = np.asarray(x0, float)
    # segment by segment: the controls have kinks at the nodes
    for k in range(len(ps.t) - 1):
        a, b = ps.t[k], ps.t[k + 1]
        if b <= a:
            continue
        te = a + (b - a) * np.array([0.25, 0.5, 0.75, 1.0])
        if restart:
            x = ps.x[:, k]
        sol = solve_ivp(
            rhs, (a, b), x, method="DOP853", t_eval=te, rtol=rtol, atol=atol_scale * scale
        )
        if not sol.success:
            break
        ts.append(sol.t)
        xs.append(sol.y)
        x = sol.y[:, -1]
    if not ts:
        return np.array([ps.t0]), np.asarray(x0, float)[:, None]
    return np.concatenate(ts), np.hstack(xs)


def _simulate_casadi(ps: PhaseSolution, x0: np.ndarray, rtol: float):
    """Times (4N,), restarted states and open-loop states (nx, 4N) by CVODES.

    The states are integrated scaled (x / scale) in each segment's normalized time s, under
    the transcription's control interpolant clipped to the bounds, with absolute tolerance
    ``rtol`` on the scaled states. Restarted: every segment from its collocated start, all in
    one mapped call; open loop: segment after segment from ``x0`` (``mapaccum``).
    """
    ph, tr = ps.phase, ps.transcription
    nx, nu = ph.nx, ph.nu
    coeffs = tr.segment_controls(ps.u)
    h = np.diff(ps.t)
    p_val = np.vstack([coeffs, h[None, :]])
    sc = np.array([v.scale for v in ph.states])
    z = ca.SX.sym("z", nx)
    s = ca.SX.sym("s")
    p = ca.SX.sym("p", p_val.shape[0])
    lo = np.array([v.lower for v in ph.controls])
    hi = np.array([v.upper for v in ph.controls])
    u = ca.fmin(ca.fmax(tr.control_expression(s, p[:-1], nu), lo), hi)
    ode = p[-1] * ph.functions()["f"](z * sc, u) / sc
    # quiet: a failed solve's controls can fly the model out of its range, and the fallback
    # then reports it; SUNDIALS's and CasADi's own warnings would only flood stderr
    opts = {
        "reltol": rtol,
        "abstol": rtol,
        "disable_internal_warnings": True,
        "show_eval_warnings": False,
    }
    F = ca.integrator("reint", "cvodes", {"x": z, "t": s, "p": p, "ode": ode}, 0.0, _SAMPLES, opts)
    n = len(h)
    z_nodes = ps.x / sc[:, None]
    restarted = np.array(F.map(n)(x0=z_nodes[:, :-1], p=p_val)["xf"], float)
    zs, pm = ca.MX.sym("z", nx), ca.MX.sym("p", p_val.shape[0])
    grid = F(x0=zs, p=pm)["xf"]
    chain = ca.Function("chain", [zs, pm], [grid[:, -1], grid]).mapaccum("chain_acc", n)
    _, open_loop = chain(np.asarray(x0, float) / sc, p_val)
    t = (ps.t[:-1, None] + h[:, None] * _SAMPLES[None, :]).ravel()
    return t, restarted * sc[:, None], np.array(open_loop, float) * sc[:, None]


def _simulate(ps: PhaseSolution, x0: np.ndarray, rtol: float):
    """(t_restart, x_restart, t_open, x_open): CVODES, or solve_ivp as the fallback."""
    try:
        t, xr, xo = _simulate_casadi(ps, x0, rtol)
    except (NotImplementedError, RuntimeError):
        t_r, xr = _simulate_phase(ps, x0, rtol, rtol, restart=True)
        t_o, xo = _simulate_phase(ps, x0, rtol, rtol, restart=False)
        return t_r, xr, t_o, xo
    return t, xr, t, xo


def verify(
    problem: Problem,
    solution: Solution,
    state_tolerance: float = 1e-3,
    path_tolerance: float = 1e-3,
    rtol: float = 1e-10,
    samples_per_segment: int = 10,
) -> VerificationReport:
    """Re-integrate the optimal controls and sample the path constraints between nodes.

    Parameters
    ----------
    problem
        The statement (for the path constraints' bounds and names).
    solution
        A solution from :func:`ssto_cli.ocp.solve`.
    state_tolerance
        Largest acceptable state error, relative to each state's scale.
    path_tolerance
        Largest acceptable path-constraint violation between nodes, relative to the bound's
        magnitude (or to the constraint's scale for a zero bound).
    rtol
        The integrator's relative tolerance (absolute: ``rtol`` times each state's scale).
    samples_per_segment
        Points per segment at which the path constraints are sampled.
    """
    worst = (0.0, "", float("nan"), 0.0)
    drift = 0.0
    x0 = solution.phases[0].x[:, 0]
    viols: list[Violation] = []
    for p, ps in enumerate(solution.phases):
        if p > 0 and not problem.link_states:
            x0 = ps.x[:, 0]
        scale = np.array([v.scale for v in ps.phase.states])[:, None]
        t_sim, x_sim, t_ol, x_ol = _simulate(ps, x0, rtol)
        x_col, _ = ps.interpolate(t_sim)
        err = np.abs(x_sim - x_col) / scale
        i, k = np.unravel_index(int(np.argmax(err)), err.shape)
        if err[i, k] > worst[0]:
            worst = (
                float(err[i, k]),
                ps.phase.states[i].name,
                float(t_sim[k]),
                float(err[i, k] * scale[i, 0]),
            )
        x_col, _ = ps.interpolate(t_ol)
        drift = max(drift, float(np.max(np.abs(x_ol - x_col) / scale)))
        x0 = x_ol[:, -1]
        if ps.phase.path:
            g = ps.phase.functions()["g"]
            t, x, u = ps.sample(samples_per_segment)
            gv = np.asarray(g.map(len(t))(x, u), float)
            for j, c in enumerate(ps.phase.path):
                over = gv[j] - c.upper
                under = c.lower - gv[j]
                v = np.maximum(over, under)
                m = int(np.argmax(v))
                bound = c.upper if over[m] >= under[m] else c.lower
                denom = abs(bound) if bound != 0 and np.isfinite(bound) else c.scale
                rel = v[m] / denom
                if rel > 1e-6:  # below that it is the NLP tolerance, not a violation
                    viols.append(
                        Violation(
                            "path",
                            c.name,
                            ps.phase.name,
                            float(v[m]),
                            float(rel),
                            float(t[m]),
                            c.units,
                            "upper" if over[m] >= under[m] else "lower",
                        )
                    )
    viols.sort(key=lambda w: -w.relative)
    max_path = viols[0].relative if viols else 0.0
    passed = worst[0] <= state_tolerance and max_path <= path_tolerance
    parts = [
        f"re-integrated state error {worst[0]:.2e} of scale (worst: {worst[1]} at t = "
        f"{worst[2]:.4g} s; open-loop drift {drift:.2e})"
    ]
    if viols:
        parts.append("between nodes: " + viols[0].describe())
    else:
        parts.append("no path constraint violated between nodes (beyond 1e-6 relative)")
    if not passed:
        parts.append(
            f"verification FAILED (tolerances: state {state_tolerance:g}, path {path_tolerance:g})"
        )
    return VerificationReport(
        worst[0],
        worst[1],
        worst[2],
        worst[3],
        viols,
        passed,
        "; ".join(parts),
        float(max_path),
        drift,
    )
