"""The case's loading and its record, in CPU time per fresh process: two trees alternately.

Usage: python benchmarks/case_load_bench.py OLD_TREE [--repeat 15]

Each process (the same Python, PYTHONPATH set to the tree) imports the CLI and the modules of
``ssto reduce`` (timed: ``imports``), then loads ``configs/paper-qaQ.yaml`` as a command does
(``load_case``: YAML, the pydantic check, the vehicle file, the atmosphere and the engine built
from the fits kept in the cache) and makes the result's case record as a command does
(``record``: the case and vehicle digests, the input files), each timed by the process's own
CPU time (``time.process_time``), so that the load of a shared machine matters less than
for wall times. The processes share one cache directory (``SSTO_CACHE_DIR``) that holds the
fitted splines, filled by an untimed process per tree. Prints the medians of ``--repeat``
processes per tree, their ratios (this / earlier) and the load average before and after.
"""

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

NEW = Path(__file__).resolve().parents[1]
CASE = "configs/paper-qaQ.yaml"
_CODE = f"""
import json, time
c0 = time.process_time()
from ssto_cli.cli import app
from ssto_cli.io.cases import load_case
import ssto_cli.reduced.result, ssto_cli.io.results
from ssto_cli.io.results import CaseRecord
c1 = time.process_time()
loaded = load_case({CASE!r})
c2 = time.process_time()
CaseRecord.from_loaded(loaded)
c3 = time.process_time()
print(json.dumps({{"imports": c1 - c0, "load_case": c2 - c1, "record": c3 - c2}}))
"""
PARTS = ("imports", "load_case", "record")


def _load() -> str:
    la = os.getloadavg()
    return f"load average {la[0]:.2f} {la[1]:.2f} {la[2]:.2f}"


def _run(tree: Path, cache: Path) -> dict[str, float]:
    done = subprocess.run([sys.executable, "-c", _CODE], cwd=tree, capture_output=True,
                          text=True, check=False,
                          env={**os.environ, "PYTHONPATH": str(tree), "SSTO_CACHE_DIR": str(cache)})
    if done.returncode != 0:
        raise SystemExit(f"failed in {tree}:\n{done.stderr[-2000:]}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("old", type=Path)
    ap.add_argument("--repeat", type=int, default=15)
    args = ap.parse_args()
    trees = {"earlier": args.old.resolve(), "this": NEW}
    print(_load(), flush=True)
    times: dict[tuple[str, str], list[float]] = {}
    with tempfile.TemporaryDirectory() as tmp:
        cache = Path(tmp) / "cache"
        for tree in trees.values():  # the fits kept, untimed
            _run(tree, cache)
        for _ in range(args.repeat):
            for tree_name, tree in trees.items():
                for part, value in _run(tree, cache).items():
                    times.setdefault((part, tree_name), []).append(value)
    print("| part (CPU) | earlier (s) | this (s) | ratio |")
    print("|---|---|---|---|")
    for part in (*PARTS, "all"):
        med = {}
        for t in trees:
            values = (times[(part, t)] if part != "all" else
                      [sum(v) for v in zip(*(times[(p, t)] for p in PARTS), strict=True)])
            med[t] = statistics.median(values)
        print(f"| {part} | {med['earlier']:.3f} | {med['this']:.3f} | "
              f"{med['this'] / med['earlier']:.2f} |")
    print(_load())


if __name__ == "__main__":
    main()
