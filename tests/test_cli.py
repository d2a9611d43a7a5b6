"""The ``ssto`` command end to end: help, version, validate, show, exit codes and streams.

The contract is docs/cli.md: exit 0 success, 1 fell short (result written), 2 bad input (a
message naming file and field on stderr, no traceback, nothing written); tables and JSON on
stdout, logs on stderr; ``show --json`` prints exactly one JSON object.
"""

import json
import math
import os
import re
import subprocess
import sys
from datetime import UTC, datetime
from pathlib import Path
from typing import Annotated

import pytest
import typer
from typer.testing import CliRunner

from ssto_cli import __version__
from ssto_cli.cli import EXIT_INTERNAL_ERROR, app, default_output_path, main, write_result_and_exit
from ssto_cli.io.results import CaseRecord, Result, Scalar, Series, read_result, write_result
from ssto_cli.model import constants as c

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = ROOT / "configs"
BAD = Path(__file__).resolve().parent / "data" / "bad"

CONTRACT_KEYS = {"kind", "success", "message", "case", "wall_time_s"}
TRAJECTORY_KEYS = {"fuel_to_mach21_kg", "max_dynamic_pressure_pa", "max_heating_w_m2",
                   "max_axial_load_g", "max_normal_load_g"}

# fixture -> the field (or place) its message must name
BAD_FIELDS = {
    "bare_number": "constraints.heating.limit",
    "wrong_dimension": "constraints.dynamic_pressure.limit",
    "unknown_key": "constraints.heating.limt",
    "negative_limit": "constraints.axial_load.limit",
    "zero_limit": "constraints.dynamic_pressure.limit",
    "nan_limit": "constraints.heating.limit",
    "unmeetable_initial": "initial.dynamic_pressure",
    "missing_vehicle": "vehicle.file",
    "absurd_mesh": "numerics.mesh_nodes",
    "absurd_iterations": "numerics.max_iterations",
    "both_q_and_altitude": "initial:",
    "duplicate_key": "line 12",
    "missing_initial": "initial:",
    "bare_mach_unit": "initial.mach",
    "not_yaml": "line 9",
    "top_level_list": "top level",
    "empty": "empty",
}

runner = CliRunner()


def us76_altitude_for_q(q_pa: float, mach: float) -> float:
    """US 1976 11-20 km isothermal layer: q = 0.7 p M^2 (NOAA-S/T 76-1562 constants)."""
    r_air, r0 = 8.31432 / 0.0289644, 6_356_766.0
    p = 2.0 * q_pa / (1.4 * mach**2)
    h = 11_000.0 + r_air * 216.65 / c.G0 * math.log(22_632.06 / p)
    return r0 * h / (r0 - h)


def synthetic_result(success: bool = True) -> Result:
    n = 23
    mach = [3.0 + i for i in range(n)]  # 3 ... 25
    arrays = {
        "time": Series([10.0 * i for i in range(n)], "s", "time"),
        "mach": Series(mach, "1", "Mach number"),
        "mass": Series([127_000.0 - 3_000.0 * (m - 3.0) for m in mach], "kg", "mass"),
    }
    summary = {"fuel_to_mach21_kg": Scalar(54_000.0, "kg", "fuel to M 21"),
               "max_dynamic_pressure_pa": Scalar(95_760.5, "Pa", "largest q")}
    return Result(
        kind="optimize", success=success,
        message="converged [mesh 2 of 5]" if success else "IPOPT stopped at the iteration limit",
        arrays=arrays, summary=summary,
        case=CaseRecord(name="paper", sha256="0" * 64, yaml="name: paper\n",
                        path="configs/paper.yaml"),
    )


def snapshot(*dirs: Path) -> dict[Path, set[str]]:
    return {d: set(os.listdir(d)) for d in dirs}


@pytest.fixture
def workdir(tmp_path, monkeypatch):
    """Run in an empty directory, so that anything written shows up."""
    monkeypatch.chdir(tmp_path)
    return tmp_path


