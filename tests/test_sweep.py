"""ssto sweep: expansion and checks of sweep files, case digests, the runner, and small sweeps
of `ssto reduce` through the real CLI (a failing case, an interrupted sweep, a Dask cluster)."""

import csv
import json
import os
import signal
import subprocess
import sys
import time
from concurrent.futures import Future
from pathlib import Path

import h5py
import numpy as np
import pytest
import yaml
from pydantic import ValidationError
from typer.testing import CliRunner

from ssto_cli.batch.sweep import (
    PYTHON,
    CaseOutcome,
    CaseTask,
    SweepRange,
    load_sweep,
    run_case,
    run_sweep,
    summary_table,
)
from ssto_cli.cli import app
from ssto_cli.io.cases import CaseError, load_case
from ssto_cli.io.results import CaseRecord, Result, Scalar, Series, Stopwatch, write_result
from ssto_cli.model.constants import PSF
from ssto_cli.optimal.optimize import warm_start_guesses

ROOT = Path(__file__).resolve().parents[1]
QUICK = ROOT / "configs" / "small" / "quick.yaml"
runner = CliRunner()


def sweep_file(tmp_path: Path, body: str, name: str = "s.yaml") -> Path:
    path = tmp_path / name
    path.write_text(f"base: {QUICK}\n" + body)
    return path


# --- ranges and expansion -------------------------------------------------------------------
def expand(spec):
    return SweepRange.model_validate(spec).values()


def test_range_with_units_steps_and_step():
    assert expand({"from": "1500 lbf/ft**2", "to": "2500 lbf/ft**2", "steps": 3}) \
        == ["1500 lbf/ft**2", "2000 lbf/ft**2", "2500 lbf/ft**2"]
    # the end and the step in another unit of the same dimension, values in the unit of from
    values = expand({"from": "300 BTU/ft**2/s", "to": "5678.3 kW/m**2", "step": "100 BTU/ft**2/s"})
    assert values == ["300 BTU/ft**2/s", "400 BTU/ft**2/s", "500 BTU/ft**2/s"]
    assert expand({"from": 20, "to": 40, "step": 10}) == [20, 30, 40]
    assert expand({"from": 0.5, "to": 1.0, "steps": 3}) == [0.5, 0.75, 1.0]
    assert expand({"from": 7, "to": 9, "steps": 1}) == [7]
    # whole numbers only where every value is one: steps between whole numbers are kept
    assert [type(v) for v in expand({"from": 20, "to": 40, "steps": 3})] == [int] * 3
    assert expand({"from": 0, "to": 1, "steps": 3}) == [0.0, 0.5, 1.0]
    assert expand({"from": 20, "to": 21, "steps": 4}) == [20.0, 20.3333333333, 20.6666666667, 21.0]
    with pytest.raises(ValidationError, match=r"(?s)\nto\n.*dimension"):
        expand({"from": "300 BTU/ft**2/s", "to": "3 m", "steps": 2})
    with pytest.raises(ValidationError, match=r"\nsteps\n"):
        expand({"from": 1, "to": 2, "steps": 0})
    with pytest.raises(ValidationError, match="one of steps"):
        expand({"from": 1, "to": 2})


def test_range_errors_name_the_field_in_the_sweep_file(tmp_path):
    path = sweep_file(tmp_path, "command: reduce\nparameters:\n  constraints.heating.limit: "
                      "{from: '300 BTU/ft**2/s', to: '3 m', steps: 2}\n")
    with pytest.raises(CaseError, match=r"parameters\.constraints\.heating\.limit\.to: .*dim"):
        load_sweep(path)


