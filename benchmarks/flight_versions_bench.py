"""One guided flight, this source tree against an earlier one, run alternately.

Usage: python benchmarks/flight_versions_bench.py OLD_TREE [--case configs/paper-tracker.yaml]
       [--repeat 3] [--flights 3] [--campaign configs/montecarlo/paper-tracker.yaml]
       [--campaign-both]

OLD_TREE is an unpacked earlier version of the repository (``git archive REV | tar -x -C
DIR``), run with the same Python through PYTHONPATH. Each repeat starts one process per tree,
alternately; the process builds the case's slow trajectory once (not timed), flies the case's
nominal flight once to compile, then ``--flights`` more, each timed (wall and CPU of the
process). With ``--campaign`` each process of this tree also flies runs 0 .. flights-1 of
that campaign config (dispersed, with its sensors; this tree only, since an earlier tree may
not know the config's settings; with ``--campaign-both`` the earlier tree too, for the ratio).
Each tree has a cache directory of its own for the run (a temporary one: the compiled
functions are built by the untimed first flight; no slow trajectory is read from it).

Prints per tree the median wall and CPU time of one flight, their ratio (this / earlier), and
the load average before and after. Ratios measured within one run are comparable on a loaded
machine; absolute times only on a quiet one.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

NEW = Path(__file__).resolve().parents[1]

CHILD = r"""
import json, sys, time
from pathlib import Path
from ssto_cli.io.cases import load_case
from ssto_cli.model.atmosphere import standard_atmosphere
from ssto_cli.model.dynamics import AscentModel
from ssto_cli.reduced.reduce import reduced_trajectory, SlowManifold
from ssto_cli.guidance.law import Guidance
from ssto_cli.guidance.simulate import fly_case

case_file, flights, campaign = sys.argv[1], int(sys.argv[2]), sys.argv[3]
case = load_case(Path(case_file)).case
model = AscentModel(case.vehicle, standard_atmosphere())
slow = reduced_trajectory(case, model, order=case.guidance.manifold_order, steps=240)
manifold = SlowManifold(slow, model)

def one():
    law = Guidance(model, case, manifold, measurement_model=model)
    w, c = time.perf_counter(), time.process_time()
    flight, arrays, _ = fly_case(case, model, manifold, slow, model, law=law)
    return time.perf_counter() - w, time.process_time() - c, float(arrays["mass"][-1])

one()  # compile
out = {"nominal": [one() for _ in range(flights)]}
if campaign:
    from ssto_cli.guidance.montecarlo import CampaignContext, fly_run
    c2 = load_case(Path(campaign)).case
    m2 = AscentModel(c2.vehicle, standard_atmosphere())
    s2 = reduced_trajectory(c2, m2, order=c2.guidance.manifold_order, steps=240)
    ctx = CampaignContext(c2, m2, s2, 0, "bench")
    fly_run(ctx, 0)  # compile
    runs = []
    for k in range(flights):
        w, c = time.perf_counter(), time.process_time()
        fly_run(ctx, k)
        runs.append((time.perf_counter() - w, time.process_time() - c, 0.0))
    out["dispersed"] = runs
print(json.dumps(out))
"""


def load() -> str:
    return "load average " + ", ".join(f"{x:.2f}" for x in os.getloadavg())


def run(tree: Path, case: str, flights: int, campaign: str, cache: Path
        ) -> dict[str, list[list[float]]]:
    env = dict(os.environ, PYTHONPATH=str(tree), SSTO_CACHE_DIR=str(cache))
    env.pop("SSTO_NATIVE_DIR", None)
    res = subprocess.run([sys.executable, "-c", CHILD, case, str(flights), campaign],
                         cwd=tree, env=env, capture_output=True, text=True, check=True)
    return json.loads(res.stdout.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("old", type=Path)
    ap.add_argument("--case", default="configs/paper-tracker.yaml")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--flights", type=int, default=3)
    ap.add_argument("--campaign", default="")
    ap.add_argument("--campaign-both", action="store_true")
    args = ap.parse_args()
    caches = tempfile.TemporaryDirectory()
    print(f"before: {load()}")
    times: dict[str, dict[str, list[list[float]]]] = {"old": {}, "new": {}}
    for rep in range(args.repeat):
        for name, tree in (("old", args.old.resolve()), ("new", NEW)):
            out = run(tree, args.case, args.flights,
                      args.campaign if name == "new" or args.campaign_both else "",
                      Path(caches.name, name))
            for kind, rows in out.items():
                times[name].setdefault(kind, []).extend(rows)
            nominal = out["nominal"]
            print(f"repeat {rep} {name}: nominal flight wall "
                  + ", ".join(f"{w:.3f}" for w, _, _ in nominal) + " s; fuel check: final mass "
                  f"{nominal[0][2]:.3f} kg", flush=True)
    med = {name: {kind: (statistics.median(r[0] for r in rows),
                         statistics.median(r[1] for r in rows)) for kind, rows in t.items()}
           for name, t in times.items()}
    for name in ("old", "new"):
        for kind, (w, c) in med[name].items():
            print(f"{name} tree, {kind} flight: median wall {w:.3f} s, CPU {c:.3f} s "
                  f"({len(times[name][kind])} flights)")
    (wo, co), (wn, cn) = med["old"]["nominal"], med["new"]["nominal"]
    print(f"nominal flight, this / earlier: wall {wn / wo:.2f}, CPU {cn / co:.2f}")
    if "dispersed" in med["old"] and "dispersed" in med["new"]:
        (wo, co), (wn, cn) = med["old"]["dispersed"], med["new"]["dispersed"]
        print(f"dispersed flight, this / earlier: wall {wn / wo:.2f}, CPU {cn / co:.2f}")
    caches.cleanup()
    print(f"after: {load()}")


if __name__ == "__main__":
    main()
