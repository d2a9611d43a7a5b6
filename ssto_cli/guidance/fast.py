"""Feedback-linearized fast controllers on the fast manifolds (paper Eqs. 24-32).

On a fast manifold the slow variables (E, m) are frozen and the fast state is
eta = (dr, dgamma) = (r - r_s, gamma - gamma_s) about the slow-manifold point
(r_s, gamma_s, V_s, L_s). With V = V(E, r) = sqrt(2 (E + mu/r)) the fast dynamics are
control-linear in the lift L (Eqs. 24-25):

    dr'     = V sin(gamma) - V_s sin(gamma_s)
    dgamma' = L/(m V) - (mu/r^2 - V^2/r) cos(gamma)/V
              - L_s/(m V_s) + (mu/r_s^2 - V_s^2/r_s) cos(gamma_s)/V_s.

Any output y = h(r) strictly monotonic in altitude has relative degree 2. Differentiating
twice (Eq. 26) and solving y'' = nu for L gives the linearizing feedback, Eq. (27) as
reconstructed in the errata (item 7):

    L = m / cos(gamma) * [ (mu/r^2 - V^2/r) cos(gamma)^2 + mu/(V r^2) dr' sin(gamma)
                           + (L_s/m)(V/V_s) cos(gamma)
                           - (mu/r_s^2 - V_s^2/r_s)(V/V_s) cos(gamma_s) cos(gamma)
                           - (h2/h1) dr'^2 + nu/h1 ]

with h1 = dh/dr, h2 = d^2h/dr^2 at frozen (E, m). The PD law k_P (1 + k_D s) on the output
error, nu = k_P (y_ref - y) - k_P k_D h1 dr', makes e = y - y_ref obey
e'' + k_P k_D e' + k_P e = 0 exactly on the fast manifold, with omega_n^2 = k_P and
2 zeta omega_n = k_P k_D. For h = r this is Eq. (28).

The distinguished outputs, each with h1 and h2 from the smooth models the simulation flies:

* altitude, h = r - R_E: h1 = 1, h2 = 0 (Eq. 28);
* dynamic pressure, h = rho(r)(E + mu/r): h1, h2 of Eq. (30), with beta and d beta/dr from the
  same smooth ln(rho) spline as the density;
* heating, h = 2 sqrt(2) K sqrt(rho(r)) (E + mu/r)^(3/2) (Eq. 31): h1 and h2 derived by hand
  in ``docs/models.md`` (section 9);
* level axial load a_L(r) = (T - D_level cos(alpha_L) + L sin(alpha_L))/(m g0) (Eq. 32, with
  the thrust-axis components of Eq. 6a), where alpha_L solves the level-flight condition
  L(alpha) + T sin(alpha) = m (mu/r^2 - V^2/r): h1 and h2 by automatic differentiation (CasADi)
  of the explicit expressions and the implicit-function theorem for alpha_L(r).

The "lift" of this module is the force normal to the flight path, L + T sin(alpha) on the
vehicle with thrust along the body axis (the paper aligns thrust with velocity, so it is L
there); :class:`LiftInverter` turns it into an angle of attack.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any, NamedTuple

import casadi as ca

from ssto_cli.guidance.functions import ModelFunctions
from ssto_cli.model.case import ControllerGains
from ssto_cli.model.dynamics import AscentModel
from ssto_cli.numerics.compiled import Compiled
from ssto_cli.numerics.xp import is_symbolic

__all__ = [
    "OUTPUTS",
    "FastController",
    "LiftInverter",
    "OutputDerivatives",
    "OutputModels",
    "SlowReference",
    "atmosphere_outputs",
    "axial_load",
    "forces",
    "frozen_fast_rates",
    "linearizing_lift",
    "pd_input",
]

OUTPUTS = ("altitude", "dynamic_pressure", "heating", "axial_load")
"""Names of the distinguished outputs (``axial_load`` is the level axial load of Eq. 32)."""

_new = tuple.__new__
"""``_new(OutputDerivatives, (y, h1, h2))`` is ``OutputDerivatives(y, h1, h2)`` without the
Python-level ``__new__`` of ``typing.NamedTuple`` (see ``ssto_cli.guidance.law``)."""


class SlowReference(NamedTuple):
    """The slow-manifold point a fast controller regulates to, at the current (E, m)."""

    radius: float
    """r_s, m."""
    flight_path_angle: float
    """gamma_s, rad."""
    velocity: float
    """V_s = V(E, r_s), m/s."""
    lift: float
    """L_s, the slow normal force (Eq. 10b at zeroth order), N."""


class OutputDerivatives(NamedTuple):
    """A distinguished output and its altitude derivatives at frozen (E, m)."""

    value: float
    """y = h(r)."""
    h1: float
    """dh/dr."""
    h2: float
    """d^2h/dr^2."""


def linearizing_lift(model: AscentModel, speed: Any, gamma: Any, radius: Any, mass: Any,
                     ref: SlowReference, h1: Any, h2: Any, nu: Any) -> Any:
    """Normal force that makes y'' = nu on the fast manifold, Eq. (27), N.

    Floats (``math``) or CasADi expressions (the fused command of
    :meth:`LiftInverter.command`): the same operations in the same order.
    """
    cos, sin = ((ca.cos, ca.sin) if is_symbolic(speed, gamma, radius, mass, nu)
                else (math.cos, math.sin))
    mu = model.mu
    v, r = speed, radius
    cg, sg = cos(gamma), sin(gamma)
    dr = v * sg - ref.velocity * sin(ref.flight_path_angle)
    g_net = mu / r**2 - v**2 / r
    g_net_s = mu / ref.radius**2 - ref.velocity**2 / ref.radius
    ratio = v / ref.velocity
    bracket = (
        g_net * cg**2
        + mu / (v * r**2) * dr * sg
        + ref.lift / mass * ratio * cg
        - g_net_s * ratio * cos(ref.flight_path_angle) * cg
        - (h2 / h1) * dr**2
        + nu / h1
    )
    return mass / cg * bracket


class PDGains(NamedTuple):
    """k_P and k_D of :class:`ControllerGains`, computed once.

    A controller reads them at every update.
    """

    k_p: float
    k_d: float


def pd_input(gains: ControllerGains | PDGains, y: float, y_ref: float, h1: float, dr: float
             ) -> float:
    """New input nu = k_P (y_ref - y) - k_P k_D y' with y' = h1 dr' (errata item 7)."""
    return gains.k_p * (y_ref - y) - gains.k_p * gains.k_d * h1 * dr


