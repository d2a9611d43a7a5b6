"""Dispersion campaigns: many guided flights, every uncertainty of the case drawn at once.

A campaign flies the case's guidance (its ``guidance:`` block, on the nominal model and the
slow manifold built once) against flown vehicles, atmospheres, initial states and sensors
drawn from its ``dispersions:`` block (:mod:`ssto_cli.model.uncertainty`). Run ``k``'s draws
depend only on the campaign seed, ``k`` and the item's name, so a run is the same flight
serially, on a process pool or on a Dask cluster.

Runs are flown in batches (:func:`run_batch`) inside worker processes: the context (the
slow trajectory) is sent once and each process builds the nominal guidance functions once.
Where the runs go (files, pools, Dask) is :mod:`ssto_cli.batch.montecarlo`'s business.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ssto_cli.guidance.fast import OutputDerivatives, OutputModels
from ssto_cli.guidance.law import Guidance
from ssto_cli.guidance.simulate import constraint_report, fly_case
from ssto_cli.model.case import CONSTRAINT_NAMES, Case
from ssto_cli.model.dispersion import dispersed_model, perturbed_model
from ssto_cli.model.dynamics import AscentModel
from ssto_cli.model.uncertainty import (
    PROFILE_GRID,
    PROFILE_TABLE_ALTITUDES,
    Dispersions,
    GaussMarkovNoise,
    item_stream,
)
from ssto_cli.reduced.reduce import ReducedTrajectory, SlowManifold

__all__ = [
    "ENVELOPE_POINTS",
    "ORBIT_COLUMNS",
    "OUTPUT_COLUMNS",
    "CampaignContext",
    "CampaignSensors",
    "fly_nominal",
    "fly_run",
    "input_columns",
    "output_columns",
    "run_batch",
]

ENVELOPE_POINTS = 120
"""Speeds at which each run's altitude is kept for the altitude-velocity envelope."""

OUTPUT_COLUMNS: tuple[str, ...] = (
    "fuel_to_mach21_kg", "mass_at_mach21_kg", "max_dynamic_pressure_pa", "max_heating_w_m2",
    "max_axial_load_g", "max_normal_load_g",
    *(f"max_overshoot.{n}" for n in CONSTRAINT_NAMES),
    *(f"time_over_limit_s.{n}" for n in CONSTRAINT_NAMES),
    "saturation_time_s", "longest_saturation_s", "time_to_final_mach_s", "flight_wall_time_s",
)
"""Key figures of each run (the names of ``ssto show --json`` and of sweep summaries)."""

ORBIT_COLUMNS: tuple[str, ...] = (
    "apogee_error_m", "mass_in_orbit_kg", "insertion_delta_v_m_s", "apogee_altitude_m",
    "perigee_altitude_m", "mass_at_edge_kg", "time_to_edge_s", "climbout_start_mach",
    "climbout_flight_path_angle",
)
"""The climb-out figures of a run that flies to orbit (``target.stop: orbit``), named as
``ssto show --json`` names them for a flight to orbit."""


def output_columns(case: Case) -> tuple[str, ...]:
    """The key figures of the case's runs: the climb-out's too when it flies to orbit."""
    return OUTPUT_COLUMNS + (ORBIT_COLUMNS if case.target.stop == "orbit" else ())

_PEAKS = {"dynamic_pressure": "max_dynamic_pressure_pa", "heating": "max_heating_w_m2",
          "axial_load": "max_axial_load_g", "normal_load": "max_normal_load_g"}


def input_columns(d: Dispersions) -> list[str]:
    """The drawn inputs of the per-run table: scalar items, then profile values."""
    cols = list(d.scalar_items())
    for name in ("density", "temperature"):
        cols += [f"atmosphere.{name}_{h / 1000:.0f}km" for h in PROFILE_TABLE_ALTITUDES]
    return cols