def test_product_in_snake_order_with_a_tie(tmp_path):
    path = sweep_file(tmp_path, """command: reduce
parameters:
  constraints.dynamic_pressure.limit: ["1800 lbf/ft**2", "2000 lbf/ft**2"]
  constraints.heating.limit: {from: "300 BTU/ft**2/s", to: "500 BTU/ft**2/s", steps: 3}
tie:
  initial.dynamic_pressure: constraints.dynamic_pressure.limit
""")
    sweep = load_sweep(path)
    assert len(sweep.cases) == 6
    # snake order: neighbours in the list are neighbours in the grid
    assert [c.grid for c in sweep.cases] == [(0, 0), (0, 1), (0, 2), (1, 2), (1, 1), (1, 0)]
    last = sweep.cases[-1]
    assert last.data["initial"]["dynamic_pressure"] == "2000 lbf/ft**2"
    assert last.parameters["initial.dynamic_pressure"] == "2000 lbf/ft**2"
    assert last.data["constraints"]["heating"]["limit"] == "300 BTU/ft**2/s"
    assert Path(last.data["vehicle"]["file"]).is_absolute()
    assert len({c.digest for c in sweep.cases}) == 6


def test_zip_pairs_values(tmp_path):
    path = sweep_file(tmp_path, """command: reduce
combine: zip
parameters:
  constraints.dynamic_pressure.limit: ["1800 lbf/ft**2", "2000 lbf/ft**2"]
  initial.dynamic_pressure: ["1800 lbf/ft**2", "2000 lbf/ft**2"]
""")
    cases = load_sweep(path).cases
    assert [c.parameters["initial.dynamic_pressure"] for c in cases] == [
        "1800 lbf/ft**2", "2000 lbf/ft**2"]


def test_digest_is_of_the_resolved_case_not_of_paths_or_spelling(tmp_path):
    a = sweep_file(tmp_path, """command: reduce
parameters:
  constraints.axial_load.limit: ["1 g0", "1.5 g0"]
""", "a.yaml")
    other = tmp_path / "elsewhere"
    other.mkdir()
    b = sweep_file(other, """name: renamed
command: reduce
parameters:
  constraints.axial_load.limit: ["9.80665 m/s**2"]
""", "b.yaml")
    first, same = load_sweep(a).cases[0], load_sweep(b).cases[0]
    assert first.digest == same.digest
    # another command or option is another case
    c = sweep_file(tmp_path, """command: reduce
options: ["--order", "1"]
parameters:
  constraints.axial_load.limit: ["1 g0"]
""", "c.yaml")
    assert load_sweep(c).cases[0].digest != first.digest


@pytest.mark.parametrize(("body", "field", "says"), [
    ("command: reduce\nparameters:\n  constraints.dynamic_pressure.limt: ['1 Pa']\n",
     "parameters.constraints.dynamic_pressure.limt", "unknown path"),
    ("command: reduce\nparameters:\n  constraints.heating.limit: []\n",
     "parameters.constraints.heating.limit", "empty"),
    ("command: reduce\ncombine: zip\nparameters:\n  constraints.heating.limit: ['300 BTU/ft**2/s',"
     " '400 BTU/ft**2/s']\n  constraints.axial_load.limit: ['1 g0']\n",
     "parameters", "one length"),
    ("command: reduce\nparameters:\n  constraints.heating.limit: ['400 BTU/ft**2/s', "
     "'-5 BTU/ft**2/s']\n", "case 2 (constraints.heating.limit=-5 BTU/ft**2/s): "
     "constraints.heating.limit", "positive"),
    ("command: reduce\nparameters:\n  constraints.heating: ['1 Pa']\n",
     "parameters.constraints.heating", "section"),
    # a union's tag is no field (it once read as the section before it)
    ("command: reduce\nparameters:\n  initial.vehicle-file: ['1 Pa']\n",
     "parameters.initial.vehicle-file", "unknown path: no field 'vehicle-file' in initial"),
    ("command: launch\nparameters:\n  constraints.heating.limit: ['400 BTU/ft**2/s']\n",
     "command", "expected 'optimize', 'reduce' or 'guide'"),
    ("command: reduce\noptions: ['--order', '7']\nparameters:\n  target.final_mach: [21]\n",
     "options", "does not accept"),
    ("command: reduce\noptions: ['--out', 'x.h5']\nparameters:\n  target.final_mach: [21]\n",
     "options", "set by the sweep"),
    ("command: reduce\nparameters:\n  target.final_mach: [21]\ntie:\n  target.final_mach: "
     "initial.mach\n", "tie.target.final_mach", "also swept"),
    ("command: reduce\nparmeters: {}\n", "parmeters", "unknown key"),
])
def test_bad_sweep_files_exit_2_before_anything_runs(tmp_path, body, field, says):
    path = sweep_file(tmp_path, body)
    out = tmp_path / "sweep-out"
    res = runner.invoke(app, ["sweep", str(path), "--out", str(out)])
    assert res.exit_code == 2, res.output
    assert f"ssto: error: {path}: {field}: " in res.stderr
    assert says in res.stderr
    assert not out.exists()
    assert "Traceback" not in res.stderr


