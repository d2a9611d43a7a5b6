"""U.S. Standard Atmosphere 1976: the exact form, and a smooth model for the optimizer.

Two models from one source:

- :func:`us76` -- the exact form, numpy only, vectorized. Below 86 km it is the standard's
  closed form (hydrostatic equation with the molecular-scale temperature T_M linear in
  geopotential altitude); it reproduces the printed Table I to within one unit of the last
  printed digit (the tables truncate some columns). From 86 km up the standard solves
  diffusion equations for each gas species; that is not repeated here. Instead the density
  is the cubic spline of ln(rho) through the standard's printed density nodes
  (``data/us76_density_above_86km.csv``), the kinetic temperature is given by the standard's
  own equations, and the pressure follows from hydrostatic equilibrium.
- :class:`SmoothAtmosphere` (:func:`standard_atmosphere`) -- cubic least-squares B-splines of
  ln(rho), speed of sound, temperature and ln(p) fitted to the exact form. It is twice
  continuously differentiable, as the optimizer and the dynamic-pressure controller (paper
  Eq. (30): beta and d beta/dr) need, and evaluates numpy arrays and CasADi ``SX``/``MX``
  expressions alike (:mod:`ssto_cli.numerics.spline`).

Range of validity
-----------------
- Exact form: geometric altitude -5 km to 300 km (``Z_MIN_EXACT``, ``Z_MAX_EXACT``); outside it
  :func:`us76` raises ``ValueError`` rather than extrapolate the standard. Below 86 km it is
  exact. From 86 to 200 km the density is within 0.3 % of Table I (0.05 % up to 130 km; the
  0.26 % is at 140 km, in the 130-150 km gap between printed nodes) and the pressure within
  0.5 %. From 200 to 300 km the nodes are 50 km apart; the interpolation error there cannot be
  checked against printed rows and is estimated at a few tenths of a percent. Above 300 km the
  nodes thin out to 400, 500 and 1000 km: Table I at 750 km is missed by 9 %, and the pressure
  (integrated down from the top) by 8 % at 500 km; hence the top at 300 km.
- Smooth model: -2 km to 200 km; arguments outside are clamped (every quantity holds its
  boundary value). Its departure from the exact form is measured by :func:`smooth_model_error`
  and stated in ``docs/models.md``.
- Speed of sound is not defined by the standard above 86 km (it is tabulated only below).
  Here it is sqrt(gamma R* T / M0) with the kinetic temperature T there: the standard's
  Eq. (50) continued with T in place of T_M.

Sources
-------
U.S. Standard Atmosphere, 1976, NOAA-S/T 76-1562 (NASA-TM-X-74335), Washington, DC, 1976:
defining constants (its Table 2), layer bases and lapse rates (Table 4), the temperature
structure above 86 km (Table 5 and Eqs. (25)-(32)), molecular-weight ratios 80-86 km
(Table 8), printed values (Table I). Equation numbers as in that document, Part 1. Every
constant is listed again, with its source, in ``docs/models.md``.
"""

from __future__ import annotations

import functools
import math
import weakref
from dataclasses import dataclass
from importlib import resources
from typing import Any, Final

import numpy as np
from numpy.typing import ArrayLike

from ssto_cli.model.constants import G0
from ssto_cli.numerics import xp
from ssto_cli.numerics.roots import brent_root
from ssto_cli.numerics.spline import BSpline1D, SplineStack1D, share_cells

__all__ = [
    "AtmosphereRangeError",
    "AtmosphereState",
    "SmoothAtmosphere",
    "altitude_for_density",
    "altitude_for_dynamic_pressure",
    "geopotential_altitude",
    "smooth_model_error",
    "standard_atmosphere",
    "us76",
    "R_STAR",
    "M0",
    "R0",
    "GAMMA",
    "T0",
    "P0",
    "Z_MIN_EXACT",
    "Z_MAX_EXACT",
]

# --- defining constants (the standard's Table 2) ------------------------------------------
R_STAR: Final[float] = 8314.32
"""Universal gas constant R*, J/(kmol K), the standard's value (not today's CODATA 8314.46)."""
M0: Final[float] = 28.9644
"""Sea-level mean molecular weight M0, kg/kmol."""
R0: Final[float] = 6_356_766.0
"""Effective Earth radius r0 for geopotential altitude (Eq. (18)), m."""
GAMMA: Final[float] = 1.40
"""Ratio of specific heats of air (Eq. (50))."""
T0: Final[float] = 288.15
"""Sea-level temperature, K."""
P0: Final[float] = 101_325.0
"""Sea-level pressure, Pa."""

