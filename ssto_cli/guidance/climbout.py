"""Climb-out guidance to the edge of the atmosphere on the transfer orbit; the flight to orbit.

From the end of the constraint tracking to the edge of the atmosphere on the transfer to the
case's orbit (paper Eq. 3). The paper stops its guidance at M 21 ("Guidance for the terminal
phase is not considered in this paper"). This module adds the terminal phase, a numerical
predictor-corrector of the kind used for the atmospheric phase of entry and ascent (the
predicted end state is integrated from the current state under the law's parameters, and the
parameters are corrected at every guidance cycle; Lu, "Entry guidance: a unified method", J.
Guidance, Control, and Dynamics 37(3), 2014, and the ascent form of Lu and Pan, "Rapid optimal
multiburn ascent planning and guidance", JGCD 31(6), 2008), applied to a zoom climb:

* **steering**: the flight-path angle is driven to the climb angle gamma_c by a first-order
  law, d(gamma)/dt -> (gamma_c - gamma)/tau, turned into a normal-force command
  L + T sin(alpha) = m [V (gamma_c - gamma)/tau + (mu/r^2 - V^2/r) cos(gamma)], bounded by the
  normal-load limit, and into an angle of attack by the same inversion as the fast law;
* **throttles**: the air-breather at full throttle; the rocket lit when it adds energy more
  cheaply than the air-breather alone, the paper's Eq. (22) comparison of the slow control
  (rocket on when the air-breather's effective specific impulse (T_ab - D)/T_ab Isp_ab is
  below Isp_r), its throttle held to the axial-load limit;
* **cutoff** (the corrected parameter): at each guidance cycle the predictor integrates the
  coast from the current state (engines off, alpha at the lower limit: least drag) to the
  edge and takes the apogee of the Keplerian orbit there; the engines burn while that apogee
  is below the orbit and are cut when it reaches it, at the time inside the cycle where the
  predicted apogee crosses the orbit (predicted over the cycle with the design model);
* **vernier**: the engines are cut a margin short of the orbit, predicted with the least drag
  the vehicle may have (the measured factor less ``cutoff_drag_margin``); on the coast the
  rocket at low throttle raises the apogee predicted on that least drag to the orbit, lit again
  as the drag left to the edge shrinks, so the apogee ends on the orbit from below (an apogee
  left high cannot be lowered);
* **measured air**: the predictor's lift and drag are scaled by the flown-over-model factor
  measured by air data (dynamic pressure) under power and by the accelerometers (drag) on the
  coast, whose first measurement is taken as it is;
* **relight**: a coast predicted to fall back before the edge relights the engines;
* **climb angle**: chosen once, at the start of the climb-out, among the case's candidates
  by the predicted mass in orbit (the whole climb-out predicted under the law for each).

Linear-tangent steering (the vacuum rocket arc's optimal law) is not used: on this vehicle the
climb-out is an air-breathing zoom through the sensible atmosphere, where the steering
acts through lift and the limits bind, and the rocket arc after the engines die is short
(docs/models.md, section 9).

The flight to orbit (:func:`guide_to_orbit`) is the constraint tracker (or the composite law)
of :mod:`ssto_cli.guidance.simulate` to the case's climb-out start (a Mach number, or the end of
the slow solution), then this law to the edge of the atmosphere. The result adds the apogee
and perigee at the edge, the apogee error, the insertion burn of Eq. (4) and the mass in
orbit.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.integrate import solve_ivp

from ssto_cli.guidance.fast import LiftInverter
from ssto_cli.guidance.simulate import (
    ATOL,
    RTOL,
    CompiledDynamics,
    GuideOutcome,
    constraint_report,
    flight_arrays,
    guide,
    tracking_figures,
)
from ssto_cli.model import orbit
from ssto_cli.model.case import Case, Dispersion
from ssto_cli.model.dispersion import dispersed_model
from ssto_cli.model.dynamics import AscentModel
from ssto_cli.reduced.reduce import reduced_trajectory

__all__ = [
    "CLIMBOUT_CONTROLLER",
    "ClimbOutLaw",
    "ClimbOutResult",
    "OrbitOutcome",
    "climb_out",
    "guide_to_orbit",
    "handover_samples",
    "insertion",
    "orbit_summary",
]

CLIMBOUT_CONTROLLER = 4
"""Controller code of the climb-out law in result files (0-3 are the fast controllers)."""

_COAST_RTOL = 1e-8
_SAMPLE_NAMES = ("time", "velocity", "flight_path_angle", "radius", "mass", "alpha",
                 "throttle_airbreather", "throttle_rocket", "mode", "controller",
                 "alpha_command", "saturated", "lift_command", "output", "output_reference",
                 "slow_altitude", "slow_flight_path_angle", "slow_velocity")


def _held(rates: Any, u: tuple[float, float, float]) -> Callable:
    """Right-hand side of Eq. (1) with the controls held."""
    return lambda _t, y: rates.first(y, u)


def insertion(model: AscentModel, case: Case, state: np.ndarray) -> dict[str, float]:
    """Orbit of a state at the edge and the insertion of Eq. (4).

    Apogee and perigee of the Keplerian orbit through the state, the apogee error against the
    case's orbit, the speed at the orbit radius by Eq. (4) (V_a = V_e cos(gamma_e) r_e/r_LEO),
    the circularization burn V_LEO - V_a and the mass in orbit m_e exp(-(V_LEO - V_a)/(g0
    Isp_r)), the optimizer's figure of merit.
    """
    v, gam, r, m = (float(x) for x in state)
    mu = model.mu
    r_leo = case.target.orbit_radius
    eps = 0.5 * v * v - mu / r
    h = r * v * math.cos(gam)
    if eps < 0.0:
        a = -mu / (2.0 * eps)
        e = math.sqrt(max(1.0 + 2.0 * eps * h * h / (mu * mu), 0.0))
        r_a, r_p = a * (1.0 + e), a * (1.0 - e)
    else:
        r_a, r_p = math.inf, h * h / (mu * 2.0)  # unbound: no apogee
    v_a = float(orbit.apogee_speed(v, gam, r, r_leo))
    dv = float(orbit.circular_speed(r_leo, mu)) - v_a
    isp = model.vehicle.rocket.specific_impulse
    return {
        "apogee_altitude_m": r_a - model.earth_radius,
        "perigee_altitude_m": r_p - model.earth_radius,
        "apogee_error_m": r_a - r_leo,
        "insertion_delta_v_m_s": dv,
        "mass_at_edge_kg": m,
        "mass_in_orbit_kg": m * math.exp(-dv / (model.g0 * isp)),
    }


@dataclass
class ClimbOutLaw:
    """The climb-out law at one climb angle: steering, throttles, cutoff (module docstring).

    Parameters
    ----------
    model
        The model the guidance is designed on (the predictor integrates it).
    case
        Limits, alpha limits, target and the climb-out settings.
    mode
        The air-breathing engine mode (held through the climb-out).
    gamma_c
        Climb angle, rad.
    """

    model: AscentModel
    case: Case
    mode: int
    gamma_c: float
    axial_bias: float = 0.0
    """Measured-minus-model axial load, g0: the rocket's throttle holds the model's load plus
    this at the limit (0: open loop on the model)."""

    def __post_init__(self) -> None:
        self.inverter = LiftInverter(self.model)
        self.dynamics = CompiledDynamics(self.model)
        aero = self.model.vehicle.aero
        c = self.case.controls
        self.alpha_range = (max(c.alpha_min, aero.alpha_min), min(c.alpha_max, aero.alpha_max))
        self.r_target = self.case.target.orbit_radius
        self.edge = self.model.earth_radius + self.case.target.atmosphere_edge
        self.events = self._events()

    # --- steering and throttles -------------------------------------------------------------
    def steer(self, state: np.ndarray, eta_ab: float, eta_r: float) -> tuple[float, float, int]:
        """(alpha, commanded normal force, saturation) of the climb-angle law at a state."""
        v, gam, r, m = (float(x) for x in state)
        tau = self.case.guidance.climbout.pitch_time_constant
        g = self.model.mu / (r * r)
        lift = m * (v * (self.gamma_c - gam) / tau + (g - v * v / r) * math.cos(gam))
        n = self.case.constraints.normal_load
        sat = 0
        if n.enabled and abs(lift) > n.limit * m * self.model.g0:
            lift = math.copysign(n.limit * m * self.model.g0, lift)
            sat = 1 if lift > 0 else -1
        alpha, _, _ = self.inverter(v, r, lift, self.mode, eta_ab, eta_r)
        lo, hi = self.alpha_range
        if not math.isfinite(alpha):
            alpha = hi if lift > 0 else lo
        if alpha < lo:
            alpha, sat = lo, -1
        elif alpha > hi:
            alpha, sat = hi, 1
        return alpha, lift, sat

    def throttles(self, state: np.ndarray, alpha: float) -> tuple[float, float]:
        """Air-breather full; the rocket by Eq. (22), held to the axial-load limit.

        The limit is held on the model's load plus :attr:`axial_bias` (the measured one's
        difference from the model's, :func:`climb_out`).
        """
        v, _, r, m = (float(x) for x in state)
        model = self.model
        fc = model.flight_condition(v, r)
        engine = model.vehicle.engine
        t_ab = float(engine.max_thrust(fc.mach, fc.altitude, self.mode))
        isp_ab = float(engine.specific_impulse(fc.mach, fc.altitude, self.mode))
        lift, drag = (float(x) for x in model.aerodynamic_forces(fc, alpha))
        effective = (t_ab * math.cos(alpha) - drag) / t_ab * isp_ab if t_ab > 0 else -math.inf
        if effective >= model.vehicle.rocket.specific_impulse:
            return 1.0, 0.0
        return 1.0, self._held_rocket(m, t_ab, lift, drag, alpha)

    def _held_rocket(self, m: float, t_ab: float, lift: float, drag: float,
                     alpha: float) -> float:
        """The rocket's throttle that holds the axial-load limit (1 with the limit off)."""
        a = self.case.constraints.axial_load
        if not a.enabled:
            return 1.0
        base = t_ab - drag * math.cos(alpha) + lift * math.sin(alpha)
        eta_r = ((a.limit - self.axial_bias) * m * self.model.g0 - base
                 ) / self.model.vehicle.rocket.max_thrust
        return min(max(eta_r, 0.0), 1.0)

    def powered_controls(self, state: np.ndarray) -> tuple[float, float, float, float, int]:
        """(alpha, eta_ab, eta_r, lift command, saturation) under power.

        With the rocket lit, the steering is solved again with its thrust, and the rocket's
        throttle held to the axial limit again at that angle of attack, then the steering
        once more: the load the model gives under the flown controls is the one held (at
        the first angle alone it was up to 0.7 % over it).
        """
        alpha, lift, sat = self.steer(state, 1.0, 0.0)
        eta_ab, eta_r = self.throttles(state, alpha)
        if eta_r > 0.0:
            alpha, lift, sat = self.steer(state, eta_ab, eta_r)
            v, _, r, m = (float(x) for x in state)
            fc = self.model.flight_condition(v, r)
            t_ab = float(self.model.vehicle.engine.max_thrust(fc.mach, fc.altitude, self.mode))
            lift_a, drag_a = (float(x) for x in self.model.aerodynamic_forces(fc, alpha))
            eta_r = self._held_rocket(m, t_ab, lift_a, drag_a, alpha)
            if eta_r > 0.0:
                alpha, lift, sat = self.steer(state, eta_ab, eta_r)
        return alpha, eta_ab, eta_r, lift, sat

    # --- predictor ---------------------------------------------------------------------------
    def _events(self) -> list[Callable]:
        re, dry = self.model.earth_radius, self.case.vehicle.dry_mass
        edge = self.edge

        def at_edge(t: float, y: np.ndarray) -> float:
            return y[2] - edge

        def falling(t: float, y: np.ndarray) -> float:
            return y[1] + math.radians(5.0) if y[2] - re < 20e3 else y[1] + 1.0

        def empty(t: float, y: np.ndarray) -> float:
            return y[3] - dry

        for f, d in ((at_edge, 1.0), (falling, -1.0), (empty, -1.0)):
            f.terminal = True  # type: ignore[attr-defined]
            f.direction = d  # type: ignore[attr-defined]
        return [at_edge, falling, empty]

    def coast_apogee(self, state: np.ndarray, t_max: float = 1500.0) -> float:
        """Apogee radius at the edge after a coast from the state (engines off), m.

        The coast flies the lower alpha limit (least drag). A coast that does not reach the
        edge (it falls back, or takes longer than ``t_max``) gives the radius where it peaked
        (below the edge, so below any orbit).
        """
        if state[2] >= self.edge:
            return float(orbit.apogee_radius(state[0], state[1], state[2], self.model.mu))
        rhs = _held(self.dynamics.rates(self.mode), (self.alpha_range[0], 0.0, 0.0))

        def apex(t: float, y: np.ndarray) -> float:
            return y[1]

        apex.terminal = True  # type: ignore[attr-defined]
        apex.direction = -1.0  # type: ignore[attr-defined]
        sol = solve_ivp(rhs, (0.0, t_max), state, method="RK45", rtol=_COAST_RTOL,
                        atol=ATOL, events=[self.events[0], apex])
        if sol.t_events[0].size:
            y = sol.y_events[0][0]
            return float(orbit.apogee_radius(y[0], y[1], y[2], self.model.mu))
        return float(np.max(sol.y[2]))

    def powered_interval(self, state: np.ndarray, span: float) -> Any:
        """Integrate the powered law (controls held from the state) over ``span`` seconds."""
        alpha, eta_ab, eta_r, _, _ = self.powered_controls(state)
        return self.held_interval(state, span, (alpha, eta_ab, eta_r))

    def held_interval(self, state: np.ndarray, span: float,
                      controls: tuple[float, float, float]) -> Any:
        """Integrate Eq. (1) with (alpha, eta_ab, eta_r) held over ``span`` s (dense output)."""
        rhs = _held(self.dynamics.rates(self.mode), controls)
        return solve_ivp(rhs, (0.0, span), state, method="RK45", rtol=RTOL, atol=ATOL,
                         first_step=span, max_step=span, dense_output=True, events=self.events)

    def cutoff_fraction(self, sol: Any, span: float, before: float,
                        target: float | None = None) -> float | None:
        """Where in a burning interval the predicted coast apogee reaches ``target``.

        ``target`` defaults to the orbit's radius; ``before`` is the predicted apogee at the
        interval's start (below it). None when it stays below; else the time from the
        start, found by the secant method on the coast prediction from the interval's dense
        output.
        """
        r_cut = self.r_target if target is None else target
        t_end = float(sol.t[-1])
        after = self.coast_apogee(sol.y[:, -1])
        if after < r_cut:
            return None
        lo, hi, f_lo, f_hi = 0.0, t_end, before - r_cut, after - r_cut
        t = t_end
        for _ in range(8):
            t = lo - f_lo * (hi - lo) / (f_hi - f_lo) if f_hi != f_lo else 0.5 * (lo + hi)
            t = min(max(t, lo), hi)
            f = self.coast_apogee(sol.sol(t)) - r_cut
            if abs(f) < 1.0 or hi - lo < 1e-4:
                break
            if f < 0.0:
                lo, f_lo = t, f
            else:
                hi, f_hi = t, f
        return t

    def predict(self, state: np.ndarray, period: float, t_max: float,
                check_every: int = 16) -> dict[str, float]:
        """The whole climb-out from a state under this law (design model): the end figures.

        Powered in guidance cycles of ``period`` until the coast apogee reaches the orbit,
        then the coast; returns :func:`insertion` at the edge, or ``reached: 0`` and the
        apogee it could reach. The flown law checks the coast apogee at every cycle; the
        prediction checks it every ``check_every`` cycles and, once it is above the orbit,
        finds the first cycle that is by bisection (the coast apogee grows under power, so
        the result is the same) and the cut inside it as the flown law does.
        """
        y = np.asarray(state, float)
        before = self.coast_apogee(y)
        if before >= self.r_target:
            return self._ending(y)
        starts: list[np.ndarray] = [y]
        sols: list[Any] = []
        end: np.ndarray | None = None
        checked = 0  # cycles whose start is known to be below the orbit
        while len(sols) * period < t_max:
            sol = self.powered_interval(starts[-1], period)
            sols.append(sol)
            starts.append(sol.y[:, -1])
            if sol.status == 1:  # edge, fall or empty under power
                end = sol.y[:, -1]
                break
            if len(sols) - checked >= check_every:
                if self.coast_apogee(starts[-1]) >= self.r_target:
                    break
                checked = len(sols)
        last = len(sols)
        if end is not None and self.coast_apogee(starts[-1]) < self.r_target:
            return self._ending(end)
        # the first cycle start above the orbit lies in (checked, last]
        lo, hi = checked, last
        while hi - lo > 1:
            mid = (lo + hi) // 2
            if self.coast_apogee(starts[mid]) >= self.r_target:
                hi = mid
            else:
                lo = mid
        frac = self.cutoff_fraction(sols[lo], period, self.coast_apogee(starts[lo]))
        return self._ending(sols[lo].sol(frac) if frac is not None else starts[hi])

    def _ending(self, cut: np.ndarray) -> dict[str, float]:
        """The figures at the edge after a coast from the cutoff state."""
        end = self._coast_to_edge(cut)
        reached = end[2] >= self.edge - 1.0
        out = insertion(self.model, self.case, end) if reached else {
            "apogee_error_m": float(orbit.apogee_radius(end[0], end[1], end[2], self.model.mu))
            - self.r_target,
            "mass_in_orbit_kg": -math.inf}
        out["reached"] = float(reached)
        return out

    def _coast_to_edge(self, state: np.ndarray) -> np.ndarray:
        if state[2] >= self.edge:
            return np.asarray(state, float)
        rhs = _held(self.dynamics.rates(self.mode), (self.alpha_range[0], 0.0, 0.0))
        sol = solve_ivp(rhs, (0.0, 1500.0), state, method="RK45", rtol=_COAST_RTOL, atol=ATOL,
                        events=self.events)
        return sol.y_events[0][0] if sol.t_events[0].size else sol.y[:, -1]


