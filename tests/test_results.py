"""Result files: round trip, layout readable by plain h5py, atomic writes, JSON summary."""

import json
import math
import os
import re
from datetime import UTC, datetime

import h5py
import numpy as np
import pytest

from ssto_cli.io import results as r
from ssto_cli.io.results import (
    CaseRecord,
    Result,
    ResultFileError,
    Scalar,
    Series,
    collect_provenance,
    read_result,
    summary_json,
    trajectory_key_figures,
    write_result,
)

CONTRACT_KEYS = {"kind", "success", "message", "case", "wall_time_s"}
TRAJECTORY_KEYS = {
    "fuel_to_mach21_kg",
    "max_dynamic_pressure_pa",
    "max_heating_w_m2",
    "max_axial_load_g",
    "max_normal_load_g",
}


def synthetic_result(success: bool = True) -> Result:
    """A trajectory with known key figures: Mach 3 -> 25 linearly, mass linear in Mach."""
    n = 45
    t = np.linspace(0.0, 880.0, n)
    mach = np.linspace(3.0, 25.0, n)
    mass = 127_000.0 - 3_000.0 * (mach - 3.0)  # 3 t per Mach number: 54 t to Mach 21
    q = 95_760.0 * np.ones(n)
    q[10] = 96_500.0
    axial = np.sin(t / 100.0)
    axial[5] = -1.2  # the largest magnitude is negative
    arrays = {
        "time": Series(t, "s", "time since the initial state"),
        "mach": Series(mach, "1", "Mach number"),
        "mass": Series(mass, "kg", "vehicle mass"),
        "dynamic_pressure": Series(q, "Pa", "dynamic pressure"),
        "heating": Series(np.linspace(1e5, 4.5e6, n), "W/m**2", "heating rate"),
        "axial_load": Series(axial, "g0", "axial load factor"),
        "normal_load": Series(0.5 * np.ones(n), "g0", "normal load factor"),
    }
    summary = dict(trajectory_key_figures(arrays, final_mach=21.0))
    summary["ipopt_iterations"] = Scalar(57, "1", "IPOPT iterations")
    summary["converged"] = Scalar(True, "", "mesh converged")
    summary["max_overshoot"] = {
        "dynamic_pressure": Scalar(0.0077, "1", "relative overshoot"),
        "heating": Scalar(0.0, "1", "relative overshoot"),
    }
    return Result(
        kind="optimize",
        success=success,
        message="converged" if success else "IPOPT stopped at the iteration limit",
        status="Solve_Succeeded" if success else "Maximum_Iterations_Exceeded",
        arrays=arrays,
        summary=summary,
        case=CaseRecord(name="paper", sha256="ab" * 32, yaml="name: paper\n# ü\n",
                        path="configs/paper.yaml"),
        provenance=collect_provenance(datetime(2024, 5, 1, 12, 0, tzinfo=UTC), 12.5,
                                      ["ssto", "optimize", "configs/paper.yaml"],
                                      {"ipopt.tol": 1e-8}),
        groups={"simulation": {"time": Series(t[:5], "s", "re-integration time")}},
    )


def test_key_figures_from_a_known_trajectory():
    figures = synthetic_result().summary
    assert figures["fuel_to_mach21_kg"].value == pytest.approx(3_000.0 * 18.0)
    assert figures["max_dynamic_pressure_pa"].value == pytest.approx(96_500.0)
    assert figures["max_heating_w_m2"].value == pytest.approx(4.5e6)
    assert figures["max_axial_load_g"].value == pytest.approx(1.2)  # |a|, Eq. (6a) limit
    assert figures["max_normal_load_g"].value == pytest.approx(0.5)


def test_fuel_is_nan_when_final_mach_never_reached():
    arrays = {"mach": Series([3.0, 10.0], "1"), "mass": Series([1.0, 0.5], "kg")}
    assert math.isnan(trajectory_key_figures(arrays, 21.0)["fuel_to_mach21_kg"].value)


def test_round_trip(tmp_path):
    original = synthetic_result()
    path = write_result(tmp_path / "run.h5", original)
    back = read_result(path)
    assert (back.kind, back.success, back.message, back.status) == (
        original.kind, original.success, original.message, original.status)
    assert back.case == original.case
    assert back.provenance == original.provenance
    assert back.arrays.keys() == original.arrays.keys()
    for name, series in original.arrays.items():
        np.testing.assert_array_equal(back.arrays[name].values, series.values)
        assert back.arrays[name].units == series.units
        assert back.arrays[name].description == series.description
    assert back.summary == original.summary
    assert isinstance(back.summary["ipopt_iterations"].value, int)
    assert back.summary["converged"].value is True
    np.testing.assert_array_equal(back.groups["simulation"]["time"].values,
                                  original.groups["simulation"]["time"].values)


