"""The Eq. (21) search's evaluation shortcuts give the values of the plain evaluation."""

import dataclasses

import numpy as np
import pytest

from ssto_cli.reduced.slow import _candidates, _linspace_rows, slow_control, slow_controls


def test_zoom_grids_are_numpys_linspace_bit_for_bit():
    rng = np.random.default_rng(3)
    a = rng.uniform(0.0, 8e4, 500)
    b = a + rng.uniform(0.0, 700.0, a.size)
    assert np.array_equal(_linspace_rows(a, b, 41), np.linspace(a, b, 41, axis=1))
    b[:3] = a[:3]  # a zero-width row changes numpy's arithmetic for every row
    assert np.array_equal(_linspace_rows(a, b, 41), np.linspace(a, b, 41, axis=1))


@pytest.mark.parametrize(("mach", "h", "frac"), [(3.2, 14e3, 1.0), (12.0, 32e3, 0.8),
                                                  (19.0, 40e3, 0.62)])
def test_settings_sharing_a_state_give_each_settings_own_search(paper_case, paper_model, mach,
                                                                h, frac):
    """The throttle settings of one (E, m) share its coarse grid's air: each setting's best
    is the one its search alone gives, bit for bit, and the search keeps the best of them."""
    model, cons = paper_model, paper_case.constraints
    v = mach * float(model.atmosphere.speed_of_sound(h))
    energy = float(model.specific_energy(v, model.earth_radius + h))
    mass = frac * paper_case.initial.mass
    settings = _candidates(len(model.vehicle.engine.modes))
    together = slow_control(model, cons, energy, mass, (10e3, 100e3), candidates=settings)
    alone = []
    for c in settings:
        try:
            alone.append(slow_control(model, cons, energy, mass, (10e3, 100e3), candidates=[c]))
        except ValueError:
            continue
    best = max(alone, key=lambda sc: sc.objective)
    assert dataclasses.astuple(together) == dataclasses.astuple(best)
    assert together.flight == best.flight


def test_states_searched_together_give_each_states_own_search(paper_case, paper_model):
    """Several (E, m) in one evaluation (the first-order march's midpoint and its perturbed
    states): each one's slow control is the one its search alone gives, bit for bit."""
    model, cons = paper_model, paper_case.constraints
    states = []
    for mach, h, frac in [(3.2, 14e3, 1.0), (12.0, 32e3, 0.8), (19.0, 40e3, 0.62),
                          (12.0, 32e3, 0.81)]:
        v = mach * float(model.atmosphere.speed_of_sound(h))
        states.append((float(model.specific_energy(v, model.earth_radius + h)),
                       frac * paper_case.initial.mass))
    together = slow_controls(model, cons, states, (10e3, 100e3))
    for (energy, mass), sc in zip(states, together, strict=True):
        alone = slow_control(model, cons, energy, mass, (10e3, 100e3))
        assert dataclasses.astuple(sc) == dataclasses.astuple(alone)
        assert sc.flight == alone.flight