def test_sweep_file_problems_name_the_field_and_quote_what_is_written(tmp_path):
    # a range end of the wrong type is quoted as written (not the from value)
    path = sweep_file(tmp_path, "command: reduce\nparameters:\n  target.final_mach: "
                      "{from: 1, to: true, steps: 2}\n")
    with pytest.raises(CaseError, match=r"target\.final_mach\.to: expected a number.*got True"):
        load_sweep(path)
    path = sweep_file(tmp_path, "command: reduce\nparameters: {}\n")
    with pytest.raises(CaseError, match="parameters: the mapping is empty"):
        load_sweep(path)
    # a name that does not match its pattern says what a name may be, not the pattern
    path = sweep_file(tmp_path, "name: 'bad name!'\ncommand: reduce\nparameters:\n"
                      "  target.final_mach: [21]\n")
    with pytest.raises(CaseError) as info:
        load_sweep(path)
    assert info.value.problems == [("name", "expected a name of at most 41 letters, digits, "
                                            "'.', '_' or '-', starting with a letter or digit; "
                                            "got 'bad name!'")]
    # an option that is no word nor number: one problem, at the item
    path = sweep_file(tmp_path, "command: reduce\noptions: [[1]]\nparameters:\n"
                      "  target.final_mach: [21]\n")
    with pytest.raises(CaseError) as info:
        load_sweep(path)
    assert info.value.problems == [("options[0]", "expected text; got [1]")]
    path.write_text(path.read_text().replace("[[1]]", "['--steps', 40]"))
    assert load_sweep(path).options == ("--steps", "40")
    # the options and the ties are reported together
    path = sweep_file(tmp_path, "command: reduce\noptions: ['--plot', 'x']\nparameters:\n"
                      "  target.final_mach: [21]\ntie:\n  initial.mach: guidance.nothing\n"
                      "  constraints.heating.limit: initial.mach\n")
    with pytest.raises(CaseError) as info:
        load_sweep(path)
    assert [f for f, _ in info.value.problems] == ["tie.initial.mach"]  # an unknown path first
    path.write_text(path.read_text().replace("guidance.nothing", "numerics.mesh_nodes"))
    with pytest.raises(CaseError) as info:
        load_sweep(path)
    assert info.value.problems == [
        ("options", "--plot is set by the sweep itself; expected only the command's other "
                    "options"),
        ("tie.constraints.heating.limit", "its source initial.mach is itself tied; expected a "
                                          "parameter or a field of the base case")]


def test_schema_sweep_prints_the_sweep_files_json_schema():
    res = runner.invoke(app, ["schema", "--sweep"])
    assert res.exit_code == 0, res.output
    schema = json.loads(res.stdout)
    assert schema["$schema"].endswith("2020-12/schema") and schema["title"] == "ssto-cli sweep file"
    assert schema["required"] == ["base", "command", "parameters"]
    one_of = schema["properties"]["parameters"]["additionalProperties"]["oneOf"]
    assert {"items": {}, "minItems": 1, "type": "array"} in one_of
    for sweep in (ROOT / "configs" / "sweeps").glob("*.yaml"):  # every key the schema's
        assert set(yaml.safe_load(sweep.read_text())) <= set(schema["properties"]), sweep


