"""The compiled calls of one dispersed flight: how many of each function, and their time.

Usage: python benchmarks/flight_calls_bench.py [--case configs/montecarlo/paper-tracker.yaml]
       [--run 1] [--steps 240] [--profile N] [--sample N]

Builds the case's slow trajectory, flies run 0 of its campaign (seed 0) to build the
compiled functions, then flies run ``--run`` with every ``Compiled.call`` counted and timed
(``time.perf_counter`` around each call, so the times include the timer's own cost). Prints
per function name the calls in the flight and the mean time of one, the flight's guidance
updates, the calls per update, and the CPU time of the counted flight and of one flown again
without the counting. The load average is printed before and after: on a loaded machine the
times are longer, the counts are the same. ``--profile N``: the run flown a third time under
cProfile, its N functions of most own time printed (the profiler's cost inflates the
Python part). ``--sample N``: runs ``--run`` to ``--run`` + 5 flown again under a sampling
profiler (a CPU-time timer every 0.5 ms, ``signal.ITIMER_PROF``; at each sample the Python
stack is read), the N functions and lines of most samples printed, inclusive and own: the
shares without cProfile's cost per call (a compiled call's time is its ``Compiled.call``).
"""

from __future__ import annotations

import argparse
import collections
import cProfile
import os
import pstats
import signal
import time
from pathlib import Path
from types import FrameType

from ssto_cli.guidance.montecarlo import CampaignContext, fly_run
from ssto_cli.io.cases import load_case
from ssto_cli.model.atmosphere import standard_atmosphere
from ssto_cli.model.case import Case
from ssto_cli.model.dynamics import AscentModel
from ssto_cli.numerics import compiled
from ssto_cli.reduced.reduce import reduced_trajectory

ROOT = Path(__file__).resolve().parents[1]


def load() -> str:
    return "load average " + ", ".join(f"{x:.2f}" for x in os.getloadavg())


def campaign(case_file: str, steps: int, fingerprint: str) -> tuple[Case, CampaignContext]:
    """The case and its campaign at seed 0, the slow trajectory built (``steps`` steps)."""
    case = load_case(Path(case_file)).case
    model = AscentModel(case.vehicle, standard_atmosphere())
    slow = reduced_trajectory(case, model, order=case.guidance.manifold_order, steps=steps)
    return case, CampaignContext(case, model, slow, 0, fingerprint)


def sampled(ctx: CampaignContext, runs: range, top: int) -> None:
    """The runs flown under a sampling profiler: shares of CPU time by function and line."""
    inclusive: collections.Counter[str] = collections.Counter()
    own: collections.Counter[str] = collections.Counter()
    lines: collections.Counter[str] = collections.Counter()
    samples = 0

    def name(frame: FrameType) -> str:
        return f"{frame.f_code.co_name} ({Path(frame.f_code.co_filename).name})"

    def handler(signum: int, frame: FrameType | None) -> None:
        nonlocal samples
        if frame is None:
            return
        samples += 1
        own[name(frame)] += 1
        lines[f"{name(frame)}:{frame.f_lineno}"] += 1
        seen: set[str] = set()
        while frame is not None:
            key = name(frame)
            if key not in seen:
                inclusive[key] += 1
                seen.add(key)
            frame = frame.f_back

    signal.signal(signal.SIGPROF, handler)
    signal.setitimer(signal.ITIMER_PROF, 0.0005, 0.0005)
    try:
        for k in runs:
            fly_run(ctx, k)
    finally:
        signal.setitimer(signal.ITIMER_PROF, 0.0, 0.0)
    print(f"sampled runs {runs.start}-{runs.stop - 1}: {samples} samples")
    for title, counts in (("inclusive", inclusive), ("own", own), ("line", lines)):
        print(f"--- {title}")
        for key, n in counts.most_common(top):
            print(f"{100.0 * n / samples:5.1f} %  {key}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--case", default=str(ROOT / "configs" / "montecarlo" / "paper-tracker.yaml"))
    ap.add_argument("--run", type=int, default=1)
    ap.add_argument("--steps", type=int, default=240)
    ap.add_argument("--profile", type=int, default=0)
    ap.add_argument("--sample", type=int, default=0)
    args = ap.parse_args()
    print(f"before: {load()}")
    case, ctx = campaign(args.case, args.steps, "calls")
    fly_run(ctx, 0)  # the compiled functions built (and compiled to machine code) once

    counts: collections.Counter[str] = collections.Counter()
    spent: dict[str, float] = collections.defaultdict(float)
    plain = compiled.Compiled.call

    def counted(self: compiled.Compiled, *values: float) -> tuple[float, ...]:
        t = time.perf_counter()
        out = plain(self, *values)
        spent[self.function.name()] += time.perf_counter() - t
        counts[self.function.name()] += 1
        return out

    compiled.Compiled.call = counted  # type: ignore[method-assign]
    c = time.process_time()
    record = fly_run(ctx, args.run)
    cpu_counted = time.process_time() - c
    compiled.Compiled.call = plain  # type: ignore[method-assign]
    c = time.process_time()
    fly_run(ctx, args.run)
    cpu = time.process_time() - c
    updates = round(record["figures"]["time_to_final_mach_s"] * case.guidance.update_rate) \
        if record["success"] else None
    for name, n in counts.most_common():
        print(f"{name:28s} {n:7d} calls  {1e6 * spent[name] / n:7.1f} us each")
    total = sum(counts.values())
    print(f"run {args.run}: {record['end']}, {total} compiled calls"
          + (f", about {updates} updates, {total / updates:.2f} calls an update"
             if updates else ""))
    print(f"CPU of the flight: {cpu:.3f} s ({cpu_counted:.3f} s with the counting)")
    if args.profile:
        profile = cProfile.Profile()
        profile.runcall(fly_run, ctx, args.run)
        pstats.Stats(profile).sort_stats("tottime").print_stats(args.profile)
    if args.sample:
        sampled(ctx, range(args.run, args.run + 6), args.sample)
    print(f"after: {load()}")


if __name__ == "__main__":
    main()
