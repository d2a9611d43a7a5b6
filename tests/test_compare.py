"""ssto compare: key figures of results with known differences, comparability, output forms."""

import csv
import io
import json
import math
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from ssto_cli.batch.compare import compare_rows, constraint_figures, time_to_mach
from ssto_cli.cli import app
from ssto_cli.io.results import (
    CaseRecord,
    Result,
    Scalar,
    Series,
    trajectory_key_figures,
    write_result,
)
from ssto_cli.model.constants import BTU_FT2_S, G0, LBF, PSF

ROOT = Path(__file__).resolve().parents[1]
QUICK = ROOT / "configs" / "small" / "quick.yaml"
Q_LIMIT = 2000.0 * PSF
HEAT_LIMIT = 400.0 * BTU_FT2_S

runner = CliRunner()


def case_record(text: str | None = None, path: Path = QUICK) -> CaseRecord:
    text = QUICK.read_text() if text is None else text
    return CaseRecord(name="quick", sha256="0" * 64, yaml=text, path=str(path))


def ascent(fuel_scale: float = 1.0, kind: str = "optimize", record: CaseRecord | None = None,
           mass_in_orbit: float | None = 55_000.0) -> Result:
    """Mach 3 -> 25 over 1100 s (1 s steps), M 21 at t = 900 s; known limits and overshoots.

    - fuel: 60 t x fuel_scale burned linearly in Mach from M 3 to M 21;
    - q at its limit for t <= 100 s, then half of it; one sample at 1.02 x the limit (t = 50 s);
    - axial load 0.995 g (inside the 1 % band) for 200 <= t <= 400 s, 0.985 g elsewhere;
    - heating at its limit for 700 <= t <= 900 s, and 1.5 x the limit after M 21 (not counted).
    """
    t = np.arange(0.0, 1101.0)
    mach = np.where(t <= 900.0, 3.0 + 18.0 * t / 900.0, 21.0 + 4.0 * (t - 900.0) / 200.0)
    fuel = 60_000.0 * fuel_scale
    mass = 127_000.0 - fuel * np.clip((mach - 3.0) / 18.0, 0.0, None)
    q = np.where(t <= 100.0, Q_LIMIT, 0.5 * Q_LIMIT)
    q[50] = 1.02 * Q_LIMIT
    axial = np.where((t >= 200.0) & (t <= 400.0), 0.995, 0.985)
    heating = np.where((t >= 700.0) & (t <= 900.0), HEAT_LIMIT, 0.3 * HEAT_LIMIT)
    heating[t > 900.0] = 1.5 * HEAT_LIMIT
    arrays = {
        "time": Series(t, "s"), "mach": Series(mach, "1"), "mass": Series(mass, "kg"),
        "speed": Series(300.0 * mach, "m/s"), "altitude": Series(13_000.0 + 2_000.0 * mach, "m"),
        "dynamic_pressure": Series(q, "Pa"), "axial_load": Series(axial, "g0"),
        "normal_load": Series(0.5 * np.ones_like(t), "g0"), "heating": Series(heating, "W/m**2"),
    }
    summary = dict(trajectory_key_figures(arrays, 21.0))
    if mass_in_orbit is not None:
        summary["mass_in_orbit_kg"] = Scalar(mass_in_orbit, "kg")
    return Result(kind, True, "synthetic", arrays, summary, record or case_record())


def test_time_to_mach_interpolates_the_first_crossing():
    a = {k: s.values for k, s in ascent().arrays.items()}
    assert time_to_mach(a, 21.0) == pytest.approx(900.0)
    assert time_to_mach(a, 12.0) == pytest.approx(450.0)
    assert math.isnan(time_to_mach(a, 30.0))


def test_constraint_figures_known_peaks_overshoots_and_time_on():
    a = {k: s.values for k, s in ascent().arrays.items()}
    limits = {"dynamic_pressure": Q_LIMIT, "axial_load": 1.0, "normal_load": None,
              "heating": HEAT_LIMIT}
    f = constraint_figures(a, limits, 21.0)
    assert f["max_dynamic_pressure"] == pytest.approx(1.02 * Q_LIMIT)
    assert f["dynamic_pressure_overshoot"] == pytest.approx(0.02)
    # on from 0 to 100 s: within one 1-s sample step (the trapezoid adds half a step)
    assert f["dynamic_pressure_time_on_s"] == pytest.approx(100.0, abs=1.0)
    # 0.995 g is inside the 1 % band, 0.985 g outside
    assert f["axial_load_time_on_s"] == pytest.approx(200.0, abs=1.0)
    assert f["axial_load_overshoot"] == 0.0
    # heating: 1.5 x the limit after M 21 does not count; on 700-900 s
    assert f["max_heating"] == pytest.approx(HEAT_LIMIT)
    assert f["heating_overshoot"] == pytest.approx(0.0, abs=1e-12)
    assert f["heating_time_on_s"] == pytest.approx(200.0, abs=1.0)
    # a disabled limit: peak only
    assert f["max_normal_load"] == pytest.approx(0.5)
    assert f["normal_load_limit"] is None and f["normal_load_time_on_s"] is None
    # a wider band takes in the 0.985 g samples too
    wide = constraint_figures(a, limits, 21.0, band=0.02)
    assert wide["axial_load_time_on_s"] == pytest.approx(900.0, abs=1.0)