# --- the runner -----------------------------------------------------------------------------
@pytest.mark.parametrize(("code", "status"), [
    ("raise SystemExit(0)", "ok"), ("raise SystemExit(1)", "failed"),
    ("raise SystemExit(2)", "bad-input"), ("raise SystemExit(3)", "crashed"),
    ("import os, signal; os.kill(os.getpid(), signal.SIGKILL)", "crashed"),
])
def test_run_case_maps_exit_codes_and_signals(tmp_path, code, status):
    # the interpreter placeholder becomes this process's Python where the case runs
    task = CaseTask("c", (PYTHON, "-c", f"print('last words'); {code}"),
                    str(tmp_path / "c.log"), str(tmp_path / "c.h5"))
    outcome = run_case(task)
    assert outcome.status == status
    assert "last words" in (tmp_path / "c.log").read_text()
    if "SIGKILL" in code:
        assert outcome.exit_code == -signal.SIGKILL and "signal 9" in outcome.tail


def fake_optimize_result(success: bool, case_file: str | None = None) -> Result:
    """A result as a run of ``case_file`` writes it (its digests), with made-up figures."""
    t = np.linspace(0.0, 100.0, 11)
    arrays = {"time": Series(t, "s"), "mach": Series(np.linspace(3, 22, 11), "1"),
              "mass": Series(np.linspace(1e5, 5e4, 11), "kg")}
    record = (CaseRecord("x", "0" * 64, "name: x\n") if case_file is None
              else CaseRecord.from_loaded(load_case(case_file)))
    return Result("optimize", success, "fake", arrays,
                  {"ipopt_iterations": Scalar(10, "1"), "fuel_to_mach21_kg": Scalar(1.0, "kg")},
                  record, Stopwatch().provenance())


class FakePool:
    """Runs nothing: writes a result for each task; the warm starts of chosen cases fail."""

    slots = 1
    description = "fake"

    def __init__(self, fail_warm_ids: set[str]):
        self.fail_warm_ids, self.tasks = fail_warm_ids, []

    def submit(self, task):
        self.tasks.append(task)
        ok = not ("--warm-start" in task.argv and task.case_id in self.fail_warm_ids)
        write_result(task.result, fake_optimize_result(ok, task.argv[4]))
        fut = Future()
        fut.set_result(CaseOutcome(task.case_id, "ok" if ok else "failed", 0 if ok else 1, 0.1,
                                   task.warm_start))
        return fut

    def wait_any(self, futures):
        return set(futures)

    def cancel(self, futures):
        pass

    def close(self):
        pass


def test_continuation_warm_starts_from_the_nearest_solved_case_and_retries_cold(tmp_path):
    path = sweep_file(tmp_path, """command: optimize
parameters:
  constraints.dynamic_pressure.limit: ["1800 lbf/ft**2", "1900 lbf/ft**2", "2000 lbf/ft**2"]
tie:
  initial.dynamic_pressure: constraints.dynamic_pressure.limit
""")
    sweep = load_sweep(path)
    pool = FakePool({sweep.cases[2].id})
    report = run_sweep(sweep, tmp_path / "out", pool=pool)
    starts = [r.start for r in report.rows]
    assert starts[0] == "cold"
    assert starts[1] == f"warm start from {sweep.cases[0].id}"
    # case 3's warm start (from case 2) failed: it ran once more, cold
    assert starts[2] == "cold (after a failed warm start)"
    argvs = [t.argv for t in pool.tasks]
    assert len(argvs) == 4
    assert argvs[2][-2:] == ("--warm-start", str(tmp_path / "out" / "results" /
                                                 f"{sweep.cases[1].id}.h5"))
    assert "--warm-start" not in argvs[3]
    assert report.exit_code == 0
    results = tmp_path / "out" / "results"
    third = sweep.cases[2].id
    assert (results / f"{third}.warm-failed.h5").exists()  # kept apart from the cold result
    # a rerun finds every result and runs nothing
    again = FakePool(set())
    report2 = run_sweep(sweep, tmp_path / "out", pool=again)
    assert again.tasks == [] and all(r.reused for r in report2.rows)
    # interrupted before the cold rerun had finished: the next run starts that case cold
    (results / f"{third}.h5").unlink()
    third_run = FakePool(set())
    report3 = run_sweep(sweep, tmp_path / "out", pool=third_run)
    assert [t.case_id for t in third_run.tasks] == [third]
    assert "--warm-start" not in third_run.tasks[0].argv
    assert report3.rows[2].start == "cold (after a failed warm start)"


