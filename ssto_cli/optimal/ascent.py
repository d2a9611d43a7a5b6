"""The full-order minimum-fuel ascent (paper Eqs. 1-7) as an optimal-control problem.

From the case's initial state (paper: M 3 on q = 2000 lbf/ft^2, W = 280,000 lbf, gamma = 0)
to the edge of the sensible atmosphere (354,000 ft) on the insertion condition Eq. (3),
maximizing the mass put into the circular orbit, Eq. (4). Path constraints: dynamic pressure
(5), axial and normal load (6a, 6b), stagnation-point heating (7), each on or off per case.

Formulation choices (also in docs/models.md):

- **States** (V, gamma, h, m) with h = r - R_E the altitude: scaling r itself would leave the
  altitude variations at 1e-3 of the variable.
- **Controls** alpha in the case's limits, air-breathing throttle eta_ab and rocket throttle
  eta_r in [0, 1].
- **The air-breathing mode** is handled by phases: a ramjet phase followed by a scramjet
  phase, each with its own engine model, linked by continuity of the state; the switch time
  is free, so the optimizer places the single ramjet-to-scramjet switch (the paper's OTIS
  trajectories have one). A phase may shrink to its minimum duration (1 s) if its mode does
  not pay. The rocket throttle is free in both phases.
- **A monotonic climb**: gamma >= 0 throughout (or from the initial gamma, if negative).
  Without it the problem admits trajectories that touch the edge of the atmosphere, fall
  back under it and return (the state bound h <= h_edge is then active at an interior
  point), with impulsive rocket burns near the edge that no mesh resolves: they exploit a
  vehicle that is in effect already outside the sensible atmosphere, where the paper's
  problem ends at the first crossing of the edge (Eq. 3).
- **Scaling**: every state, control, constraint and the objective carry a nominal scale
  derived from the case (initial speed and mass, the limits themselves).
- **Initial guess**: built automatically by marching along the dynamic-pressure boundary at
  full throttle (the shape of the paper's q-only optimum), then a straight climb to the
  insertion altitude; no guess files.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from ssto_cli import ocp
from ssto_cli.model import orbit
from ssto_cli.model.case import Case
from ssto_cli.model.dynamics import AscentModel
from ssto_cli.numerics.roots import brentq_root
from ssto_cli.numerics.spline import local_forms
from ssto_cli.results.figures import ConstraintArc, active_flags, constraint_arcs

__all__ = [
    "AscentProblem",
    "ConstraintArc",
    "active_flags",
    "build_ascent",
    "constraint_arcs",
    "guess_with_climb",
    "initial_guess",
    "q_boundary_march",
    "trajectory_arrays",
]

CONTROL_SMOOTHING = 1e-4
"""Weight of the control-difference regularization of :class:`ssto_cli.ocp.Phase`. On the
scaled objective (mass in orbit / (0.1 m0)) a jump of alpha by 2 deg between neighbouring
control points costs about 0.6 kg; a smooth control on a converged mesh costs well under 1 kg
in all. Without it the optimum chatters between alpha = 0 and 2 deg on the q and 1 g arcs."""

STATE_NAMES = ("speed", "flight_path_angle", "altitude", "mass")

CLIMB_GUESS_DEG = 1.0
"""Default flight-path angle of the initial guess's terminal climb, deg."""

TERMINAL_GUESSES: tuple[tuple[float, bool], ...] = ((1.0, False), (2.5, False), (6.0, True))
"""(climb angle in deg, rocket on) of the initial guesses tried on the first mesh. The
terminal climb has several local optima (a powered climb; a zoom on air-breathing momentum
with a coast under the edge and a late burn): on the paper's cases each of these guesses
alone lands, for one case or another, on an optimum up to 1.3 % worse in mass in orbit than
the best of the three."""

TIME_PENALTY = 0.01
"""kg/s added to the objective per second of flight. Without it the problem has a flat
direction: after a zoom climb the vehicle can coast for hundreds of seconds just under the edge
of the atmosphere (where drag is nil) at no cost in Eq. (4), which slows IPOPT and inflates the
mesh. 0.01 kg/s costs about 10 kg (0.02 % of the mass in orbit) over a 1000 s ascent."""
CONTROL_NAMES = ("alpha", "eta_ab", "eta_r")


