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

import dataclasses
from dataclasses import dataclass, field
from itertools import accumulate
from typing import Any

import casadi as ca
import numpy as np

from ssto_cli.model.case import Constraints
from ssto_cli.model.dynamics import LEVEL_FLIGHT_STEPS, AscentModel, FlightCondition
from ssto_cli.model.vehicle.propulsion import propellant_mass_flow, total_thrust
from ssto_cli.numerics.compiled import Vectorized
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
            "thrust", "mass_flow", "isp_ab", "feasible")
"""Rows of the compiled Eq. (21) evaluation, in order."""

_FEASIBLE = _OUTPUTS.index("feasible")

_INPUTS = ("M", "q", "V", "rho", "a", "L_o", "m", "D_1", "D_2", "eta_ab", "eta_r",
           "axial_on", "axial_max", "normal_on", "normal_max")
"""Inputs of the compiled Eq. (21) evaluation, in order: the first seven are the air's
(:attr:`_Air.table`), then the decks' two values, the throttles and the load limits."""


def _raw_decks(model: AscentModel) -> Any:
    """The engine when the compiled Eq. (21) takes its decks' raw spline values, else None.

    So for an engine with ``raw_deck_values`` and ``deck_from_raw`` (the
    :class:`TabulatedEngine`) that flies in the model's atmosphere: the arithmetic from the
    splines to T_max_ab and Isp_ab is then compiled with Eq. (21), the same operations.
    """
    engine = model.vehicle.engine
    cls = type(engine)  # on the class: not through a wrapper that delegates (a dispersion)
    raw = (hasattr(cls, "raw_deck_values") and hasattr(cls, "deck_from_raw")
           and getattr(engine, "atmosphere", None) is model.atmosphere)
    return engine if raw else None

_COMPILED: dict[int, tuple[AscentModel, Vectorized]] = {}


def _compiled_objective(model: AscentModel) -> Vectorized:
    """Eq. (21) at level flight from a flight condition and the engine's deck values.

    Inputs :data:`_INPUTS` (M, q, V, rho, a, L_o, m, D_1, D_2, eta_ab, eta_r and the load
    limits: 1 or 0 for a limit enabled or not, and its value), one value each per point;
    rows :data:`_OUTPUTS`. With :func:`_raw_decks` D_1 and D_2 are the engine decks' raw C_T
    and Isp spline values, turned into T_max_ab and Isp_ab by the engine's own
    ``deck_from_raw`` (on rho and a); otherwise they are T_max_ab and Isp_ab themselves (rho
    and a unused). The model's own expressions (Eq. 2 thrust and flow, the level-flight
    solve, the aerodynamic forces, Eq. 6 loads), compiled once per model: the numpy part of a
    grid is the spline look-ups (atmosphere, engine deck), one call each for the grid. The
    last row, ``feasible``, is 1 where level flight is reached, J is finite, the propellant
    flow positive and the enabled load limits hold (the q and heating limits are the
    air's, :class:`_Air`), else 0.
    """
    key = id(model)
    hit = _COMPILED.get(key)
    if hit is not None and hit[0] is model:
        return hit[1]
    symbols = [ca.SX.sym(n) for n in _INPUTS]
    (mach, q, v, rho, a, need, mass, d_1, d_2, eta_ab, eta_r,
     axial_on, axial_max, normal_on, normal_max) = symbols
    engine = _raw_decks(model)
    t_max, isp = (d_1, d_2) if engine is None else engine.deck_from_raw(d_1, d_2, mach, rho, a)
    rocket = model.vehicle.rocket
    aero = model.vehicle.aero
    fc = FlightCondition(0.0, 0.0, 0.0, mach, q)  # the forces need M and q only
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
    feasible = ca.logic_and(ca.logic_and(reach, ca.fabs(j) < ca.inf), mdot > 0)
    feasible = ca.logic_and(feasible, ca.logic_or(ca.logic_not(axial_on),
                                                  ca.fabs(axial) <= axial_max))
    feasible = ca.logic_and(feasible, ca.logic_or(ca.logic_not(normal_on),
                                                  ca.fabs(normal) <= normal_max))
    out = ca.vertcat(j, alpha, axial, normal, reach, lift, drag, thrust, mdot, isp, feasible)
    from ssto_cli.reduced.cache import native_directory  # (cache imports this module)

    fn = Vectorized.from_expressions("slow_objective", symbols, [out],
                                     native_directory=native_directory())
    if len(_COMPILED) >= 8:
        _COMPILED.clear()
    _COMPILED[key] = (model, fn)
    return fn


