"""Faults, interrupts and hostile input: every exit as docs/cli.md says, nothing lost.

Output paths checked before any work and never an input; Ctrl-C and SIGTERM stop a real
``ssto`` process with exit 130 and no result; stale temporaries cleaned; damaged result files
refused with exit 2; sweep directories locked; bounded expansion of sweeps and YAML; physical
bounds in the schema; unit slips reported against the field written, with a suggestion.
"""

import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from typer.testing import CliRunner

from ssto_cli.cli import app

ROOT = Path(__file__).resolve().parents[1]
SMALL = ROOT / "configs" / "small"
SSTO = [sys.executable, "-m", "ssto_cli"]

runner = CliRunner()


def copy_case(tmp_path: Path, name: str = "guide-quick.yaml", target: str = "g.yaml") -> Path:
    """A small case copied into ``tmp_path``, its vehicle file named by absolute path."""
    text = (SMALL / name).read_text(encoding="utf-8")
    vehicle = (ROOT / "configs" / "vehicles" / "winged-cone.yaml").as_posix()
    text = text.replace("../vehicles/winged-cone.yaml", vehicle)
    path = tmp_path / target
    path.write_text(text, encoding="utf-8")
    return path


# --- 1-2: output paths --------------------------------------------------------------------
def test_out_that_is_the_case_file_is_refused(tmp_path):
    case = copy_case(tmp_path)
    before = case.read_bytes()
    res = runner.invoke(app, ["reduce", str(case), "--steps", "40", "--out", str(case)])
    assert res.exit_code == 2, res.output
    assert "an input of this run" in res.stderr
    assert case.read_bytes() == before
    link = tmp_path / "link.h5"  # also through a symbolic link
    link.symlink_to(case)
    res = runner.invoke(app, ["reduce", str(case), "--steps", "40", "--out", str(link)])
    assert res.exit_code == 2 and "an input of this run" in res.stderr
    assert case.read_bytes() == before and link.is_symlink()


def test_out_that_is_the_vehicle_file_or_the_slow_input_is_refused(tmp_path):
    case = copy_case(tmp_path)
    vehicle = tmp_path / "vehicle.yaml"
    shutil.copy(ROOT / "configs" / "vehicles" / "winged-cone.yaml", vehicle)
    case.write_text(case.read_text().replace(
        (ROOT / "configs" / "vehicles" / "winged-cone.yaml").as_posix(), "vehicle.yaml"))
    res = runner.invoke(app, ["reduce", str(case), "--steps", "40", "--out", str(vehicle)])
    assert res.exit_code == 2 and "an input of this run" in res.stderr
    slow = tmp_path / "slow.h5"
    slow.write_bytes(b"not a result")
    res = runner.invoke(app, ["guide", str(case), "--slow", str(slow), "--out", str(slow)])
    assert res.exit_code == 2 and "an input of this run" in res.stderr
    assert slow.read_bytes() == b"not a result"


def test_out_that_is_not_a_regular_file_is_refused(tmp_path):
    case = copy_case(tmp_path)
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    for target, kind in ((fifo, "a FIFO"), (Path("/dev/null"), "a character device"),
                         (tmp_path, "a directory")):
        res = runner.invoke(app, ["reduce", str(case), "--steps", "40", "--out", str(target)])
        assert res.exit_code == 2, res.output
        assert kind in res.stderr
    assert fifo.is_fifo()


def test_out_and_plot_are_checked_before_any_work(tmp_path, monkeypatch):
    import ssto_cli.guidance.simulate as simulate

    def no_flight(*args, **kwargs):
        raise AssertionError("the flight ran before the output paths were checked")

    monkeypatch.setattr(simulate, "guide", no_flight)
    case = copy_case(tmp_path)
    plot = tmp_path / "figures"
    res = runner.invoke(app, ["guide", str(case), "--out", "/nonexistent/x.h5", "--plot",
                              str(plot)])
    assert res.exit_code == 2, res.output
    assert "/nonexistent" in res.stderr and "does not exist" in res.stderr
    assert not plot.exists()


