"""Closed-loop flight of the full model (Eq. 1) under the guidance law, with ``solve_ivp``.

The flight runs from the case's initial state in guidance updates of 1/``update_rate``
seconds. At each update the supervisor decides the controller, mode and throttles
(:meth:`ssto_cli.guidance.law.Guidance.decide`); over the update interval Eq. (1) is integrated by
``scipy.integrate.solve_ivp`` (RK45, rtol 1e-9) with the angle of attack held from the update
(sample and hold) or the fast law evaluated at every right-hand-side call (continuous). Each
interval is one ``solve_ivp`` call, so the held control is exactly piecewise constant and the
integrator never steps across a control jump.

Events end the flight (terminal, located by ``solve_ivp`` to its tolerance):

* Mach ``target.final_mach`` reached (success);
* the propellant exhausted (mass at the dry mass);
* altitude out of bounds (below sea level or above the edge of the atmosphere);

and between updates the flight also ends when the angle of attack has been saturated for
longer than ``guidance.saturation_timeout`` (an unstable or overdriven loop), or past the time
limit (three times the slow trajectory's time to the final Mach number).

The right-hand side is the model's Eq. (1) compiled with CasADi (:mod:`ssto_cli.numerics.compiled`),
the same expressions the optimizer uses.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

import casadi as ca
import numpy as np

from ssto_cli.guidance import interval as rk45
from ssto_cli.guidance.fast import atmosphere_outputs, axial_load
from ssto_cli.guidance.functions import ModelFunctions
from ssto_cli.guidance.interval import held_interval
from ssto_cli.guidance.law import CONTROLLER_CODES, Command, Decision, Guidance
from ssto_cli.model.case import Case
from ssto_cli.model.dispersion import dispersed_model, flown_parameters
from ssto_cli.model.dynamics import AscentModel
from ssto_cli.numerics.compiled import Compiled
from ssto_cli.reduced.reduce import ReducedTrajectory, SlowManifold, reduced_trajectory

__all__ = [
    "Flight", "GuideOutcome", "Sensors", "constraint_report", "flight_arrays", "fly", "fly_case",
    "guide", "tracking_figures",
]

RTOL = 1e-9
ATOL = np.array([1e-7, 1e-10, 1e-5, 1e-5])
"""Absolute tolerances of (V m/s, gamma rad, r m, m kg)."""

TIME_LIMIT_FACTOR = 3.0
"""The flight fails past this multiple of the slow trajectory's time to the final Mach."""


class CompiledDynamics:
    """Eq. (1) and the Mach number, compiled per engine mode."""

    def __init__(self, model: AscentModel, native_directory: Path | None = None) -> None:
        self.model = model
        self.functions = ModelFunctions(model, native_directory)
        self._rates: dict[int, Compiled] = {}
        self._steps: dict[int, Compiled] = {}

        def mach(m: AscentModel) -> tuple[list[ca.SX], list[ca.SX]]:
            x = ca.SX.sym("x", 4)
            return [x], [m.flight_condition(x[0], x[2]).mach]

        self.mach = self.functions.function("mach", mach)

    def rates(self, mode: int) -> Compiled:
        if mode not in self._rates:
            def build(m: AscentModel) -> tuple[list[ca.SX], list[ca.SX]]:
                x, u = ca.SX.sym("x", 4), ca.SX.sym("u", 3)
                return [x, u], [_rate_function(m, mode)(x, u)]

            self._rates[mode] = self.functions.function(f"rates_{mode}", build)
        return self._rates[mode]

    def step(self, mode: int) -> Compiled:
        """One Dormand-Prince 5(4) step of Eq. (1) at held controls, compiled.

        Inputs (y, u, h); output (y_new, error norm, Mach at y_new, q, q1, q2, Q, Q1, Q2 at
        y_new, axial load at y_new and u, E at y_new): the step and the error estimate of
        ``scipy.integrate.RK45`` (same tableau, error norm RMS of err / (atol + rtol max(|y|,
        |y_new|)), accepted below 1), so an accepted step is the step solve_ivp takes over an
        update interval when its first step spans it; the Mach number is :attr:`mach`'s
        expression at y_new, the air data (q, Q and their altitude derivatives) and the axial
        load :class:`~ssto_cli.guidance.fast.OutputModels`' expressions there, which the next
        update reads (one compiled call an update where there were three), and E the model's
        ``specific_energy`` there (the key of those values).
        """
        if mode not in self._steps:
            def build(m: AscentModel) -> tuple[list[ca.SX], list[ca.SX]]:
                y, u, h = ca.SX.sym("y", 4), ca.SX.sym("u", 3), ca.SX.sym("h")
                f = _rate_function(m, mode)
                k = [f(y, u)]
                for i in range(1, len(rk45.B)):  # scipy's RK45 tableau (guidance.interval)
                    dy = sum(float(rk45.A[i, j]) * k[j] for j in range(i)
                             if rk45.A[i, j] != 0.0)
                    k.append(f(y + h * dy, u))
                y_new = y + h * sum(float(b) * kk for b, kk in zip(rk45.B, k, strict=True)
                                    if b != 0.0)
                k.append(f(y_new, u))
                err = h * sum(float(e) * kk for e, kk in zip(rk45.E, k, strict=True)
                              if e != 0.0)
                scale = ATOL + ca.fmax(ca.fabs(y), ca.fabs(y_new)) * RTOL
                norm = ca.norm_2(err / scale) / math.sqrt(4.0)
                mach = m.flight_condition(y_new[0], y_new[2]).mach
                energy = m.specific_energy(y_new[0], y_new[2])
                air = atmosphere_outputs(m, y_new[2], energy)
                axial = axial_load(m, y_new[0], y_new[2], y_new[3], u[0], u[1], u[2], mode)
                return [y, u, h], [ca.vertcat(y_new, norm, mach, air, axial, energy)]

            self._steps[mode] = self.functions.function(f"dp5_step_{mode}", build, cse=True)
        return self._steps[mode]


