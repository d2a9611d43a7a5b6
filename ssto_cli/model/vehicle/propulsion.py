"""Air-breathing ramjet/scramjet propulsion, the rocket, and their combination (paper Eq. 2).

The paper's engine is "a ramjet with either subsonic or supersonic combustion", the two modes
mutually exclusive, from "a one-dimensional thermodynamic analysis" that "provides maximum
thrust T_max_ab and the corresponding fuel specific impulse Isp_ab"; "the specific impulse of
each individual propulsion mode is assumed not to be affected by throttling". Its data are not
public, so this module builds a representative engine (docs/models.md):

:class:`RamScramCycle`
    The first-order one-dimensional cycle analysis of Heiser and Pratt, *Hypersonic
    Airbreathing Propulsion*, AIAA Education Series, 1994, ch. 5 (stations 0 freestream,
    3 combustor entry, 4 combustor exit, 10 nozzle exit): adiabatic compression with
    efficiency eta_c, constant-pressure heat release of hydrogen with burner efficiency
    eta_b, expansion to ambient pressure with efficiency eta_e, and two modes that differ in
    the combustor-entry state (ramjet: low subsonic entry Mach, exit temperature capped by
    dissociation; scramjet: supersonic entry Mach, entry temperature capped). Pointwise and
    vectorized numpy; it has kinks (the caps), so the optimizer does not use it directly.
:class:`TabulatedEngine`
    The :class:`~ssto_cli.model.vehicle.vehicle.AirBreathingEngine` the rest of the package uses:
    each mode's thrust coefficient C_T = T/(q S_ref) and Isp on a (Mach, altitude) grid,
    represented by bicubic B-splines (``ssto_cli.numerics.spline.BSpline2D``), so that
    ``max_thrust`` and ``specific_impulse`` are twice continuously differentiable and evaluate
    numpy arrays
    and CasADi expressions from one set of coefficients. The grid comes from the cycle
    (:meth:`TabulatedEngine.from_cycle`) or from a user's engine deck
    (:meth:`TabulatedEngine.from_deck`, CSV format in ``ssto_cli.model.vehicle.decks``).
:func:`total_thrust`, :func:`propellant_mass_flow`, :func:`combined_specific_impulse`
    Paper Eq. (2a) (with errata item 2: the second term is eta_r T_max_r) and Eq. (2b).

Validity: the cycle is a first-order model (calorically perfect gases with one cp and gamma
for compression and one for combustion products, no friction, no fuel momentum,
dissociation as the ramjet's temperature cap and, optionally, one equilibrium reaction in the
scramjet, :func:`water_dissociation`; ideal inlet capture schedule); it is meant
for M 2.5-26 and the altitudes of an air-breathing ascent. The tables span M 2.5-26 and
-2 to 110 km by default (set in the vehicle file); inputs outside the grid are clamped to its
edge (the coefficients are held, while the dynamic pressure in T = C_T q S_ref keeps falling
with altitude, so thrust still goes to zero above the atmosphere).

All values are SI (K, m/s, J/kg, m^2, N, s); every number comes from the vehicle file.
"""

from __future__ import annotations

import weakref
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, ClassVar, NamedTuple

import numpy as np

from ssto_cli.model.constants import G0
from ssto_cli.numerics import xp

__all__ = [
    "CaptureAreaSchedule",
    "CycleStations",
    "WATER_FORMATION_GIBBS",
    "GasModel",
    "RamScramCycle",
    "TabulatedEngine",
    "combined_specific_impulse",
    "positive_part",
    "propellant_mass_flow",
    "total_thrust",
    "water_dissociation",
]


# --------------------------------------------------------------------------------------------
# one-dimensional cycle (Heiser and Pratt 1994, ch. 5)
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class GasModel:
    """A calorically perfect gas: constant cp and gamma.

    Parameters
    ----------
    cp
        Specific heat at constant pressure, J/kg/K.
    gamma
        Ratio of specific heats.
    """

    cp: float
    gamma: float

    def __post_init__(self) -> None:
        if not (self.cp > 0.0 and self.gamma > 1.0):
            raise ValueError(f"need cp > 0 and gamma > 1, got cp={self.cp}, gamma={self.gamma}")

    @property
    def gas_constant(self) -> float:
        """R = cp (gamma - 1)/gamma, J/kg/K."""
        return self.cp * (self.gamma - 1.0) / self.gamma


