"""Each method's driver returns the result the CLI writes: a Python user gets the same file."""

from pathlib import Path

import h5py
import numpy as np
import pytest
from typer.testing import CliRunner

from ssto_cli.cli import app
from ssto_cli.io.cases import load_case
from ssto_cli.io.results import CaseRecord, write_result
from ssto_cli.results.quantities import FIGURES, MESH_HISTORY, QUANTITIES, series

ROOT = Path(__file__).resolve().parents[1]
SMALL = ROOT / "configs" / "small"
runner = CliRunner()

# what differs between two runs of the same case: when and how long (and whether the slow
# trajectory came from the cache), and the command line
RUN_FACTS = {"start_time", "wall_time_s", "command_line"}
SCALE_LINKS = {"DIMENSION_LIST", "REFERENCE_LIST"}  # HDF5 object references, per file
WALL_TIMES = {"flight_wall_time_s", "manifold_wall_time_s", "build_time_s", "solve_time_s",
              "verify_time_s"}
# whether the optimizer's check of its solution was read back (a second run of the same
# solution finds the first one's): a fact of the run, the check's figures being the same
READ_BACK = {"verification_reused"}


def _contents(path: Path) -> dict[str, object]:
    """Every dataset's value and every attribute of a result file, by HDF5 path."""
    out: dict[str, object] = {}

    def visit(name: str, item: object) -> None:
        timing = name.rsplit("/", 1)[-1] in WALL_TIMES | READ_BACK \
            or name == "mesh_history/wall_time"
        for key, value in item.attrs.items():
            if key in SCALE_LINKS:
                continue
            if not (name == "provenance" and key in RUN_FACTS) and not timing:
                out[f"{name}@{key}"] = value
        if isinstance(item, h5py.Dataset) and not timing:
            out[name] = item[()]

    with h5py.File(path) as f:
        for key, value in f.attrs.items():
            out[f"@{key}"] = value
        f.visititems(visit)
    return out


def assert_same_file(a: Path, b: Path) -> None:
    ca, cb = _contents(a), _contents(b)
    assert sorted(ca) == sorted(cb)
    for key, value in ca.items():
        other = cb[key]
        if isinstance(value, np.ndarray) and value.dtype.kind == "f":
            np.testing.assert_array_equal(value, other, err_msg=key)
        elif isinstance(value, float) and np.isnan(value):
            assert np.isnan(other), key
        else:
            assert value == other, key


def _cli(tmp_path: Path, *args: str) -> Path:
    out = tmp_path / "cli.h5"
    res = runner.invoke(app, [*args, "--out", str(out), "--quiet"])
    assert res.exit_code == 0, res.output
    return out


def _python(tmp_path: Path, result) -> Path:
    return write_result(tmp_path / "python.h5", result)


def test_reduce_from_python_writes_the_file_the_cli_writes(tmp_path):
    from ssto_cli.reduced.result import reduce_result

    case = SMALL / "quick.yaml"
    cli = _cli(tmp_path, "reduce", str(case), "--order", "1", "--steps", "30")
    loaded = load_case(case)
    result = reduce_result(loaded.case, order=1, steps=30, record=CaseRecord.from_loaded(loaded))
    assert_same_file(cli, _python(tmp_path, result))


def test_guide_from_python_writes_the_file_the_cli_writes(tmp_path):
    from ssto_cli.guidance.result import guide_result

    case = SMALL / "guide-quick.yaml"
    cli = _cli(tmp_path, "guide", str(case), "--steps", "40")
    loaded = load_case(case)
    result = guide_result(loaded.case, steps=40, record=CaseRecord.from_loaded(loaded))
    assert_same_file(cli, _python(tmp_path, result))


def test_the_comparison_sees_a_changed_figure(tmp_path):
    """The file comparison above fails when one figure differs (it guards something)."""
    from ssto_cli.reduced.result import reduce_result
    from ssto_cli.results.record import Scalar

    loaded = load_case(SMALL / "quick.yaml")
    result = reduce_result(loaded.case, order=0, steps=20, record=CaseRecord.from_loaded(loaded))
    a = write_result(tmp_path / "a.h5", result)
    fuel = result.summary["fuel_to_mach21_kg"]
    result.summary["fuel_to_mach21_kg"] = Scalar(fuel.value * (1 + 1e-12), fuel.units,
                                                 fuel.description)
    b = write_result(tmp_path / "b.h5", result)
    with pytest.raises(AssertionError):
        assert_same_file(a, b)


def test_every_array_and_figure_is_in_the_one_table():
    with pytest.raises(KeyError, match="no_such_array"):
        series({"no_such_array": np.zeros(2)})
    assert series({"active_heating": np.zeros(2)})["active_heating"].units == "1"
    for table in (QUANTITIES, FIGURES, MESH_HISTORY):
        for name, q in table.items():
            assert q.description and isinstance(q.units, str), name
