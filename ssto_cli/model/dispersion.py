"""The flown vehicle off its model: scale factors on density, lift, drag and thrust.

A guided flight (``ssto guide``) can fly a vehicle and atmosphere that differ from the ones
its guidance was designed on: the slow manifold, the fast controllers' outputs and the
lift inversion use the nominal model, the equations of motion (and every reported value:
q, Q, loads, fuel) the dispersed one. Each factor multiplies one model quantity at every
flight condition:

* ``density``: rho(h), so q, Q, lift and drag, and the air-breather's thrust
  T_max_ab = C_T q S (the engine's operability fade keeps the nominal q); the scale height
  and the speed of sound are unchanged;
* ``lift``, ``drag``: C_L(M, alpha), C_D(M, alpha);
* ``thrust``: the maximum thrust of every air-breathing mode and of the rocket, at unchanged
  specific impulse (so the propellant flow scales too).

With ``guidance.measured_outputs`` the fast controllers read q and Q from the flown vehicle
(air data) instead of computing them from the model at the measured state, which is the
paper's argument for the constraint controllers: "If the constrained quantities can be
measured directly, use of the constraint controllers limits the disruptive effects of
modeling errors."
"""

from __future__ import annotations

import dataclasses
import weakref
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from ssto_cli.model.case import Dispersion
from ssto_cli.model.dynamics import AscentModel
from ssto_cli.model.uncertainty import PROFILE_GRID
from ssto_cli.model.vehicle import Vehicle
from ssto_cli.model.vehicle.aero import invert_lift_coefficient
from ssto_cli.model.vehicle.vehicle import Rocket
from ssto_cli.numerics import xp
from ssto_cli.numerics.spline import BSpline1D

__all__ = ["Dispersion", "FlownParameters", "dispersed_model", "flown_parameters",
           "perturbed_model"]


class _Scaled:
    """Delegates every attribute to ``base`` except the ones a subclass overrides."""

    def __init__(self, base: Any, factor: float) -> None:
        self._base = base
        self._factor = factor

    def __getattr__(self, name: str) -> Any:
        return getattr(self._base, name)


class _ScaledAtmosphere(_Scaled):
    def density(self, z: Any) -> Any:
        return self._factor * self._base.density(z)


class _ScaledAero(_Scaled):
    def __init__(self, base: Any, lift: float, drag: float) -> None:
        super().__init__(base, lift)
        self._drag = drag

    def lift_coefficient(self, mach: Any, alpha: Any) -> Any:
        return self._factor * self._base.lift_coefficient(mach, alpha)

    def drag_coefficient(self, mach: Any, alpha: Any) -> Any:
        return self._drag * self._base.drag_coefficient(mach, alpha)

    def alpha_from_lift_coefficient(self, mach: Any, cl: Any) -> Any:
        return invert_lift_coefficient(self, mach, cl)


class _ScaledEngine(_Scaled):
    def max_thrust(self, mach: Any, altitude: Any, mode: int | str) -> Any:
        return self._factor * self._base.max_thrust(mach, altitude, mode)


def dispersed_model(model: AscentModel, d: Dispersion) -> AscentModel:
    """The model with the dispersion's factors applied (the model itself when nominal)."""
    if d.nominal:
        return model
    v: Vehicle = model.vehicle
    vehicle = dataclasses.replace(
        v,
        aero=_ScaledAero(v.aero, d.lift, d.drag),
        engine=_ScaledEngine(v.engine, d.thrust * d.density),
        rocket=Rocket(d.thrust * v.rocket.max_thrust, v.rocket.specific_impulse),
    )
    return dataclasses.replace(model, vehicle=vehicle,
                               atmosphere=_ScaledAtmosphere(model.atmosphere, d.density))


class _PerturbedAtmosphere(_Scaled):
    """rho(h) exp(s_rho(h)) and T(h) exp(s_T(h)): a perturbation profile on the smooth model.

    The speed of sound follows the temperature (a ~ sqrt(T)); the inverse scale height and its
    derivative follow the density's logarithm (beta = -d ln(rho)/dh); the pressure is rho R T.
    """

    def __init__(self, base: Any, ln_density: Any | None, ln_temperature: Any | None) -> None:
        super().__init__(base, 1.0)
        self._ln_rho = ln_density
        self._ln_t = ln_temperature
        self._d_ln_rho = None if ln_density is None else ln_density.derivative(1)
        self._d2_ln_rho = None if ln_density is None else ln_density.derivative(2)

    def density_factor(self, z: Any) -> Any:
        return 1.0 if self._ln_rho is None else xp.exp(self._ln_rho(z))

    def temperature_factor(self, z: Any) -> Any:
        return 1.0 if self._ln_t is None else xp.exp(self._ln_t(z))

    def density(self, z: Any) -> Any:
        return self._base.density(z) * self.density_factor(z)

    def temperature(self, z: Any) -> Any:
        return self._base.temperature(z) * self.temperature_factor(z)

    def speed_of_sound(self, z: Any) -> Any:
        if self._ln_t is None:
            return self._base.speed_of_sound(z)
        return self._base.speed_of_sound(z) * xp.exp(0.5 * self._ln_t(z))

    def pressure(self, z: Any) -> Any:
        return self._base.pressure(z) * self.density_factor(z) * self.temperature_factor(z)

    def inverse_scale_height(self, z: Any) -> Any:
        beta = self._base.inverse_scale_height(z)
        return beta if self._d_ln_rho is None else beta - self._d_ln_rho(z)

    def d_inverse_scale_height(self, z: Any) -> Any:
        d = self._base.d_inverse_scale_height(z)
        return d if self._d2_ln_rho is None else d - self._d2_ln_rho(z)

    def dynamic_pressure(self, z: Any, mach: Any) -> Any:
        return 0.5 * self.density(z) * (mach * self.speed_of_sound(z)) ** 2