@dataclass
class ClimbOutResult:
    """The flown climb-out: per-update samples and how it ended."""

    samples: dict[str, np.ndarray]
    success: bool
    message: str
    end: str
    """``orbit``, ``short`` (at the edge below the orbit), ``long`` (above it), ``fell``,
    ``propellant``, ``time_limit``."""
    gamma_c: float
    candidates: list[tuple[float, float]]
    """(climb angle rad, predicted mass in orbit kg) of each candidate."""
    cutoff_time_s: float
    figures: dict[str, float]
    wall_time_s: float


def _measured_drag_scale(model: AscentModel, flown: AscentModel, state: np.ndarray,
                         alpha: float, previous: float, period: float,
                         time_constant: float = 5.0, reset: bool = False) -> float:
    """Flown drag over the model's at the state (an accelerometer on the coast), low-passed.

    On the coast the specific force along the velocity is the drag over the mass; divided by
    the model's it gives the factor between the flown air and the model's. Where the model's
    drag is under 1 N (the edge) the previous value is kept; ``reset`` takes the measurement
    unfiltered (the first one).
    """
    v, _, r, _ = (float(x) for x in state)
    d_model = float(model.aerodynamic_forces(model.flight_condition(v, r), alpha)[1])
    if d_model < 1.0:
        return previous
    d_flown = float(flown.aerodynamic_forces(flown.flight_condition(v, r), alpha)[1])
    if reset:
        return d_flown / d_model
    return _low_pass(previous, d_flown / d_model, period, time_constant)