@pytest.mark.skipif(not Path("/proc/self").is_dir(), reason="needs Linux's /proc")
def test_a_directory_where_no_file_can_be_created_is_refused_before_any_work(
        tmp_path, monkeypatch):
    """/proc passes os.access for root, as a read-only mount does for anyone: a file is tried."""
    import ssto_cli.guidance.simulate as simulate
    from ssto_cli.io.outputs import check_output_directory, check_output_file

    def no_flight(*args, **kwargs):
        raise AssertionError("the flight ran before the output paths were checked")

    monkeypatch.setattr(simulate, "guide", no_flight)
    case = copy_case(tmp_path)
    for option in (["--out", "/proc/x.h5"], ["--out", str(tmp_path / "r.h5"), "--plot",
                                              "/proc/figures"]):
        res = runner.invoke(app, ["guide", str(case), *option])
        assert res.exit_code == 2, res.output
        assert "/proc" in res.stderr and "cannot" in res.stderr, res.stderr
    # where files can be created, the check leaves none behind
    writable = tmp_path / "writable"
    writable.mkdir()
    check_output_file(writable / "r.h5")
    check_output_directory(writable / "figures")
    check_output_directory(writable)
    assert list(writable.iterdir()) == []


def test_plot_directory_that_cannot_be_written_is_refused(tmp_path):
    case = copy_case(tmp_path)
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o500)
    try:
        if os.access(locked, os.W_OK):
            pytest.skip("running as a user who can write anywhere")
        res = runner.invoke(app, ["guide", str(case), "--out", str(tmp_path / "r.h5"), "--plot",
                                  str(locked / "figures")])
        assert res.exit_code == 2 and "not writable" in res.stderr
    finally:
        locked.chmod(0o700)


# --- 4: temporaries of killed writers -----------------------------------------------------
def dead_pid() -> int:
    proc = subprocess.Popen([sys.executable, "-c", "pass"])
    proc.wait()
    return proc.pid


def test_temporaries_of_killed_writers_are_removed_by_the_next_write(tmp_path):
    from ssto_cli.io.outputs import temporary_path
    from ssto_cli.io.results import Result, write_result

    out = tmp_path / "r.h5"
    mine = temporary_path(out)
    host_part = mine.name.rsplit("-", 1)[0]
    stale = [tmp_path / f"{host_part}-{dead_pid()}", tmp_path / f".r.h5.tmp-{dead_pid()}"]
    live = tmp_path / f"{host_part}-{os.getppid()}"  # a process that is running
    foreign = tmp_path / f".r.h5.tmp-otherhost-{dead_pid()}"  # another host's: not ours
    for p in (*stale, live, foreign):
        p.write_bytes(b"partial")
    write_result(out, Result("reduce", True, "ok"))
    assert not any(p.exists() for p in stale)
    assert live.exists() and foreign.exists() and out.is_file()


def test_sigkill_while_writing_leaves_nothing_after_the_next_run(tmp_path):
    """A writer killed mid-write (SIGKILL) leaves its temporary; the next write removes it."""
    out = tmp_path / "r.h5"
    code = ("import os, signal, sys\n"
            "from ssto_cli.io import results\n"
            "def stop(h5, result):\n"
            "    h5.flush(); os.kill(os.getpid(), signal.SIGKILL)\n"
            "results._write_all = stop\n"
            f"results.write_result({str(out)!r}, results.Result('reduce', True, 'ok'))\n")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, timeout=60)
    assert proc.returncode == -signal.SIGKILL
    left = [p.name for p in tmp_path.iterdir()]
    assert len(left) == 1 and left[0].startswith(".r.h5.tmp-") and not out.exists()
    from ssto_cli.io.results import Result, write_result

    write_result(out, Result("reduce", True, "ok"))
    assert [p.name for p in tmp_path.iterdir()] == ["r.h5"]


