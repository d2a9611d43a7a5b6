"""Dispersion campaigns: sampling, reproducibility, resuming, the zero-sigma flight, bad input."""

from __future__ import annotations

import csv
import dataclasses
import json
import math
import signal
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from ssto_cli.batch import montecarlo as bm
from ssto_cli.cli import app
from ssto_cli.guidance import montecarlo as mc
from ssto_cli.guidance.campaign_stats import clopper_pearson, sensitivity, summary
from ssto_cli.guidance.simulate import guide
from ssto_cli.io.cases import load_case
from ssto_cli.model.atmosphere import standard_atmosphere
from ssto_cli.model.dynamics import AscentModel
from ssto_cli.model.uncertainty import (
    PROFILE_GRID,
    AltitudeProfile,
    Dispersions,
    Distribution,
    SensorError,
    item_stream,
)
from ssto_cli.reduced.reduce import reduced_trajectory

CONFIGS = Path(__file__).resolve().parents[1] / "configs"
QUICK = CONFIGS / "small" / "montecarlo-quick.yaml"
runner = CliRunner()


@pytest.fixture(scope="module")
def quick():
    loaded = load_case(QUICK)
    case = loaded.case
    model = AscentModel(case.vehicle, standard_atmosphere())
    slow = reduced_trajectory(case, model, order=case.guidance.manifold_order, steps=40)
    return case, model, slow


def _ctx(quick, case=None, seed=7):
    c, model, slow = quick
    return mc.CampaignContext(case or c, model, slow, seed, f"test-{seed}-{id(case)}")


# --- sampling -------------------------------------------------------------------------------
def test_drawn_inputs_have_the_stated_moments_and_respect_the_bounds():
    d = Dispersions(lift=Distribution("normal", 0.02),
                    drag=Distribution("truncated_normal", 0.05, -0.04, 0.06),
                    thrust={"ramjet": Distribution("uniform", 0.0, -0.03, 0.01)},
                    density=AltitudeProfile((0.0, 60e3), (0.01, 0.1), 8e3))
    n = 3000
    draws = [d.draw(11, k) for k in range(n)]
    lift = np.array([s["aerodynamics.lift"] for s, _ in draws])
    drag = np.array([s["aerodynamics.drag"] for s, _ in draws])
    ram = np.array([s["propulsion.ramjet.thrust"] for s, _ in draws])
    tol = 4.0 / math.sqrt(n)  # four standard errors, relative
    assert abs(lift.mean()) < tol * 0.02
    assert abs(lift.std() / 0.02 - 1.0) < 2 * tol
    assert drag.min() >= -0.04 and drag.max() <= 0.06
    assert abs(drag.mean() - d.drag.mean) < tol * d.drag.std
    assert abs(drag.std() / d.drag.std - 1.0) < 2 * tol
    assert ram.min() >= -0.03 and ram.max() <= 0.01
    assert abs(ram.mean() + 0.01) < tol * d.thrust["ramjet"].std
    prof = np.array([p["density"] for _, p in draws])
    i30, i31, i60 = (int(np.searchsorted(PROFILE_GRID, h)) for h in (30e3, 31e3, 60e3))
    assert abs(prof[:, i60].std() / 0.1 - 1.0) < 2 * tol
    assert abs(prof[:, i30].std() / d.density.sigma(30e3) - 1.0) < 2 * tol
    rho = np.corrcoef(prof[:, i30], prof[:, i31])[0, 1]  # Gauss-Markov: exp(-1 km / 8 km)
    assert abs(rho - math.exp(-1 / 8)) < 0.03


