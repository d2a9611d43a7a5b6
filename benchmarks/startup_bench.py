"""Start-up time of every command, whole process: this tree, optionally against an earlier one.

Usage: python benchmarks/startup_bench.py [OLD_TREE] [--repeat 5]

For each command the time from the interpreter's start to the point where the command's own
work begins, measured two ways:

* the commands that do no long work, run whole: ``ssto --help``, ``ssto validate
  configs/paper-qaQ.yaml``, ``ssto schema``, ``ssto show`` of a reduce result;
* for the others (``reduce``, ``guide``, ``optimize``, ``montecarlo``, ``sweep``,
  ``compare``): a process that imports the CLI and the modules the command imports, and loads
  the case (``configs/paper-qaQ.yaml``) as the command does, then exits.

The processes run with a cache directory of their own (``SSTO_CACHE_DIR``, a temporary
directory) filled by one untimed run per tree: it holds the fitted splines' coefficients
(``splines/``, read back instead of fitted again) as on any machine after the first run, and
no slow trajectory (none of these commands reads one). ``--cache off`` runs them with the
cache off instead (every spline fitted, as before the fits were kept).

OLD_TREE is an unpacked earlier version (``git archive REV | tar -x -C DIR``), run with the
same Python through PYTHONPATH; the trees run alternately. Prints each command's median of
``--repeat`` runs per tree (and their ratio) and the load average before and after: on a
loaded machine only the ratios measured in one run are comparable.
"""

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

NEW = Path(__file__).resolve().parents[1]
CASE = "configs/paper-qaQ.yaml"

_LOAD = ("from ssto_cli.cli import app; from ssto_cli.io.cases import load_case; "
         f"load_case({CASE!r}); ")
IMPORTS = {
    "reduce": "import ssto_cli.reduced.result, ssto_cli.io.results",
    "guide": "import ssto_cli.guidance.result, ssto_cli.io.results, ssto_cli.model.dynamics",
    "optimize": "import ssto_cli.optimal.result, ssto_cli.io.results",
    "montecarlo": "import ssto_cli.batch.montecarlo",
    "sweep": "import ssto_cli.batch.sweep",
    "compare": "import ssto_cli.batch.compare, ssto_cli.io.results",
}
"""The modules each long command imports (cli.py), after the case is loaded."""


def _load() -> str:
    la = os.getloadavg()
    return f"load average {la[0]:.2f} {la[1]:.2f} {la[2]:.2f}"


def _commands(result: Path) -> dict[str, list[str]]:
    cli = ["-c", "from ssto_cli.cli import app; app()"]
    out = {
        "--help": [*cli, "--help"],
        "validate": [*cli, "validate", CASE],
        "schema": [*cli, "schema"],
        "show": [*cli, "show", str(result)],
    }
    for name, code in IMPORTS.items():
        out[f"{name} (imports and case)"] = ["-c", _LOAD + code]
    return out


def _time(tree: Path, argv: list[str], cache: str) -> float:
    t0 = time.perf_counter()
    done = subprocess.run([sys.executable, *argv], cwd=tree, capture_output=True, text=True,
                          env={**os.environ, "PYTHONPATH": str(tree), "SSTO_CACHE_DIR": cache},
                          check=False)
    wall = time.perf_counter() - t0
    if done.returncode != 0:
        raise SystemExit(f"{argv} failed in {tree}:\n{done.stderr[-2000:]}")
    return wall


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("old", type=Path, nargs="?")
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--cache", choices=["on", "off"], default="on")
    args = ap.parse_args()
    trees = {"this": NEW}
    if args.old is not None:
        trees = {"earlier": args.old.resolve(), "this": NEW}
    print(_load(), flush=True)
    with tempfile.TemporaryDirectory() as tmp:
        cache = "off" if args.cache == "off" else str(Path(tmp) / "cache")
        commands = {}
        for tree_name, tree in trees.items():  # a result each tree can read, for show
            result = Path(tmp) / f"{tree_name}.h5"
            subprocess.run([sys.executable, "-c", "from ssto_cli.cli import app; app()",
                            "reduce", CASE, "--steps", "10", "--out", str(result), "-q"],
                           cwd=tree, check=True,
                           env={**os.environ, "PYTHONPATH": str(tree), "SSTO_CACHE_DIR": cache})
            commands[tree_name] = _commands(result)
            for argv in commands[tree_name].values():  # the fits kept, untimed
                _time(tree, argv, cache)
        if cache != "off":  # no slow trajectory in the cache: only what a start-up reads
            for entry in Path(cache).glob("*"):
                if entry.is_file():
                    entry.unlink()
        walls: dict[tuple[str, str], list[float]] = {}
        for name in commands["this"]:
            for _ in range(args.repeat):
                for tree_name, tree in trees.items():
                    walls.setdefault((name, tree_name), []).append(
                        _time(tree, commands[tree_name][name], cache))
            print(name, {t: f"{statistics.median(walls[(name, t)]):.3f} s" for t in trees},
                  _load(), flush=True)
    head = " | ".join(f"{t} (s)" for t in trees)
    print(f"| command | {head} |" + (" ratio |" if len(trees) == 2 else ""))
    print("|---|" + "---|" * (len(trees) + (len(trees) == 2)))
    for name in commands["this"]:
        meds = [statistics.median(walls[(name, t)]) for t in trees]
        row = " | ".join(f"{m:.3f}" for m in meds)
        ratio = f" {meds[1] / meds[0]:.2f} |" if len(meds) == 2 else ""
        print(f"| {name} | {row} |{ratio}")
    print(_load(), f"(cache {args.cache})")


if __name__ == "__main__":
    main()
