"""Transcriptions: how a phase's dynamics become algebraic defect constraints.

Three are provided, so that one result can be checked against another:

:class:`HermiteSimpson`
    Compressed Hermite-Simpson collocation (Betts, *Practical Methods for Optimal Control and
    Estimation Using Nonlinear Programming*, 2nd ed., SIAM 2010, section 4.6.5). States are
    piecewise cubic Hermite polynomials through the nodes with slopes f(x_k, u_k) -- the cubic
    splines of OTIS (Hargraves and Paris, J. Guidance 10(4), 1987). Controls live at the nodes
    and at segment midpoints and are piecewise quadratic. The defect is Simpson's rule:
    x_{k+1} - x_k - h/6 (f_k + 4 f_m + f_{k+1}) = 0 with the Hermite midpoint
    x_m = (x_k + x_{k+1})/2 + h/8 (f_k - f_{k+1}). Local error O(h^5); path constraints are
    imposed at nodes and midpoints.
:class:`SeparatedHermiteSimpson`
    The same scheme in its separated form (Betts 2010, section 4.6.6): the midpoint states
    are NLP variables too, tied to the nodes by the Hermite interpolation condition
    x_m - (x_k + x_{k+1})/2 - h/8 (f_k - f_{k+1}) = 0 beside the Simpson defect. The
    discretized problem is the same, its optimum too; the NLP is larger but sparser (each
    point function appears once in the constraints instead of being nested into the
    midpoint's arguments), and IPOPT's path to the optimum differs.
:class:`Trapezoid`
    Trapezoidal collocation (Betts 2010, section 4.6.3): x_{k+1} - x_k - h/2 (f_k + f_{k+1})
    = 0, controls piecewise linear, states piecewise quadratic with slopes f_k and f_{k+1} at
    the ends. Local error O(h^3).

Each transcription also interpolates a solution in the way that is consistent with its own
defects (:meth:`Transcription.interpolate`), which the mesh-error estimate and the
re-simulation check rely on.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

__all__ = [
    "Transcription",
    "HermiteSimpson",
    "SeparatedHermiteSimpson",
    "Trapezoid",
    "TRANSCRIPTIONS",
    "PhaseExpressions",
]


@dataclass
class PhaseExpressions:
    """What a transcription makes of one phase, as MX expressions."""

    defects: Any
    """(nx, M) defects, already divided by the state scales (M = N unless ``defect_tau``)."""
    path_points: list[tuple[Any, np.ndarray]]
    """(G, tau) pairs: path-constraint values G (ng, n) at normalized times tau (n,)."""
    running_cost: Any
    """Quadrature of the Lagrange term over the phase (MX scalar), or 0."""
    defect_tau: np.ndarray | None = None
    """Normalized time of each defect column; None: the segments' starts."""


class Transcription(ABC):
    """A collocation scheme."""

    name: str
    order: int
    """Order of the scheme's global accuracy in the segment length h."""
    linear_in_points: bool = False
    """Whether the defects, path rows and cost are linear in the point functions' outputs,
    with coefficients depending on the durations only (the assembled Hessian needs it)."""

    @abstractmethod
    def control_tau(self, tau: np.ndarray) -> np.ndarray:
        """Normalized times of the control points for node times ``tau``."""

    def state_tau(self, tau: np.ndarray) -> np.ndarray:
        """Normalized times of the state points (NLP variables): the nodes by default."""
        return np.asarray(tau, float)

    @abstractmethod
    def expressions(
        self,
        fns: dict[str, ca.Function],
        x: Any,
        u: Any,
        duration: Any,
        tau: np.ndarray,
        x_scale: np.ndarray,
        threads: int = 1,
        evaluate: Any = None,
    ) -> PhaseExpressions:
        """Defects, path-constraint points and running cost of one phase.

        Parameters
        ----------
        fns
            ``Phase.functions()``: ``"f"`` dynamics, optionally ``"g"`` path and ``"L"``,
            ``"all"`` and ``"points"`` (what is mapped over the points).
        x
            States at the state points (``state_tau(tau)``), unscaled.
        u
            Controls at the control points, (nu, len(control_tau(tau))), unscaled.
        duration
            Phase duration (MX scalar).
        tau
            Node times normalized to [0, 1].
        x_scale
            State scales (nx,), dividing the defects.
        threads
            Threads over which the point-wise evaluations are spread (CasADi ``map``).
        evaluate
            ``evaluate(fn, n, X, U) -> (f, g, L)`` in place of ``fn.map(n)(X, U)``: the
            assembled Hessian (:mod:`ssto_cli.ocp.hessian`) replaces the point outputs by
            symbols this way.
        """

    @abstractmethod
    def interpolate(
        self,
        t_nodes: np.ndarray,
        x_nodes: np.ndarray,
        f_nodes: np.ndarray,
        t_controls: np.ndarray,
        u_controls: np.ndarray,
        t: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray]:
        """States and controls at times ``t``, consistent with the defects.

        Parameters
        ----------
        t_nodes, x_nodes, f_nodes
            Node times (N+1,), states (nx, N+1) and state rates (nx, N+1) at the nodes.
        t_controls, u_controls
            Control-point times and controls (nu, n_controls).
        t
            Query times within the phase.

        Returns
        -------
        tuple of numpy.ndarray
            States (nx, len(t)) and controls (nu, len(t)).
        """

    @abstractmethod
    def state_rate(
        self, t_nodes: np.ndarray, x_nodes: np.ndarray, f_nodes: np.ndarray, t: np.ndarray
    ) -> np.ndarray:
        """Time derivative of the interpolated states at ``t``, (nx, len(t))."""

    def segment_controls(self, u_controls: np.ndarray) -> np.ndarray:
        """Per-segment control coefficients, (k nu, N): what :meth:`control_expression` reads.

        Optional: a transcription without it is re-integrated by ``scipy.integrate``.
        """
        raise NotImplementedError

    def control_expression(self, s: Any, p: Any, nu: int) -> Any:
        """The interpolated controls at normalized segment time ``s`` (CasADi, unclipped).

        ``p`` is one column of :meth:`segment_controls`; the result is what
        :meth:`interpolate` gives.
        """
        raise NotImplementedError