@dataclass(frozen=True)
class AscentProblem:
    """The ascent posed for :func:`ssto_cli.ocp.solve`.

    Attributes
    ----------
    problem
        The optimal-control statement (one phase per air-breathing mode).
    modes
        Engine mode index of each phase.
    model
        The equations of motion used.
    case
        The case it was built from.
    """

    problem: ocp.Problem
    modes: tuple[int, ...]
    model: AscentModel
    case: Case


def _spline_sx(fn: Callable[..., Any]) -> Callable[..., Any]:
    """``fn`` with the model's splines in their SX form (``numerics.spline.local_forms``).

    The point functions' derivatives, most of IPOPT's time, then have no ``bspline`` call
    nodes to differentiate, only one table look-up per table and point.
    """

    @functools.wraps(fn)
    def wrapped(*args: Any) -> Any:
        with local_forms():
            return fn(*args)

    return wrapped


def _constraint_functions(model: AscentModel, mode: int):
    """Path-constraint quantities as functions of (x, u) in the ascent's state order."""
    re = model.earth_radius

    def unpack(x, u):
        v, gam, h, m = x[0], x[1], x[2], x[3]
        alpha, eta_ab, eta_r = u[0], u[1], u[2]
        return v, gam, re + h, m, alpha, eta_ab, eta_r

    @_spline_sx
    def q(x, u):
        v, _, r, *_ = unpack(x, u)
        return model.flight_condition(v, r).dynamic_pressure

    @_spline_sx
    def loads(x, u):
        v, _, r, m, alpha, eta_ab, eta_r = unpack(x, u)
        f = model.forces(v, r, alpha, eta_ab, eta_r, mode)
        return model.load_factors(f.thrust, f.lift, f.drag, alpha, m)

    @_spline_sx
    def heating(x, u):
        v, _, r, *_ = unpack(x, u)
        return model.heating_rate(v, r)

    return unpack, q, loads, heating