def test_a_runs_draws_depend_only_on_seed_run_and_item():
    d = Dispersions(lift=Distribution("normal", 0.02), drag=Distribution("normal", 0.03))
    fewer = Dispersions(drag=Distribution("normal", 0.03))
    assert d.draw(5, 17)[0]["aerodynamics.drag"] == fewer.draw(5, 17)[0]["aerodynamics.drag"]
    assert d.draw(5, 17)[0] != d.draw(5, 18)[0]
    assert d.draw(5, 17)[0] != d.draw(6, 17)[0]
    # the stream is the spawn tree's: SeedSequence(seed).spawn(...)[run].spawn(...)[key]
    tree = np.random.SeedSequence(3).spawn(3)[2].spawn(6)[5]
    assert (np.random.SeedSequence(3, spawn_key=(2, 5)).generate_state(4)
            == tree.generate_state(4)).all()
    assert item_stream(3, 2, "x").random() == item_stream(3, 2, "x").random()


def test_clopper_pearson_matches_the_exact_interval():
    low, high = clopper_pearson(997, 1000)
    assert 0.991 < low < 0.9925 and 0.9985 < high < 0.9995
    assert clopper_pearson(10, 10)[1] == 1.0 and clopper_pearson(0, 10)[0] == 0.0


def test_sensitivity_finds_the_driving_input():
    rng = np.random.default_rng(0)
    x, z = rng.normal(size=200), rng.normal(size=200)
    records = [{"run": k, "success": True, "end": "final_mach",
                "inputs": {"a": float(x[k]), "b": float(z[k])},
                "figures": {"fuel_to_mach21_kg": float(3 * x[k] + 0.1 * z[k])}}
               for k in range(200)]
    s = sensitivity(records, ["a", "b"], ["fuel_to_mach21_kg"])
    assert s["fuel_to_mach21_kg"]["a"] > 0.95 > abs(s["fuel_to_mach21_kg"]["b"])
    st = summary(records, ["fuel_to_mach21_kg"])["figures"]["fuel_to_mach21_kg"]
    assert abs(st["mean"] - float(np.mean(3 * x + 0.1 * z))) < 1e-12


# --- flights --------------------------------------------------------------------------------
def _zero_sigma(case):
    zero = Dispersions(
        density=AltitudeProfile((0.0,), (0.0,), 8e3), lift=Distribution(),
        thrust={"ramjet": Distribution(), "rocket": Distribution()},
        initial={"altitude": Distribution(), "weight": Distribution()},
        measurement={n: SensorError() for n in ("dynamic_pressure", "axial_load", "altitude")})
    return dataclasses.replace(case, dispersions=zero)


def test_zero_sigma_campaign_run_is_the_nominal_guided_flight(quick):
    case, model, slow = quick
    zcase = _zero_sigma(case)
    record = mc.fly_run(_ctx(quick, zcase), 3)
    nominal = guide(zcase, model, slow=slow)
    f = record["figures"]
    assert record["success"] == nominal.flight.success
    assert f["fuel_to_mach21_kg"] == float(nominal.arrays["mass"][0] - nominal.arrays["mass"][-1])
    for name, c in nominal.constraints.items():
        assert f[f"max_overshoot.{name}"] == (None if math.isnan(c["max_overshoot"])
                                              else c["max_overshoot"])
    assert f["max_dynamic_pressure_pa"] == nominal.constraints["dynamic_pressure"]["max"]
    assert f["saturation_time_s"] == nominal.flight.saturation_time_s


def test_dispersed_runs_differ_and_their_inputs_do_not_depend_on_jobs(quick, tmp_path,
                                                                     monkeypatch):
    ctx = _ctx(quick)
    serial = bm.run_campaign(ctx, 4, tmp_path / "serial")
    here: list[int] = []
    real = mc.run_batch

    def in_parent(c, runs):
        here.extend(runs)
        return real(c, runs)

    monkeypatch.setattr(bm.gm, "run_batch", in_parent)
    pooled = bm.run_campaign(ctx, 4, tmp_path / "pool", jobs=2)
    # two jobs: one worker process, given the first two batches (of one run each) at once,
    # and this process, which flies the others from the end of the queue while it starts
    assert sorted(here) == [2, 3]
    for a, b in zip(serial, pooled, strict=True):
        assert a["inputs"] == b["inputs"]
        assert a["figures"]["fuel_to_mach21_kg"] == b["figures"]["fuel_to_mach21_kg"]
    fuels = {r["figures"]["fuel_to_mach21_kg"] for r in serial}
    assert len(fuels) == 4