# --- 3: interrupts ------------------------------------------------------------------------
# The real `ssto` entry point, with one addition: a line on stderr at the first IPOPT iteration
# of the N-th solve (SSTO_TEST_MARK_SOLVE), so that the test signals while IPOPT is iterating.
_MARKED_MAIN = """
import os, sys
import ssto_cli.ocp.nlp as nlp
wanted, seen = int(os.environ["SSTO_TEST_MARK_SOLVE"]), [0, 0]
solve = nlp.solve_nlp
def counted(*args, **kwargs):
    seen[0] += 1
    return solve(*args, **kwargs)
nlp.solve_nlp = counted
import ssto_cli.ocp.refine as refine
refine.solve_nlp = counted
evaluate = nlp._StopCallback.eval
def marked(self, arg):
    if seen[0] == wanted and seen[1] < seen[0]:
        seen[1] = seen[0]
        print("MARK ipopt iterating", file=sys.stderr, flush=True)
    return evaluate(self, arg)
nlp._StopCallback.eval = marked
from ssto_cli.cli import main
sys.argv[0] = "ssto"
main()
"""


def signal_at_mark(argv, signum, env=None, cwd=None, timeout=120):
    """Run ``argv``; send ``signum`` when stderr shows MARK (or the first line, without one)."""
    proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env={**os.environ, **(env or {})}, cwd=cwd)
    lines = []
    deadline = time.monotonic() + timeout
    for line in proc.stderr:
        lines.append(line)
        if line.startswith("MARK") or "SSTO_TEST_MARK_SOLVE" not in (env or {}):
            break
        assert time.monotonic() < deadline, "".join(lines)
    sent = time.monotonic()
    proc.send_signal(signum)
    out, err = proc.communicate(timeout=timeout)
    return proc.returncode, time.monotonic() - sent, "".join(lines) + err


def assert_interrupted(code, elapsed, err, signame, out, before):
    assert code == 130, err
    assert elapsed < 5.0, f"took {elapsed:.1f} s to stop"
    lines = [ln for ln in err.splitlines() if ln.startswith("ssto:")]
    assert lines == [f"ssto: interrupted ({signame}); stopped, no result written (an existing "
                     "one is left as it was)"], err
    assert "Traceback" not in err
    assert out.read_bytes() == before
    assert [p.name for p in out.parent.iterdir() if ".tmp-" in p.name] == []


def test_sigint_during_the_multistart_stops_optimize_with_130(tmp_path):
    """The first IPOPT solve of the multi-start: CasADi would drop the start and carry on."""
    out = tmp_path / "r.h5"
    out.write_bytes(b"an earlier result")
    code, elapsed, err = signal_at_mark(
        [sys.executable, "-c", _MARKED_MAIN, "optimize", str(SMALL / "quick.yaml"), "--out",
         str(out)], signal.SIGINT, env={"SSTO_TEST_MARK_SOLVE": "1"})
    assert "MARK" in err
    assert_interrupted(code, elapsed, err, "SIGINT", out, b"an earlier result")


def test_sigterm_during_the_final_solve_stops_optimize_with_130(tmp_path):
    """A warm start has no multi-start: the first solve is the final one (the mesh passes)."""
    import h5py

    warm = tmp_path / "warm.h5"
    case = copy_case(tmp_path, "quick.yaml")
    res = runner.invoke(app, ["reduce", str(case), "--steps", "40", "--out", str(warm), "-q"])
    assert res.exit_code == 0, res.output
    with h5py.File(warm, "r+") as h5:  # a slow trajectory, offered as an optimize result
        h5.attrs["kind"] = "optimize"
    out = tmp_path / "r.h5"
    shutil.copy(warm, out)
    before = out.read_bytes()
    code, elapsed, err = signal_at_mark(
        [sys.executable, "-c", _MARKED_MAIN, "optimize", str(case), "--out", str(out),
         "--warm-start", str(warm)], signal.SIGTERM, env={"SSTO_TEST_MARK_SOLVE": "1"})
    assert "MARK" in err and "warm start" in err
    assert_interrupted(code, elapsed, err, "SIGTERM", out, before)


def test_sigint_during_a_guided_flight_stops_with_130(tmp_path):
    out = tmp_path / "g.h5"
    out.write_bytes(b"an earlier result")
    code, elapsed, err = signal_at_mark(
        [*SSTO, "guide", str(SMALL / "guide-quick.yaml"), "--out", str(out)], signal.SIGINT)
    assert_interrupted(code, elapsed, err, "SIGINT", out, b"an earlier result")