def test_rows_fuel_difference_and_units(tmp_path):
    runs = compare_rows([(tmp_path / "a.h5", ascent()),
                         (tmp_path / "b.h5", ascent(1.02, kind="reduce", mass_in_orbit=None))])
    first, second = (r.row for r in runs)
    assert first["fuel_to_mach21_kg"] == pytest.approx(60_000.0)
    assert first["fuel_to_mach21_lbf"] == pytest.approx(60_000.0 * G0 / LBF)
    assert first["fuel_difference_pct"] == pytest.approx(0.0)
    assert second["fuel_difference_pct"] == pytest.approx(2.0)
    assert second["mass_in_orbit_kg"] is None and first["mass_in_orbit_kg"] == 55_000.0
    assert first["dynamic_pressure_limit"] == pytest.approx(Q_LIMIT)
    assert first["axial_load_limit"] == pytest.approx(1.0)
    assert first["comparable"] and second["comparable"]


def test_different_final_mach_or_vehicle_is_not_comparable(tmp_path):
    other_mach = QUICK.read_text().replace("final_mach: 21", "final_mach: 20")
    heavier = tmp_path / "heavier.yaml"
    vehicle = (ROOT / "configs" / "vehicles" / "winged-cone.yaml").read_text()
    heavier.write_text(vehicle.replace('dry_weight: "100000 lbf"', 'dry_weight: "110000 lbf"'))
    other_vehicle = QUICK.read_text().replace("file: ../vehicles/winged-cone.yaml",
                                              f"file: {heavier}")
    assert other_vehicle != QUICK.read_text() and vehicle != heavier.read_text()
    # the same vehicle copied elsewhere is the same vehicle
    same = tmp_path / "copy.yaml"
    same.write_text(vehicle)
    copied = QUICK.read_text().replace("file: ../vehicles/winged-cone.yaml", f"file: {same}")
    runs = compare_rows([
        (tmp_path / "a.h5", ascent()),
        (tmp_path / "b.h5", ascent(1.01, record=case_record(other_mach))),
        (tmp_path / "c.h5", ascent(1.01, record=case_record(other_vehicle, tmp_path / "c.yaml"))),
        (tmp_path / "d.h5", ascent(1.01, record=case_record(copied, tmp_path / "d.yaml"))),
    ])
    rows = [r.row for r in runs]
    assert not rows[1]["comparable"] and "final Mach number (20" in rows[1]["incomparable_reason"]
    assert rows[1]["fuel_difference_pct"] is None
    assert not rows[2]["comparable"] and "different vehicle" in rows[2]["incomparable_reason"]
    assert rows[3]["comparable"] and rows[3]["fuel_difference_pct"] == pytest.approx(1.0)


def test_vehicles_are_told_apart_by_the_recorded_digest_not_by_name(tmp_path):
    from ssto_cli.io.cases import load_case

    gone = QUICK.read_text().replace("file: ../vehicles/winged-cone.yaml",
                                     f"file: {tmp_path / 'gone' / 'winged-cone.yaml'}")
    recorded = CaseRecord.from_loaded(load_case(QUICK)).vehicle
    assert recorded.startswith("sha256:")

    def run(name, text, vehicle):
        record = CaseRecord("quick", "0" * 64, text, str(tmp_path / f"{name}.yaml"),
                            vehicle=vehicle)
        return tmp_path / f"{name}.h5", ascent(1.01, record=record)

    rows = [r.row for r in compare_rows([
        (tmp_path / "ref.h5", ascent()),
        run("moved", gone, recorded),  # its file is gone: the recorded digest still tells
        run("other", gone, "sha256:" + "1" * 64),  # a vehicle file of the same name, changed
        run("old", gone, ""),  # an older result: neither the digest nor the file is there
    ])]
    assert rows[1]["comparable"], rows[1]["incomparable_reason"]
    assert not rows[2]["comparable"] and "different vehicle" in rows[2]["incomparable_reason"]
    assert not rows[3]["comparable"]
    assert "cannot tell whether the vehicles are the same" in rows[3]["incomparable_reason"]