def _density_ratio(model: AscentModel, flown: AscentModel, state: np.ndarray) -> float:
    """Flown dynamic pressure (air data) over the model's at the state."""
    v, r = float(state[0]), float(state[2])
    q_model = float(model.flight_condition(v, r).dynamic_pressure)
    return float(flown.flight_condition(v, r).dynamic_pressure) / q_model if q_model > 0 else 1.0


def _axial_load(m_: AscentModel, state: np.ndarray, alpha: float, mode: int,
                controls: tuple[float, float]) -> float:
    """The axial load factor of Eq. (6a) of a model at a state under (eta_ab, eta_r), g0."""
    v, _, r, m = (float(x) for x in state)
    f = m_.forces(v, r, alpha, controls[0], controls[1], mode)
    return float(m_.load_factors(f.thrust, f.lift, f.drag, alpha, m)[0])


def _low_pass(previous: float, value: float, period: float, time_constant: float = 5.0) -> float:
    """First-order filter of a measured factor."""
    return previous + min(1.0, period / time_constant) * (value - previous)


def _coast_law(cache: dict[tuple[float, float], ClimbOutLaw], model: AscentModel, case: Case,
               mode: int, gamma_c: float, scale: float, drag: float | None = None
               ) -> ClimbOutLaw:
    """The law on the model with its lift scaled by ``scale`` and its drag by ``drag``.

    ``drag`` defaults to ``scale`` (the measured factor); both are rounded to 0.25 %.
    """
    key = (round(scale / 0.0025) * 0.0025,
           round((scale if drag is None else drag) / 0.0025) * 0.0025)
    if key not in cache:
        scaled = model if key == (1.0, 1.0) else dispersed_model(
            model, Dispersion(lift=key[0], drag=key[1]))
        cache[key] = ClimbOutLaw(scaled, case, mode, gamma_c)
    return cache[key]


