"""Wall and CPU time of the default test run: serially against pytest-xdist workers, interleaved.

Usage: python benchmarks/test_wall_bench.py [--repeat 2] [--workers 2] [--tree DIR ...]
       [--modes serial,load,loadscope,loadgroup] [--cold]

Runs the default suite (``pytest -q``, the slow cases deselected as in ``make test``) in each
of the chosen modes: ``serial`` (``-p no:xdist``), ``load`` (``-n WORKERS``: tests dealt out
one by one, so a module's fixtures are built on each worker), ``loadscope`` (``-n WORKERS
--dist loadscope``: a module's tests on one worker) and ``loadgroup`` (``-n WORKERS --dist
loadgroup --no-loadscope-reorder``, as ``make test`` runs now: the tests that share a module
fixture on one worker, the long ones dealt out first, tests/conftest.py), alternating,
--repeat times each, and prints the median wall time of each with the load average before
and after, and the median CPU time of each (user plus system time of the pytest process and
all its descendants: the workers and the ``ssto`` subprocesses; on a loaded machine the
steadier figure, and on two idle cores the wall time of a balanced ``-n 2`` run is about half
of it plus the start-up). ``--tree`` runs the tests of another checkout of the project (put
first on PYTHONPATH, so that its code, not the installed one, is what runs; the case
subprocesses inherit it): a copy taken with ``git archive`` keeps the figures independent of
edits made meanwhile. Given more than once, the trees are run in turn (old and new side by side);
``--tree DIR:MODES`` runs that tree in its own modes only (such as ``--tree old:load --tree
new:loadgroup``, each commit as its ``make test`` ran it). ``--cold`` runs each as a fresh
clone on a fresh machine would (as CI does): ``XDG_CACHE_HOME`` an empty directory of the run's
own, and the tree's ``.pytest_cache`` (where earlier versions kept the compiled functions) and
``tests/__pycache__`` (the rewritten test modules) deleted first; without it, what the
runs keep between them is kept (warm).
"""

import argparse
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def load() -> str:
    return " ".join(f"{x:.2f}" for x in os.getloadavg())


def children_cpu() -> float:
    """User plus system time of this process's waited-for descendants so far, s."""
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def run(tree: Path, extra: list[str], cold: bool) -> tuple[float, float, str]:
    """Wall and CPU time of one run of the suite, s, and its outcome."""
    env = dict(os.environ, PYTHONPATH=f"{tree}{os.pathsep}{os.environ.get('PYTHONPATH', '')}")
    with tempfile.TemporaryDirectory(prefix="test-wall-cache-") as fresh:
        if cold:
            env["XDG_CACHE_HOME"] = fresh
            for kept in (tree / ".pytest_cache", tree / "tests" / "__pycache__"):
                shutil.rmtree(kept, ignore_errors=True)
        cpu0, t0 = children_cpu(), time.perf_counter()
        res = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
                              *extra], cwd=tree, env=env, capture_output=True, text=True)
        wall, cpu = time.perf_counter() - t0, children_cpu() - cpu0
    last = (res.stdout.strip().splitlines() or ["(no output)"])[-1]
    return wall, cpu, f"exit {res.returncode}: {last}"


MODES = {"serial": ["-p", "no:xdist"], "load": ["-n", "{w}"],
         "loadscope": ["-n", "{w}", "--dist", "loadscope"],
         "loadgroup": ["-n", "{w}", "--dist", "loadgroup", "--no-loadscope-reorder"]}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--workers", default="2")
    ap.add_argument("--tree", action="append")
    ap.add_argument("--modes", default="serial,load,loadscope")
    ap.add_argument("--cold", action="store_true",
                    help="each run with empty caches, as a fresh clone on a fresh machine")
    args = ap.parse_args()
    trees = []
    for spec in args.tree or [str(ROOT)]:
        where, _, modes = spec.partition(":")
        trees.append((Path(where).resolve(), (modes or args.modes).split(",")))
    configs = {}
    for tree, modes in trees:
        for mode in modes:
            name = f"{mode}" if len(trees) == 1 else f"{tree.name} {mode}"
            configs[name] = (tree, [a.format(w=args.workers) for a in MODES[mode]])
    walls: dict[str, list[float]] = {k: [] for k in configs}
    cpus: dict[str, list[float]] = {k: [] for k in configs}
    print(f"load average before: {load()}" + (" (cold: empty caches)" if args.cold else ""),
          flush=True)
    for k in range(args.repeat):
        for name, (tree, extra) in configs.items():
            wall, cpu, outcome = run(tree, extra, args.cold)
            walls[name].append(wall)
            cpus[name].append(cpu)
            print(f"run {k + 1} {name}: {wall:.1f} s, CPU {cpu:.1f} s ({outcome}); "
                  f"load {load()}", flush=True)
    print(f"load average after: {load()}")
    base = statistics.median(next(iter(walls.values())))
    base_cpu = statistics.median(next(iter(cpus.values())))
    first = next(iter(walls))
    for name, w in walls.items():
        m, c = statistics.median(w), statistics.median(cpus[name])
        print(f"{name:32s} median {m:6.1f} s over {len(w)} runs  ({base / m:.2f}x {first}); "
              f"CPU {c:6.1f} s ({c / base_cpu:.2f} of {first}'s)")


if __name__ == "__main__":
    main()
