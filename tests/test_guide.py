"""Guidance and closed-loop flight: `ssto guide` end to end, the supervisor, the reports."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from ssto_cli.cli import app
from ssto_cli.guidance.fast import OutputModels
from ssto_cli.guidance.law import Guidance
from ssto_cli.guidance.simulate import constraint_report
from ssto_cli.io.cases import load_case
from ssto_cli.io.results import read_result
from ssto_cli.reduced.reduce import SlowPoint

CONFIGS = Path(__file__).resolve().parents[1] / "configs"
runner = CliRunner()

# The quick tracker flight (M 3 to M 6 at 2 Hz) measures 0.4 % over q_max and 2.4 % over the
# axial limit (the level axial load it regulates is not the flown load); these are the
# stated tolerances.
Q_OVERSHOOT_TOL = 0.02
AXIAL_OVERSHOOT_TOL = 0.05


@pytest.fixture(scope="module")
def quick_flight(tmp_path_factory):
    out = tmp_path_factory.mktemp("guide") / "quick.h5"
    res = runner.invoke(app, ["guide", str(CONFIGS / "small" / "guide-quick.yaml"),
                              "--steps", "40", "--out", str(out), "--quiet",
                              "--plot", str(out.parent / "figures")])
    return res, out


def test_small_guided_flight_through_the_cli_reaches_its_end_within_its_limits(quick_flight):
    res, out = quick_flight
    assert res.exit_code == 0, res.output
    r = read_result(out)
    assert r.kind == "guide" and r.success and r.status == "final_mach"
    mach = r.arrays["mach"].values
    assert mach[-1] == pytest.approx(6.0, abs=1e-6)
    assert np.all(np.diff(r.arrays["time"].values) > 0)
    over = {k: s.value for k, s in r.summary["max_overshoot"].items()}
    assert over["dynamic_pressure"] < Q_OVERSHOOT_TOL
    assert over["axial_load"] < AXIAL_OVERSHOOT_TOL
    assert over["heating"] == 0.0 and over["normal_load"] == 0.0
    # the tracker flew q, then the level axial load, and switched to the scramjet
    codes = r.arrays["controller"].values
    assert codes[0] == 1 and codes[-1] == 3
    assert np.all(np.diff(codes) >= 0)  # no chattering back
    assert np.all(np.diff(r.arrays["mode"].values) >= 0)
    assert r.arrays["mode"].values[-1] == 1
    fuel = r.summary["fuel_to_mach21_kg"].value
    m = r.arrays["mass"].values
    assert fuel == pytest.approx(m[0] - m[-1], rel=1e-9) and fuel > 0
    figures = sorted(p.name for p in (out.parent / "figures").glob("*.png"))
    assert figures == ["altitude_speed.png", "constraints.png", "controls.png",
                       "dynamic_pressure.png", "slow_manifold.png"]


def test_show_json_of_a_guide_result_has_the_contract_keys(quick_flight):
    _, out = quick_flight
    res = runner.invoke(app, ["show", str(out), "--json"])
    assert res.exit_code == 0
    d = json.loads(res.stdout)
    for key in ("kind", "success", "message", "case", "wall_time_s", "fuel_to_mach21_kg",
                "max_dynamic_pressure_pa", "max_heating_w_m2", "max_axial_load_g",
                "max_normal_load_g", "max_overshoot"):
        assert key in d, key
    assert d["kind"] == "guide"
    assert set(d["max_overshoot"]) == {"dynamic_pressure", "axial_load", "normal_load",
                                       "heating"}


def test_unstable_loop_ends_with_exit_1_and_says_why(tmp_path):
    out = tmp_path / "unstable.h5"
    res = runner.invoke(app, ["guide", str(CONFIGS / "small" / "guide-unstable.yaml"),
                              "--steps", "40", "--out", str(out), "--quiet"])
    assert res.exit_code == 1
    assert "saturated" in res.output and "gains" in res.output
    r = read_result(out)
    assert not r.success and r.status == "saturation"
    assert r.summary["longest_saturation_s"].value > 5.0


def test_guide_bad_input_exits_2_and_writes_nothing(tmp_path):
    bad = tmp_path / "bad.yaml"
    text = (CONFIGS / "small" / "guide-quick.yaml").read_text()
    bad.write_text(text.replace("law: tracker", "law: bang-bang").replace(
        "../vehicles/", str(CONFIGS / "vehicles") + "/"))
    out = tmp_path / "x.h5"
    res = runner.invoke(app, ["guide", str(bad), "--out", str(out)])
    assert res.exit_code == 2
    assert "law" in res.output
    assert not out.exists()


# --- supervisor ---------------------------------------------------------------------------
class _FakeManifold:
    """Slow solution whose active limit follows the energy: q, none, axial load, heating."""

    def __init__(self, edges):
        self.edges = edges

    def __call__(self, energy, mass):
        active = "dynamic_pressure"
        for e, name in self.edges:
            if energy >= e:
                active = name
        return SlowPoint(30e3, 0.0, 2000.0, 1e6, 1.0, 0.0, 0, active)


def _tracker(paper_case, paper_model, edges, dwell=1.0):
    g = dataclasses.replace(paper_case.guidance, law="tracker", switch_dwell=dwell)
    return Guidance(paper_model, dataclasses.replace(paper_case, guidance=g),
                    _FakeManifold(edges))


def _state(model, energy, h=20e3, mass=1e5):
    r = model.earth_radius + h
    return (math.sqrt(2 * (energy + model.mu / r)), 0.0, r, mass)


def test_supervisor_switches_only_after_the_dwell(paper_case, paper_model):
    m = paper_model
    e0 = float(m.specific_energy(1500.0, m.earth_radius + 20e3))
    # the slow solution asks for q below e0 + 1e5 and between e0 + 2e5 and e0 + 3e5
    edges = [(e0 + 1e5, "axial_load"), (e0 + 2e5, "dynamic_pressure"), (e0 + 3e5, "axial_load")]
    law = _tracker(paper_case, paper_model, edges)
    seq = [(0.0, e0), (0.5, e0 + 1.5e5), (1.0, e0 + 2.5e5), (1.5, e0 + 3.5e5),
           (2.0, e0 + 3.5e5), (2.5, e0 + 3.5e5)]
    # heavy enough that the axial limit is not reached (which would be taken at once)
    got = [law.decide(t, _state(m, e, mass=3.5e5)).controller for t, e in seq]
    # a one-update blip to the axial limit is ignored; the axial controller is taken once the
    # slow solution has asked for it for 1 s without a break
    assert got == ["dynamic_pressure"] * 5 + ["axial_load"]


def test_tracker_takes_the_nearest_limit_between_the_slow_arcs(paper_case, paper_model):
    m = paper_model
    outputs = OutputModels(m)
    e0 = float(m.specific_energy(1500.0, m.earth_radius + 20e3))
    c = paper_case.constraints
    wants = set()
    for h, mass in ((20e3, 1.2e5), (24e3, 0.9e5), (17e3, 3.0e5), (16e3, 2.5e5)):
        law = _tracker(paper_case, paper_model, [(e0 - 1.0, "")], dwell=0.5)
        st = _state(m, e0, h, mass)
        ratio = {k: outputs.evaluate(k, st[2], e0, mass, 0).value / c.by_name(k).limit
                 for k in ("dynamic_pressure", "axial_load", "heating")}
        want = max(ratio, key=ratio.get)
        got = [law.decide(t, st).controller for t in (0.0, 0.5, 1.0)][-1]
        assert got == want, ratio
        wants.add(want)
    assert wants == {"dynamic_pressure", "axial_load"}


def test_tracker_never_goes_back_in_the_sequence(paper_case, paper_model):
    m = paper_model
    e0 = float(m.specific_energy(1500.0, m.earth_radius + 20e3))
    law = _tracker(paper_case, paper_model, [(e0 - 1.0, "dynamic_pressure")], dwell=0.5)
    law._controller = "axial_load"  # already on the 1 g arc
    # the slow solution asks for q again, for longer than the dwell, at a light mass where
    # the axial limit is not reached: the tracker stays on the axial load
    got = {law.decide(t, _state(m, e0, 26e3, 3.5e5)).controller for t in (0.0, 1.0, 2.0)}
    assert got == {"axial_load"}


def test_tracker_takes_a_reached_limit_without_the_dwell(paper_case, paper_model):
    m = paper_model
    outputs = OutputModels(m)
    r = m.earth_radius + 17e3
    v = 1300.0
    energy = float(m.specific_energy(v, r))
    law = _tracker(paper_case, paper_model, [(energy - 1.0, "axial_load")], dwell=5.0)
    law._controller = "dynamic_pressure"  # as if flying the q arc
    mass = 1.2e5
    assert outputs.evaluate("axial_load", r, energy, mass, 0).value >= 1.0  # at the limit
    assert law.decide(0.0, (v, 0.0, r, mass)).controller == "axial_load"
    light = 3.0e5  # the same point heavier: under the limit, so the 5 s dwell applies
    assert outputs.evaluate("axial_load", r, energy, light, 0).value < 1.0
    law._controller, law._candidate = "dynamic_pressure", None
    assert law.decide(1.0, (v, 0.0, r, light)).controller == "dynamic_pressure"


def test_axial_load_correction_moves_the_reference_by_the_filtered_difference(
        paper_case, paper_model):
    m = paper_model
    g = dataclasses.replace(paper_case.guidance, law="tracker", axial_load_correction=2.0)
    case = dataclasses.replace(paper_case, guidance=g)
    energy0 = float(m.specific_energy(2500.0, m.earth_radius + 28e3))
    law = Guidance(m, case, _FakeManifold([(energy0 - 1.0, "axial_load")]))
    state = (2500.0, 0.02, m.earth_radius + 28e3, 1.1e5)
    d0 = law.decide(0.0, state)  # no flown alpha yet: no correction
    assert d0.controller == "axial_load" and law.axial_bias == 0.0
    law.flown(0.0)  # alpha 0 flown: less drag than level flight, a above a_L
    law.decide(0.1, state)
    d = law.decide(0.1, state)
    outputs = OutputModels(m)
    flown = outputs.flown_axial_load(state[0], state[2], state[3], 0.0, d.mode)
    level = outputs.evaluate("axial_load", state[2], energy0, state[3], d.mode).value
    w = 0.1 / 2.0
    assert flown > level
    # two updates at the same state: bias = (1 - (1 - w)^2) (flown - level)
    assert law.axial_bias == pytest.approx((1 - (1 - w) ** 2) * (flown - level), rel=1e-9)
    slow = law.slow_point(energy0, state[3])
    assert law.reference(d, slow, energy0, state[3]) == pytest.approx(1.0 - law.axial_bias)


def test_axial_load_correction_does_not_count_the_limit_throttle_as_a_model_error(
        paper_case, paper_model):
    # the limit throttle flies eta 0.5 where the law asks for 1: the flown load is lower by
    # the cut thrust, which the level load at the flown throttle shares; at the law's
    # throttle the difference would read as a model error and raise the reference
    from ssto_cli.guidance.law import Decision

    m = paper_model
    g = dataclasses.replace(paper_case.guidance, law="tracker", axial_load_correction=2.0)
    case = dataclasses.replace(paper_case, guidance=g)
    v, r, mass = 1300.0, m.earth_radius + 17e3, 1.2e5  # on the 1 g arc
    energy = float(m.specific_energy(v, r))
    law = Guidance(m, case, _FakeManifold([(energy - 1.0, "axial_load")]))
    law.flown(0.02)
    d = Decision("axial_load", 0, 0.5, 0.0, eta_ab_plan=1.0)
    law._update_axial_bias((v, 0.0, r, mass), d)
    outputs = OutputModels(m)
    flown = outputs.flown_axial_load(v, r, mass, 0.02, 0, 0.5, 0.0)
    level_flown = outputs.evaluate("axial_load", r, energy, mass, 0, 0.5, 0.0).value
    level_plan = outputs.evaluate("axial_load", r, energy, mass, 0, 1.0, 0.0).value
    assert flown - level_plan < -0.1  # what the correction must not see
    assert law.axial_bias == pytest.approx(0.05 * (flown - level_flown), rel=1e-9)
    assert abs(law.axial_bias) < 0.005


def test_tracker_takes_the_limit_the_limit_throttle_holds_not_the_full_throttle_axial_load(
        paper_case, paper_model):
    # on the 1 g arc the heating limit is reached and the limit throttle holds it by cutting
    # the air-breather to 0.3: the axial load flown at that throttle is far under its limit,
    # and the tracker takes the heating (at once: over its limit) for the lift to hold, the
    # throttle coming back. Read at full throttle (1.03 g here) the axial load would look
    # the more exceeded and keep the lift loop on it while the cut engine barely accelerates
    # the vehicle (a stall that ran dispersed flights out of propellant)
    m = paper_model
    g = dataclasses.replace(paper_case.guidance, law="tracker", limit_throttle=True,
                            switch_dwell=5.0)
    case = dataclasses.replace(paper_case, guidance=g)
    outputs = OutputModels(m)
    v, mass, mode = 5300.0, 9.5e4, 1
    lo, hi = 30e3, 45e3  # the altitude where Q is 1 % over its limit
    limit_q = case.constraints.heating.limit
    for _ in range(60):
        h = 0.5 * (lo + hi)
        r = m.earth_radius + h
        energy = float(m.specific_energy(v, r))
        lo, hi = (h, hi) if outputs.evaluate("heating", r, energy, mass, mode).value > (
            1.01 * limit_q) else (lo, h)
    limit_a = case.constraints.axial_load.limit
    full = outputs.evaluate("axial_load", r, energy, mass, mode, 1.0, 0.0).value / limit_a
    cut = outputs.evaluate("axial_load", r, energy, mass, mode, 0.3, 0.0).value / limit_a
    assert full > 1.02 and cut < 0.2
    law = Guidance(m, case, _FakeManifold([(energy - 1.0, "axial_load")]))
    law._controller, law._mode, law._eta_flown = "axial_load", mode, 0.3
    law.flown(0.02)
    assert law.decide(0.0, (v, 0.0, r, mass)).controller == "heating"
    # at full throttle (the limit throttle not cutting) the axial load is the more exceeded
    law._controller, law._candidate, law._eta_flown = "axial_load", None, 1.0
    assert law.decide(0.1, (v, 0.0, r, mass)).controller == "axial_load"


def test_tracker_switches_modes_forward_where_the_thrusts_are_equal(paper_case, paper_model):
    m = paper_model
    law = _tracker(paper_case, paper_model, [])
    r = m.earth_radius + 22e3
    engine = m.vehicle.engine
    modes = []
    for mach in np.linspace(3.5, 7.0, 36):
        v = mach * float(m.atmosphere.speed_of_sound(22e3))
        modes.append(law.decide(0.0, (v, 0.0, r, 1e5)).mode)
    assert modes[0] == 0 and modes[-1] == 1
    assert np.all(np.diff(modes) >= 0)
    k = int(np.argmax(np.array(modes) == 1))
    machs = np.linspace(3.5, 7.0, 36)
    t = [[float(engine.max_thrust(M, 22e3, j)) for j in (0, 1)] for M in machs[k - 1:k + 1]]
    assert t[0][1] < t[0][0] and t[1][1] >= t[1][0]


def test_constraint_report_overshoot_and_time_over(paper_case):
    q = paper_case.constraints.dynamic_pressure.limit
    t = np.arange(0.0, 10.0, 1.0)
    vals = np.full(t.size, 0.5 * q)
    vals[3:6] = [1.01 * q, 1.05 * q, 1.02 * q]
    arrays = {"time": t, "dynamic_pressure": vals, "axial_load": -np.full(t.size, 1.2),
              "normal_load": np.zeros(t.size), "heating": np.zeros(t.size)}
    rep = constraint_report(paper_case, arrays)
    assert rep["dynamic_pressure"]["max_overshoot"] == pytest.approx(0.05)
    assert rep["dynamic_pressure"]["time_over_limit_s"] == pytest.approx(3.0)
    assert rep["axial_load"]["max_overshoot"] == pytest.approx(0.2)  # |a| against the limit
    assert rep["heating"]["max_overshoot"] == 0.0
    off = dataclasses.replace(paper_case, constraints=dataclasses.replace(
        paper_case.constraints, dynamic_pressure=dataclasses.replace(
            paper_case.constraints.dynamic_pressure, enabled=False)))
    rep = constraint_report(off, arrays)
    assert math.isnan(rep["dynamic_pressure"]["max_overshoot"])  # not enforced: no overshoot
    assert rep["dynamic_pressure"]["max"] == pytest.approx(1.05 * q)


def test_continuous_and_sampled_laws_agree_on_a_short_flight(paper_model):
    from ssto_cli.guidance.simulate import guide

    case = load_case(CONFIGS / "small" / "guide-quick.yaml").case
    case = dataclasses.replace(case, target=dataclasses.replace(case.target, final_mach=3.6))
    out = {}
    for update in ("sample-and-hold", "continuous"):
        g = dataclasses.replace(case.guidance, update=update, update_rate=20.0)
        o = guide(dataclasses.replace(case, guidance=g), paper_model, steps=20)
        assert o.flight.success, o.flight.message
        out[update] = o
    a, b = out["sample-and-hold"].arrays, out["continuous"].arrays
    fa = a["mass"][0] - a["mass"][-1]
    fb = b["mass"][0] - b["mass"][-1]
    assert fa == pytest.approx(fb, rel=2e-3)
    assert a["time"][-1] == pytest.approx(b["time"][-1], rel=2e-3)


@pytest.mark.slow
def test_paper_tracker_burns_within_one_percent_of_the_optimum(tmp_path):
    """The paper's headline on our vehicle: the constraint tracker against the optimum."""
    opt, trk = tmp_path / "opt.h5", tmp_path / "trk.h5"
    assert runner.invoke(app, ["optimize", str(CONFIGS / "paper-qaQ.yaml"), "--out", str(opt),
                               "--quiet"]).exit_code == 0
    assert runner.invoke(app, ["guide", str(CONFIGS / "paper-tracker.yaml"), "--out", str(trk),
                               "--quiet"]).exit_code == 0
    best = read_result(opt).summary["fuel_to_mach21_kg"].value
    flown = read_result(trk).summary["fuel_to_mach21_kg"].value
    assert abs(flown / best - 1.0) < 0.01  # the paper: +0.76 %; docs/results.md: -0.02 %


