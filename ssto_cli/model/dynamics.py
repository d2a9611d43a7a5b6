"""Point-mass equations of motion of the paper, Eq. (1), written once.

Flight in a great-circle plane over a spherical, homogeneous, non-rotating Earth with
inverse-square gravity g = mu / r^2 (paper, "Equations of Motion"). The state is

    x = (V, gamma, r, m)       speed m/s, flight-path angle rad, radius m, mass kg

and the controls are

    u = (alpha, eta_ab, eta_r)  angle of attack rad, air-breathing and rocket throttles in [0, 1]

with the air-breathing mode (an index into ``vehicle.engine.modes``) held as a parameter.
Every function accepts numpy arrays (vectorized, broadcast together) or CasADi expressions, so
the optimizer, the slow solver and the simulator evaluate this one source
(``ssto_cli.numerics.xp``).

Derived quantities: dynamic pressure (Eq. 5), axial and normal load factors in body axes
(Eqs. 6a, 6b), stagnation-point heating (Eq. 7), specific energy E = V^2/2 - mu/r and the
energy-state coordinates (E, m, r, gamma) of Eq. (8), the level-flight lift of Eq. (10b) and
the level axial load factor of Eq. (32).
"""

from __future__ import annotations

import contextlib
from dataclasses import dataclass
from functools import cached_property
from typing import Any, NamedTuple

import casadi as ca
import numpy as np

from ssto_cli.model import constants
from ssto_cli.model.vehicle import Vehicle
from ssto_cli.model.vehicle.propulsion import propellant_mass_flow, total_thrust
from ssto_cli.numerics import xp
from ssto_cli.numerics.compiled import Vectorized
from ssto_cli.numerics.spline import local_form, local_forms

__all__ = [
    "LEVEL_FLIGHT_STEPS", "NEWTON_BAND", "NEWTON_STEPS", "AscentModel", "Forces",
    "FlightCondition", "StateRates",
]

NEWTON_BAND = (-0.5, 0.8)
"""Band (rad) each Newton iterate of the normal-force condition is kept in (about -29 to
46 deg): a safeguard against steps running off where no root lies near the fits' 0-12 deg,
wide enough that a root somewhat beyond that range (a saturated command) is still found."""
NEWTON_STEPS = 8
"""Newton steps of the normal-force condition in general (a commanded force of the guidance
may lie far from level flight)."""
LEVEL_FLIGHT_STEPS = 6
"""Newton steps of the level-flight condition: five reach machine precision (2e-16 rad after
clamping to the alpha range) over M 3-25, 6-108 km and every throttle setting of Eq. (22)
(``scripts/level_alpha_check.py``); one more for margin."""
_CACHE_KEYS = ("_newton_steps", "_level_alpha_solver")


class FlightCondition(NamedTuple):
    """Atmospheric flight condition at (V, r)."""

    altitude: Any
    """Geometric altitude h = r - R_E, m."""
    density: Any
    """rho(h), kg/m^3."""
    speed_of_sound: Any
    """a(h), m/s."""
    mach: Any
    """M = V / a."""
    dynamic_pressure: Any
    """q = rho V^2 / 2, Pa (Eq. 5)."""


class Forces(NamedTuple):
    """Forces and propellant flow at a state and control."""

    lift: Any
    """L = C_L q S, N."""
    drag: Any
    """D = C_D q S, N."""
    thrust: Any
    """T = eta_ab T_max_ab + eta_r T_max_r, N (Eq. 2a)."""
    mass_flow: Any
    """Propellant flow -dm/dt = T_ab/(g0 Isp_ab) + T_r/(g0 Isp_r), kg/s (Eqs. 1d, 2b)."""


class StateRates(NamedTuple):
    """Time derivatives of the state, Eq. (1)."""

    speed: Any
    flight_path_angle: Any
    radius: Any
    mass: Any