@dataclass(frozen=True)
class CaptureAreaSchedule:
    """Captured free-stream tube area A_c(M), piecewise linear in (ln M, ln A_c).

    The captured stream tube grows with Mach as the forebody shock moves onto the cowl lip
    (vehicle-model.md). Between nodes ln A_c is linear in ln M (a power law A_c ~ M^k on each
    segment). Beyond the end nodes ``extrapolation`` decides: ``hold`` (the default) keeps the
    end node's area, ``linear`` continues the end segments' power laws (a single node gives a
    constant area either way). An inlet's capture area cannot exceed its geometric frontal
    area, which it reaches once the forebody shock is on the cowl lip, so a schedule is not
    continued past its last node unless the vehicle file says so (docs/models.md). The kinks
    at interior nodes are smoothed by the engine tables' splines.

    Parameters
    ----------
    mach
        Node Mach numbers, strictly increasing.
    area
        Capture area at each node, m^2 (positive).
    extrapolation
        ``hold`` or ``linear`` (in ln M, ln A_c) beyond the end nodes.
    """

    mach: tuple[float, ...]
    area: tuple[float, ...]
    extrapolation: str = "hold"

    extrapolations: ClassVar[tuple[str, ...]] = ("hold", "linear")
    """The accepted values of ``extrapolation``."""

    def __post_init__(self) -> None:
        if self.extrapolation not in self.extrapolations:
            raise ValueError(f"capture-area extrapolation must be one of {self.extrapolations}, "
                             f"got {self.extrapolation!r}")
        m = np.asarray(self.mach, float)
        a = np.asarray(self.area, float)
        if m.ndim != 1 or m.shape != a.shape or m.size == 0:
            raise ValueError("capture-area schedule needs equally many Mach and area nodes")
        if np.any(m <= 0.0) or np.any(np.diff(m) <= 0.0):
            raise ValueError(f"capture-area Mach nodes must be positive and increasing: {m}")
        if np.any(a <= 0.0):
            raise ValueError(f"capture areas must be positive: {a}")

    def __call__(self, mach: Any) -> np.ndarray:
        """A_c at Mach ``mach`` (numpy), m^2."""
        lm = np.log(np.asarray(mach, float))
        nodes = np.log(np.asarray(self.mach, float))
        la = np.log(np.asarray(self.area, float))
        if nodes.size == 1:
            return np.full(lm.shape, float(np.exp(la[0])))
        if self.extrapolation == "hold":
            lm = np.clip(lm, nodes[0], nodes[-1])
        # piecewise-linear interpolation (the end segments continued when not held)
        k = np.clip(np.searchsorted(nodes, lm) - 1, 0, nodes.size - 2)
        slope = (la[k + 1] - la[k]) / (nodes[k + 1] - nodes[k])
        return np.exp(la[k] + slope * (lm - nodes[k]))


# --------------------------------------------------------------------------------------------
# heat release limited by dissociation (H2O <-> H2 + 1/2 O2 in equilibrium)
# --------------------------------------------------------------------------------------------
WATER_FORMATION_GIBBS: tuple[float, float] = (-251_890.0, 58.34)
"""(A J/mol, B J/mol/K) of Delta_f G(H2O, gas) = A + B T, the linear fit to the NIST-JANAF
tables (Chase 1998) over 1500-4000 K (-164.376 kJ/mol at 1500 K, -18.518 at 4000 K; within
0.4 kJ/mol of the tabulated -135.528 at 2000 K and -77.163 at 3000 K)."""

R_UNIVERSAL = 8.314462618
"""Molar gas constant, J/mol/K (CODATA 2018)."""

P_STANDARD = 1.0e5
"""Standard-state pressure of the JANAF tables, Pa (1 bar)."""

N2_PER_O2 = 3.76
"""Moles of N2 (with argon) per mole of O2 in air."""


def water_dissociation(temperature: Any, pressure: Any, equivalence_ratio: float) -> np.ndarray:
    """Equilibrium fraction a of the water dissociated, H2O <-> H2 + 1/2 O2 (numpy).

    Products of hydrogen-air at equivalence ratio phi <= 1 (per mole of O2: 2 phi H2 + O2 +
    3.76 N2) with a fraction a of the water dissociated: 2 phi (1 - a) H2O, 2 phi a H2,
    1 - phi + phi a O2, 3.76 N2, n = 4.76 + phi + phi a moles in all. The law of mass action
    with the ideal-gas equilibrium constant K_p(T) = exp(Delta_f G(H2O)(T)/(R T)) gives::

        a/(1 - a) sqrt((1 - phi + phi a)/n) sqrt(p/p0) = K_p(T)

    solved for a by bisection (the left side rises with a from 0 to infinity). Only this one
    reaction is kept (no OH, H or O: a documented simplification, see docs/models.md), so the
    energy not released is the heat of formation of the water not formed, and the fraction
    of the heat release recovered is 1 - a.

    Parameters
    ----------
    temperature
        Static temperature, K.
    pressure
        Static pressure, Pa.
    equivalence_ratio
        phi (values above 1 are taken as 1: the excess hydrogen is left out, which
        overstates the dissociation of a rich mixture slightly).

    Returns
    -------
    numpy.ndarray
        a in [0, 1).
    """
    t = np.asarray(temperature, float)
    return _dissociated_fraction(lambda a: t, pressure, equivalence_ratio)


def _dissociated_fraction(temperature_of: Any, pressure: Any, equivalence_ratio: float
                          ) -> np.ndarray:
    """Bisection for a, the temperature a function of a (it falls as a rises, or is fixed)."""
    phi = min(float(equivalence_ratio), 1.0)
    t0 = np.asarray(temperature_of(0.0), float)
    t0, p = np.broadcast_arrays(t0, np.asarray(pressure, float))
    root_p = np.sqrt(np.maximum(p, 1e-9) / P_STANDARD)
    big_a, big_b = WATER_FORMATION_GIBBS
    lo, hi = np.zeros(t0.shape), np.ones(t0.shape)
    for _ in range(50):
        a = 0.5 * (lo + hi)
        t = np.maximum(np.asarray(temperature_of(a), float), 1.0)
        k = np.exp((big_a + big_b * t) / (R_UNIVERSAL * t))
        lhs = a / (1.0 - a) * np.sqrt((1.0 - phi + phi * a)
                                      / (N2_PER_O2 + 1.0 + phi + phi * a)) * root_p
        high = lhs > k
        hi = np.where(high, a, hi)
        lo = np.where(high, lo, a)
    return 0.5 * (lo + hi)