def _map(fn: ca.Function, n: int, threads: int = 1) -> ca.Function:
    """``fn`` evaluated at ``n`` points, on ``threads`` threads when n is large.

    Serial by default: on two shared cores the threaded map measured slower at 800 nodes,
    and far slower in wall time when other processes compete for the cores.
    """
    if threads > 1 and n >= 16:
        return fn.map(n, "thread", threads)
    return fn.map(n)


def _points(
    fns: dict[str, ca.Function], n: int, threads: int, evaluate: Any, x: Any, u: Any
) -> Any:
    """(f, g, L) of the point function at ``n`` points: mapped, or through ``evaluate``.

    The map is of ``fns["points"]``, which has only the outputs the phase has; a missing
    g is 0 rows, a missing L is 0 (as ``fns["all"]`` gives them).
    """
    if evaluate is not None:
        return evaluate(fns["all"], n, x, u)
    out = _map(fns["points"], n, threads).call([x, u])
    f = out.pop(0)
    g = out.pop(0) if "g" in fns else ca.MX(0, n)
    lag = out.pop(0) if "L" in fns else ca.MX.zeros(1, n)
    return f, g, lag


def _segment(t_nodes: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    k = np.clip(np.searchsorted(t_nodes, t, side="right") - 1, 0, len(t_nodes) - 2)
    h = t_nodes[k + 1] - t_nodes[k]
    s = np.where(h > 0, (t - t_nodes[k]) / np.where(h > 0, h, 1.0), 0.0)
    return k, h, s


class HermiteSimpson(Transcription):
    """Compressed Hermite-Simpson collocation (the OTIS method)."""

    name = "hermite-simpson"
    order = 4
    separated = False
    """Midpoint states as NLP variables (:class:`SeparatedHermiteSimpson`)."""

    def control_tau(self, tau: np.ndarray) -> np.ndarray:
        """Nodes and segment midpoints, interleaved."""
        return _with_midpoints(tau)

    def expressions(  # noqa: D102
        self, fns, x, u, duration, tau, x_scale, threads=1, evaluate=None
    ):
        n = len(tau) - 1
        nx = x.shape[0]
        h = duration * ca.DM(np.diff(tau)).T  # (1, N)
        u_nodes = u[:, 0::2]
        u_mid = u[:, 1::2]
        x_nodes = x[:, 0::2] if self.separated else x
        f, g, lk = _points(fns, n + 1, threads, evaluate, x_nodes, u_nodes)
        hh = ca.repmat(h, nx, 1)
        hermite = 0.5 * (x_nodes[:, :-1] + x_nodes[:, 1:]) + hh / 8.0 * (f[:, :-1] - f[:, 1:])
        x_mid = x[:, 1::2] if self.separated else hermite
        f_mid, g_mid, lm = _points(fns, n, threads, evaluate, x_mid, u_mid)
        defects = x_nodes[:, 1:] - x_nodes[:, :-1] - hh / 6.0 * (
            f[:, :-1] + 4.0 * f_mid + f[:, 1:]
        )
        tau_mid = 0.5 * (tau[:-1] + tau[1:])
        defect_tau = None
        if self.separated:
            defects = ca.horzcat(defects, x_mid - hermite)
            defect_tau = np.concatenate([tau[:-1], tau_mid])
        defects = defects / ca.repmat(ca.DM(x_scale), 1, defects.shape[1])
        points = [(g, tau), (g_mid, tau_mid)]
        cost: Any = 0
        if "L" in fns:
            cost = ca.sum2(h / 6.0 * (lk[:, :-1] + 4.0 * lm + lk[:, 1:]))
        return PhaseExpressions(defects, points, cost, defect_tau)

    def interpolate(self, t_nodes, x_nodes, f_nodes, t_controls, u_controls, t):  # noqa: D102
        t = np.atleast_1d(np.asarray(t, float))
        k, h, s = _segment(t_nodes, t)
        x0, x1 = x_nodes[:, k], x_nodes[:, k + 1]
        f0, f1 = f_nodes[:, k] * h, f_nodes[:, k + 1] * h
        h00 = 2 * s**3 - 3 * s**2 + 1
        h10 = s**3 - 2 * s**2 + s
        h01 = -2 * s**3 + 3 * s**2
        h11 = s**3 - s**2
        x = h00 * x0 + h10 * f0 + h01 * x1 + h11 * f1
        u0, um, u1 = u_controls[:, 2 * k], u_controls[:, 2 * k + 1], u_controls[:, 2 * k + 2]
        return x, _quadratic(u0, um, u1, s)

    def segment_controls(self, u_controls):  # noqa: D102
        return np.vstack([u_controls[:, 0:-1:2], u_controls[:, 1::2], u_controls[:, 2::2]])

    def control_expression(self, s, p, nu):  # noqa: D102
        return _quadratic(p[:nu], p[nu : 2 * nu], p[2 * nu : 3 * nu], s)

    def state_rate(self, t_nodes, x_nodes, f_nodes, t):  # noqa: D102
        t = np.atleast_1d(np.asarray(t, float))
        k, h, s = _segment(t_nodes, t)
        x0, x1 = x_nodes[:, k], x_nodes[:, k + 1]
        f0, f1 = f_nodes[:, k] * h, f_nodes[:, k + 1] * h
        d00 = 6 * s**2 - 6 * s
        d10 = 3 * s**2 - 4 * s + 1
        d01 = -6 * s**2 + 6 * s
        d11 = 3 * s**2 - 2 * s
        return (d00 * x0 + d10 * f0 + d01 * x1 + d11 * f1) / h


class SeparatedHermiteSimpson(HermiteSimpson):
    """Separated Hermite-Simpson collocation: midpoint states are NLP variables.

    Same defects, interpolation and error order as :class:`HermiteSimpson`; the states are
    held at nodes and midpoints, interleaved like the controls.
    """

    name = "hermite-simpson-separated"
    separated = True
    linear_in_points = True

    def state_tau(self, tau: np.ndarray) -> np.ndarray:
        """Nodes and segment midpoints, interleaved."""
        return _with_midpoints(tau)


def _quadratic(u0: Any, um: Any, u1: Any, s: Any) -> Any:
    """The Lagrange quadratic through u0, um, u1 at s = 0, 1/2, 1."""
    return u0 * (2 * s - 1) * (s - 1) + um * 4 * s * (1 - s) + u1 * s * (2 * s - 1)


def _with_midpoints(tau: np.ndarray) -> np.ndarray:
    mid = 0.5 * (tau[:-1] + tau[1:])
    out = np.empty(2 * len(tau) - 1)
    out[0::2] = tau
    out[1::2] = mid
    return out


class Trapezoid(Transcription):
    """Trapezoidal collocation."""

    name = "trapezoid"
    order = 2
    linear_in_points = True

    def control_tau(self, tau: np.ndarray) -> np.ndarray:
        """The nodes."""
        return np.asarray(tau, float)

    def expressions(  # noqa: D102
        self, fns, x, u, duration, tau, x_scale, threads=1, evaluate=None
    ):
        n = len(tau) - 1
        nx = x.shape[0]
        h = duration * ca.DM(np.diff(tau)).T
        f, g, lk = _points(fns, n + 1, threads, evaluate, x, u)
        hh = ca.repmat(h, nx, 1)
        defects = x[:, 1:] - x[:, :-1] - hh / 2.0 * (f[:, :-1] + f[:, 1:])
        defects = defects / ca.repmat(ca.DM(x_scale), 1, n)
        cost: Any = 0
        if "L" in fns:
            cost = ca.sum2(h / 2.0 * (lk[:, :-1] + lk[:, 1:]))
        return PhaseExpressions(defects, [(g, tau)], cost)

    def interpolate(self, t_nodes, x_nodes, f_nodes, t_controls, u_controls, t):  # noqa: D102
        t = np.atleast_1d(np.asarray(t, float))
        k, h, s = _segment(t_nodes, t)
        x0 = x_nodes[:, k]
        f0, f1 = f_nodes[:, k], f_nodes[:, k + 1]
        # x' linear between the end slopes: exactly what the trapezoidal defect integrates
        x = x0 + h * (f0 * s + 0.5 * (f1 - f0) * s**2)
        u = u_controls[:, k] * (1 - s) + u_controls[:, k + 1] * s
        return x, u

    def segment_controls(self, u_controls):  # noqa: D102
        return np.vstack([u_controls[:, :-1], u_controls[:, 1:]])

    def control_expression(self, s, p, nu):  # noqa: D102
        return p[:nu] * (1 - s) + p[nu : 2 * nu] * s

    def state_rate(self, t_nodes, x_nodes, f_nodes, t):  # noqa: D102
        t = np.atleast_1d(np.asarray(t, float))
        k, _, s = _segment(t_nodes, t)
        return f_nodes[:, k] * (1 - s) + f_nodes[:, k + 1] * s


TRANSCRIPTIONS: dict[str, type[Transcription]] = {
    HermiteSimpson.name: HermiteSimpson,
    SeparatedHermiteSimpson.name: SeparatedHermiteSimpson,
    Trapezoid.name: Trapezoid,
}
