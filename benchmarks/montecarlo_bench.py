"""Speed of `ssto montecarlo`: one dispersed flight, and a campaign serial, on 2 jobs, on Dask.

Usage: python benchmarks/montecarlo_bench.py [--case configs/montecarlo/paper-tracker.yaml]
       [--runs 16] [--repeat 3] [--flights 5] [--flights-only] [--quiet]

The slow trajectory is built once (reported apart). Then:

- the nominal flight integrated by solve_ivp at every update interval and by the compiled
  Dormand-Prince step, interleaved: the ratio;
- ``--flights`` dispersed flights (runs 0, 1, ...) flown one after the other in this process:
  the median wall time of one flight (what a worker spends per run);
- a campaign of ``--runs`` runs into a fresh directory, ``--repeat`` times each: first
  serial (in this process) and on 2 jobs of the local pool (``jobs=2``: this process and one
  worker process), interleaved; then a Dask LocalCluster of 2 single-threaded worker
  processes is started and the campaign run on it ``--repeat`` times, and once more serially
  with the cluster up. Median wall times and the speed-ups over serial, measured within the
  same run so that a shared machine's load affects them alike. The serial campaign runs
  before the cluster starts: a LocalCluster's scheduler runs in this process (its event loop
  thread takes the interpreter from the flights), so a serial campaign beside it is slower
  than in a process of its own (the last line measures by how much). The CPU time of this
  process is given beside each serial wall time.

``--flights-only``: the dispersed flights alone (no solve_ivp flight, no campaigns), for
comparing trees alternately on a loaded machine, where the campaigns take too long to repeat;
run against an earlier tree with ``PYTHONPATH=OLD`` from OLD (its package, this script).

The load average (``os.getloadavg``) is printed before and after: on a loaded machine the
absolute times are longer and the ratios are the figures to compare. ``--quiet`` prints the
result lines only.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import tempfile
import time
from pathlib import Path

from ssto_cli.batch.montecarlo import run_campaign
from ssto_cli.guidance.montecarlo import CampaignContext, fly_run
from ssto_cli.io.cases import load_case
from ssto_cli.model.atmosphere import standard_atmosphere
from ssto_cli.model.dynamics import AscentModel
from ssto_cli.reduced.reduce import reduced_trajectory

ROOT = Path(__file__).resolve().parents[1]


def load() -> str:
    return "load average " + ", ".join(f"{x:.2f}" for x in os.getloadavg())


def step_ratio(case, model, slow, repeat: int, quiet: bool) -> None:
    """The nominal flight with every interval through solve_ivp and with the compiled step."""
    import numpy as np

    from ssto_cli.guidance.law import Guidance
    from ssto_cli.guidance.simulate import TIME_LIMIT_FACTOR, fly
    from ssto_cli.reduced.reduce import SlowManifold

    manifold = SlowManifold(slow, model)
    a = slow.arrays
    limit = TIME_LIMIT_FACTOR * float(np.interp(case.target.final_mach, a["mach"], a["time"]))
    fly(case, model, Guidance(model, case, manifold), time_limit=limit)  # compile once
    times: dict[bool, list[float]] = {False: [], True: []}
    for _ in range(repeat):
        for compiled in (False, True):
            t0 = time.perf_counter()
            fly(case, model, Guidance(model, case, manifold), time_limit=limit,
                compiled_step=compiled)
            times[compiled].append(time.perf_counter() - t0)
    ref, fast = statistics.median(times[False]), statistics.median(times[True])
    print(f"nominal flight: solve_ivp every interval {ref:.2f} s, compiled step {fast:.2f} s "
          f"(medians of {repeat}, interleaved): {ref / fast:.2f}x")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--case", default=str(ROOT / "configs" / "montecarlo" / "paper-tracker.yaml"))
    ap.add_argument("--runs", type=int, default=16)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--flights", type=int, default=5)
    ap.add_argument("--steps", type=int, default=240)
    ap.add_argument("--flights-only", action="store_true")
    ap.add_argument("--quiet", action="store_true")
    args = ap.parse_args()
    print(f"machine: {platform.machine()}, {os.cpu_count()} CPUs, python "
          f"{platform.python_version()}; before: {load()}")
    loaded = load_case(args.case)
    case = loaded.case
    model = AscentModel(case.vehicle, standard_atmosphere())
    t0 = time.perf_counter()
    slow = reduced_trajectory(case, model, order=case.guidance.manifold_order, steps=args.steps)
    print(f"slow trajectory: {time.perf_counter() - t0:.1f} s (once per campaign)")
    ctx = CampaignContext(case, model, slow, 0, f"bench-{loaded.sha256[:8]}")
    if not args.flights_only:
        step_ratio(case, model, slow, args.repeat, args.quiet)
    fly_run(ctx, 10_000)  # warm: compile the nominal guidance functions once
    walls, cpus = [], []
    for k in range(args.flights):
        c0, t0 = time.process_time(), time.perf_counter()
        record = fly_run(ctx, k)
        walls.append(time.perf_counter() - t0)
        cpus.append(time.process_time() - c0)
        if not args.quiet:
            print(f"  run {k}: {walls[-1]:.2f} s, CPU {cpus[-1]:.2f} s ({record['end']}; "
                  f"flight alone {record['figures']['flight_wall_time_s']:.2f} s)")
    print(f"one dispersed flight: median {statistics.median(walls):.2f} s "
          f"({min(walls):.2f}-{max(walls):.2f}) over {args.flights}, CPU time median "
          f"{statistics.median(cpus):.2f} s" + (f" ({', '.join(f'{c:.3f}' for c in cpus)})"
                                                 if args.flights_only else ""))
    if args.flights_only:
        print(f"after: {load()}")
        return

    def campaign(**kw: object) -> tuple[float, float]:
        with tempfile.TemporaryDirectory() as out:
            c0, t0 = time.process_time(), time.perf_counter()
            run_campaign(ctx, args.runs, Path(out), **kw)  # type: ignore[arg-type]
            return time.perf_counter() - t0, time.process_time() - c0

    times: dict[str, list[float]] = {"serial": [], "pool-2": [], "dask-2": [],
                                     "serial, cluster up": []}
    cpu: dict[str, list[float]] = {k: [] for k in times}

    def measure(name: str, **kw: object) -> None:
        wall, used = campaign(**kw)
        times[name].append(wall)
        cpu[name].append(used)
        if not args.quiet:
            print(f"  {name}: {wall:.1f} s (CPU of this process {used:.1f} s; {load()})")

    for _ in range(args.repeat):
        measure("serial", jobs=1)
        measure("pool-2", jobs=2)

    from distributed import LocalCluster

    t0 = time.perf_counter()
    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                           dashboard_address=None)
    print(f"Dask LocalCluster start: {time.perf_counter() - t0:.1f} s")
    try:
        for _ in range(args.repeat):
            measure("dask-2", jobs=2, scheduler=cluster.scheduler_address)
        measure("serial, cluster up", jobs=1)
    finally:
        cluster.close()
    serial = statistics.median(times["serial"])
    for name, t in times.items():
        med = statistics.median(t)
        extra = (f"; CPU of this process {statistics.median(cpu[name]):.1f} s"
                 if name.startswith("serial") else "")
        print(f"campaign of {args.runs} runs, {name}: median {med:.1f} s "
              f"({min(t):.1f}-{max(t):.1f}), speed-up over serial {serial / med:.2f}{extra}")
    print(f"after: {load()}")


if __name__ == "__main__":
    main()