def _rate_function(model: AscentModel, mode: int) -> Callable[[ca.SX, ca.SX], ca.SX]:
    """Eq. (1) in an engine mode: (x, u) -> the rates, as SX expressions."""

    def rates(x: ca.SX, u: ca.SX) -> ca.SX:
        return ca.vertcat(*model.rates(x[0], x[1], x[2], x[3], u[0], u[1], u[2], mode))

    return rates


@dataclass
class Flight:
    """A guided flight: per-update samples and how it ended."""

    samples: dict[str, np.ndarray]
    success: bool
    message: str
    end: str
    """``final_mach``, ``propellant``, ``altitude_low``, ``altitude_high``, ``saturation``,
    ``time_limit`` or ``integration``."""
    updates: int
    rhs_evaluations: int
    wall_time_s: float
    saturation_time_s: float
    longest_saturation_s: float
    switches: list[tuple[float, float, str]] = field(default_factory=list)
    """(time s, Mach, what) of each controller and engine-mode change."""


def _events(case: Case, model: AscentModel, dyn: CompiledDynamics) -> list[Callable]:
    re = model.earth_radius
    final_mach = case.target.final_mach
    dry = case.vehicle.dry_mass
    edge = case.target.atmosphere_edge

    def mach(t: float, y: np.ndarray) -> float:
        return float(dyn.mach.first(y)[0]) - final_mach

    def propellant(t: float, y: np.ndarray) -> float:
        return y[3] - dry

    def altitude_low(t: float, y: np.ndarray) -> float:
        return y[2] - re

    def altitude_high(t: float, y: np.ndarray) -> float:
        return re + edge - y[2]

    for f, direction in ((mach, 1.0), (propellant, -1.0), (altitude_low, -1.0),
                         (altitude_high, -1.0)):
        f.terminal = True  # type: ignore[attr-defined]
        f.direction = direction  # type: ignore[attr-defined]
    return [mach, propellant, altitude_low, altitude_high]


_EVENT_NAMES = ("final_mach", "propellant", "altitude_low", "altitude_high")


