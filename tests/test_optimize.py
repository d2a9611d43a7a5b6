"""`ssto optimize` end to end on small cases, and the ascent problem's own checks."""

import dataclasses
import os
import re
from pathlib import Path

import h5py
import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

from ssto_cli.cli import app
from ssto_cli.io.cases import load_case
from ssto_cli.io.results import read_result, summary_json

ROOT = Path(__file__).resolve().parents[1]
QUICK = ROOT / "configs" / "small" / "quick.yaml"
runner = CliRunner()


@pytest.fixture(scope="module")
def quick_result(tmp_path_factory):
    out = tmp_path_factory.mktemp("opt") / "quick.h5"
    plots = out.parent / "plots"
    # two jobs: half the starts solved in a forked child (the Python run below uses one)
    res = runner.invoke(app, ["optimize", str(QUICK), "--out", str(out), "--plot", str(plots),
                              "--jobs", "2"])
    return res, out, plots


def test_quick_case_converges_through_the_cli(quick_result):
    res, out, plots = quick_result
    assert res.exit_code == 0, res.output
    result = read_result(out)
    assert result.kind == "optimize" and result.success
    js = summary_json(result, out)
    for key in ("fuel_to_mach21_kg", "mass_in_orbit_kg", "ipopt_iterations",
                "verification_max_state_error", "max_dynamic_pressure_pa", "max_heating_w_m2",
                "max_axial_load_g", "max_normal_load_g", "wall_time_s"):
        assert js[key] is not None, key
    case = load_case(QUICK).case
    m0 = case.initial.mass
    # fuel to M 21 of the order of 45-50 % of the initial weight (the paper: 132,908 of
    # 280,000 lbf); mass in orbit above the dry mass and below what is left at M 21
    assert 0.40 * m0 < js["fuel_to_mach21_kg"] < 0.55 * m0
    assert case.vehicle.dry_mass <= js["mass_in_orbit_kg"] < m0 - js["fuel_to_mach21_kg"]
    # every limit held (to the verification's between-node tolerance)
    c = case.constraints
    assert js["max_dynamic_pressure_pa"] <= c.dynamic_pressure.limit * 1.02
    assert js["max_heating_w_m2"] <= c.heating.limit * 1.02
    assert js["max_axial_load_g"] <= c.axial_load.limit * 1.02
    assert js["max_normal_load_g"] <= c.normal_load.limit * 1.02
    # the trajectory ends at the edge of the atmosphere, on Eq. (3)
    with h5py.File(out) as f:
        h = f["trajectory/altitude"][:]
        assert f["trajectory/altitude"].attrs["units"] == "m"
        assert h[-1] == pytest.approx(case.target.atmosphere_edge, rel=1e-9)
        assert f["trajectory/mach"][:].max() > 21
    for name in ("altitude_speed.png", "constraints.png", "controls.png"):
        assert (plots / name).stat().st_size > 10_000
    # progress as it runs: each start and each mesh pass with its iterations and the count so
    # far, which ends at the result's total
    starts = re.findall(r"start \d+/\d+ \(.*\): (\d+) IPOPT iterations, .*objective", res.stderr)
    passes = re.findall(r"mesh pass \d+: \d+ nodes, (\d+) IPOPT iterations", res.stderr)
    assert starts and passes, res.stderr
    counts = [int(n) for n in re.findall(r"; (\d+) iterations in all", res.stderr)]
    assert counts == sorted(counts) and counts[-1] == js["ipopt_iterations"] > 0


def test_heating_limit_below_the_initial_state_exits_1_and_says_so(tmp_path):
    text = QUICK.read_text().replace("400 BTU/ft**2/s", "5 BTU/ft**2/s")
    case = tmp_path / "cold.yaml"
    case.write_text(text.replace("../vehicles/", str(ROOT / "configs" / "vehicles") + "/"))
    out = tmp_path / "cold.h5"
    res = runner.invoke(app, ["optimize", str(case), "--out", str(out), "-q"])
    assert res.exit_code == 1
    assert "heating limit cannot be met" in res.output
    result = read_result(out)
    assert not result.success and "heating" in result.message