def frozen_fast_rates(model: AscentModel, energy: float, mass: float, ref: SlowReference,
                      radius: float, gamma: float, lift: float) -> tuple[float, float]:
    """(dr', dgamma') of the fast subsystem at frozen (E, m), Eqs. (24)-(25)."""
    mu = model.mu
    v = math.sqrt(2.0 * (energy + mu / radius))
    vs, gs, rs = ref.velocity, ref.flight_path_angle, ref.radius
    dr = v * math.sin(gamma) - vs * math.sin(gs)
    dg = (lift / (mass * v) - (mu / radius**2 - v**2 / radius) * math.cos(gamma) / v
          - ref.lift / (mass * vs) + (mu / rs**2 - vs**2 / rs) * math.cos(gs) / vs)
    return dr, dg


def atmosphere_outputs(m: AscentModel, r: ca.SX, e: ca.SX) -> ca.SX:
    """(q, q1, q2, Q, Q1, Q2) at (r, E) from Eqs. (29)-(31), as SX expressions."""
    z = r - m.earth_radius
    rho = m.atmosphere.density(z)
    beta = m.atmosphere.inverse_scale_height(z)
    dbeta = m.atmosphere.d_inverse_scale_height(z)
    mu = m.mu
    w = e + mu / r  # V^2 / 2
    q = rho * w
    q1 = -(q * beta + mu / r**2 * rho)
    q2 = q * (beta**2 - dbeta) + 2.0 * mu / r**2 * rho * (1.0 / r + beta)
    heat = 2.0 * math.sqrt(2.0) * m.heating_constant * ca.sqrt(rho) * w**1.5
    g = -0.5 * beta - 1.5 * mu / (r**2 * w)  # d ln(Q)/dr
    dg = -0.5 * dbeta + 3.0 * mu / (r**3 * w) - 1.5 * mu**2 / (r**4 * w**2)
    return ca.vertcat(q, q1, q2, heat, heat * g, heat * (g**2 + dg))