def test_an_interrupted_campaign_resumes_without_redoing_finished_runs(quick, tmp_path,
                                                                      monkeypatch):
    ctx = _ctx(quick, seed=3)
    flown: list[int] = []
    real = mc.fly_run

    def counting(c, k):
        if len(flown) == 3:
            raise KeyboardInterrupt  # killed while flying the fourth run
        flown.append(k)
        return real(c, k)

    monkeypatch.setattr(mc, "fly_run", counting)
    with pytest.raises(KeyboardInterrupt):
        bm.run_campaign(ctx, 5, tmp_path)
    assert sorted(p.name for p in (tmp_path / "runs").glob("*.json")) == [
        "run-000000.json", "run-000001.json", "run-000002.json"]
    (tmp_path / "runs" / "run-000001.json").write_text("{damaged")
    flown.clear()
    monkeypatch.setattr(mc, "fly_run", lambda c, k: (flown.append(k), real(c, k))[1])
    records = bm.run_campaign(ctx, 6, tmp_path)
    assert flown == [1, 3, 4, 5]
    assert [r["run"] for r in records] == list(range(6))


def test_an_interrupt_whose_exception_was_lost_stops_the_campaign(quick, tmp_path, monkeypatch):
    """A signal handled where Python drops its exception (a weakref callback) stops it too."""
    from ssto_cli import runtime

    ctx = _ctx(quick, seed=3)
    real = mc.fly_run

    def losing(c, k):  # the second run's flight receives the signal, its exception is lost
        if k == 1:
            monkeypatch.setitem(runtime._state, "signal", signal.SIGINT)
        return real(c, k)

    monkeypatch.setattr(mc, "fly_run", losing)
    with pytest.raises(runtime.Interrupted):
        bm.run_campaign(ctx, 5, tmp_path)
    assert sorted(p.name for p in (tmp_path / "runs").glob("*.json")) == [
        "run-000000.json", "run-000001.json"]


