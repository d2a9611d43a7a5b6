"""What a dispersion campaign draws: distributions, correlated profiles and sensor errors, in SI.

A case's ``dispersions:`` block (checked by :mod:`ssto_cli.io.dispersions`) becomes the frozen
:class:`Dispersions` below. Every item is a scalar :class:`Distribution` (normal, uniform or
truncated normal), an altitude profile (:class:`AltitudeProfile`, a first-order Gauss-Markov
process in altitude) or a sensor error (:class:`SensorError`: a constant bias and a
first-order Gauss-Markov noise in time).

Random streams. Every item of run ``k`` of a campaign with seed ``s`` draws from its own
stream, ``numpy.random.SeedSequence(s, spawn_key=(k, crc32(item name)))``: the same
sequence ``SeedSequence(s).spawn(...)`` hands out as the ``k``-th child's child of that key,
so run ``k`` draws the same values however many runs the campaign has, in whatever order or
process the runs are flown, and whichever other items the block lists. Sensor noise draws
from the item's ``.noise`` stream as the flight goes on.

Relative items (factors on a model quantity) are deviations: the flown quantity is
(1 + x) times the nominal one.
"""

from __future__ import annotations

import bisect
import math
import zlib
from dataclasses import dataclass, field
from functools import cached_property
from typing import Literal

import numpy as np

__all__ = [
    "PROFILE_GRID",
    "PROFILE_TABLE_ALTITUDES",
    "AltitudeProfile",
    "Dispersions",
    "Distribution",
    "GaussMarkovNoise",
    "SensorError",
    "item_stream",
]

PROFILE_GRID = np.arange(0.0, 120_001.0, 1_000.0)
"""Altitudes (m) at which an atmosphere perturbation profile is drawn: 0-120 km every 1 km."""

PROFILE_TABLE_ALTITUDES = (20_000.0, 30_000.0, 40_000.0, 50_000.0, 60_000.0, 70_000.0)
"""Altitudes (m) whose drawn perturbation goes into a campaign's per-run table."""

DistributionKind = Literal["normal", "uniform", "truncated_normal"]


def item_stream(seed: int, run: int, name: str) -> np.random.Generator:
    """The random generator of item ``name`` in run ``run`` of a campaign seeded ``seed``."""
    key = zlib.crc32(name.encode("utf-8"))
    return np.random.Generator(np.random.PCG64(
        np.random.SeedSequence(seed, spawn_key=(run, key))))


@dataclass(frozen=True)
class Distribution:
    """A scalar random input: normal (sigma), uniform (low, high) or truncated normal.

    A zero-sigma normal (and a uniform of zero width at 0) is nominal: it always draws 0.
    """

    kind: DistributionKind = "normal"
    sigma: float = 0.0
    low: float = -math.inf
    high: float = math.inf

    @property
    def nominal(self) -> bool:
        """Whether every draw is exactly 0."""
        if self.kind == "uniform":
            return self.low == 0.0 and self.high == 0.0
        return self.sigma == 0.0

    @property
    def mean(self) -> float:
        """Mean of the distribution."""
        if self.kind == "uniform":
            return 0.5 * (self.low + self.high)
        if self.kind == "normal" or self.sigma == 0.0:
            return 0.0
        from scipy.stats import truncnorm  # scipy.stats costs 0.5 s to import: only when drawn

        return float(truncnorm.mean(self.low / self.sigma, self.high / self.sigma) * self.sigma)

    @property
    def std(self) -> float:
        """Standard deviation of the distribution."""
        if self.kind == "uniform":
            return (self.high - self.low) / math.sqrt(12.0)
        if self.kind == "normal" or self.sigma == 0.0:
            return self.sigma
        from scipy.stats import truncnorm

        return float(truncnorm.std(self.low / self.sigma, self.high / self.sigma) * self.sigma)

    def draw(self, rng: np.random.Generator) -> float:
        """One draw, by the inverse CDF of one uniform number (one number per draw always)."""
        u = float(rng.random())
        if self.nominal:
            return 0.0
        if self.kind == "uniform":
            return self.low + (self.high - self.low) * u
        if self.kind == "normal":
            from scipy.special import ndtri

            return self.sigma * float(ndtri(u))
        from scipy.stats import truncnorm

        return self.sigma * float(truncnorm.ppf(u, self.low / self.sigma,
                                                self.high / self.sigma))


@dataclass(frozen=True)
class AltitudeProfile:
    """A relative perturbation profile x(h): first-order Gauss-Markov in altitude.

    x(h) = sigma(h) w(h), with w a unit-variance process, w(h + dh) = phi w(h) +
    sqrt(1 - phi^2) n, phi = exp(-dh / L), n standard normal, drawn on
    :data:`PROFILE_GRID`; sigma(h) is interpolated linearly in the table (held beyond it).
    """

    altitudes: tuple[float, ...] = (0.0,)
    sigmas: tuple[float, ...] = (0.0,)
    correlation_length: float = 10_000.0

    @property
    def nominal(self) -> bool:
        """Whether every sigma is zero."""
        return all(s == 0.0 for s in self.sigmas)

    @cached_property
    def _table(self) -> tuple[list[float], list[float]]:
        return [float(h) for h in self.altitudes], [float(x) for x in self.sigmas]

    def sigma(self, altitude: np.ndarray | float) -> np.ndarray:
        """1-sigma relative perturbation at the altitude."""
        return np.asarray(np.interp(altitude, *self._table))

    def sigma_at(self, altitude: float) -> float:
        """:meth:`sigma` at one altitude, as a float.

        numpy's ``interp`` arithmetic in Python: the same value, without an array call
        (the air data ask for it at every guidance update).
        """
        xs, ys = self._table
        if altitude != altitude:  # NaN
            return altitude
        j = bisect.bisect_right(xs, altitude) - 1
        if j < 0:
            return ys[0]
        if j >= len(xs) - 1 or xs[j] == altitude:
            return ys[j]
        slope = (ys[j + 1] - ys[j]) / (xs[j + 1] - xs[j])
        value = slope * (altitude - xs[j]) + ys[j]
        if value != value:
            value = slope * (altitude - xs[j + 1]) + ys[j + 1]
            if value != value and ys[j] == ys[j + 1]:
                value = ys[j]
        return value

    def draw(self, rng: np.random.Generator) -> np.ndarray:
        """X on :data:`PROFILE_GRID` (as many normal numbers as grid points, always)."""
        n = rng.standard_normal(PROFILE_GRID.size)
        if self.nominal:
            return np.zeros(PROFILE_GRID.size)
        phi = math.exp(-float(PROFILE_GRID[1] - PROFILE_GRID[0]) / self.correlation_length)
        w = np.empty_like(n)
        w[0] = n[0]
        c = math.sqrt(1.0 - phi * phi)
        for i in range(1, n.size):
            w[i] = phi * w[i - 1] + c * n[i]
        return self.sigma(PROFILE_GRID) * w