def test_guide_follows_a_reduce_result_given_with_slow(tmp_path, quick_flight):
    _, first = quick_flight
    red = tmp_path / "reduce.h5"
    quick = CONFIGS / "small" / "guide-quick.yaml"
    assert runner.invoke(app, ["reduce", str(quick), "--order", "1", "--steps", "40",
                               "--out", str(red), "--quiet"]).exit_code == 0
    out = tmp_path / "guided.h5"
    res = runner.invoke(app, ["guide", str(quick), "--slow", str(red), "--out", str(out),
                              "--quiet"])
    assert res.exit_code == 0, res.output
    a, b = read_result(first), read_result(out)
    assert b.summary["fuel_to_mach21_kg"].value == pytest.approx(
        a.summary["fuel_to_mach21_kg"].value, rel=1e-6)
    assert b.summary["manifold_wall_time_s"].value < 0.5 * a.summary["manifold_wall_time_s"].value
    # a reduce result of another case is refused before anything is flown
    other = tmp_path / "other.yaml"
    other.write_text(quick.read_text().replace(
        "dynamic_pressure: {limit: 2000 lbf/ft**2", "dynamic_pressure: {limit: 1800 lbf/ft**2")
        .replace("../vehicles/", str(CONFIGS / "vehicles") + "/"))
    res = runner.invoke(app, ["guide", str(other), "--slow", str(red),
                              "--out", str(tmp_path / "no.h5")])
    assert res.exit_code == 2
    assert "dynamic_pressure limit" in res.output and not (tmp_path / "no.h5").exists()
    other.write_text(quick.read_text().replace("atmosphere_edge: 354000 ft",
                                               "atmosphere_edge: 300000 ft")
                     .replace("../vehicles/", str(CONFIGS / "vehicles") + "/"))
    res = runner.invoke(app, ["guide", str(other), "--slow", str(red),
                              "--out", str(tmp_path / "no.h5")])
    assert res.exit_code == 2 and "atmosphere edge" in res.output
    res = runner.invoke(app, ["guide", str(quick), "--slow", str(first), "--out",
                              str(tmp_path / "no.h5")])
    assert res.exit_code == 2 and "reduce" in res.output


