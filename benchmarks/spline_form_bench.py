"""Dispersed flights with the guidance's functions in either spline form, in one process.

Usage: python benchmarks/spline_form_bench.py [--case configs/montecarlo/paper-tracker.yaml]
       [--repeat 3] [--runs 2]

The compiled functions of a flight (``ssto_cli.guidance.functions.ModelFunctions``) write the
model's splines as their cells' polynomials (``numerics.spline.local_forms``). This flies
runs 1 .. ``--runs`` of the case's campaign (seed 0) with the functions built that way
("local") and with the splines' ``bspline`` call nodes ("node": ``local_forms`` replaced by
a block that does nothing), alternately, ``--repeat`` times each; before each block the
process's functions are dropped and run 0 is flown untimed (the machine code read from the
cache, or compiled into it). Prints the CPU time of each flight, the medians and their
ratio, and the load average before and after: the two forms share the process and its load.
"""

from __future__ import annotations

import argparse
import contextlib
import statistics
import time

from flight_calls_bench import ROOT, campaign, load  # this directory's

import ssto_cli.guidance.functions as functions
from ssto_cli.guidance import montecarlo
from ssto_cli.guidance.montecarlo import fly_run


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--case", default=str(ROOT / "configs" / "montecarlo" / "paper-tracker.yaml"))
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--runs", type=int, default=2)
    args = ap.parse_args()
    print(f"before: {load()}")
    _, ctx = campaign(args.case, 240, "spline-forms")
    local = functions.local_forms

    def nodes(exact_lookup: bool = False) -> contextlib.AbstractContextManager[None]:
        return contextlib.nullcontext()

    cpu: dict[str, list[float]] = {"node": [], "local": []}
    for _ in range(args.repeat):
        for form in cpu:
            functions.local_forms = local if form == "local" else nodes  # type: ignore[assignment]
            functions._BUILT.clear()
            montecarlo._KITS.clear()
            fly_run(ctx, 0)  # the functions built (machine code from the cache)
            for k in range(1, args.runs + 1):
                c = time.process_time()
                fly_run(ctx, k)
                cpu[form].append(time.process_time() - c)
    functions.local_forms = local
    for form, times in cpu.items():
        print(f"{form:5s}: CPU of a flight, median {statistics.median(times):.3f} s ("
              + ", ".join(f"{t:.3f}" for t in times) + ")")
    print(f"local / node: {statistics.median(cpu['local']) / statistics.median(cpu['node']):.2f}")
    print(f"after: {load()}")


if __name__ == "__main__":
    main()
