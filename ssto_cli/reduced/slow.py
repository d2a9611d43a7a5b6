"""Zeroth-order minimum-fuel slow control on the slow manifold (paper Eqs. 10, 21, 22).

At a point (E, m) of the reduced-order trajectory the slow control maximizes the energy
gained per unit of propellant,

    J(r, eta_ab, eta_r) = (dE/dt) / (-dm/dt) = V (T cos(alpha) - D) / (m mdot),   (Eq. 21)

over the altitude r and the throttles, in level flight (gamma = 0, Eq. 10a) with the lift of
Eq. (10b). V = V(E, r). The paper aligns thrust with velocity to simplify the presentation and
notes that the general case follows; here the thrust's components are kept, as in Eq. (1):
level flight needs L + T sin(alpha) = m (mu/r^2 - V^2/r), solved for alpha, and the energy
rate is V (T cos(alpha) - D)/m.

Throttle logic (Eq. 22) is bang-bang: the air-breather at full throttle in case (I)
(Isp_ab >= Isp_r), the rocket added only where it raises the effective specific impulse. The
search therefore compares the candidates (mode, eta_r) in {ramjet, scramjet} x {0, 1} at
eta_ab = 1, and (II) eta_ab in {0, 1} with eta_r = 1, and takes the best feasible one.

The altitude search follows the paper: a coarse grid over the permissible altitudes brackets
the local maxima of J, a bounded scalar search refines each, and the best wins. The limits
enter as feasibility on that grid: q and Q bound the altitude from below (at fixed E they
fall with altitude), the load factors are checked at each candidate.
"""

from __future__ import annotations

import hashlib
import pickle
from dataclasses import dataclass, field
from functools import cache
from itertools import accumulate
from pathlib import Path

import casadi as ca
import numpy as np

from ssto_cli.model.case import Constraints
from ssto_cli.model.dynamics import LEVEL_FLIGHT_STEPS, AscentModel
from ssto_cli.model.vehicle.propulsion import propellant_mass_flow, total_thrust
from ssto_cli.numerics.compiled import Vectorized, load_native, native
from ssto_cli.numerics.spline import local_forms
from ssto_cli.results.figures import ACTIVE_FRACTION

__all__ = [
    "SearchRequest", "SlowControl", "infeasible_message", "objective_grid",
    "search_slow_controls", "slow_control", "slow_controls",
]


@dataclass(frozen=True)
class SlowControl:
    """The zeroth-order slow control at one (E, m).

    Attributes
    ----------
    altitude
        r_o - R_E, m.
    alpha
        Angle of attack of level flight there, rad.
    eta_ab, eta_r
        Throttles.
    mode
        Air-breathing mode index.
    objective
        J of Eq. (21): specific energy gained per kg of propellant, J/kg per kg.
    active
        Name of the limit that holds the altitude down ("dynamic_pressure", "heating",
        "axial_load", "normal_load") or "" when none binds.
    flight
        The flight there as the search evaluated it (SI, loads in g0): ``speed``, ``lift``,
        ``drag``, ``thrust``, ``mass_flow``, ``mach``, ``dynamic_pressure``, ``heating``,
        ``axial_load``, ``normal_load``, ``isp_ab``.
    """

    altitude: float
    alpha: float
    eta_ab: float
    eta_r: float
    mode: int
    objective: float
    active: str
    flight: dict[str, float] = field(default_factory=dict, compare=False, repr=False)


_OUTPUTS = ("objective", "alpha", "axial_load", "normal_load", "reach", "lift", "drag",
            "thrust", "mass_flow", "isp_ab", "speed", "mach", "dynamic_pressure", "heating",
            "feasible")
"""Rows of the compiled Eq. (21) evaluation, in order."""

_FEASIBLE = _OUTPUTS.index("feasible")

_INPUTS = ("h", "E", "m", "eta_ab", "eta_r", "mode", "q_on", "q_max", "heating_on",
           "heating_max", "axial_on", "axial_max", "normal_on", "normal_max")
