"""Zeroth-order slow control, Eq. (21): the search finds the brute-force global maximum."""

import numpy as np
import pytest

from ssto_cli.model import constants as C
from ssto_cli.reduced.slow import _candidates, objective_grid, slow_control


def _state(model, mach, h, mass):
    v = mach * float(model.atmosphere.speed_of_sound(h))
    return float(model.specific_energy(v, model.earth_radius + h)), mass


@pytest.mark.parametrize(
    ("mach", "h", "frac", "active"),
    [
        (3.2, 14e3, 1.0, "dynamic_pressure"),  # on the q boundary
        (12.0, 32e3, 0.8, "axial_load"),  # on the 1 g boundary, above the q line
        (19.0, 40e3, 0.62, "heating"),  # on the heating boundary
    ],
)
def test_slow_control_is_the_brute_force_global_maximum(
    paper_case, paper_model, mach, h, frac, active
):
    model, cons = paper_model, paper_case.constraints
    energy, mass = _state(model, mach, h, frac * paper_case.initial.mass)
    sc = slow_control(model, cons, energy, mass, (10e3, 100e3))
    # brute force: every candidate throttle setting on a 2000-point altitude grid
    grid = np.linspace(10e3, 100e3, 2000)
    best = -np.inf
    for eta_ab, eta_r, mode in _candidates(len(model.vehicle.engine.modes)):
        j, _, ok = objective_grid(model, cons, energy, mass, grid, eta_ab, eta_r, mode)
        if ok.any():
            best = max(best, float(j[ok].max()))
    assert sc.objective >= best * (1 - 1e-4)
    assert sc.active == active
    # the bound that binds is the one named: its value sits at the limit
    r = model.earth_radius + sc.altitude
    v = float(model.speed_from_energy(energy, r))
    if active == "dynamic_pressure":
        q = float(model.flight_condition(v, r).dynamic_pressure)
        assert q == pytest.approx(cons.dynamic_pressure.limit, rel=5e-3)
    if active == "heating":
        assert float(model.heating_rate(v, r)) == pytest.approx(cons.heating.limit, rel=5e-3)


def test_unconstrained_point_is_a_local_maximum_in_altitude(paper_case, paper_model):
    """Off every boundary, moving away from r_o in altitude does not raise Eq. (21)."""
    from dataclasses import replace

    cons = paper_case.constraints
    free = replace(
        cons,
        axial_load=replace(cons.axial_load, enabled=False),
        dynamic_pressure=replace(cons.dynamic_pressure, enabled=False),
        heating=replace(cons.heating, enabled=False),
    )
    model = paper_model
    energy, mass = _state(model, 8.0, 27e3, 0.9 * paper_case.initial.mass)
    sc = slow_control(model, free, energy, mass, (10e3, 100e3))
    assert sc.active == ""
    for dh in (-200.0, 200.0):
        j, _, ok = objective_grid(
            model, free, energy, mass, np.array([sc.altitude + dh]), sc.eta_ab, sc.eta_r, sc.mode
        )
        assert ok[0] and j[0] <= sc.objective * (1 + 1e-9)


def test_throttle_logic_of_eq_22(paper_case, paper_model):
    """Case (I): air-breather at full throttle; the rocket only where it raises the
    effective Isp, so at M 12 (effective Isp of the scramjet well above 450 s) it is off."""
    model = paper_model
    energy, mass = _state(model, 12.0, 32e3, 0.8 * paper_case.initial.mass)
    # every setting compared by Eq. (21), none pruned: the logic has to come out of J
    every = _candidates(len(model.vehicle.engine.modes))
    sc = slow_control(model, paper_case.constraints, energy, mass, (10e3, 100e3),
                      candidates=every)
    assert sc.eta_ab == 1.0 and sc.eta_r == 0.0
    r = model.earth_radius + sc.altitude
    v = float(model.speed_from_energy(energy, r))
    f = model.forces(v, r, sc.alpha, 1.0, 0.0, sc.mode)
    isp_ab = float(
        model.vehicle.engine.specific_impulse(
            float(v / model.atmosphere.speed_of_sound(sc.altitude)), sc.altitude, sc.mode
        )
    )
    effective = (float(f.thrust) - float(f.drag)) / float(f.thrust) * isp_ab
    assert effective > model.vehicle.rocket.specific_impulse
    # and the pruned search (Eq. 22 applied away from the switch) gives the same control
    pruned = slow_control(model, paper_case.constraints, energy, mass, (10e3, 100e3))
    assert (pruned.eta_ab, pruned.eta_r, pruned.mode) == (sc.eta_ab, sc.eta_r, sc.mode)
    assert pruned.altitude == pytest.approx(sc.altitude, abs=1.0)


def test_rocket_is_lit_where_it_raises_the_effective_isp(paper_case, paper_model):
    """Eq. (22), case (Ib): with a rocket of much higher Isp the comparison lights it."""
    import dataclasses

    from ssto_cli.model.dynamics import AscentModel
    from ssto_cli.model.vehicle import Rocket

    hot = dataclasses.replace(paper_case.vehicle, rocket=Rocket(2.0e5, 3000.0))
    model = AscentModel(hot, paper_model.atmosphere)
    energy, mass = _state(model, 12.0, 32e3, 0.8 * paper_case.initial.mass)
    free = dataclasses.replace(
        paper_case.constraints,
        axial_load=dataclasses.replace(paper_case.constraints.axial_load, enabled=False),
    )
    sc = slow_control(model, free, energy, mass, (10e3, 100e3),
                      candidates=_candidates(len(model.vehicle.engine.modes)))
    assert sc.eta_r == 1.0 and sc.eta_ab == 1.0
    assert C.G0 > 0