def write_pair(tmp_path):
    a, b = tmp_path / "a.h5", tmp_path / "b.h5"
    write_result(a, ascent())
    write_result(b, ascent(0.99, kind="reduce", mass_in_orbit=None))
    return a, b


def test_cli_json_is_one_object_with_rows(tmp_path):
    a, b = write_pair(tmp_path)
    res = runner.invoke(app, ["compare", str(a), str(b), "--json"])
    assert res.exit_code == 0, res.output
    doc = json.loads(res.stdout)
    assert list(doc) == ["rows", "units"]
    # the unit of every number is beside it: an overshoot is a fraction, never a percent
    assert doc["units"]["heating_overshoot"] == "1" and doc["units"]["max_heating"] == "W/m**2"
    assert doc["units"]["fuel_difference_pct"] == "%"
    numeric = {k for r in doc["rows"] for k, v in r.items()
               if isinstance(v, float | int) and not isinstance(v, bool)}
    assert numeric <= set(doc["units"]), numeric - set(doc["units"])
    assert [r["kind"] for r in doc["rows"]] == ["optimize", "reduce"]
    assert doc["rows"][1]["fuel_difference_pct"] == pytest.approx(-1.0)
    assert doc["rows"][1]["mass_in_orbit_kg"] is None


def test_cli_csv_and_table(tmp_path):
    a, b = write_pair(tmp_path)
    res = runner.invoke(app, ["compare", str(a), str(b), "--csv"])
    assert res.exit_code == 0
    rows = list(csv.DictReader(io.StringIO(res.stdout)))
    assert len(rows) == 2 and float(rows[1]["fuel_difference_pct [%]"]) == pytest.approx(-1.0)
    assert float(rows[1]["dynamic_pressure_overshoot [1]"]) < 0.05  # a fraction, not percent
    assert rows[1]["kind"] == "reduce" and "file" in rows[1]
    table = runner.invoke(app, ["compare", str(a), str(b)])
    assert table.exit_code == 0
    assert "fuel difference (%)" in table.stdout and "-1.00" in table.stdout
    assert "time on q (s)" in table.stdout
    assert runner.invoke(app, ["compare", str(a), "--json", "--csv"]).exit_code == 2
    missing = runner.invoke(app, ["compare", str(a), str(tmp_path / "none.h5")])
    assert missing.exit_code == 2 and "none.h5" in missing.stderr


def test_cli_warns_of_an_incomparable_result(tmp_path):
    a = tmp_path / "a.h5"
    b = tmp_path / "b.h5"
    write_result(a, ascent())
    text = QUICK.read_text().replace("final_mach: 21", "final_mach: 20")
    write_result(b, ascent(record=case_record(text)))
    res = runner.invoke(app, ["compare", str(a), str(b), "--json"])
    assert res.exit_code == 0
    assert "b.h5: not comparable" in res.stderr
    assert json.loads(res.stdout)["rows"][1]["comparable"] is False


def test_cli_plots_what_the_results_support(tmp_path):
    a, b = write_pair(tmp_path)
    figs = tmp_path / "figs"
    res = runner.invoke(app, ["compare", str(a), str(b), "--plot", str(figs), "--json"])
    assert res.exit_code == 0, res.output
    written = sorted(p.name for p in figs.glob("*.png"))
    assert written == ["fig2_altitude_speed.png", "fig3_reduced_full.png",
                       "fig6_constraints.png"]
    doc = json.loads(res.stdout)
    assert set(doc["figures"]["skipped"]) == {"fig4_dynamic_pressure", "fig5_slow_manifold"}
    assert "skipped fig5_slow_manifold" in res.stderr
    # a guided flight with slow-manifold series adds Figs. 4 and 5; no optimize, no Fig. 3
    g = ascent(kind="guide", mass_in_orbit=None)
    alt = g.arrays["altitude"].values
    g.arrays["slow_altitude"] = Series(alt + 100.0, "m")
    g.arrays["slow_flight_path_angle"] = Series(0.01 * np.ones_like(alt), "rad")
    g.arrays["flight_path_angle"] = Series(0.011 * np.ones_like(alt), "rad")
    write_result(tmp_path / "g.h5", g)
    figs2 = tmp_path / "figs2"
    res = runner.invoke(app, ["compare", str(tmp_path / "g.h5"), "--plot", str(figs2)])
    assert res.exit_code == 0, res.output
    assert sorted(p.name for p in figs2.glob("*.png")) == [
        "fig2_altitude_speed.png", "fig4_dynamic_pressure.png", "fig5_slow_manifold.png",
        "fig6_constraints.png"]
    assert "skipped fig3_reduced_full: needs a reduce and an optimize result" in res.stderr