# --- 5: damaged result files --------------------------------------------------------------
@pytest.fixture(scope="module")
def good_result(tmp_path_factory):
    """A reduce result of the quick guidance case (a few seconds) and its case file."""
    folder = tmp_path_factory.mktemp("good")
    case = copy_case(folder)
    out = folder / "reduce.h5"
    res = runner.invoke(app, ["reduce", str(case), "--order", "1", "--steps", "40", "--out",
                              str(out), "-q"])
    assert res.exit_code == 0, res.output
    return case, out


def _wrong_layouts():
    """Ways a file with a valid kind can be in a wrong layout: (name, edit of the h5py file)."""
    import numpy as np

    def drop(name):
        return lambda h5: h5.__delitem__(name)

    def replace(name, data):
        def edit(h5):
            del h5[name]
            h5[name] = data
        return edit

    return [
        ("no trajectory", drop("trajectory")),
        ("trajectory a dataset", replace("trajectory", np.zeros(3))),
        ("a 2-D array", replace("trajectory/mach", np.zeros((4, 4)))),
        ("arrays of two lengths", replace("trajectory/mach", np.zeros(7))),
        ("text in an array", replace("trajectory/altitude", np.array([b"x"] * 41))),
        ("summary a dataset", replace("summary", np.zeros(2))),
        ("a summary figure an array", replace("summary/fuel_to_mach21_kg", np.zeros(5))),
        ("case a dataset", replace("case", np.zeros(2))),
        ("kind a number", lambda h5: h5.attrs.__setitem__("kind", 7)),
        ("units an array", lambda h5: h5["trajectory/time"].attrs.__setitem__("units",
                                                                              np.zeros(3))),
        ("a group in a group", lambda h5: h5["trajectory"].create_group("sub")),
    ]


def _commands(path: Path, case: Path) -> list[list[str]]:
    return [["show", str(path)], ["show", str(path), "--json"],
            ["compare", str(path), str(path)], ["guide", str(case), "--slow", str(path),
                                                "--out", str(path.with_suffix(".g.h5"))]]


@pytest.mark.parametrize("name, edit", _wrong_layouts(), ids=[n for n, _ in _wrong_layouts()])
def test_a_result_in_a_wrong_layout_exits_2(tmp_path, good_result, name, edit):
    import h5py

    case, good = good_result
    path = tmp_path / "r.h5"
    shutil.copy(good, path)
    with h5py.File(path, "r+") as h5:
        edit(h5)
    for argv in _commands(path, case):
        res = runner.invoke(app, argv)
        assert res.exit_code == 2, (argv, res.output, res.exception)
        assert str(path) in res.stderr and "Traceback" not in res.stderr
    opt = tmp_path / "opt.h5"
    shutil.copy(path, opt)
    with h5py.File(opt, "r+") as h5:
        if "kind" in h5.attrs and isinstance(h5.attrs["kind"], str):
            h5.attrs["kind"] = "optimize"
    res = runner.invoke(app, ["optimize", str(case), "--warm-start", str(opt), "--out",
                              str(tmp_path / "o.h5")])
    assert res.exit_code == 2, (res.output, res.exception)


def test_random_bytes_inside_a_result_never_crash(tmp_path, good_result):
    """30 files, each with 64 random bytes written at a random place: exit 0 or 2, never 3."""
    import random

    case, good = good_result
    data = good.read_bytes()
    rng = random.Random(13)
    codes = []
    for trial in range(30):
        damaged = bytearray(data)
        at = rng.randrange(0, len(data) - 64)
        damaged[at:at + 64] = rng.randbytes(64)
        path = tmp_path / f"r{trial}.h5"
        path.write_bytes(bytes(damaged))
        for argv in _commands(path, case)[:3]:
            res = runner.invoke(app, argv)
            assert res.exit_code in (0, 2), (trial, at, argv, res.output, res.exception)
            codes.append(res.exit_code)
    assert 2 in codes