def choose_climb_angle(case: Case, model: AscentModel, state: np.ndarray, mode: int,
                       period: float, t_max: float) -> tuple[ClimbOutLaw, list[tuple[float,
                                                                                    float]]]:
    """The climb-out law at the climb angle of the largest predicted mass in orbit.

    Each of the case's candidate angles is predicted; around the best one (between its
    neighbours among the candidates) Brent's bounded method refines the angle to 0.01 deg.
    Returns the law and every (angle, predicted mass in orbit) evaluated.
    """
    from scipy.optimize import minimize_scalar

    evaluated: dict[float, float] = {}

    def mass(gam: float) -> float:
        if gam not in evaluated:
            pred = ClimbOutLaw(model, case, mode, gam).predict(state, period, t_max)
            evaluated[gam] = pred["mass_in_orbit_kg"]
        return evaluated[gam]

    grid = sorted(case.guidance.climbout.flight_path_angles)
    masses = [mass(g) for g in grid]
    k = int(np.argmax(masses))
    if len(grid) > 1 and math.isfinite(masses[k]):
        lo, hi = grid[max(k - 1, 0)], grid[min(k + 1, len(grid) - 1)]
        res = minimize_scalar(lambda g: -mass(float(g)), bounds=(lo, hi), method="bounded",
                              options={"xatol": math.radians(0.01)})
        if -float(res.fun) > masses[k]:
            return (ClimbOutLaw(model, case, mode, float(res.x)),
                    sorted(evaluated.items()))
    return ClimbOutLaw(model, case, mode, grid[k]), sorted(evaluated.items())