class _PerturbedEngine(_Scaled):
    """Per-mode thrust and Isp factors, and the thrust on the flown q (T_max_ab = C_T q S).

    The engine's own tables compute q from the nominal atmosphere at the flown Mach number;
    on the perturbed atmosphere q = (rho / rho_0)(a / a_0)^2 q_0 = f_rho f_T q_0.
    """

    def __init__(self, base: Any, atmosphere: _PerturbedAtmosphere | None,
                 thrust: list[float], isp: list[float]) -> None:
        super().__init__(base, 1.0)
        self._atm = atmosphere
        self._thrust = thrust
        self._isp = isp

    def _index(self, mode: int | str) -> int:
        return list(self._base.modes).index(mode) if isinstance(mode, str) else int(mode)

    def max_thrust(self, mach: Any, altitude: Any, mode: int | str) -> Any:
        t = self._base.max_thrust(mach, altitude, mode) * self._thrust[self._index(mode)]
        if self._atm is not None:
            t = t * self._atm.density_factor(altitude) * self._atm.temperature_factor(altitude)
        return t

    def specific_impulse(self, mach: Any, altitude: Any, mode: int | str) -> Any:
        return self._base.specific_impulse(mach, altitude, mode) * self._isp[self._index(mode)]


def _profile_spline(x: Any) -> Any:
    """Cubic interpolant of ln(1 + x) on the profile grid, or None for a zero profile."""
    x = np.asarray(x, dtype=float)
    if not np.any(x):
        return None
    return BSpline1D.interpolate(PROFILE_GRID, np.log1p(x))


def perturbed_model(model: AscentModel, scalars: dict[str, float],
                    profiles: dict[str, Any]) -> AscentModel:
    """The flown model of one campaign run (the model itself when every draw is nominal).

    ``scalars`` are the run's drawn deviations by dotted name (``aerodynamics.lift``,
    ``propulsion.ramjet.thrust``, ...; a factor is 1 + x), ``profiles`` the relative density
    and temperature perturbations on :data:`ssto_cli.model.uncertainty.PROFILE_GRID`.

    The run's numbers are kept with the model (:func:`flown_parameters`), so that compiled
    functions of it can be built once per campaign with the numbers as an input.
    """
    ln_rho = _profile_spline(profiles.get("density", 0.0))
    ln_t = _profile_spline(profiles.get("temperature", 0.0))
    v: Vehicle = model.vehicle
    modes = list(v.engine.modes)

    def factor(name: str) -> float:
        return 1.0 + scalars.get(name, 0.0)

    thrust = [factor(f"propulsion.{m}.thrust") for m in modes]
    isp = [factor(f"propulsion.{m}.specific_impulse") for m in modes]
    lift, drag = factor("aerodynamics.lift"), factor("aerodynamics.drag")
    r_t, r_i = factor("propulsion.rocket.thrust"), factor("propulsion.rocket.specific_impulse")
    atmosphere_nominal = ln_rho is None and ln_t is None
    if (atmosphere_nominal and all(f == 1.0 for f in (*thrust, *isp, lift, drag, r_t, r_i))):
        return model
    parts = _Parts(
        density=None if ln_rho is None else (ln_rho, ln_rho.derivative(1), ln_rho.derivative(2)),
        temperature=ln_t,
        engine=None if atmosphere_nominal and all(f == 1.0 for f in (*thrust, *isp))
        else (thrust, isp),
        aero=None if lift == 1.0 and drag == 1.0 else (lift, drag),
        rocket=None if r_t == 1.0 and r_i == 1.0 else (r_t * v.rocket.max_thrust,
                                                     r_i * v.rocket.specific_impulse))
    flown = _assemble(model, parts)
    _PARAMETERS[id(flown)] = (weakref.ref(flown, _forget(id(flown))),
                              FlownParameters(model, parts))
    return flown