def test_show_json_of_a_guide_result_has_inputs_rate_switches_and_final_mass(quick_flight):
    res, out = quick_flight
    js = json.loads(runner.invoke(app, ["show", str(out), "--json"]).stdout)
    case = load_case(CONFIGS / "small" / "guide-quick.yaml").case
    inputs = js["inputs"]
    assert inputs["limits"]["dynamic_pressure"] == pytest.approx(
        case.constraints.dynamic_pressure.limit)
    assert inputs["initial_mass_kg"] == pytest.approx(case.initial.mass)
    assert inputs["final_mach"] == case.target.final_mach
    assert js["update_rate_hz"] == case.guidance.update_rate
    assert isinstance(js["switches"], list) and all(" at M " in s for s in js["switches"])
    assert js["mass_at_mach21_kg"] == pytest.approx(case.initial.mass - js["fuel_to_mach21_kg"])


def test_a_case_inside_the_bounds_that_cannot_fly_ends_with_exit_1_and_says_why(tmp_path):
    # 500 lbf of propellant passes the schema (above the dry weight) but cannot carry the
    # vehicle to M 6: the run must end with exit 1, a message and a result, not a crash.
    text = (CONFIGS / "small" / "guide-quick.yaml").read_text()
    assert "weight: 280000 lbf" in text
    case = tmp_path / "light.yaml"
    case.write_text(text.replace("weight: 280000 lbf", "weight: 100500 lbf").replace(
        "file: ../vehicles/", f"file: {CONFIGS / 'vehicles'}/"))
    out = tmp_path / "light.h5"
    res = runner.invoke(app, ["guide", str(case), "--steps", "40", "--out", str(out), "--quiet"])
    assert res.exit_code == 1, res.output
    assert "propellant exhausted" in res.output
    assert "Traceback" not in res.output
    r = read_result(out)
    assert not r.success