Z_MIN_EXACT: Final[float] = -5_000.0
"""Lowest geometric altitude of the exact form (the bottom of the standard's tables), m."""
Z_MAX_EXACT: Final[float] = 300_000.0
"""Highest geometric altitude of the exact form, m (see the module docstring)."""
Z_86: Final[float] = 86_000.0
"""Geometric altitude where the standard's upper model begins, m."""

# g0 M0 / R*: the hydrostatic constant, K/m'.
_GMR: Final[float] = G0 * M0 / R_STAR

# --- Table 4: layers of linear T_M in geopotential altitude H (m') ---------------------------
# The last base, 84.852 km', is the top of the table (86 km geometric); the thin layer above
# it (4.6 cm up to 86 km) is isothermal.
_H_BASE = np.array([0.0, 11_000.0, 20_000.0, 32_000.0, 47_000.0, 51_000.0, 71_000.0, 84_852.0])
_LAPSE = np.array([-6.5, 0.0, 1.0, 2.8, 0.0, -2.8, -2.0, 0.0]) * 1e-3  # K/m'


def _layer_bases() -> tuple[np.ndarray, np.ndarray]:
    """T_M,b and p_b at each layer base, chained up from sea level (Eqs. (23), (33))."""
    t_base = [T0]
    p_base = [P0]
    for i in range(_H_BASE.size - 1):
        dh = _H_BASE[i + 1] - _H_BASE[i]
        t_next = t_base[-1] + _LAPSE[i] * dh
        if _LAPSE[i] == 0.0:
            p_next = p_base[-1] * math.exp(-_GMR * dh / t_base[-1])
        else:
            p_next = p_base[-1] * (t_base[-1] / t_next) ** (_GMR / _LAPSE[i])
        t_base.append(t_next)
        p_base.append(p_next)
    return np.array(t_base), np.array(p_base)


_T_BASE, _P_BASE = _layer_bases()

# --- Table 8: M/M0 from 80 to 86 km (geometric), interpolated linearly ----------------------
# Only the kinetic temperature T = T_M M/M0 uses it; p, rho and the speed of sound below 86 km
# are defined with T_M and are unaffected.
_RATIO_Z = np.arange(80_000.0, 86_001.0, 500.0)
_RATIO = np.array(
    [
        1.000000,
        0.999996,
        0.999989,
        0.999971,
        0.999941,
        0.999909,
        0.999870,
        0.999829,
        0.999786,
        0.999741,
        0.999694,
        0.999641,
        0.999579,
    ]
)

# --- Table 5 and Eqs. (25)-(32): kinetic temperature above 86 km ----------------------------
_T7: Final[float] = 186.8673  # K, 86-91 km isothermal (Eq. (25))
_Z8: Final[float] = 91_000.0
_TC: Final[float] = 263.1905  # K, ellipse centre (Eq. (27))
_A_T: Final[float] = -76.3232  # K, ellipse semi-axis in T
_A_Z: Final[float] = -19_942.9  # m, ellipse semi-axis in Z
_Z9: Final[float] = 110_000.0
_T9: Final[float] = 240.0  # K
_LK9: Final[float] = 12.0e-3  # K/m, 110-120 km (Eq. (29))
_Z10: Final[float] = 120_000.0
_T10: Final[float] = 360.0  # K
_T_INF: Final[float] = 1000.0  # K, exospheric temperature (Eq. (31))
_LAMBDA: Final[float] = _LK9 / (_T_INF - _T10)  # 1/m, chosen so dT/dZ is continuous at 120 km


@dataclass(frozen=True, eq=False)
class AtmosphereState:
    """Atmospheric properties at a set of altitudes (arrays shaped like the altitude input).

    Parameters
    ----------
    temperature
        Kinetic temperature T, K.
    pressure
        Pressure p, Pa.
    density
        Density rho, kg/m^3.
    speed_of_sound
        Speed of sound a, m/s (above 86 km a continuation; see :func:`us76`).
    """

    temperature: np.ndarray
    pressure: np.ndarray
    density: np.ndarray
    speed_of_sound: np.ndarray


