"""Cost of the slow control and of the reduced-order trajectory, against an earlier version.

Usage:
    python benchmarks/reduce_bench.py [--repeat 5] [--baseline DIR] [--guide] [--optimize]

Prints the load average before and after, then medians over ``--repeat`` runs of:

* in one process: one slow-control search (Eq. 21 at one (E, m), all candidates; the median
  over 20 points along the paper-qaQ ascent, each timed over 5 calls; and its CPU time, the
  mean over the 20 points, less disturbed by other load) and the whole slow
  trajectory (``reduced_trajectory``, 240 energy steps) at order 0 and 1, wall and CPU time,
  with the fuel to M 21;
* whole processes: ``ssto reduce configs/paper-qaQ.yaml --order 0`` and ``--order 1``; with
  ``--guide`` also ``ssto guide configs/paper-tracker.yaml`` with an empty slow-trajectory
  cache (``SSTO_CACHE_DIR`` a fresh directory) and with the entry of the previous run, with the
  guided fuel to M 21.

``--baseline DIR`` names a source tree of another version (for example
``git archive <commit> | tar -x -C DIR``): each figure is then measured for it too, the two
versions run alternately (the same load on both), and the ratio is printed. ``--optimize``
adds ``run_optimize`` on paper-qaQ from its automatic guess against from the first-order slow
trajectory plus a straight climb (IPOPT iterations and wall time; minutes).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
QAQ = Path("configs") / "paper-qaQ.yaml"
TRACKER = Path("configs") / "paper-tracker.yaml"
"""Case files, relative to the tree that runs them (each version reads its own)."""

PROBE = r"""
import json, statistics, sys, time
from pathlib import Path
import numpy as np
from ssto_cli.io.cases import load_case
from ssto_cli.model.atmosphere import standard_atmosphere
from ssto_cli.model.dynamics import AscentModel
from ssto_cli.reduced.reduce import reduced_trajectory
from ssto_cli.reduced.slow import slow_control

case = load_case(Path(sys.argv[1])).case
model = AscentModel(case.vehicle, standard_atmosphere())
out = {}
for order in (0, 1):
    c0, w0 = time.process_time(), time.perf_counter()
    rt = reduced_trajectory(case, model, order=order)
    out[f"march{order}_wall"] = time.perf_counter() - w0
    out[f"march{order}_cpu"] = time.process_time() - c0
    a = rt.arrays
    m21 = float(np.interp(case.target.final_mach, a["mach"], a["mass"]))
    out[f"fuel{order}"] = float(a["mass"][0] - m21)
calls, cpu = [], []
rng = (0.5 * case.initial.altitude, case.target.atmosphere_edge)
for k in np.linspace(0, len(a["energy"]) - 1, 20).astype(int):
    slow_control(model, case.constraints, a["energy"][k], a["mass"][k], rng)
    c0, t0 = time.process_time(), time.perf_counter()
    for _ in range(5):
        slow_control(model, case.constraints, a["energy"][k], a["mass"][k], rng)
    calls.append((time.perf_counter() - t0) / 5)
    cpu.append((time.process_time() - c0) / 5)