@dataclass
class CampaignContext:
    """What every run of a campaign shares: built once, sent once to each worker."""

    case: Case
    model: AscentModel
    slow: ReducedTrajectory
    seed: int
    fingerprint: str
    envelope_speeds: np.ndarray = field(init=False)

    def __post_init__(self) -> None:
        a = self.slow.arrays
        v0 = float(self.case.initial.velocity)
        v1 = float(np.interp(self.case.target.final_mach, a["mach"], a["speed"]))
        self.envelope_speeds = np.linspace(v0, v1, ENVELOPE_POINTS)

    @property
    def dispersions(self) -> Dispersions:
        """The case's dispersions (all nominal without the block)."""
        return self.case.dispersions or Dispersions()


class _Kit:
    """Per-process objects of a campaign: the slow manifold and the compiled nominal outputs."""

    def __init__(self, ctx: CampaignContext) -> None:
        self.manifold = SlowManifold(ctx.slow, ctx.model)
        probe = Guidance(ctx.model, ctx.case, self.manifold)
        self.outputs = probe.outputs
        self.inverter = probe.inverter

    def law(self, model: AscentModel, case: Case, flown: AscentModel) -> Guidance:
        """A fresh guidance law for a run, on this process's compiled nominal outputs.

        The air data's model outputs are the law's (one memo of q and Q per state: the
        estimates and the fast law ask for them at the same navigation state).
        """
        law = Guidance(model, case, self.manifold, measurement_model=flown)
        law.outputs, law.inverter = self.outputs, self.inverter
        if law.airdata is not None:
            law.airdata.outputs = self.outputs
        return law


_KITS: dict[str, _Kit] = {}


def _kit(ctx: CampaignContext) -> _Kit:
    kit = _KITS.get(ctx.fingerprint)
    if kit is None:
        _KITS.clear()
        kit = _KITS[ctx.fingerprint] = _Kit(ctx)
    return kit


# --- sensors --------------------------------------------------------------------------------
_BLOCK = 256
"""Updates whose sensor noises are advanced at once (the size of the noises' draws)."""


class CampaignSensors:
    """Navigation errors on the state, and errors on the measured q, Q and axial load.

    Each error is its drawn bias plus its Gauss-Markov noise, advanced at every guidance
    update. The navigation state is the true one plus the altitude, speed and flight-path
    angle errors; the air data (q, Q) and the accelerometers (axial load) measure the true
    state, times (1 + error).
    """

    def __init__(self, d: Dispersions, biases: dict[str, float], period: float, seed: int,
                 run: int, model: AscentModel) -> None:
        self.model = model
        self.noise = {name: GaussMarkovNoise(e, period, item_stream(seed, run,
                                                                      f"measurement.{name}.noise"))
                      for name, e in d.measurement.items()}
        self.bias = {name: biases.get(f"measurement.{name}.bias", 0.0)
                     for name in d.measurement}
        self._first = True
        self.truth = (0.0, 0.0, 0.0, 0.0)
        # (name, bias, noise) of the errors that move between updates, and their next
        # values (a block of 256 updates at a time: GaussMarkovNoise.advance_block)
        self._moving = [(name, self.bias[name], n) for name, n in self.noise.items()
                        if n.sigma > 0.0]
        self._ahead: list[tuple[str, float, list[float]]] = []
        self._k = 0
        self._errors = {name: self.bias[name] + n.value for name, n in self.noise.items()}
        self._nav = (0.0, 0.0, 0.0)
        self._navigation()

    def _navigation(self) -> None:
        get = self._errors.get
        self._nav = (get("velocity", 0.0), get("flight_path_angle", 0.0), get("altitude", 0.0))

    def error(self, name: str) -> float:
        """The current error of a measured output (relative) or a navigated state."""
        return self._errors.get(name, 0.0)

    def update(self, t: float, y: Sequence[float] | np.ndarray) -> None:
        """Advance every noise to this update and keep the true state."""
        if not self._first:
            k = self._k
            if k == 0:
                self._ahead = [(name, bias, n.advance_block(_BLOCK))
                               for name, bias, n in self._moving]
            errors = self._errors
            for name, bias, values in self._ahead:
                errors[name] = bias + values[k]
            self._k = k + 1 if k + 1 < _BLOCK else 0
            self._navigation()
        self._first = False
        # a flight's state is a tuple of floats already (a new one each update: the memo of
        # _MeasuredOutputs keys on its identity)
        self.truth = (y if type(y) is tuple and len(y) == 4
                      else (float(y[0]), float(y[1]), float(y[2]), float(y[3])))

    def navigate(self, y: Sequence[float] | np.ndarray) -> tuple[float, float, float, float]:
        """The navigation state: the true one with the navigation errors."""
        dv, dg, dh = self._nav
        if y is self.truth:  # the state :meth:`update` was told: floats already
            return (y[0] + dv, y[1] + dg, y[2] + dh, y[3])
        return (float(y[0]) + dv, float(y[1]) + dg, float(y[2]) + dh, float(y[3]))


