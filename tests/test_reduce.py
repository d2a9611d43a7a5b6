"""`ssto reduce`: the slow trajectory end to end, and gamma_1 of Eq. (23a)."""

from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from ssto_cli.cli import app
from ssto_cli.io.results import read_result, summary_json

ROOT = Path(__file__).resolve().parents[1]
runner = CliRunner()


@pytest.fixture(scope="module")
def first_order(tmp_path_factory):
    out = tmp_path_factory.mktemp("reduce") / "r1.h5"
    res = runner.invoke(app, ["reduce", str(ROOT / "configs" / "paper-qaQ.yaml"), "--order", "1",
                              "--steps", "60", "--out", str(out), "-q"])
    return res, out


def test_reduce_cli_end_to_end(first_order):
    res, out = first_order
    assert res.exit_code == 0, res.output
    result = read_result(out)
    js = summary_json(result, out)
    assert result.kind == "reduce" and result.success
    # the paper's sequence on the slow manifold up to M 21: q, then 1 g, then heating
    seq = []
    for part in js["constraint_sequence"].split(", "):
        name, machs = part.split(" M ")
        if float(machs.split("-")[0]) < 21 and (not seq or seq[-1] != name):
            seq.append(name)
    assert seq == ["dynamic_pressure", "axial_load", "heating"]
    assert 0.40 < js["fuel_to_mach21_kg"] / 127_006 < 0.55
    a = {k: s.values for k, s in result.arrays.items()}
    assert np.all(np.diff(a["energy"]) > 0) and np.all(np.diff(a["mass"]) < 0)
    assert a["mach"][-1] > 21
    # limits hold on the slow manifold (level-flight values)
    assert a["dynamic_pressure"].max() <= 95760.52 * (1 + 1e-3)
    assert np.abs(a["axial_load"]).max() <= 1 + 1e-3


def test_gamma_1_matches_the_slope_of_r_o_along_the_trajectory(first_order):
    """Eq. (23a): V gamma_1 = dr_o/dt along the slow trajectory (chain rule)."""
    _, out = first_order
    a = {k: s.values for k, s in read_result(out).arrays.items()}
    t, h, v, g = a["time"], a["altitude"], a["speed"], a["flight_path_angle"]
    slope = np.gradient(h, t) / v
    # compare away from the arc junctions, where r_o(E) has a kink
    act = a["active_constraint"]
    smooth = np.ones_like(t, dtype=bool)
    for i in np.flatnonzero(np.diff(act) != 0):
        smooth[max(i - 2, 0) : i + 4] = False
    smooth[:2] = smooth[-2:] = False
    assert smooth.sum() > 20
    np.testing.assert_allclose(g[smooth], slope[smooth], atol=2e-4, rtol=0.05)
    assert g[smooth].mean() > 0  # the slow manifold climbs


def test_zeroth_order_has_level_flight(tmp_path):
    out = tmp_path / "r0.h5"
    res = runner.invoke(app, ["reduce", str(ROOT / "configs" / "small" / "quick.yaml"),
                              "--order", "0", "--steps", "20", "--out", str(out), "-q"])
    assert res.exit_code == 0, res.output
    a = {k: s.values for k, s in read_result(out).arrays.items()}
    assert np.all(a["flight_path_angle"] == 0.0)


def test_order_defaults_to_the_cases_manifold_order(tmp_path):
    out = tmp_path / "r.h5"
    res = runner.invoke(app, ["reduce", str(ROOT / "configs" / "small" / "quick.yaml"),
                              "--steps", "20", "--out", str(out), "-q"])
    assert res.exit_code == 0, res.output
    result = read_result(out)
    assert result.summary["order"].value == 1  # quick.yaml: guidance.manifold_order 1
    assert np.any(result.arrays["flight_path_angle"].values != 0.0)