def axial_load(m: AscentModel, v: ca.SX, r: ca.SX, mass: ca.SX, alpha: ca.SX, eta_ab: ca.SX,
               eta_r: ca.SX, mode: int) -> ca.SX:
    """The axial load factor of Eq. (6a) at a state, angle of attack and throttles (SX), g0."""
    fc = m.flight_condition(v, r)
    thrust, _ = m.propulsion(fc, eta_ab, eta_r, mode)
    lift, drag = m.aerodynamic_forces(fc, alpha)
    axial, _ = m.load_factors(thrust, lift, drag, alpha, mass)
    return axial


def forces(m: AscentModel, v: ca.SX, r: ca.SX, alpha: ca.SX, mode: int) -> ca.SX:
    """(L, D, the air-breather's maximum thrust, beta = -d ln(rho)/dh) at a state (SX)."""
    fc = m.flight_condition(v, r)
    lift, drag = m.aerodynamic_forces(fc, alpha)
    t_max = m.vehicle.engine.max_thrust(fc.mach, fc.altitude, mode)
    beta = m.atmosphere.inverse_scale_height(fc.altitude)
    return ca.vertcat(lift, drag, t_max, beta)


def _level_axial_load(m: AscentModel, mode: int) -> tuple[list[ca.SX], list[ca.SX]]:
    """The level axial load of Eq. (32) in an engine mode, as a function's parts.

    Inputs (r, E, m, eta); output (a_L, h1, h2, alpha_L, the level-flight residual).
    """
    r, e, mass = ca.SX.sym("r"), ca.SX.sym("E"), ca.SX.sym("m")
    eta = ca.SX.sym("eta", 2)
    alpha = ca.SX.sym("alpha")

    def parts(a: ca.SX, rad: ca.SX) -> tuple[ca.SX, ca.SX]:
        v = m.speed_from_energy(e, rad)
        fc = m.flight_condition(v, rad)
        thrust, _ = m.propulsion(fc, eta[0], eta[1], mode)
        lift, drag = m.aerodynamic_forces(fc, a)
        residual = lift + thrust * ca.sin(a) - m.level_flight_lift(e, mass, rad)
        axial, _ = m.load_factors(thrust, lift, drag, a, mass)
        return residual, axial

    f, a_l = parts(alpha, r)
    zvar = ca.vertcat(alpha, r)
    f_grad, a_grad = ca.gradient(f, zvar), ca.gradient(a_l, zvar)
    f_hess, a_hess = ca.hessian(f, zvar)[0], ca.hessian(a_l, zvar)[0]
    # implicit-function theorem for alpha_L(r): F(alpha_L(r), r) = 0
    fa, fr = f_grad[0], f_grad[1]
    da = -fr / fa
    d2a = -(f_hess[1, 1] + 2.0 * f_hess[0, 1] * da + f_hess[0, 0] * da**2) / fa
    h1 = a_grad[1] + a_grad[0] * da
    h2 = (a_hess[1, 1] + 2.0 * a_hess[0, 1] * da + a_hess[0, 0] * da**2
          + a_grad[0] * d2a)
    # alpha_L by the model's level-flight solve (the residual is returned)
    fc = m.flight_condition(m.speed_from_energy(e, r), r)
    thrust, _ = m.propulsion(fc, eta[0], eta[1], mode)
    a_k = m.alpha_for_normal_force(fc, thrust, m.level_flight_lift(e, mass, r))
    return [r, e, mass, eta], [ca.substitute(ca.vertcat(a_l, h1, h2, alpha, f), alpha, a_k)]


def _level_axial_value(m: AscentModel, mode: int) -> tuple[list[ca.SX], list[ca.SX]]:
    """The level axial load a_L of :func:`_level_axial_load` alone (no h1, h2): its parts."""
    inputs, outputs = _level_axial_load(m, mode)
    return inputs, [outputs[0][0]]