def test_an_interrupt_whose_exception_was_lost_still_stops_the_sweep(tmp_path, monkeypatch):
    """A signal handled inside a weakref callback loses its exception; the sweep stops anyway."""
    from ssto_cli import runtime

    class LosingPool(FakePool):
        def wait_any(self, futures):  # the handler ran, its KeyboardInterrupt was swallowed
            monkeypatch.setitem(runtime._state, "signal", signal.SIGINT)
            return set(futures)

    path = sweep_file(tmp_path, """command: optimize
continuation: false
parameters:
  constraints.dynamic_pressure.limit: ["1800 lbf/ft**2", "1900 lbf/ft**2", "2000 lbf/ft**2"]
""")
    sweep = load_sweep(path)
    pool = LosingPool(set())
    report = run_sweep(sweep, tmp_path / "out", pool=pool)
    assert report.interrupted
    assert len(pool.tasks) == 1  # the other two cases were not started
    assert [r.status for r in report.rows] == ["interrupted", "not run", "not run"]


def test_run_sweep_alone_holds_the_lock_and_writes_the_summaries_under_it(tmp_path,
                                                                          monkeypatch):
    from ssto_cli.batch import sweep as sweep_module
    from ssto_cli.batch.lock import SweepLocked, sweep_lock

    path = sweep_file(tmp_path, """command: optimize
continuation: false
parameters:
  constraints.dynamic_pressure.limit: ["1800 lbf/ft**2", "1900 lbf/ft**2"]
""")
    sweep, out = load_sweep(path), tmp_path / "out"
    write = sweep_module.write_summaries
    held = []

    def write_checking_the_lock(report, spec):
        with pytest.raises(SweepLocked):  # the lock is held meanwhile, and not re-entrant
            with sweep_lock(out):
                pass
        held.append(True)
        return write(report, spec)

    monkeypatch.setattr(sweep_module, "write_summaries", write_checking_the_lock)
    report = run_sweep(sweep, out, pool=FakePool(set()))
    assert held == [True]
    assert report.summaries == (out.resolve() / "summary.csv", out.resolve() / "summary.h5")
    assert all(p.is_file() for p in report.summaries)
    with sweep_lock(out):  # released afterwards
        pass


def test_warm_start_guesses_split_at_the_mode_change():
    t = np.arange(10.0)
    mode = np.array([0, 0, 0, 0, 1, 1, 1, 1, 1, 1], float)
    arrays = {k: t * (i + 1) for i, k in enumerate(
        ("speed", "flight_path_angle", "altitude", "mass", "alpha", "throttle_airbreather",
         "throttle_rocket"))}
    arrays.update(time=t, mode=mode)
    ramjet, scramjet = warm_start_guesses(arrays, 2)
    assert ramjet.t.tolist() == [0, 1, 2, 3]
    # the scramjet phase starts where the ramjet phase ends (its last sample), at t = 0
    assert scramjet.t.tolist() == [0, 1, 2, 3, 4, 5, 6]
    assert scramjet.x[0, 0] == ramjet.x[0, -1] == 3.0
    assert scramjet.u[2, -1] == 9.0 * 7
    with pytest.raises(ValueError, match="2 engine phases; the case has 3"):
        warm_start_guesses(arrays, 3)
    with pytest.raises(ValueError, match="lacks mode"):
        warm_start_guesses({k: v for k, v in arrays.items() if k != "mode"}, 2)