def test_slow_manifold_table_reproduces_the_slow_control(first_order, paper_case, paper_model):
    """The guidance table returns what a fresh Eq. (21) search gives, on and off the
    reference mass history (first-order mass sensitivity)."""
    from ssto_cli.reduced.reduce import ReducedTrajectory, SlowManifold
    from ssto_cli.reduced.slow import slow_control

    _, out = first_order
    a = {k: s.values for k, s in read_result(out).arrays.items()}
    table = SlowManifold(ReducedTrajectory(a, True, "", 1), paper_model)
    rng = (0.5 * paper_case.initial.altitude, paper_case.target.atmosphere_edge)
    act = a["active_constraint"]
    # points inside arcs (the table interpolates smoothly across an arc junction's kink)
    inside = [k for k in range(2, len(act) - 3) if len(set(act[k - 2 : k + 4])) == 1]
    picks = [inside[len(inside) // 4], inside[len(inside) // 2], inside[-3]]
    assert {act[k] for k in picks} >= {2.0, 3.0}  # the 1 g and the heating arcs
    for k in picks:
        e = 0.5 * (a["energy"][k] + a["energy"][k + 1])
        for dm in (0.0, 300.0):
            m = 0.5 * (a["mass"][k] + a["mass"][k + 1]) + dm
            p = table(e, m)
            ref = slow_control(paper_model, paper_case.constraints, e, m, rng)
            assert p.altitude == pytest.approx(ref.altitude, abs=60.0)
            assert (p.eta_ab, p.eta_r, p.mode) == (ref.eta_ab, ref.eta_r, ref.mode)
            r = paper_model.earth_radius + p.altitude
            assert p.lift == pytest.approx(float(paper_model.level_flight_lift(e, m, r)))


def test_slow_manifold_table_is_the_pchip_of_the_trajectory(first_order, paper_model):
    """r_s and gamma_s are the PCHIP interpolants in E (on the reference mass), the throttles
    those of the sample at or below E."""
    from scipy.interpolate import PchipInterpolator

    from ssto_cli.reduced.reduce import ReducedTrajectory, SlowManifold

    _, out = first_order
    a = {k: s.values for k, s in read_result(out).arrays.items()}
    table = SlowManifold(ReducedTrajectory(a, True, "", 1), paper_model)
    e = a["energy"]
    pchip = {k: PchipInterpolator(e, a[k]) for k in ("altitude", "mass", "flight_path_angle")}
    for x in np.random.default_rng(5).uniform(e[0], e[-1], 200):
        p = table(float(x), float(pchip["mass"](x)))
        assert p.altitude == pytest.approx(float(pchip["altitude"](x)), rel=1e-12, abs=1e-6)
        assert p.flight_path_angle == pytest.approx(float(pchip["flight_path_angle"](x)),
                                                    rel=1e-12, abs=1e-15)
        j = int(np.searchsorted(e, x, side="right")) - 1
        assert (p.eta_ab, p.eta_r, p.mode) == (a["throttle_airbreather"][j],
                                               a["throttle_rocket"][j], a["mode"][j])


def test_first_order_gamma_does_not_depend_on_the_difference_step(paper_case, paper_model):
    """The finite-difference steps of Eq. (23a) are in the flat part of the error curve."""
    import ssto_cli.reduced.reduce as red
    from ssto_cli.reduced.slow import slow_control

    model = paper_model
    v = 12.0 * float(model.atmosphere.speed_of_sound(32e3))
    e = float(model.specific_energy(v, model.earth_radius + 32e3))
    m = 0.8 * paper_case.initial.mass
    sc = slow_control(model, paper_case.constraints, e, m, (7e3, 108e3))
    g1 = red.first_order_gamma(model, paper_case, e, m, sc)
    old = (red.ENERGY_STEP_FD, red.MASS_STEP_FD)
    try:
        red.ENERGY_STEP_FD, red.MASS_STEP_FD = old[0] / 2, old[1] / 2
        g_half = red.first_order_gamma(model, paper_case, e, m, sc)
        red.ENERGY_STEP_FD, red.MASS_STEP_FD = old[0] * 2, old[1] * 2
        g_double = red.first_order_gamma(model, paper_case, e, m, sc)
    finally:
        red.ENERGY_STEP_FD, red.MASS_STEP_FD = old
    assert g1 > 0
    assert g_half == pytest.approx(g1, rel=0.02)
    assert g_double == pytest.approx(g1, rel=0.02)


def test_first_order_march_ends_cleanly_at_the_end_of_the_manifold(tmp_path):
    """paper-q at first order: the derivative searches reach the manifold's end first."""
    out = tmp_path / "q1.h5"
    res = runner.invoke(app, ["reduce", str(ROOT / "configs" / "paper-q.yaml"), "--order", "1",
                              "--steps", "40", "--out", str(out), "-q"])
    assert res.exit_code == 0, res.output
    result = read_result(out)
    assert result.success and "slow manifold ends" in result.message