class OutputModels:
    """h, h1, h2 of the four distinguished outputs, compiled from the flown model.

    Parameters
    ----------
    model
        The equations of motion; its atmosphere and vehicle give the outputs.
    native_directory
        Where the functions are compiled to machine code and kept
        (:func:`ssto_cli.numerics.compiled.native`; the guidance's own model, the same in
        every flight of a case); None: CasADi's virtual machine (a flown model drawn per
        flight, for which a compilation would cost more than it saves).
    """

    def __init__(self, model: AscentModel, native_directory: Path | None = None) -> None:
        self.model = model
        self.functions = ModelFunctions(model, native_directory)
        self._axial: dict[int, Compiled] = {}
        self._axial_value: dict[int, Compiled] = {}
        self._value_memo: tuple[tuple, float] | None = None
        self._flown_axial: dict[int, Compiled] = {}
        self._forces: dict[int, Compiled] = {}
        self._last: dict[str, tuple[tuple, OutputDerivatives]] = {}
        self._atmosphere_memo: tuple[float, float, tuple[float, ...]] | None = None
        self._axial_memo: tuple[tuple[float, ...], float] | None = None
        self._forces_memo: tuple[tuple[float, float, float, int],
                                 tuple[float, float, float, float]] | None = None

    @property
    def at_true_state(self) -> OutputModels:
        """The functions that read the true state for these outputs: these (no sensor errors)."""
        return self

    @cached_property
    def _atmosphere_outputs(self) -> Compiled:
        """(q, q1, q2, Q, Q1, Q2) at (r, E) from Eqs. (29)-(31)."""

        def build(m: AscentModel) -> tuple[list[ca.SX], list[ca.SX]]:
            r, e = ca.SX.sym("r"), ca.SX.sym("E")
            return [r, e], [atmosphere_outputs(m, r, e)]

        return self.functions.function("atmosphere_outputs", build)

    def _axial_function(self, mode: int) -> Compiled:
        if mode not in self._axial:
            self._axial[mode] = self.functions.function(
                f"level_axial_load_{mode}", lambda m: _level_axial_load(m, mode), cse=True,
                derivatives=True)
        return self._axial[mode]

    def _axial_value_function(self, mode: int) -> Compiled:
        if mode not in self._axial_value:
            self._axial_value[mode] = self.functions.function(
                f"level_axial_value_{mode}", lambda m: _level_axial_value(m, mode), cse=True,
                derivatives=True)
        return self._axial_value[mode]

    def _flown_axial_function(self, mode: int) -> Compiled:
        if mode not in self._flown_axial:

            def build(m: AscentModel) -> tuple[list[ca.SX], list[ca.SX]]:
                v, r, mass, alpha = (ca.SX.sym(n) for n in ("V", "r", "m", "alpha"))
                eta = ca.SX.sym("eta", 2)
                return [v, r, mass, alpha, eta], [axial_load(m, v, r, mass, alpha, eta[0],
                                                             eta[1], mode)]

            self._flown_axial[mode] = self.functions.function(f"axial_load_{mode}", build)
        return self._flown_axial[mode]

    def flown_axial_load(self, speed: float, radius: float, mass: float, alpha: float,
                         mode: int, eta_ab: float = 1.0, eta_r: float = 0.0) -> float:
        """The axial load factor of Eq. (6a) at a state and angle of attack, g0.

        The value :meth:`known_at` was given for these arguments, if it was.
        """
        memo = self._axial_memo
        if memo is not None and memo[0] == (speed, radius, mass, alpha, mode, eta_ab, eta_r):
            return memo[1]
        return self._flown_axial_function(mode).call(speed, radius, mass, alpha, eta_ab,
                                                     eta_r)[0]

    def known_at(self, state: tuple[float, ...], atmosphere: tuple[float, ...],
                 axial: float, alpha: float, mode: int, eta_ab: float, eta_r: float,
                 energy: float | None = None) -> None:
        """Take values of this model at a state computed elsewhere, as if computed here.

        ``atmosphere`` is :meth:`atmosphere` at the state (V, gamma, r, m) and ``axial``
        :meth:`flown_axial_load` there at (alpha, mode, eta_ab, eta_r): the flight's compiled
        step evaluates both at the state it ends in (the same expressions of the same model),
        so that the next update's air data and accelerometers read them without a call.
        ``energy``: the model's E there, computed with them (default: computed here).
        """
        v, _, r, m = state
        if energy is None:  # the key, as the callers compute it
            energy = float(self.model.specific_energy(v, r))
        self._atmosphere_memo = (r, energy, atmosphere)
        self._axial_memo = ((v, r, m, alpha, mode, eta_ab, eta_r), axial)

    def known_atmosphere(self, radius: float, energy: float, values: tuple[float, ...]) -> None:
        """Take :meth:`atmosphere` at (r, E) computed elsewhere (the same expressions)."""
        self._atmosphere_memo = (radius, energy, values)

    @cached_property
    def _max_thrusts(self) -> Compiled:
        def build(m: AscentModel) -> tuple[list[ca.SX], list[ca.SX]]:
            v, r = ca.SX.sym("V"), ca.SX.sym("r")
            fc = m.flight_condition(v, r)
            engine = m.vehicle.engine
            return [v, r], [ca.vertcat(*[engine.max_thrust(fc.mach, fc.altitude, k)
                                         for k in range(len(engine.modes))])]

        return self.functions.function("max_thrusts", build)

    def _forces_function(self, mode: int) -> Compiled:
        if mode not in self._forces:

            def build(m: AscentModel) -> tuple[list[ca.SX], list[ca.SX]]:
                v, r, alpha = (ca.SX.sym(n) for n in ("V", "r", "alpha"))
                return [v, r, alpha], [forces(m, v, r, alpha, mode)]

            self._forces[mode] = self.functions.function(f"forces_{mode}", build, cse=True)
        return self._forces[mode]

    def forces(self, speed: float, radius: float, alpha: float, mode: int
               ) -> tuple[float, float, float, float]:
        """(L, D, the air-breather's maximum thrust, beta = -d ln(rho)/dh) at a state.

        The values :meth:`known_forces` was given for these arguments, if it was.
        """
        memo = self._forces_memo
        if memo is not None and memo[0] == (speed, radius, alpha, mode):
            return memo[1]
        lift, drag, t_max, beta = self._forces_function(mode).call(speed, radius, alpha)
        return lift, drag, t_max, beta

    def known_forces(self, speed: float, radius: float, alpha: float, mode: int,
                     values: tuple[float, float, float, float]) -> None:
        """Take :meth:`forces` at these arguments computed elsewhere (the same expressions)."""
        self._forces_memo = ((speed, radius, alpha, mode), values)

    def max_thrusts(self, speed: float, radius: float) -> list[float]:
        """Maximum air-breathing thrust of each engine mode at (V, r), N."""
        return list(self._max_thrusts.call(speed, radius))

    def atmosphere(self, radius: float, energy: float) -> tuple[float, ...]:
        """(q, q1, q2, Q, Q1, Q2) at (r, E), Eqs. (29)-(31).

        One call, kept for the state: q and Q, and the air data's estimates, are asked at the
        same state several times an update.
        """
        memo = self._atmosphere_memo
        if memo is None or memo[0] != radius or memo[1] != energy:
            memo = self._atmosphere_memo = (radius, energy,
                                            self._atmosphere_outputs.call(radius, energy))
        return memo[2]

    def air_data(self, radius: float, energy: float, mass: float) -> tuple[float, float]:
        """(q, Q) at the state (what an exact air-data system reads)."""
        v = self.atmosphere(radius, energy)
        return v[0], v[3]

    def evaluate(self, name: str, radius: float, energy: float, mass: float, mode: int = 0,
                 eta_ab: float = 1.0, eta_r: float = 0.0) -> OutputDerivatives:
        """h, dh/dr, d^2h/dr^2 of output ``name`` at frozen (E, m) (SI; load in g0).

        The last result of each output is kept: the supervisor and the fast law of one
        guidance update ask for the same output at the same state.
        """
        if name == "dynamic_pressure":
            v = self.atmosphere(radius, energy)
            return _new(OutputDerivatives, (v[0], v[1], v[2]))
        if name == "heating":
            v = self.atmosphere(radius, energy)
            return _new(OutputDerivatives, (v[3], v[4], v[5]))
        key = (radius, energy, mass, mode, eta_ab, eta_r)
        last = self._last.get(name)
        if last is not None and last[0] == key:
            return last[1]
        d = self._evaluate(name, radius, energy, mass, mode, eta_ab, eta_r)
        self._last[name] = (key, d)
        return d

    def value(self, name: str, radius: float, energy: float, mass: float, mode: int = 0,
              eta_ab: float = 1.0, eta_r: float = 0.0) -> float:
        """The value of output ``name`` alone (:meth:`evaluate`'s ``value``).

        The level axial load without its derivatives (a function of half the instructions,
        for the supervisor's checks of limits it does not track), unless :meth:`evaluate` has
        just computed it at these arguments.
        """
        if name != "axial_load":
            return self.evaluate(name, radius, energy, mass, mode, eta_ab, eta_r).value
        key = (radius, energy, mass, mode, eta_ab, eta_r)
        last = self._last.get(name)
        if last is not None and last[0] == key:
            return last[1].value
        memo = self._value_memo
        if memo is None or memo[0] != key:
            memo = self._value_memo = (key, self._axial_value_function(mode).call(
                radius, energy, mass, eta_ab, eta_r)[0])
        return memo[1]

    def _evaluate(self, name: str, radius: float, energy: float, mass: float, mode: int,
                  eta_ab: float, eta_r: float) -> OutputDerivatives:
        if name == "altitude":
            return OutputDerivatives(radius - self.model.earth_radius, 1.0, 0.0)
        if name in ("dynamic_pressure", "heating"):
            return self.evaluate(name, radius, energy, mass)
        if name == "axial_load":
            v = self._axial_function(mode).call(radius, energy, mass, eta_ab, eta_r)
            return _new(OutputDerivatives, (v[0], v[1], v[2]))
        raise ValueError(f"unknown distinguished output {name!r}; expected one of {OUTPUTS}")