def test_optimize_warm_start_must_be_an_optimize_result(tmp_path):
    reduced = fake_optimize_result(True)
    reduced = Result("reduce", True, "", reduced.arrays, reduced.summary, reduced.case)
    write_result(tmp_path / "r.h5", reduced)
    res = runner.invoke(app, ["optimize", str(QUICK), "--out", str(tmp_path / "o.h5"),
                              "--warm-start", str(tmp_path / "r.h5")])
    assert res.exit_code == 2 and "a reduce result; expected the result of ssto optimize" in \
        res.stderr
    res = runner.invoke(app, ["optimize", str(QUICK), "--out", str(tmp_path / "o.h5"),
                              "--warm-start", str(tmp_path / "none.h5")])
    assert res.exit_code == 2 and "none.h5" in res.stderr
    assert not (tmp_path / "o.h5").exists()


# --- small sweeps of ssto reduce through the real CLI ---------------------------------------
def ssto(*args: str, **kw) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "ssto_cli", *args], capture_output=True,
                          text=True, timeout=300, **kw)


REDUCE_TWO = """command: reduce
options: ["--steps", "40"]
parameters:
  target.final_mach: [21, 26]
"""


def read_summary(directory: Path) -> list[dict[str, str]]:
    with open(directory / "summary.csv", newline="") as fh:
        return list(csv.DictReader(fh))


def test_a_failing_case_does_not_stop_the_others(tmp_path):
    # M 26 is beyond the slow manifold (it ends near M 24): that reduce run exits 1. The sweep
    # and `show` run in this process (CliRunner), the cases as their own processes: the
    # sweep's process is the interrupted and the Dask sweeps' subject, below
    path = sweep_file(tmp_path, REDUCE_TWO)
    out = tmp_path / "out"
    res = runner.invoke(app, ["sweep", str(path), "--out", str(out), "--jobs", "2"])
    assert res.exit_code == 1, res.output
    rows = read_summary(out)
    assert [r["status"] for r in rows] == ["ok", "failed"]
    assert float(rows[0]["fuel_to_mach21_kg"]) == pytest.approx(60_000, rel=0.02)
    assert "no feasible level flight" in rows[1]["message"]
    assert "case 2 (target.final_mach=26) failed" in res.stderr
    with h5py.File(out / "summary.h5") as h5:
        assert [s.decode() for s in h5["cases/status"][:]] == ["ok", "failed"]
        assert h5["cases/fuel_to_mach21_kg"][0] == pytest.approx(60_000, rel=0.02)
        assert h5.attrs["command"] == "reduce"
    # the ok case's result is a real reduce result of the resolved case
    show = runner.invoke(app, ["show", str(out / rows[0]["result"]), "--json"])
    assert show.exit_code == 0 and '"kind": "reduce"' in show.stdout


def test_interrupted_sweep_reruns_only_what_is_not_finished(tmp_path):
    path = sweep_file(tmp_path, """command: reduce
options: ["--steps", "40"]
parameters:
  constraints.dynamic_pressure.limit: ["1800 lbf/ft**2", "1900 lbf/ft**2", "2000 lbf/ft**2"]
tie:
  initial.dynamic_pressure: constraints.dynamic_pressure.limit
""")
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "ssto_cli", "sweep", str(path), "--out",
                             str(out), "--jobs", "1"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and not list((out / "results").glob("*.h5")):
        time.sleep(0.1)
    finished = list((out / "results").glob("*.h5"))
    assert finished, "no case finished in time"
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "sweep interrupted" in err
    done_before = {p.name: os.stat(p).st_mtime_ns for p in (out / "results").glob("*.h5")}
    assert 1 <= len(done_before) < 3
    assert not [p for p in (out / "results").iterdir() if p.name.startswith(".")]
    res = ssto("sweep", str(path), "--out", str(out), "--jobs", "2")
    assert res.returncode == 0, res.stderr
    assert f"({len(done_before)} done in an earlier run)" in res.stderr
    for name, mtime in done_before.items():  # finished results were not redone
        assert os.stat(out / "results" / name).st_mtime_ns == mtime
    rows = read_summary(out)
    assert [r["status"] for r in rows] == ["ok"] * 3
    assert sum(r["reused"] == "True" for r in rows) == len(done_before)
    q = [float(r["max_dynamic_pressure_pa"]) / PSF for r in rows]
    assert q == pytest.approx([1800, 1900, 2000], rel=2e-3)