class CycleStations(NamedTuple):
    """Station values of the one-dimensional cycle (Heiser and Pratt station numbers)."""

    freestream_speed: np.ndarray
    """V0 = M0 a0, m/s."""
    freestream_temperature: np.ndarray
    """T0, K."""
    entry_temperature: np.ndarray
    """T3, combustor-entry static temperature, K."""
    entry_speed: np.ndarray
    """V3, m/s."""
    pressure_ratio: np.ndarray
    """p3/p0 = p4/p0 (constant-pressure combustor)."""
    exit_temperature_combustor: np.ndarray
    """T4, combustor-exit static temperature, K."""
    exit_speed_combustor: np.ndarray
    """V4, m/s."""
    nozzle_exit_temperature: np.ndarray
    """T10, K."""
    nozzle_exit_speed: np.ndarray
    """V10, m/s."""
    fuel_air_ratio: float
    """f = phi f_st."""
    specific_thrust: np.ndarray
    """F/mdot0 = (1 + f) V10 - V0, m/s (p10 = p0: no pressure thrust)."""
    specific_impulse: np.ndarray
    """Isp = (F/mdot0)/(g0 f), s."""
    recovered_fraction: np.ndarray | float = 1.0
    """Fraction of the burnt fuel's heat released in the combustor, 1 - a (dissociation)."""


