"""The reduced-order minimum-fuel trajectory on the slow manifold (paper Eqs. 8-23).

With the fast variables (r, gamma) equilibrated, the slow state (E, m) evolves under the slow
control of :mod:`ssto_cli.reduced.slow`. Mass decreases monotonically, so the trajectory is marched
in energy: dm/dE = -1/J and dt/dE = 1/(dE/dt), with J = (dE/dt)/(-dm/dt) of Eq. (21) at the
slow control, by the explicit midpoint rule on an energy grid.

Zeroth order: gamma_s = gamma_o = 0 (Eq. 10a). First order: gamma_s = gamma_1 from the first
row of the manifold condition, Eq. (23a), V gamma_1 = dr_o/dE dE/dt + dr_o/dm dm/dt, with
the partial derivatives of r_o(E, m) by central finite differences (steps checked in the
tests); r_s = r_o and L_s = L_o (the paper shows r_1 = L_1 = 0).
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ssto_cli.model.case import Case
from ssto_cli.model.dynamics import AscentModel, Forces
from ssto_cli.numerics.spline import pchip_coefficients
from ssto_cli.reduced.slow import (
    SearchRequest,
    SlowControl,
    infeasible_message,
    search_slow_controls,
    slow_control,
)

__all__ = [
    "ACTIVE_CODES",
    "ReducedTrajectory",
    "SlowManifold",
    "SlowPoint",
    "first_order_gamma",
    "first_order_terms",
    "reduced_trajectory",
]

ACTIVE_CODES = {"": 0.0, "dynamic_pressure": 1.0, "axial_load": 2.0, "heating": 3.0,
                "normal_load": 4.0}
"""Numeric codes of the active limit in the result arrays."""

ENERGY_STEP_FD = 2.0e4
"""Energy step of the finite differences of r_o, J/kg (about 0.04 % of |E|)."""
MASS_STEP_FD = 50.0
"""Mass step of the finite differences of r_o, kg."""


@dataclass
class ReducedTrajectory:
    """The slow trajectory, one sample per energy step."""

    arrays: dict[str, np.ndarray]
    success: bool
    message: str
    order: int


def _rates(model: AscentModel, energy: float, mass: float, sc: SlowControl) -> tuple:
    """(V, forces, dE/dt, -dm/dt) at the slow control (the search's own evaluation)."""
    fl = sc.flight
    if fl:
        v = fl["speed"]
        f = Forces(fl["lift"], fl["drag"], fl["thrust"], fl["mass_flow"])
    else:
        r = model.earth_radius + sc.altitude
        v = float(model.speed_from_energy(energy, r))
        f = model.forces(v, r, sc.alpha, sc.eta_ab, sc.eta_r, sc.mode)
    de_dt = float(model.energy_rate(v, mass, f.thrust, f.drag, sc.alpha))
    return v, f, de_dt, float(f.mass_flow)


def first_order_gamma(model: AscentModel, case: Case, energy: float, mass: float,
                      sc: SlowControl) -> float:
    """gamma_1 of Eq. (23a) by central differences of r_o(E, m), rad."""
    return first_order_terms(model, case, energy, mass, sc)[0]


def first_order_terms(model: AscentModel, case: Case, energy: float, mass: float,
                      sc: SlowControl) -> tuple[float, float, float]:
    """(gamma_1, dr_o/dE, dr_o/dm) at (E, m): Eq. (23a) by central differences of r_o.

    The perturbed slow controls are searched near r_o (within 1.5 km, the same throttle
    setting and mode), where a step of 0.04 % of |E| or 50 kg moves r_o by metres.
    """
    requests = _perturbed_requests(case, energy, mass, sc)
    found = search_slow_controls(model, case.constraints, requests)
    for q, p in zip(requests, found, strict=True):
        if p is None:
            raise ValueError(infeasible_message(q.energy, q.mass))
    return _first_order_from(model, energy, mass, sc, found)


def _perturbed_requests(case: Case, energy: float, mass: float, sc: SlowControl
                        ) -> list[SearchRequest]:
    """The four searches of r_o at (E +- dE, m) and (E, m +- dm) for Eq. (23a)."""
    dE, dm = ENERGY_STEP_FD, MASS_STEP_FD
    near = (sc.altitude - 1500.0, sc.altitude + 1500.0)
    same = [(sc.eta_ab, sc.eta_r, sc.mode)]
    return [SearchRequest(e, m, near, 13, same) for e, m in (
        (energy + dE, mass), (energy - dE, mass), (energy, mass + dm), (energy, mass - dm))]


def _first_order_from(model: AscentModel, energy: float, mass: float, sc: SlowControl,
                      perturbed: list) -> tuple[float, float, float]:
    """(gamma_1, dr_o/dE, dr_o/dm) from the four perturbed slow controls."""
    v, _, de_dt, mdot = _rates(model, energy, mass, sc)
    e_p, e_m, m_p, m_m = (p.altitude for p in perturbed)
    r_e = (e_p - e_m) / (2 * ENERGY_STEP_FD)
    r_m = (m_p - m_m) / (2 * MASS_STEP_FD)
    return float((r_e * de_dt + r_m * (-mdot)) / v), float(r_e), float(r_m)


def reduced_trajectory(
    case: Case, model: AscentModel, order: int = 0, steps: int = 240,
    progress: Callable[[int, int], None] | None = None,
) -> ReducedTrajectory:
    """March the slow manifold from the case's initial energy and mass.

    The energy grid runs from the initial E to that of 1.25 x ``target.final_mach`` at 50 km
    in steps uniform in speed,
    and the march stops earlier where the air-breather stops paying (the rocket alone gives
    the larger Eq. 21: the terminal climb of the full-order problem begins there), or where
    no feasible slow control exists. ``success`` requires the final Mach number reached.
    """
    ic = case.initial
    re = model.earth_radius
    e0 = float(model.specific_energy(ic.velocity, re + ic.altitude))
    v_end = 1.25 * case.target.final_mach * float(model.atmosphere.speed_of_sound(50e3))
    e1 = float(model.specific_energy(v_end, re + 50e3))
    # steps uniform in the speed at a fixed radius (E = V^2/2 - mu/r): about 0.1 Mach each
    # with 240 steps; steps uniform in E would be 0.4 Mach long near M 4, too coarse for the
    # corner between the q and the axial-load arcs
    r_ref = re + 30e3
    speeds = np.linspace(math.sqrt(2.0 * (e0 + model.mu / r_ref)),
                         math.sqrt(2.0 * (e1 + model.mu / r_ref)), steps + 1)
    energies = 0.5 * speeds**2 - model.mu / r_ref
    energies[0], energies[-1] = e0, e1
    rng = (0.5 * ic.altitude, case.target.atmosphere_edge)

    def search(e: float, m: float) -> SlowControl:
        return slow_control(model, case.constraints, e, m, rng)

    cols: dict[str, list[float]] = {}
    t, m = 0.0, ic.mass
    message = ""
    reached = False
    for k, e in enumerate(energies):
        try:
            sc = search(e, m)
        except ValueError as exc:
            message = str(exc)
            break
        v, f, de_dt, mdot = _rates(model, e, m, sc)
        # the perturbed searches of Eq. (23a) and the midpoint's search (when the march goes
        # on past this step), evaluated together
        requests = _perturbed_requests(case, e, m, sc) if order == 1 else []
        if k < steps and sc.eta_ab != 0.0 and de_dt > 0:
            de = energies[k + 1] - e
            m_half = m - 0.5 * de * mdot / de_dt
            requests.append(SearchRequest(e + 0.5 * de, m_half, rng))
        found = search_slow_controls(model, case.constraints, requests)
        gamma, r_m = 0.0, 0.0
        if order == 1:
            # the perturbed searches can fall off the end of the manifold too
            missing = [q for q, p in zip(requests[:4], found[:4], strict=True) if p is None]
            if missing:
                message = infeasible_message(missing[0].energy, missing[0].mass)
                break
            gamma, _, r_m = _first_order_from(model, e, m, sc, found[:4])
        fl = sc.flight
        row = {
            "time": t, "energy": e, "mass": m, "altitude": sc.altitude, "speed": v,
            "flight_path_angle": gamma, "lift": float(f.lift), "alpha": sc.alpha,
            "throttle_airbreather": sc.eta_ab, "throttle_rocket": sc.eta_r,
            "mode": float(sc.mode), "active_constraint": ACTIVE_CODES[sc.active],
            "mach": fl["mach"], "dynamic_pressure": fl["dynamic_pressure"],
            "axial_load": fl["axial_load"], "normal_load": fl["normal_load"],
            "heating": fl["heating"], "slow_objective": sc.objective,
            "altitude_mass_sensitivity": r_m,
        }
        for key, val in row.items():
            cols.setdefault(key, []).append(float(val))
        reached = reached or row["mach"] >= case.target.final_mach
        if progress is not None:
            progress(k, steps)
        if k == steps:
            break
        if sc.eta_ab == 0.0:
            message = f"the air-breather stops paying at M {row['mach']:.1f} (rocket alone wins)"
            break
        if de_dt <= 0:
            message = f"the slow control gains no energy at E = {e:.6g} J/kg"
            break
        # explicit midpoint in energy for m and t
        sc_h = found[-1]
        if sc_h is None:
            message = infeasible_message(e + 0.5 * de, m_half)
            break
        _, _, de_dt_h, mdot_h = _rates(model, e + 0.5 * de, m_half, sc_h)
        if de_dt_h <= 0:
            message = f"the slow control gains no energy at E = {e + 0.5 * de:.6g} J/kg"
            break
        m -= de * mdot_h / de_dt_h
        t += de / de_dt_h
        if m <= case.vehicle.dry_mass:
            message = "propellant exhausted on the slow manifold"
            break
    arrays = {key: np.array(val) for key, val in cols.items()}
    success = reached
    if not message:
        message = (
            f"slow trajectory marched to M {arrays['mach'][-1]:.1f} in {len(energies) - 1} steps"
        )
    elif reached:
        message = (
            f"reached M {case.target.final_mach:g}; the air-breathing slow manifold ends at "
            f"M {arrays['mach'][-1]:.1f}: {message} (no setting of Eq. 22 meets the limits "
            f"beyond it; the terminal climb is the full-order problem's)"
        )
    return ReducedTrajectory(arrays, success, message, order)


class SlowPoint(NamedTuple):
    """The slow control at one (E, m), for a guidance cycle.

    A named tuple: one is made at every guidance update (cheaper than a frozen dataclass).
    """

    altitude: float
    """r_s - R_E, m."""
    flight_path_angle: float
    """gamma_s, rad (0 at zeroth order)."""
    velocity: float
    """V_s = V(E, r_s), m/s."""
    lift: float
    """L_s = L_o at (E, m, r_s), Eq. (10b), N."""
    eta_ab: float
    eta_r: float
    mode: int
    active: str
    """The limit active on the slow manifold there ("" for none)."""


_new = tuple.__new__
"""``_new(SlowPoint, (...))`` is ``SlowPoint(...)`` without the Python-level ``__new__`` of
``typing.NamedTuple`` (a guidance update makes one)."""


class SlowManifold:
    """The slow control for guidance, evaluated in microseconds.

    Solving Eq. (21) at every guidance cycle costs tens of milliseconds in numpy; a guidance
    loop needs far less. The slow manifold is therefore tabulated along the reduced-order
    trajectory in energy, with the first-order sensitivity of r_o to mass from Eq. (23a)'s
    finite differences:

        r_s(E, m) = r_o(E) + (dr_o/dm)(E) (m - m_ref(E)),   gamma_s(E) = gamma_1(E),

    with r_o, gamma_1, dr_o/dm and m_ref interpolated in E by monotone piecewise-cubic
    Hermite polynomials (PCHIP: C1, no overshoot at the arcs' corners), so the fast
    controllers' reference has no slope jumps at the table's knots (linear interpolation
    makes the high-gain loops ring at every knot); throttles, mode and active limit from the
    nearest tabulated energy below; L_s from Eq. (10b) at (E, m, r_s). Off the reference mass
    history the expansion is first order in m - m_ref.

    Parameters
    ----------
    trajectory
        A :class:`ReducedTrajectory` (order 1 gives gamma_1 and the mass sensitivity; order
        0 gives gamma_s = 0 and none).
    model
        The equations of motion (for V and Eq. 10b).
    """

    def __init__(self, trajectory: ReducedTrajectory, model: AscentModel) -> None:
        a = trajectory.arrays
        self.model = model
        self.energy = a["energy"]
        self.altitude = a["altitude"]
        self.mass = a["mass"]
        self.gamma = a["flight_path_angle"]
        self.sensitivity = a["altitude_mass_sensitivity"]
        # local power-basis coefficients (4, n - 1) of each PCHIP interpolant
        self._coef = {
            name: pchip_coefficients(self.energy, values)
            for name, values in (("altitude", self.altitude), ("mass", self.mass),
                                 ("gamma", self.gamma), ("sensitivity", self.sensitivity))
        }
        self.eta_ab, self.eta_r = a["throttle_airbreather"], a["throttle_rocket"]
        self.mode, self.active = a["mode"], a["active_constraint"]
        self._names = {v: k for k, v in ACTIVE_CODES.items()}
        # the same numbers as Python floats, read once: a guidance cycle indexes them
        # directly (numpy's scalar indexing costs more than the arithmetic)
        self._knots = [float(x) for x in self.energy]
        self._rows = [tuple(float(c[i, k]) for c in self._coef.values() for i in range(4))
                      for k in range(len(self._knots) - 1)]
        self._settings = [
            (float(self.eta_ab[j]), float(self.eta_r[j]), int(self.mode[j]),
             self._names.get(float(self.active[j]), "")) for j in range(len(self._knots))]
        self._earth_radius, self._mu = model.earth_radius, model.mu
        # the cell of the last call (k, E_k, E_k+1, their difference): a guidance update's
        # energy is most often in the cell of the one before
        self._cell = (0, math.inf, -math.inf, 0.0)

    def __call__(self, energy: float, mass: float) -> SlowPoint:
        """The slow control at (E, m)."""
        k, e_k, e_next, width = self._cell
        if not e_k < energy <= e_next:  # else bisect_left would find cell k again
            e = self._knots
            k = min(max(bisect.bisect_left(e, energy) - 1, 0), len(e) - 2)
            e_k, e_next = e[k], e[k + 1]
            width = e_next - e_k
            self._cell = (k, e_k, e_next, width)
        x = min(max(energy - e_k, 0.0), width)
        (a0, a1, a2, a3, m0, m1, m2, m3, g0, g1, g2, g3, s0, s1, s2, s3) = self._rows[k]
        h = (((a0 * x + a1) * x + a2) * x + a3) + (((s0 * x + s1) * x + s2) * x + s3) * (
            mass - (((m0 * x + m1) * x + m2) * x + m3))
        r = self._earth_radius + h
        mu = self._mu
        v = math.sqrt(2.0 * (energy + mu / r))
        lift = mass * (mu / r**2 - v**2 / r)  # Eq. (10b), as AscentModel.level_flight_lift
        eta_ab, eta_r, mode, active = self._settings[k if x < width else k + 1]
        return _new(SlowPoint, (h, ((g0 * x + g1) * x + g2) * x + g3, v, lift, eta_ab, eta_r,
                                mode, active))
