"""The one table of what a result holds: each name with its units and its meaning.

Every trajectory array a run writes (:data:`QUANTITIES`), every key figure of its summary
(:data:`FIGURES`) and the optimizer's mesh history (:data:`MESH_HISTORY`) is named here once;
the drivers build their :class:`~ssto_cli.results.record.Series` and
:class:`~ssto_cli.results.record.Scalar` from it (:func:`series`, :func:`figure`), so that the
same name means the same thing, in the same units, in every kind of result. Units are SI
strings (``"m"``, ``"Pa"``, ``"W/m**2"``), ``"g0"`` for load factors, ``"1"`` for
dimensionless values and ``""`` for text and truth values.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Final, NamedTuple

import numpy as np

from ssto_cli.results.record import Scalar, Series

__all__ = [
    "FIGURES",
    "LIMITED",
    "MESH_HISTORY",
    "QUANTITIES",
    "STANDARD_TRAJECTORY",
    "Quantity",
    "figure",
    "figure_group",
    "quantity",
    "series",
]


class Quantity(NamedTuple):
    """The units and the meaning of one named array or figure."""

    units: str
    description: str


Q = Quantity

QUANTITIES: Final[dict[str, Quantity]] = {
    # the state and the controls, every kind of run
    "time": Q("s", "time since the initial state"),
    "altitude": Q("m", "geometric altitude h = r - R_E (reduce: of the slow manifold, r_s - R_E)"),
    "speed": Q("m/s", "speed V (reduce: V(E, r_s))"),
    "flight_path_angle": Q("rad", "flight-path angle gamma (reduce: gamma_s, 0 at zeroth order, "
                                  "gamma_1 of Eq. 23a at first)"),
    "mass": Q("kg", "vehicle mass m"),
    "energy": Q("J/kg", "specific energy E = V^2/2 - mu/r"),
    "mach": Q("1", "Mach number"),
    "alpha": Q("rad", "angle of attack (reduce: of level flight)"),
    "throttle_airbreather": Q("1", "air-breather throttle eta_ab"),
    "throttle_rocket": Q("1", "rocket throttle eta_r"),
    "mode": Q("1", "air-breathing mode index (0 ramjet, 1 scramjet)"),
    # the limited quantities, Eqs. (5)-(7)
    "dynamic_pressure": Q("Pa", "dynamic pressure q = rho V^2 / 2 (Eq. 5)"),
    "axial_load": Q("g0", "axial load factor a (Eq. 6a)"),
    "normal_load": Q("g0", "normal load factor n (Eq. 6b)"),
    "heating": Q("W/m**2", "heating rate Q = K sqrt(rho) V^3 (Eq. 7)"),
    # forces
    "lift": Q("N", "lift L (reduce: the slow lift L_s = L_o of Eq. 10b, with the thrust's "
                   "normal component)"),
    "thrust": Q("N", "thrust T (Eq. 2a)"),
    "drag": Q("N", "drag D"),
    "mass_flow": Q("kg/s", "propellant mass flow -dm/dt"),
    # the reduced-order solution
    "active_constraint": Q("1", "active limit of the slow control: 0 none, 1 q, 2 axial load, "
                                "3 heating, 4 normal load"),
    "slow_objective": Q("J/kg/kg", "Eq. (21): energy gained per kg of propellant"),
    "altitude_mass_sensitivity": Q("m/kg", "dr_o/dm of the slow manifold (first order; 0 at "
                                           "zeroth)"),
    # a guided flight
    "slow_altitude": Q("m", "altitude of the slow manifold at the flight's (E, m)"),
    "slow_flight_path_angle": Q("rad", "gamma_s of the slow manifold (0 at zeroth order)"),
    "slow_dynamic_pressure": Q("Pa", "dynamic pressure on the slow manifold at the flight's E"),
    "controller": Q("1", "fast controller: 0 altitude, 1 dynamic pressure, 2 heating, "
                         "3 level axial load; 4 the climb-out law"),
    "alpha_command": Q("rad", "angle of attack that gives the commanded lift (before clipping)"),
    "saturated": Q("1", "-1 at the lower alpha limit, +1 at the upper, 0 inside"),
    "lift_command": Q("N", "commanded normal force L + T sin(alpha), Eqs. (20), (27)"),
    "output": Q("1", "the fast controller's output y = h(r) (Pa, W/m**2, g0 or m)"),
    "output_reference": Q("1", "its reference: h(r_s) (composite) or the limit (tracker)"),
}
"""Trajectory arrays, by name. ``active_<limit>`` flags (unit 1) are described by
:func:`series` from :data:`LIMITED`."""

LIMITED: Final[tuple[str, ...]] = ("dynamic_pressure", "axial_load", "normal_load", "heating")
"""The limited quantities, in the paper's order; each is also a trajectory array."""