@dataclass(frozen=True)
class FastController:
    """One feedback-linearized fast controller: a distinguished output and its PD gains.

    Parameters
    ----------
    output
        One of :data:`OUTPUTS`.
    gains
        (omega_n, zeta) of the closed fast loop.
    """

    output: str
    gains: ControllerGains

    @cached_property
    def _pd(self) -> PDGains:
        return PDGains(self.gains.k_p, self.gains.k_d)

    def lift(self, outputs: OutputModels, speed: float, gamma: float, radius: float,
             mass: float, ref: SlowReference, y_ref: float, mode: int = 0, eta_ab: float = 1.0,
             eta_r: float = 0.0, measured: float | None = None, energy: float | None = None
             ) -> tuple[float, OutputDerivatives]:
        """Normal-force command of Eq. (27) with the PD input, and the output at the state.

        ``measured`` replaces the model's y in the PD input (a measured q or Q); h1 and h2
        stay the model's. ``energy``: E at the state, if the caller has it.
        """
        model = outputs.model
        if energy is None:
            energy = float(model.specific_energy(speed, radius))
        d = outputs.evaluate(self.output, radius, energy, mass, mode, eta_ab, eta_r)
        dr = speed * math.sin(gamma) - ref.velocity * math.sin(ref.flight_path_angle)
        y = d.value if measured is None else measured
        nu = pd_input(self._pd, y, y_ref, d.h1, dr)
        return linearizing_lift(model, speed, gamma, radius, mass, ref, d.h1, d.h2, nu), d