def test_plain_h5py_reads_every_dataset_and_attribute(tmp_path):
    original = synthetic_result()
    path = write_result(tmp_path / "run.h5", original)
    with h5py.File(path, "r") as f:
        assert f.attrs["kind"] == "optimize"
        assert bool(f.attrs["success"]) is True
        assert f.attrs["message"] == "converged"
        assert int(f.attrs["format_version"]) == r.FORMAT_VERSION
        assert f["case"].attrs["yaml"] == original.case.yaml
        assert f["case"].attrs["sha256"] == original.case.sha256
        prov = f["provenance"].attrs
        for key in ("package_version", "python", "numpy", "scipy", "casadi", "ipopt", "h5py",
                    "platform", "command_line", "start_time", "wall_time_s"):
            assert key in prov, key
        assert prov["start_time"] == "2024-05-01T12:00:00+00:00"
        assert prov["command_line"] == "ssto optimize configs/paper.yaml"
        assert float(prov["wall_time_s"]) == 12.5
        assert prov["ipopt.tol"] == "1e-08"
        assert re.fullmatch(r"\d+\.\d+\.\d+", prov["ipopt"]), prov["ipopt"]
        datasets = []
        f.visititems(lambda name, obj: datasets.append((name, obj))
                     if isinstance(obj, h5py.Dataset) else None)
        # 7 trajectory arrays, 6 key figures + 2 more scalars, 2 overshoots, 1 re-simulation
        assert len(datasets) == len(original.arrays) + 6 + 2 + 2 + 1
        for name, ds in datasets:
            assert "units" in ds.attrs and "description" in ds.attrs, name
            ds[()]  # readable
        assert f["trajectory/mach"].dtype == np.float64
        assert f["trajectory/mach"].attrs["units"] == "1"
        assert f["summary/fuel_to_mach21_kg"].attrs["units"] == "kg"
        assert float(f["summary/fuel_to_mach21_kg"][()]) == pytest.approx(54_000.0)
        assert float(f["summary/max_overshoot/dynamic_pressure"][()]) == pytest.approx(0.0077)


def test_interrupted_write_leaves_nothing(tmp_path, monkeypatch):
    def boom(h5, result):
        h5.create_group("trajectory").create_dataset("time", data=[0.0])
        raise KeyboardInterrupt  # as if the user pressed Ctrl-C midway

    monkeypatch.setattr(r, "_write_trajectory", boom)
    with pytest.raises(KeyboardInterrupt):
        write_result(tmp_path / "run.h5", synthetic_result())
    assert os.listdir(tmp_path) == []


def test_failed_replace_keeps_earlier_file(tmp_path, monkeypatch):
    path = write_result(tmp_path / "run.h5", synthetic_result())
    before = path.read_bytes()
    monkeypatch.setattr(r, "_write_summary", lambda h5, result: 1 / 0)
    with pytest.raises(ZeroDivisionError):
        write_result(path, synthetic_result(success=False))
    assert path.read_bytes() == before
    assert os.listdir(tmp_path) == ["run.h5"]


def test_no_overwrite_refuses_existing_file(tmp_path):
    path = write_result(tmp_path / "run.h5", synthetic_result())
    before = path.read_bytes()
    with pytest.raises(FileExistsError):
        write_result(path, synthetic_result(success=False), overwrite=False)
    assert path.read_bytes() == before
    assert os.listdir(tmp_path) == ["run.h5"]
    fresh = write_result(tmp_path / "other.h5", synthetic_result(), overwrite=False)
    assert read_result(fresh).success


def test_inconsistent_result_is_refused_before_any_file(tmp_path):
    bad = Result(kind="guide", success=True, message="",
                 arrays={"time": Series([0.0, 1.0], "s"), "mach": Series([3.0], "1")})
    with pytest.raises(ValueError, match="differ in length"):
        write_result(tmp_path / "run.h5", bad)
    assert os.listdir(tmp_path) == []


