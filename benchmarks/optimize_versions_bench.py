"""`ssto optimize` cold and warm: this source tree against an earlier one, run alternately.

Usage: python benchmarks/optimize_versions_bench.py OLD_TREE [--case paper-qaQ] [--repeat 3]
       [--from RESULT.h5]

OLD_TREE is an unpacked earlier version of the repository (``git archive REV | tar -x -C
DIR``), run with the same Python through PYTHONPATH. For each tree, alternately, --repeat
times: the whole process ``ssto optimize configs/CASE.yaml`` (cold: interpreter start, imports,
the multi-start, refinement, verification, the result file); the whole process ``ssto optimize
configs/CASE.yaml --warm-start COLD.h5`` started from that cold result (``--warm-start``); and
in one process a cold ``run_optimize`` followed by the warm one on its converged mesh (IPOPT
warm-started with the cold optimum's primal and dual values; the figure docs/benchmarks.md
calls warm). Each cold run starts with the optimizer's kept checks removed
(``ssto_cli.optimal.verification.forget_checks``, in a tree that has them), so that it
re-integrates its optimum; a warm run reads the cold run's back when it ends on its point.
With ``--from RESULT.h5`` (a result of the case, e.g. of an earlier cold run)
only the ``--warm-start`` process is timed, both trees starting from that result. Prints
each run, the medians of the wall and the CPU times (user + system of the process; under
load the wall time is mostly waiting for a core), the ratios (this / earlier, and
warm-start / cold within each tree), the fuel to M 21 of each run, and the load average
before and after.
"""

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

NEW = Path(__file__).resolve().parents[1]

FORGET = """
try:  # a cold run re-integrates its optimum: the kept checks removed (a tree that keeps them)
    from ssto_cli.optimal.verification import forget_checks
    forget_checks()
except ImportError:
    pass
"""

INNER = FORGET + """
import sys, time
from pathlib import Path
from ssto_cli.io.cases import load_case
from ssto_cli.optimal.optimize import run_optimize
case = load_case(Path(sys.argv[1])).case
cold = run_optimize(case)
t0 = time.perf_counter()
warm = run_optimize(case, warm=cold.solution)
print(time.perf_counter() - t0, warm.success)
"""


def _load() -> str:
    la = os.getloadavg()
    return f"load average {la[0]:.2f} {la[1]:.2f} {la[2]:.2f}"


def _env(tree: Path) -> dict[str, str]:
    return {**os.environ, "PYTHONPATH": str(tree)}


def _fuel(tree: Path, out: Path) -> float:
    js = subprocess.run([sys.executable, "-c", "from ssto_cli.cli import app; app()", "show",
                         str(out), "--json"], env=_env(tree), capture_output=True, text=True,
                        cwd=tree).stdout
    return json.loads(js)["fuel_to_mach21_kg"]


def _cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def cold(tree: Path, case: str, out: Path, *extra: str) -> tuple[float, float, float]:
    """(wall, CPU, fuel to M 21) of one whole ``ssto optimize`` process."""
    if "--warm-start" not in extra:
        subprocess.run([sys.executable, "-c", FORGET], env=_env(tree), check=True, cwd=tree)
    c0, t0 = _cpu(), time.perf_counter()
    subprocess.run([sys.executable, "-c", "from ssto_cli.cli import app; app()", "optimize",
                    str(tree / "configs" / f"{case}.yaml"), "--out", str(out), "-q", *extra],
                   env=_env(tree), check=False, cwd=tree)
    wall, cpu = time.perf_counter() - t0, _cpu() - c0
    return wall, cpu, _fuel(tree, out)


def warm(tree: Path, case: str) -> float:
    res = subprocess.run([sys.executable, "-c", INNER, str(tree / "configs" / f"{case}.yaml")],
                         env=_env(tree), capture_output=True, text=True, check=True, cwd=tree)
    return float(res.stdout.split()[0])