def test_real_reduce_results_through_the_cli(tmp_path):
    """Two real `ssto reduce` runs of the quick case (orders 0 and 1): same vehicle and final
    Mach, fuel within 1 % of each other, on the 1 g limit for most of the ascent.

    The commands run in this process (CliRunner): the test is about the results and their
    comparison, not the process (tests/test_cli.py runs the real `ssto` process)."""
    files = []
    for order in ("0", "1"):
        out = tmp_path / f"r{order}.h5"
        run = runner.invoke(app, ["reduce", str(QUICK), "--order", order, "--steps", "40",
                                  "--out", str(out), "--quiet"])
        assert run.exit_code == 0, run.output
        files.append(str(out))
    res = runner.invoke(app, ["compare", *files, "--json"])
    assert res.exit_code == 0, res.output
    rows = json.loads(res.stdout)["rows"]
    assert [r["comparable"] for r in rows] == [True, True]
    assert abs(rows[1]["fuel_difference_pct"]) < 1.0
    for r in rows:
        assert r["axial_load_time_on_s"] > 0.4 * r["time_to_mach21_s"]
        assert r["dynamic_pressure_overshoot"] < 1e-3 and r["heating_overshoot"] < 1e-3


@pytest.mark.parametrize("fraction", [0.993, 0.997])
def test_the_comparison_and_the_optimizer_call_the_same_limit_active(fraction):
    """One definition of an active limit: the comparison's time on a limit, the optimizer's
    active flags and the slow control's choice agree on either side of 0.995 x the limit."""
    from types import SimpleNamespace

    from ssto_cli.batch.compare import constraint_figures
    from ssto_cli.reduced.slow import SlowControl, _with_active
    from ssto_cli.results.figures import active_flags

    limit = 50_000.0
    t = np.linspace(0.0, 10.0, 11)
    arrays = {"time": t, "mach": np.linspace(3.0, 5.0, 11),
              "dynamic_pressure": np.full(11, fraction * limit)}
    on = fraction >= 0.995
    figures = constraint_figures(arrays, {"dynamic_pressure": limit}, 21.0)
    assert figures["dynamic_pressure_time_on_s"] == pytest.approx(10.0 if on else 0.0)
    off = SimpleNamespace(enabled=False, limit=1.0)
    case = SimpleNamespace(constraints=SimpleNamespace(
        dynamic_pressure=SimpleNamespace(enabled=True, limit=limit), axial_load=off,
        normal_load=off, heating=off))
    assert bool(active_flags(arrays, case)["active_dynamic_pressure"].all()) is on
    sc = SlowControl(30e3, 0.0, 1.0, 0.0, 0, 1.0, "",
                     {"dynamic_pressure": fraction * limit, "heating": 0.0, "axial_load": 0.0,
                      "normal_load": 0.0})
    assert (_with_active(case.constraints, sc).active == "dynamic_pressure") is on


def test_the_table_says_why_a_result_burns_less_than_the_optimum():
    from types import SimpleNamespace

    from ssto_cli.report.batch_tables import _below_the_optimum

    def run(diff, over):
        row = {"fuel_difference_pct": diff, "dynamic_pressure_overshoot": over,
               "axial_load_overshoot": 0.0, "normal_load_overshoot": None,
               "heating_overshoot": 0.0}
        return SimpleNamespace(row=row, label="guide: tracker")

    note = _below_the_optimum(run(-0.02, 0.036))
    assert "0.02 % less" in note and "q 3.6 %" in note
    assert _below_the_optimum(run(0.5, 0.036)) == ""  # burns more: nothing to explain
    assert _below_the_optimum(run(-0.02, 0.0)) == ""  # within every limit: no such reason


def test_the_corridor_stays_above_sea_level():
    from ssto_cli.report.plots import corridor_lines

    speeds = np.linspace(300.0, 7000.0, 200)  # from well below the heating corridor's speeds
    lines = corridor_lines(Q_LIMIT, HEAT_LIMIT, speeds)
    for name, (_, h) in lines.items():
        drawn = h[np.isfinite(h)]
        assert drawn.size > 100, name
        assert drawn.min() >= 0.0, (name, drawn.min())  # once drawn to about -3 kft
    assert np.isnan(lines["Q"][1][0])  # so slow a heating limit of 400 BTU/ft^2/s needs rock