def test_orbit_out_of_reach_exits_1_and_names_what_fails(tmp_path):
    """A 2000 n.mi. orbit needs more propellant than the vehicle carries above its dry mass."""
    d = yaml.safe_load(QUICK.read_text())
    d["vehicle"] = {"file": str(ROOT / "configs" / "vehicles" / "winged-cone.yaml")}
    d["target"]["orbit_altitude"] = "2000 nmi"
    # the failure and its diagnosis need no finer mesh: on 8 nodes as on 12 every start ends
    # Infeasible_Problem_Detected and the floorless solve puts 38,433 kg (38,180 kg on 12)
    # into orbit, under the dry mass of 45,359 kg, in about half the wall time (under load)
    d["numerics"]["mesh_nodes"] = 8
    case = tmp_path / "far.yaml"
    case.write_text(yaml.safe_dump(d))
    out = tmp_path / "far.h5"
    res = runner.invoke(app, ["optimize", str(case), "--out", str(out), "-q"])
    assert res.exit_code == 1, res.output
    result = read_result(out)
    assert not result.success
    assert "IPOPT failed" in result.message
    assert "the propellant cannot reach this orbit" in result.message


def test_ascent_transcriptions_agree_on_the_quick_case(quick_result):
    """The trapezoid, started from the Hermite-Simpson optimum of the CLI run, agrees with it.

    On a fixed mesh of 40 nodes: the agreement of the two transcriptions is the point, the
    mesh refinement has its own test (the quick case's). Measured: mass in orbit 2e-5 and fuel
    to M 21 1.1e-3 apart (relative) on it, 4e-5 and 1.0e-3 with the case's refinement from 60
    nodes (to 88 nodes in 260 IPOPT iterations, against 34 iterations on the fixed mesh).
    """
    import dataclasses

    from ssto_cli.io.results import Series, trajectory_key_figures
    from ssto_cli.optimal.optimize import run_optimize, warm_start_guesses

    res, out, _ = quick_result
    assert res.exit_code == 0, res.output
    hs = read_result(out)
    assert hs.status == "Solve_Succeeded"
    case = load_case(QUICK).case
    assert case.numerics.transcription.startswith("hermite-simpson")
    tz_case = dataclasses.replace(
        case, numerics=dataclasses.replace(case.numerics, transcription="trapezoid",
                                           mesh_nodes=40, max_refinements=0)
    )
    arrays = {k: s_.values for k, s_ in hs.arrays.items()}
    tz = run_optimize(tz_case, guesses=warm_start_guesses(arrays, len(case.vehicle.engine.modes)))
    assert tz.solution.status == "Solve_Succeeded", tz.message
    assert tz.mass_in_orbit == pytest.approx(hs.summary["mass_in_orbit_kg"].value, rel=5e-3)
    tz_arrays = {k: Series(v, "") for k, v in tz.arrays.items()}
    fuel_tz = trajectory_key_figures(tz_arrays, 21.0)["fuel_to_mach21_kg"].value
    assert fuel_tz == pytest.approx(hs.summary["fuel_to_mach21_kg"].value, rel=5e-3)


def test_warm_start_on_the_same_case_begins_on_its_converged_mesh(quick_result, tmp_path):
    """--warm-start from a result of the same case starts on the mesh that solve ended on."""
    from ssto_cli.optimal.optimize import warm_start_meshes

    res, out, _ = quick_result
    assert res.exit_code == 0, res.output
    cold = read_result(out)
    arrays = {k: s_.values for k, s_ in cold.arrays.items()}
    n_phases = len(load_case(QUICK).case.vehicle.engine.modes)
    meshes = warm_start_meshes(arrays, n_phases)
    assert meshes is not None
    assert sum(m.size for m in meshes) == cold.summary["mesh_nodes"].value
    assert all(m[0] == 0.0 and m[-1] == 1.0 and np.all(np.diff(m) > 0) for m in meshes)
    moved = dict(arrays, time=arrays["time"] + 1e-3 * np.arange(arrays["time"].size) ** 1.5)
    assert warm_start_meshes(moved, n_phases) is None  # not a trajectory sampled on its nodes
    warm_out = tmp_path / "warm.h5"
    run = runner.invoke(app, ["optimize", str(QUICK), "--warm-start", str(out), "--out",
                              str(warm_out), "-q"])
    assert run.exit_code == 0, run.output
    warm = read_result(warm_out)
    # the first pass on the cold run's last mesh (refined further only where the cold run
    # stopped short of the between-node tolerance), from its NLP point and multipliers:
    # IPOPT starts at the optimum
    history = warm.groups["mesh_history"]
    assert history["nodes"].values[0] == cold.summary["mesh_nodes"].value
    assert history["iterations"].values[0] <= 1
    # the check is the cold run's, read back, when and only when the warm run ended on the
    # cold run's NLP point to the bit (here it moves on: the case's last pass stopped short)
    same = np.array_equal(warm.groups["nlp_variables"]["z"].values,
                          cold.groups["nlp_variables"]["z"].values)
    assert bool(warm.summary["verification_reused"].value) == same
    assert not cold.summary["verification_reused"].value
    assert cold.groups["nlp_variables"]["z"].values.size == \
        cold.groups["nlp_variables"]["lam_x"].values.size
    # without the NLP point (a file of an earlier version), from the trajectory alone
    from ssto_cli.io.results import write_result

    bare = dataclasses.replace(cold, groups={"mesh_history": cold.groups["mesh_history"]})
    write_result(tmp_path / "bare.h5", bare)
    run = runner.invoke(app, ["optimize", str(QUICK), "--warm-start", str(tmp_path / "bare.h5"),
                              "--out", str(tmp_path / "from-bare.h5"), "-q"])
    assert run.exit_code == 0, run.output
    first = read_result(tmp_path / "from-bare.h5").groups["mesh_history"]["iterations"].values[0]
    assert 1 < first < 0.5 * cold.summary["ipopt_iterations"].value
    assert warm.summary["fuel_to_mach21_kg"].value == pytest.approx(
        cold.summary["fuel_to_mach21_kg"].value, rel=1e-3)