def fly(case: Case, model: AscentModel, guidance: Guidance, *, time_limit: float,
        progress: Callable[[float, float], None] | None = None,
        sensors: Sensors | None = None, compiled_step: bool = True) -> Flight:
    """Fly the case's initial state under ``guidance`` until an event ends the flight.

    Parameters
    ----------
    case, model
        The case and the flown equations of motion.
    guidance
        The guidance law (fresh: it keeps the supervisor's state).
    time_limit
        Longest flight, s.
    progress
        Called after each update with (time s, Mach).
    sensors
        Measurement errors: at each update ``sensors.update(t, y)`` is told the true state
        and the guidance is given ``sensors.navigate(y)`` (the navigation state) instead of
        the true one (default: the true state).
    compiled_step
        Sample and hold: integrate each update interval by one compiled Dormand-Prince step
        (:meth:`CompiledDynamics.step`); where that step would be rejected or an event
        falls inside the interval, ``solve_ivp``'s result, computed without scipy where its
        one step is accepted (:func:`ssto_cli.guidance.interval.held_interval`, bit for bit)
        and by ``solve_ivp`` otherwise; False: every interval by ``solve_ivp`` (the same
        steps, to rounding; the reference path).
    """
    start = time.perf_counter()
    g = case.guidance
    period = g.update_period
    continuous = g.update == "continuous"
    # the flown model's functions in machine code where they serve more than one flight:
    # the guidance's own model (a nominal flight) or a campaign run's (its numbers an input)
    from ssto_cli.reduced.cache import native_directory

    dyn = CompiledDynamics(model, native_directory() if model is guidance.model
                           or flown_parameters(model) is not None else None)
    events = _events(case, model, dyn)
    # the flown vehicle's outputs the air data and accelerometers read at the true state:
    # given the step's values at its end
    truth = guidance.measured.at_true_state if guidance.measured is not None else None
    if truth is not None and truth.model is not model:
        truth = None
    ic = case.initial
    # the state as a tuple of floats (the compiled step reads and writes floats)
    y: tuple[float, ...] = tuple(np.array([ic.velocity, ic.flight_path_angle,
                                           model.earth_radius + ic.altitude, ic.mass]).tolist())
    t = 0.0
    rows: list[tuple] = []
    nfev = 0
    sat_time = sat_run = longest = 0.0
    switches: list[tuple[float, float, str]] = []
    last: Decision | None = None
    end, message = "", ""
    mach_next: float | None = None  # the Mach number at y, when the step ahead computed it
    final_mach, dry = case.target.final_mach, case.vehicle.dry_mass
    r_low, r_high = model.earth_radius, model.earth_radius + case.target.atmosphere_edge
    steps: dict[int, Compiled] = {}  # the compiled step of each engine mode

    def record(t_: float, y_: tuple[float, ...], d: Decision, c: Command) -> None:
        rows.append((t_, *y_, c.alpha, d.eta_ab, d.eta_r, d.mode, CONTROLLER_CODES[d.controller],
                     c.alpha_wanted, c.saturated, c.lift, c.output, c.reference,
                     c.slow.altitude, c.slow.flight_path_angle, c.slow.velocity))

    def ended(t_: float, y_: tuple[float, ...], end_: str, d: Decision, c: Command,
              mach: float) -> str:
        """Record the flight's last sample, at the event that ended it; its message."""
        c_end = guidance.command((y_[0], y_[1], y_[2], y_[3]), d)
        record(t_, y_, d, c_end if continuous else
               Command(c.alpha, c.alpha_wanted, c.saturated, c.lift, c_end.output,
                       c_end.reference, c_end.slow))
        return {
            "final_mach": f"reached M {case.target.final_mach:g} at t = {t_:.1f} s",
            "propellant": f"propellant exhausted at t = {t_:.1f} s, M {mach:.2f}",
            "altitude_low": f"altitude fell to sea level at t = {t_:.1f} s",
            "altitude_high": (f"climbed out of the atmosphere at t = {t_:.1f} s, "
                              f"M {mach:.2f}"),
        }[end_]

    while True:
        state = (y[0], y[1], y[2], y[3])
        if sensors is not None:
            sensors.update(t, y)
            state = sensors.navigate(y)
        d = guidance.decide(t, state)
        mach = dyn.mach.call(*y)[0] if mach_next is None else mach_next
        mach_next = None
        if last is not None and d.controller != last.controller:
            switches.append((t, mach, f"controller {last.controller} -> {d.controller}"))
        if last is not None and d.mode != last.mode:
            switches.append((t, mach, f"engine mode {last.mode} -> {d.mode}"))
        last = d
        c = guidance.command(state, d)
        guidance.flown(c.alpha)
        rows.append((t, *y, c.alpha, d.eta_ab, d.eta_r, d.mode,  # record(t, y, d, c) inline
                     CONTROLLER_CODES[d.controller], c.alpha_wanted, c.saturated, c.lift,
                     c.output, c.reference, c.slow.altitude, c.slow.flight_path_angle,
                     c.slow.velocity))
        if c.saturated:
            sat_run += period
            sat_time += period
            longest = max(longest, sat_run)
            if sat_run > g.saturation_timeout + 1e-9:
                end = "saturation"
                side = "upper" if c.saturated > 0 else "lower"
                lim = guidance.alpha_range[1 if c.saturated > 0 else 0]
                message = (f"angle of attack saturated at the {side} limit "
                           f"{math.degrees(lim):.3g} deg for more than {g.saturation_timeout:g} s "
                           f"(t = {t:.1f} s, M {mach:.2f}; command "
                           f"{math.degrees(c.alpha_wanted):.3g} deg): the loop cannot follow "
                           "the reference with these gains")
                break
        else:
            sat_run = 0.0
        if t >= time_limit:
            end = "time_limit"
            message = f"time limit {time_limit:.0f} s reached at M {mach:.2f}"
            break
        held = None if continuous else (c.alpha, d.eta_ab, d.eta_r)  # sample and hold
        t_next = (len(rows)) * period  # the k-th update is at k * period (no drift)
        span = t_next - t
        if compiled_step and not continuous:
            # the compiled Dormand-Prince step; solve_ivp only when it would reject the step
            # or an event falls inside the interval
            assert held is not None  # sample and hold: set above
            step = steps.get(d.mode)
            if step is None:
                step = steps[d.mode] = dyn.step(d.mode)
            out = step.call(*y, *held, span)
            y_new, mach_new = out[:4], out[5]
            # no event inside the interval (the events of _events, their directions):
            # Mach not up through the final one, mass not down to the dry mass, the radius
            # not down to the ground nor up to the edge
            if out[4] < 1.0 and not (
                    mach - final_mach <= 0.0 <= mach_new - final_mach
                    or y[3] - dry >= 0.0 >= y_new[3] - dry
                    or y[2] - r_low >= 0.0 >= y_new[2] - r_low
                    or r_high - y[2] >= 0.0 >= r_high - y_new[2]):
                nfev += 7
                t, y, mach_next = t_next, y_new, mach_new
                if truth is not None:
                    truth.known_at(y, out[6:12], out[12], c.alpha, d.mode, d.eta_ab, d.eta_r,
                                   out[13])
                if progress is not None:
                    progress(t, mach)
                continue
        rates = dyn.rates(d.mode)

        def rhs(_t: float, yy: np.ndarray, d: Decision = d, rates: Compiled = rates,
                u: tuple | None = held) -> np.ndarray:
            if u is None:  # the law evaluated at every step of the integrator
                cc = guidance.command((yy[0], yy[1], yy[2], yy[3]) if sensors is None
                                      else sensors.navigate(yy), d)
                return rates.first(yy, (cc.alpha, d.eta_ab, d.eta_r))
            return rates.first(yy, u)

        if compiled_step and held is not None:
            # what solve_ivp returns over the interval, without importing scipy.integrate
            # where its one step is accepted (the last interval's event, the usual case)
            one = held_interval(rhs, t, t_next, y, RTOL, ATOL, events)
            if one is not None:
                nfev += one.nfev
                if one.event is None:
                    t, y = one.t, one.y
                    if progress is not None:
                        progress(t, mach)
                    continue
                t, y, end = one.t, one.y, _EVENT_NAMES[one.event]
                message = ended(t, y, end, d, c, mach)
                break
        from scipy.integrate import solve_ivp  # (0.4 s of imports: only where needed)

        sol = solve_ivp(rhs, (t, t_next), np.array(y), method="RK45", rtol=RTOL, atol=ATOL,
                        first_step=span, max_step=span, events=events)
        nfev += sol.nfev
        if sol.status == -1:
            end, message = "integration", f"integration failed at t = {t:.1f} s: {sol.message}"
            break
        if sol.status == 1:
            k = next(i for i, te in enumerate(sol.t_events) if te.size)
            t = float(sol.t_events[k][0])
            y = tuple(sol.y_events[k][0].tolist())
            end = _EVENT_NAMES[k]
            message = ended(t, y, end, d, c, mach)
            break
        t, y = float(sol.t[-1]), tuple(sol.y[:, -1].tolist())
        if progress is not None:
            progress(t, mach)
    names = ("time", "velocity", "flight_path_angle", "radius", "mass", "alpha",
             "throttle_airbreather", "throttle_rocket", "mode", "controller", "alpha_command",
             "saturated", "lift_command", "output", "output_reference", "slow_altitude",
             "slow_flight_path_angle", "slow_velocity")
    arr = np.array(rows, dtype=float)
    samples = {n: arr[:, i] for i, n in enumerate(names)}
    return Flight(samples, end == "final_mach", message, end, len(rows), nfev,
                  time.perf_counter() - start, sat_time, longest, switches)