AXIAL_BIAS_TIME = 2.0
"""Time constant of the low-passed measured-minus-model axial load of the climb-out, s."""


def climb_out(case: Case, model: AscentModel, flown: AscentModel, start: np.ndarray,
              t0: float, mode: int, sensors: Any = None) -> ClimbOutResult:
    """Fly the climb-out law from ``start`` (V, gamma, r, m) at time ``t0`` to the edge.

    ``model`` is the design model (the predictor's), ``flown`` the flown one. Under power
    the rocket's throttle is closed on the measured axial load: at each cycle the
    accelerometers read the flown vehicle's load under the controls flown until then (times
    1 + the axial-load sensor's error of ``sensors``, a campaign's
    :class:`~ssto_cli.guidance.montecarlo.CampaignSensors`, advanced at its own update rate;
    without it the flown load as it is), and the difference from the model's load under the
    same controls, low-passed (``AXIAL_BIAS_TIME``, the first reading as it is), is taken off
    the limit the model's throttle holds.
    """
    wall = time.perf_counter()
    co = case.guidance.climbout
    period = 1.0 / co.update_rate
    t_max = co.time_limit
    y = np.asarray(start, float)
    law, candidates = choose_climb_angle(case, model, y, mode, period, t_max)
    flown_law = ClimbOutLaw(flown, case, mode, law.gamma_c)  # the flown equations, same events
    rows: list[tuple] = []
    t = t0
    powered = True
    cutoff = math.nan
    end, message = "", ""
    tol = co.apogee_tolerance
    r_target = law.r_target

    def record(t_: float, y_: np.ndarray, alpha: float, eta_ab: float, eta_r: float,
               lift: float, sat: int, predicted: float) -> None:
        rows.append((t_, *y_, alpha, eta_ab, eta_r, mode, CLIMBOUT_CONTROLLER, alpha, sat,
                     lift, predicted - model.earth_radius, r_target - model.earth_radius,
                     math.nan, math.nan, math.nan))

    r_cut = r_target - co.cutoff_margin
    least_drag = 1.0 - co.cutoff_drag_margin
    drag_scale = 1.0
    relit = 0
    coast_laws: dict[tuple[float, float], ClimbOutLaw] = {}
    # the sensors' updates a cycle (their noise advanced at its own rate)
    sensor_steps = max(1, round(period / case.guidance.update_period))
    held: tuple[float, float, float] | None = None  # (alpha, eta_ab, eta_r) flown under power
    axial_bias = 0.0
    while True:
        if sensors is not None:
            for _ in range(sensor_steps):
                sensors.update(t, y)
        if powered:  # air data: the flown density over the model's; the cut on the least drag
            drag_scale = _low_pass(drag_scale, _density_ratio(model, flown, y), period)
            coast = _coast_law(coast_laws, model, case, mode, law.gamma_c, drag_scale,
                               drag_scale * least_drag)
            # accelerometers: the measured axial load under the controls flown until now
            # (the first cycle: the model's at this state) against the model's
            a_controls = held if held is not None else law.powered_controls(y)[:3]
            error = 0.0 if sensors is None else sensors.error("axial_load")
            measured = (_axial_load(flown, y, a_controls[0], mode, a_controls[1:])
                        * (1.0 + error))
            bias = measured - _axial_load(model, y, a_controls[0], mode, a_controls[1:])
            axial_bias = bias if held is None else _low_pass(axial_bias, bias, period,
                                                             AXIAL_BIAS_TIME)
            law.axial_bias = axial_bias
            predicted = coast.coast_apogee(y)
            if predicted >= r_cut:
                powered, cutoff = False, t
        if not powered:  # accelerometers: the flown drag over the model's
            # the first coast cycle takes the measurement as it is: the estimate under power
            # (air data) is of the density alone, not of the drag
            drag_scale = _measured_drag_scale(model, flown, y, law.alpha_range[0], drag_scale,
                                              period, reset=cutoff == t)
            coast = _coast_law(coast_laws, model, case, mode, law.gamma_c, drag_scale)
            predicted = coast.coast_apogee(y)
            if predicted < law.edge:  # the coast would fall back: the engines relit
                powered, relit = True, relit + 1
                coast = _coast_law(coast_laws, model, case, mode, law.gamma_c, drag_scale,
                                   drag_scale * least_drag)
                predicted = coast.coast_apogee(y)
        if powered:
            alpha, eta_ab, eta_r, lift, sat = law.powered_controls(y)
        else:
            alpha, eta_ab, eta_r, lift, sat = law.alpha_range[0], 0.0, 0.0, 0.0, -1
            if predicted < r_target - 0.25 * tol:  # vernier: raise the apogee to the orbit
                # ... as predicted with the least drag, so it ends low-biased; lit again
                # when that prediction is a quarter of the tolerance short, as the drag left
                # to the edge (so the bias) shrinks
                vernier = _coast_law(coast_laws, model, case, mode, law.gamma_c, drag_scale,
                                     drag_scale * least_drag)
                vernier_before = vernier.coast_apogee(y)
                if vernier_before < r_target - 0.25 * tol:
                    eta_r = co.vernier_throttle
        record(t, y, alpha, eta_ab, eta_r, lift, sat, predicted)
        held = (alpha, eta_ab, eta_r)
        if t - t0 >= t_max:
            end, message = "time_limit", f"climb-out time limit {t_max:.0f} s reached"
            break
        span = period
        cut_inside = False  # the cut (or the vernier's end) set inside this cycle
        if powered or eta_r > 0.0:
            # the cycle ahead predicted: the cut (or the vernier's end) inside it if it crosses
            if powered:
                coast.axial_bias = axial_bias
                pred, cutter, target = coast.powered_interval(y, period), coast, r_cut
            else:
                pred = vernier.held_interval(y, period, (alpha, eta_ab, eta_r))
                cutter, target = vernier, r_target
            if pred.status == 0:
                frac = cutter.cutoff_fraction(pred, period,
                                              predicted if powered else vernier_before, target)
                if frac is not None:
                    span, cut_inside = max(frac, 1e-3), True
        rhs = _held(flown_law.dynamics.rates(mode), (alpha, eta_ab, eta_r))
        t_next = t + span
        span = t_next - t  # the step as the integrator sees it (t + span rounds)
        sol = solve_ivp(rhs, (t, t_next), y, method="RK45", rtol=RTOL, atol=ATOL,
                        first_step=span, max_step=span, events=flown_law.events)
        if sol.status == 1:
            k = next(i for i, te in enumerate(sol.t_events) if te.size)
            t, y = float(sol.t_events[k][0]), sol.y_events[k][0]
            record(t, y, alpha, eta_ab, eta_r, lift, sat, law.coast_apogee(y))
            end = ("edge", "fell", "propellant")[k]
            break
        t, y = float(sol.t[-1]), sol.y[:, -1]
        if cut_inside and powered:
            powered, cutoff = False, t
    samples = {n: np.array([row[i] for row in rows], float) for i, n in enumerate(_SAMPLE_NAMES)}
    figures: dict[str, float] = {"measured_drag_scale": drag_scale, "relights": float(relit)}
    if end == "edge":
        figures.update(insertion(model, case, y))
        err = figures["apogee_error_m"]
        if abs(err) <= tol:
            end, success = "orbit", True
            message = (f"reached the edge of the atmosphere at t = {t:.1f} s on the transfer to "
                       f"the orbit: apogee {err:+.0f} m from it, insertion burn "
                       f"{figures['insertion_delta_v_m_s']:.1f} m/s, "
                       f"{figures['mass_in_orbit_kg']:.0f} kg in orbit")
        else:
            end, success = ("short" if err < 0 else "long"), False
            message = (f"the orbit cannot be reached from the climb-out start: at the edge "
                       f"(t = {t:.1f} s) the apogee is {abs(err) / 1852.0:.1f} n.mi. "
                       f"{'below' if err < 0 else 'above'} it (tolerance "
                       f"{tol / 1852.0:.2f} n.mi.)")
    else:
        success = False
        apo = float(orbit.apogee_radius(y[0], y[1], y[2], model.mu))
        figures["apogee_error_m"] = apo - r_target
        if not message:
            message = {"fell": f"the climb-out fell back into the atmosphere at t = {t:.1f} s",
                       "propellant": f"propellant exhausted in the climb-out at t = {t:.1f} s",
                       }.get(end, end)
            message += ": the orbit cannot be reached from the climb-out start"
    return ClimbOutResult(samples, success, message, end, law.gamma_c, candidates, cutoff,
                          figures, time.perf_counter() - wall)


