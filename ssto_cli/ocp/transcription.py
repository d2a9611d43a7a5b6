"""Transcriptions: how a phase's dynamics become algebraic defect constraints.

Two are provided, so that one result can be checked against another:

:class:`HermiteSimpson`
    Compressed Hermite-Simpson collocation (Betts, *Practical Methods for Optimal Control and
    Estimation Using Nonlinear Programming*, 2nd ed., SIAM 2010, section 4.6.5). States are
    piecewise cubic Hermite polynomials through the nodes with slopes f(x_k, u_k) -- the cubic
    splines of OTIS (Hargraves and Paris, J. Guidance 10(4), 1987). Controls live at the nodes
    and at segment midpoints and are piecewise quadratic. The defect is Simpson's rule:
    x_{k+1} - x_k - h/6 (f_k + 4 f_m + f_{k+1}) = 0 with the Hermite midpoint
    x_m = (x_k + x_{k+1})/2 + h/8 (f_k - f_{k+1}). Local error O(h^5); path constraints are
    imposed at nodes and midpoints.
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

__all__ = ["Transcription", "HermiteSimpson", "Trapezoid", "TRANSCRIPTIONS", "PhaseExpressions"]


@dataclass
class PhaseExpressions:
    """What a transcription makes of one phase, as MX expressions."""

    defects: Any
    """(nx, N) defects, already divided by the state scales."""
    path_points: list[tuple[Any, np.ndarray]]
    """(G, tau) pairs: path-constraint values G (ng, n) at normalized times tau (n,)."""
    running_cost: Any
    """Quadrature of the Lagrange term over the phase (MX scalar), or 0."""


class Transcription(ABC):
    """A collocation scheme."""

    name: str
    order: int
    """Order of the scheme's global accuracy in the segment length h."""

    @abstractmethod
    def control_tau(self, tau: np.ndarray) -> np.ndarray:
        """Normalized times of the control points for node times ``tau``."""

    @abstractmethod
    def expressions(
        self,
        fns: dict[str, ca.Function],
        x: Any,
        u: Any,
        duration: Any,
        tau: np.ndarray,
        x_scale: np.ndarray,
    ) -> PhaseExpressions:
        """Defects, path-constraint points and running cost of one phase.

        Parameters
        ----------
        fns
            ``Phase.functions()``: ``"f"`` dynamics, optionally ``"g"`` path and ``"L"``.
        x
            States at the nodes, (nx, N + 1), unscaled.
        u
            Controls at the control points, (nu, len(control_tau(tau))), unscaled.
        duration
            Phase duration (MX scalar).
        tau
            Node times normalized to [0, 1].
        x_scale
            State scales (nx,), dividing the defects.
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


MAP_THREADS = 2
"""Threads over which the point-wise model evaluations of a phase are spread (``map``)."""


def _map(fn: ca.Function, n: int) -> ca.Function:
    """``fn`` evaluated at ``n`` points, on :data:`MAP_THREADS` threads when n is large."""
    if MAP_THREADS > 1 and n >= 16:
        return fn.map(n, "thread", MAP_THREADS)
    return fn.map(n)


def _segment(t_nodes: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    k = np.clip(np.searchsorted(t_nodes, t, side="right") - 1, 0, len(t_nodes) - 2)
    h = t_nodes[k + 1] - t_nodes[k]
    s = np.where(h > 0, (t - t_nodes[k]) / np.where(h > 0, h, 1.0), 0.0)
    return k, h, s


class HermiteSimpson(Transcription):
    """Compressed Hermite-Simpson collocation (the OTIS method)."""

    name = "hermite-simpson"
    order = 4

    def control_tau(self, tau: np.ndarray) -> np.ndarray:
        """Nodes and segment midpoints, interleaved."""
        mid = 0.5 * (tau[:-1] + tau[1:])
        out = np.empty(2 * len(tau) - 1)
        out[0::2] = tau
        out[1::2] = mid
        return out

    def expressions(self, fns, x, u, duration, tau, x_scale):  # noqa: D102
        n = len(tau) - 1
        nx = x.shape[0]
        h = duration * ca.DM(np.diff(tau)).T  # (1, N)
        u_nodes = u[:, 0::2]
        u_mid = u[:, 1::2]
        f, g, lk = _map(fns["all"], n + 1)(x, u_nodes)
        hh = ca.repmat(h, nx, 1)
        x_mid = 0.5 * (x[:, :-1] + x[:, 1:]) + hh / 8.0 * (f[:, :-1] - f[:, 1:])
        f_mid, g_mid, lm = _map(fns["all"], n)(x_mid, u_mid)
        defects = x[:, 1:] - x[:, :-1] - hh / 6.0 * (f[:, :-1] + 4.0 * f_mid + f[:, 1:])
        defects = defects / ca.repmat(ca.DM(x_scale), 1, n)
        tau_mid = 0.5 * (tau[:-1] + tau[1:])
        points = [(g, tau), (g_mid, tau_mid)]
        cost: Any = 0
        if "L" in fns:
            cost = ca.sum2(h / 6.0 * (lk[:, :-1] + 4.0 * lm + lk[:, 1:]))
        return PhaseExpressions(defects, points, cost)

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
        # Lagrange quadratic through s = 0, 1/2, 1
        u = u0 * (2 * s - 1) * (s - 1) + um * 4 * s * (1 - s) + u1 * s * (2 * s - 1)
        return x, u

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


class Trapezoid(Transcription):
    """Trapezoidal collocation."""

    name = "trapezoid"
    order = 2

    def control_tau(self, tau: np.ndarray) -> np.ndarray:
        """The nodes."""
        return np.asarray(tau, float)

    def expressions(self, fns, x, u, duration, tau, x_scale):  # noqa: D102
        n = len(tau) - 1
        nx = x.shape[0]
        h = duration * ca.DM(np.diff(tau)).T
        f, g, lk = _map(fns["all"], n + 1)(x, u)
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

    def state_rate(self, t_nodes, x_nodes, f_nodes, t):  # noqa: D102
        t = np.atleast_1d(np.asarray(t, float))
        k, _, s = _segment(t_nodes, t)
        return f_nodes[:, k] * (1 - s) + f_nodes[:, k + 1] * s


TRANSCRIPTIONS: dict[str, type[Transcription]] = {
    HermiteSimpson.name: HermiteSimpson,
    Trapezoid.name: Trapezoid,
}