def warm_start_only(trees: dict[str, Path], case: str, start: Path, repeat: int) -> None:
    """Only the whole ``--warm-start`` process from ``start``, the trees alternately."""
    rows: dict[str, dict[str, list[float]]] = {k: {"wall": [], "cpu": [], "fuel": []}
                                               for k in trees}
    print(f"{_load()}; starting from {start}, fuel to M 21 {_fuel(NEW, start):.4f} kg",
          flush=True)
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(repeat):
            for name, tree in trees.items():
                wall, cpu, fuel = cold(tree, case, Path(tmp) / f"{name}{i}.h5",
                                       "--warm-start", str(start))
                for k, v in zip(("wall", "cpu", "fuel"), (wall, cpu, fuel), strict=True):
                    rows[name][k].append(v)
                print(f"{name}: --warm-start {wall:.2f} s ({cpu:.2f} s CPU), fuel {fuel:.4f} kg; "
                      f"{_load()}", flush=True)
    print(f"\nmedians of {repeat}, case {case}")
    print("| tree | --warm-start, whole process (s) | --warm-start CPU (s) | fuel to M 21 (kg) |")
    print("|---|---|---|---|")
    med = {n: {k: statistics.median(v) for k, v in r.items()} for n, r in rows.items()}
    for name, m in med.items():
        runs = ", ".join(f"{c:.2f}" for c in rows[name]["cpu"])
        print(f"| {name} | {m['wall']:.2f} | {m['cpu']:.2f} ({runs}) | "
              f"{rows[name]['fuel'][0]:.4f} |")
    a, b = med["earlier"], med["this"]
    print(f"this / earlier: --warm-start {b['wall'] / a['wall']:.3f} (CPU "
          f"{b['cpu'] / a['cpu']:.3f}); {_load()}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("old", type=Path)
    ap.add_argument("--case", default="paper-qaQ")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--from", dest="start", type=Path, default=None,
                    help="time only --warm-start from this result")
    args = ap.parse_args()
    trees = {"earlier": args.old.resolve(), "this": NEW}
    if args.start is not None:
        warm_start_only(trees, args.case, args.start.resolve(), args.repeat)
        return
    keys = ("cold", "warm_start", "warm", "fuel", "fuel_warm_start", "cold_cpu", "warm_start_cpu")
    rows: dict[str, dict[str, list[float]]] = {k: {c: [] for c in keys} for k in trees}
    print(_load(), flush=True)
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(args.repeat):
            for name, tree in trees.items():
                r = rows[name]
                out = Path(tmp) / f"{name}{i}.h5"
                wall, cpu, fuel = cold(tree, args.case, out)
                r["cold"].append(wall)
                r["cold_cpu"].append(cpu)
                r["fuel"].append(fuel)
                wall_ws, cpu_ws, fuel_ws = cold(tree, args.case, Path(tmp) / f"{name}{i}-ws.h5",
                                                "--warm-start", str(out))
                r["warm_start"].append(wall_ws)
                r["warm_start_cpu"].append(cpu_ws)
                r["fuel_warm_start"].append(fuel_ws)
                r["warm"].append(warm(tree, args.case))
                print(f"{name}: cold {wall:.2f} s ({cpu:.2f} s CPU), --warm-start {wall_ws:.2f} s "
                      f"({cpu_ws:.2f} s CPU), warm {r['warm'][-1]:.2f} s, fuel {fuel:.4f} kg "
                      f"(warm-start {fuel_ws:.4f}); {_load()}", flush=True)
    med = {name: {k: statistics.median(v) for k, v in r.items()} for name, r in rows.items()}
    print(f"\nmedians of {args.repeat}, case {args.case}")
    print("| tree | cold, whole process (s) | cold CPU (s) | --warm-start, whole process (s) "
          "| --warm-start CPU (s) | warm-start / cold | warm in process (s) | fuel to M 21 (kg) "
          "| fuel, --warm-start (kg) |")
    print("|---|---|---|---|---|---|---|---|---|")
    for name, m in med.items():
        print(f"| {name} | {m['cold']:.2f} | {m['cold_cpu']:.2f} | {m['warm_start']:.2f} | "
              f"{m['warm_start_cpu']:.2f} | {m['warm_start'] / m['cold']:.3f} | {m['warm']:.2f} "
              f"| {rows[name]['fuel'][0]:.4f} | {rows[name]['fuel_warm_start'][0]:.4f} |")
    a, b = med["earlier"], med["this"]
    print(f"this / earlier: cold {b['cold'] / a['cold']:.3f} (CPU "
          f"{b['cold_cpu'] / a['cold_cpu']:.3f}), --warm-start "
          f"{b['warm_start'] / a['warm_start']:.3f} (CPU "
          f"{b['warm_start_cpu'] / a['warm_start_cpu']:.3f}), warm {b['warm'] / a['warm']:.3f}; "
          f"fuel difference {(rows['this']['fuel'][0] / rows['earlier']['fuel'][0] - 1):.2e} "
          "relative")
    print(_load())


if __name__ == "__main__":
    main()