@dataclass
class OrbitOutcome:
    """A guided flight to orbit: the tracked ascent, the climb-out and the two joined."""

    tracking: GuideOutcome
    climbout: ClimbOutResult | None
    arrays: dict[str, np.ndarray]
    constraints: dict[str, dict[str, float]]
    climbout_constraints: dict[str, dict[str, float]]
    start_mach: float
    success: bool
    message: str
    end: str
    handover_checks: list[tuple[float, float]] = dataclasses.field(default_factory=list)
    """(time s, predicted mass in orbit kg) of each hand-over check (``start: predicted``)."""


def climbout_start_mach(case: Case, slow_end_mach: float) -> float:
    """The Mach number the constraint tracking is flown to (the latest hand-over)."""
    start = case.guidance.climbout.start
    if start in ("slow-end", "predicted"):
        return slow_end_mach
    return min(float(start), slow_end_mach)


def predicted_handover(case: Case, model: AscentModel, flown: AscentModel,
                       samples: dict[str, np.ndarray]) -> tuple[int, list[tuple[float, float]]]:
    """Where the climb-out takes over with ``start: predicted``: a sample index of the tracking.

    From ``target.final_mach`` on, every ``handover_interval`` seconds of the tracked flight,
    the climb-out from the state is predicted (the best of the candidate climb angles: all of
    them at the first check, then the best one's neighbours on the candidate list); the
    climb-out takes over at the first check whose predicted mass in orbit is below the
    previous check's, so the decision at a time uses only the states flown until then.
    Returns the index (the last sample when the prediction never falls) and the (time s,
    predicted mass in orbit kg) of each check.
    """
    co = case.guidance.climbout
    period = 1.0 / co.update_rate
    t = samples["time"]
    y = np.stack([samples[k] for k in ("velocity", "flight_path_angle", "radius", "mass")])
    mach = np.asarray(flown.flight_condition(y[0], y[2]).mach)
    grid = sorted(co.flight_path_angles)
    first = int(np.argmax(mach >= case.target.final_mach * (1.0 - 1e-9)))
    checks: list[tuple[float, float]] = []
    best_k: int | None = None
    next_t = t[first]
    for i in range(first, t.size):
        if t[i] < next_t - 1e-9:
            continue
        next_t = t[i] + co.handover_interval
        mode = int(samples["mode"][i])
        tried = range(len(grid)) if best_k is None else range(max(best_k - 1, 0),
                                                              min(best_k + 2, len(grid)))
        masses = {k: ClimbOutLaw(model, case, mode, grid[k]).predict(
            y[:, i], period, co.time_limit)["mass_in_orbit_kg"] for k in tried}
        best_k = max(masses, key=masses.__getitem__)
        checks.append((float(t[i]), masses[best_k]))
        if len(checks) > 1 and checks[-1][1] < checks[-2][1]:
            return i, checks
    return t.size - 1, checks


