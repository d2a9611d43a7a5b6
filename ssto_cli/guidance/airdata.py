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

from ssto_cli.guidance.fast import OutputModels
from ssto_cli.model.uncertainty import AltitudeProfile, Dispersions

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


def _blend(x: float, y: float, var_x: float, var_y: float, bias_x: float, bias_y: float
           ) -> tuple[float, float, float]:
    """Inverse-variance blend of x and y: (estimate, its variance, its 1-sigma bias)."""
    if var_x <= 0.0 or var_y <= 0.0:  # an exact source wins
        if var_x <= 0.0:
            return x, max(var_x, 0.0), bias_x
        return y, max(var_y, 0.0), bias_y
    wa, wb = 1.0 / var_x, 1.0 / var_y
    w = wa + wb
    return (wa * x + wb * y) / w, 1.0 / w, math.hypot(wa * bias_x, wb * bias_y) / w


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
            e = self.errors
            m = self.outputs.model
            q_m, q_m1, _, heat_m, _, _ = self.outputs.atmosphere(radius, energy)
            w = energy + m.mu / radius  # V^2 / 2
            speed = math.sqrt(2.0 * w)
            # beta = -d ln(rho)/dh from q1 = -(q beta + mu rho / r^2), rho = q / w
            beta = -q_m1 / q_m - m.mu / (radius**2 * w)
            rho_sd = e.density.sigma_at(radius - m.earth_radius)
            speed_sd = 2.0 * e.speed / speed  # relative sigma of V^2
            nav_sd = math.sqrt(rho_sd**2 + (beta * e.altitude) ** 2 + speed_sd**2)
            q_hat, q_var, q_bias = _blend(q_s, q_m, self._q_var, nav_sd**2, self._q_bias,
                                          nav_sd)
            heat_q = heat_m * math.sqrt(max(q_hat, 0.0) / q_m)
            heat_q_var = 0.25 * q_var + speed_sd**2
            heat_q_bias = math.hypot(0.5 * q_bias, speed_sd)
            heat_hat, _, heat_bias = _blend(heat_s, heat_q, self._heat_var, heat_q_var,
                                            self._heat_bias, heat_q_bias)
            out = (q_hat, q_bias, heat_hat, heat_bias)
        self._memo = (radius, energy, mass, out)
        return out

    def value(self, name: str, radius: float, energy: float, mass: float) -> float:
        """The estimate of q or Q at the navigation state."""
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