"""Inputs of the compiled Eq. (21) evaluation, in order: the altitude, the slow state, the
throttle setting (the mode as a float), then the limits (:data:`_LIMITS`)."""

_LIMITS = ("dynamic_pressure", "heating", "axial_load", "normal_load")
"""The limits of the compiled evaluation, each as two inputs: 1 or 0 for enabled or not, and
its value."""

_COMPILED: dict[int, tuple[AscentModel, Vectorized]] = {}

_NATIVE_NAME = "slow_eq21"
"""The compiled Eq. (21)'s name, and its library's in the cache (with the model's digest)."""

CHUNK = 8
"""Points of one call of the compiled Eq. (21): its library holds the point function's map of
CHUNK points (:class:`ssto_cli.numerics.compiled.Vectorized`'s ``chunk``), so CasADi's
runtime sets a call up once per CHUNK points, not per point; a call takes a multiple of
CHUNK points (:class:`_Points` pads)."""


def _compiled_objective(model: AscentModel) -> Vectorized:
    """Eq. (21) in level flight at an altitude, a slow state and a throttle setting.

    Inputs :data:`_INPUTS` (h, E, m, eta_ab, eta_r, the mode's index as a float and the
    limits: 1 or 0 for a limit enabled or not, and its value), one value each per point;
    rows :data:`_OUTPUTS`. The model's own expressions, compiled once per model: the speed
    V(E, r) and the lift of level flight (Eq. 10b), the flight condition (the atmosphere's
    splines), the heating (Eq. 7), the engine's T_max_ab and Isp_ab of the mode (its deck
    splines and the arithmetic after them), Eq. 2 thrust and flow, the level-flight solve,
    the aerodynamic forces and the Eq. 6 loads. The splines are written in their SX form
    (:func:`ssto_cli.numerics.spline.local_forms`: the cell's polynomial, the values of the
    numpy evaluation to rounding), so a grid is one C call with no numpy look-up. The last
    row, ``feasible``, is 1 where the speed is real, level flight is reached, J is finite,
    the propellant flow positive and the enabled limits hold, else 0.
    """
    key = id(model)
    hit = _COMPILED.get(key)
    if hit is not None and hit[0] is model:
        return hit[1]
    from ssto_cli.reduced.cache import native_directory  # (cache imports this module)

    directory = native_directory()
    digest = None if directory is None else _model_digest(model)
    loaded = None if digest is None else load_native(_NATIVE_NAME, digest, directory)
    fn = (Vectorized(loaded, chunk=CHUNK) if loaded is not None
          else _built_objective(model, directory, digest))
    if len(_COMPILED) >= 8:
        _COMPILED.clear()
    _COMPILED[key] = (model, fn)
    return fn


def _model_digest(model: AscentModel) -> str | None:
    """What determines the compiled Eq. (21): the package's code, :data:`CHUNK` and the model.

    Its library is named by this digest (:func:`ssto_cli.numerics.compiled.load_native`), so
    a later process loads it without building the expressions and their spline tables (about
    0.35 s of CPU). None when the model cannot be pickled (the library is then named by the
    function's serialized form, built each time).
    """
    from ssto_cli.reduced.cache import code_digest

    try:
        data = pickle.dumps(model, protocol=4)
    except (pickle.PicklingError, TypeError, AttributeError):
        return None
    h = hashlib.sha256(f"{_NATIVE_NAME}\0{CHUNK}\0{code_digest()}".encode())
    h.update(data)
    return h.hexdigest()