STANDARD_TRAJECTORY: Final[dict[str, tuple[str, str]]] = {
    name: tuple(QUANTITIES[name]) for name in (  # type: ignore[misc]
        "time", "altitude", "speed", "flight_path_angle", "mass", "energy", "mach",
        "dynamic_pressure", "heating", "axial_load", "normal_load", "alpha", "lift",
        "throttle_airbreather", "throttle_rocket")
}
"""The arrays every kind of run has, (units, description) by name: what comparisons read."""

MESH_HISTORY: Final[dict[str, Quantity]] = {
    "pass": Q("1", "mesh pass"),
    "nodes": Q("1", "nodes of the pass"),
    "iterations": Q("1", "IPOPT iterations of the pass"),
    "max_error": Q("1", "largest relative segment error"),
    "max_path_violation": Q("1", "worst limit overshoot between nodes / limit"),
    "wall_time": Q("s", "IPOPT wall time of the pass"),
}
"""The optimizer's ``mesh_history`` group: one entry per mesh pass."""

FIGURES: Final[dict[str, Quantity]] = {
    # every run with a trajectory
    "fuel_to_mach21_kg": Q("kg", "fuel burned from the start to M {final_mach:g}"),
    "mass_at_mach21_kg": Q("kg", "vehicle mass when the Mach number first reaches "
                                 "{final_mach:g}"),
    "max_dynamic_pressure_pa": Q("Pa", "largest q"),
    "max_heating_w_m2": Q("W/m**2", "largest heating rate Q"),
    "max_axial_load_g": Q("g0", "largest |axial load factor|"),
    "max_normal_load_g": Q("g0", "largest |normal load factor|"),
    "time_to_final_mach_s": Q("s", "time to the final Mach number"),
    "constraint_sequence": Q("", "arcs on which a limit is active"),
    # optimize
    "mass_in_orbit_kg": Q("kg", "mass inserted into orbit, Eq. (4)"),
    "final_time_s": Q("s", "time to the edge of the atmosphere"),
    "ipopt_iterations": Q("1", "IPOPT iterations, all passes"),
    "ipopt_converged": Q("", "IPOPT converged on the last mesh"),
    "mesh_converged": Q("", "last mesh error under numerics.tolerance, no control spike"),
    "control_spikes": Q("1", "isolated control spikes on the last mesh"),
    "build_time_s": Q("s", "building the NLPs, all starts and passes"),
    "solve_time_s": Q("s", "inside IPOPT, all starts and passes"),
    "verify_time_s": Q("s", "the re-integration check"),
    "verification_reused": Q("", "the check's report read back: made earlier for this very "
                             "solution, case and code (a warm start on its mesh)"),
    "mesh_nodes": Q("1", "final mesh nodes"),
    "mesh_error": Q("1", "largest relative local error of a segment"),
    "verification_max_state_error": Q("1", "re-integrated state error / scale"),
    "verification_max_path_violation": Q("1", "worst limit overshoot between nodes / limit"),
    "verification_open_loop_drift": Q("1", "open-loop state drift / scale (not judged)"),
    "ramjet_to_scramjet_mach": Q("1", "Mach number at the mode switch"),
    "warm_start": Q("", "result file the optimizer started from ('' for the automatic starts)"),
    # reduce
    "order": Q("1", "slow-manifold order"),
    # guide
    "law": Q("", "guidance law"),
    "output": Q("", "distinguished output of the fast controller"),
    "manifold_order": Q("1", "slow-manifold order"),
    "update": Q("", "guidance updates"),
    "update_rate_hz": Q("Hz", "guidance updates per second (the controller choice and the "
                              "engine mode change only at updates)"),
    "end": Q("", "what ended the flight"),
    "updates": Q("1", "guidance updates"),
    "rhs_evaluations": Q("1", "evaluations of Eq. (1)"),
    "flight_wall_time_s": Q("s", "wall time of the flight alone"),
    "manifold_wall_time_s": Q("s", "wall time of the slow trajectory{note}"),
    "saturation_time_s": Q("s", "time with alpha saturated"),
    "longest_saturation_s": Q("s", "longest stretch with alpha saturated"),
    "rms_altitude_error_m": Q("m", "RMS altitude difference from the slow manifold"),
    "max_altitude_error_m": Q("m", "largest altitude difference from the slow manifold"),
    "rms_altitude_error_settled_m": Q("m", "RMS altitude difference after {settling_time_s:.0f} s"),
    "rms_output_error_settled": Q("1", "RMS relative error of the controller output against its "
                                       "reference after the transient"),
    "switches": Q("", "controller and engine-mode changes"),
    # a guided flight to orbit: the climb-out and the insertion (with mass_in_orbit_kg)
    "apogee_error_m": Q("m", "apogee at the edge of the atmosphere minus the orbit's radius"),
    "apogee_altitude_m": Q("m", "apogee altitude at the edge"),
    "perigee_altitude_m": Q("m", "perigee altitude at the edge"),
    "insertion_delta_v_m_s": Q("m/s", "circularization burn at apogee, V_LEO - V_a (Eq. 4)"),
    "mass_at_edge_kg": Q("kg", "mass at the edge of the atmosphere"),
    "time_to_edge_s": Q("s", "time to the edge of the atmosphere"),
    "climbout_start_mach": Q("1", "Mach number where the climb-out law took over"),
    "climbout_flight_path_angle": Q("rad", "climb angle the climb-out law chose"),
    "climbout_measured_drag_scale": Q("1", "flown drag over the model's on the coast, "
                                           "measured"),
    "climbout_candidates": Q("", "climb angles the predictor tried, with their predicted mass "
                                 "in orbit"),
    "climbout_handover_checks": Q("", "hand-over checks (start: predicted): time and best "
                                      "predicted mass in orbit"),
    "climbout_cutoff_time_s": Q("s", "time of the engine cutoff (predicted apogee on the "
                                     "orbit)"),
    "climbout_wall_time_s": Q("s", "wall time of the climb-out (predictions and flight)"),
    "climbout_max_throttle_rocket": Q("1", "largest rocket throttle in the climb-out"),
    # per limit (groups keyed by the limited quantity)
    "max_overshoot": Q("1", "largest relative overshoot above the {key} limit"),
    "time_over_limit_s": Q("s", "time above the {key} limit"),
    "limit": Q("", "the {key} limit"),
    "climbout_max_overshoot": Q("1", "largest relative overshoot above the {key} limit in the "
                                     "climb-out"),
}
"""Key figures of a result's summary, by name. ``{...}`` fields in a description are filled
by :func:`figure` from its keyword arguments; a group's ``{key}`` by :func:`figure_group`. The
``limit`` group takes each limited quantity's own units from :data:`QUANTITIES`."""


