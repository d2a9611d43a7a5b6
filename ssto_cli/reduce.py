"""The reduced-order minimum-fuel trajectory on the slow manifold (paper Eqs. 8-23).

With the fast variables (r, gamma) equilibrated, the slow state (E, m) evolves under the slow
control of :mod:`ssto_cli.slow`. Mass decreases monotonically, so the trajectory is marched
in energy: dm/dE = -1/J and dt/dE = 1/(dE/dt), with J = (dE/dt)/(-dm/dt) of Eq. (21) at the
slow control, by the explicit midpoint rule on an energy grid.

Zeroth order: gamma_s = gamma_o = 0 (Eq. 10a). First order: gamma_s = gamma_1 from the first
row of the manifold condition, Eq. (23a), V gamma_1 = dr_o/dE dE/dt + dr_o/dm dm/dt, with
the partial derivatives of r_o(E, m) by central finite differences (steps checked in the
tests); r_s = r_o and L_s = L_o (the paper shows r_1 = L_1 = 0).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ssto_cli.case import Case
from ssto_cli.dynamics import AscentModel
from ssto_cli.slow import SlowControl, slow_control

__all__ = ["ReducedTrajectory", "first_order_gamma", "reduced_trajectory", "ACTIVE_CODES"]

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
    r = model.earth_radius + sc.altitude
    v = float(model.speed_from_energy(energy, r))
    f = model.forces(v, r, sc.alpha, sc.eta_ab, sc.eta_r, sc.mode)
    de_dt = float(model.energy_rate(v, mass, f.thrust, f.drag, sc.alpha))
    return v, f, de_dt, float(f.mass_flow)


def first_order_gamma(model: AscentModel, case: Case, energy: float, mass: float,
                      sc: SlowControl) -> float:
    """gamma_1 of Eq. (23a) by central differences of r_o(E, m), rad.

    The perturbed slow controls are searched near r_o (within 1.5 km, the same throttle
    setting and mode), where a step of 0.04 % of |E| or 50 kg moves r_o by metres.
    """
    v, _, de_dt, mdot = _rates(model, energy, mass, sc)
    dE, dm = ENERGY_STEP_FD, MASS_STEP_FD
    near = (sc.altitude - 1500.0, sc.altitude + 1500.0)
    same = [(sc.eta_ab, sc.eta_r, sc.mode)]

    def r_o(e: float, m: float) -> float:
        return slow_control(model, case.constraints, e, m, near, samples=13,
                            candidates=same).altitude

    r_e = (r_o(energy + dE, mass) - r_o(energy - dE, mass)) / (2 * dE)
    r_m = (r_o(energy, mass + dm) - r_o(energy, mass - dm)) / (2 * dm)
    return float((r_e * de_dt + r_m * (-mdot)) / v)


def reduced_trajectory(
    case: Case, model: AscentModel, order: int = 0, steps: int = 240,
    progress: Callable[[int, int], None] | None = None,
) -> ReducedTrajectory:
    """March the slow manifold from the case's initial energy and mass.

    The energy grid runs from the initial E to the energy of level flight at M = 1.1 x
    ``target.final_mach`` on the dynamic-pressure boundary (to cover the fuel count at M 21),
    or until no feasible slow control exists (then ``success`` is False if M 21 was not
    reached).
    """
    ic = case.initial
    re = model.earth_radius
    e0 = float(model.specific_energy(ic.velocity, re + ic.altitude))
    # final energy: speed of 1.1 x final Mach at 45 km
    v_end = 1.1 * case.target.final_mach * float(model.atmosphere.speed_of_sound(45e3))
    e1 = float(model.specific_energy(v_end, re + 45e3))
    energies = np.linspace(e0, e1, steps + 1)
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
        gamma = first_order_gamma(model, case, e, m, sc) if order == 1 else 0.0
        r = re + sc.altitude
        fc = model.flight_condition(v, r)
        axial, normal = model.load_factors(f.thrust, f.lift, f.drag, sc.alpha, m)
        row = {
            "time": t, "energy": e, "mass": m, "altitude": sc.altitude, "velocity": v,
            "flight_path_angle": gamma, "lift": float(f.lift), "alpha": sc.alpha,
            "throttle_airbreather": sc.eta_ab, "throttle_rocket": sc.eta_r,
            "mode": float(sc.mode), "active_constraint": ACTIVE_CODES[sc.active],
            "mach": float(fc.mach), "dynamic_pressure": float(fc.dynamic_pressure),
            "axial_load": float(axial), "normal_load": float(normal),
            "heating": float(model.heating_rate(v, r)), "slow_objective": sc.objective,
        }
        for key, val in row.items():
            cols.setdefault(key, []).append(float(val))
        reached = reached or row["mach"] >= case.target.final_mach
        if progress is not None:
            progress(k, steps)
        if k == steps:
            break
        if de_dt <= 0:
            message = f"the slow control gains no energy at E = {e:.6g} J/kg"
            break
        # explicit midpoint in energy for m and t
        de = energies[k + 1] - e
        m_half = m - 0.5 * de * mdot / de_dt
        try:
            sc_h = search(e + 0.5 * de, m_half)
        except ValueError as exc:
            message = str(exc)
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
        message = f"reached M {case.target.final_mach:g}; then: {message}"
    return ReducedTrajectory(arrays, success, message, order)