def build_ascent(case: Case, model: AscentModel) -> AscentProblem:
    """Pose the minimum-fuel ascent of ``case`` on ``model``."""
    ic, tg, cons = case.initial, case.target, case.constraints
    re = model.earth_radius
    r_edge = re + tg.atmosphere_edge
    r_orbit = re + tg.orbit_altitude
    v_orbit = float(orbit.circular_speed(r_orbit, model.mu))
    isp_r = case.vehicle.rocket.specific_impulse
    engine_modes = case.vehicle.engine.modes
    m0 = ic.mass

    states = (
        ocp.Variable(
            # up to the escape speed at the edge: any bound orbit is reachable in principle
            "speed", scale=v_orbit, lower=0.5 * ic.velocity,
            upper=math.sqrt(2.0 * model.mu / r_edge), units="m/s",
        ),
        ocp.Variable(
            "flight_path_angle",
            scale=0.1,
            lower=min(0.0, ic.flight_path_angle),
            upper=math.radians(45),
            units="rad",
        ),
        ocp.Variable(
            "altitude",
            scale=tg.atmosphere_edge / 3.0,
            lower=0.0,
            upper=tg.atmosphere_edge,
            units="m",
        ),
        ocp.Variable(
            "mass", scale=m0, lower=max(case.vehicle.dry_mass, 0.05 * m0), upper=m0, units="kg"
        ),
    )
    controls = (
        ocp.Variable(
            "alpha",
            scale=0.05,
            lower=case.controls.alpha_min,
            upper=case.controls.alpha_max,
            units="rad",
        ),
        ocp.Variable("eta_ab", scale=1.0, lower=0.0, upper=1.0),
        ocp.Variable("eta_r", scale=1.0, lower=0.0, upper=1.0),
    )
    phases = []
    modes = tuple(range(len(engine_modes)))
    for k in modes:
        unpack, q, loads, heating = _constraint_functions(model, k)

        @_spline_sx
        def dynamics(x, u, k=k, unpack=unpack):
            v, gam, r, m, alpha, eta_ab, eta_r = unpack(x, u)
            rates = model.rates(v, gam, r, m, alpha, eta_ab, eta_r, k)
            return [rates.speed, rates.flight_path_angle, rates.radius, rates.mass]

        path = []
        if cons.dynamic_pressure.enabled:
            lim = cons.dynamic_pressure.limit
            path.append(ocp.PathConstraint("dynamic pressure", q, upper=lim, scale=lim, units="Pa"))
        for index, (label, c) in enumerate((("axial load", cons.axial_load),
                                            ("normal load", cons.normal_load))):
            if c.enabled:  # |a| and |n| within their limits (Eqs. 6a, 6b)
                def load(x, u, f=loads, i=index):
                    return f(x, u)[i]

                path.append(ocp.PathConstraint(label, load, lower=-c.limit, upper=c.limit,
                                               scale=c.limit, units="g0"))
        if cons.heating.enabled:
            lim = cons.heating.limit
            path.append(ocp.PathConstraint("heating", heating, upper=lim, scale=lim, units="W/m^2"))
        first, last = k == modes[0], k == modes[-1]
        phases.append(
            ocp.Phase(
                name=engine_modes[k],
                states=states,
                controls=controls,
                dynamics=dynamics,
                path=tuple(path),
                duration=(1.0, 3000.0),
                initial_bounds=(
                    {
                        "speed": (ic.velocity,) * 2,
                        "flight_path_angle": (ic.flight_path_angle,) * 2,
                        "altitude": (ic.altitude,) * 2,
                        "mass": (m0,) * 2,
                    }
                    if first
                    else {}
                ),
                final_bounds={"altitude": (tg.atmosphere_edge,) * 2} if last else {},
                duration_scale=300.0,
                control_smoothing=CONTROL_SMOOTHING,
            )
        )

    def insertion(ends: list[ocp.PhaseEnds]) -> Any:
        e = ends[-1]
        return orbit.insertion_residual(
            e.final("speed"), e.final("flight_path_angle"), r_edge, r_orbit, model.mu
        )

    def objective(ends: list[ocp.PhaseEnds]) -> Any:
        e = ends[-1]
        return TIME_PENALTY * e.tf - orbit.mass_in_orbit(
            e.final("mass"),
            e.final("speed"),
            e.final("flight_path_angle"),
            r_edge,
            r_orbit,
            isp_r,
            model.mu,
            model.g0,
        )

    problem = ocp.Problem(
        phases=tuple(phases),
        objective=objective,
        boundary=(
            ocp.BoundaryConstraint("insertion condition (3)", insertion, 0.0, 0.0, 1e-2),
            ocp.BoundaryConstraint(
                "mass in orbit above the dry mass",
                lambda ends: -objective(ends) + TIME_PENALTY * ends[-1].tf,
                case.vehicle.dry_mass,
                float("inf"),
                0.1 * m0,
            ),
        ),
        link_states=True,
        objective_scale=0.1 * m0,
    )
    return AscentProblem(problem, modes, model, case)


def _altitude_on_q(model: AscentModel, speed: float, q: float, lo: float, hi: float) -> float:
    def f(h: float) -> float:
        return float(model.flight_condition(speed, model.earth_radius + h).dynamic_pressure) - q

    if f(lo) < 0:
        return lo
    if f(hi) > 0:
        return hi
    # scipy.optimize.brentq's iterates, bit for bit, without importing scipy.optimize
    return brentq_root(f, lo, hi, xtol=1.0)


def initial_guess(
    ap: AscentProblem, samples: int = 120, climb_deg: float | None = None, rocket: bool = False
) -> list[ocp.PhaseGuess]:
    """March along the dynamic-pressure boundary at full air-breathing throttle, then climb.

    The speed grid runs from the initial speed to the speed of ``target.final_mach`` on the
    q boundary; time and mass come from integrating the level-flight acceleration
    (T - D)/m and the propellant flow along it (forward Euler on the speed grid, floored at
    0.3 m/s^2 so that the guess always advances). The ramjet phase ends where the engine's
    preferred mode changes. The terminal climb to the edge is a straight line in altitude
    and speed at ``climb_deg`` (default :data:`CLIMB_GUESS_DEG`), the rocket on or off.
    """
    return guess_with_climb(ap, *q_boundary_march(ap, samples), climb_deg=climb_deg,
                            rocket=rocket)


March = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]
"""(t, V, gamma, h, m, alpha, mode) samples of an air-breathing ascent."""


