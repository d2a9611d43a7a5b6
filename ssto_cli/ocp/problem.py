"""The statement of an optimal-control problem, independent of how it is transcribed.

A :class:`Problem` is one or more :class:`Phase` objects flown in sequence, a Mayer objective
on the phases' end points, and boundary constraints (initial, final and linkage conditions)
on those end points. Each phase has its own states, controls, time-invariant dynamics
``dx/dt = f(x, u)``, path constraints ``lower <= g(x, u) <= upper``, an optional Lagrange term
and a free or fixed duration. Every variable and constraint carries a nominal ``scale``; the
transcription works with scaled quantities (value / scale) so that the NLP is of order one.

Nothing here knows about aerospace planes; the callables receive and return CasADi ``SX``
expressions.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

__all__ = ["Variable", "PathConstraint", "BoundaryConstraint", "Phase", "Problem", "PhaseEnds"]

_INF = float("inf")


@dataclass(frozen=True)
class Variable:
    """A state or control.

    Parameters
    ----------
    name
        Identifier, used in messages and in the solution.
    scale
        Nominal magnitude: the NLP variable is value / scale.
    lower, upper
        Simple bounds (may be infinite).
    units
        Unit label for reports (``"m/s"``).
    """

    name: str
    scale: float = 1.0
    lower: float = -_INF
    upper: float = _INF
    units: str = ""

    def __post_init__(self) -> None:
        if not (self.scale > 0 and np.isfinite(self.scale)):
            raise ValueError(f"variable {self.name!r}: scale must be positive and finite")
        if self.lower > self.upper:
            raise ValueError(f"variable {self.name!r}: lower bound above upper bound")


@dataclass(frozen=True)
class PathConstraint:
    """``lower <= fn(x, u) <= upper`` along a phase.

    Parameters
    ----------
    name
        Identifier for messages ("dynamic pressure").
    fn
        ``fn(x, u) -> SX`` scalar, with ``x`` and ``u`` SX column vectors.
    lower, upper
        Bounds (use ``-inf``/``inf`` for one-sided constraints).
    scale
        Nominal magnitude of ``fn`` (the NLP sees fn / scale).
    units
        Unit label for messages.
    """

    name: str
    fn: Callable[[Any, Any], Any]
    lower: float = -_INF
    upper: float = _INF
    scale: float = 1.0
    units: str = ""


@dataclass(frozen=True)
class PhaseEnds:
    """Symbolic end points of one phase, passed to objectives and boundary constraints."""

    x0: Any
    """State at the start of the phase (SX column)."""
    xf: Any
    """State at the end of the phase (SX column)."""
    t0: Any
    """Start time."""
    tf: Any
    """End time."""
    states: tuple[str, ...]

    def initial(self, name: str) -> Any:
        """Initial value of the state ``name``."""
        return self.x0[self.states.index(name)]

    def final(self, name: str) -> Any:
        """Final value of the state ``name``."""
        return self.xf[self.states.index(name)]


@dataclass(frozen=True)
class BoundaryConstraint:
    """``lower <= fn(ends) <= upper`` on the phases' end points.

    Parameters
    ----------
    name
        Identifier for messages ("insertion condition").
    fn
        ``fn(ends) -> SX`` with ``ends`` a list of :class:`PhaseEnds`, one per phase.
    lower, upper
        Bounds; equal for an equality.
    scale
        Nominal magnitude of ``fn``.
    """

    name: str
    fn: Callable[[list[PhaseEnds]], Any]
    lower: float = 0.0
    upper: float = 0.0
    scale: float = 1.0


@dataclass(frozen=True)
class Phase:
    """One phase of a problem.

    Parameters
    ----------
    name
        Identifier.
    states, controls
        The variables.
    dynamics
        ``dynamics(x, u) -> list or SX`` of length ``len(states)``: dx/dt.
    path
        Path constraints.
    duration
        ``(lower, upper)`` bounds on the phase's duration; equal for a fixed duration.
    initial_bounds, final_bounds
        Bounds on states at the phase's start or end, ``{name: (lower, upper)}``; equal
        bounds fix a value.
    lagrange
        Optional running cost ``lagrange(x, u) -> SX`` added to the objective (minimized).
    duration_scale
        Nominal duration (defaults to the midpoint of finite bounds, else 1).
    control_smoothing
        Weight w of a regularizing term w * sum_k ((u_{k+1} - u_k)/scale)^2 over consecutive
        control points, added to the (scaled) objective. Collocation of a path-constrained or
        singular arc leaves the controls between the nodes nearly free, and the NLP optimum
        then chatters (bang-bang from point to point); the term removes that. For a smooth
        control the differences shrink with the segment length, so the term vanishes as the
        mesh is refined. 0 (the default) turns it off.
    """

    name: str
    states: tuple[Variable, ...]
    controls: tuple[Variable, ...]
    dynamics: Callable[[Any, Any], Any]
    path: tuple[PathConstraint, ...] = ()
    duration: tuple[float, float] = (0.0, _INF)
    initial_bounds: dict[str, tuple[float, float]] = field(default_factory=dict)
    final_bounds: dict[str, tuple[float, float]] = field(default_factory=dict)
    lagrange: Callable[[Any, Any], Any] | None = None
    duration_scale: float | None = None
    control_smoothing: float = 0.0

    def __post_init__(self) -> None:
        names = [v.name for v in self.states]
        for d in (self.initial_bounds, self.final_bounds):
            for key in d:
                if key not in names:
                    raise ValueError(f"phase {self.name!r}: no state named {key!r}")
        if self.duration[0] > self.duration[1] or self.duration[0] < 0:
            raise ValueError(f"phase {self.name!r}: invalid duration bounds {self.duration}")

    @property
    def nx(self) -> int:
        """Number of states."""
        return len(self.states)

    @property
    def nu(self) -> int:
        """Number of controls."""
        return len(self.controls)

    @property
    def state_names(self) -> tuple[str, ...]:
        """State names in order."""
        return tuple(v.name for v in self.states)

    @property
    def control_names(self) -> tuple[str, ...]:
        """Control names in order."""
        return tuple(v.name for v in self.controls)

    @property
    def time_scale(self) -> float:
        """Nominal duration used to scale the duration variable."""
        if self.duration_scale is not None:
            return float(self.duration_scale)
        lo, hi = self.duration
        if np.isfinite(hi) and hi > 0:
            return 0.5 * (lo + hi) if lo > 0 else hi
        return max(lo, 1.0)

    def functions(self) -> dict[str, ca.Function]:
        """CasADi functions of (x, u) in SX.

        ``"f"`` dynamics, ``"g"`` path constraints (if any), ``"L"`` running cost (if any),
        and ``"all"``, returning (f, g, L) together with common subexpressions eliminated,
        so that quantities shared by the dynamics and the constraints (an atmosphere or
        engine table look-up, say) are evaluated once per point; ``"points"``, the same
        expressions with only the outputs the phase has (f, then g with path constraints,
        then L with a running cost), which the transcriptions map over the points. Built
        once per phase and kept: the mesh checks and the verification ask for them after
        every solve.
        """
        cached = self.__dict__.get("_functions")
        if cached is not None:
            return dict(cached)
        x = ca.SX.sym("x", self.nx)
        u = ca.SX.sym("u", self.nu)
        out: dict[str, ca.Function] = {}
        f = self.dynamics(x, u)
        f = ca.vertcat(*f) if isinstance(f, (list, tuple)) else f
        if f.shape != (self.nx, 1):
            raise ValueError(
                f"phase {self.name!r}: dynamics returns {f.shape}, wants ({self.nx}, 1)"
            )
        g = ca.vertcat(*[c.fn(x, u) for c in self.path]) if self.path else ca.SX(0, 1)
        lag = self.lagrange(x, u) if self.lagrange is not None else ca.SX(0)
        out["f"] = ca.Function(f"{self.name}_f", [x, u], [f])
        if self.path:
            out["g"] = ca.Function(f"{self.name}_g", [x, u], [g])
        if self.lagrange is not None:
            out["L"] = ca.Function(f"{self.name}_L", [x, u], [lag])
        shared = ca.cse(ca.vertcat(f, g, lag))
        ng = g.shape[0]
        out["all"] = ca.Function(
            f"{self.name}_all",
            [x, u],
            [shared[: self.nx], shared[self.nx : self.nx + ng], shared[self.nx + ng]],
        )
        # the same with only the outputs the phase has: an output of a mapped call that the
        # NLP never reads (no path constraint, no running cost) still costs CasADi's
        # derivatives of the call, about a fifth of nlpsol's construction on a small problem
        outputs = [shared[: self.nx]]
        if self.path:
            outputs.append(shared[self.nx : self.nx + ng])
        if self.lagrange is not None:
            outputs.append(shared[self.nx + ng])
        out["points"] = ca.Function(f"{self.name}_points", [x, u], outputs)
        object.__setattr__(self, "_functions", out)  # frozen: a cache, not a field
        return dict(out)


@dataclass(frozen=True)
class Problem:
    """An optimal-control problem: phases in sequence, an objective, boundary constraints.

    Parameters
    ----------
    phases
        The phases, flown in order; phase k+1 starts when phase k ends.
    objective
        Mayer term ``objective(ends) -> SX`` (minimized), ``ends`` a list of
        :class:`PhaseEnds`. Lagrange terms of the phases are added to it.
    boundary
        Boundary constraints on the end points (initial, final, interior conditions).
    link_states
        If True, every state is continuous across consecutive phases (the phases must
        have the same state names).
    objective_scale
        Nominal magnitude of the objective.
    """

    phases: tuple[Phase, ...]
    objective: Callable[[list[PhaseEnds]], Any]
    boundary: tuple[BoundaryConstraint, ...] = ()
    link_states: bool = True
    objective_scale: float = 1.0

    def __post_init__(self) -> None:
        if not self.phases:
            raise ValueError("a problem needs at least one phase")
        if self.link_states:
            first = self.phases[0].state_names
            for ph in self.phases[1:]:
                if ph.state_names != first:
                    raise ValueError(
                        "link_states=True needs the same states in every phase; "
                        f"{ph.name!r} has {ph.state_names}, {self.phases[0].name!r} has {first}"
                    )

    def phase_index(self, name: str) -> int:
        """Index of the phase called ``name``."""
        for i, ph in enumerate(self.phases):
            if ph.name == name:
                return i
        raise KeyError(name)


def as_column(values: Sequence[float] | np.ndarray) -> np.ndarray:
    """A float column vector."""
    return np.asarray(values, dtype=float).reshape(-1, 1)