class LiftInverter:
    """Angle of attack for a normal-force command: C_L(M, alpha) q S + T sin(alpha) = L_cmd.

    Newton's method from the middle of the aerodynamic range (the model's solver of the
    normal-force condition, ``AscentModel.alpha_for_normal_force``), compiled per engine mode
    (the thrust is the held throttles' at the current flight condition), to machine code in
    ``native_directory`` if given; the caller clips the result to the case's alpha limits
    and reports saturation.
    """

    def __init__(self, model: AscentModel, native_directory: Path | None = None) -> None:
        self.model = model
        self.functions = ModelFunctions(model, native_directory)
        self._fn: dict[int, Compiled] = {}
        self._commands: dict[int, Compiled] = {}

    def _build(self, mode: int) -> Compiled:
        def build(m: AscentModel) -> tuple[list[ca.SX], list[ca.SX]]:
            v, r, cmd = ca.SX.sym("V"), ca.SX.sym("r"), ca.SX.sym("L")
            eta = ca.SX.sym("eta", 2)
            alpha = ca.SX.sym("alpha")
            fc = m.flight_condition(v, r)
            thrust, _ = m.propulsion(fc, eta[0], eta[1], mode)
            f = m.lift_force(fc, alpha) + thrust * ca.sin(alpha) - cmd
            a_k = m.alpha_for_normal_force(fc, thrust, cmd)  # the model's solve
            res = ca.substitute(f, alpha, a_k)
            return [v, r, cmd, eta], [ca.vertcat(a_k, res, thrust)]

        return self.functions.function(f"alpha_for_lift_{mode}", build, cse=True)

    def __call__(self, speed: float, radius: float, lift: float, mode: int, eta_ab: float,
                 eta_r: float) -> tuple[float, float, float]:
        """(alpha, residual N, thrust N); alpha is unclipped (the fits hold for 0-12 deg)."""
        if mode not in self._fn:
            self._fn[mode] = self._build(mode)
        alpha, residual, thrust = self._fn[mode].call(speed, radius, lift, eta_ab, eta_r)
        return alpha, residual, thrust

    def command(self, mode: int) -> Compiled:
        """The fast law's lift command and its angle of attack in one compiled call.

        Inputs (V, gamma, r, m; the slow point r_s, gamma_s, V_s, L_s; the output y, its
        reference y_ref, h1, h2; the PD gains k_P, k_D; the throttles eta_ab, eta_r); output
        (L, alpha): the normal force of Eq. (27) with the PD input of :func:`pd_input`
        (:meth:`FastController.lift`'s, the same operations in the same order) and the
        angle of attack that gives it (:meth:`__call__`'s alpha at that L, unclipped). One
        call of a guidance update where there were a compiled call and the Python of the
        law's arithmetic.
        """
        fn = self._commands.get(mode)
        if fn is None:
            fn = self._commands[mode] = self.functions.function(
                f"fast_command_{mode}", lambda m: _fast_command(m, mode), cse=True)
        return fn