class _MeasuredOutputs:
    """Air data and accelerometers: the flown vehicle's outputs at the true state, with errors."""

    def __init__(self, base: OutputModels, sensors: CampaignSensors) -> None:
        self.base = base
        self.sensors = sensors
        self.model = base.model
        self._energy: tuple[tuple[float, float, float, float], float] | None = None

    @property
    def at_true_state(self) -> OutputModels:
        """The flown vehicle's outputs these readings evaluate at the true state."""
        return self.base

    def _true_energy(self) -> float:
        """The true state's energy (once per update: the truth is a new tuple each update)."""
        truth = self.sensors.truth
        memo = self._energy
        if memo is None or memo[0] is not truth:
            memo = self._energy = (truth, float(self.model.specific_energy(truth[0], truth[2])))
        return memo[1]

    def evaluate(self, name: str, radius: float, energy: float, mass: float, mode: int = 0,
                 eta_ab: float = 1.0, eta_r: float = 0.0) -> OutputDerivatives:
        _, _, r, m = self.sensors.truth
        d = self.base.evaluate(name, r, self._true_energy(), m, mode, eta_ab, eta_r)
        return OutputDerivatives(d.value * (1.0 + self.sensors.error(name)), d.h1, d.h2)

    def air_data(self, radius: float, energy: float, mass: float) -> tuple[float, float]:
        """(q, Q) as read: the flown vehicle's at the true state, times (1 + error)."""
        truth = self.sensors.truth
        memo = self._energy  # _true_energy, without its call
        v = self.base.atmosphere(truth[2], memo[1] if memo is not None and memo[0] is truth
                                 else self._true_energy())
        error = self.sensors._errors.get  # CampaignSensors.error, without its call
        return (v[0] * (1.0 + error("dynamic_pressure", 0.0)),
                v[3] * (1.0 + error("heating", 0.0)))

    def flown_axial_load(self, speed: float, radius: float, mass: float, alpha: float,
                         mode: int, eta_ab: float = 1.0, eta_r: float = 0.0) -> float:
        v, _, r, m = self.sensors.truth
        a = self.base.flown_axial_load(v, r, m, alpha, mode, eta_ab, eta_r)
        return a * (1.0 + self.sensors._errors.get("axial_load", 0.0))


# --- one run --------------------------------------------------------------------------------
def _initial_case(case: Case, scalars: dict[str, float], g0: float) -> Case:
    dh = scalars.get("initial.altitude", 0.0)
    dv = scalars.get("initial.velocity", 0.0)
    dg = scalars.get("initial.flight_path_angle", 0.0)
    dw = scalars.get("initial.weight", 0.0)
    if dh == dv == dg == dw == 0.0:
        return case
    ic = case.initial
    initial = dataclasses.replace(ic, altitude=ic.altitude + dh, velocity=ic.velocity + dv,
                                  flight_path_angle=ic.flight_path_angle + dg,
                                  mass=ic.mass + dw / g0)
    return dataclasses.replace(case, initial=initial)