def q_boundary_march(ap: AscentProblem, samples: int = 120) -> March:
    """The air-breathing part of :func:`initial_guess`: (t, V, gamma, h, m, alpha, mode).

    The same for every terminal climb, so that the guesses of a multi-start march once.
    """
    case, model = ap.case, ap.model
    ic, tg = case.initial, case.target
    q_ride = min(case.constraints.dynamic_pressure.limit, max(ic.dynamic_pressure, 1.0))
    re = model.earth_radius
    speeds = np.linspace(ic.velocity, 1.0, samples)  # placeholder, replaced below
    # speed at the final Mach number on the q boundary (a depends weakly on altitude)
    v_end = ic.velocity
    for _ in range(3):
        h_end = _altitude_on_q(model, v_end, q_ride, 0.0, tg.atmosphere_edge)
        a_end = float(model.atmosphere.speed_of_sound(h_end))
        v_end = tg.final_mach * a_end
    speeds = np.linspace(ic.velocity, v_end, samples)
    t, m = [0.0], [ic.mass]
    hs, gam, alphas, modes = [], [], [], []
    for i, v in enumerate(speeds):
        h = ic.altitude if i == 0 else _altitude_on_q(model, v, q_ride, 0.0, tg.atmosphere_edge)
        r = re + h
        fc = model.flight_condition(v, r)
        mode = int(np.asarray(case.vehicle.engine.preferred_mode(fc.mach, h)))
        lift = float(model.level_flight_lift(model.specific_energy(v, r), m[-1], r))
        cl = lift / (float(fc.dynamic_pressure) * case.vehicle.reference_area)
        alpha = float(case.vehicle.aero.alpha_from_lift_coefficient(fc.mach, cl))
        alpha = min(max(alpha, case.controls.alpha_min), case.controls.alpha_max)
        f = model.forces(v, r, alpha, 1.0, 0.0, mode)
        hs.append(h)
        alphas.append(alpha)
        modes.append(mode)
        if i + 1 < len(speeds):
            acc = max(float((f.thrust * np.cos(alpha) - f.drag) / m[-1]), 0.3)
            dt = (speeds[i + 1] - v) / acc
            t.append(t[-1] + dt)
            m.append(max(m[-1] - float(f.mass_flow) * dt, 0.2 * ic.mass))
    t_arr, h_arr, m_arr = np.array(t), np.array(hs), np.array(m)
    dh = np.gradient(h_arr, t_arr)
    gam = np.arcsin(np.clip(dh / speeds, -0.5, 0.5))
    return t_arr, speeds, gam, h_arr, m_arr, np.asarray(alphas), np.asarray(modes)


