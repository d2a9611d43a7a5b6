"""Brent's method (ssto_cli.numerics.roots) against known roots and scipy.optimize.brentq."""

from __future__ import annotations

import math

import pytest
from scipy.optimize import brentq

from ssto_cli.model.atmosphere import standard_atmosphere
from ssto_cli.numerics.roots import brent_root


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