@dataclass(frozen=True)
class RamScramCycle:
    """Two-mode (ramjet / scramjet) first-order one-dimensional hydrogen engine cycle.

    Heiser and Pratt (1994), ch. 5, with station 0 the freestream, 3 the combustor entry,
    4 the combustor exit and 10 the nozzle exit; all processes adiabatic, burner at constant
    pressure without friction or fuel momentum, nozzle expanding to p10 = p0.

    Compression (total enthalpy conserved, gas ``compression_gas``)::

        h_t = cp_c T0 + V0^2/2,   T3 from the mode (below),   V3 = sqrt(2 (h_t - cp_c T3))
        psi = T3/T0,   p3/p0 = [psi / (psi (1 - eta_c) + eta_c)]^(cp_c/R_c)

    (the compression efficiency eta_c = (h3 - h_x)/(h3 - h0), h_x the enthalpy at p0 on the
    isentrope through station 3, Heiser and Pratt's definition). Combustion (constant
    pressure, fuel mass f = phi f_st, heat release of min(phi, 1) f_st, gas
    ``combustion_gas``)::

        V4 = V3/(1 + f)
        T4 = [cp_c T3 + V3^2/2 + eta_b min(phi, 1) f_st h_PR] / ((1 + f) cp_b) - V4^2/(2 cp_b)

    Expansion (efficiency eta_e = (h4 - h10)/(h4 - h10x))::

        T10 = T4 [1 - eta_e (1 - (p0/p3)^(R_b/cp_b))],   V10 = sqrt(V4^2 + 2 cp_b (T4 - T10))
        F/mdot0 = (1 + f) V10 - V0,   Isp = (F/mdot0)/(g0 f)

    Modes:

    - ``ramjet``: the flow is diffused to the low subsonic combustor-entry Mach
      ``ramjet_entry_mach`` (T3 = T_t0/(1 + (gamma_c - 1)/2 M3^2), near the total
      temperature); T4 is capped at ``ramjet_exit_temperature_max`` (dissociation), so the
      heat release shrinks and then vanishes as T_t0 climbs.
    - ``scramjet``: the combustor entry stays supersonic at ``scramjet_entry_mach``, with T3
      capped at ``scramjet_entry_temperature_max`` (above that the inlet compresses less and
      the entry Mach rises).

    The caps are ``min`` functions; with ``cap_smoothing`` > 0 they are the C-infinity
    ``xp.smooth_min`` of that width (K), which keeps the tables smooth (0 gives the exact
    kinked cycle).

    Parameters
    ----------
    fuel_heating_value
        h_PR, J/kg (hydrogen: 119.954 MJ/kg, Heiser and Pratt 1994).
    stoichiometric_fuel_air_ratio
        f_st (hydrogen-air: 0.0291).
    equivalence_ratio
        phi.
    compression_gas, combustion_gas
        cp and gamma of the compression process and of the combustion products.
    compression_efficiency, burner_efficiency, expansion_efficiency
        eta_c, eta_b, eta_e.
    ramjet_entry_mach
        Ramjet combustor-entry Mach number M3 (subsonic).
    ramjet_exit_temperature_max
        Ramjet combustor-exit temperature cap, K.
    scramjet_entry_mach
        Scramjet combustor-entry Mach number M3 (supersonic).
    scramjet_entry_temperature_max
        Scramjet combustor-entry temperature cap, K.
    capture_area
        A_c(M), m^2.
    cap_smoothing
        Width of the smooth minimum of the temperature caps, K (0: exact minimum).
    g0
        Standard gravity of the Isp definition, m/s^2.
    scramjet_dissociation
        Limit the scramjet's heat release by the equilibrium dissociation of water at the
        combustor exit (:func:`water_dissociation`, solved together with T4 at the combustor
        pressure p3); the nozzle flow is frozen (no recombination). Needs the freestream
        pressure (``stations(..., pressure=)``).
    """

    fuel_heating_value: float
    stoichiometric_fuel_air_ratio: float
    equivalence_ratio: float
    compression_gas: GasModel
    combustion_gas: GasModel
    compression_efficiency: float
    burner_efficiency: float
    expansion_efficiency: float
    ramjet_entry_mach: float
    ramjet_exit_temperature_max: float
    scramjet_entry_mach: float
    scramjet_entry_temperature_max: float
    capture_area: CaptureAreaSchedule
    cap_smoothing: float = 0.0
    g0: float = G0
    scramjet_dissociation: bool = False

    modes: ClassVar[tuple[str, ...]] = ("ramjet", "scramjet")
    """Mode names; an engine mode index refers to this order."""

    def __post_init__(self) -> None:
        for name in ("compression_efficiency", "burner_efficiency", "expansion_efficiency"):
            value = getattr(self, name)
            if not 0.0 < value <= 1.0:
                raise ValueError(f"{name} must be in (0, 1], got {value}")
        if not self.equivalence_ratio > 0.0:
            raise ValueError(f"equivalence_ratio must be positive, got {self.equivalence_ratio}")
        if not 0.0 <= self.ramjet_entry_mach < 1.0:
            raise ValueError(f"ramjet_entry_mach must be subsonic, got {self.ramjet_entry_mach}")
        if not self.scramjet_entry_mach > 1.0:
            raise ValueError(
                f"scramjet_entry_mach must be supersonic, got {self.scramjet_entry_mach}"
            )

    def mode_index(self, mode: int | str) -> int:
        """Index of a mode given by index or name."""
        return _mode_index(self.modes, mode)

    def _cap(self, value: np.ndarray, cap: float) -> np.ndarray:
        if self.cap_smoothing > 0.0:
            return xp.smooth_min(value, cap, self.cap_smoothing)
        return np.minimum(value, cap)

    def stations(
        self, mach: Any, temperature: Any, speed_of_sound: Any, mode: int | str,
        pressure: Any = None,
    ) -> CycleStations:
        """Evaluate the cycle for a freestream (M0, T0, a0) (numpy, vectorized).

        Parameters
        ----------
        mach
            Flight Mach number M0.
        temperature
            Freestream static temperature T0, K.
        speed_of_sound
            Freestream speed of sound a0, m/s (V0 = M0 a0).
        mode
            ``"ramjet"``/``"scramjet"`` or index 0/1.
        pressure
            Freestream static pressure p0, Pa: needed only with ``scramjet_dissociation``.

        Returns
        -------
        CycleStations
            Station temperatures and speeds, specific thrust and Isp (broadcast shape).
        """
        k = self.mode_index(mode)
        m0, t0, a0 = np.broadcast_arrays(
            np.asarray(mach, float), np.asarray(temperature, float),
            np.asarray(speed_of_sound, float),
        )
        cc, cb = self.compression_gas, self.combustion_gas
        v0 = m0 * a0
        h_t = cc.cp * t0 + 0.5 * v0**2
        t_t = h_t / cc.cp
        if k == 0:
            t3 = t_t / (1.0 + 0.5 * (cc.gamma - 1.0) * self.ramjet_entry_mach**2)
        else:
            t3 = t_t / (1.0 + 0.5 * (cc.gamma - 1.0) * self.scramjet_entry_mach**2)
            t3 = self._cap(t3, self.scramjet_entry_temperature_max)
        v3 = np.sqrt(np.maximum(2.0 * (h_t - cc.cp * t3), 0.0))
        psi = t3 / t0
        p_ratio = (psi / (psi * (1.0 - self.compression_efficiency)
                          + self.compression_efficiency)) ** (cc.cp / cc.gas_constant)
        f = self.equivalence_ratio * self.stoichiometric_fuel_air_ratio
        # a rich mixture carries more mass but releases no more heat than a stoichiometric one
        f_burnt = min(self.equivalence_ratio, 1.0) * self.stoichiometric_fuel_air_ratio
        v4 = v3 / (1.0 + f)
        t4_cold = (cc.cp * t3 + 0.5 * v3**2) / ((1.0 + f) * cb.cp) - 0.5 * v4**2 / cb.cp
        heat = self.burner_efficiency * f_burnt * self.fuel_heating_value / ((1.0 + f) * cb.cp)
        recovered: np.ndarray | float = 1.0
        if k == 1 and self.scramjet_dissociation:
            if pressure is None:
                raise ValueError("the scramjet's dissociation limit needs the freestream "
                                 "pressure")
            p3 = np.asarray(pressure, float) * p_ratio
            a = _dissociated_fraction(lambda x: t4_cold + (1.0 - x) * heat, p3,
                                      self.equivalence_ratio)
            recovered = 1.0 - a
        t4 = t4_cold + recovered * heat
        if k == 0:
            t4 = self._cap(t4, self.ramjet_exit_temperature_max)
        # below M ~2 a scramjet inlet would expand (p3 < p0); the clip keeps the square root
        # real there (the tables start at M 2.5, where p3 > p0 for both modes)
        t10 = t4 * (1.0 - self.expansion_efficiency
                    * (1.0 - p_ratio ** (-cb.gas_constant / cb.cp)))
        v10 = np.sqrt(np.maximum(v4**2 + 2.0 * cb.cp * (t4 - t10), 0.0))
        fs = (1.0 + f) * v10 - v0
        return CycleStations(
            freestream_speed=v0, freestream_temperature=t0, entry_temperature=t3,
            entry_speed=v3, pressure_ratio=p_ratio, exit_temperature_combustor=t4,
            exit_speed_combustor=v4, nozzle_exit_temperature=t10, nozzle_exit_speed=v10,
            fuel_air_ratio=f, specific_thrust=fs, specific_impulse=fs / (self.g0 * f),
            recovered_fraction=recovered,
        )

    def at_altitude(
        self, mach: Any, altitude: Any, mode: int | str, atmosphere: Any = None
    ) -> CycleStations:
        """Evaluate the cycle with the freestream T0 and a0 of a model at ``altitude`` (m).

        Parameters
        ----------
        mach, altitude
            Flight Mach number and geometric altitude, m.
        mode
            Mode name or index.
        atmosphere
            An object with ``temperature(z)`` and ``speed_of_sound(z)``; ``None`` takes the
            exact US 1976 atmosphere (``ssto_cli.model.atmosphere.us76``).

        Returns
        -------
        CycleStations
        """
        t0, a0, p0 = _freestream(altitude, atmosphere)
        return self.stations(mach, t0, a0, mode, p0)

    def thrust_coefficient(
        self, mach: Any, altitude: Any, mode: int | str, reference_area: float,
        atmosphere: Any = None,
    ) -> np.ndarray:
        """Maximum-thrust coefficient C_T = T/(q S_ref) of the cycle (numpy).

        With T = rho0 V0 A_c (F/mdot0) and q = rho0 V0^2/2, C_T = 2 A_c (F/mdot0)/(V0 S_ref):
        the density cancels, and altitude enters only through T0 and a0.

        Parameters
        ----------
        mach, altitude
            Flight Mach number and geometric altitude (m).
        mode
            Mode name or index.
        reference_area
            S_ref, m^2.
        atmosphere
            Freestream model as in :meth:`at_altitude` (default: exact US 1976).

        Returns
        -------
        numpy.ndarray
            C_T (negative where the cycle gives negative specific thrust).
        """
        st = self.at_altitude(mach, altitude, mode, atmosphere)
        area = self.capture_area(np.broadcast_to(np.asarray(mach, float), st.specific_thrust.shape))
        return 2.0 * area * st.specific_thrust / (st.freestream_speed * reference_area)

    def thrust(self, mach: Any, altitude: Any, mode: int | str) -> np.ndarray:
        """Maximum thrust T = rho0 V0 A_c(M) (F/mdot0) of the cycle, N (numpy, US 1976)."""
        from ssto_cli.model.atmosphere import us76

        state = us76(np.asarray(altitude, float))
        st = self.stations(mach, state.temperature, state.speed_of_sound, mode, state.pressure)
        area = self.capture_area(np.broadcast_to(np.asarray(mach, float), st.specific_thrust.shape))
        return state.density * st.freestream_speed * area * st.specific_thrust