def _built_objective(model: AscentModel, directory: Path | None, digest: str | None
                     ) -> Vectorized:
    """The expressions of :func:`_compiled_objective`, compiled into ``directory``.

    One SX function per engine mode (that mode's decks only), joined by a CasADi switch on
    the mode's input (``Function.conditional``), so a point evaluates its own mode's decks
    and not every mode's: the values are those of one function selecting the mode's deck
    values (``if_else``), bit for bit, with a tenth fewer instructions a point. The library
    holds its map of :data:`CHUNK` points.
    """
    symbols = [ca.MX.sym(n) for n in _INPUTS]
    branches = [_mode_function(model, k) for k in range(len(model.vehicle.engine.modes))]
    switch = ca.Function.conditional("slow_modes", branches, branches[-1])
    mode = _INPUTS.index("mode")
    out = switch(symbols[mode], *symbols[:mode], *symbols[mode + 1:])
    point = ca.Function(f"{_NATIVE_NAME}_point", symbols, [out])
    fn = point.map(_NATIVE_NAME, "serial", CHUNK, [], [])
    return Vectorized(native(fn, directory, digest), chunk=CHUNK)


def _mode_function(model: AscentModel, mode: int) -> ca.Function:
    """Eq. (21) of :func:`_compiled_objective` for engine mode ``mode`` (SX).

    Its inputs are :data:`_INPUTS` but the mode, its output the rows :data:`_OUTPUTS`.
    """
    names = [n for n in _INPUTS if n != "mode"]
    symbols = [ca.SX.sym(n) for n in names]
    h, energy, mass, eta_ab, eta_r = symbols[:5]
    limits = symbols[5:]
    engine = model.vehicle.engine
    rocket = model.vehicle.rocket
    aero = model.vehicle.aero
    with local_forms(exact_lookup=True):  # evaluated, never differentiated
        r = model.earth_radius + h
        v2 = 2.0 * (energy + model.mu / r)
        real = v2 > 0
        v = ca.sqrt(ca.if_else(real, v2, 1.0))
        # Eq. (10b) on that speed (model.level_flight_lift's arithmetic), 0 where unreal
        need = ca.if_else(real, mass * (model.mu / r**2 - v**2 / r), 0.0)
        fc = model.flight_condition(v, r)
        heating = model.heating_from_density(fc.density, v)
        t_max = engine.max_thrust(fc.mach, fc.altitude, mode)
        isp = engine.specific_impulse(fc.mach, fc.altitude, mode)
    thrust = total_thrust(eta_ab, t_max, eta_r, rocket.max_thrust)
    mdot = propellant_mass_flow(eta_ab, t_max, isp, eta_r, rocket.max_thrust,
                                rocket.specific_impulse, model.g0)
    alpha = ca.fmin(ca.fmax(model.alpha_for_normal_force(fc, thrust, need, LEVEL_FLIGHT_STEPS),
                            aero.alpha_min), aero.alpha_max)
    lift, drag = model.aerodynamic_forces(fc, alpha)
    j = v * (thrust * ca.cos(alpha) - drag) / (mass * mdot)
    axial, normal = model.load_factors(thrust, lift, drag, alpha, mass)
    reach = ca.fabs(lift + thrust * ca.sin(alpha) - need) <= 1e-3 * ca.fabs(need) + 1.0
    # numpy's isfinite(J): |J| < inf is false for inf and NaN alike
    feasible = ca.logic_and(ca.logic_and(ca.logic_and(real, reach), ca.fabs(j) < ca.inf),
                            mdot > 0)
    for (on, limit), value in zip(zip(limits[::2], limits[1::2], strict=True),
                                  (fc.dynamic_pressure, heating, ca.fabs(axial),
                                   ca.fabs(normal)), strict=True):
        feasible = ca.logic_and(feasible, ca.logic_or(ca.logic_not(on), value <= limit))
    out = ca.vertcat(j, alpha, axial, normal, reach, lift, drag, thrust, mdot, isp, v,
                     fc.mach, fc.dynamic_pressure, heating, feasible)
    return ca.Function(f"slow_mode{mode}", symbols, [ca.cse(out)])


SCREENED_SAMPLES = 32
"""Grids of fewer samples are neither screened (:func:`_screened`) nor kept: the first-order
correction's narrow grids around r_o (13 samples, a new range at every step), whose points
are nearly all evaluated anyway, so that looking their density up in numpy would cost more
than it saves."""


