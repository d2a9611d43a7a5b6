"""Fast controllers (Eqs. 24-32): output derivatives and the exactness of the linearization."""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from ssto_cli.guidance.fast import (
    OUTPUTS,
    FastController,
    LiftInverter,
    OutputModels,
    SlowReference,
    frozen_fast_rates,
)
from ssto_cli.model.case import ControllerGains

# (speed m/s, altitude m, engine mode): away from M 3, where the aerodynamic fit's Mach
# range begins and the level axial load has a kink
POINTS = [(1200.0, 17000.0, 0), (2500.0, 28000.0, 1), (5500.0, 45000.0, 1)]


@pytest.fixture(scope="module")
def outputs(paper_model):
    return OutputModels(paper_model)


def _numpy_output(model, name, energy, mass, mode):
    """h(r) from the numpy model, independently of ssto_cli.guidance.fast."""
    if name == "altitude":
        return lambda r: r - model.earth_radius
    if name == "dynamic_pressure":
        return lambda r: float(
            model.flight_condition(model.speed_from_energy(energy, r), r).dynamic_pressure)
    if name == "heating":
        return lambda r: float(model.heating_rate(model.speed_from_energy(energy, r), r))
    return lambda r: float(model.level_axial_load(energy, mass, r, 1.0, 0.0, mode))


def _five_point(f, x, s):
    f2, f1, f0, g1, g2 = f(x - 2 * s), f(x - s), f(x), f(x + s), f(x + 2 * s)
    d1 = (f2 - 8 * f1 + 8 * g1 - g2) / (12 * s)
    d2 = (-f2 + 16 * f1 - 30 * f0 + 16 * g1 - g2) / (12 * s**2)
    return d1, d2


@pytest.mark.parametrize("name", OUTPUTS)
@pytest.mark.parametrize("point", POINTS)
def test_output_derivatives_match_finite_differences_of_the_numpy_model(
        paper_model, outputs, name, point):
    v, h, mode = point
    m = paper_model
    r = m.earth_radius + h
    energy, mass = float(m.specific_energy(v, r)), 100e3
    d = outputs.evaluate(name, r, energy, mass, mode)
    f = _numpy_output(m, name, energy, mass, mode)
    assert d.value == pytest.approx(f(r), rel=1e-9)
    fd1, fd2 = _five_point(f, r, 40.0)
    assert d.h1 == pytest.approx(fd1, rel=1e-5, abs=1e-12)
    assert d.h2 == pytest.approx(fd2, rel=2e-3, abs=1e-14)
    if name != "altitude":
        assert d.h1 < 0.0  # strictly decreasing in altitude: a distinguished output


@pytest.mark.parametrize("point", POINTS)
def test_eq30_and_eq31_match_automatic_differentiation(paper_model, outputs, point):
    v, h, _ = point
    m = paper_model
    r_sym = ca.SX.sym("r")
    r = m.earth_radius + h
    energy = float(m.specific_energy(v, r))
    rho = m.atmosphere.density(r_sym - m.earth_radius)
    w = energy + m.mu / r_sym
    for name, expr in (("dynamic_pressure", rho * w),
                       ("heating", 2 * math.sqrt(2) * m.heating_constant * ca.sqrt(rho) * w**1.5)):
        fn = ca.Function("h", [r_sym], [expr, ca.jacobian(expr, r_sym),
                                        ca.hessian(expr, r_sym)[0]])
        ad = [float(x) for x in fn(r)]
        d = outputs.evaluate(name, r, energy, 1e5)
        assert (d.value, d.h1, d.h2) == pytest.approx(tuple(ad), rel=1e-9)


def test_lift_inverter_reproduces_the_commanded_normal_force(paper_model):
    m = paper_model
    inv = LiftInverter(m)
    for v, h, mode in POINTS:
        r = m.earth_radius + h
        fc = m.flight_condition(v, r)
        for alpha_true in (0.005, 0.04, 0.15):
            thrust, _ = m.propulsion(fc, 1.0, 0.0, mode)
            cmd = float(m.lift_force(fc, alpha_true) + thrust * np.sin(alpha_true))
            alpha, residual, t = inv(v, r, cmd, mode, 1.0, 0.0)
            assert alpha == pytest.approx(alpha_true, abs=1e-9)
            assert abs(residual) < 1e-6 * abs(cmd)
            assert t == pytest.approx(float(thrust), rel=1e-12)


@pytest.mark.parametrize("name", OUTPUTS)
@pytest.mark.parametrize("point", POINTS)
def test_fused_command_is_the_controllers_lift_and_the_inversion(paper_model, outputs, name,
                                                                 point):
    """LiftInverter.command (Eq. 27 and its inversion in one compiled function) gives the
    lift of FastController.lift and the alpha of LiftInverter at that lift, off the slow
    point (dr', the PD error and h2 all nonzero) and at a measured y."""
    m = paper_model
    v_s, h_s, mode = point
    mass = 100e3
    energy, ref = _slow_point(m, v_s, h_s, math.radians(1.2))
    ref = ref._replace(lift=0.9 * mass * (m.mu / ref.radius**2 - v_s**2 / ref.radius))
    r = ref.radius + 100.0
    v = math.sqrt(2 * (energy + m.mu / r))
    gamma = ref.flight_path_angle - 0.002
    ctrl = FastController(name, ControllerGains(0.1, 0.9))
    inv = LiftInverter(m)
    fused = inv.command(mode)
    d = outputs.evaluate(name, r, energy, mass, mode, 0.8, 0.1)
    y_ref = outputs.evaluate(name, ref.radius, energy, mass, mode, 0.8, 0.1).value
    for measured in (None, (1.0 - 1e-3) * d.value):
        lift, _ = ctrl.lift(outputs, v, gamma, r, mass, ref, y_ref, mode, 0.8, 0.1,
                            measured=measured, energy=energy)
        alpha, residual, _ = inv(v, r, lift, mode, 0.9, 0.05)
        y = d.value if measured is None else measured
        got = fused.call(v, gamma, r, mass, *ref, y, y_ref, d.h1, d.h2,
                         ctrl.gains.k_p, ctrl.gains.k_d, 0.9, 0.05)
        assert got == pytest.approx((lift, alpha), rel=1e-12, abs=1e-15)
        assert abs(residual) < 1e-6 * abs(lift)  # a solved inversion (alpha in the band)


