"""Air-data estimates of q and Q, and the margins below the limits sized from their errors.

The guidance of a dispersed vehicle holds the *measured* q, Q and axial load at their limits,
so a sensor that reads low puts the flight over by its error. Two remedies
(``guidance.air_data_fusion`` and ``guidance.limit_margin``), sized from the 1-sigma errors
of the case's ``dispersions:`` block (what the guidance engineer documents about the sensors,
the navigation and the atmosphere):

* **fusion**: q is estimated from the air-data q and from the model atmosphere at the
  navigation state, q_n = rho_76(h) V^2 / 2, blended by inverse variance; the relative
  variance of q_n is that of the density profile at the altitude plus the navigation's
  altitude (beta sigma_h) and speed (2 sigma_V / V) errors. Q is estimated from the Q sensor
  and from that q estimate: Q = K sqrt(rho) V^3 with rho = 2 q / V^2 gives
  Q_q = K sqrt(2 q) V^2, the model's Q at the navigation state times sqrt(q_hat / q_n),
  relative variance var(q_hat) / 4 + 4 (sigma_V / V)^2; blended with the Q sensor by inverse
  variance. Sensor variances are bias^2 + noise^2.
* **margin**: the guidance holds each limit k sigma of its estimate's *bias* below it,
  y_hold = y_max (1 - k sigma_b), sigma_b the 1-sigma bias of the estimate (the sensor's bias;
  for a blend sqrt(sum w_i^2 sigma_b,i^2) / sum w_i, the density and navigation errors
  counted as biases: they vary slowly along the flight).

``docs/models.md`` (section 9) gives the campaign figures before and after.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

import casadi as ca

from ssto_cli.guidance.fast import OutputModels, atmosphere_outputs, forces
from ssto_cli.model.dynamics import AscentModel
from ssto_cli.model.uncertainty import AltitudeProfile, Dispersions
from ssto_cli.numerics.compiled import Compiled

__all__ = ["AirData", "AirDataErrors", "MeasuredSource"]


class MeasuredSource(Protocol):
    """What the air data report (see :meth:`OutputModels.air_data`)."""

    def air_data(self, radius: float, energy: float, mass: float) -> tuple[float, float]:
        """The readings of q and Q."""
        ...


def _sd(e: object) -> tuple[float, float]:
    bias = getattr(e, "bias", None)
    return (float(bias.std) if bias is not None else 0.0,
            float(getattr(e, "noise_sigma", 0.0)))


@dataclass(frozen=True)
class AirDataErrors:
    """The 1-sigma errors the guidance assumes for its measurements and its atmosphere."""

    bias: dict[str, float]
    """Relative 1-sigma bias of the q, Q and axial-load sensors."""
    noise: dict[str, float]
    """Relative 1-sigma noise of the same sensors."""
    density: AltitudeProfile
    """The model atmosphere's relative density error (1-sigma profile)."""
    altitude: float
    """Navigation altitude error, 1-sigma (bias and noise together), m."""
    speed: float
    """Navigation speed error, 1-sigma, m/s."""

    @classmethod
    def from_dispersions(cls, d: Dispersions) -> AirDataErrors:
        """The errors of a case's ``dispersions:`` block."""
        bias, noise, nav = {}, {}, {}
        for name in ("dynamic_pressure", "heating", "axial_load", "altitude", "velocity"):
            b, n = _sd(d.measurement.get(name))
            if name in ("altitude", "velocity"):
                nav[name] = math.hypot(b, n)
            else:
                bias[name], noise[name] = b, n
        return cls(bias, noise, d.density, nav["altitude"], nav["velocity"])

    def sensor_variance(self, name: str) -> float:
        """Relative variance of a sensor's reading (bias and noise)."""
        return self.bias[name] ** 2 + self.noise[name] ** 2