def _deck_values(model: AscentModel, fc: FlightCondition, at: np.ndarray | slice
                 ) -> tuple[np.ndarray, np.ndarray]:
    """T_max_ab and Isp_ab of every engine mode at the points ``at``: arrays (modes, points).

    A :class:`TabulatedEngine` gives them in one evaluation (``deck_values``), on the flight
    condition's density and speed of sound when it flies in the model's atmosphere; any
    other engine mode by mode.
    """
    engine = model.vehicle.engine
    mach, h = fc.mach[at], fc.altitude[at]
    deck_values = getattr(engine, "deck_values", None)
    if deck_values is None:
        modes = range(len(engine.modes))
        return (np.stack([engine.max_thrust(mach, h, k) for k in modes]),
                np.stack([engine.specific_impulse(mach, h, k) for k in modes]))
    same_air = getattr(engine, "atmosphere", None) is model.atmosphere
    air = (fc.density[at], fc.speed_of_sound[at]) if same_air else ()
    return deck_values(mach, h, *air)


class _Grid:
    """Altitudes ``h`` with what does not depend on the slow state.

    r = R_E + h, mu/r, mu/r^2, and the atmosphere there (the flight condition's altitude
    r - R_E, density and speed of sound, as :meth:`AscentModel.flight_condition` looks them
    up).
    """

    def __init__(self, model: AscentModel, h: np.ndarray) -> None:
        self.h = h
        self.r = r = model.earth_radius + h
        self.mu_r = model.mu / r
        self.mu_r2 = model.mu / r**2
        fc = model.flight_condition(np.ones_like(r), r)
        self.altitude, self.density, self.speed_of_sound = (fc.altitude, fc.density,
                                                            fc.speed_of_sound)
        for kept in (h, self.r, self.mu_r, self.mu_r2, *fc[:3]):
            kept.setflags(write=False)  # shared by the searches that use the grid


_GRIDS: dict[tuple[int, tuple[tuple[float, float, int], ...]], tuple[AscentModel, _Grid]] = {}


def _coarse_grid(model: AscentModel, grids: tuple[tuple[float, float, int], ...]) -> _Grid:
    """The coarse grids ``(lowest, highest, samples)`` end to end, kept per model.

    Each is ``numpy.linspace(lowest, highest, samples)``. The slow states of a march share
    their altitude range, so their grids' atmosphere is looked up once.
    """
    key = (id(model), grids)
    hit = _GRIDS.get(key)
    if hit is not None and hit[0] is model:
        return hit[1]
    h = np.concatenate([np.linspace(lo, hi, n) for lo, hi, n in grids])
    if len(_GRIDS) >= 64:
        _GRIDS.clear()
    grid = _GRIDS[key] = (model, _Grid(model, h))
    return grid[1]