def test_sweep_on_a_dask_local_cluster(tmp_path):
    distributed = pytest.importorskip("distributed")
    path = sweep_file(tmp_path, REDUCE_TWO)
    out = tmp_path / "out"
    # workers as threads of this process, the scheduler on loopback TCP so that the
    # `ssto sweep` subprocess can reach it
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False,
                                  protocol="tcp", host="127.0.0.1",
                                  dashboard_address=None) as cluster:
        res = ssto("sweep", str(path), "--out", str(out), "--scheduler",
                   cluster.scheduler_address)
    assert res.returncode == 1, res.stderr
    assert "Dask scheduler" in res.stdout
    assert [r["status"] for r in read_summary(out)] == ["ok", "failed"]


def test_unreachable_scheduler_is_bad_input(tmp_path):
    pytest.importorskip("distributed")
    path = sweep_file(tmp_path, REDUCE_TWO)
    # the port refuses at once; Dask tries again until its connect timeout, which is all
    # this test waits for (0.5 s: 4.6 s for the command against 7.7 s with 2 s, under load)
    res = ssto("sweep", str(path), "--out", str(tmp_path / "o"), "--scheduler",
               "tcp://127.0.0.1:9", env={**os.environ, "DASK_DISTRIBUTED__COMM__TIMEOUTS__CONNECT":
                                         "0.5s"})
    assert res.returncode == 2
    assert "cannot connect to the Dask scheduler" in res.stderr


def test_summary_figures_flatten_groups(tmp_path):
    from ssto_cli.batch.sweep import _read_figures

    r = fake_optimize_result(True)
    r.summary["max_overshoot"] = {"heating": Scalar(0.02, "1"), "axial_load": Scalar(0.0, "1")}
    r.summary["law"] = Scalar("tracker", "")
    write_result(tmp_path / "g.h5", r)
    found = _read_figures(tmp_path / "g.h5")
    assert found is not None and found.success
    figures = found.figures
    assert figures["max_overshoot.heating"] == pytest.approx(0.02)
    assert figures["ipopt_iterations"] == 10 and "law" not in figures
    assert _read_figures(tmp_path / "missing.h5") is None


def _set_attr(path: Path, group: str, key: str, value: str) -> None:
    with h5py.File(path, "r+") as f:
        f[group].attrs[key] = value


def test_a_stale_result_is_run_again_or_kept_and_flagged(tmp_path):
    path = sweep_file(tmp_path, """command: optimize
parameters:
  constraints.dynamic_pressure.limit: ["1800 lbf/ft**2", "1900 lbf/ft**2"]
tie:
  initial.dynamic_pressure: constraints.dynamic_pressure.limit
continuation: false
""")
    sweep = load_sweep(path)
    out = tmp_path / "out"
    first = FakePool(set())
    run_sweep(sweep, out, pool=first)
    assert len(first.tasks) == 2
    current = FakePool(set())
    report = run_sweep(sweep, out, pool=current)
    assert current.tasks == [] and not any(r.stale for r in report.rows)
    one, two = (out / "results" / f"{c.id}.h5" for c in sweep.cases)
    # computed by other code: run again, saying why
    _set_attr(one, "provenance", "code_digest", "sha256:" + "0" * 64)
    # for another resolved case (as after a changed default): kept with --reuse-stale
    _set_attr(two, "case", "digest", "sha256:" + "1" * 64)
    kept = FakePool(set())
    report = run_sweep(sweep, out, pool=kept, reuse_stale=True)
    assert kept.tasks == []
    assert "other code" in report.rows[0].stale
    assert "another resolved case" in report.rows[1].stale
    header, rows = summary_table(report, sweep)
    assert [r[header.index("stale")] for r in rows] == [report.rows[0].stale,
                                                        report.rows[1].stale]
    redo = FakePool(set())
    report = run_sweep(sweep, out, pool=redo)
    assert sorted(t.case_id for t in redo.tasks) == sorted(c.id for c in sweep.cases)
    assert "earlier result stale: other code" in report.rows[0].start
    assert not any(r.stale for r in report.rows)  # both computed again, current now
    again = FakePool(set())
    run_sweep(sweep, out, pool=again)
    assert again.tasks == []