def flight_arrays(model: AscentModel, samples: dict[str, np.ndarray],
                  guidance_model: AscentModel | None = None) -> dict[str, np.ndarray]:
    """Trajectory arrays of a flight (named as in :data:`ssto_cli.results.quantities.QUANTITIES`).

    ``model`` is the flown one; ``guidance_model`` (default: the same) the one the slow
    manifold was computed on, for ``slow_dynamic_pressure``.
    """
    s = samples
    v, gam, r, m, alpha = (s["velocity"], s["flight_path_angle"], s["radius"], s["mass"],
                           s["alpha"])
    fc = model.flight_condition(v, r)
    modes = s["mode"].astype(int)
    n = len(v)
    lift, drag, thrust = np.zeros(n), np.zeros(n), np.zeros(n)
    for k in sorted(set(modes.tolist())):  # np.unique imports numpy.ma
        sel = modes == k
        f = model.forces(v[sel], r[sel], alpha[sel], s["throttle_airbreather"][sel],
                         s["throttle_rocket"][sel], int(k))
        lift[sel], drag[sel], thrust[sel] = f.lift, f.drag, f.thrust
    axial, normal = model.load_factors(thrust, lift, drag, alpha, m)
    r_s = model.earth_radius + s["slow_altitude"]
    e = model.specific_energy(v, r)
    planned = guidance_model or model
    slow_q = planned.atmosphere.density(s["slow_altitude"]) * (e + model.mu / r_s)
    out = {
        "time": s["time"], "altitude": r - model.earth_radius, "speed": v,
        "flight_path_angle": gam, "mass": m, "energy": e, "mach": fc.mach,
        "dynamic_pressure": fc.dynamic_pressure, "heating": model.heating_rate(v, r),
        "axial_load": axial, "normal_load": normal, "alpha": alpha, "lift": lift,
        "throttle_airbreather": s["throttle_airbreather"],
        "throttle_rocket": s["throttle_rocket"],
        "slow_altitude": s["slow_altitude"], "slow_flight_path_angle": s["slow_flight_path_angle"],
        "slow_dynamic_pressure": slow_q,
    }
    for name in ("mode", "controller", "alpha_command", "saturated", "lift_command", "output",
                 "output_reference"):
        out[name] = s[name]
    return out