class _Grid:
    """A coarse grid ``numpy.linspace(lowest, highest, samples)`` with what depends on h alone.

    ``h``, mu/r and the density there (the model's atmosphere, numpy), read-only:
    :func:`_screened` uses them. A grid of fewer than :data:`SCREENED_SAMPLES` samples has
    zero for its density: q and Q are then zero, so the screen keeps every point.
    """

    def __init__(self, model: AscentModel, lowest: float, highest: float, samples: int
                 ) -> None:
        self.h = np.linspace(lowest, highest, samples)
        r = model.earth_radius + self.h
        self.mu_r = model.mu / r
        self.density = (model.flight_condition(np.ones_like(r), r).density
                        if samples >= SCREENED_SAMPLES else np.zeros(samples))
        for kept in (self.h, self.mu_r, self.density):
            kept.setflags(write=False)


_GRIDS: dict[tuple[int, float, float, int], tuple[AscentModel, _Grid]] = {}


def _coarse_grid(model: AscentModel, lowest: float, highest: float, samples: int) -> _Grid:
    """The coarse grid (:class:`_Grid`), kept per model when it is screened.

    The states of a march share their altitude range.
    """
    if samples < SCREENED_SAMPLES:
        return _Grid(model, lowest, highest, samples)
    key = (id(model), lowest, highest, samples)
    hit = _GRIDS.get(key)
    if hit is not None and hit[0] is model:
        return hit[1]
    if len(_GRIDS) >= 64:
        _GRIDS.clear()
    grid = _GRIDS[key] = (model, _Grid(model, lowest, highest, samples))
    return grid[1]


SCREEN_MARGIN = 1e-9
"""Relative margin of :func:`_screened`: far above the rounding by which its numpy values and
the compiled function's differ (about 1e-15), so a point it drops is one the compiled function
finds infeasible too."""


def _screened(model: AscentModel, constraints: Constraints, mu_r: np.ndarray,
              density: np.ndarray, energy: np.ndarray) -> np.ndarray | None:
    """The coarse points worth evaluating: q and Q within their limits (numpy), or None (all).

    At fixed E both fall with altitude, from the density alone (q = rho V^2/2 and Eq. 7's
    K sqrt(rho) V^3, V^2 = 2 (E + mu/r)): where either exceeds its limit by more than
    :data:`SCREEN_MARGIN`, the point is infeasible whatever the throttles, so it is left out
    of the compiled evaluation (its J is -inf). ``mu_r``, ``density`` and ``energy`` are
    each point's mu/r, density and E. None also where every point is kept.
    """
    q_on, heat_on = constraints.dynamic_pressure.enabled, constraints.heating.enabled
    if not (q_on or heat_on):
        return None
    v2 = 2.0 * (energy + mu_r)
    keep = np.ones(v2.size, bool)
    if q_on:
        keep &= 0.5 * density * v2 <= constraints.dynamic_pressure.limit * (
            1.0 + SCREEN_MARGIN)
    if heat_on:
        keep &= model.heating_constant * np.sqrt(density) * np.maximum(v2, 0.0) ** 1.5 <= (
            constraints.heating.limit * (1.0 + SCREEN_MARGIN))
    return None if keep.all() else keep.nonzero()[0]


