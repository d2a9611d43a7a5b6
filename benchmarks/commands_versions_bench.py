"""The main commands, whole process: this source tree against an earlier one, run alternately.

Usage: python benchmarks/commands_versions_bench.py OLD_TREE [--repeat 3] [--only NAME ...]

OLD_TREE is an unpacked earlier version of the repository (``git archive REV | tar -x -C
DIR``), run with the same Python through PYTHONPATH. For each command, alternately between the
two trees, --repeat times, the whole process is timed (interpreter start, imports, the work and
the result file):

* ``optimize``: ``ssto optimize configs/paper-qaQ.yaml``, cold (automatic starts), with a
  cache directory that holds the compiled code (the optimizer's per-point derivatives and the
  slow control, built by an untimed run first) and the fitted splines, nothing else;
* ``optimize-off``: the same with the disk cache off (``SSTO_CACHE_DIR=off``: the per-point
  derivatives in CasADi's virtual machine);
* ``optimize-warm``: the same warm-started on this tree's converged result of the case
  (``--warm-start``, computed once untimed: no IPOPT iteration is left to do), with a cache
  directory that holds the fitted splines and the compiled code (as ``reduce0``) and the
  check of the converged result that its run kept (``verification``: a tree that reads it
  back does not re-integrate the same solution, ``verification_reused``); the other
  commands run without any kept check;
* ``reduce0`` and ``reduce1``: ``ssto reduce configs/paper-qaQ.yaml --order 0|1``, with a
  cache directory that holds the compiled slow control (its ``native`` subdirectory, built
  by an untimed run first) and nothing else, as on any machine after the first run;
* ``reduce1-off``: ``--order 1`` with the disk cache off (``SSTO_CACHE_DIR=off``: the slow
  control in CasADi's virtual machine, nothing compiled);
* ``guide``: ``ssto guide configs/paper-tracker.yaml``, the slow trajectory computed in the
  run (its cache entries removed before each run; the compiled slow control and the
  guidance's compiled functions kept, each tree's compiled by an untimed run first);
* ``guide-off``: the same with the disk cache off;
* ``guide-cached``: the same with a warm cache (this tree only; the earlier tree has none).

Prints each run (wall and CPU seconds: user + system of the process), then per command the
medians of both, their ratios (this / earlier) and each tree's fuel to M 21 from ``show
--json`` with their relative difference, and the load average before and after. Ratios
measured in one run are comparable even on a loaded machine, the CPU ones more than the wall
ones (under load the wall time is mostly waiting for a core); the absolute figures only on a
quiet one.
"""

import argparse
import json
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

NEW = Path(__file__).resolve().parents[1]

COMMANDS = {
    "optimize": ["optimize", "configs/paper-qaQ.yaml"],
    "optimize-off": ["optimize", "configs/paper-qaQ.yaml"],
    "optimize-warm": ["optimize", "configs/paper-qaQ.yaml", "--warm-start"],
    "reduce0": ["reduce", "configs/paper-qaQ.yaml", "--order", "0"],
    "reduce1": ["reduce", "configs/paper-qaQ.yaml", "--order", "1"],
    "reduce1-off": ["reduce", "configs/paper-qaQ.yaml", "--order", "1"],
    "guide": ["guide", "configs/paper-tracker.yaml"],
    "guide-off": ["guide", "configs/paper-tracker.yaml"],
    "guide-cached": ["guide", "configs/paper-tracker.yaml"],
}
NATIVE_ONLY = ("optimize", "reduce0", "reduce1", "guide", "optimize-warm")
"""The commands run with a cache directory that holds only compiled code and the fitted
splines (no slow trajectory)."""


def _load() -> str:
    la = os.getloadavg()
    return f"load average {la[0]:.2f} {la[1]:.2f} {la[2]:.2f}"


def _ssto(tree: Path, args: list[str], env: dict[str, str]) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", "from ssto_cli.cli import app; app()", *args],
                          env={**os.environ, "PYTHONPATH": str(tree), **env}, cwd=tree,
                          capture_output=True, text=True, check=False)


def _keep_native_only(cache: Path, verification: bool = False) -> None:
    """Remove the cache's slow-trajectory entries, keep its compiled code.

    The optimizer's checks of its solutions (``verification``) are removed too, unless
    ``verification``: a cold run that found the check of the previous run's identical
    solution would not be a cold run.
    """
    for entry in cache.glob("*"):
        if entry.is_file():
            entry.unlink()
    if not verification:
        shutil.rmtree(cache / "verification", ignore_errors=True)