@dataclass(frozen=True)
class SensorError:
    """A measurement error: a constant bias and a Gauss-Markov noise of correlation time tau.

    The noise n is stationary with standard deviation ``noise_sigma``: n_0 ~ N(0, sigma^2),
    n_{j+1} = a n_j + sigma sqrt(1 - a^2) w_j with a = exp(-dt / tau) at the guidance update
    period dt.
    """

    bias: Distribution = field(default_factory=Distribution)
    noise_sigma: float = 0.0
    correlation_time: float = 1.0

    @property
    def nominal(self) -> bool:
        """Whether bias and noise are both zero."""
        return self.bias.nominal and self.noise_sigma == 0.0


class GaussMarkovNoise:
    """The noise of one :class:`SensorError` for one flight, advanced once per update."""

    def __init__(self, error: SensorError, period: float, rng: np.random.Generator) -> None:
        self.sigma = error.noise_sigma
        self.a = math.exp(-period / error.correlation_time)
        self.c = self.sigma * math.sqrt(1.0 - self.a * self.a)
        self.rng = rng
        self.value = self.sigma * float(rng.standard_normal()) if self.sigma > 0 else 0.0
        self._block: list[float] = []

    def advance(self) -> float:
        """Step to the next update and return the noise there."""
        if self.sigma > 0.0:
            if not self._block:  # the stream's next numbers, drawn 256 at a time (the same
                # numbers as one at a time), last first
                self._block = self.rng.standard_normal(256).tolist()[::-1]
            self.value = self.a * self.value + self.c * self._block.pop()
        return self.value

    def advance_block(self, n: int = 256) -> list[float]:
        """The next ``n`` values of :meth:`advance` at once (the same numbers).

        Only while no :meth:`advance` block is partly used: the stream's next ``n`` numbers
        (256 at a time, as :meth:`advance` draws them) recursed in one loop.
        """
        if self.sigma <= 0.0:
            return [self.value] * n
        if self._block:
            raise ValueError("advance_block after a partial advance")
        a, c, x = self.a, self.c, self.value
        out = []
        for w in self.rng.standard_normal(n).tolist():
            x = a * x + c * w
            out.append(x)
        self.value = x
        return out


MEASURED_OUTPUTS = ("dynamic_pressure", "heating", "axial_load")
"""Outputs whose measurement errors are relative (fractions of the value)."""
NAVIGATED_STATES = ("altitude", "velocity", "flight_path_angle")
"""Navigation-state errors (absolute: m, m/s, rad)."""


@dataclass(frozen=True)
class Dispersions:
    """A campaign's uncertain inputs; each missing item is nominal.

    ``propulsion`` maps an engine mode name (or ``rocket``) to its thrust and specific
    impulse deviations; ``measurement`` maps a measured output or navigated state to its
    :class:`SensorError`.
    """

    density: AltitudeProfile = field(default_factory=AltitudeProfile)
    temperature: AltitudeProfile = field(default_factory=AltitudeProfile)
    lift: Distribution = field(default_factory=Distribution)
    drag: Distribution = field(default_factory=Distribution)
    thrust: dict[str, Distribution] = field(default_factory=dict)
    specific_impulse: dict[str, Distribution] = field(default_factory=dict)
    initial: dict[str, Distribution] = field(default_factory=dict)
    """``altitude`` (m), ``velocity`` (m/s), ``flight_path_angle`` (rad), ``weight`` (N)."""
    measurement: dict[str, SensorError] = field(default_factory=dict)

    def scalar_items(self) -> dict[str, Distribution]:
        """Every scalar item by its dotted name, in a fixed order."""
        out = {"aerodynamics.lift": self.lift, "aerodynamics.drag": self.drag}
        for mode, d in self.thrust.items():
            out[f"propulsion.{mode}.thrust"] = d
        for mode, d in self.specific_impulse.items():
            out[f"propulsion.{mode}.specific_impulse"] = d
        for name, d in self.initial.items():
            out[f"initial.{name}"] = d
        for name, e in self.measurement.items():
            out[f"measurement.{name}.bias"] = e.bias
        return out

    def draw(self, seed: int, run: int) -> tuple[dict[str, float], dict[str, np.ndarray]]:
        """Run ``run``'s scalar inputs (by dotted name) and atmosphere profiles (on the grid)."""
        scalars = {name: d.draw(item_stream(seed, run, name))
                   for name, d in self.scalar_items().items()}
        profiles = {name: p.draw(item_stream(seed, run, f"atmosphere.{name}"))
                    for name, p in (("density", self.density),
                                    ("temperature", self.temperature))}
        return scalars, profiles