def _freestream(altitude: Any, atmosphere: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Freestream temperature, speed of sound and pressure (default model: exact US 1976)."""
    z = np.asarray(altitude, float)
    if atmosphere is None:
        from ssto_cli.model.atmosphere import us76

        state = us76(z)
        return state.temperature, state.speed_of_sound, state.pressure
    return (np.asarray(atmosphere.temperature(z)), np.asarray(atmosphere.speed_of_sound(z)),
            np.asarray(atmosphere.pressure(z)))


# --------------------------------------------------------------------------------------------
# smooth tabulated engine
# --------------------------------------------------------------------------------------------
_DECK_STACKS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
"""Each :class:`TabulatedEngine`'s decks as one spline stack, built at the first use."""


def positive_part(x: Any, width: float) -> Any:
    """C-infinity positive part ``(x + sqrt(x^2 + width^2))/2`` (numpy or CasADi).

    Always > 0; it exceeds max(x, 0) by width/2 at x = 0 and by about width^2/(4|x|) far from
    0, so it equals x to within that for x >> width and goes to 0 like width^2/(4|x|) for
    x << -width.
    """
    return 0.5 * (x + xp.sqrt(x * x + width * width))


def _mode_index(modes: Sequence[str], mode: int | str) -> int:
    if isinstance(mode, str):
        if mode not in modes:
            raise ValueError(f"unknown engine mode {mode!r}; the modes are {tuple(modes)}")
        return list(modes).index(mode)
    k = int(mode)
    if not 0 <= k < len(modes):
        raise ValueError(f"engine mode index {mode} out of range for modes {tuple(modes)}")
    return k


class TabulatedEngine:
    """Smooth air-breathing engine from per-mode C_T(M, h) and Isp(M, h) tables.

    Implements :class:`~ssto_cli.model.vehicle.vehicle.AirBreathingEngine`. For mode k::

        C_T = P_w(S_CT_k(M, h)),   T_max_ab = C_T q S_ref,   q = rho(h) (M a(h))^2 / 2
        Isp_ab = smooth_max(S_Isp_k(M, h), Isp_floor, w_Isp)

    with S_CT_k, S_Isp_k interpolating bicubic B-splines through the table, clamped to the
    grid, ``P_w`` the smooth positive part :func:`positive_part` of width
    ``thrust_coefficient_smoothing`` (so the thrust is never negative and fades smoothly to
    ~0 where the table says the mode no longer works), and the Isp floor keeping the mass
    flow T/(g0 Isp) finite and positive where the tabulated Isp of a dead mode is ~0 or
    negative. rho and a come from the same smooth atmosphere as the equations of motion.

    Why C_T and not T: in the cycle C_T = 2 A_c (F/mdot0)/(V0 S_ref) does not depend on
    density, so it varies by a few percent with altitude (through T0) where T varies by
    orders of magnitude; a spline of T in altitude would ring, and could turn negative, in
    the thin upper atmosphere, while T = C_T q S_ref inherits the exact density profile of the
    smooth atmosphere.

    Parameters
    ----------
    modes
        Mode names (the index order of ``max_thrust(..., mode)``).
    mach, altitude
        Strictly increasing grid vectors (altitude in m), at least 2 points each (4 for
        bicubic splines; fewer lower the degree).
    thrust_coefficient, specific_impulse
        Arrays of shape (len(modes), len(mach), len(altitude)): C_T on ``reference_area`` and
        Isp in s.
    reference_area
        S_ref, m^2.
    atmosphere
        Smooth atmosphere with ``density(h)`` and ``speed_of_sound(h)`` (numpy and CasADi);
        ``None`` takes ``ssto_cli.model.atmosphere.standard_atmosphere()``.
    thrust_coefficient_smoothing
        Width of the positive part of C_T.
    isp_floor
        Lower bound of Isp, s.
    isp_floor_smoothing
        Width of the smooth maximum with the floor, s.
    operability
        ``(q_off, q_full)``, Pa: the engine's combustion-sustainment limit. The maximum
        thrust is multiplied by ``smoothstep((q - q_off)/(q_full - q_off))``, so it fades
        smoothly (C2) from full at q >= q_full to zero at q <= q_off; ``None`` for no limit.
        A one-dimensional cycle knows nothing of combustor blow-out at low pressure and would
        otherwise produce thrust, at its high Isp, in the thin air at 80 km.
    """

    def __init__(
        self,
        modes: Sequence[str],
        mach: np.ndarray,
        altitude: np.ndarray,
        thrust_coefficient: np.ndarray,
        specific_impulse: np.ndarray,
        reference_area: float,
        atmosphere: Any = None,
        thrust_coefficient_smoothing: float = 1.0e-3,
        isp_floor: float = 200.0,
        isp_floor_smoothing: float = 50.0,
        operability: tuple[float, float] | None = None,
    ) -> None:
        from ssto_cli.numerics.spline import BSpline2D, share_cells

        self.modes: tuple[str, ...] = tuple(modes)
        self.mach = np.asarray(mach, float)
        self.altitude = np.asarray(altitude, float)
        ct = np.asarray(thrust_coefficient, float)
        isp = np.asarray(specific_impulse, float)
        shape = (len(self.modes), self.mach.size, self.altitude.size)
        if len(set(self.modes)) != len(self.modes) or not self.modes:
            raise ValueError(f"engine modes must be distinct and non-empty: {self.modes}")
        for name, grid in (("mach", self.mach), ("altitude", self.altitude)):
            if grid.ndim != 1 or grid.size < 2 or np.any(np.diff(grid) <= 0.0):
                raise ValueError(f"the {name} grid must be increasing with >= 2 points")
        if ct.shape != shape or isp.shape != shape:
            raise ValueError(
                f"tables must have shape {shape} (modes, mach, altitude); "
                f"got {ct.shape} and {isp.shape}"
            )
        if not (np.all(np.isfinite(ct)) and np.all(np.isfinite(isp))):
            raise ValueError("engine tables contain non-finite values")
        if not reference_area > 0.0:
            raise ValueError(f"reference_area must be positive, got {reference_area}")
        if atmosphere is None:
            from ssto_cli.model.atmosphere import standard_atmosphere

            atmosphere = standard_atmosphere()
        self.reference_area = float(reference_area)
        self.atmosphere = atmosphere
        self.thrust_coefficient_smoothing = float(thrust_coefficient_smoothing)
        self.isp_floor = float(isp_floor)
        self.isp_floor_smoothing = float(isp_floor_smoothing)
        if operability is not None:
            q_off, q_full = (float(v) for v in operability)
            if not 0.0 <= q_off < q_full:
                raise ValueError(f"operability needs 0 <= q_off < q_full, got {operability}")
            operability = (q_off, q_full)
        self.operability = operability
        self.thrust_coefficient_table = ct
        self.specific_impulse_table = isp
        degree = (min(3, self.mach.size - 1), min(3, self.altitude.size - 1))
        self._ct = [BSpline2D.interpolate(self.mach, self.altitude, c, degree=degree) for c in ct]
        self._isp = [
            BSpline2D.interpolate(self.mach, self.altitude, s, degree=degree) for s in isp
        ]
        for ct_mode, isp_mode in zip(self._ct, self._isp, strict=True):
            share_cells(ct_mode, isp_mode)  # one cell look-up per mode in the CasADi forms

    # --- construction ---------------------------------------------------------------------
    @classmethod
    def from_cycle(
        cls,
        cycle: RamScramCycle,
        reference_area: float,
        mach: np.ndarray,
        altitude: np.ndarray,
        **kwargs: Any,
    ) -> TabulatedEngine:
        """Tabulate a :class:`RamScramCycle` on a (Mach, altitude) grid.

        The freestream T0 and a0 at the nodes come from the engine's smooth atmosphere (the
        one of T = C_T q S_ref and of the equations of motion), not from the exact US 1976
        form, whose temperature has kinks at the layer boundaries (11 km, 20 km, ...) that a
        spline through a 2 km grid would miss by up to 3 % in C_T near the tropopause.

        Parameters
        ----------
        cycle
            The engine cycle.
        reference_area
            S_ref, m^2.
        mach, altitude
            Grid vectors (altitude in m).
        **kwargs
            ``atmosphere`` and the smoothing parameters of :class:`TabulatedEngine`.

        Returns
        -------
        TabulatedEngine
        """
        if kwargs.get("atmosphere") is None:
            from ssto_cli.model.atmosphere import standard_atmosphere

            kwargs["atmosphere"] = standard_atmosphere()
        atm = kwargs["atmosphere"]
        mm, hh = np.meshgrid(np.asarray(mach, float), np.asarray(altitude, float), indexing="ij")
        modes = range(len(cycle.modes))
        ct = np.stack([cycle.thrust_coefficient(mm, hh, k, reference_area, atm) for k in modes])
        isp = np.stack([cycle.at_altitude(mm, hh, k, atm).specific_impulse for k in modes])
        return cls(cycle.modes, mach, altitude, ct, isp, reference_area, **kwargs)

    @classmethod
    def from_deck(cls, deck: Any, reference_area: float, **kwargs: Any) -> TabulatedEngine:
        """Build from an :class:`ssto_cli.model.vehicle.decks.EngineDeck`.

        A deck that gives thrust in N is turned into C_T = T/(q S_ref) with q from the
        engine's smooth atmosphere at each node, so ``max_thrust`` reproduces the deck's
        thrust at the nodes.

        Parameters
        ----------
        deck
            The engine deck.
        reference_area
            S_ref, m^2 (the reference of the deck's C_T, or of the conversion from N).
        **kwargs
            ``atmosphere`` and the smoothing parameters of :class:`TabulatedEngine`.

        Returns
        -------
        TabulatedEngine
        """
        if deck.thrust_coefficient is not None:
            ct = np.asarray(deck.thrust_coefficient, float)
        else:
            atmosphere = kwargs.get("atmosphere")
            if atmosphere is None:
                from ssto_cli.model.atmosphere import standard_atmosphere

                atmosphere = kwargs["atmosphere"] = standard_atmosphere()
            mm, hh = np.meshgrid(deck.mach, deck.altitude, indexing="ij")
            q = 0.5 * atmosphere.density(hh) * (mm * atmosphere.speed_of_sound(hh)) ** 2
            ct = np.asarray(deck.thrust, float) / (q * reference_area)[None, :, :]
        return cls(
            deck.modes, deck.mach, deck.altitude, ct, deck.specific_impulse, reference_area,
            **kwargs,
        )

    # --- AirBreathingEngine ---------------------------------------------------------------
    def mode_index(self, mode: int | str) -> int:
        """Index of a mode given by index or name."""
        return _mode_index(self.modes, mode)

    def _args(self, mach: Any, altitude: Any) -> tuple[Any, Any]:
        if xp.is_symbolic(mach, altitude):
            return mach, altitude
        m, h = np.broadcast_arrays(np.asarray(mach, float), np.asarray(altitude, float))
        return m, h

    def thrust_coefficient(self, mach: Any, altitude: Any, mode: int | str) -> Any:
        """Smooth, positive maximum-thrust coefficient C_T = T_max_ab/(q S_ref) of a mode.

        Parameters
        ----------
        mach, altitude
            Mach number and geometric altitude (m); numpy arrays or CasADi expressions.
        mode
            Mode index or name.

        Returns
        -------
        Any
            C_T (> 0) in the type of the inputs.
        """
        m, h = self._args(mach, altitude)
        raw = self._ct[self.mode_index(mode)](m, h)
        return positive_part(raw, self.thrust_coefficient_smoothing)

    def max_thrust(self, mach: Any, altitude: Any, mode: int | str) -> Any:
        """T_max_ab = C_T(M, h) q S_ref of a mode, N (numpy or CasADi)."""
        m, h = self._args(mach, altitude)
        a = self.atmosphere.speed_of_sound(h)
        q = 0.5 * self.atmosphere.density(h) * (m * a) ** 2
        thrust = self.thrust_coefficient(m, h, mode) * q * self.reference_area
        if self.operability is None:
            return thrust
        q_off, q_full = self.operability
        return thrust * xp.smoothstep((q - q_off) / (q_full - q_off))

    def deck_values(self, mach: np.ndarray, altitude: np.ndarray, density: np.ndarray | None = None,
                    speed_of_sound: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """T_max_ab and Isp_ab of every mode at (M, h), numpy only: two (modes, *shape) arrays.

        The values of :meth:`max_thrust` and :meth:`specific_impulse`, from one evaluation of
        all the decks' splines (they share the grid, so their knots) instead of two per mode;
        ``density`` and ``speed_of_sound`` are the engine's atmosphere at ``altitude`` when
        the caller has them (looked up otherwise).
        """
        m, h = self._args(mach, altitude)
        if density is None or speed_of_sound is None:
            density, speed_of_sound = self.atmosphere.density(h), self.atmosphere.speed_of_sound(h)
        n = len(self.modes)
        raw = self._deck_stack(m, h)
        return self.deck_from_raw(raw[:n], raw[n:], m, density, speed_of_sound)

    def raw_deck_values(self, mach: np.ndarray, altitude: np.ndarray) -> np.ndarray:
        """The decks' splines S_CT_k, S_Isp_k of every mode at (M, h), numpy only.

        An array (2 x modes, *shape): the C_T splines of the modes, then their Isp splines,
        before the positive part and the Isp floor (:meth:`deck_from_raw`).
        """
        if (isinstance(mach, np.ndarray) and isinstance(altitude, np.ndarray)
                and mach.shape == altitude.shape and mach.dtype == altitude.dtype == np.float64):
            return self._deck_stack(mach, altitude)  # already what _args would make
        m, h = self._args(mach, altitude)
        return self._deck_stack(m, h)

    def deck_from_raw(self, raw_ct: Any, raw_isp: Any, mach: Any, density: Any,
                      speed_of_sound: Any) -> tuple[Any, Any]:
        """T_max_ab and Isp_ab from the decks' spline values (numpy or CasADi).

        The arithmetic of :meth:`max_thrust` and :meth:`specific_impulse` after the spline
        look-ups: ``T_max_ab = P_w(S_CT) q S_ref`` (times the operability smoothstep), ``q =
        rho (M a)^2 / 2``, ``Isp_ab = smooth_max(S_Isp, Isp_floor, w_Isp)``; :meth:`deck_values`
        applies it to the raw values of all the decks at once.
        """
        q = 0.5 * density * (mach * speed_of_sound) ** 2
        thrust = positive_part(raw_ct, self.thrust_coefficient_smoothing) * q * self.reference_area
        if self.operability is not None:
            q_off, q_full = self.operability
            thrust = thrust * xp.smoothstep((q - q_off) / (q_full - q_off))
        return thrust, xp.smooth_max(raw_isp, self.isp_floor, self.isp_floor_smoothing)

    def _deck_stack(self, mach: np.ndarray, altitude: np.ndarray) -> np.ndarray:
        # kept beside the engine, not in it: the engine's pickled bytes key the caches
        stack = _DECK_STACKS.get(self)
        if stack is None:
            from ssto_cli.numerics.spline import SplineStack2D

            stack = _DECK_STACKS[self] = SplineStack2D([*self._ct, *self._isp])
        return stack(mach, altitude)

    def specific_impulse(self, mach: Any, altitude: Any, mode: int | str) -> Any:
        """Isp_ab of a mode (independent of throttle), s (numpy or CasADi)."""
        m, h = self._args(mach, altitude)
        raw = self._isp[self.mode_index(mode)](m, h)
        return xp.smooth_max(raw, self.isp_floor, self.isp_floor_smoothing)

    def preferred_mode(self, mach: Any, altitude: Any) -> np.ndarray:
        """Index of the mode with the larger maximum thrust at (M, h) (numpy only).

        The modes are mutually exclusive; the paper's constraint tracker switches "when their
        thrust levels are equal", i.e. it always flies the mode with the larger T_max_ab.
        Ties go to the lower index (the ramjet).
        """
        m, h = self._args(mach, altitude)
        modes = range(len(self.modes))
        ct = np.stack([np.asarray(self.thrust_coefficient(m, h, k)) for k in modes])
        return np.argmax(ct, axis=0)

    def __repr__(self) -> str:
        return (
            f"TabulatedEngine(modes={self.modes}, mach=[{self.mach[0]:g}, {self.mach[-1]:g}], "
            f"altitude=[{self.altitude[0]:g}, {self.altitude[-1]:g}] m, "
            f"S_ref={self.reference_area:g} m^2)"
        )


# --------------------------------------------------------------------------------------------
# air-breather + rocket (paper Eq. 2)
# --------------------------------------------------------------------------------------------
def total_thrust(eta_ab: Any, t_max_ab: Any, eta_r: Any, t_max_r: Any) -> Any:
    """Total thrust T = eta_ab T_max_ab + eta_r T_max_r, paper Eq. (2a), N.

    The printed Eq. (2a) has T_max_ab in the second term; it is the rocket's T_max_r
    (errata item 2).

    Parameters
    ----------
    eta_ab, eta_r
        Air-breathing and rocket throttles in [0, 1].
    t_max_ab, t_max_r
        Maximum air-breathing and rocket thrust, N.

    Returns
    -------
    Any
        Thrust, N (numpy or CasADi).
    """
    return eta_ab * t_max_ab + eta_r * t_max_r


def propellant_mass_flow(
    eta_ab: Any, t_max_ab: Any, isp_ab: Any, eta_r: Any, t_max_r: Any, isp_r: Any,
    g0: float = G0,
) -> Any:
    """Propellant flow mdot = T_ab/(g0 Isp_ab) + T_r/(g0 Isp_r), kg/s (Eqs. 1d, 2b).

    This is Eq. (1d) with the Isp of Eq. (2b) substituted; summed this way it has no 0/0 at
    zero throttle. The equations of motion should use it rather than T/(g0 Isp).

    Parameters
    ----------
    eta_ab, eta_r
        Throttles.
    t_max_ab, t_max_r
        Maximum thrusts, N.
    isp_ab, isp_r
        Specific impulses (throttle-independent), s.
    g0
        Standard gravity, m/s^2.

    Returns
    -------
    Any
        Mass flow, kg/s (numpy or CasADi).
    """
    return eta_ab * t_max_ab / (g0 * isp_ab) + eta_r * t_max_r / (g0 * isp_r)


def combined_specific_impulse(
    eta_ab: Any, t_max_ab: Any, isp_ab: Any, eta_r: Any, t_max_r: Any, isp_r: Any
) -> Any:
    """Return the combined specific impulse of air-breather and rocket, paper Eq. (2b), s.

    Isp = Isp_ab Isp_r (T_ab + T_r) / (T_ab Isp_r + T_r Isp_ab), T_ab = eta_ab T_max_ab,
    T_r = eta_r T_max_r: the thrust-weighted harmonic mean, so that T/(g0 Isp) is the sum of
    the two propellant flows. At zero total thrust the ratio is 0/0 and undefined; this
    function returns Isp_ab there (a value for reports, not a limit).

    Parameters
    ----------
    eta_ab, eta_r
        Throttles.
    t_max_ab, t_max_r
        Maximum thrusts, N.
    isp_ab, isp_r
        Specific impulses, s.

    Returns
    -------
    Any
        Isp, s (numpy or CasADi).
    """
    t_ab = eta_ab * t_max_ab
    t_r = eta_r * t_max_r
    den = t_ab * isp_r + t_r * isp_ab
    safe = xp.where(den > 0, den, 1.0)
    return xp.where(den > 0, isp_ab * isp_r * (t_ab + t_r) / safe, isp_ab + 0.0 * den)