class _Air:
    """The slow states' flight at altitudes ``h``: what does not depend on the throttles.

    The speed V(E, r), the lift of level flight (Eq. 10b), the flight condition and the
    heating (numpy splines, one call for all points), and the engine's deck values of every
    mode (one evaluation; the raw spline values with :func:`_raw_decks`, T_max_ab and Isp_ab
    otherwise; rows 2 x modes, a column a point, zero where not evaluated) at the points
    where the dynamic-pressure and heating limits hold (both known from the atmosphere
    alone: elsewhere a point is infeasible whatever the engine does), or at every point with
    ``every_point``. :attr:`columns` are the first seven inputs of the compiled Eq. (21)
    (:data:`_INPUTS`) at every point. The settings of one slow state share it
    (:class:`_Points` takes columns of it). ``grid`` is the altitudes' :class:`_Grid` when
    it is kept (the coarse grids), else it is made here.
    """

    def __init__(self, model: AscentModel, constraints: Constraints, energy: np.ndarray,
                 mass: np.ndarray, h: np.ndarray, every_point: bool = False,
                 grid: _Grid | None = None) -> None:
        if grid is None:
            r = model.earth_radius + h
            mu_r, mu_r2 = model.mu / r, model.mu / r**2
        else:
            r, mu_r, mu_r2 = grid.r, grid.mu_r, grid.mu_r2
        v2 = 2.0 * (energy + mu_r)
        real = v2 > 0
        self.h = h
        self.v = v = np.sqrt(np.where(real, v2, 1.0))
        # Eq. (10b) on that speed (model.level_flight_lift's arithmetic), 0 where unreal
        need = np.where(real, mass * (mu_r2 - v**2 / r), 0.0)
        if grid is None:
            self.fc = fc = model.flight_condition(v, r)
        else:  # model.flight_condition's Mach number and dynamic pressure, on the grid's air
            rho, a = grid.density, grid.speed_of_sound
            self.fc = fc = FlightCondition(grid.altitude, rho, a, v / a, 0.5 * rho * v**2)
        self.heating = model.heating_from_density(fc.density, v)
        self.columns = (fc.mach, fc.dynamic_pressure, v, fc.density, fc.speed_of_sound, need,
                        mass)
        c = constraints
        ok = real
        if c.dynamic_pressure.enabled:
            ok = ok & (fc.dynamic_pressure <= c.dynamic_pressure.limit)
        if c.heating.enabled:
            ok = ok & (self.heating <= c.heating.limit)
        self.ok = ok
        self.every_point = every_point
        self.modes = len(model.vehicle.engine.modes)
        engine = _raw_decks(model)
        if every_point or ok.all():
            self.decks = (np.concatenate(_deck_values(model, fc, slice(None))) if engine is None
                          else engine.raw_deck_values(fc.mach, fc.altitude))
            return
        self.decks = np.zeros((2 * self.modes, h.size))
        sel = ok.nonzero()[0]
        if sel.size:
            self.decks[:, sel] = (np.concatenate(_deck_values(model, fc, sel)) if engine is None
                                  else engine.raw_deck_values(fc.mach[sel], fc.altitude[sel]))