def _slow_point(model, v, h, gamma_s):
    r_s = model.earth_radius + h
    energy = float(model.specific_energy(v, r_s))
    return energy, SlowReference(r_s, gamma_s, v, 0.0)


@pytest.mark.parametrize("name", OUTPUTS)
@pytest.mark.parametrize(
    "omega_n, zeta, dr0, dgamma0",
    [(0.103, 0.78, 400.0, 0.0), (1.03, 0.78, -300.0, 0.004), (0.5, 1.3, 150.0, -0.003),
     (0.3, 0.3, -200.0, 0.0)],
)
def test_closed_fast_loop_is_exactly_linear(paper_model, outputs, name, omega_n, zeta, dr0,
                                            dgamma0):
    """On a frozen fast manifold e = y - y_ref obeys e'' + 2 zeta omega_n e' + omega_n^2 e = 0."""
    m = paper_model
    v_s, h_s, mode = 2500.0, 28000.0, 1
    mass = 100e3
    energy, ref = _slow_point(m, v_s, h_s, math.radians(1.5))
    # any slow lift will do: Eq. (27) cancels the slow manifold's own gamma rate
    ref = ref._replace(lift=0.8 * mass * (m.mu / ref.radius**2 - v_s**2 / ref.radius))
    ctrl = FastController(name, ControllerGains(omega_n, zeta))
    y_ref = outputs.evaluate(name, ref.radius, energy, mass, mode).value

    def rhs(t, x):
        r, gamma, e_lin, de_lin = x
        v = math.sqrt(2 * (energy + m.mu / r))
        lift, _ = ctrl.lift(outputs, v, gamma, r, mass, ref, y_ref, mode)
        dr, dg = frozen_fast_rates(m, energy, mass, ref, r, gamma, lift)
        dde = -2 * zeta * omega_n * de_lin - omega_n**2 * e_lin
        return [dr, dg, de_lin, dde]

    r0, g0 = ref.radius + dr0, ref.flight_path_angle + dgamma0
    d0 = outputs.evaluate(name, r0, energy, mass, mode)
    v0 = math.sqrt(2 * (energy + m.mu / r0))
    de0 = d0.h1 * (v0 * math.sin(g0) - v_s * math.sin(ref.flight_path_angle))
    slowest = omega_n * (zeta - math.sqrt(zeta**2 - 1.0)) if zeta > 1.0 else zeta * omega_n
    horizon = 6.0 / slowest
    t_eval = np.linspace(0.0, horizon, 60)
    sol = solve_ivp(rhs, (0.0, horizon), [r0, g0, d0.value - y_ref, de0], t_eval=t_eval,
                    rtol=1e-11, atol=[1e-6, 1e-12, 1e-12 * abs(y_ref) + 1e-12, 1e-12])
    assert sol.success
    e = np.array([outputs.evaluate(name, r, energy, mass, mode).value for r in sol.y[0]]) - y_ref
    e0 = abs(d0.value - y_ref)
    assert np.max(np.abs(e - sol.y[2])) < 1e-6 * e0
    assert abs(e[-1]) < 0.05 * e0  # and it did converge: the test is not vacuous


@pytest.mark.parametrize("point", POINTS)
@pytest.mark.parametrize("gamma", [-0.01, 0.0, 0.02])
def test_the_frozen_fast_plant_is_the_full_models_eq_1(paper_model, point, gamma):
    """Eqs. (24)-(25), the plant of the linearization test above, are Eq. (1)'s r and gamma
    rates of the full model (at the alpha that gives the commanded normal force) minus the
    slow manifold's own: the test flies the vehicle's equations, not a copy of the law's."""
    m = paper_model
    v_s, h_s, mode = point
    mass = 100e3
    energy, ref = _slow_point(m, v_s, h_s, math.radians(0.8))
    ref = ref._replace(lift=0.9 * mass * (m.mu / ref.radius**2 - v_s**2 / ref.radius))
    inv = LiftInverter(m)
    r = ref.radius + 250.0
    v = math.sqrt(2 * (energy + m.mu / r))
    command = 0.95 * mass * (m.mu / r**2 - v**2 / r)
    alpha, residual, _ = inv(v, r, command, mode, 1.0, 0.0)
    assert abs(residual) < 1e-6 * abs(command)
    full = m.rates(v, gamma, r, mass, alpha, 1.0, 0.0, mode)
    dr, dg = frozen_fast_rates(m, energy, mass, ref, r, gamma, command)
    slow_dr = v_s * math.sin(ref.flight_path_angle)
    slow_dg = (ref.lift / (mass * v_s) - (m.mu / ref.radius**2 - v_s**2 / ref.radius)
               * math.cos(ref.flight_path_angle) / v_s)
    assert dr + slow_dr == pytest.approx(float(full.radius), rel=1e-12, abs=1e-9)
    assert dg + slow_dg == pytest.approx(float(full.flight_path_angle), rel=1e-9, abs=1e-12)
