"""Wall time, IPOPT iterations and peak memory of `ssto optimize` on the paper's cases.

Usage: python benchmarks/optimize_bench.py [--repeat 3] [--cases paper-q paper-qa paper-qaQ]

Cold: run_optimize from the automatic initial guess (three terminal-climb starts on the first
mesh, then mesh refinement), the kept checks of earlier solutions removed first
(``ssto_cli.optimal.verification.forget_checks``: each cold run re-integrates its optimum).
Warm: the same case solved again on the converged mesh, IPOPT warm-started from the cold
optimum (primal and dual); its verification is the cold run's, read back when IPOPT ends on
the cold optimum's point (``verification_reused``), as in ``ssto optimize``. Each figure is
the median of --repeat runs; peak memory is the process's maximum resident set size after
all runs of a case (ru_maxrss), so it is an upper bound for one run.
"""

import argparse
import platform
import resource
import statistics
import time
from pathlib import Path

from ssto_cli.io.cases import load_case
from ssto_cli.optimal.optimize import run_optimize
from ssto_cli.optimal.verification import forget_checks

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--cases", nargs="+", default=["paper-q", "paper-qa", "paper-qaQ"])
    ap.add_argument("--neighbour", action="store_true",
                    help="also time paper-qaQ warm-started from the paper-qa optimum")
    args = ap.parse_args()
    print(f"machine: {platform.processor() or platform.machine()}, {platform.system()}, "
          f"python {platform.python_version()}")
    print("| case | cold wall (s) | cold IPOPT iterations | warm wall (s) | warm IPOPT iterations "
          "| final nodes | peak RSS (MiB) |")
    print("|---|---|---|---|---|---|---|")
    for name in args.cases:
        case = load_case(ROOT / "configs" / f"{name}.yaml").case
        cold_t, cold_i, warm_t, warm_i = [], [], [], []
        nodes = 0
        for _ in range(args.repeat):
            forget_checks()
            t0 = time.perf_counter()
            cold = run_optimize(case)
            cold_t.append(time.perf_counter() - t0)
            cold_i.append(cold.solution.iterations)
            t0 = time.perf_counter()
            warm = run_optimize(case, warm=cold.solution)
            warm_t.append(time.perf_counter() - t0)
            warm_i.append(warm.solution.iterations)
            nodes = sum(len(m) for m in cold.solution.meshes)
        rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
        print(f"| {name} | {statistics.median(cold_t):.1f} | {statistics.median(cold_i):.0f} | "
              f"{statistics.median(warm_t):.1f} | {statistics.median(warm_i):.0f} | {nodes} | "
              f"{rss:.0f} |", flush=True)
    if args.neighbour:
        neighbour(args.repeat)


def neighbour(repeat: int = 3) -> None:
    """paper-qaQ warm-started from the paper-qa optimum (primal guess, no multi-start)."""
    from ssto_cli import ocp

    qa = run_optimize(load_case(ROOT / "configs" / "paper-qa.yaml").case)
    guesses = [ocp.PhaseGuess.from_phase_solution(p) for p in qa.solution.phases]
    case = load_case(ROOT / "configs" / "paper-qaQ.yaml").case
    t, it = [], []
    for _ in range(repeat):
        t0 = time.perf_counter()
        o = run_optimize(case, guesses=guesses)
        t.append(time.perf_counter() - t0)
        it.append(o.solution.iterations)
    print(f"paper-qaQ from the paper-qa optimum: {statistics.median(t):.1f} s, "
          f"{statistics.median(it):.0f} IPOPT iterations (median of {repeat}); "
          f"success {o.success}, mass in orbit {o.mass_in_orbit:,.0f} kg")


if __name__ == "__main__":
    main()