def _reached(case: Case, flown: AscentModel, samples: dict[str, np.ndarray]) -> bool:
    """Whether the tracked flight reached the case's final Mach number (where checks begin)."""
    if not samples or samples["time"].size == 0:
        return False
    mach = flown.flight_condition(samples["velocity"][-1], samples["radius"][-1]).mach
    return bool(float(mach) >= case.target.final_mach)


def _fell(checks: list[tuple[float, float]]) -> bool:
    """Whether the hand-over checks stopped at a fall of the predicted mass in orbit."""
    return len(checks) > 1 and checks[-1][1] < checks[-2][1]


def handover_samples(case: Case, model: AscentModel, flown: AscentModel, success: bool,
                     samples: dict[str, np.ndarray]
                     ) -> tuple[dict[str, np.ndarray], list[tuple[float, float]]] | None:
    """The tracked flight's samples up to the climb-out start, and the hand-over checks.

    ``success``: whether the tracking reached its end (the slow solution's end with
    ``start: predicted``). With ``start: predicted`` a tracking that failed after the
    predicted mass in orbit began to fall is cut there as a successful one is: the hand-over
    decided at that time uses only the states flown until then, so the failure after it would
    not have been flown. None when the tracking failed before the climb-out would take over.
    """
    if case.guidance.climbout.start != "predicted":
        return (samples, []) if success else None
    if not (success or _reached(case, flown, samples)):
        return None
    k, checks = predicted_handover(case, model, flown, samples)
    if not (success or _fell(checks)):
        return None
    return {name: v[:k + 1] for name, v in samples.items()}, checks