# --- the command ----------------------------------------------------------------------------
def test_montecarlo_command_writes_the_contract_table(tmp_path):
    out = tmp_path / "mc"
    res = runner.invoke(app, ["montecarlo", str(QUICK), "--runs", "6", "--seed", "2",
                              "--steps", "40", "--out", str(out), "--plot", str(out / "fig"),
                              "--json"])
    assert res.exit_code == 0, res.output
    s = json.loads(res.stdout)
    assert s["runs"] == 6 and 0.0 <= s["success_rate_ci95"][0] <= s["success_rate"]
    with (out / "runs.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 6 and rows[0]["run"] == "0"
    for col in ("success", "aerodynamics.lift", "atmosphere.density_30km",
                "measurement.dynamic_pressure.bias", "fuel_to_mach21_kg",
                "max_overshoot.dynamic_pressure", "time_over_limit_s.axial_load",
                "saturation_time_s"):
        assert col in rows[0], col
    import h5py

    with h5py.File(out / "runs.h5") as f:
        assert list(f["run"][:]) == list(range(6))
        assert f["fuel_to_mach21_kg"][0] == pytest.approx(float(rows[0]["fuel_to_mach21_kg"]))
    assert {p.name for p in (out / "fig").iterdir()} == {"histograms.png", "envelope.png",
                                                         "drivers.png"}
    res2 = runner.invoke(app, ["montecarlo", str(QUICK), "--runs", "6", "--seed", "3",
                               "--steps", "40", "--out", str(out)])
    assert res2.exit_code == 2 and "another campaign" in res2.output


_GOOD = """
dispersions:
  aerodynamics:
    lift: {three_sigma: 0.05}
"""


@pytest.mark.parametrize("block, field", [
    ("  aerodynamics:\n    lift: {sigma: -0.01}\n", "dispersions.aerodynamics.lift.sigma"),
    ("  aerodynamics:\n    lift: {sigma: 0.01}\n    camber: {sigma: 0.01}\n",
     "dispersions.aerodynamics.camber"),
    ("  atmosphere:\n    density: {sigma: [[0 km, 0.01], [70 km, 0.2]], "
     "correlation_length: 8 km}\n", "dispersions.atmosphere.density"),
    ("  aerodynamics:\n    drag: {distribution: truncated_normal, sigma: 0.5, "
     "bounds: [-1.5, 0.5]}\n", "dispersions.aerodynamics.drag"),
    ("  initial:\n    altitude: {three_sigma: 10 m/s}\n",
     "dispersions.initial.altitude.three_sigma"),
    ("  propulsion:\n    turbojet: {thrust: {sigma: 0.01}}\n", "dispersions.propulsion.turbojet"),
])
def test_bad_dispersions_exit_2_naming_the_field_before_anything_runs(tmp_path, block, field):
    text = QUICK.read_text().split("\ndispersions:")[0].replace(
        "../vehicles/", str(CONFIGS / "vehicles") + "/")
    good = tmp_path / "good.yaml"
    good.write_text(text + _GOOD)
    assert load_case(good).case.dispersions.lift.sigma == pytest.approx(0.05 / 3)
    bad = tmp_path / "bad.yaml"
    bad.write_text(text + "\ndispersions:\n" + block)
    out = tmp_path / "mc"
    res = runner.invoke(app, ["montecarlo", str(bad), "--runs", "2", "--out", str(out)])
    assert res.exit_code == 2, res.output
    assert field in res.output
    assert not out.exists()


def test_the_flown_vehicle_sees_one_consistent_perturbed_atmosphere(paper_case, paper_model):
    from ssto_cli.model.dispersion import perturbed_model

    n = PROFILE_GRID.size
    flown = perturbed_model(paper_model, {"propulsion.scramjet.specific_impulse": 0.05,
                                          "propulsion.ramjet.thrust": -0.1},
                            {"density": np.full(n, 0.1), "temperature": np.full(n, 0.2)})
    v, r = 1500.0, paper_model.earth_radius + 25e3
    f0, f1 = paper_model.flight_condition(v, r), flown.flight_condition(v, r)
    assert f1.density == pytest.approx(1.1 * f0.density, rel=1e-9)
    assert f1.speed_of_sound == pytest.approx(math.sqrt(1.2) * f0.speed_of_sound, rel=1e-9)
    assert f1.dynamic_pressure == pytest.approx(1.1 * f0.dynamic_pressure, rel=1e-9)
    e0, e1 = paper_model.vehicle.engine, flown.vehicle.engine
    # same Mach number: q on the flown atmosphere is f_rho f_T times the nominal one
    assert e1.max_thrust(5.0, 25e3, 1) == pytest.approx(1.1 * 1.2 * e0.max_thrust(5.0, 25e3, 1))
    assert e1.max_thrust(5.0, 25e3, "ramjet") == pytest.approx(
        0.9 * 1.1 * 1.2 * e0.max_thrust(5.0, 25e3, 0))
    assert e1.specific_impulse(5.0, 25e3, 1) == pytest.approx(
        1.05 * e0.specific_impulse(5.0, 25e3, 1))
    beta0 = paper_model.atmosphere.inverse_scale_height(25e3)
    assert flown.atmosphere.inverse_scale_height(25e3) == pytest.approx(beta0, rel=1e-6)
    assert perturbed_model(paper_model, {"aerodynamics.lift": 0.0},
                           {"density": np.zeros(n)}) is paper_model


def test_compiled_step_flies_the_solve_ivp_flight(quick):
    from ssto_cli.guidance.law import Guidance
    from ssto_cli.guidance.simulate import fly
    from ssto_cli.reduced.reduce import SlowManifold

    case, model, slow = quick
    manifold = SlowManifold(slow, model)
    flights = [fly(case, model, Guidance(model, case, manifold), time_limit=600.0,
                   compiled_step=cs) for cs in (False, True)]
    ref, fast = flights
    assert fast.end == ref.end == "final_mach" and fast.updates == ref.updates
    for name in ("velocity", "flight_path_angle", "radius", "mass", "alpha"):
        assert np.allclose(fast.samples[name], ref.samples[name], rtol=1e-11, atol=0.0), name
    assert fast.rhs_evaluations == ref.rhs_evaluations


_ORBIT_DISPERSIONS = """
dispersions:
  aerodynamics:
    drag: {three_sigma: 0.05}
  propulsion:
    scramjet: {thrust: {three_sigma: 0.03}}
  measurement:
    heating: {bias: {three_sigma: 0.03}, noise: {three_sigma: 0.01}, correlation_time: 1 s}
"""


def test_a_campaign_to_orbit_carries_the_climb_out_figures(tmp_path):
    orbit_quick = CONFIGS / "small" / "orbit-quick.yaml"
    case_file = tmp_path / "orbit-mc.yaml"
    case_file.write_text(orbit_quick.read_text().replace(
        "../vehicles/", str(CONFIGS / "vehicles") + "/") + _ORBIT_DISPERSIONS)
    out = tmp_path / "mc"
    # one dispersed run: each run's checks below are of that run alone, and every climb-out
    # flown here (the campaign's nominal, its run, the nominal again) costs seconds of
    # `coast_apogee` calls
    res = runner.invoke(app, ["montecarlo", str(case_file), "--runs", "1", "--seed", "1",
                              "--steps", "40", "--out", str(out), "--json"])
    assert res.exit_code == 0, res.output
    s = json.loads(res.stdout)
    # the nominal run is the flight of `ssto guide` to orbit, figure for figure
    from ssto_cli.guidance.climbout import guide_to_orbit, orbit_summary

    loaded = load_case(case_file)
    model = AscentModel(loaded.case.vehicle, standard_atmosphere())
    nominal = orbit_summary(loaded.case, guide_to_orbit(loaded.case, model, steps=40))
    for key in mc.ORBIT_COLUMNS:
        assert s["nominal"][key] == pytest.approx(nominal[key], rel=1e-9, abs=1e-9), key
    assert abs(s["nominal"]["apogee_error_m"]) < 1852.0
    with (out / "runs.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 1
    for row in rows:
        assert row["end"] == "orbit" and row["success"] == "True"
        assert abs(float(row["apogee_error_m"])) < 1852.0
        assert 0.0 < float(row["insertion_delta_v_m_s"]) < 200.0
        assert float(row["mass_in_orbit_kg"]) < float(row["mass_at_edge_kg"])
        # the dispersed runs fly other climb-outs than the nominal one
        assert float(row["mass_in_orbit_kg"]) != pytest.approx(s["nominal"]["mass_in_orbit_kg"],
                                                               rel=1e-9)
    assert "apogee_error_m" in s["figures"]


# --- air-data fusion and limit margins ------------------------------------------------------
class _Reading:
    """A sensor reading q and Q off the truth by fixed relative errors."""

    def __init__(self, outputs, errors):
        self.outputs, self.errors = outputs, errors

    def evaluate(self, name, radius, energy, mass, mode=0, eta_ab=1.0, eta_r=0.0):
        d = self.outputs.evaluate(name, radius, energy, mass)
        return d._replace(value=d.value * (1.0 + self.errors.get(name, 0.0)))

    def air_data(self, radius, energy, mass):
        return tuple(self.evaluate(name, radius, energy, mass).value
                     for name in ("dynamic_pressure", "heating"))


def _airdata_case(quick):
    from ssto_cli.guidance.airdata import AirDataErrors
    from ssto_cli.guidance.fast import OutputModels

    case, model, _ = quick
    return AirDataErrors.from_dispersions(case.dispersions), OutputModels(model), model


def test_fusion_blends_q_and_heating_by_inverse_variance(quick):
    from ssto_cli.guidance.airdata import AirData

    errors, outputs, model = _airdata_case(quick)
    r, m = model.earth_radius + 25_000.0, 120_000.0
    energy = float(model.specific_energy(1500.0, r))
    q0 = outputs.evaluate("dynamic_pressure", r, energy, m).value
    heat0 = outputs.evaluate("heating", r, energy, m).value
    # the sensors read 3 % low (q) and 5 % low (Q): the model atmosphere at the navigation
    # state (exact here) pulls q back by its weight; Q from q and V pulls Q back further
    fused = AirData(errors, _Reading(outputs, {"dynamic_pressure": -0.03, "heating": -0.05}),
                    outputs, fusion=True, margin=0.0)
    var_s = errors.bias["dynamic_pressure"] ** 2 + errors.noise["dynamic_pressure"] ** 2
    rho_sd = float(errors.density.sigma(25_000.0))
    q = fused.value("dynamic_pressure", r, energy, m)
    # the navigation's share of q's variance is the density's (altitude and speed errors add
    # a little): the weight of the sensor is close to var_n / (var_s + var_n)
    w_s = rho_sd**2 / (var_s + rho_sd**2)
    assert q / q0 - 1.0 == pytest.approx(-0.03 * w_s, rel=0.05)
    heat = fused.value("heating", r, energy, m)
    assert -0.05 < heat / heat0 - 1.0 < 0.5 * (q / q0 - 1.0) * 0.5  # nearer the truth than both
    # without fusion each estimate is its sensor
    plain = AirData(errors, _Reading(outputs, {"dynamic_pressure": -0.03, "heating": -0.05}),
                    outputs, fusion=False, margin=0.0)
    assert plain.value("heating", r, energy, m) == pytest.approx(0.95 * heat0, rel=1e-12)


def test_fusion_call_gives_the_model_atmosphere_and_the_limit_throttles_forces(quick):
    """The estimates' one compiled call also yields the model's q, Q and forces at the state,
    which the fast law and the limit throttle then read: the values of their own functions."""
    from ssto_cli.guidance.airdata import AirData
    from ssto_cli.guidance.fast import OutputModels

    errors, outputs, model = _airdata_case(quick)
    v, r, m, alpha = 1500.0, model.earth_radius + 25_000.0, 120_000.0, 0.04
    energy = float(model.specific_energy(v, r))
    fresh = OutputModels(model)
    for mode in (0, 1):
        fused = AirData(errors, outputs, outputs, fusion=True, margin=2.0)
        fused.forces_at = (v, alpha, mode)
        fused.value("dynamic_pressure", r, energy, m)
        assert outputs._forces_memo is not None and outputs._forces_memo[0][3] == mode
        assert np.allclose(outputs.forces(v, r, alpha, mode), fresh.forces(v, r, alpha, mode),
                           rtol=1e-13, atol=0)
        assert np.allclose(outputs.atmosphere(r, energy), fresh.atmosphere(r, energy),
                           rtol=1e-13, atol=0)


def test_margins_are_k_sigma_of_the_estimates_bias(quick):
    from ssto_cli.guidance.airdata import AirData

    errors, outputs, model = _airdata_case(quick)
    r, m = model.earth_radius + 25_000.0, 120_000.0
    energy = float(model.specific_energy(1500.0, r))
    plain = AirData(errors, outputs, outputs, fusion=False, margin=2.0)
    for name in ("dynamic_pressure", "heating", "axial_load"):
        assert plain.held_fraction(name, r, energy, m) == pytest.approx(
            1.0 - 2.0 * errors.bias[name], rel=1e-12)
    fused = AirData(errors, outputs, outputs, fusion=True, margin=2.0)
    # the blend's bias is smaller than either source's: a smaller margin
    for name in ("dynamic_pressure", "heating"):
        f = fused.held_fraction(name, r, energy, m)
        assert plain.held_fraction(name, r, energy, m) < f < 1.0
    assert AirData(errors, outputs, outputs, fusion=True, margin=0.0).held_fraction(
        "heating", r, energy, m) == 1.0


def test_held_limits_and_estimates_read_again_are_those_computed(quick):
    from ssto_cli.guidance.airdata import AirData
    from ssto_cli.guidance.law import Guidance
    from ssto_cli.reduced.reduce import SlowManifold

    case, model, slow = quick
    g = dataclasses.replace(case.guidance, limit_margin=2.0, air_data_fusion=True)
    c = dataclasses.replace(case, guidance=g)
    law = Guidance(model, c, SlowManifold(slow, model), measurement_model=model)
    limits = {n: c.constraints.by_name(n).limit for n in ("dynamic_pressure", "axial_load",
                                                          "heating", "normal_load")}
    assert {n: law.held_limit(n) for n in limits} == limits  # before any update
    v, r, m = 1500.0, model.earth_radius + 25_000.0, 120_000.0
    law.decide(0.0, (v, 0.01, r, m))
    energy = float(model.specific_energy(v, r))
    fresh = AirData(law.airdata.errors, law.airdata.measured, law.airdata.outputs,
                    fusion=True, margin=2.0)
    fractions = fresh.held_fractions(r, energy, m)
    for name, f in zip(("dynamic_pressure", "axial_load", "heating"), fractions, strict=True):
        assert f < 1.0
        assert law.held_limit(name) == limits[name] * f
    assert law.held_limit("normal_load") == limits["normal_load"]  # no margin on it
    # an estimate asked again at the state (read from the memo) is the one computed there
    for name in ("dynamic_pressure", "heating"):
        assert law.airdata.value(name, r, energy, m) == fresh.value(name, r, energy, m)
        assert law.value(name, r, energy, m, 0) == fresh.value(name, r, energy, m)


def test_the_tracker_holds_the_measured_limit_below_it_by_the_margin(quick):
    case, model, slow = quick
    g = dataclasses.replace(case.guidance, limit_margin=2.0)
    held = 1.0 - 2.0 * case.dispersions.measurement["dynamic_pressure"].bias.std
    q_max = case.constraints.dynamic_pressure.limit
    settled = []
    for c in (case, dataclasses.replace(case, guidance=g)):
        a = mc.fly_nominal(_ctx(quick, c))[1]
        on_q = (a["controller"] == 1) & (a["time"] > 20.0)
        assert on_q.sum() > 10  # the quick case flies the q limit (to M 3.6 on the vehicle)
        settled.append(float(np.median(a["dynamic_pressure"][on_q])) / q_max)
    # on the q arc the flight holds the limit without the margin, and held * limit with it
    assert settled[0] == pytest.approx(1.0, abs=0.002)
    assert settled[1] == pytest.approx(held, abs=0.002)


@pytest.mark.parametrize("setting", ["air_data_fusion: true", "limit_margin: 2"])
def test_fusion_and_margin_need_measured_outputs_and_dispersions(tmp_path, setting):
    base = QUICK.read_text().replace("../vehicles/", str(CONFIGS / "vehicles") + "/")
    no_disp = base.split("\ndispersions:")[0]
    for text, field in ((no_disp.replace("measured_outputs: true",
                                         f"measured_outputs: true\n  {setting}"), "dispersions"),
                        (base.replace("measured_outputs: true",
                                      f"measured_outputs: false\n  {setting}"),
                         "measured_outputs")):
        path = tmp_path / "case.yaml"
        path.write_text(text)
        res = runner.invoke(app, ["montecarlo", str(path), "--runs", "2", "--out",
                                  str(tmp_path / "mc")])
        assert res.exit_code == 2, res.output
        assert f"guidance.{setting.split(':')[0]}" in res.output and field in res.output