@dataclass(frozen=True)
class _Parts:
    """The perturbed parts of a flown model: numbers, or CasADi symbols of the same."""

    density: tuple[Any, Any, Any] | None
    """ln(rho / rho_model)(h) and its first two derivatives (splines), or None."""
    temperature: Any | None
    """ln(T / T_model)(h) (spline), or None."""
    engine: tuple[list[Any], list[Any]] | None
    """Per-mode thrust and Isp factors (or None: the engine unchanged)."""
    aero: tuple[Any, Any] | None
    """Lift and drag factors."""
    rocket: tuple[Any, Any] | None
    """The rocket's maximum thrust and Isp."""


def _assemble(model: AscentModel, parts: _Parts) -> AscentModel:
    """``model`` with the perturbed parts (the same operations for numbers and symbols)."""
    v: Vehicle = model.vehicle
    atm = None
    if parts.density is not None or parts.temperature is not None:
        atm = _PerturbedAtmosphere(model.atmosphere, None, parts.temperature)
        if parts.density is not None:
            atm._ln_rho, atm._d_ln_rho, atm._d2_ln_rho = parts.density
    engine = v.engine if parts.engine is None else _PerturbedEngine(v.engine, atm, *parts.engine)
    aero = v.aero if parts.aero is None else _ScaledAero(v.aero, *parts.aero)
    rocket = v.rocket if parts.rocket is None else Rocket(*parts.rocket)
    vehicle = dataclasses.replace(v, aero=aero, engine=engine, rocket=rocket)
    return dataclasses.replace(model, vehicle=vehicle,
                               atmosphere=model.atmosphere if atm is None else atm)


class _ParametricSpline:
    """A spline's knots, degree and range with symbolic coefficients (clamped as BSpline1D)."""

    def __init__(self, spline: BSpline1D, coeffs: Any) -> None:
        x, c = ca.MX.sym("x"), ca.MX.sym("c", spline.coeffs.size)
        xc = ca.fmin(ca.fmax(x, spline.x_min), spline.x_max)
        value = ca.bspline(xc, c, [spline.knots.tolist()], [spline.degree], 1, {})
        # never_inline: a call node in SX graphs (as BSpline1D's, ssto_cli.numerics.spline)
        self._fn = ca.Function("bspline1d_parametric", [x, c], [value], {"never_inline": True})
        self._coeffs = coeffs

    def __call__(self, z: Any) -> Any:
        return self._fn(z, self._coeffs)


class FlownParameters:
    """The numbers that make a campaign run's flown model differ from the nominal one.

    ``key`` identifies everything else its expressions depend on (the model it was drawn
    from, and which parts are perturbed); ``values`` are the numbers (the factors, the
    rocket's thrust and Isp, the B-spline coefficients of the atmosphere profiles and their
    derivatives); ``symbolic(p)`` is the same flown model with those numbers replaced by the
    entries of the CasADi vector ``p``, built by the same code (:func:`_assemble`), so that a
    function of it evaluated at ``values`` gives the flown model's values. Compiled once,
    such a function serves every run of the campaign.
    """

    def __init__(self, base: AscentModel, parts: _Parts) -> None:
        self.base = base
        self._parts = parts
        splines = [*(parts.density or ()), *(() if parts.temperature is None
                                             else (parts.temperature,))]
        self._splines = splines
        numbers: list[float] = []
        if parts.engine is not None:
            numbers += [*parts.engine[0], *parts.engine[1]]
        for pair in (parts.aero, parts.rocket):
            numbers += list(pair or ())
        for spl in splines:
            numbers += spl.coeffs.tolist()
        self.values: tuple[float, ...] = tuple(float(x) for x in numbers)
        self.key = (id(base), len(self.values), parts.density is not None,
                    parts.temperature is not None, parts.engine is not None,
                    parts.aero is not None, parts.rocket is not None)

    def symbolic(self, p: Any) -> AscentModel:
        """The flown model with ``p`` (CasADi, ``len(values)`` entries) for the numbers."""
        parts, k = self._parts, 0

        def take(n: int) -> list[Any]:
            nonlocal k
            out = [p[k + i] for i in range(n)]
            k += n
            return out

        engine = aero = rocket = None
        if parts.engine is not None:
            n = len(parts.engine[0])
            engine = (take(n), take(n))
        if parts.aero is not None:
            aero = tuple(take(2))
        if parts.rocket is not None:
            rocket = tuple(take(2))
        para = []
        for spl in self._splines:
            n = spl.coeffs.size
            para.append(_ParametricSpline(spl, p[k:k + n]))
            k += n
        density = (para[0], para[1], para[2]) if parts.density is not None else None
        temperature = para[-1] if parts.temperature is not None else None
        return _assemble(self.base, _Parts(density, temperature, engine, aero, rocket))


_PARAMETERS: dict[int, tuple[weakref.ref, FlownParameters]] = {}


def _forget(key: int) -> Any:
    return lambda _ref: _PARAMETERS.pop(key, None)


def flown_parameters(model: AscentModel) -> FlownParameters | None:
    """The run's numbers of a model made by :func:`perturbed_model` (else None)."""
    entry = _PARAMETERS.get(id(model))
    return entry[1] if entry is not None and entry[0]() is model else None