def _fast_command(m: AscentModel, mode: int) -> tuple[list[ca.SX], list[ca.SX]]:
    """The parts of :meth:`LiftInverter.command` in an engine mode."""
    v, gamma, r, mass, r_s, gamma_s, v_s, l_s, y, y_ref, h1, h2, k_p, k_d = (
        ca.SX.sym(n) for n in ("V", "gamma", "r", "m", "r_s", "gamma_s", "V_s", "L_s", "y",
                               "y_ref", "h1", "h2", "k_P", "k_D"))
    eta = ca.SX.sym("eta", 2)
    ref = SlowReference(r_s, gamma_s, v_s, l_s)
    dr = v * ca.sin(gamma) - v_s * ca.sin(gamma_s)  # as FastController.lift
    nu = pd_input(PDGains(k_p, k_d), y, y_ref, h1, dr)
    lift = linearizing_lift(m, v, gamma, r, mass, ref, h1, h2, nu)
    fc = m.flight_condition(v, r)
    thrust, _ = m.propulsion(fc, eta[0], eta[1], mode)
    alpha = m.alpha_for_normal_force(fc, thrust, lift)  # as LiftInverter._build
    return ([v, gamma, r, mass, r_s, gamma_s, v_s, l_s, y, y_ref, h1, h2, k_p, k_d, eta],
            [ca.vertcat(lift, alpha)])