def test_level_flight_is_solved_to_tight_tolerance(paper_case, paper_model):
    """The alpha of level flight meets L + T sin(alpha) = m (mu/r^2 - V^2/r) (Eq. 10b)."""
    model = paper_model
    energy, mass = _state(model, 10.0, 30e3, 0.85 * paper_case.initial.mass)
    h = np.linspace(25e3, 40e3, 31)
    for eta_r, mode in ((0.0, 1), (1.0, 1), (0.0, 0)):
        r = model.earth_radius + h
        alpha = model.level_alpha(energy, mass, r, 1.0, eta_r, mode)
        v = model.speed_from_energy(energy, r)
        f = model.forces(v, r, alpha, 1.0, eta_r, mode)
        need = model.level_flight_lift(energy, mass, r)
        inside = (alpha > 1e-6) & (alpha < model.vehicle.aero.alpha_max - 1e-6)
        assert inside.sum() > 10
        np.testing.assert_allclose((f.lift + f.thrust * np.sin(alpha))[inside], need[inside],
                                   rtol=1e-9)


def test_searches_evaluated_together_are_each_the_search_alone(paper_case, paper_model):
    """search_slow_controls gives, request by request, what slow_control gives alone."""
    from ssto_cli.reduced.slow import SearchRequest, search_slow_controls

    model, cons = paper_model, paper_case.constraints
    m0 = paper_case.initial.mass
    wide = (7e3, 108e3)
    requests = [
        SearchRequest(*_state(model, 3.2, 14e3, m0), wide),
        # above the q boundary: the best at the lowest altitude of the range
        SearchRequest(*_state(model, 3.2, 14e3, m0), (16e3, 40e3), 13),
        SearchRequest(*_state(model, 12.0, 32e3, 0.8 * m0), wide),
        SearchRequest(*_state(model, 19.0, 40e3, 0.62 * m0), wide),
        SearchRequest(*_state(model, 12.0, 32e3, 0.8 * m0), (30e3, 33e3), 13,
                      [(1.0, 0.0, 1)]),
        SearchRequest(*_state(model, 19.0, 40e3, 0.62 * m0), (95e3, 96e3), 13),  # none
        SearchRequest(*_state(model, 6.0, 25e3, 0.95 * m0), wide, 60, [(1.0, 0.0, 0),
                                                                       (1.0, 1.0, 0)]),
    ]
    together = search_slow_controls(model, cons, requests)
    assert together[5] is None
    assert together[1].altitude == 16e3
    for q, sc in zip(requests, together, strict=True):
        if sc is None:
            with pytest.raises(ValueError, match="no feasible level flight"):
                slow_control(model, cons, q.energy, q.mass, q.altitude_range, q.samples,
                             q.candidates)
            continue
        alone = slow_control(model, cons, q.energy, q.mass, q.altitude_range, q.samples,
                             q.candidates)
        assert sc == alone  # altitude, alpha, throttles, mode, objective and active limit
        assert sc.flight == alone.flight
    assert len({sc.altitude for sc in together if sc is not None}) == 6


def test_narrow_grids_unscreened_give_the_screened_search(paper_case, paper_model, monkeypatch):
    """A grid under SCREENED_SAMPLES (the first-order correction's 13 points around r_o) is
    evaluated whole: the same slow control as with its points screened for q and Q."""
    from ssto_cli.reduced import slow

    model, cons = paper_model, paper_case.constraints
    m0 = paper_case.initial.mass
    requests = [  # across the q boundary (about 15 km at M 3.2), the heating's at M 19
        slow.SearchRequest(*_state(model, 3.2, 14e3, m0), (10e3, 22e3), 13),
        slow.SearchRequest(*_state(model, 19.0, 40e3, 0.62 * m0), (36e3, 44e3), 13),
        slow.SearchRequest(*_state(model, 12.0, 32e3, 0.8 * m0), (30e3, 33e3), 13,
                           [(1.0, 0.0, 1)]),
    ]
    assert not slow._coarse_grid(model, 10e3, 22e3, 13).density.any()
    whole = slow.search_slow_controls(model, cons, requests)
    monkeypatch.setattr(slow, "SCREENED_SAMPLES", 1)
    grid = slow._coarse_grid(model, 10e3, 22e3, 13)
    energy = np.full(13, requests[0].energy)
    kept = slow._screened(model, cons, grid.mu_r, grid.density, energy)
    assert kept is not None and 0 < kept.size < 13  # the screen drops points here
    screened = slow.search_slow_controls(model, cons, requests)
    assert [sc.active for sc in whole] == ["dynamic_pressure", "heating", "axial_load"]
    for a, b in zip(whole, screened, strict=True):
        assert a == b
        assert a.flight == b.flight