def test_summary_json_has_contract_keys_and_is_strict_json(tmp_path):
    result = synthetic_result()
    result.summary["fuel_to_mach21_kg"] = Scalar(math.nan, "kg")
    path = write_result(tmp_path / "run.h5", result)
    data = summary_json(read_result(path), path)
    assert CONTRACT_KEYS | TRAJECTORY_KEYS <= data.keys()
    assert data["fuel_to_mach21_kg"] is None  # NaN is not JSON
    assert data["case"] == {"name": "paper", "sha256": "ab" * 32, "path": "configs/paper.yaml",
                            "digest": ""}
    assert data["wall_time_s"] == 12.5
    assert data["ipopt_iterations"] == 57
    assert data["max_overshoot"] == {"dynamic_pressure": 0.0077, "heating": 0.0}
    assert json.loads(json.dumps(data, allow_nan=False)) == data


def test_summary_json_without_trajectory_has_only_general_keys():
    data = summary_json(Result(kind="reduce", success=False, message="no slow solution"))
    assert CONTRACT_KEYS <= data.keys()
    assert not TRAJECTORY_KEYS & data.keys()
    assert data["success"] is False


def test_reading_non_results(tmp_path):
    with pytest.raises(ResultFileError, match="no such file"):
        read_result(tmp_path / "missing.h5")
    text = tmp_path / "text.h5"
    text.write_text("not hdf5")
    with pytest.raises(ResultFileError, match="cannot be read as HDF5"):
        read_result(text)
    foreign = tmp_path / "foreign.h5"
    with h5py.File(foreign, "w") as f:
        f["x"] = [1.0]
    with pytest.raises(ResultFileError, match="not an ssto result file"):
        read_result(foreign)


def test_ipopt_version_is_the_loaded_library():
    import casadi

    version = r.ipopt_version()
    assert re.fullmatch(r"\d+\.\d+\.\d+", version), version
    features = casadi.CasadiMeta.feature_list()
    if "BUILD_IPOPT_VERSION=" in features:
        built = features.split("BUILD_IPOPT_VERSION=", 1)[1].split(")")[0]
        assert built.startswith(version)


def test_time_is_the_dimension_scale_of_the_trajectory(tmp_path):
    """netCDF readers (xarray, h5netcdf) take a dimension scale for the axis: time, not
    phony_dim_0; each array carries CF units and long_name."""
    path = write_result(tmp_path / "run.h5", synthetic_result())
    with h5py.File(path) as f:
        traj = f["trajectory"]
        assert traj["time"].is_scale
        for name, ds in traj.items():
            if name != "time":
                assert ds.dims[0][0] == traj["time"], name
            assert ds.attrs["long_name"] and "units" in ds.attrs
    back = read_result(path)  # and the file still reads back the same
    assert set(back.arrays) == set(synthetic_result().arrays)


def _write_format_1(path):
    """A result file as format 1 wrote it: the speed V stored as ``trajectory/velocity``."""
    original = synthetic_result()
    v = np.linspace(900.0, 6200.0, original.arrays["time"].values.size)
    original.arrays["speed"] = Series(v, "m/s", "speed V")
    write_result(path, original)
    with h5py.File(path, "r+") as f:
        f.move("trajectory/speed", "trajectory/velocity")
        f.attrs["format_version"] = np.int64(1)
    return v


def test_a_format_1_file_reads_its_velocity_as_speed(tmp_path):
    path = tmp_path / "old.h5"
    v = _write_format_1(path)
    with h5py.File(path, "r") as f:
        assert "velocity" in f["trajectory"] and "speed" not in f["trajectory"]
    back = read_result(path)
    assert "velocity" not in back.arrays
    np.testing.assert_array_equal(back.arrays["speed"].values, v)
    assert back.arrays["speed"].units == "m/s"
    assert list(back.arrays)[-1] == "speed"  # the file's order kept


def test_a_current_file_keeps_an_array_named_velocity(tmp_path):
    original = synthetic_result()
    original.arrays["velocity"] = Series(np.ones(original.arrays["time"].values.size), "m/s")
    back = read_result(write_result(tmp_path / "new.h5", original))
    assert "velocity" in back.arrays and "speed" not in back.arrays


def test_show_json_gives_the_units_of_every_figure_beside_it():
    out = summary_json(synthetic_result())
    units = out["units"]
    assert units["max_overshoot"] == {"dynamic_pressure": "1", "heating": "1"}
    assert out["max_overshoot"]["dynamic_pressure"] == pytest.approx(0.0077)  # a fraction
    assert units["fuel_to_mach21_kg"] == "kg" and units["wall_time_s"] == "s"
    for key, value in out.items():
        if isinstance(value, float) and key not in ("format_version",):
            assert key in units, key
        if isinstance(value, dict) and key in units and key not in ("case", "inputs", "units"):
            assert set(value) == set(units[key]), key
