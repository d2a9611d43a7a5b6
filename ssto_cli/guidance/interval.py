"""An update interval held at one control, integrated as ``solve_ivp`` does, without scipy.

The flight integrates most update intervals by its compiled Dormand-Prince step
(:meth:`ssto_cli.guidance.simulate.CompiledDynamics.step`) and falls back to
``scipy.integrate.solve_ivp`` (RK45) where that step would be rejected or an event falls
inside the interval: at least once in every flight, in its last interval, where the final
Mach number is reached. Importing ``scipy.integrate`` costs about 0.4 s of CPU (it imports
``scipy.special``, ``scipy.optimize`` and ``scipy.sparse.linalg``), a sixth of an ``ssto guide``
run. :func:`held_interval` computes what ``solve_ivp(fun, (t0, t1), y0, method="RK45",
rtol=rtol, atol=atol, first_step=t1 - t0, max_step=t1 - t0, events=events)`` returns when
its one step over the interval is accepted and at most one event occurs in it: the same
numpy operations in the same order (``scipy/integrate/_ivp/rk.py``: the step, the error
norm, the dense output; ``ivp.py``: the events), the event located by
:func:`ssto_cli.numerics.roots.brentq_root` (``scipy.optimize.brentq``'s iterates) with the
tolerances ``solve_ivp`` gives it, so the values are solve_ivp's bit for bit (a test holds
them to it). In every other case it returns None and the caller calls ``solve_ivp``.

The RK45 tableau is scipy's (Dormand and Prince 1980; the dense output of Shampine 1986),
written as ``scipy.integrate.RK45`` writes it, so each constant is the same double; the
compiled Dormand-Prince step of the flight is built from the same arrays.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import NamedTuple

import numpy as np

from ssto_cli.numerics.roots import brentq_root

__all__ = ["HeldInterval", "held_interval"]

C = np.array([0, 1/5, 3/10, 4/5, 8/9, 1])
A = np.array([
    [0, 0, 0, 0, 0],
    [1/5, 0, 0, 0, 0],
    [3/40, 9/40, 0, 0, 0],
    [44/45, -56/15, 32/9, 0, 0],
    [19372/6561, -25360/2187, 64448/6561, -212/729, 0],
    [9017/3168, -355/33, 46732/5247, 49/176, -5103/18656]
])
B = np.array([35/384, 0, 500/1113, 125/192, -2187/6784, 11/84])
E = np.array([-71/57600, 0, 71/16695, -71/1920, 17253/339200, -22/525, 1/40])
P = np.array([
    [1, -8048581381/2820520608, 8663915743/2820520608, -12715105075/11282082432],
    [0, 0, 0, 0],
    [0, 131558114200/32700410799, -68118460800/10900136933, 87487479700/32700410799],
    [0, -1754552775/470086768, 14199869525/1410260304, -10690763975/1880347072],
    [0, 127303824393/49829197408, -318862633887/49829197408, 701980252875 / 199316789632],
    [0, -282668133/205662961, 2019193451/616988883, -1453857185/822651844],
    [0, 40617522/29380423, -110615467/29380423, 69997945/29380423]])
EPS = float(np.finfo(float).eps)

Event = Callable[[float, np.ndarray], float]


class HeldInterval(NamedTuple):
    """What the flight reads of ``solve_ivp``'s result over one interval."""

    t: float
    """The time at the end: the interval's end, or the event's."""
    y: tuple[float, ...]
    """The state there."""
    event: int | None
    """The index of the event that ended the interval, None when none did."""
    nfev: int
    """Right-hand sides evaluated (7)."""


def held_interval(fun: Callable[[float, np.ndarray], np.ndarray], t0: float, t1: float,
                  y0: Sequence[float], rtol: float, atol: np.ndarray,
                  events: Sequence[Event]) -> HeldInterval | None:
    """``solve_ivp``'s result over [t0, t1] in one RK45 step of t1 - t0, or None.

    ``events`` are terminal, each with its ``direction`` attribute, as the flight's. None
    (call ``solve_ivp``) when the step would be rejected, when it would not end at t1 in
    floating point, when more than one event occurs in the interval or when an event's
    root is not found as scipy finds it.
    """
    t0, t1 = float(t0), float(t1)
    y = np.asarray(np.array(y0), dtype=float)

    def f(t: float, yy: np.ndarray) -> np.ndarray:
        return np.asarray(fun(t, yy), dtype=float)

    direction = np.sign(t1 - t0) if t1 != t0 else 1
    h_abs = t1 - t0
    if not h_abs > 0.0:
        return None
    h = h_abs * direction
    t_new = t0 + h
    if direction * (t_new - t1) > 0:
        t_new = t1
    if t_new != t1:  # solve_ivp would take a second step to reach t1
        return None
    h = t_new - t0
    k = np.empty((7, y.size), dtype=y.dtype)
    k[0] = f(t0, y)
    for s, (a, c) in enumerate(zip(A[1:], C[1:], strict=True), start=1):
        dy = np.dot(k[:s].T, a[:s]) * h
        k[s] = f(t0 + c * h, y + dy)
    y_new = y + h * np.dot(k[:-1].T, B)
    k[-1] = f(t0 + h, y_new)
    scale = atol + np.maximum(np.abs(y), np.abs(y_new)) * rtol
    err = np.dot(k.T, E) * h / scale
    if not np.linalg.norm(err) / err.size ** 0.5 < 1:
        return None  # rejected: solve_ivp takes smaller steps
    g = [event(t0, y) for event in events]
    g_new = [event(t_new, y_new) for event in events]
    active = [i for i, event in enumerate(events)
              if _crosses(g[i], g_new[i], getattr(event, "direction", 0))]
    if not active:
        return HeldInterval(float(t_new), tuple(y_new.tolist()), None, 7)
    if len(active) > 1:
        return None
    q = k.T.dot(P)
    step = t_new - t0

    def dense(t: float) -> np.ndarray:
        tt = np.asarray(t)
        x = (tt - t0) / step
        p = np.cumprod(np.tile(x, q.shape[1]))  # order + 1 = 4 powers of x
        out = step * np.dot(q, p)
        out += y
        return out

    event = events[active[0]]
    try:  # solve_ivp's solve_event_equation: brentq with these tolerances
        root = brentq_root(lambda t: event(t, dense(t)), t0, float(t_new), 4 * EPS, 4 * EPS)
    except (ValueError, RuntimeError):  # where scipy's brentq raises too
        return None
    return HeldInterval(float(root), tuple(dense(root).tolist()), active[0], 7)


def _crosses(g: float, g_new: float, direction: float) -> bool:
    """``scipy.integrate._ivp.ivp.find_active_events`` for one event."""
    up = g <= 0 and g_new >= 0
    down = g >= 0 and g_new <= 0
    return bool((up and direction > 0) or (down and direction < 0)
                or ((up or down) and direction == 0))
