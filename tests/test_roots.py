"""Brent's method (ssto_cli.numerics.roots) against known roots and scipy.optimize.brentq."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from ssto_cli.model.atmosphere import standard_atmosphere
from ssto_cli.numerics.roots import brent_root, brentq_root


@pytest.mark.parametrize(("f", "a", "b", "root"), [
    (math.cos, 0.0, 3.0, math.pi / 2),
    (lambda x: x**3 - 2.0, 0.0, 2.0, 2.0 ** (1 / 3)),
    (lambda x: math.exp(x) - 5.0, -3.0, 4.0, math.log(5.0)),
    (lambda x: (x - 0.3) * (1.0 + x * x), -1.0, 1.0, 0.3),
    (lambda x: math.tanh(50.0 * (x - 0.7)), 0.0, 1.0, 0.7),
])
def test_known_roots_to_the_tolerance(f, a, b, root):
    x = brent_root(f, a, b, xtol=1e-12, rtol=1e-14)
    assert abs(x - root) <= 1e-12 + 1e-14 * abs(root) + 1e-15


def test_the_altitude_solve_agrees_with_brentq():
    """The initial altitude of a case, 0.5 rho (M a)^2 = q, found as brentq finds it."""
    atm = standard_atmosphere()
    for q in (5e3, 23940.0, 47880.0, 95760.0):
        for mach in (0.8, 2.0, 6.0, 20.0):
            def f(z, q=q, mach=mach):
                return float(atm.dynamic_pressure(z, mach)) - q
            if (f(atm.z_min) > 0.0) == (f(atm.z_max) > 0.0):
                continue
            ours = brent_root(f, atm.z_min, atm.z_max, xtol=1e-6, rtol=1e-14)
            theirs = brentq(f, atm.z_min, atm.z_max, xtol=1e-6, rtol=1e-14)
            assert abs(ours - theirs) <= 2e-6


def test_a_bracket_without_a_sign_change_is_refused():
    with pytest.raises(ValueError, match="bracket"):
        brent_root(lambda x: x * x + 1.0, -1.0, 1.0)


@pytest.mark.parametrize("xtol", [2e-12, 1e-6, 1.0])
def test_brentq_root_takes_brentqs_iterates_bit_for_bit(xtol):
    """The same root as scipy's brentq to the last bit, both orders of the bracket."""
    rng = np.random.default_rng(7)
    for _ in range(200):
        c, s = rng.uniform(-5.0, 5.0), rng.uniform(0.1, 50.0)
        a, b = rng.uniform(-10.0, c), rng.uniform(c, 10.0)
        for f in (lambda x, c=c, s=s: math.tanh(s * (x - c)) + 0.01 * (x - c) ** 3,
                  lambda x, c=c, s=s: (x - c) * (1.0 + (x - c) ** 2) * s,
                  lambda x, c=c: math.exp(x - c) - 1.0):
            for lo, hi in ((a, b), (b, a)):
                assert brentq_root(f, lo, hi, xtol=xtol) == brentq(f, lo, hi, xtol=xtol)


def test_the_q_boundary_altitudes_are_brentqs():
    """The optimizer's march solves q(h) = q_limit as scipy's brentq did, to the last bit."""
    atm = standard_atmosphere()
    for v in np.linspace(900.0, 7000.0, 25):
        def f(h, v=v):
            return float(atm.dynamic_pressure(h, v / float(atm.speed_of_sound(h)))) - 47880.0
        if (f(0.0) > 0.0) == (f(8e4) > 0.0):
            continue
        assert brentq_root(f, 0.0, 8e4, xtol=1.0) == brentq(f, 0.0, 8e4, xtol=1.0)


def test_brentq_root_refuses_what_brentq_refuses():
    with pytest.raises(ValueError, match="bracket"):
        brentq_root(lambda x: x * x + 1.0, -1.0, 1.0)
    with pytest.raises(ValueError, match="NaN"):
        brentq_root(lambda x: math.nan if x > 0.5 else x - 0.7, 0.0, 1.0)
    with pytest.raises(RuntimeError):
        brentq_root(math.cos, 0.0, 3.0, xtol=1e-12, max_iterations=2)