def two_case_sweep(tmp_path: Path, command: str, more: str) -> tuple[Path, Path]:
    """A sweep file over two heating limits of the quick case, and its directory."""
    sweep = tmp_path / "s.yaml"
    sweep.write_text(f"base: {SMALL / 'quick.yaml'}\ncommand: {command}\n{more}parameters:\n"
                     '  constraints.heating.limit: ["380 BTU/ft**2/s", "400 BTU/ft**2/s"]\n')
    return sweep, tmp_path / "out"


def test_a_sweep_reruns_a_case_whose_result_is_damaged(tmp_path):
    # the sweeps run in this process (CliRunner), their cases as the processes they always
    # are: the test is about the damaged result, not the sweep's own process (section 6 is)
    sweep, out = two_case_sweep(tmp_path, "reduce", 'options: ["--steps", "40"]\n')
    first = runner.invoke(app, ["sweep", str(sweep), "--out", str(out), "--jobs", "2"])
    assert first.exit_code == 0, first.output
    damaged, kept = sorted((out / "results").glob("*.h5"))
    data = bytearray(damaged.read_bytes())
    data[len(data) // 2:len(data) // 2 + 4096] = bytes(4096)  # a block of zeros inside
    damaged.write_bytes(bytes(data))
    with pytest.raises(Exception, match="damaged|layout"):
        from ssto_cli.io.results import read_result

        read_result(damaged)
    again = runner.invoke(app, ["sweep", str(sweep), "--out", str(out), "--jobs", "2"])
    assert again.exit_code == 0, again.output
    said = "".join(again.stderr.split())  # the console wraps lines at its width
    assert f"results/{damaged.name}isdamaged" in said and "runningthecaseagain" in said
    assert "(1 done in an earlier run)" in again.stderr
    from ssto_cli.io.results import read_result

    assert read_result(damaged).success


# --- 6: one sweep per directory, and case processes that die with it ----------------------
def children_of(pid: int) -> list[int]:
    out = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == pid and fields[0] != "Z":
                out.append(int(entry.name))
    return out


def alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs /proc")
def test_a_second_sweep_is_refused_and_cases_die_with_a_killed_sweep(tmp_path):
    from ssto_cli.batch.lock import sweep_lock

    sweep, out = two_case_sweep(tmp_path, "optimize", "continuation: false\n")
    first = subprocess.Popen([*SSTO, "sweep", str(sweep), "--out", str(out), "--jobs", "2"],
                             stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 60
        cases: list[int] = []
        while time.monotonic() < deadline and len(cases) < 2:
            time.sleep(0.2)
            cases = children_of(first.pid)
        assert len(cases) == 2, "the case processes did not start"
        second = subprocess.run([*SSTO, "sweep", str(sweep), "--out", str(out)],
                                capture_output=True, text=True, timeout=60)
        assert second.returncode == 2, second.stderr
        assert f"in use by another sweep (pid {first.pid} on" in second.stderr
        assert children_of(first.pid) == cases  # the first sweep runs on undisturbed
        first.kill()  # SIGKILL: no handler runs in the sweep
        first.wait(timeout=10)
        deadline = time.monotonic() + 10
        while time.monotonic() < deadline and any(alive(p) for p in cases):
            time.sleep(0.1)
        assert not any(alive(p) for p in cases), "case processes outlived their sweep"
    finally:
        if first.poll() is None:
            first.kill()
    assert list((out / "results").glob("*.h5")) == []  # stopped before writing a result
    with sweep_lock(out):  # released by the kernel with its holder
        pass


# --- 7: bounded expansion -----------------------------------------------------------------
def _alias_list(levels: int, key: str = "a") -> str:
    """YAML whose list at the last anchor expands to 9**levels items ("billion laughs")."""
    lines = [f'{key}0: &{key}0 ["x", "x", "x", "x", "x", "x", "x", "x", "x"]']
    lines += [f"{key}{k}: &{key}{k} [" + ", ".join([f"*{key}{k - 1}"] * 9) + "]"
              for k in range(1, levels + 1)]
    return "\n".join(lines)


@pytest.mark.parametrize(("body", "field", "says"), [
    ("  target.final_mach: {from: 5, to: 30, steps: 200000000}\n",
     "parameters.target.final_mach.steps", "10000"),
    ("  target.final_mach: {from: 5, to: .inf, step: 1}\n",
     "parameters.target.final_mach.to", "finite"),
    ("  target.final_mach: {from: 5, to: 30, step: 1.0e-9}\n",
     "parameters.target.final_mach", "at most 10000 values"),
    ("  target.final_mach: {from: 21, to: 30, steps: 1000}\n"
     "  initial.mach: {from: 2.5, to: 3.5, steps: 1000}\n"
     "  guidance.update_rate: {from: 1 Hz, to: 10 Hz, steps: 1000}\n",
     "parameters", "1000000000 cases; expected at most 10000"),
])
def test_sweep_expansion_is_counted_before_it_is_built(tmp_path, body, field, says):
    sweep = tmp_path / "s.yaml"
    sweep.write_text(f"base: {SMALL / 'quick.yaml'}\ncommand: reduce\nparameters:\n{body}")
    start = time.monotonic()
    res = runner.invoke(app, ["sweep", str(sweep), "--dry-run"])
    assert res.exit_code == 2, (res.output, res.exception)
    assert f"{sweep}: {field}: " in res.stderr and says in res.stderr, res.stderr
    assert time.monotonic() - start < 10


def test_yaml_alias_bombs_are_refused_in_a_line(tmp_path):
    sweep = tmp_path / "bomb.yaml"  # a list of 9**8 = 43 million values
    sweep.write_text(_alias_list(8) + f"\nbase: {SMALL / 'quick.yaml'}\ncommand: reduce\n"
                     "parameters:\n  target.final_mach: *a8\n")
    assert sweep.stat().st_size < 1000
    case = copy_case(tmp_path, "quick.yaml")  # a description of 9**9 strings
    case.write_text(_alias_list(9, "d") + "\n" + case.read_text().replace(
        "description:", "description: *d9\nx_description:"))
    for argv in (["sweep", str(sweep), "--dry-run"], ["validate", str(case)]):
        start = time.monotonic()
        res = runner.invoke(app, argv)
        assert res.exit_code == 2, (argv, res.output, res.exception)
        assert "expands to more than 100,000 values" in res.stderr
        assert len(res.stderr) < 1000 and time.monotonic() - start < 10


def test_messages_never_render_a_whole_value(tmp_path):
    sweep = tmp_path / "s.yaml"
    sweep.write_text(f"base: {SMALL / 'quick.yaml'}\ncommand: reduce\nparameters:\n"
                     f"  target.final_mach: {{from: '{'9' * 5000} x', to: 30, steps: 3}}\n"
                     f"  initial.mach: {{from: 3, to: [{', '.join(['[1, 2, 3]'] * 3000)}],"
                     " steps: 2}\n")
    res = runner.invoke(app, ["sweep", str(sweep), "--dry-run"])
    assert res.exit_code == 2, (res.output, res.exception)
    assert all(len(line) < 400 for line in res.stderr.splitlines()), res.stderr


# --- 8: physical bounds in the schema -----------------------------------------------------
def validate_edited(tmp_path: Path, old: str, new: str, field: str, says: str) -> str:
    """``ssto validate`` of the quick case with ``old`` replaced: exit 2 naming ``field``."""
    case = copy_case(tmp_path, "quick.yaml")
    case.write_text(case.read_text().replace(old, new))
    assert new in case.read_text()
    res = runner.invoke(app, ["validate", str(case)])
    assert res.exit_code == 2, res.output
    assert f"{case}: {field}: " in res.stderr and says in res.stderr, res.stderr
    return res.stderr


@pytest.mark.parametrize(("old", "new", "field", "says"), [
    ("weight: 280000 lbf", "weight: 90000 lbf", "initial.weight", "dry weight (100000 lbf)"),
    ("final_mach: 21", "final_mach: 1.0e300", "target.final_mach", "30"),
    ("orbit_altitude: 100 nmi", "orbit_altitude: 1.0e308 m", "target.orbit_altitude",
     "at most 35786 km"),
])
def test_values_that_would_crash_a_run_are_refused_by_validate(tmp_path, old, new, field, says):
    validate_edited(tmp_path, old, new, field, says)


def _aero_deck(tmp_path: Path, row: str) -> Path:
    """A vehicle file whose aero deck is a small grid with ``row`` in place of its line 3."""
    import yaml

    rows = [f"{m},{a},{0.05 * a + 0.01},{0.02 + 0.001 * a * a}" for m in (3, 10)
            for a in (0, 6, 12)]
    rows[0] = row
    (tmp_path / "aero.csv").write_text("# aero deck\nmach,alpha_deg,cl,cd\n" + "\n".join(rows))
    data = yaml.safe_load((ROOT / "configs" / "vehicles" / "winged-cone.yaml").read_text())
    data["aero"] = {"model": "aero.csv"}
    (tmp_path / "vehicle.yaml").write_text(yaml.safe_dump(data))
    case = copy_case(tmp_path, "quick.yaml")
    case.write_text(case.read_text().replace(
        (ROOT / "configs" / "vehicles" / "winged-cone.yaml").as_posix(), "vehicle.yaml"))
    return case


@pytest.mark.parametrize(("row", "column", "says"), [
    ("-3,0,0.01,0.02", "mach", "Mach number must be positive"),
    ("3,0,0.01,-0.02", "cd", "drag coefficient must be positive"),
    ("3,0,1e308,0.02", "cl", "not a finite number of at most"),
])
def test_aero_decks_refuse_impossible_values_by_line_and_column(tmp_path, row, column, says):
    case = _aero_deck(tmp_path, row)
    res = runner.invoke(app, ["validate", str(case)])
    assert res.exit_code == 2, (res.output, res.exception)
    assert f"aero.csv, line 3, column '{column}'" in res.stderr and says in res.stderr, res.stderr


def test_a_good_aero_deck_still_validates(tmp_path):
    res = runner.invoke(app, ["validate", str(_aero_deck(tmp_path, "3,0,0.01,0.02")), "-q"])
    assert res.exit_code == 0, res.output


# --- 9: unit slips ------------------------------------------------------------------------
@pytest.mark.parametrize(("old", "new", "field", "says"), [
    ("orbit_altitude: 100 nmi", "orbit_altitude: 100 nm", "target.orbit_altitude",
     "'nm' is the nanometre; write nmi"),
    ("orbit_altitude: 100 nmi", "orbit_altitude: 50 nmi", "target.orbit_altitude",
     "not above the edge of the atmosphere"),
    ("orbit_altitude: 100 nmi", "orbit_altitude: 100 NM", "target.orbit_altitude",
     "did you mean 'nmi'?"),
    ("orbit_altitude: 100 nmi", "orbit_altitude: 100 n.mi.", "target.orbit_altitude",
     "did you mean 'nmi'?"),
    ("dynamic_pressure: {limit: 2000 lbf/ft**2", "dynamic_pressure: {limit: 2000 psf",
     "constraints.dynamic_pressure.limit", "did you mean 'lbf/ft**2'?"),
    ("axial_load: {limit: 1 g0", "axial_load: {limit: 1 g", "constraints.axial_load.limit",
     "'g' is the gram: write g0"),
])
def test_unit_slips_name_the_field_written_and_suggest_the_unit(tmp_path, old, new, field,
                                                                 says):
    assert "atmosphere_edge:" not in validate_edited(tmp_path, old, new, field, says)


def test_the_sweep_file_has_a_json_schema():
    from ssto_cli.batch.sweep import SweepFile

    schema = SweepFile.model_json_schema(by_alias=True)
    assert schema["required"] == ["base", "command", "parameters"]
    assert schema["additionalProperties"] is False
    ends = schema["$defs"]["SweepRange"]["properties"]
    assert ends["from"]["type"] == ["number", "string"]
    assert ends["steps"]["anyOf"][0]["maximum"] == 10_000