class _Points:
    """Points (an altitude each) of searches: Eq. (21) and its feasibility there.

    Point i is at altitude ``h[i]`` of search ``owner[i]``, whose slow state and setting are
    column ``owner[i]`` of ``searches`` (rows E, m, eta_ab, eta_r, mode). The compiled
    :func:`_compiled_objective` is called once for all of them (or for the points ``at``
    only: the others infeasible), whatever searches they belong to, its inputs written into
    its buffers (:meth:`Vectorized.inputs`); the value at a point does not depend on the
    others. :attr:`objective` is J where the point is feasible, -inf elsewhere; :attr:`ok`
    where it is feasible; :attr:`values` the outputs (:data:`_OUTPUTS`), a column a point
    evaluated.
    """

    PAD = 8
    """With ``pad`` the compiled call takes a multiple of PAD points (one CasADi map per size:
    the coarse grids' screened sizes vary); without, a multiple of the function's ``chunk``
    (the zooms' are multiples of :data:`ZOOM_POINTS`). A multiple of :data:`CHUNK`."""

    def __init__(self, fn: Vectorized, limits: np.ndarray, h: np.ndarray, owner: np.ndarray,
                 searches: np.ndarray, at: np.ndarray | None = None, pad: bool = True
                 ) -> None:
        """``fn`` the model's :func:`_compiled_objective`, ``limits`` :func:`_limits`."""
        self.h, self.at = h, at
        if at is not None:
            h, owner = h[at], owner[at]
        n = h.size
        step = self.PAD if pad or not n else fn.chunk
        size = max(-(-n // step) * step, step)
        x = fn.inputs(size)
        x[0, :n] = h
        x[1:6, :n] = searches[:, owner]
        x[:6, n:] = x[:6, :1] if n else 0.0  # padding (discarded)
        x[6:] = limits
        self.values = values = fn.evaluate(size)[:, :n]
        # a feasible J is finite, so the feasible points are those above -inf
        j = np.where(values[_FEASIBLE] > 0.5, values[0], -np.inf)
        if at is None:
            self.objective = j
        else:
            self.objective = np.full(self.h.size, -np.inf)
            self.objective[at] = j
        self.ok = self.objective > -np.inf

    def column(self, name: str) -> np.ndarray:
        """Output ``name`` of :data:`_OUTPUTS` at every point (0 where not evaluated)."""
        row = self.values[_OUTPUTS.index(name)]
        if self.at is None:
            return row.copy()
        out = np.zeros(self.h.size)
        out[self.at] = row
        return out

    def flight_at(self, i: int) -> dict[str, float]:
        """The flight at point ``i`` (:attr:`SlowControl.flight`, with the altitude)."""
        k = i if self.at is None else int(np.searchsorted(self.at, i))  # its column
        flight = dict(zip(_OUTPUTS[:_FEASIBLE], self.values[:_FEASIBLE, k].tolist(),
                          strict=True))
        flight["altitude"] = float(self.h[i])
        return flight


def _limits(constraints: Constraints) -> np.ndarray:
    """The limits' inputs of the compiled evaluation (:data:`_LIMITS`), a column."""
    out = []
    for name in _LIMITS:
        c = getattr(constraints, name)
        out += [float(c.enabled), float(c.limit)]
    return np.array(out)[:, None]


def objective_grid(
    model: AscentModel,
    constraints: Constraints,
    energy: float,
    mass: float,
    h: np.ndarray,
    eta_ab: float,
    eta_r: float,
    mode: int,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """J of Eq. (21) on altitudes ``h`` for one throttle setting, with feasibility.

    Returns
    -------
    tuple of numpy.ndarray
        J (J/kg per kg of propellant), alpha (rad), and a boolean mask of the altitudes where
        every enabled limit holds, the speed is real and level flight is possible within the
        alpha range.
    """
    h = np.asarray(h, float)
    flat = h.ravel()
    p = _Points(_compiled_objective(model), _limits(constraints), flat, np.zeros(flat.shape, int),
                np.array([[energy], [mass], [eta_ab], [eta_r], [float(mode)]]))
    return (p.column("objective").reshape(h.shape), p.column("alpha").reshape(h.shape),
            p.ok.reshape(h.shape))


def _candidates(n_modes: int) -> list[tuple[float, float, int]]:
    out = []
    for mode in range(n_modes):
        out += [(1.0, 0.0, mode), (1.0, 1.0, mode)]
    out.append((0.0, 1.0, 0))  # rocket alone (case IIa)
    return out


ROCKET_MARGIN = 1.2
"""Eq. (22), case (I): the rocket is added only where the air-breather's effective Isp
((T - D)/T) Isp_ab falls below Isp_r. Rocket settings are searched only where the best
air-breathing solution's effective Isp is under ROCKET_MARGIN x Isp_r (or its Isp_ab under
Isp_r, case II), so the comparison decides near the switch and Eq. (22) elsewhere."""


def _rocket_may_pay(model: AscentModel, sc: SlowControl) -> bool:
    """Whether Eq. (22) may call for the rocket at the best air-breathing control ``sc``."""
    f = sc.flight
    isp_ab, thrust = f["isp_ab"], f["thrust"]
    effective = (thrust - f["drag"]) / thrust * isp_ab if thrust > 0 else 0.0
    isp_r = model.vehicle.rocket.specific_impulse
    return isp_ab < isp_r or effective < ROCKET_MARGIN * isp_r


ZOOM_POINTS = 41
"""Points of each of the two zooms around a local maximum of the coarse grid."""


@cache
def _steps(num: int) -> np.ndarray:
    """``numpy.arange(num, dtype=float)``, read-only."""
    k = np.arange(num, dtype=float)
    k.setflags(write=False)
    return k


def _linspace_rows(a: np.ndarray, b: np.ndarray, num: int) -> np.ndarray:
    """``numpy.linspace(a, b, num, axis=1)`` without its per-call overhead.

    numpy's own arithmetic, so the same values bit for bit: k (b - a)/(num - 1) + a, or
    (k/(num - 1)) (b - a) + a for every row when one row has zero width, the last point b.
    """
    delta = b - a
    step = delta / (num - 1)
    k = _steps(num)
    if (step == 0).any():
        out = (k / (num - 1)) * delta[:, None] + a[:, None]
    else:
        out = k * step[:, None] + a[:, None]
    out[:, -1] = b
    return out


@dataclass(frozen=True)
class _Search:
    """One altitude search: a slow state, its altitude bounds, grid and throttle setting."""

    energy: float
    mass: float
    bounds: tuple[float, float]
    samples: int
    setting: tuple[float, float, int]


def _best_on_grids(model: AscentModel, constraints: Constraints,
                   searches: list[_Search]) -> list[SlowControl | None]:
    """Best altitude of each search: local maxima of its grid, each zoomed twice.

    Each search is the paper's: a coarse grid of ``samples`` altitudes over its bounds, the
    local maxima of the feasible samples (ends included, a limit often binds there), two
    zooms of 41 points around each (to ~0.5 m), the best of them (the first of equals). The
    searches are evaluated together: one call of the compiled Eq. (21) for all coarse grids,
    one per zoom level for all maxima.
    """
    n = len(searches)
    if n == 0:
        return []
    # per search: its slow state and setting (rows E, m, eta_ab, eta_r, mode), its bounds
    par = np.array([(s.energy, s.mass, *s.setting) for s in searches]).T
    lowest = [s.bounds[0] for s in searches]
    highest = [s.bounds[1] for s in searches]
    # the coarse grids end to end
    parts = [_coarse_grid(model, *s.bounds, s.samples) for s in searches]
    if n == 1:
        grid, mu_r, density = parts[0].h, parts[0].mu_r, parts[0].density
    else:
        grid, mu_r, density = (np.concatenate([getattr(g, k) for g in parts])
                               for k in ("h", "mu_r", "density"))
    owner_of = np.arange(n).repeat([s.samples for s in searches])
    fn, limits = _compiled_objective(model), _limits(constraints)
    coarse = _Points(fn, limits, grid, owner_of, par,
                     _screened(model, constraints, mu_r, density, par[0][owner_of]))
    ok = coarse.ok
    jm = coarse.objective
    # each point against its neighbours within its search (the ends are maxima on that side)
    start = list(accumulate((s.samples for s in searches), initial=0))
    first, last = np.zeros(jm.size, bool), np.zeros(jm.size, bool)
    first[start[:-1]] = True
    last[[k - 1 for k in start[1:]]] = True
    left, right = first.copy(), last.copy()
    left[1:] |= jm[1:] >= jm[:-1]
    right[:-1] |= jm[:-1] >= jm[1:]
    idx = (ok & left & right).nonzero()[0]  # the maxima, in order of search and altitude
    # per maximum (Python floats: a search has a few): its search, bracket, best J and where
    # that is (the evaluation, 0 the coarse grid, and its index there)
    owner = owner_of[idx].tolist()
    a = grid[idx - 1 + first[idx]].tolist()  # the neighbours, or the point itself at an end
    b = grid[idx + 1 - last[idx]].tolist()
    j_best = jm[idx].tolist()
    best_at = [(0, i) for i in idx.tolist()]
    rounds = [coarse]
    rows = list(range(len(owner)))  # the maxima still zoomed
    for level in range(2):
        if not rows:
            break
        fine = _linspace_rows(np.array([a[r] for r in rows]), np.array([b[r] for r in rows]),
                              ZOOM_POINTS)
        z_owner = np.array([owner[r] for r in rows]).repeat(ZOOM_POINTS)
        zoom = _Points(fn, limits, fine.ravel(), z_owner, par, pad=False)
        rounds.append(zoom)
        # each bracket's best point (the first of equals), -inf where none is feasible
        at = np.arange(len(rows)) * ZOOM_POINTS + zoom.objective.reshape(fine.shape).argmax(1)
        jk, fk = zoom.objective[at].tolist(), zoom.h[at].tolist()
        kept = []
        for i, r in enumerate(rows):
            if jk[i] == -np.inf:
                continue  # nothing feasible in the bracket: the maximum stays as it is
            if jk[i] >= j_best[r]:
                j_best[r], best_at[r] = jk[i], (level + 1, int(at[i]))
            width = (b[r] - a[r]) / (ZOOM_POINTS - 1)
            a[r] = max(fk[i] - width, lowest[owner[r]])
            b[r] = min(fk[i] + width, highest[owner[r]])
            kept.append(r)
        rows = kept
    # the best maximum of each search (the first of equals)
    best: dict[int, int] = {}
    for r, i in enumerate(owner):
        if i not in best or j_best[r] > j_best[best[i]]:
            best[i] = r
    out: list[SlowControl | None] = [None] * n
    for i, r in best.items():
        level, at_best = best_at[r]
        flight = rounds[level].flight_at(at_best)
        out[i] = SlowControl(flight.pop("altitude"), flight["alpha"], *searches[i].setting,
                             j_best[r], "", flight)
    return out


def _search_range(model: AscentModel, energy: float, altitude_range: tuple[float, float]
                  ) -> tuple[float, float]:
    """The altitudes to search at E: the highest capped where V(E, r) would vanish."""
    lo, hi = altitude_range
    r_top = -model.mu / energy if energy < 0 else np.inf
    return lo, min(hi, r_top - model.earth_radius - 1.0)


def slow_control(
    model: AscentModel,
    constraints: Constraints,
    energy: float,
    mass: float,
    altitude_range: tuple[float, float],
    samples: int = 120,
    candidates: list[tuple[float, float, int]] | None = None,
) -> SlowControl:
    """Maximize Eq. (21) at (E, m): coarse altitude grid, local refinement, best of all.

    Parameters
    ----------
    model
        Equations of motion and vehicle.
    constraints
        The case's limits.
    energy, mass
        The slow state (J/kg, kg).
    altitude_range
        (lowest, highest) altitude to search, m; the highest is also capped where V(E, r)
        would vanish (r = -mu/E).
    samples
        Points of the coarse grid.
    candidates
        (eta_ab, eta_r, mode) settings to compare; default: all of Eq. (22)'s.

    Raises
    ------
    ValueError
        When no altitude and throttle setting is feasible at (E, m).
    """
    return slow_controls(model, constraints, [(energy, mass)], altitude_range, samples,
                         candidates)[0]


def slow_controls(
    model: AscentModel,
    constraints: Constraints,
    states: list[tuple[float, float]],
    altitude_range: tuple[float, float],
    samples: int = 120,
    candidates: list[tuple[float, float, int]] | None = None,
) -> list[SlowControl]:
    """:func:`slow_control` at several slow states (E, m), the searches evaluated together.

    Raises
    ------
    ValueError
        When no altitude and throttle setting is feasible at one of the states.
    """
    found = search_slow_controls(model, constraints, [
        SearchRequest(e, m, altitude_range, samples, candidates) for e, m in states])
    for (energy, mass), sc in zip(states, found, strict=True):
        if sc is None:
            raise ValueError(infeasible_message(energy, mass))
    return [sc for sc in found if sc is not None]


def infeasible_message(energy: float, mass: float) -> str:
    """What a search with no feasible altitude and setting says."""
    return f"no feasible level flight at E = {energy:.6g} J/kg, m = {mass:.6g} kg"


@dataclass(frozen=True)
class SearchRequest:
    """The arguments of one :func:`slow_control` search."""

    energy: float
    mass: float
    altitude_range: tuple[float, float]
    samples: int = 120
    candidates: list[tuple[float, float, int]] | None = None


@cache
def _plan(candidates: tuple[tuple[float, float, int], ...], rocket_later: bool
          ) -> tuple[list[tuple[float, float, int]], list[tuple[float, float, int]]]:
    """The settings searched first and those searched after (:func:`search_slow_controls`).

    The candidates in order of eta_r, then of eta_ab downwards; with ``rocket_later`` the
    settings without the rocket first and the others after, else all of them first.
    """
    settings = sorted(candidates, key=lambda c: (c[1], -c[0]))
    first = [c for c in settings if not rocket_later or c[1] == 0]
    return first, [c for c in settings if c not in first]


def search_slow_controls(model: AscentModel, constraints: Constraints,
                         requests: list[SearchRequest]) -> list[SlowControl | None]:
    """:func:`slow_control` for each request (None where nothing is feasible), together.

    The air-breathing settings of all requests are searched in one batch, then the rocket's
    settings in a second batch for the requests where Eq. (22) may call for the rocket; each
    request's result is the one :func:`slow_control` gives for it alone.
    """
    n_modes = len(model.vehicle.engine.modes)
    # the air-breather alone first; rocket settings only where Eq. (22) may call for them
    plans = []
    for q in requests:
        first, then = (_plan(tuple(map(tuple, q.candidates)), False) if q.candidates is not None
                       else _plan(tuple(_candidates(n_modes)), True))
        plans.append((first, then, _search_range(model, q.energy, q.altitude_range)))

    def run(tasks: list[tuple[int, tuple[float, float, int]]]) -> list[SlowControl | None]:
        return _best_on_grids(model, constraints, [
            _Search(requests[i].energy, requests[i].mass, plans[i][2], requests[i].samples, c)
            for i, c in tasks])

    best: list[SlowControl | None] = [None] * len(requests)

    def keep(tasks: list, found: list) -> None:
        for (i, _), sc in zip(tasks, found, strict=True):
            if sc is not None and (best[i] is None or sc.objective > best[i].objective):
                best[i] = sc

    tasks = [(i, c) for i, plan in enumerate(plans) for c in plan[0]]
    keep(tasks, run(tasks))
    tasks = [(i, c) for i, plan in enumerate(plans) for c in plan[1]
             if (b := best[i]) is None or _rocket_may_pay(model, b)]
    if tasks:
        keep(tasks, run(tasks))
    return [None if b is None else _with_active(constraints, b) for b in best]


def _with_active(constraints: Constraints, sc: SlowControl) -> SlowControl:
    """Name the limit that is active (within 0.5 %) at the slow control's altitude."""
    f = sc.flight
    values = {
        "dynamic_pressure": f["dynamic_pressure"],
        "heating": f["heating"],
        "axial_load": abs(f["axial_load"]),
        "normal_load": abs(f["normal_load"]),
    }
    for name, value in values.items():
        c = getattr(constraints, name)
        if c.enabled and value >= ACTIVE_FRACTION * c.limit:
            return SlowControl(sc.altitude, sc.alpha, sc.eta_ab, sc.eta_r, sc.mode,
                               sc.objective, name, sc.flight)
    return sc