def test_help_teaches_commands_and_exit_codes():
    res = runner.invoke(app, ["--help"])
    assert res.exit_code == 0
    text = " ".join(res.stdout.split())
    assert "validate" in text and "show" in text and "optimize" in text
    assert "Exit codes: 0 success; 1" in text and "2 bad input" in text
    assert "configs/paper.yaml" in text
    assert runner.invoke(app, ["optimize", "--help"]).exit_code == 0
    assert runner.invoke(app, ["reduce", "--help"]).exit_code == 0
    assert runner.invoke(app, ["guide", "--help"]).exit_code == 0
    assert runner.invoke(app, ["compare", "--help"]).exit_code == 0
    assert runner.invoke(app, ["sweep", "--help"]).exit_code == 0


_TYPE_LEAK = re.compile(r"<(?:list\[|tuple\[|path\b|Path\b|file\b|int\b|float\b|text\b|"
                        r"str\b|bool\b|[a-z]+ range\b)")


def test_help_of_every_command_shows_metavars_not_python_types():
    import typer.main

    commands = typer.main.get_command(app).commands  # type: ignore[attr-defined]
    assert {"compare", "optimize", "sweep", "export", "montecarlo"} <= set(commands)
    for name, command in commands.items():
        res = runner.invoke(app, [name, "--help"], terminal_width=200)
        assert res.exit_code == 0, name
        text = res.stdout
        usage = next(line for line in text.splitlines() if line.startswith("Usage:"))
        assert "{" not in usage and "<" not in usage, (name, usage)
        assert not _TYPE_LEAK.search(text), (name, _TYPE_LEAK.search(text).group(0))
        ctx = command.context_class(command, info_name=name)
        for param in command.params:  # what Typer would print beside the parameter
            shown = param.display_type(ctx) if hasattr(param, "display_type") else None
            if shown and param.metavar:
                assert shown not in text, (name, param.name, shown)
    usage = runner.invoke(app, ["compare", "--help"]).stdout.splitlines()[0]
    assert usage.endswith("compare [OPTIONS] RESULT.h5..."), usage


def test_version_in_process():
    res = runner.invoke(app, ["--version"])
    assert res.exit_code == 0
    assert res.stdout.strip() == f"ssto-cli {__version__}"