def test_the_case_digest_counts_the_defaults(tmp_path):
    from ssto_cli.io.digest import case_digest

    vehicle = ROOT / "configs" / "vehicles" / "winged-cone.yaml"  # the same file, elsewhere
    text = QUICK.read_text().replace("file: ../vehicles/winged-cone.yaml", f"file: {vehicle}")
    loaded = load_case(QUICK)
    assert loaded.digest == CaseRecord.from_loaded(loaded).digest != ""
    # quick.yaml writes numerics.transcription at its default: left out, the same digest
    line = "  transcription: hermite-simpson-separated\n"
    assert line in text
    omitted = tmp_path / "omitted.yaml"
    omitted.write_text(text.replace(line, ""))
    assert load_case(omitted).digest == loaded.digest
    # every field counts, a default too (its value is in the digested dump): a case computed
    # with another default value is another case
    numerics = loaded.config.numerics
    assert "transcription" in loaded.config.model_dump(mode="json")["numerics"]
    other = loaded.config.model_copy(update={"numerics": numerics.model_copy(
        update={"transcription": "trapezoid"})})
    assert case_digest(other, QUICK) != loaded.digest


def test_cases_are_named_by_what_was_swept():
    from ssto_cli.batch.sweep import swept_title

    gains = load_sweep(ROOT / "configs" / "sweeps" / "gains.yaml")
    assert [c.data["name"] for c in gains.cases] == [
        "gains-omega_n-0.103_rad_s", "gains-omega_n-0.33_rad_s", "gains-omega_n-1.03_rad_s"]
    assert gains.cases[2].data["description"].endswith("omega_n = 1.03 rad/s")
    assert swept_title({"constraints.dynamic_pressure.limit": "1500 lbf/ft**2",
                        "constraints.heating.limit": "400 BTU/ft**2/s"}) == (
        "dynamic_pressure.limit = 1500 lbf/ft**2, heating.limit = 400 BTU/ft**2/s")
    assert swept_title({"guidance.altitude.omega_n": 1, "guidance.heating.omega_n": 2}) == (
        "altitude.omega_n = 1, heating.omega_n = 2")


def test_the_summary_lists_the_cases_in_the_swept_order(tmp_path):
    path = sweep_file(tmp_path, """command: optimize
parameters:
  constraints.dynamic_pressure.limit: ["1800 lbf/ft**2", "1900 lbf/ft**2"]
  constraints.heating.limit: ["350 BTU/ft**2/s", "400 BTU/ft**2/s", "450 BTU/ft**2/s"]
continuation: false
""")
    sweep = load_sweep(path)
    report = run_sweep(sweep, tmp_path / "out", pool=FakePool(set()))
    # run in snake order (neighbours one step apart), listed in the grid's order
    assert [c.grid for c in sweep.cases][:4] == [(0, 0), (0, 1), (0, 2), (1, 2)]
    header, rows = summary_table(report, sweep)
    q, heat = header.index("constraints.dynamic_pressure.limit"), header.index(
        "constraints.heating.limit")
    assert [(r[q], r[heat]) for r in rows] == [
        (a, b) for a in ("1800 lbf/ft**2", "1900 lbf/ft**2")
        for b in ("350 BTU/ft**2/s", "400 BTU/ft**2/s", "450 BTU/ft**2/s")]