class AtmosphereRangeError(ValueError):
    """No altitude in the atmosphere model's range meets the request."""


def geopotential_altitude(z: ArrayLike) -> np.ndarray:
    """Geopotential altitude H = r0 z / (r0 + z), Eq. (18).

    Parameters
    ----------
    z
        Geometric altitude, m.

    Returns
    -------
    numpy.ndarray
        H, geopotential metres (m').
    """
    z = np.asarray(z, dtype=float)
    return R0 * z / (R0 + z)


def _gravity(z: np.ndarray) -> np.ndarray:
    """Acceleration of gravity g = g0 (r0 / (r0 + z))^2, Eq. (17), m/s^2."""
    return G0 * (R0 / (R0 + z)) ** 2


def _lower(z: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Evaluate the closed form below 86 km: (T, p, rho, a) at geometric altitudes z (m)."""
    h = geopotential_altitude(z)
    i = np.clip(np.searchsorted(_H_BASE, h, side="right") - 1, 0, _H_BASE.size - 1)
    lapse, t_b, p_b = _LAPSE[i], _T_BASE[i], _P_BASE[i]
    dh = h - _H_BASE[i]
    t_m = t_b + lapse * dh  # Eq. (23)
    isothermal = lapse == 0.0
    safe_lapse = np.where(isothermal, 1.0, lapse)
    p = np.where(
        isothermal,
        p_b * np.exp(-_GMR * dh / t_b),  # Eq. (33b)
        p_b * (t_b / t_m) ** (_GMR / safe_lapse),  # Eq. (33a)
    )
    rho = p * M0 / (R_STAR * t_m)  # Eq. (42)
    a = np.sqrt(GAMMA * R_STAR * t_m / M0)  # Eq. (50)
    t = t_m * np.interp(z, _RATIO_Z, _RATIO)  # Eq. (21) with Table 8; M/M0 = 1 below 80 km
    return t, p, rho, a


def _upper_temperature(z: np.ndarray) -> np.ndarray:
    """Kinetic temperature above 86 km, Eqs. (25)-(32), K."""
    ellipse_arg = np.clip(1.0 - ((z - _Z8) / _A_Z) ** 2, 0.0, 1.0)
    xi = (z - _Z10) * (R0 + _Z10) / (R0 + z)
    return np.select(
        [z < _Z8, z < _Z9, z < _Z10],
        [
            np.full_like(z, _T7),  # Eq. (25)
            _TC + _A_T * np.sqrt(ellipse_arg),  # Eq. (27)
            _T9 + _LK9 * (z - _Z9),  # Eq. (29)
        ],
        _T_INF - (_T_INF - _T10) * np.exp(-_LAMBDA * xi),  # Eq. (31)
    )


def _read_density_nodes() -> tuple[np.ndarray, np.ndarray]:
    """Read the standard's printed densities above 86 km: (z in m, rho in kg/m^3)."""
    source = resources.files("ssto_cli.model").joinpath("data", "us76_density_above_86km.csv")
    text = source.read_text()
    rows = [line.split(",") for line in text.splitlines() if line and not line.startswith("#")]
    header, body = rows[0], rows[1:]
    if header != ["z_km", "rho_kg_m3"]:
        raise ValueError(f"unexpected header in the density node file: {header}")
    data = np.array(body, dtype=float)
    return data[:, 0] * 1e3, data[:, 1]


@functools.cache
def _upper_model() -> tuple[BSpline1D, BSpline1D]:
    """Splines of ln(rho) and ln(p) from 86 to 1000 km (built once, on first use)."""
    z, rho = _read_density_nodes()
    _, p86, rho86, _ = (float(v) for v in _lower(np.array(Z_86)))
    # The 86 km node is taken from the closed form (6.95782e-6 against the printed 6.958e-6),
    # so rho is continuous there. The spline's slope at 86 km is that of an isothermal layer
    # at T7 (the standard's 86-91 km), d ln(rho)/dz = -g M0 / (R* T_M), which the printed
    # 86-87 km nodes follow to 1e-3. Below 86 km T_M falls at 2 K/km': the density slope has
    # a kink at 86 km (5.8 %), as at every layer base of Table 4.
    rho = rho.copy()
    rho[0] = rho86
    t_m86 = float(_T_BASE[-1])
    slope86 = -float(_gravity(np.array(Z_86))) * M0 / (R_STAR * t_m86)
    ln_rho = BSpline1D.interpolate(z, np.log(rho), degree=3, bc_type=([(1, slope86)], [(2, 0.0)]))

    # Pressure from hydrostatic equilibrium, integrated down from the top:
    # p(z) = p(z_top) + int_z^z_top rho g dz'. The standard's mixture is hydrostatic up to
    # the diffusion flux and thermal-diffusion terms of its minor species; against Table I
    # this is within 0.5 % from 86 to 300 km. Integrating downwards keeps the relative error
    # of p(z) that of rho near z; integrating up from 86 km would subtract nearly equal numbers.
    # Above z_top the density is taken as exponential with the spline's end scale height.
    grid = np.arange(Z_86, z[-1] + 1.0, 1_000.0)
    nodes, weights = np.polynomial.legendre.leggauss(8)
    half = 0.5 * np.diff(grid)
    mid = 0.5 * (grid[1:] + grid[:-1])
    zq = mid[:, None] + half[:, None] * nodes[None, :]
    integrand = np.exp(ln_rho(zq)) * _gravity(zq)
    pieces = (integrand * weights[None, :]).sum(axis=1) * half
    z_top = grid[-1]
    beta_top = -float(ln_rho.derivative(1)(z_top))
    p_top = float(np.exp(ln_rho(z_top)) * _gravity(np.array(z_top))) / beta_top
    p = p_top + np.concatenate([np.cumsum(pieces[::-1])[::-1], [0.0]])
    # Scale so that p is continuous at 86 km (a correction of 1.6e-4).
    p *= p86 / p[0]
    ln_p = BSpline1D.interpolate(grid, np.log(p), degree=3)
    return ln_rho, ln_p


def _upper(z: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Above 86 km: (T, p, rho, a) at geometric altitudes z (m)."""
    ln_rho, ln_p = _upper_model()
    t = _upper_temperature(z)
    rho = np.exp(ln_rho(z))
    p = np.exp(ln_p(z))
    # Not defined by the standard above 86 km: Eq. (50) continued with the kinetic T and M0.
    a = np.sqrt(GAMMA * R_STAR * t / M0)
    return t, p, rho, a


def us76(z: ArrayLike) -> AtmosphereState:
    """U.S. Standard Atmosphere 1976 at geometric altitude z (the exact form).

    Below 86 km: the standard's closed form. The molecular-scale temperature
    T_M = T_M,b + L_M,b (H - H_b) (Eq. (23)) is linear in geopotential altitude
    H = r0 z / (r0 + z) (Eq. (18)) within the layers of Table 4; the pressure follows from the
    hydrostatic equation (Eqs. (33a), (33b)); rho = p M0 / (R* T_M) (Eq. (42));
    a = sqrt(gamma R* T_M / M0) (Eq. (50)); the kinetic temperature is T = T_M M/M0 with
    M/M0 from Table 8 (linearly interpolated; 1 below 80 km).

    From 86 km: T from Eqs. (25)-(32) (isothermal 86-91 km, elliptical 91-110 km, linear
    110-120 km, exponential above); rho from a cubic spline of ln(rho) through the printed
    nodes of Table I; p from hydrostatic equilibrium dp/dz = -rho g (integrated down from the
    top, scaled to be continuous at 86 km); a = sqrt(gamma R* T / M0). The standard does not
    define the speed of sound above 86 km; this continuation ignores the fall of the mean
    molecular weight (26.2 kg/kmol at 120 km, so it is some 5 % below sqrt(gamma p / rho)
    there) and has a 0.02 % step at 86 km, where T and T_M differ by 0.08 K.

    Parameters
    ----------
    z
        Geometric altitude, m; scalar or array, within [-5 km, 300 km].

    Returns
    -------
    AtmosphereState
        Arrays shaped like ``z`` (0-d for a scalar).

    Raises
    ------
    ValueError
        If any altitude is outside [``Z_MIN_EXACT``, ``Z_MAX_EXACT``] or not finite: the
        exact form does not extrapolate the standard (the smooth model clamps instead).
    """
    z = np.asarray(z, dtype=float)
    inside = (z >= Z_MIN_EXACT) & (z <= Z_MAX_EXACT)
    if not np.all(inside):
        bad = z[~inside] if z.ndim else z
        raise ValueError(
            f"altitude {float(np.ravel(bad)[0]):g} m is outside the U.S. 1976 exact form's range "
            f"[{Z_MIN_EXACT:g}, {Z_MAX_EXACT:g}] m"
        )
    out = [np.empty_like(z) for _ in range(4)]
    low = z <= Z_86
    for mask, model in ((low, _lower), (~low, _upper)):
        if np.any(mask):
            for target, values in zip(out, model(z[mask]), strict=True):
                target[mask] = values
    return AtmosphereState(*out)


# --- smooth model -----------------------------------------------------------------------------
def _smooth_knots(z_min: float, z_max: float, spacing: float) -> np.ndarray:
    """Interior knots: uniform ``spacing`` up to 130 km, twice that above (smooth there)."""
    fine_top = min(z_max, 130_000.0)
    fine = np.arange(z_min, fine_top, spacing)
    coarse = np.arange(fine_top, z_max, 2 * spacing)
    knots = np.concatenate([fine, coarse])
    return knots[(knots > z_min) & (knots < z_max)]


_AIR_STACKS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
"""Each :class:`SmoothAtmosphere`'s density and speed-of-sound splines as one stack, built at
the first use (beside the atmosphere, not in it: its pickled bytes key the caches)."""


_DERIVED = ("_d_ln_density", "_d2_ln_density")
""":class:`SmoothAtmosphere`'s cached derivative splines (left out of its pickled form)."""


@dataclass(frozen=True, eq=False)
class SmoothAtmosphere:
    """A twice continuously differentiable atmosphere: cubic B-splines fitted to :func:`us76`.

    Build it with :meth:`from_us76` (or take the cached :func:`standard_atmosphere`). Every
    method takes floats, numpy arrays or CasADi scalars/matrices (``SX``, ``MX``) of geometric
    altitude in metres; outside ``[z_min, z_max]`` the argument is clamped, so every quantity
    holds its boundary value (and its symbolic derivative is zero there).

    Parameters
    ----------
    ln_density_spline
        Spline of ln(rho [kg/m^3]) against z [m].
    speed_of_sound_spline
        Spline of a [m/s].
    temperature_spline
        Spline of T [K].
    ln_pressure_spline
        Spline of ln(p [Pa]).
    """

    ln_density_spline: BSpline1D
    speed_of_sound_spline: BSpline1D
    temperature_spline: BSpline1D
    ln_pressure_spline: BSpline1D

    def __post_init__(self) -> None:
        # one cell look-up per altitude in the CasADi forms (ssto_cli.numerics.spline)
        share_cells(self.ln_density_spline, self.speed_of_sound_spline,
                    self.temperature_spline, self.ln_pressure_spline)

    @classmethod
    def from_us76(
        cls,
        z_min: float = -2_000.0,
        z_max: float = 200_000.0,
        knot_spacing: float = 500.0,
        sample_spacing: float = 25.0,
    ) -> SmoothAtmosphere:
        """Fit the smooth model to the exact form by least squares.

        Parameters
        ----------
        z_min, z_max
            Range of the model, m, within the exact form's range.
        knot_spacing
            Interior knot spacing below 130 km, m (twice this above).
        sample_spacing
            Spacing of the exact-form samples the splines are fitted to, m.

        Returns
        -------
        SmoothAtmosphere
            The fitted model.
        """
        if not Z_MIN_EXACT <= z_min < z_max <= Z_MAX_EXACT:
            raise ValueError(f"range [{z_min}, {z_max}] m is outside the exact form's range")
        z = np.linspace(z_min, z_max, int(round((z_max - z_min) / sample_spacing)) + 1)
        knots = _smooth_knots(z_min, z_max, knot_spacing)
        exact = us76(z)
        return cls(
            ln_density_spline=BSpline1D.fit(z, np.log(exact.density), knots),
            speed_of_sound_spline=BSpline1D.fit(z, exact.speed_of_sound, knots),
            temperature_spline=BSpline1D.fit(z, exact.temperature, knots),
            ln_pressure_spline=BSpline1D.fit(z, np.log(exact.pressure), knots),
        )

    @property
    def z_min(self) -> float:
        """Bottom of the model's range, m."""
        return self.ln_density_spline.x_min

    @property
    def z_max(self) -> float:
        """Top of the model's range, m."""
        return self.ln_density_spline.x_max

    def __getstate__(self) -> dict[str, Any]:
        # the derivative splines (cached properties) are derived again on demand: the pickled
        # bytes, which key the caches, do not depend on what was evaluated before
        return {k: v for k, v in self.__dict__.items() if k not in _DERIVED}

    @functools.cached_property
    def _d_ln_density(self) -> BSpline1D:
        return self.ln_density_spline.derivative(1)

    @functools.cached_property
    def _d2_ln_density(self) -> BSpline1D:
        return self.ln_density_spline.derivative(2)

    def density(self, z: Any) -> Any:
        """Density rho(z), kg/m^3.

        Parameters
        ----------
        z
            Geometric altitude, m (float, numpy array or CasADi expression).

        Returns
        -------
        float, numpy.ndarray or CasADi expression
            exp of the ln(rho) spline.
        """
        return xp.exp(self.ln_density_spline(z))

    def density_and_speed_of_sound(self, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`density` and :meth:`speed_of_sound` at numpy altitudes ``z``, in one call.

        The two splines share their knots, so one look-up of their piecewise-polynomial
        form serves both (:class:`~ssto_cli.numerics.spline.SplineStack1D`): the values of
        the two methods to rounding.
        """
        stack = _AIR_STACKS.get(self)
        if stack is None:
            stack = _AIR_STACKS[self] = SplineStack1D([self.ln_density_spline,
                                                       self.speed_of_sound_spline])
        ln_rho, a = stack(z)
        return np.exp(ln_rho), a

    def speed_of_sound(self, z: Any) -> Any:
        """Speed of sound a(z), m/s (above 86 km the continuation described in :func:`us76`).

        Parameters
        ----------
        z
            Geometric altitude, m.

        Returns
        -------
        float, numpy.ndarray or CasADi expression
            a, m/s.
        """
        return self.speed_of_sound_spline(z)

    def temperature(self, z: Any) -> Any:
        """Kinetic temperature T(z), K.

        Parameters
        ----------
        z
            Geometric altitude, m.

        Returns
        -------
        float, numpy.ndarray or CasADi expression
            T, K.
        """
        return self.temperature_spline(z)

    def pressure(self, z: Any) -> Any:
        """Pressure p(z), Pa.

        Parameters
        ----------
        z
            Geometric altitude, m.

        Returns
        -------
        float, numpy.ndarray or CasADi expression
            exp of the ln(p) spline.
        """
        return xp.exp(self.ln_pressure_spline(z))

    def inverse_scale_height(self, z: Any) -> Any:
        """Inverse density scale height beta = -(1/rho) d rho/dz = -d ln(rho)/dz, 1/m.

        The beta of paper Eq. (30), from the derivative of the same ln(rho) spline.

        Parameters
        ----------
        z
            Geometric altitude, m.

        Returns
        -------
        float, numpy.ndarray or CasADi expression
            beta, 1/m.
        """
        return -self._d_ln_density(z)

    def d_inverse_scale_height(self, z: Any) -> Any:
        """Return d beta/dz = -d^2 ln(rho)/dz^2, 1/m^2 (paper Eq. (30)).

        Parameters
        ----------
        z
            Geometric altitude, m.

        Returns
        -------
        float, numpy.ndarray or CasADi expression
            d beta / dz, 1/m^2.
        """
        return -self._d2_ln_density(z)

    def dynamic_pressure(self, z: Any, mach: Any) -> Any:
        """Dynamic pressure q = rho V^2 / 2 with V = M a(z), Pa.

        Parameters
        ----------
        z
            Geometric altitude, m.
        mach
            Mach number.

        Returns
        -------
        float, numpy.ndarray or CasADi expression
            q, Pa.
        """
        v = mach * self.speed_of_sound(z)
        return 0.5 * self.density(z) * v**2


@functools.cache
def standard_atmosphere() -> SmoothAtmosphere:
    """Return the smooth model with the default fit (built once, then cached).

    Returns
    -------
    SmoothAtmosphere
        ``SmoothAtmosphere.from_us76()``: -2 km to 200 km.
    """
    return SmoothAtmosphere.from_us76()


def smooth_model_error(
    atmosphere: SmoothAtmosphere | None = None,
    bands: tuple[tuple[float, float], ...] = ((0.0, 120_000.0), (120_000.0, 200_000.0)),
    spacing: float = 10.0,
) -> dict[tuple[float, float], dict[str, float]]:
    """Measure the smooth model's largest relative departure from the exact form.

    Parameters
    ----------
    atmosphere
        Model to measure (default :func:`standard_atmosphere`).
    bands
        Altitude bands ``(z_lo, z_hi)``, m.
    spacing
        Sampling step, m (much finer than the knot spacing, so the maxima are found).

    Returns
    -------
    dict
        For each band: ``{"density": ..., "speed_of_sound": ..., "temperature": ...,
        "pressure": ...}``, each max |smooth / exact - 1|.
    """
    atm = atmosphere or standard_atmosphere()
    result: dict[tuple[float, float], dict[str, float]] = {}
    for lo, hi in bands:
        z = np.linspace(lo, hi, int(round((hi - lo) / spacing)) + 1)
        exact = us76(z)
        result[(lo, hi)] = {
            name: float(np.max(np.abs(getattr(atm, name)(z) / getattr(exact, name) - 1.0)))
            for name in ("density", "speed_of_sound", "temperature", "pressure")
        }
    return result


def _solve_altitude(fn: Any, target: float, what: str, atm: SmoothAtmosphere) -> float:
    """Altitude z in the model range where the decreasing fn(z) equals target."""
    lo, hi = atm.z_min, atm.z_max
    f_lo, f_hi = fn(lo) - target, fn(hi) - target
    if f_lo < 0.0 or f_hi > 0.0:
        raise AtmosphereRangeError(
            f"no altitude in the atmosphere model's range [{lo:g}, {hi:g}] m gives {what}: "
            f"it ranges from {fn(lo):.6g} at {lo:g} m to {fn(hi):.6g} at {hi:g} m"
        )
    if f_lo == 0.0:
        return lo
    if f_hi == 0.0:
        return hi
    # Brent's method without scipy.optimize, whose import costs more than a warm start's build
    return brent_root(lambda z: float(fn(z)) - target, lo, hi, xtol=1e-6, rtol=1e-14)


def altitude_for_dynamic_pressure(
    q: float, mach: float, atmosphere: SmoothAtmosphere | None = None
) -> float:
    """Altitude where a flight at Mach ``mach`` has dynamic pressure ``q``.

    Solves 0.5 rho(z) (M a(z))^2 = q on the smooth model (Brent's method). Below 86 km
    rho a^2 = gamma p, so q(z) decreases with altitude and the root is unique.

    Parameters
    ----------
    q
        Dynamic pressure, Pa (> 0).
    mach
        Mach number (> 0).
    atmosphere
        Model (default :func:`standard_atmosphere`).

    Returns
    -------
    float
        Geometric altitude, m.

    Raises
    ------
    AtmosphereRangeError
        If no altitude in the model's range gives ``q`` at ``mach`` (q too high for the
        bottom of the range, or too low for its top).
    """
    if not (q > 0.0 and mach > 0.0):
        raise ValueError(f"q and mach must be positive, got q={q}, mach={mach}")
    atm = atmosphere or standard_atmosphere()
    return _solve_altitude(
        lambda z: atm.dynamic_pressure(z, mach), q, f"q = {q:g} Pa at Mach {mach:g}", atm
    )


def altitude_for_density(rho: float, atmosphere: SmoothAtmosphere | None = None) -> float:
    """Altitude where the smooth model's density is ``rho``.

    Parameters
    ----------
    rho
        Density, kg/m^3 (> 0).
    atmosphere
        Model (default :func:`standard_atmosphere`).

    Returns
    -------
    float
        Geometric altitude, m.

    Raises
    ------
    AtmosphereRangeError
        If ``rho`` is outside the densities of the model's range.
    """
    if not rho > 0.0:
        raise ValueError(f"density must be positive, got {rho}")
    atm = atmosphere or standard_atmosphere()
    return _solve_altitude(atm.density, rho, f"rho = {rho:g} kg/m^3", atm)