def test_installed_console_script_version():
    script = Path(sys.executable).with_name("ssto")
    if not script.exists():
        pytest.skip("the package is not installed (pip install -e .)")
    out = subprocess.run([str(script), "--version"], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0
    assert out.stdout.strip() == f"ssto-cli {__version__}"
    assert out.stderr == ""


def test_real_process_bad_input_has_no_traceback(workdir):
    case = BAD / "bare_number.yaml"
    out = subprocess.run([sys.executable, "-m", "ssto_cli", "validate", str(case)],
                         capture_output=True, text=True, timeout=60, cwd=workdir)
    assert out.returncode == 2
    assert out.stdout == ""
    assert "Traceback" not in out.stderr
    assert f"{case}: constraints.heating.limit:" in out.stderr
    assert os.listdir(workdir) == []


def test_validate_paper_case_shows_initial_altitude(workdir):
    res = runner.invoke(app, ["validate", str(CONFIGS / "paper.yaml")], env={"COLUMNS": "120"})
    assert res.exit_code == 0, res.stderr
    row = next(line for line in res.stdout.splitlines() if "altitude" in line and " ft" in line)
    metres = float(re.search(r"([\d.]+) m\b", row).group(1))
    feet = float(re.search(r"([\d.]+) ft\b", row).group(1))
    expected = us76_altitude_for_q(2000 * c.PSF, 3.0)  # about 13.55 km
    assert metres == pytest.approx(expected, abs=5)
    assert feet == pytest.approx(expected / c.FT, abs=20)
    assert "2000 lbf/ft**2" in res.stdout and "400 BTU/ft**2/s" in res.stdout
    assert "valid case" in res.stderr
    assert os.listdir(workdir) == []


@pytest.mark.parametrize("argv", [["validate", "--quiet", str(CONFIGS / "paper-q.yaml")],
                                  ["validate", str(BAD / "bare_number.yaml")],
                                  ["schema"]])
def test_start_up_pause_of_the_garbage_collector_ends(argv):
    # main() pauses the collector for the start-up; a command that loads a case resumes it
    # once the case is loaded (or refused), one that loads none as its body starts
    import gc

    from ssto_cli import runtime

    assert gc.isenabled()
    frozen = gc.get_freeze_count()
    runtime.pause_collection()
    try:
        assert not gc.isenabled()
        res = runner.invoke(app, argv)
        assert res.exit_code in (0, 2), res.stderr
        assert gc.isenabled()
        assert gc.get_freeze_count() >= frozen
    finally:
        gc.unfreeze()
        gc.enable()
    runtime.resume_collection()  # not paused: nothing to do, nothing frozen
    assert gc.isenabled() and gc.get_freeze_count() == 0


def test_commands_that_load_a_case_are_the_ones_named():
    # the start-up's end is load_case_or_exit for exactly the commands of _LOADS_A_CASE
    import inspect

    from ssto_cli import cli

    loads = {cmd.name or cmd.callback.__name__ for cmd in app.registered_commands
             if "load_case_or_exit(" in inspect.getsource(cmd.callback)}
    assert loads == cli._LOADS_A_CASE


def test_validate_quiet_prints_nothing():
    res = runner.invoke(app, ["validate", "--quiet", str(CONFIGS / "paper-q.yaml")])
    assert res.exit_code == 0
    assert res.stdout == "" and res.stderr == ""


def test_every_bad_fixture_is_checked():
    assert {p.stem for p in BAD.glob("*.yaml")} == set(BAD_FIELDS)


@pytest.mark.parametrize("name", sorted(BAD_FIELDS))
def test_validate_bad_case_exits_2_naming_file_and_field(workdir, name):
    field = BAD_FIELDS[name]
    path = BAD / f"{name}.yaml"
    before = snapshot(workdir, BAD, CONFIGS)
    res = runner.invoke(app, ["validate", str(path)])
    assert res.exit_code == 2
    assert res.stdout == ""
    assert res.stderr.startswith("ssto: error: ")
    assert str(path) in res.stderr and field in res.stderr
    assert "expected" in res.stderr or "give exactly one" in res.stderr
    assert "Traceback" not in res.stderr + res.stdout
    assert not isinstance(res.exception, Exception) or isinstance(res.exception, SystemExit)
    assert snapshot(workdir, BAD, CONFIGS) == before


def test_validate_missing_file(workdir):
    res = runner.invoke(app, ["validate", "nope.yaml"])
    assert res.exit_code == 2
    assert "nope.yaml: no such file" in res.stderr
    assert os.listdir(workdir) == []


def test_show_missing_and_foreign_files(workdir):
    res = runner.invoke(app, ["show", "missing.h5"])
    assert res.exit_code == 2
    assert "missing.h5: no such file" in res.stderr and "Traceback" not in res.stderr
    Path("notes.h5").write_text("hello")
    res = runner.invoke(app, ["show", "notes.h5", "--json"])
    assert res.exit_code == 2 and res.stdout == ""
    assert "cannot be read as HDF5" in res.stderr


def test_show_table_and_json(workdir):
    path = write_result(workdir / "run.h5", synthetic_result())
    res = runner.invoke(app, ["show", str(path)], env={"COLUMNS": "120"})
    assert res.exit_code == 0
    assert "optimize" in res.stdout and "fuel_to_mach21_kg" in res.stdout
    assert "lbf (weight)" in res.stdout  # fuel also shown as the paper quotes it
    assert "converged [mesh 2 of 5]" in res.stdout  # messages are shown literally, not as markup
    res = runner.invoke(app, ["show", str(path), "--json"])
    assert res.exit_code == 0
    data = json.loads(res.stdout)  # exactly one JSON object, nothing else
    assert res.stdout.strip().startswith("{") and res.stdout.count("\n") == 1
    assert CONTRACT_KEYS | TRAJECTORY_KEYS <= data.keys()
    assert data["fuel_to_mach21_kg"] == pytest.approx(54_000.0)
    assert data["max_heating_w_m2"] is None  # not in the summary: null, key still present
    assert data["file"] == str(path)


# --- helpers for the run commands ---------------------------------------------------------
def run_app(result, runs_dir: Path) -> typer.Typer:
    demo = typer.Typer()

    @demo.command()
    def run(out: Annotated[Path | None, typer.Option("--out")] = None,
            quiet: Annotated[bool, typer.Option("--quiet")] = False) -> None:
        write_result_and_exit(result, out, case_name="paper", runs_dir=runs_dir, quiet=quiet)

    return demo


def test_quiet_still_says_where_a_file_it_named_went(tmp_path):
    runs = tmp_path / "runs"
    res = runner.invoke(run_app(synthetic_result(), runs), ["--quiet"])
    [written] = list(runs.iterdir())
    assert res.exit_code == 0 and f"wrote {written}" in res.stderr
    chosen = tmp_path / "chosen.h5"
    res = runner.invoke(run_app(synthetic_result(), runs), ["--quiet", "--out", str(chosen)])
    assert res.exit_code == 0 and chosen.exists() and res.stderr == ""


def test_default_output_path_never_reuses_a_name(tmp_path):
    now = datetime(2024, 5, 1, 12, 0, 0, tzinfo=UTC)
    first = default_output_path("optimize", "paper", tmp_path, now)
    assert first == tmp_path / "optimize-paper-20240501T120000Z.h5"
    first.write_text("earlier run")
    second = default_output_path("optimize", "paper", tmp_path, now)
    assert second == tmp_path / "optimize-paper-20240501T120000Z-2.h5"
    assert default_output_path("guide", "a b/c", tmp_path, now).name.startswith("guide-a_b_c-")


def test_success_writes_under_runs_and_exits_0(tmp_path):
    runs = tmp_path / "runs"
    res = runner.invoke(run_app(synthetic_result(), runs), [])
    assert res.exit_code == 0, res.stderr
    [written] = list(runs.iterdir())
    assert written.name.startswith("optimize-paper-") and written.suffix == ".h5"
    assert f"wrote {written}" in res.stderr and res.stdout == ""
    res = runner.invoke(run_app(synthetic_result(), runs), [])  # same second: a new name
    assert res.exit_code == 0
    assert len(list(runs.iterdir())) == 2


def test_failed_run_is_written_and_exits_1(tmp_path):
    out = tmp_path / "failed.h5"
    res = runner.invoke(run_app(synthetic_result(success=False), tmp_path), ["--out", str(out)])
    assert res.exit_code == 1
    assert "fell short: IPOPT stopped at the iteration limit" in res.stderr
    back = read_result(out)
    assert back.success is False and "iteration limit" in back.message


def test_out_in_missing_directory_exits_2_writing_nothing(tmp_path):
    out = tmp_path / "no-such-dir" / "run.h5"
    res = runner.invoke(run_app(synthetic_result(), tmp_path), ["--out", str(out)])
    assert res.exit_code == 2
    assert "does not exist" in res.stderr
    assert os.listdir(tmp_path) == []


def test_relative_paths_are_echoed_as_given(monkeypatch):
    monkeypatch.chdir(ROOT)
    rel = os.path.join("tests", "data", "bad", "zero_limit.yaml")
    res = runner.invoke(app, ["validate", rel])
    assert res.exit_code == 2
    assert res.stderr.startswith(
        f"ssto: error: {rel}: constraints.dynamic_pressure.limit: expected a positive pressure"
    )


def test_a_crash_is_not_mistaken_for_a_failed_run(monkeypatch, capsys):
    import ssto_cli.io.cases as cases

    def crash(path):
        raise RuntimeError("a bug")

    monkeypatch.setattr(cases, "load_case", crash)
    monkeypatch.setattr(sys, "argv", ["ssto", "validate", str(CONFIGS / "paper.yaml")])
    with pytest.raises(SystemExit) as exit_info:
        main()
    assert exit_info.value.code == EXIT_INTERNAL_ERROR == 3
    err = capsys.readouterr().err
    assert "Traceback" in err and "RuntimeError: a bug" in err and "internal error" in err