def _children_cpu() -> float:
    ru = resource.getrusage(resource.RUSAGE_CHILDREN)
    return ru.ru_utime + ru.ru_stime


def run(tree: Path, name: str, out: Path, cache: Path) -> tuple[float, float, float]:
    args = COMMANDS[name]
    if name == "optimize-warm":
        args = [*args, str(cache.with_name("converged.h5"))]
    env = {"SSTO_CACHE_DIR": "off"}
    if name == "guide-cached":
        env = {"SSTO_CACHE_DIR": str(cache)}
    elif name in NATIVE_ONLY:
        native = cache.with_name(cache.name + "-native")
        _keep_native_only(native, verification=name == "optimize-warm")
        env = {"SSTO_CACHE_DIR": str(native)}
    c0, t0 = _children_cpu(), time.perf_counter()
    _ssto(tree, [*args, "--out", str(out), "-q"], env)
    wall, cpu = time.perf_counter() - t0, _children_cpu() - c0
    shown = _ssto(tree, ["show", str(out), "--json"], env).stdout
    out.unlink(missing_ok=True)
    return wall, cpu, json.loads(shown)["fuel_to_mach21_kg"]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("old", type=Path)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--only", nargs="*", choices=list(COMMANDS), default=list(COMMANDS))
    args = ap.parse_args()
    trees = {"earlier": args.old.resolve(), "this": NEW}
    walls: dict[tuple[str, str], list[float]] = {}
    cpus: dict[tuple[str, str], list[float]] = {}
    fuels: dict[tuple[str, str], float] = {}
    print(_load(), flush=True)
    with tempfile.TemporaryDirectory() as tmp:
        cache = Path(tmp) / "cache"
        if "guide-cached" in args.only:  # fill the cache once, untimed
            run(NEW, "guide-cached", Path(tmp) / "fill.h5", cache)
        if set(NATIVE_ONLY) & set(args.only):  # compile the slow control once, untimed
            run(NEW, "reduce0", Path(tmp) / "fill0.h5", cache)
        if "guide" in args.only:  # each tree's guidance functions compiled once, untimed
            for tree_name, tree in trees.items():
                run(tree, "guide", Path(tmp) / f"fill-{tree_name}.h5", cache)
        if "optimize-warm" in args.only:  # the converged result to start from, untimed
            _ssto(NEW, [*COMMANDS["optimize"], "--out", str(Path(tmp) / "converged.h5"), "-q"],
                  {"SSTO_CACHE_DIR": str(cache.with_name(cache.name + "-native"))})
        elif "optimize" in args.only:  # compile the optimizer's per-point derivatives, untimed
            run(NEW, "optimize", Path(tmp) / "fill1.h5", cache)
        for name in args.only:
            for i in range(args.repeat):
                for tree_name, tree in trees.items():
                    if name == "guide-cached" and tree_name == "earlier":
                        continue
                    wall, cpu, fuel = run(tree, name, Path(tmp) / f"{tree_name}-{name}-{i}.h5",
                                          cache)
                    walls.setdefault((name, tree_name), []).append(wall)
                    cpus.setdefault((name, tree_name), []).append(cpu)
                    fuels[(name, tree_name)] = fuel
                    print(f"{name} {tree_name}: {wall:.2f} s, CPU {cpu:.2f} s, fuel to M 21 "
                          f"{fuel:.3f} kg; {_load()}", flush=True)
    print("| command | earlier (s) | this (s) | ratio | earlier CPU (s) | this CPU (s) | "
          "CPU ratio | fuel earlier (kg) | fuel this (kg) | difference |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for name in args.only:
        new = statistics.median(walls[(name, "this")])
        new_cpu = statistics.median(cpus[(name, "this")])
        if (name, "earlier") in walls:
            old = statistics.median(walls[(name, "earlier")])
            old_cpu = statistics.median(cpus[(name, "earlier")])
            f_old, f_new = fuels[(name, "earlier")], fuels[(name, "this")]
            print(f"| {name} | {old:.2f} | {new:.2f} | {new / old:.2f} | {old_cpu:.2f} | "
                  f"{new_cpu:.2f} | {new_cpu / old_cpu:.2f} | {f_old:.3f} | {f_new:.3f} | "
                  f"{(f_new - f_old) / f_old:+.2e} |")
        else:
            print(f"| {name} | - | {new:.2f} | - | - | {new_cpu:.2f} | - | - | "
                  f"{fuels[(name, 'this')]:.3f} | - |")
    print(_load())


if __name__ == "__main__":
    main()