def constraint_report(case: Case, arrays: dict[str, np.ndarray]) -> dict[str, dict[str, float]]:
    """Per limit: largest value, relative overshoot above the limit and time spent above it.

    A limit the case leaves off has its largest value but no overshoot or time (NaN). The
    samples are the guidance updates (and the final event); the time above a limit counts
    each sample interval whose starting sample is above it.
    """
    t = arrays["time"]
    dt = np.diff(t, append=t[-1])
    out = {}
    for name in ("dynamic_pressure", "axial_load", "normal_load", "heating"):
        c = case.constraints.by_name(name)
        values = np.abs(arrays[name])
        peak = float(values.max())
        over = values > c.limit
        out[name] = {
            "limit": c.limit, "enabled": c.enabled, "max": peak,
            "max_overshoot": max(0.0, peak / c.limit - 1.0) if c.enabled else math.nan,
            "time_over_limit_s": float(dt[over].sum()) if c.enabled else math.nan,
        }
    return out


@dataclass
class GuideOutcome:
    """A guided flight with the slow trajectory its guidance followed."""

    flight: Flight
    arrays: dict[str, np.ndarray]
    constraints: dict[str, dict[str, float]]
    slow: ReducedTrajectory
    manifold_time_s: float
    tracking: dict[str, float]