def _active_quantity(name: str) -> Quantity:
    return Q("1", f"1 where the {name[len('active_'):]} limit is active (within 0.5 %)")


def quantity(name: str) -> Quantity:
    """The units and meaning of a trajectory array (``KeyError`` for an unknown name)."""
    if name.startswith("active_") and name[len("active_"):] in LIMITED:
        return _active_quantity(name)
    return QUANTITIES[name]


def series(arrays: Mapping[str, np.ndarray],
           table: Mapping[str, Quantity] | None = None) -> dict[str, Series]:
    """Named arrays as :class:`Series` with the table's units and descriptions.

    Raises ``KeyError`` naming an array the table does not have: every array a result holds
    is described.
    """
    out = {}
    for name, values in arrays.items():
        q = quantity(name) if table is None else table[name]
        out[name] = Series(values, q.units, q.description)
    return out


def figure(name: str, value: float | int | bool | str, **fields: object) -> Scalar:
    """The key figure ``name`` with its units and description (``fields`` fill the latter)."""
    q = FIGURES[name]
    return Scalar(value, q.units, q.description.format(**fields) if fields else q.description)


def figure_group(name: str, values: Mapping[str, float]) -> dict[str, Scalar]:
    """A per-limit group of key figures (``max_overshoot``, ...), keyed by limited quantity."""
    q = FIGURES[name]
    return {key: Scalar(value, QUANTITIES[key].units if name == "limit" else q.units,
                        q.description.format(key=key))
            for key, value in values.items()}