def _blend(x: ca.SX, y: ca.SX, var_x: ca.SX, var_y: ca.SX, bias_x: ca.SX, bias_y: ca.SX
           ) -> tuple[ca.SX, ca.SX, ca.SX]:
    """Inverse-variance blend of x and y: (estimate, its variance, its 1-sigma bias).

    An exact source (variance zero) wins. SX: the branches as ``if_else``.
    """
    wa, wb = 1.0 / var_x, 1.0 / var_y
    w = wa + wb
    blend = ((wa * x + wb * y) / w, 1.0 / w, ca.sqrt((wa * bias_x) ** 2 + (wb * bias_y) ** 2) / w)
    exact_x, exact_y = var_x <= 0.0, var_y <= 0.0
    return tuple(ca.if_else(exact_x, a, ca.if_else(exact_y, b, c)) for a, b, c in zip(
        (x, ca.fmax(var_x, 0.0), bias_x), (y, ca.fmax(var_y, 0.0), bias_y), blend,
        strict=True))


def _fusion(m: AscentModel, mode: int) -> tuple[list[ca.SX], list[ca.SX]]:
    """The fused estimates of :meth:`AirData._estimates` as one function of the model.

    Inputs (r, E at the navigation state, the q and Q read, the density's relative sigma at
    the altitude, the errors: q and Q sensor variances and biases, the navigation's speed
    and altitude sigmas; then V and alpha); output (q, q1, q2, Q, Q1, Q2 of the model at
    (r, E), q_hat, its bias, Q_hat, its bias, then the model's forces at (V, r, alpha) in
    engine mode ``mode``, :func:`ssto_cli.guidance.fast.forces`: what the limit throttle
    reads at the same state).
    """
    r, e, q_s, heat_s, rho_sd = (ca.SX.sym(n) for n in ("r", "E", "q_s", "Q_s", "rho_sd"))
    v, alpha = ca.SX.sym("V"), ca.SX.sym("alpha")
    errors = ca.SX.sym("errors", 6)
    q_var, heat_var, q_bias, heat_bias, speed_sigma, altitude_sigma = (errors[i]
                                                                       for i in range(6))
    atm = atmosphere_outputs(m, r, e)
    q_m, q_m1, heat_m = atm[0], atm[1], atm[3]
    w = e + m.mu / r  # V^2 / 2
    speed = ca.sqrt(2.0 * w)
    beta = -q_m1 / q_m - m.mu / (r**2 * w)
    speed_sd = 2.0 * speed_sigma / speed
    nav_sd = ca.sqrt(rho_sd**2 + (beta * altitude_sigma) ** 2 + speed_sd**2)
    q_hat, q_v, q_b = _blend(q_s, q_m, q_var, nav_sd**2, q_bias, nav_sd)
    heat_q = heat_m * ca.sqrt(ca.fmax(q_hat, 0.0) / q_m)
    heat_q_var = 0.25 * q_v + speed_sd**2
    heat_q_bias = ca.sqrt((0.5 * q_b) ** 2 + speed_sd**2)
    heat_hat, _, heat_b = _blend(heat_s, heat_q, heat_var, heat_q_var, heat_bias,
                                 heat_q_bias)
    return ([r, e, q_s, heat_s, rho_sd, errors, v, alpha],
            [ca.vertcat(atm, q_hat, q_b, heat_hat, heat_b, forces(m, v, r, alpha, mode))])