@dataclass(frozen=True)
class AscentModel:
    """The vehicle flying in the atmosphere over a spherical Earth.

    Parameters
    ----------
    vehicle
        Aerodynamics, engine and rocket.
    atmosphere
        A smooth atmosphere (``ssto_cli.model.atmosphere.standard_atmosphere()``) with
        ``density(h)`` and ``speed_of_sound(h)``.
    mu
        Gravitational parameter, m^3/s^2.
    earth_radius
        R_E, m.
    g0
        Standard gravity of the mass-flow equation (1d) and the load factors (6), m/s^2.
    heating_constant
        K of Eq. (7) in SI: Q [W/m^2] = K sqrt(rho) V^3.
    """

    vehicle: Vehicle
    atmosphere: Any
    mu: float = constants.MU_EARTH
    earth_radius: float = constants.R_EARTH
    g0: float = constants.G0
    heating_constant: float = constants.HEATING_K

    # --- flight condition -----------------------------------------------------------------
    def flight_condition(self, speed: Any, radius: Any) -> FlightCondition:
        """Altitude, density, speed of sound, Mach number and dynamic pressure (Eq. 5)."""
        h = radius - self.earth_radius
        # numpy: one spline look-up for both, the same values to rounding. Looked up on the
        # class: a wrapper that delegates its other attributes (a dispersed atmosphere) must
        # not reach its base's joint look-up past its own density.
        if (isinstance(h, np.ndarray) and h.ndim == 1
                and hasattr(type(self.atmosphere), "density_and_speed_of_sound")):
            rho, a = self.atmosphere.density_and_speed_of_sound(h)
        else:
            rho = self.atmosphere.density(h)
            a = self.atmosphere.speed_of_sound(h)
        return FlightCondition(h, rho, a, speed / a, 0.5 * rho * speed**2)

    def forces(
        self, speed: Any, radius: Any, alpha: Any, eta_ab: Any, eta_r: Any, mode: int
    ) -> Forces:
        """Lift, drag, thrust (Eq. 2a) and propellant mass flow (Eqs. 1d, 2b)."""
        fc = self.flight_condition(speed, radius)
        lift, drag = self.aerodynamic_forces(fc, alpha)
        thrust, mdot = self.propulsion(fc, eta_ab, eta_r, mode)
        return Forces(lift, drag, thrust, mdot)

    def lift_force(self, fc: FlightCondition, alpha: Any) -> Any:
        """L = C_L q S_ref at a flight condition, N."""
        return self.vehicle.aero.lift_coefficient(fc.mach, alpha) * (
            fc.dynamic_pressure * self.vehicle.reference_area
        )

    def aerodynamic_forces(self, fc: FlightCondition, alpha: Any) -> tuple[Any, Any]:
        """L = C_L q S_ref and D = C_D q S_ref at a flight condition, N."""
        v = self.vehicle
        drag = v.aero.drag_coefficient(fc.mach, alpha) * (fc.dynamic_pressure * v.reference_area)
        return self.lift_force(fc, alpha), drag

    def propulsion(self, fc: FlightCondition, eta_ab: Any, eta_r: Any, mode: int) -> tuple:
        """Thrust (Eq. 2a) and propellant mass flow (Eqs. 1d, 2b) at a flight condition.

        Independent of alpha (the throttles set the thrust, the flight condition its maximum),
        so callers that vary alpha at a fixed state evaluate the engine once.
        """
        v = self.vehicle
        t_max_ab = v.engine.max_thrust(fc.mach, fc.altitude, mode)
        isp_ab = v.engine.specific_impulse(fc.mach, fc.altitude, mode)
        r = v.rocket
        thrust = total_thrust(eta_ab, t_max_ab, eta_r, r.max_thrust)
        mdot = propellant_mass_flow(
            eta_ab, t_max_ab, isp_ab, eta_r, r.max_thrust, r.specific_impulse, self.g0
        )
        return thrust, mdot

    # --- Eq. (1) ----------------------------------------------------------------------------
    def rates(
        self,
        speed: Any,
        flight_path_angle: Any,
        radius: Any,
        mass: Any,
        alpha: Any,
        eta_ab: Any,
        eta_r: Any,
        mode: int,
    ) -> StateRates:
        """Right-hand side of Eq. (1a)-(1d).

        Returns
        -------
        StateRates
            (dV/dt, dgamma/dt, dr/dt, dm/dt) in m/s^2, rad/s, m/s, kg/s.
        """
        f = self.forces(speed, radius, alpha, eta_ab, eta_r, mode)
        g = self.mu / radius**2
        cos_g = xp.cos(flight_path_angle)
        sin_g = xp.sin(flight_path_angle)
        dv = (f.thrust * xp.cos(alpha) - f.drag) / mass - g * sin_g
        dgamma = (f.lift + f.thrust * xp.sin(alpha)) / (mass * speed) - (
            g - speed**2 / radius
        ) * cos_g / speed
        dr = speed * sin_g
        dm = -f.mass_flow
        return StateRates(dv, dgamma, dr, dm)

    # --- energy-state coordinates (Eq. 8) -----------------------------------------------------
    def specific_energy(self, speed: Any, radius: Any) -> Any:
        """E = V^2/2 - mu/r, J/kg."""
        return 0.5 * speed**2 - self.mu / radius

    def speed_from_energy(self, energy: Any, radius: Any) -> Any:
        """V(E, r) = sqrt(2 (E + mu/r)), m/s (the fast-manifold speed of Eqs. 17, 27, 29)."""
        return xp.sqrt(2.0 * (energy + self.mu / radius))

    def energy_rate(self, speed: Any, mass: Any, thrust: Any, drag: Any, alpha: Any) -> Any:
        """dE/dt = V (T cos(alpha) - D) / m, W/kg (follows from Eqs. 1a and 1c)."""
        return speed * (thrust * xp.cos(alpha) - drag) / mass

    def level_flight_lift(self, energy: Any, mass: Any, radius: Any) -> Any:
        """L_o = m (mu/r^2 - V^2/r) with V = V(E, r): lift for level flight, Eq. (10b), N."""
        v = self.speed_from_energy(energy, radius)
        return mass * (self.mu / radius**2 - v**2 / radius)

    # --- constraint functions (Eqs. 5-7, 32) -------------------------------------------------
    def load_factors(self, thrust: Any, lift: Any, drag: Any, alpha: Any, mass: Any) -> tuple:
        """Axial and normal load factors in body axes, Eqs. (6a) and (6b), in g0.

        With tan(delta) = L/D and R = sqrt(L^2 + D^2), R cos(alpha + delta) = D cos(alpha) -
        L sin(alpha) and R sin(alpha + delta) = D sin(alpha) + L cos(alpha), which avoids the
        angle delta (and its singularity at D = 0).
        """
        ca_, sa = xp.cos(alpha), xp.sin(alpha)
        w = mass * self.g0
        axial = (thrust - drag * ca_ + lift * sa) / w
        normal = (drag * sa + lift * ca_) / w
        return axial, normal

    def heating_rate(self, speed: Any, radius: Any) -> Any:
        """Stagnation-point convective heating Q = K sqrt(rho) V^3, W/m^2 (Eq. 7)."""
        return self.heating_from_density(self.atmosphere.density(radius - self.earth_radius),
                                         speed)

    def heating_from_density(self, density: Any, speed: Any) -> Any:
        """Eq. (7) at a known density: Q = K sqrt(rho) V^3, W/m^2."""
        return self.heating_constant * xp.sqrt(density) * speed**3

    # --- the level-flight angle of attack (Eq. 10b with the thrust's normal component) ------
    def alpha_for_normal_force(self, fc: FlightCondition, thrust: Any, force: Any,
                               steps: int = NEWTON_STEPS) -> Any:
        """Alpha with L(alpha) + T sin(alpha) = ``force`` at a flight condition (CasADi).

        The one solver of the normal-force condition: level flight (``force`` = Eq. 10b's
        m (mu/r^2 - V^2/r), :meth:`level_alpha`), the level axial load of Eq. (32) and the
        guidance's lift inversion use it. ``steps`` Newton steps with the exact slope
        dL/dalpha + T cos(alpha), unrolled into the expression graph, from the middle of the
        aerodynamic range, each iterate kept in :data:`NEWTON_BAND`. The residual is nearly
        linear in alpha (C_L is, over the fits' range), so eight steps reach machine
        precision wherever a root lies in the band; the result is not clamped to the alpha
        range (callers clamp or check, and evaluate the residual to see whether the
        condition is met).

        Arguments are CasADi ``SX`` expressions (or numbers); so is the result.
        """
        step = self._newton_step()
        aero = self.vehicle.aero
        lo, hi = NEWTON_BAND
        a_k = ca.SX(0.5 * (aero.alpha_min + aero.alpha_max))
        for _ in range(steps):
            a_k = ca.fmin(ca.fmax(step(a_k, fc.mach, fc.dynamic_pressure, thrust, force), lo), hi)
        return a_k

    @cached_property
    def _newton_steps(self) -> dict[bool, ca.Function]:
        return {}

    def _newton_step(self) -> ca.Function:
        """One Newton step of :meth:`alpha_for_normal_force`: (alpha, M, q, T, F) -> alpha.

        Built once per form of the splines (:func:`ssto_cli.numerics.spline.local_form`),
        so that a solve written inside ``local_forms`` has a tabulated lift's cell
        polynomials and one written outside its ``bspline`` call nodes, whichever was
        written first; the cells by CasADi's scan even inside ``local_forms(exact_lookup=
        True)``, since the step is the lift's derivative (which the exact look-up has not).
        """
        active = local_form()[0]
        fn = self._newton_steps.get(active)
        if fn is None:
            alpha, mach, q, thrust, force = (ca.SX.sym(n)
                                             for n in ("alpha", "M", "q", "T", "F"))
            fc = FlightCondition(0.0, 0.0, 0.0, mach, q)
            with local_forms() if active else contextlib.nullcontext():
                f = self.lift_force(fc, alpha) + thrust * ca.sin(alpha) - force
                slope = ca.jacobian(f, alpha)
            fn = self._newton_steps[active] = ca.Function(
                "normal_force_newton_step", [alpha, mach, q, thrust, force], [alpha - f / slope])
        return fn

    @cached_property
    def _level_alpha_solver(self) -> Vectorized:
        """:meth:`alpha_for_normal_force` compiled for numpy arrays of (M, q, T, F)."""
        mach, q, thrust, force = (ca.SX.sym(n) for n in ("M", "q", "T", "F"))
        fc = FlightCondition(0.0, 0.0, 0.0, mach, q)
        alpha = self.alpha_for_normal_force(fc, thrust, force, LEVEL_FLIGHT_STEPS)
        return Vectorized.from_expressions("level_alpha", [mach, q, thrust, force], [alpha])

    def __getstate__(self) -> dict[str, Any]:
        # compiled solvers are rebuilt on demand (CasADi buffers do not pickle)
        return {k: v for k, v in self.__dict__.items() if k not in _CACHE_KEYS}

    def level_alpha(self, energy: Any, mass: Any, radius: Any, eta_ab: float, eta_r: float,
                    mode: int) -> np.ndarray:
        """Alpha of level flight, L + T sin(alpha) = m (mu/r^2 - V^2/r) (numpy arrays).

        The condition of Eq. (10b) with the thrust's normal component, shared by the slow
        control and the level axial load of Eq. (32): :meth:`alpha_for_normal_force`,
        compiled, at the flight conditions of (E, r). The result is clamped to the alpha
        range (the caller checks whether level flight is then reached).
        """
        aero = self.vehicle.aero
        r = radius
        with np.errstate(invalid="ignore"):  # above r = -mu/E: no speed; masked by the caller
            v = self.speed_from_energy(energy, r)
            need = self.level_flight_lift(energy, mass, r)
        v = np.nan_to_num(v)
        need = np.nan_to_num(need)
        fc = self.flight_condition(v, r)
        thrust, _ = self.propulsion(fc, eta_ab, eta_r, mode)  # independent of alpha
        alpha = self._level_alpha_solver(fc.mach, fc.dynamic_pressure, thrust, need)[0]
        return np.clip(alpha, aero.alpha_min, aero.alpha_max)

    def level_axial_load(
        self, energy: Any, mass: Any, radius: Any, eta_ab: Any = 1.0, eta_r: Any = 0.0,
        mode: int | None = None,
    ) -> np.ndarray:
        """Level axial load factor a_L = (T - D cos(alpha_L) + L sin(alpha_L))/(m g0), Eq. (32).

        numpy only. alpha_L is the angle of attack of level flight at (E, m, r)
        (:meth:`level_alpha`, the slow control's condition). ``mode=None`` takes the engine's
        preferred mode at each point. The load is Eq. (6a) at that alpha, with the
        thrust-axis components of lift and drag.
        """
        speed = self.speed_from_energy(energy, radius)
        fc = self.flight_condition(speed, radius)
        if mode is None:
            mode = self.vehicle.engine.preferred_mode(fc.mach, fc.altitude)
        shape = np.broadcast(speed, np.asarray(mode), np.asarray(mass)).shape
        modes = np.broadcast_to(np.asarray(mode), shape)
        axial = np.zeros(shape)
        for k in sorted(set(modes.ravel().tolist())):  # np.unique imports numpy.ma
            alpha = self.level_alpha(energy, mass, radius, eta_ab, eta_r, int(k))
            f = self.forces(speed, radius, alpha, eta_ab, eta_r, int(k))
            a_k, _ = self.load_factors(f.thrust, f.lift, f.drag, alpha, mass)
            axial = np.where(modes == k, a_k, axial)
        return axial