def guess_with_climb(
    ap: AscentProblem, t_arr: np.ndarray, speeds: np.ndarray, gam: np.ndarray,
    h_arr: np.ndarray, m_arr: np.ndarray, alphas: np.ndarray, modes: np.ndarray,
    climb_deg: float | None = None, rocket: bool = False,
) -> list[ocp.PhaseGuess]:
    """Phase guesses from an air-breathing ascent (samples in time), plus a terminal climb.

    The climb is a straight line in altitude and speed at ``climb_deg`` (default
    :data:`CLIMB_GUESS_DEG`) to the insertion speed at the edge, the air-breather at full
    throttle and the rocket on or off; the phases split where the mode first changes. Used
    by :func:`initial_guess` and to start the optimizer from a reduced-order trajectory.
    """
    case, model = ap.case, ap.model
    ic, tg = case.initial, case.target
    re = model.earth_radius
    alphas = np.asarray(alphas, float)
    mode_list = [int(k) for k in np.asarray(modes)]
    # terminal climb: a shallow straight climb to the edge (the optimum zooms up at about
    # 1 deg on its air-breathing momentum), the mass held and the rocket off
    r_edge, r_orbit = re + tg.atmosphere_edge, re + tg.orbit_altitude
    gamma_e = math.radians(CLIMB_GUESS_DEG if climb_deg is None else climb_deg)
    v_ins = float(orbit.insertion_speed(gamma_e, r_edge, r_orbit, model.mu))
    n_climb = 20
    t_climb = 2.0 * (tg.atmosphere_edge - h_arr[-1]) / (speeds[-1] + v_ins) / math.sin(gamma_e)
    tc = t_arr[-1] + np.linspace(0.0, t_climb, n_climb + 1)[1:]
    s = (tc - t_arr[-1]) / t_climb
    vc = speeds[-1] + s * (v_ins - speeds[-1])
    hc = h_arr[-1] + s * (tg.atmosphere_edge - h_arr[-1])
    mdot_r = case.vehicle.rocket.max_thrust / (model.g0 * case.vehicle.rocket.specific_impulse)
    burn = mdot_r * (tc - t_arr[-1]) if rocket else np.zeros(n_climb)
    mc = np.maximum(m_arr[-1] - burn, 0.3 * ic.mass)
    gc = np.full(n_climb, gamma_e)
    t_all = np.concatenate([t_arr, tc])
    x_all = np.vstack(
        [
            np.concatenate([speeds, vc]),
            np.concatenate([gam, gc]),
            np.concatenate([h_arr, hc]),
            np.concatenate([m_arr, mc]),
        ]
    )
    u_all = np.vstack(
        [
            np.concatenate([alphas, np.full(n_climb, alphas[-1])]),
            np.ones(len(t_all)),
            np.concatenate([np.zeros(len(t_arr)), np.full(n_climb, 1.0 if rocket else 0.0)]),
        ]
    )
    # split at the first change of preferred mode (ramjet -> scramjet)
    guesses = []
    modes_arr = np.array(mode_list + [mode_list[-1]] * n_climb)
    n_phases = len(ap.modes)
    bounds = [0]
    for k in range(1, n_phases):
        idx = np.flatnonzero(modes_arr >= k)
        split = int(idx[0]) if idx.size else len(t_all) - 2
        split = min(max(split, bounds[-1] + 1), len(t_all) - 2)
        if t_all[split] - t_all[bounds[-1]] < 2.0:  # keep the phase at least its minimum
            split = int(np.searchsorted(t_all, t_all[bounds[-1]] + 2.0))
        bounds.append(split)
    bounds.append(len(t_all) - 1)
    for k in range(n_phases):
        a, b = bounds[k], bounds[k + 1]
        sl = slice(a, b + 1)
        guesses.append(ocp.PhaseGuess(t_all[sl] - t_all[a], x_all[:, sl], u_all[:, sl]))
    return guesses


def trajectory_arrays(ap: AscentProblem, solution: ocp.Solution, per_segment: int = 2) -> dict:
    """The solved trajectory and its derived quantities, ``per_segment`` samples per segment.

    Returns
    -------
    dict
        name -> numpy array (SI), named as in :data:`ssto_cli.results.quantities.QUANTITIES`,
        and an ``active_<constraint>`` flag (1.0/0.0) per enabled limit: within 0.5 % of it.
    """
    model, case = ap.model, ap.case
    cols: dict[str, list[np.ndarray]] = {}
    for p, ps in enumerate(solution.phases):
        t, x, u = ps.sample(per_segment)
        if p > 0:
            t, x, u = t[1:], x[:, 1:], u[:, 1:]
        v, gam, h, m = x
        alpha, eta_ab, eta_r = u
        r = model.earth_radius + h
        mode = ap.modes[p]
        fc = model.flight_condition(v, r)
        f = model.forces(v, r, alpha, eta_ab, eta_r, mode)
        axial, normal = model.load_factors(f.thrust, f.lift, f.drag, alpha, m)
        values = {
            "time": t,
            "speed": v,
            "flight_path_angle": gam,
            "altitude": h,
            "mass": m,
            "alpha": alpha,
            "throttle_airbreather": eta_ab,
            "throttle_rocket": eta_r,
            "mode": np.full(t.shape, mode, dtype=float),
            "mach": fc.mach,
            "dynamic_pressure": fc.dynamic_pressure,
            "axial_load": axial,
            "normal_load": normal,
            "heating": model.heating_rate(v, r),
            "energy": model.specific_energy(v, r),
            "thrust": f.thrust,
            "drag": f.drag,
            "lift": f.lift,
            "mass_flow": f.mass_flow,
        }
        for k, val in values.items():
            cols.setdefault(k, []).append(np.broadcast_to(np.asarray(val, float), t.shape))
    out = {k: np.concatenate(v) for k, v in cols.items()}
    out.update(active_flags(out, case))
    return out