def tracking_figures(case: Case, arrays: dict[str, np.ndarray]) -> dict[str, float]:
    """How well the flight follows the slow manifold and its controller's reference.

    RMS and largest altitude difference from the slow manifold over the whole flight and
    after the initial transient (five closed-loop time constants 1/(zeta omega_n) of the
    slowest controller gain in the case); RMS relative output error of the flown
    controller against its reference after the transient.
    """
    t = arrays["time"]
    dh = arrays["altitude"] - arrays["slow_altitude"]
    g = case.guidance
    settle = max(5.0 / (c.zeta * c.omega_n) for c in (g.altitude, g.dynamic_pressure,
                                                        g.heating, g.axial_load))
    late = t >= min(settle, t[-1])
    ref = arrays["output_reference"]
    rel = (arrays["output"] - ref) / np.where(np.abs(ref) > 0, np.abs(ref), 1.0)
    return {
        "settling_time_s": settle,
        "rms_altitude_error_m": float(np.sqrt(np.mean(dh**2))),
        "max_altitude_error_m": float(np.max(np.abs(dh))),
        "rms_altitude_error_settled_m": float(np.sqrt(np.mean(dh[late] ** 2))),
        "rms_output_error_settled": float(np.sqrt(np.mean(rel[late] ** 2))),
    }


def guide(case: Case, model: AscentModel, *, steps: int = 240,
          progress: Callable[[str, Any], None] | None = None,
          slow: ReducedTrajectory | None = None) -> GuideOutcome:
    """Build the slow manifold of the case's order and fly the case under its guidance law.

    The slow manifold and the guidance use ``model``; the flight (and everything reported)
    the model with the case's ``guidance.dispersion`` applied.

    ``progress(stage, value)`` is called with ("manifold", (k, n)) during the slow
    trajectory and ("flight", (t, M)) during the flight. ``slow`` is a slow trajectory
    already computed for the case (a reduce result's), used instead of computing it.
    """
    t0 = time.perf_counter()
    order = case.guidance.manifold_order
    if slow is None:
        slow = reduced_trajectory(
            case, model, order=order, steps=steps,
            progress=None if progress is None else (lambda k, n: progress("manifold", (k, n))))
    manifold_time = time.perf_counter() - t0
    if not slow.success:
        raise ValueError(f"the slow manifold does not reach M {case.target.final_mach:g}: "
                         f"{slow.message}")
    manifold = SlowManifold(slow, model)
    flown = dispersed_model(model, case.guidance.dispersion)
    flight, arrays, constraints = fly_case(
        case, model, manifold, slow, flown,
        progress=None if progress is None else (lambda t, m: progress("flight", (t, m))))
    return GuideOutcome(flight, arrays, constraints, slow, manifold_time,
                        tracking_figures(case, arrays))


def fly_case(case: Case, model: AscentModel, manifold: SlowManifold, slow: ReducedTrajectory,
             flown: AscentModel, *, law: Guidance | None = None,
             sensors: Sensors | None = None,
             progress: Callable[[float, float], None] | None = None
             ) -> tuple[Flight, dict[str, np.ndarray], dict[str, dict[str, float]]]:
    """Fly ``flown`` under the case's guidance on ``model``'s slow manifold.

    The one guided flight of ``ssto guide`` and of each run of a dispersion campaign:
    returns the flight, its trajectory arrays and its constraint report. ``law`` is a fresh
    guidance law for the case (default: built here, reading air data from ``flown``).
    """
    if law is None:
        law = Guidance(model, case, manifold, measurement_model=flown)
    a = slow.arrays
    t_final = float(np.interp(case.target.final_mach, a["mach"], a["time"]))
    flight = fly(case, flown, law, time_limit=TIME_LIMIT_FACTOR * t_final, progress=progress,
                 sensors=sensors)
    arrays = flight_arrays(flown, flight.samples, guidance_model=model)
    return flight, arrays, constraint_report(case, arrays)


class Sensors(Protocol):
    """What the guidance is told instead of the truth (see :func:`fly`)."""

    def update(self, t: float, y: Sequence[float] | np.ndarray) -> None:
        """Told the true state (V, gamma, r, m) at each guidance update."""

    def navigate(self, y: Sequence[float] | np.ndarray) -> tuple[float, float, float, float]:
        """The state the guidance is given."""
        raise NotImplementedError