def guide_to_orbit(case: Case, model: AscentModel, *, steps: int = 240,
                   progress: Callable[[str, Any], None] | None = None,
                   slow: Any = None) -> OrbitOutcome:
    """Fly the case from its initial state to the edge of the atmosphere and into orbit.

    The case's guidance law (tracker or composite) to the climb-out start, then
    :func:`climb_out`. The flight ends with the insertion figures at the edge.
    """
    if slow is None:
        slow = reduced_trajectory(
            case, model, order=case.guidance.manifold_order, steps=steps,
            progress=None if progress is None else (lambda k, n: progress("manifold", (k, n))))
    slow_end = float(slow.arrays["mach"][-1])
    start_mach = climbout_start_mach(case, slow_end)
    # the tracking part: the case flown to the climb-out start
    tracked = dataclasses.replace(case, target=dataclasses.replace(case.target,
                                                                   final_mach=start_mach))
    if not start_mach > case.initial.mach:
        raise ValueError(f"the climb-out starts at M {start_mach:.2f}, not above the initial "
                         f"M {case.initial.mach:g}")
    part = guide(tracked, model, steps=steps, progress=progress, slow=slow)
    f = part.flight
    flown = dispersed_model(model, case.guidance.dispersion)
    taken = handover_samples(case, model, flown, f.success, f.samples)
    if taken is None:
        return OrbitOutcome(part, None, part.arrays, part.constraints, {}, start_mach, False,
                            f"{f.message} (before the climb-out start, M {start_mach:.2f})",
                            f.end)
    s, checks = taken
    if case.guidance.climbout.start == "predicted":
        arrays = flight_arrays(flown, s, guidance_model=model)
        part = dataclasses.replace(part, arrays=arrays,
                                   constraints=constraint_report(case, arrays),
                                   tracking=tracking_figures(case, arrays))
        start_mach = float(flown.flight_condition(s["velocity"][-1], s["radius"][-1]).mach)
    state = np.array([s[k][-1] for k in ("velocity", "flight_path_angle", "radius", "mass")])
    mode = int(s["mode"][-1])
    if progress is not None:
        progress("climbout", (float(s["time"][-1]), start_mach))
    co = climb_out(case, model, flown, state, float(s["time"][-1]), mode)
    joined = {k: np.concatenate([s[k], co.samples[k][1:]]) for k in s}
    arrays = flight_arrays(flown, joined, guidance_model=model)
    climb = flight_arrays(flown, co.samples, guidance_model=model)
    return OrbitOutcome(part, co, arrays, constraint_report(case, arrays),
                        constraint_report(case, climb), start_mach, co.success, co.message,
                        co.end, checks)


def orbit_summary(case: Case, outcome: OrbitOutcome) -> dict[str, Any]:
    """The figures a flight to orbit adds to a guide result: key -> value.

    Their units and meanings are in :data:`ssto_cli.results.quantities.FIGURES` under the
    same keys; a group (per limit) is a dict of values in the value's place.
    """
    co = outcome.climbout
    fig = co.figures if co is not None else {}
    a = outcome.arrays
    nan = math.nan

    def get(key: str) -> float:
        return float(fig.get(key, nan))

    t, mach = a["time"], a["mach"]
    above = np.nonzero(mach >= case.target.final_mach * (1.0 - 1e-9))[0]
    t_final = nan
    if above.size:
        i = int(above[0])
        t_final = float(t[0]) if i == 0 else float(np.interp(
            case.target.final_mach, mach[i - 1:i + 1], t[i - 1:i + 1]))
    climb = a["time"] >= (co.samples["time"][0] if co is not None else math.inf)
    out: dict[str, Any] = {
        "mass_in_orbit_kg": get("mass_in_orbit_kg"),
        "apogee_error_m": get("apogee_error_m"),
        "apogee_altitude_m": get("apogee_altitude_m"),
        "perigee_altitude_m": get("perigee_altitude_m"),
        "insertion_delta_v_m_s": get("insertion_delta_v_m_s"),
        "mass_at_edge_kg": get("mass_at_edge_kg"),
        "time_to_final_mach_s": t_final,
        "time_to_edge_s": float(t[-1]) if outcome.success else nan,
        "climbout_start_mach": outcome.start_mach,
        "climbout_flight_path_angle": co.gamma_c if co is not None else nan,
        "climbout_measured_drag_scale": get("measured_drag_scale"),
        "climbout_candidates": (
            "; ".join(f"{math.degrees(g):.2f} deg: {m:.0f} kg" for g, m in co.candidates)
            if co is not None else ""),
        "climbout_handover_checks": "; ".join(f"t {tc:.0f} s: {mc:.0f} kg"
                                              for tc, mc in outcome.handover_checks),
        "climbout_cutoff_time_s": co.cutoff_time_s if co is not None else nan,
        "climbout_wall_time_s": co.wall_time_s if co is not None else nan,
        "climbout_max_throttle_rocket": (
            float(np.max(a["throttle_rocket"][climb])) if climb.any() else nan),
    }
    cons = outcome.climbout_constraints
    if cons:
        out["climbout_max_overshoot"] = {k: v["max_overshoot"] for k, v in cons.items()}
    return out
