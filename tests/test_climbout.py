"""The climb-out law and the guided flight to orbit (``target.stop: orbit``)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

from ssto_cli.cli import app
from ssto_cli.guidance.climbout import CLIMBOUT_CONTROLLER, insertion
from ssto_cli.io.cases import load_case
from ssto_cli.io.results import read_result
from ssto_cli.model import orbit
from ssto_cli.model.atmosphere import standard_atmosphere
from ssto_cli.model.dynamics import AscentModel

CONFIGS = Path(__file__).resolve().parents[1] / "configs"
QUICK = CONFIGS / "small" / "orbit-quick.yaml"
NMI = 1852.0
runner = CliRunner()


@pytest.fixture(scope="module")
def orbit_flight(tmp_path_factory):
    out = tmp_path_factory.mktemp("orbit") / "quick.h5"
    res = runner.invoke(app, ["guide", str(QUICK), "--steps", "40", "--out", str(out),
                              "--quiet", "--plot", str(out.parent / "figures")])
    return res, out


def test_climbout_from_the_heating_arc_reaches_the_edge_on_the_transfer(orbit_flight):
    res, out = orbit_flight
    assert res.exit_code == 0, res.output
    r = read_result(out)
    assert r.success and r.status == "orbit"
    a = {k: s.values for k, s in r.arrays.items()}
    # it starts on the heating arc (the tracker's heating controller) and climbs out
    assert a["controller"][0] == 2
    assert a["controller"][-1] == CLIMBOUT_CONTROLLER
    assert a["heating"][0] == pytest.approx(r.summary["limit"]["heating"].value, rel=0.01)
    edge = load_case(QUICK).case.target.atmosphere_edge
    assert a["altitude"][-1] == pytest.approx(edge, abs=1.0)
    # the apogee at the edge is on the orbit, within the case's tolerance (1 n.mi.)
    err = r.summary["apogee_error_m"].value
    assert abs(err) < NMI
    ra = orbit.apogee_radius(a["speed"][-1], a["flight_path_angle"][-1],
                             a["altitude"][-1] + 6378137.0)
    assert ra - 6378137.0 == pytest.approx(r.summary["apogee_altitude_m"].value, abs=1.0)
    assert r.summary["apogee_altitude_m"].value == pytest.approx(100 * NMI, abs=NMI)
    # mass in orbit is Eq. (4) at the edge state
    m_orbit = float(orbit.mass_in_orbit(a["mass"][-1], a["speed"][-1],
                                        a["flight_path_angle"][-1], 6378137.0 + edge,
                                        6378137.0 + 100 * NMI, 450.0))
    assert r.summary["mass_in_orbit_kg"].value == pytest.approx(m_orbit, rel=1e-9)
    assert 0.0 < r.summary["insertion_delta_v_m_s"].value < 200.0
    # no limit over by more than 2 % in the climb-out
    over = {k: s.value for k, s in r.summary["climbout_max_overshoot"].items()}
    assert max(over.values()) < 0.02, over
    # the engines are cut before the edge and the vehicle coasts there
    climb = a["controller"] == CLIMBOUT_CONTROLLER
    assert a["throttle_airbreather"][climb][-1] == 0.0
    assert np.all(np.diff(a["mass"][climb]) <= 0.0)
    assert (out.parent / "figures" / "altitude_speed.png").is_file()


def test_show_json_has_the_contract_keys_of_a_flight_to_orbit(orbit_flight):
    _, out = orbit_flight
    res = runner.invoke(app, ["show", str(out), "--json"])
    assert res.exit_code == 0, res.output
    d = json.loads(res.stdout)
    assert d["kind"] == "guide" and d["success"] is True
    for key in ("mass_in_orbit_kg", "apogee_error_m", "perigee_altitude_m",
                "insertion_delta_v_m_s", "max_overshoot", "climbout_start_mach"):
        assert key in d, key
    assert abs(d["apogee_error_m"]) < NMI


def _fly_quick_variant(tmp_path: Path, name: str, section: str, **changes: object):
    """Fly the quick case with ``changes`` to one of its sections: (CLI result, result file)."""
    raw = yaml.safe_load(QUICK.read_text())
    raw["vehicle"]["file"] = str((QUICK.parent / raw["vehicle"]["file"]).resolve())
    target = raw["guidance"]["climbout"] if section == "climbout" else raw[section]
    target.update(changes)
    case = tmp_path / f"{name}.yaml"
    case.write_text(yaml.safe_dump(raw))
    out = tmp_path / f"{name}.h5"
    res = runner.invoke(app, ["guide", str(case), "--steps", "40", "--out", str(out),
                              "--quiet"])
    return res, out


def test_an_unreachable_orbit_ends_with_exit_1_and_a_written_result(tmp_path):
    res, out = _fly_quick_variant(tmp_path, "far", "target", orbit_altitude="3000 nmi")
    assert res.exit_code == 1, res.output
    assert out.is_file()
    r = read_result(out)
    assert not r.success
    assert "cannot be reached" in r.message
    assert r.summary["apogee_error_m"].value < -NMI


def test_predicted_handover_takes_the_climb_out_where_the_prediction_stops_growing(tmp_path):
    res, out = _fly_quick_variant(tmp_path, "predicted", "climbout", start="predicted",
                                  handover_interval="30 s")
    assert res.exit_code == 0, res.output
    r = read_result(out)
    assert r.success and abs(r.summary["apogee_error_m"].value) < NMI
    checks = [float(c.split(": ")[1].split()[0])
              for c in r.summary["climbout_handover_checks"].value.split("; ")]
    assert len(checks) >= 2
    # the hand-over is at the first check below the previous one, or at the slow end
    assert all(b >= a for a, b in zip(checks[:-2], checks[1:-1], strict=True))
    a = {k: s.values for k, s in r.arrays.items()}
    start = r.summary["climbout_start_mach"].value
    assert 23.0 <= start <= a["mach"][a["controller"] != CLIMBOUT_CONTROLLER].max() + 1e-6
    assert a["mach"][np.argmax(a["controller"] == CLIMBOUT_CONTROLLER) - 1] == pytest.approx(
        start, rel=1e-6)


def test_climbout_measures_the_air_of_a_vehicle_off_the_model(tmp_path):
    # 5 % thinner air than the guidance's model: predicting the coast on the model's drag
    # left the apogee 3.2 n.mi. high; the law measures the air and cuts short of the orbit
    res, out = _fly_quick_variant(tmp_path, "thin", "guidance", dispersion={"density": 0.95})
    assert res.exit_code == 0, res.output
    r = read_result(out)
    assert abs(r.summary["apogee_error_m"].value) < NMI / 2
    assert r.summary["climbout_measured_drag_scale"].value == pytest.approx(0.95, abs=0.005)


def test_insertion_figures_of_a_state_on_the_transfer():
    loaded = load_case(QUICK)
    case = loaded.case
    model = AscentModel(case.vehicle, standard_atmosphere())
    r_e = case.target.edge_radius
    r_leo = case.target.orbit_radius
    gamma = math.radians(1.0)
    v = float(orbit.insertion_speed(gamma, r_e, r_leo))  # Eq. (3): apogee at r_LEO
    fig = insertion(model, case, np.array([v, gamma, r_e, 50_000.0]))
    assert fig["apogee_error_m"] == pytest.approx(0.0, abs=1e-3)
    v_a = v * math.cos(gamma) * r_e / r_leo
    assert fig["insertion_delta_v_m_s"] == pytest.approx(math.sqrt(model.mu / r_leo) - v_a)
    assert fig["mass_in_orbit_kg"] == pytest.approx(
        50_000.0 * math.exp(-fig["insertion_delta_v_m_s"] / (model.g0 * 450.0)))
    assert fig["perigee_altitude_m"] < case.target.atmosphere_edge


def test_a_tracking_failure_after_the_predicted_handover_is_not_flown(monkeypatch):
    # start: predicted decides the hand-over from the states flown so far; a tracking that
    # fails (saturation, say) after the predicted mass in orbit began to fall is cut there,
    # as a successful one is; one that fails before the fall, or before the final Mach
    # number, still ends the flight
    import dataclasses
    import types

    import ssto_cli.guidance.climbout as co

    case = load_case(QUICK).case
    g = case.guidance
    case = dataclasses.replace(case, guidance=dataclasses.replace(
        g, climbout=dataclasses.replace(g.climbout, start="predicted")))
    samples = {"time": np.arange(6.0), "velocity": np.full(6, 7000.0), "radius": np.full(6, 7e6)}
    flown = types.SimpleNamespace(
        flight_condition=lambda v, r: types.SimpleNamespace(mach=case.target.final_mach + 1))
    monkeypatch.setattr(co, "predicted_handover",
                        lambda *a: (3, [(0.0, 50000.0), (1.0, 50100.0), (3.0, 50050.0)]))
    s, checks = co.handover_samples(case, None, flown, False, samples)
    assert s["time"].tolist() == [0.0, 1.0, 2.0, 3.0] and len(checks) == 3
    monkeypatch.setattr(co, "predicted_handover",
                        lambda *a: (5, [(0.0, 50000.0), (1.0, 50100.0), (3.0, 50150.0)]))
    assert co.handover_samples(case, None, flown, False, samples) is None
    assert co.handover_samples(case, None, flown, True, samples)[0]["time"].size == 6
    slow = types.SimpleNamespace(
        flight_condition=lambda v, r: types.SimpleNamespace(mach=case.target.final_mach - 1))
    assert co.handover_samples(case, None, slow, False, samples) is None


# A climb-out start of the orbit campaign on the default vehicle (run 12 of
# configs/montecarlo/paper-tracker-orbit.yaml, seed 0: the hand-over at M 22.0, t = 1018.6 s):
# V, gamma, r, m and the air-breathing mode.
RUN12_START = np.array([7416.0853766072905, 0.0024284289590890138, 6428697.164541921,
                        61363.79329479067])


@pytest.fixture(scope="module")
def default_vehicle():
    case = load_case(CONFIGS / "paper-tracker-orbit.yaml").case
    return case, AscentModel(case.vehicle, standard_atmosphere())


def test_a_climb_out_whose_cycle_times_round_is_not_cut_short(default_vehicle):
    # from t = 1018.6 s, (t + 1 s) - t is below 1 s at the sixth cycle: the law read that as
    # a cut set inside the cycle, cut the engines at 7,468 m/s and fell back into the
    # atmosphere (run 12 of the orbit campaign); the cut is where the apogee reaches the orbit
    from ssto_cli.guidance.climbout import climb_out

    case, model = default_vehicle
    r = climb_out(case, model, model, RUN12_START, 1018.6, 1)
    assert r.success and r.end == "orbit", r.message
    assert abs(r.figures["apogee_error_m"]) < NMI / 2
    assert r.cutoff_time_s > 1060.0
    assert r.figures["relights"] == 0.0


def test_a_vehicle_with_less_drag_than_measured_under_power_ends_below_the_orbit(
        default_vehicle):
    # 8 % less drag than the model (the campaign's 3-sigma): air data under power see the
    # model's density, so the predictor's drag is 8 % high; cutting on the measured drag
    # left the apogee 862 m high (which nothing can lower). The cut on the least drag
    # (15 % below the measured) and the vernier that tops up on the coast end it low-biased.
    from ssto_cli.guidance.climbout import climb_out
    from ssto_cli.model.case import Dispersion
    from ssto_cli.model.dispersion import dispersed_model

    case, model = default_vehicle
    flown = dispersed_model(model, Dispersion(drag=0.92))
    r = climb_out(case, model, flown, RUN12_START, 1000.0, 1)
    assert r.success, r.message
    assert -NMI / 2 < r.figures["apogee_error_m"] < 0.1 * NMI
    assert r.figures["measured_drag_scale"] == pytest.approx(0.92, abs=0.005)


def _climbout_axial_load(model, case, flown, r):
    from ssto_cli.guidance.simulate import flight_arrays

    a = flight_arrays(flown, r.samples, guidance_model=model)
    powered = np.asarray(r.samples["time"]) <= r.cutoff_time_s
    return np.asarray(a["axial_load"])[powered]


def test_the_climb_out_holds_the_measured_axial_load_of_a_vehicle_with_more_thrust(
        default_vehicle):
    # 3 % more thrust than the model (the rocket's 3-sigma): holding the rocket's throttle to
    # the limit on the model's forces, open loop, flew the vehicle 5.3 % over 1 g (and the
    # nominal one 0.78 %, the throttle set at the angle of attack before the rocket); closed on
    # the measured axial load it stays within the cycle's own drift of the limit
    from ssto_cli.guidance.climbout import climb_out
    from ssto_cli.model.case import Dispersion
    from ssto_cli.model.dispersion import dispersed_model

    case, model = default_vehicle
    flown = dispersed_model(model, Dispersion(thrust=1.03, lift=1.05))
    r = climb_out(case, model, flown, RUN12_START, 1000.0, 1)
    assert r.success, r.message
    a = _climbout_axial_load(model, case, flown, r)
    assert a.max() < 1.005
    assert np.max(r.samples["throttle_rocket"]) > 0.2  # the rocket flown, at the limit
    assert a.max() > 0.99


class _BiasedAccelerometer:
    """Sensors of a campaign whose axial-load reading is 1 % high; counts its updates."""

    def __init__(self) -> None:
        self.updates = 0

    def update(self, t, y) -> None:
        self.updates += 1

    def error(self, name: str) -> float:
        return 0.01 if name == "axial_load" else 0.0


def test_the_climb_out_reads_the_axial_load_through_the_campaign_sensors(default_vehicle):
    # the accelerometers read 1 % high: the flown load is held 1 % below the limit; the
    # sensors advance at the tracking's 10 Hz through the 1 Hz climb-out cycles
    from ssto_cli.guidance.climbout import climb_out

    case, model = default_vehicle
    sensors = _BiasedAccelerometer()
    r = climb_out(case, model, model, RUN12_START, 1000.0, 1, sensors)
    assert r.success, r.message
    a = _climbout_axial_load(model, case, model, r)
    assert 0.985 < a.max() < 0.995
    cycles = r.samples["time"].size - 1
    assert sensors.updates >= 10 * (cycles - 1)