class AirData:
    """The guidance's estimates of q and Q, and the margins below the limits.

    Parameters
    ----------
    errors
        The errors assumed.
    measured
        The air data (q, Q as measured).
    outputs
        The guidance's model (q and Q at the navigation state, for the fusion).
    fusion
        Blend the sources (else each estimate is its sensor).
    margin
        k: the margins are k sigma of each estimate's bias.
    """

    def __init__(self, errors: AirDataErrors, measured: MeasuredSource, outputs: OutputModels,
                 fusion: bool, margin: float) -> None:
        self.errors = errors
        self.measured = measured
        self.outputs = outputs
        self.fusion = fusion
        self.margin = margin
        # what every update reads, looked up once (the same numbers)
        self._q_var = errors.sensor_variance("dynamic_pressure")
        self._heat_var = errors.sensor_variance("heating")
        self._q_bias = errors.bias["dynamic_pressure"]
        self._heat_bias = errors.bias["heating"]
        self._memo: tuple[float, float, float, tuple[float, float, float, float]] | None = None
        self._fused_by: OutputModels | None = None
        self._fused: dict[int, Compiled] = {}
        self.forces_at: tuple[float, float, int] | None = None
        """(V, alpha, engine mode) at which the guidance will ask for the model's forces at
        the state of the next estimates (the limit throttle's): computed in the same call."""
        self._errors = (self._q_var, self._heat_var, self._q_bias, self._heat_bias,
                        errors.speed, errors.altitude)
        self._density_sigma = errors.density.sigma_at

    def _estimates(self, radius: float, energy: float, mass: float
                   ) -> tuple[float, float, float, float]:
        """(q, its 1-sigma relative bias, Q, its bias): the estimates at the navigation state.

        Computed once per state (the supervisor and the law ask several times an update).
        """
        memo = self._memo
        if memo is not None and memo[0] == radius and memo[1] == energy and memo[2] == mass:
            return memo[3]
        q_s, heat_s = self.measured.air_data(radius, energy, mass)
        out = (q_s, self._q_bias, heat_s, self._heat_bias)
        if self.fusion:
            # the blends of the module's docstring and the model's q and Q at the state in one
            # compiled call (:func:`_fusion`), the model's q and Q kept for the fast law
            outputs = self.outputs
            rho_sd = self._density_sigma(radius - outputs.model.earth_radius)
            at = self.forces_at
            speed, alpha, mode = at if at is not None else (
                math.sqrt(2.0 * (energy + outputs.model.mu / radius)), 0.0, 0)
            if self._fused_by is not outputs:
                self._fused_by, self._fused = outputs, {}
            fn = self._fused.get(mode)
            if fn is None:
                fn = self._fused[mode] = outputs.functions.function(
                    f"air_data_fusion_{mode}", lambda m: _fusion(m, mode), cse=True)
            v = fn.call(radius, energy, q_s, heat_s, rho_sd, *self._errors, speed, alpha)
            outputs.known_atmosphere(radius, energy, v[:6])
            if at is not None:
                outputs.known_forces(speed, radius, alpha, mode, (v[10], v[11], v[12], v[13]))
            out = (v[6], v[7], v[8], v[9])
        self._memo = (radius, energy, mass, out)
        return out

    def estimates(self, radius: float, energy: float, mass: float
                  ) -> tuple[float, float, float, float]:
        """(q, its 1-sigma relative bias, Q, its bias) at the navigation state."""
        memo = self._memo
        if memo is not None and memo[0] == radius and memo[1] == energy and memo[2] == mass:
            return memo[3]
        return self._estimates(radius, energy, mass)

    def value(self, name: str, radius: float, energy: float, mass: float) -> float:
        """The estimate of q or Q at the navigation state."""
        memo = self._memo  # :meth:`_estimates`' memo read here (asked several times an update)
        if memo is not None and memo[0] == radius and memo[1] == energy and memo[2] == mass:
            return memo[3][_INDEX[name]]
        return self._estimates(radius, energy, mass)[_INDEX[name]]

    def held_fraction(self, name: str, radius: float, energy: float, mass: float) -> float:
        """1 - k sigma_b: the fraction of the limit the guidance holds ``name`` at."""
        if self.margin <= 0.0:
            return 1.0
        if name == "axial_load":
            sd = self.errors.bias["axial_load"]
        else:
            sd = self._estimates(radius, energy, mass)[_INDEX[name] + 1]
        return 1.0 - self.margin * sd

    def held_fractions(self, radius: float, energy: float, mass: float
                       ) -> tuple[float, float, float]:
        """:meth:`held_fraction` of q, the axial load and Q (the order the ascent meets them)."""
        k = self.margin
        if k <= 0.0:
            return 1.0, 1.0, 1.0
        est = self._estimates(radius, energy, mass)
        return 1.0 - k * est[1], 1.0 - k * self.errors.bias["axial_load"], 1.0 - k * est[3]


_INDEX = {"dynamic_pressure": 0, "heating": 2}
"""Where each estimate is in :meth:`AirData._estimates`' tuple (its bias follows it)."""
