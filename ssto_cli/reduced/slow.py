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
            "thrust", "mass_flow", "isp_ab")
"""Rows of the compiled Eq. (21) evaluation, in order."""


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

    Inputs (M, q, V, D_1, D_2, rho, a, L_o, m, eta_ab, eta_r), one value each per point;
    rows :data:`_OUTPUTS`. With :func:`_raw_decks` D_1 and D_2 are the engine decks' raw C_T
    and Isp spline values, turned into T_max_ab and Isp_ab by the engine's own
    ``deck_from_raw`` (on rho and a); otherwise they are T_max_ab and Isp_ab themselves (rho
    and a unused). The model's own expressions (Eq. 2 thrust and flow, the level-flight
    solve, the aerodynamic forces, Eq. 6 loads), compiled once per model: the numpy part of a
    grid is the spline look-ups (atmosphere, engine deck), one call each for the grid.
    """
    key = id(model)
    hit = _COMPILED.get(key)
    if hit is not None and hit[0] is model:
        return hit[1]
    names = ("M", "q", "V", "D_1", "D_2", "rho", "a", "L_o", "m", "eta_ab", "eta_r")
    symbols = [ca.SX.sym(n) for n in names]
    mach, q, v, d_1, d_2, rho, a, need, mass, eta_ab, eta_r = symbols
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
    out = ca.vertcat(j, alpha, axial, normal, reach, lift, drag, thrust, mdot, isp)
    from ssto_cli.reduced.cache import native_directory  # (cache imports this module)

    fn = Vectorized.from_expressions("slow_objective", symbols, [out],
                                     native_directory=native_directory())
    if len(_COMPILED) >= 8:
        _COMPILED.clear()
    _COMPILED[key] = (model, fn)
    return fn


def _deck_values(model: AscentModel, fc: FlightCondition, at: np.ndarray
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


class _Air:
    """The slow states' flight at altitudes ``h``: what does not depend on the throttles.

    The speed V(E, r), the lift of level flight (Eq. 10b), the flight condition and the
    heating (numpy splines, one call for all points), and the engine's deck values of every
    mode (one evaluation; the raw spline values with :func:`_raw_decks`, T_max_ab and Isp_ab
    otherwise, rows (2 x modes, columns)) at the points where the dynamic-pressure and
    heating limits hold
    (both known from the atmosphere alone: elsewhere a point is infeasible whatever the
    engine does), or at every point with ``every_point``. The settings of one slow state
    share it (:class:`_Points` takes rows of it).
    """

    def __init__(self, model: AscentModel, constraints: Constraints, energy: np.ndarray,
                 mass: np.ndarray, h: np.ndarray, every_point: bool = False) -> None:
        r = model.earth_radius + h
        v2 = 2.0 * (energy + model.mu / r)
        real = v2 > 0
        self.h, self.mass = h, mass
        self.v = v = np.sqrt(np.where(real, v2, 1.0))
        # Eq. (10b) on that speed (model.level_flight_lift's arithmetic), 0 where unreal
        self.need = np.where(real, mass * (model.mu / r**2 - v**2 / r), 0.0)
        self.fc = fc = model.flight_condition(v, r)
        self.heating = model.heating_from_density(fc.density, v)
        c = constraints
        ok = real
        if c.dynamic_pressure.enabled:
            ok = ok & (fc.dynamic_pressure <= c.dynamic_pressure.limit)
        if c.heating.enabled:
            ok = ok & (self.heating <= c.heating.limit)
        self.ok = ok
        sel = np.arange(h.size) if every_point else np.flatnonzero(ok)
        self.evaluated = np.zeros(h.size, bool)
        self.evaluated[sel] = True
        self.column = np.zeros(h.size, int)  # a point's column of the deck values
        self.column[sel] = np.arange(sel.size)
        self.modes = len(model.vehicle.engine.modes)
        self.decks = np.zeros((0, 0))
        if sel.size:
            engine = _raw_decks(model)
            self.decks = (np.concatenate(_deck_values(model, fc, sel)) if engine is None
                          else engine.raw_deck_values(fc.mach[sel], fc.altitude[sel]))


class _Points:
    """Points with a throttle setting each: Eq. (21) and its feasibility there.

    The points are rows ``row`` of an :class:`_Air` (all of them when ``row`` is None).

    The compiled :func:`_compiled_objective` is called once for all the points where the air
    was evaluated, whatever searches and settings they belong to. The values at the points
    evaluated do not depend on which others are.
    """

    PAD = 16
    """The compiled call takes a multiple of PAD points (one CasADi map per size)."""

    def __init__(self, model: AscentModel, constraints: Constraints, air: _Air,
                 row: np.ndarray | None, eta_ab: np.ndarray, eta_r: np.ndarray,
                 mode: np.ndarray) -> None:
        n = air.h.size if row is None else row.size
        self.air, self.row = air, row

        def of(values: np.ndarray) -> np.ndarray:
            return values if row is None else values[row]

        table = np.zeros((len(_OUTPUTS), n))
        cols = dict(zip(_OUTPUTS, table, strict=True))
        evaluated = of(air.evaluated)
        sel = np.flatnonzero(evaluated)
        if sel.size:
            at = np.empty(-(-sel.size // self.PAD) * self.PAD, int)  # rows of the air
            at[:sel.size] = sel if row is None else row[sel]
            at[sel.size:] = at[0]  # padding, discarded (the points are independent)
            pick = np.empty(at.size, int)
            pick[:sel.size] = sel
            pick[sel.size:] = sel[0]
            column = air.column[at]
            m = mode[pick]
            fc = air.fc
            rows = _compiled_objective(model)(
                fc.mach[at], fc.dynamic_pressure[at], air.v[at], air.decks[m, column],
                air.decks[air.modes + m, column], fc.density[at], fc.speed_of_sound[at],
                air.need[at], air.mass[at], eta_ab[pick], eta_r[pick])
            table[:, sel] = rows[:, :sel.size]
        c = constraints
        ok = of(air.ok) & evaluated & (cols["reach"] > 0.5) & np.isfinite(
            cols["objective"]) & (cols["mass_flow"] > 0)
        if c.axial_load.enabled:
            ok &= np.abs(cols["axial_load"]) <= c.axial_load.limit
        if c.normal_load.enabled:
            ok &= np.abs(cols["normal_load"]) <= c.normal_load.limit
        self.cols, self.ok = cols, ok

    def flight_at(self, i: int) -> dict[str, float]:
        """The flight at point ``i`` (:attr:`SlowControl.flight`, with the altitude).

        The outputs, then the altitude, speed, Mach number, dynamic pressure and heating.
        """
        air = self.air
        j = i if self.row is None else int(self.row[i])
        flight = {key: float(v[i]) for key, v in self.cols.items()}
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
    p = _Points(model, constraints, air, None, eta_ab * full, eta_r * full,
                np.full(h.shape, int(mode)))
    return p.cols["objective"], p.cols["alpha"], p.ok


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


def _best_on_grids(model: AscentModel, constraints: Constraints, searches: list[_Search]
                   ) -> list[SlowControl | None]:
    """Best altitude of each search: local maxima of its grid, each zoomed twice.

    Each search is the paper's: a coarse grid of ``samples`` altitudes over its bounds, the
    local maxima of the feasible samples (ends included, a limit often binds there), two
    zooms of 41 points around each (to ~0.5 m), the best of them (the first of equals). The
    searches are evaluated together: one call of the compiled Eq. (21) for all coarse grids,
    one per zoom level for all maxima.
    """
    n = len(searches)
    lo = np.array([s.bounds[0] for s in searches])
    hi = np.array([s.bounds[1] for s in searches])
    eta_ab = np.array([s.setting[0] for s in searches])
    eta_r = np.array([s.setting[1] for s in searches])
    mode = np.array([s.setting[2] for s in searches])
    energy = np.array([s.energy for s in searches])
    mass = np.array([s.mass for s in searches])

    # the coarse grids end to end; the settings of one slow state share its grid's air
    states: dict[tuple[float, float, tuple[float, float], int], int] = {}
    for s in searches:
        states.setdefault((s.energy, s.mass, s.bounds, s.samples), len(states))
    keys = list(states)
    sizes = np.array([k[3] for k in keys])
    offset = np.concatenate(([0], np.cumsum(sizes)[:-1]))
    air = _Air(model, constraints, np.repeat([k[0] for k in keys], sizes),
               np.repeat([k[1] for k in keys], sizes),
               np.concatenate([np.linspace(k[2][0], k[2][1], k[3]) for k in keys]))
    state = np.array([states[(s.energy, s.mass, s.bounds, s.samples)] for s in searches])
    counts = sizes[state]
    owner_of = np.repeat(np.arange(n), counts)
    start = np.concatenate(([0], np.cumsum(counts)[:-1]))
    row = np.arange(counts.sum()) - np.repeat(start - offset[state], counts)
    grid = air.h[row]
    first = np.zeros(grid.size, bool)
    first[start] = True
    last = np.zeros(grid.size, bool)
    last[start + counts - 1] = True
    coarse = _Points(model, constraints, air, row, eta_ab[owner_of], eta_r[owner_of],
                     mode[owner_of])
    ok = coarse.ok
    jm = np.where(ok, coarse.cols["objective"], -np.inf)
    # each point against its neighbours (np.roll's values, by slicing: the wrapped ends are
    # first and last anyway)
    before, after = np.empty_like(jm), np.empty_like(jm)
    if jm.size:
        before[0], before[1:] = jm[-1], jm[:-1]
        after[-1], after[:-1] = jm[0], jm[1:]
    left = first | (jm >= before)
    right = last | (jm >= after)
    idx = np.flatnonzero(ok & left & right)  # the maxima, in order of search and altitude
    owner = owner_of[idx]
    a = grid[np.where(first[idx], idx, idx - 1)]
    b = grid[np.where(last[idx], idx, idx + 1)]
    j_best = jm[idx]
    # where each maximum's best point is: the evaluation (0 the coarse grid) and its index
    rounds = [coarse]
    where_round = np.zeros(idx.size, int)
    where_at = idx.copy()
    zooming = np.ones(owner.size, bool)
    for level in range(2):
        rows = np.flatnonzero(zooming)
        if rows.size == 0:
            break
        fine = _linspace_rows(a[rows], b[rows], ZOOM_POINTS)
        o = owner[rows]
        z_owner = np.repeat(o, ZOOM_POINTS)
        zoom_air = _Air(model, constraints, energy[z_owner], mass[z_owner], fine.ravel())
        zoom = _Points(model, constraints, zoom_air, None, eta_ab[z_owner], eta_r[z_owner],
                       mode[z_owner])
        rounds.append(zoom)
        zok = zoom.ok.reshape(fine.shape)
        found = zok.any(axis=1)
        jf = np.where(zok, zoom.cols["objective"].reshape(fine.shape), -np.inf)
        k = np.argmax(jf, axis=1)
        at = (np.arange(rows.size), k)
        better = found & (jf[at] >= j_best[rows])
        j_best[rows[better]] = jf[at][better]
        where_round[rows[better]] = level + 1
        where_at[rows[better]] = (np.arange(rows.size) * ZOOM_POINTS + k)[better]
        width = (b[rows] - a[rows]) / (ZOOM_POINTS - 1)
        a[rows] = np.where(found, np.maximum(fine[at] - width, lo[o]), a[rows])
        b[rows] = np.where(found, np.minimum(fine[at] + width, hi[o]), b[rows])
        zooming[rows[~found]] = False
    out: list[SlowControl | None] = [None] * n
    if owner.size == 0:
        return out
    # the best maximum of each search (the first of equals): owner is sorted
    bounds = np.searchsorted(owner, np.arange(n + 1))
    for i, s in enumerate(searches):
        if bounds[i] == bounds[i + 1]:
            continue
        w = bounds[i] + int(np.argmax(j_best[bounds[i]:bounds[i + 1]]))
        flight = rounds[where_round[w]].flight_at(int(where_at[w]))
        out[i] = SlowControl(flight.pop("altitude"), flight["alpha"], *s.setting,
                             float(j_best[w]), "", flight)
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
            return dataclasses.replace(sc, active=name)
    return sc