def _finite(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None


def fly_run(ctx: CampaignContext, run: int) -> dict[str, Any]:
    """Fly run ``run`` of the campaign and return its record (inputs, figures, envelope)."""
    kit = _kit(ctx)
    d = ctx.dispersions
    case, model = ctx.case, ctx.model
    scalars, profiles = d.draw(ctx.seed, run)
    flown = perturbed_model(dispersed_model(model, case.guidance.dispersion), scalars, profiles)
    case_k = _initial_case(case, scalars, model.g0)
    law = kit.law(model, case_k, flown)
    sensors = None
    if any(not e.nominal for e in d.measurement.values()):
        sensors = CampaignSensors(d, scalars, case.guidance.update_period, ctx.seed, run, model)
        if law.measured is not None:
            reading = _MeasuredOutputs(law.measured, sensors)
            law.measured = reading  # type: ignore[assignment]
            if law.airdata is not None:
                law.airdata.measured = reading  # the estimates read the sensors
    if case.target.stop == "orbit":
        flight, arrays, cons, orbit_figures = _fly_to_orbit(ctx, kit, case_k, flown, law,
                                                            sensors)
    else:
        flight, arrays, cons = fly_case(case_k, model, kit.manifold, ctx.slow, flown, law=law,
                                        sensors=sensors)
        orbit_figures = {}
    figures = _figures(case_k, flight, arrays, cons)
    figures.update(orbit_figures)
    inputs = dict(scalars)
    for name, x in profiles.items():
        for h in PROFILE_TABLE_ALTITUDES:
            inputs[f"atmosphere.{name}_{h / 1000:.0f}km"] = float(np.interp(h, PROFILE_GRID, x))
    v = np.maximum.accumulate(arrays["speed"])
    alt = np.interp(ctx.envelope_speeds, v, arrays["altitude"], left=np.nan, right=np.nan)
    return {
        "fingerprint": ctx.fingerprint, "run": run, "success": bool(flight.success),
        "end": flight.end, "message": flight.message,
        "inputs": {k: float(x) for k, x in inputs.items()},
        "figures": {k: _finite(x) for k, x in figures.items()},
        "profiles": {k: [float(x) for x in p] for k, p in profiles.items()},
        "envelope_altitude_m": [_finite(x) for x in alt],
    }


@dataclass
class _OrbitFlight:
    """A run flown to orbit, seen as a flight by :func:`_figures`."""

    success: bool
    end: str
    message: str
    saturation_time_s: float
    longest_saturation_s: float
    wall_time_s: float


def _fly_to_orbit(ctx: CampaignContext, kit: _Kit, case: Case, flown: AscentModel,
                  law: Guidance, sensors: CampaignSensors | None
                  ) -> tuple[Any, dict[str, np.ndarray], dict[str, dict[str, float]],
                             dict[str, float]]:
    """A run of a ``target.stop: orbit`` case: the law to the climb-out start, then the climb-out.

    As ``ssto guide`` flies it (:func:`ssto_cli.guidance.climbout.guide_to_orbit`), on the
    campaign's slow manifold; the climb-out's predictor keeps the design model, its air
    data the flown vehicle, and its accelerometers (the rocket's throttle closed on the
    measured axial load) the campaign's axial-load sensor errors.
    Returns the flight, the joined arrays, their constraint report and the climb-out figures.
    """
    from ssto_cli.guidance.climbout import climb_out, climbout_start_mach, handover_samples
    from ssto_cli.guidance.simulate import flight_arrays

    model = ctx.model
    start_mach = climbout_start_mach(case, float(ctx.slow.arrays["mach"][-1]))
    tracked = dataclasses.replace(case, target=dataclasses.replace(case.target,
                                                                   final_mach=start_mach))
    flight, arrays, cons = fly_case(tracked, model, kit.manifold, ctx.slow, flown, law=law,
                                    sensors=sensors)
    nan = math.nan
    out = dict.fromkeys(ORBIT_COLUMNS, nan)
    taken = handover_samples(case, model, flown, flight.success, flight.samples)
    if taken is None:
        return flight, arrays, cons, out
    s, _ = taken
    state = np.array([s[k][-1] for k in ("velocity", "flight_path_angle", "radius", "mass")])
    co = climb_out(case, model, flown, state, float(s["time"][-1]), int(s["mode"][-1]),
                   sensors)
    joined = {k: np.concatenate([s[k], co.samples[k][1:]]) for k in s}
    arrays = flight_arrays(flown, joined, guidance_model=model)
    for key in ORBIT_COLUMNS:
        out[key] = float(co.figures.get(key, nan))
    out["time_to_edge_s"] = float(arrays["time"][-1]) if co.success else nan
    out["climbout_start_mach"] = float(flown.flight_condition(s["velocity"][-1],
                                                              s["radius"][-1]).mach)
    out["climbout_flight_path_angle"] = co.gamma_c
    done = _OrbitFlight(co.success, co.end, co.message, flight.saturation_time_s,
                        flight.longest_saturation_s, flight.wall_time_s + co.wall_time_s)
    return done, arrays, constraint_report(case, arrays), out


def _figures(case: Case, flight: Any, arrays: dict[str, np.ndarray],
             cons: dict[str, dict[str, float]]) -> dict[str, float]:
    mach, mass, time = arrays["mach"], arrays["mass"], arrays["time"]
    final = case.target.final_mach
    fuel = t_final = math.nan
    above = np.nonzero(mach >= final * (1.0 - 1e-9))[0]
    if above.size:
        i = int(above[0])
        m_i, t_final = (mass[i], time[i]) if i == 0 or mach[i] <= final else (
            float(np.interp(final, mach[i - 1:i + 1], mass[i - 1:i + 1])),
            float(np.interp(final, mach[i - 1:i + 1], time[i - 1:i + 1])))
        fuel = float(mass[0] - m_i)
    out = {"fuel_to_mach21_kg": fuel, "mass_at_mach21_kg": float(mass[0]) - fuel}
    for name, key in _PEAKS.items():
        out[key] = cons[name]["max"]
    for name in CONSTRAINT_NAMES:
        out[f"max_overshoot.{name}"] = cons[name]["max_overshoot"]
        out[f"time_over_limit_s.{name}"] = cons[name]["time_over_limit_s"]
    out.update(saturation_time_s=flight.saturation_time_s,
               longest_saturation_s=flight.longest_saturation_s,
               time_to_final_mach_s=float(t_final) if flight.success else math.nan,
               flight_wall_time_s=flight.wall_time_s)
    return out


def run_batch(ctx: CampaignContext, runs: Sequence[int]) -> list[dict[str, Any]]:
    """Fly the runs in order in this process."""
    return [fly_run(ctx, k) for k in runs]


def fly_nominal(ctx: CampaignContext) -> tuple[dict[str, float | None], dict[str, np.ndarray]]:
    """The campaign's nominal flight (no draw): its key figures and trajectory arrays.

    The flight of ``ssto guide`` on the same case.
    """
    kit = _kit(ctx)
    case, model = ctx.case, ctx.model
    flown = dispersed_model(model, case.guidance.dispersion)
    law = kit.law(model, case, flown)
    if case.target.stop == "orbit":
        flight, arrays, cons, orbit_figures = _fly_to_orbit(ctx, kit, case, flown, law, None)
    else:
        flight, arrays, cons = fly_case(case, model, kit.manifold, ctx.slow, flown, law=law)
        orbit_figures = {}
    raw = _figures(case, flight, arrays, cons)
    raw.update(orbit_figures)
    figures = {k: _finite(x) for k, x in raw.items()}
    figures["success"] = bool(flight.success)
    return figures, arrays