out["search"] = statistics.median(calls)
out["search_cpu"] = sum(cpu) / len(cpu)
print(json.dumps(out))
"""


def load() -> str:
    return " ".join(f"{x:.2f}" for x in os.getloadavg())


def env_for(tree: Path | None, cache: str | None = None) -> dict[str, str]:
    """The environment of a run of ``tree`` (its directory is also the run's, so that it is
    the first on ``sys.path``)."""
    env = dict(os.environ)
    if tree is not None:
        env["PYTHONPATH"] = str(tree) + os.pathsep + env.get("PYTHONPATH", "")
    if cache is not None:
        env["SSTO_CACHE_DIR"] = cache
    return env


def probe(tree: Path | None) -> dict:
    res = subprocess.run([sys.executable, "-c", PROBE, str(QAQ)],
                         env=env_for(tree), capture_output=True, text=True, cwd=tree or ROOT)
    if res.returncode != 0:
        raise RuntimeError(f"the probe of {tree or ROOT} failed:\n{res.stderr}")
    return json.loads(res.stdout.strip().splitlines()[-1])


def command(tree: Path | None, args: list[str], out: Path, cache: str | None = None) -> float:
    t0 = time.perf_counter()
    res = subprocess.run([sys.executable, "-m", "ssto_cli", *args, "--out", str(out), "-q"],
                         env=env_for(tree, cache), cwd=tree or ROOT, capture_output=True,
                         text=True)
    if res.returncode != 0:
        raise RuntimeError(f"ssto {' '.join(args)} in {tree or ROOT} failed:\n{res.stderr}")
    return time.perf_counter() - t0


def fuel_of(path: Path) -> float:
    from ssto_cli.io.results import read_result, summary_json

    return float(summary_json(read_result(path), path)["fuel_to_mach21_kg"])


def row(name: str, unit: str, now: list[float], before: list[float] | None, scale: float = 1.0,
        fmt: str = ".2f") -> None:
    m = statistics.median(now) * scale
    text = f"{name}: {m:{fmt}} {unit}"
    if before:
        b = statistics.median(before) * scale
        text += f" (before {b:{fmt}} {unit}, {b / m:.1f} x faster)"
    print(text, flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--baseline", type=Path, default=None,
                    help="source tree of the version to compare with")
    ap.add_argument("--guide", action="store_true", help="also time ssto guide paper-tracker")
    ap.add_argument("--optimize", action="store_true",
                    help="also the optimizer from its automatic guess and from the slow one")
    args = ap.parse_args()
    print(f"machine: {platform.machine()}, {platform.system()}, {os.cpu_count()} CPUs, "
          f"python {platform.python_version()}")
    print(f"load average before: {load()}", flush=True)
    trees: dict[str, Path | None] = {"now": None}
    if args.baseline is not None:
        trees["before"] = args.baseline.resolve()
    probes: dict[str, list[dict]] = {k: [] for k in trees}
    wall: dict[str, dict[str, list[float]]] = {k: {} for k in trees}
    fuels: dict[str, dict[str, float]] = {k: {} for k in trees}
    with tempfile.TemporaryDirectory() as tmp:
        d = Path(tmp)
        for _ in range(args.repeat):
            for name, tree in trees.items():  # the versions alternately: the same load on both
                probes[name].append(probe(tree))
                for order in (0, 1):
                    out = d / f"{name}-r{order}.h5"
                    wall[name].setdefault(f"reduce{order}", []).append(command(
                        tree, ["reduce", str(QAQ), "--order", str(order)], out))
                    fuels[name][f"reduce{order}"] = fuel_of(out)
                if args.guide:
                    cache = tempfile.mkdtemp(dir=d)
                    out = d / f"{name}-guide.h5"
                    wall[name].setdefault("guide_cold", []).append(command(
                        tree, ["guide", str(TRACKER)], out, cache))
                    fuels[name]["guide"] = fuel_of(out)
                    wall[name].setdefault("guide_cached", []).append(command(
                        tree, ["guide", str(TRACKER)], out, cache))
                    fuels[name]["guide_cached"] = fuel_of(out)
    before = "before" if "before" in trees else None

    def figures(key: str) -> tuple[list[float], list[float] | None]:
        now = [p[key] for p in probes["now"]]
        return now, [p[key] for p in probes[before]] if before else None

    print(f"\nmedians of {args.repeat} runs")
    row("one slow-control search", "ms", *figures("search"), scale=1e3)
    if all("search_cpu" in p for ps in probes.values() for p in ps):
        row("one slow-control search, CPU (mean of the 20 points)", "ms",
            *figures("search_cpu"), scale=1e3)
    for order in (0, 1):
        row(f"slow trajectory, order {order}, 240 steps, wall", "s", *figures(f"march{order}_wall"))
        row(f"slow trajectory, order {order}, 240 steps, CPU", "s", *figures(f"march{order}_cpu"))
    for key, label in (("reduce0", "ssto reduce configs/paper-qaQ.yaml --order 0"),
                       ("reduce1", "ssto reduce configs/paper-qaQ.yaml --order 1"),
                       ("guide_cold", "ssto guide configs/paper-tracker.yaml, empty cache"),
                       ("guide_cached", "ssto guide configs/paper-tracker.yaml, cached slow "
                                        "trajectory")):
        if key in wall["now"]:
            row(f"{label}, whole process", "s", wall["now"][key],
                wall[before][key] if before else None)
    for name in trees:
        p = probes[name][-1]
        print(f"{name}: fuel to M 21, in process: order 0 {p['fuel0']:.3f} kg, order 1 "
              f"{p['fuel1']:.3f} kg; from the result files: "
              + ", ".join(f"{k} {v:.3f} kg" for k, v in fuels[name].items()))
    print(f"load average after: {load()}")
    if args.optimize:
        optimize_from_slow(args.repeat)


def optimize_from_slow(repeat: int) -> None:
    """run_optimize on paper-qaQ from its automatic guess and from the slow trajectory."""
    from ssto_cli.io.cases import load_case
    from ssto_cli.model.atmosphere import standard_atmosphere
    from ssto_cli.model.dynamics import AscentModel
    from ssto_cli.optimal import ascent
    from ssto_cli.optimal.optimize import run_optimize
    from ssto_cli.reduced.reduce import reduced_trajectory

    case = load_case(ROOT / "configs" / "paper-qaQ.yaml").case
    model = AscentModel(case.vehicle, standard_atmosphere())
    a = reduced_trajectory(case, model, order=1).arrays
    prob = ascent.build_ascent(case, model)
    guesses = ascent.guess_with_climb(prob, a["time"], a["speed"], a["flight_path_angle"],
                                      a["altitude"], a["mass"], a["alpha"], a["mode"])
    cold_t, cold_i, warm_t, warm_i = [], [], [], []
    for _ in range(repeat):
        t0 = time.perf_counter()
        cold = run_optimize(case)
        cold_t.append(time.perf_counter() - t0)
        cold_i.append(cold.solution.iterations)
        t0 = time.perf_counter()
        warm = run_optimize(case, guesses=guesses)
        warm_t.append(time.perf_counter() - t0)
        warm_i.append(warm.solution.iterations)
    print(f"optimize paper-qaQ from its automatic guess: {statistics.median(cold_t):.1f} s, "
          f"{statistics.median(cold_i):.0f} IPOPT iterations, mass in orbit "
          f"{cold.mass_in_orbit:,.0f} kg, success {cold.success}")
    print(f"optimize paper-qaQ from the slow trajectory: {statistics.median(warm_t):.1f} s, "
          f"{statistics.median(warm_i):.0f} IPOPT iterations, mass in orbit "
          f"{warm.mass_in_orbit:,.0f} kg, success {warm.success}")
    print(f"load average after: {load()}")


if __name__ == "__main__":
    main()
