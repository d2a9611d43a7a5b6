"""The commands' fixed cost, whole process, in wall time and in CPU time: two trees alternately.

Usage: python benchmarks/fixed_cost_bench.py OLD_TREE [--repeat 5] [--only NAME ...]

For each command, alternately between OLD_TREE and this tree, ``--repeat`` times, the whole
process (interpreter start, imports, the case, the work, the result file) is timed by the wall
clock and by its CPU time (user + system, ``resource.getrusage(RUSAGE_CHILDREN)`` around the
child). On a loaded machine the wall time of a process grows with the load while its CPU
time does not, or much less: the CPU times and their ratio are the figures to compare there.

Each command runs as the ``ssto`` console script runs it (``ssto_cli.cli.main``).

* ``validate``: ``ssto validate configs/paper-qaQ.yaml`` (the case loaded and printed);
* ``startup``: a process that imports the CLI and the modules of ``reduce`` and loads the
  case as the command does, then exits (as ``benchmarks/startup_bench.py``);
* ``reduce1``: ``ssto reduce configs/paper-qaQ.yaml --order 1``;
* ``optimize-warm``: ``ssto optimize configs/paper-qaQ.yaml --warm-start R.h5``, R.h5 this
  tree's converged result of the case (computed once, untimed: no IPOPT iteration is left).

Every process runs with one cache directory (``SSTO_CACHE_DIR``, a temporary directory)
that holds the fitted splines and the compiled code (filled by untimed runs of both trees)
and no slow trajectory, as ``benchmarks/commands_versions_bench.py`` runs them. Prints each
run, then per command the medians and their ratios (this / earlier), and the load average
before and after. OLD_TREE is an earlier version of the repository (a ``git worktree add
--detach``, or ``git archive REV | tar -x -C DIR``), run with the same Python through
PYTHONPATH.
"""

import argparse
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

NEW = Path(__file__).resolve().parents[1]
CASE = "configs/paper-qaQ.yaml"
_CLI = ["-c", "from ssto_cli.cli import main; main()"]  # as the console script
_STARTUP = ("from ssto_cli.cli import app; from ssto_cli.io.cases import load_case; "
            f"load_case({CASE!r}); import ssto_cli.reduced.result, ssto_cli.io.results")

COMMANDS = {
    "validate": [*_CLI, "validate", CASE],
    "startup": ["-c", _STARTUP],
    "reduce1": [*_CLI, "reduce", CASE, "--order", "1", "-q"],
    "optimize-warm": [*_CLI, "optimize", CASE, "-q", "--warm-start"],
}


def _load() -> str:
    la = os.getloadavg()
    return f"load average {la[0]:.2f} {la[1]:.2f} {la[2]:.2f}"


def _cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def _run(tree: Path, argv: list[str], cache: Path) -> tuple[float, float]:
    """Wall and CPU seconds of one process; raise if it fails."""
    c0, t0 = _cpu(), time.perf_counter()
    done = subprocess.run([sys.executable, *argv], cwd=tree, capture_output=True, text=True,
                          env={**os.environ, "PYTHONPATH": str(tree),
                               "SSTO_CACHE_DIR": str(cache)}, check=False)
    wall, cpu = time.perf_counter() - t0, _cpu() - c0
    if done.returncode != 0:
        raise SystemExit(f"{argv} failed in {tree}:\n{done.stderr[-2000:]}")
    return wall, cpu


def _argv(name: str, tmp: Path, tree_name: str) -> list[str]:
    argv = list(COMMANDS[name])
    if name == "optimize-warm":
        argv.append(str(tmp / "converged.h5"))
    if name in ("reduce1", "optimize-warm"):
        argv += ["--out", str(tmp / f"{tree_name}-{name}.h5")]
    return argv


def _keep_compiled_only(cache: Path) -> None:
    """Remove the cache's slow-trajectory entries, keep the fits and the compiled code."""
    for entry in cache.glob("*"):
        if entry.is_file():
            entry.unlink()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("old", type=Path)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--only", nargs="*", choices=list(COMMANDS), default=list(COMMANDS))
    args = ap.parse_args()
    trees = {"earlier": args.old.resolve(), "this": NEW}
    print(_load(), flush=True)
    walls: dict[tuple[str, str], list[float]] = {}
    cpus: dict[tuple[str, str], list[float]] = {}
    with tempfile.TemporaryDirectory() as tmp_name:
        tmp = Path(tmp_name)
        cache = tmp / "cache"
        # untimed: the converged result, the compiled code and the fits of both trees
        _run(NEW, [*_CLI, "optimize", CASE, "-q", "--out", str(tmp / "converged.h5")], cache)
        for tree_name, tree in trees.items():
            for name in args.only:
                _run(tree, _argv(name, tmp, tree_name), cache)
        _keep_compiled_only(cache)
        for name in args.only:
            for _ in range(args.repeat):
                for tree_name, tree in trees.items():
                    wall, cpu = _run(tree, _argv(name, tmp, tree_name), cache)
                    _keep_compiled_only(cache)
                    walls.setdefault((name, tree_name), []).append(wall)
                    cpus.setdefault((name, tree_name), []).append(cpu)
                    print(f"{name} {tree_name}: wall {wall:.3f} s, CPU {cpu:.3f} s; {_load()}",
                          flush=True)
    print("| command | wall earlier (s) | wall this (s) | ratio | CPU earlier (s) | "
          "CPU this (s) | ratio |")
    print("|---|---|---|---|---|---|---|")
    for name in args.only:
        w_old, w_new = (statistics.median(walls[(name, t)]) for t in trees)
        c_old, c_new = (statistics.median(cpus[(name, t)]) for t in trees)
        print(f"| {name} | {w_old:.3f} | {w_new:.3f} | {w_new / w_old:.2f} | {c_old:.3f} | "
              f"{c_new:.3f} | {c_new / c_old:.2f} |")
    print(_load())


if __name__ == "__main__":
    main()