@pytest.mark.slow
@pytest.mark.parametrize(
    ("name", "sequence"),
    [
        ("paper-q", ["dynamic_pressure"]),
        ("paper-qa", ["dynamic_pressure", "axial_load"]),
        ("paper-qaQ", ["dynamic_pressure", "axial_load", "heating"]),
    ],
)
def test_paper_cases_show_the_papers_constraint_sequence(name, sequence):
    from ssto_cli.optimal.optimize import run_optimize

    o = run_optimize(load_case(ROOT / "configs" / f"{name}.yaml").case)
    assert o.success, o.message
    seen = []
    for arc in o.arcs:
        if arc.mach_end - arc.mach_start > 0.5 and (not seen or seen[-1] != arc.constraint):
            seen.append(arc.constraint)
    assert seen == sequence
    assert np.isfinite(o.mass_in_orbit)


def test_optimize_from_python_writes_the_file_the_cli_writes(quick_result, tmp_path):
    """The same file to the last bit, though the CLI solved half the starts in a forked child
    (``--jobs 2``) and this run solves all of them in one process."""
    from test_drivers import assert_same_file

    from ssto_cli.io.results import CaseRecord, write_result
    from ssto_cli.optimal.result import optimize_result

    res, out, _ = quick_result
    assert res.exit_code == 0, res.output
    loaded = load_case(QUICK)
    result = optimize_result(loaded.case, record=CaseRecord.from_loaded(loaded))
    assert_same_file(out, write_result(tmp_path / "python.h5", result))


def test_full_and_reduced_order_agree_on_the_quick_case(quick_result, tmp_path):
    """The paper's Fig. 3 claim on the quick case: the reduced-order solution flies the
    optimum's constraint sequence at its altitude, for its fuel. Measured: fuel to M 21
    60,370.4 kg optimized, 60,370.3 kg reduced (60 steps); altitudes 5-150 m apart at equal
    speed between 1.5 and 5.5 km/s."""
    res, out, _ = quick_result
    assert res.exit_code == 0, res.output
    red = tmp_path / "reduce.h5"
    r = runner.invoke(app, ["reduce", str(QUICK), "--order", "1", "--steps", "60",
                            "--out", str(red), "-q"])
    assert r.exit_code == 0, r.output
    full, slow = read_result(out), read_result(red)
    fuel = [summary_json(x)["fuel_to_mach21_kg"] for x in (full, slow)]
    assert fuel[1] == pytest.approx(fuel[0], rel=5e-3)

    def names(result):
        seen: list[str] = []
        for part in summary_json(result)["constraint_sequence"].split(", "):
            name, machs = part.split(" M ")
            if float(machs.split("-")[0]) < 21 and (not seen or seen[-1] != name):
                seen.append(name)
        return seen

    assert names(full) == names(slow) == ["dynamic_pressure", "axial_load", "heating"]
    a = {k: s.values for k, s in full.arrays.items()}
    b = {k: s.values for k, s in slow.arrays.items()}
    cut = int(np.argmax(a["mach"] >= 21))
    for v in (2500.0, 3500.0, 4500.0):  # on the 1 g arc
        gap = (np.interp(v, a["speed"][:cut], a["altitude"][:cut])
               - np.interp(v, b["speed"], b["altitude"]))
        assert abs(gap) < 100.0, (v, gap)