class _Points:
    """Points with a throttle setting each: Eq. (21) and its feasibility there.

    The points are columns ``row`` of an :class:`_Air` (all of them when ``row`` is None),
    point i with the setting ``(eta_ab, eta_r, mode)[owner[i]]``.

    The compiled :func:`_compiled_objective` is called once for all the points where the air
    was evaluated, whatever searches and settings they belong to; its inputs written into
    its buffers (:meth:`Vectorized.inputs`). The values at the points evaluated do not
    depend on which others are. :attr:`objective` is J where the point is feasible, -inf
    elsewhere; :attr:`ok` where it is feasible; :attr:`values` the outputs
    (:data:`_OUTPUTS`) at the points evaluated, :attr:`evaluated` (in order).
    """

    PAD = 16
    """The compiled call takes a multiple of PAD points (one CasADi map per size)."""

    def __init__(self, model: AscentModel, constraints: Constraints, air: _Air,
                 row: np.ndarray | None, owner: np.ndarray, eta_ab: np.ndarray,
                 eta_r: np.ndarray, mode: np.ndarray) -> None:
        n = air.h.size if row is None else row.size
        self.air, self.row = air, row
        air_ok = air.ok if row is None else air.ok[row]
        sel = np.arange(n) if air.every_point else air_ok.nonzero()[0]  # the points evaluated
        self.evaluated = sel
        self.objective = np.full(n, -np.inf)
        if sel.size:
            size = -(-sel.size // self.PAD) * self.PAD
            pick = np.empty(size, int)  # the points evaluated, then padding (discarded)
            pick[:sel.size] = sel
            pick[sel.size:] = sel[0]
            at = pick if row is None else row[pick]  # their columns of the air
            fn = _compiled_objective(model)
            x = fn.inputs(size)
            for i, column in enumerate(air.columns):
                x[i] = column[at]
            o = owner[pick]
            deck = mode[o] * air.h.size + at  # the mode's C_T (or T_max_ab) in air.decks
            decks = air.decks.ravel()
            x[7] = decks[deck]
            x[8] = decks[deck + air.modes * air.h.size]
            x[9] = eta_ab[o]
            x[10] = eta_r[o]
            c = constraints
            x[11] = float(c.axial_load.enabled)
            x[12] = c.axial_load.limit
            x[13] = float(c.normal_load.enabled)
            x[14] = c.normal_load.limit
            self.values = values = fn.evaluate(size)[:, :sel.size]
            # a feasible J is finite, so the feasible points are those above -inf
            self.objective[sel] = np.where(values[_FEASIBLE] > 0.5, values[0], -np.inf)
        self.ok = self.objective > -np.inf
        if air.every_point:
            self.ok &= air_ok

    def column(self, name: str) -> np.ndarray:
        """Output ``name`` of :data:`_OUTPUTS` at every point (0 where not evaluated)."""
        out = np.zeros(self.objective.size)
        if self.evaluated.size:
            out[self.evaluated] = self.values[_OUTPUTS.index(name)]
        return out

    def flight_at(self, i: int) -> dict[str, float]:
        """The flight at point ``i`` (:attr:`SlowControl.flight`, with the altitude).

        The outputs, then the altitude, speed, Mach number, dynamic pressure and heating.
        """
        air = self.air
        j = i if self.row is None else int(self.row[i])
        at = int(np.searchsorted(self.evaluated, i))  # its column of the values
        flight = {key: float(v) for key, v in zip(_OUTPUTS[:_FEASIBLE],
                                                   self.values[:_FEASIBLE, at], strict=True)}
        flight.update(altitude=float(air.h[j]), speed=float(air.v[j]),
                      mach=float(air.fc.mach[j]),
                      dynamic_pressure=float(air.fc.dynamic_pressure[j]),
                      heating=float(air.heating[j]))
        return flight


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
    full = np.ones_like(h)
    air = _Air(model, constraints, energy * full, mass * full, h, every_point=True)
    p = _Points(model, constraints, air, None, np.zeros(h.shape, int), np.array([eta_ab]),
                np.array([eta_r]), np.array([int(mode)]))
    return p.column("objective"), p.column("alpha"), p.ok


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


def _linspace_rows(a: np.ndarray, b: np.ndarray, num: int) -> np.ndarray:
    """``numpy.linspace(a, b, num, axis=1)`` without its per-call overhead.

    numpy's own arithmetic, so the same values bit for bit: k (b - a)/(num - 1) + a, or
    (k/(num - 1)) (b - a) + a for every row when one row has zero width, the last point b.
    """
    delta = b - a
    step = delta / (num - 1)
    k = np.arange(num, dtype=float)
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


def _best_on_grids(model: AscentModel, constraints: Constraints, searches: list[_Search],
                   airs: dict[tuple, _Air] | None = None) -> list[SlowControl | None]:
    """Best altitude of each search: local maxima of its grid, each zoomed twice.

    Each search is the paper's: a coarse grid of ``samples`` altitudes over its bounds, the
    local maxima of the feasible samples (ends included, a limit often binds there), two
    zooms of 41 points around each (to ~0.5 m), the best of them (the first of equals). The
    searches are evaluated together: one call of the compiled Eq. (21) for all coarse grids,
    one per zoom level for all maxima. ``airs`` keeps the coarse grids' air by their slow
    states, for a later call on the same states (the rocket's settings after the
    air-breather's).
    """
    n = len(searches)
    if n == 0:
        return []
    # per search: its bounds, throttles, mode and slow state (columns of one array)
    par = np.array([(*s.bounds, *s.setting, s.energy, s.mass) for s in searches])
    lo, hi, eta_ab, eta_r, _, energy, mass = par.T
    mode = par[:, 4].astype(int)

    # the coarse grids end to end; the settings of one slow state share its grid's air
    states: dict[tuple[float, float, tuple[float, float], int], int] = {}
    state = [states.setdefault((s.energy, s.mass, s.bounds, s.samples), len(states))
             for s in searches]
    keys = list(states)
    sizes = [k[3] for k in keys]
    air_key = tuple(keys)
    air = None if airs is None else airs.get(air_key)
    if air is None:
        grid_of = _coarse_grid(model, tuple((*k[2], k[3]) for k in keys))
        air = _Air(model, constraints, np.array([k[0] for k in keys]).repeat(sizes),
                   np.array([k[1] for k in keys]).repeat(sizes), grid_of.h, grid=grid_of)
        if airs is not None:
            airs[air_key] = air
    # the rows of the searches' grids in the air, each search's first and last
    offset = list(accumulate(sizes, initial=0))
    counts = [sizes[i] for i in state]
    start = list(accumulate(counts, initial=0))
    every = np.arange(offset[-1])
    row = np.concatenate([every[offset[i]:offset[i + 1]] for i in state]) if n > 1 else every
    grid = air.h[row]
    owner_of = np.arange(n).repeat(counts)
    coarse = _Points(model, constraints, air, row, owner_of, eta_ab, eta_r, mode)
    ok = coarse.ok
    jm = coarse.objective
    # each point against its neighbours within its search (the ends are maxima on that side)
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
    lowest, highest = lo.tolist(), hi.tolist()
    rounds = [coarse]
    rows = list(range(len(owner)))  # the maxima still zoomed
    for level in range(2):
        if not rows:
            break
        fine = _linspace_rows(np.array([a[r] for r in rows]), np.array([b[r] for r in rows]),
                              ZOOM_POINTS)
        z_owner = np.array([owner[r] for r in rows]).repeat(ZOOM_POINTS)
        zoom_air = _Air(model, constraints, energy[z_owner], mass[z_owner], fine.ravel())
        zoom = _Points(model, constraints, zoom_air, None, z_owner, eta_ab, eta_r, mode)
        rounds.append(zoom)
        # each bracket's best point (the first of equals), -inf where none is feasible
        at = np.arange(len(rows)) * ZOOM_POINTS + zoom.objective.reshape(fine.shape).argmax(1)
        jk, fk = zoom.objective[at].tolist(), fine.ravel()[at].tolist()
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
        settings = sorted(q.candidates if q.candidates is not None else _candidates(n_modes),
                          key=lambda c: (c[1], -c[0]))
        first = [c for c in settings if q.candidates is not None or c[1] == 0]
        plans.append((first, [c for c in settings if c not in first],
                      _search_range(model, q.energy, q.altitude_range)))

    airs: dict[tuple, _Air] = {}  # the coarse grids' air, shared by the two batches

    def run(tasks: list[tuple[int, tuple[float, float, int]]]) -> list[SlowControl | None]:
        return _best_on_grids(model, constraints, [
            _Search(requests[i].energy, requests[i].mass, plans[i][2], requests[i].samples, c)
            for i, c in tasks], airs)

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
            return dataclasses.replace(sc, active=name)
    return sc
