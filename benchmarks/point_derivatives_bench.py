"""CPU time of getting the optimizer's compiled per-point derivatives when they are cached.

Usage: python benchmarks/point_derivatives_bench.py OLD_TREE [--repeat 4]

OLD_TREE is an unpacked earlier version of the repository (``git archive REV | tar -x -C
DIR``). In a fresh process per run, alternately between the two trees, with one directory of
compiled functions shared by both and filled by an untimed run of each first: the phases of
``configs/paper-qaQ.yaml`` built, then ``ssto_cli.ocp.hessian.point_functions`` of each
phase's point function with the compiler ``ssto optimize`` uses (the libraries found and
loaded). Prints each run's CPU time (``process_time``) of that call, the medians and their
ratio, a checksum of the loaded Jacobians' values at one point per tree (equal when the
functions are), and the load average before and after.
"""

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

NEW = Path(__file__).resolve().parents[1]

RUN = r"""
import time
import numpy as np
from ssto_cli.io.cases import load_case
from ssto_cli.model.atmosphere import standard_atmosphere
from ssto_cli.model.dynamics import AscentModel
from ssto_cli.ocp import hessian
from ssto_cli.optimal import ascent
from ssto_cli.optimal.optimize import solver_options
case = load_case("configs/paper-qaQ.yaml").case
ap = ascent.build_ascent(case, AscentModel(case.vehicle, standard_atmosphere()))
fns = [ph.functions()["all"] for ph in ap.problem.phases]
compiler = solver_options(case).point_compiler
t0 = time.process_time()
pairs = [hessian.point_functions(fn, compiler) for fn in fns]
cpu = time.process_time() - t0
check = [float(np.sum(np.asarray(j(np.linspace(0.1, 1.0, j.size1_in(0)))[1]))) for j, _ in pairs]
print(cpu, repr(check))
"""


def _run(tree: Path, native: Path) -> tuple[float, str]:
    env = {**os.environ, "PYTHONPATH": str(tree), "SSTO_NATIVE_DIR": str(native)}
    out = subprocess.run([sys.executable, "-c", RUN], cwd=tree, check=True, text=True,
                         capture_output=True, env=env)
    cpu, check = out.stdout.strip().split(" ", 1)
    return float(cpu), check


def _load() -> str:
    return "load average " + " ".join(f"{x:.2f}" for x in os.getloadavg())


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("old", type=Path)
    ap.add_argument("--repeat", type=int, default=4)
    args = ap.parse_args()
    trees = {"earlier": args.old.resolve(), "this": NEW}
    print(_load())
    with tempfile.TemporaryDirectory() as tmp:
        native = Path(tmp)
        for tree in trees.values():
            _run(tree, native)  # compiles what the tree's names are not found for
        times: dict[str, list[float]] = {k: [] for k in trees}
        checks: dict[str, str] = {}
        for _ in range(args.repeat):
            for name, tree in trees.items():
                cpu, checks[name] = _run(tree, native)
                times[name].append(cpu)
                print(f"{name}: {cpu:.3f} s of CPU")
    med = {k: statistics.median(v) for k, v in times.items()}
    print(f"medians: earlier {med['earlier']:.3f} s, this {med['this']:.3f} s, "
          f"ratio {med['this'] / med['earlier']:.2f}")
    print(f"checksums: earlier {checks['earlier']}, this {checks['this']}")
    print(_load())


if __name__ == "__main__":
    main()