def test_a_forked_call_returns_its_value_or_what_went_wrong():
    from ssto_cli.optimal.forked import fork_call

    def fails():
        raise ValueError("no")

    child = fork_call(lambda: (os.getpid(), np.arange(3.0)))
    ok, (pid, values) = child.result()
    assert ok and pid != os.getpid() and values.tolist() == [0.0, 1.0, 2.0]
    ok, what = fork_call(fails).result()
    assert not ok and "ValueError('no')" in what
    ok, what = fork_call(lambda: os._exit(3)).result()  # died without a value
    assert not ok and "without a value" in what


def _pid_solve(fail_in_child: bool = False, parent: int = 0):
    """A stand-in for a start's solve: a Solution that says which process made it."""
    from ssto_cli import ocp

    def solve_start(guess):
        if fail_in_child and os.getpid() != parent:
            raise RuntimeError("the child fails")
        return ocp.Solution(phases=[guess], success=True, status="Solve_Succeeded",
                            message=str(os.getpid()), objective=float(guess), iterations=1,
                            wall_time=0.0, meshes=[np.zeros(2)], z=np.full(3, float(guess)))

    return solve_start


@pytest.mark.parametrize("fail_in_child", [False, True])
def test_the_starts_on_two_jobs_are_those_of_one_in_their_order(fail_in_child):
    from ssto_cli.optimal.optimize import _solve_starts

    plan = [("a", lambda: 1), ("b", lambda: None), ("c", lambda: 3), ("d", lambda: 4)]
    seen: list[tuple[int, int, str]] = []
    one, _ = _solve_starts(plan, _pid_solve(), 1, lambda k, n, st: seen.append((k, n, st[0])))
    assert seen == [(1, 3, "a"), (2, 3, "c"), (3, 3, "d")]
    seen.clear()
    two, refined = _solve_starts(plan, _pid_solve(fail_in_child, os.getpid()), 2,
                                 lambda k, n, st: seen.append((k, n, st[0])))
    assert refined is None
    assert seen == [(1, 3, "a"), (2, 3, "c"), (3, 3, "d")]
    assert [(lab, g, t.objective, t.z.tolist()) for lab, g, t in two] == \
        [(lab, g, t.objective, t.z.tolist()) for lab, g, t in one]
    here = str(os.getpid())
    # the second half of the plan in the child, returned without its phases; when the
    # child fails, solved here again
    where = [t.message == here for _, _, t in two]
    assert where == ([True, True, True] if fail_in_child else [True, False, False])
    assert [len(t.phases) for _, _, t in two] == ([1, 1, 1] if fail_in_child else [1, 0, 0])


@pytest.mark.parametrize("first_is_best", [True, False])
def test_the_first_start_refined_while_the_child_solves_the_others(first_is_best):
    """With a refinement to speculate on, this process solves the first start alone and
    refines it until the child's starts are in; kept when the first stays the best (the
    least objective), dropped (None) when a child's start beats it."""
    import time

    from ssto_cli.optimal.optimize import _solve_starts

    plan = [("a", lambda: 2), ("b", lambda: 3), ("c", lambda: 1 if not first_is_best else 4)]
    checks: list[bool] = []
    seen: list[tuple[int, int, str]] = []

    def speculate(st, check):
        for _ in range(500):  # mesh passes, each asking whether the child's starts are in
            checks.append(check())
            if checks[-1]:
                break
            time.sleep(0.01)
        return f"refined {st[0]}"

    starts, refined = _solve_starts(plan, _pid_solve(), 2,
                                    lambda k, n, st: seen.append((k, n, st[0])),
                                    speculate=speculate)
    assert [st[0] for st in starts] == ["a", "b", "c"]
    assert seen == [(1, 3, "a"), (2, 3, "b"), (3, 3, "c")]
    here = str(os.getpid())
    assert [t.message == here for _, _, t in starts] == [True, False, False]
    assert refined == ("refined a" if first_is_best else None)
    assert checks[-1] is True if first_is_best else not any(checks)


@pytest.mark.parametrize(("cores", "load", "sweep", "jobs"), [
    (2, 0.3, False, 2), (2, 1.8, False, 2), (2, 2.0, False, 1), (2, 4.5, False, 1),
    (1, 0.0, False, 1), (8, 5.0, False, 2), (2, 0.3, True, 1),
])
def test_optimize_takes_a_second_job_only_where_a_core_is_free(monkeypatch, cores, load,
                                                                 sweep, jobs):
    from ssto_cli import cli
    from ssto_cli.runtime import PARENT_ENV

    monkeypatch.setattr(os, "cpu_count", lambda: cores)
    monkeypatch.setattr(os, "getloadavg", lambda: (load, load, load))
    if sweep:
        monkeypatch.setenv(PARENT_ENV, "1")
    else:
        monkeypatch.delenv(PARENT_ENV, raising=False)
    assert cli._start_jobs() == jobs
