"""Fly one run of a dispersion campaign alone and show what it drew and how it ended.

Usage: python scripts/montecarlo_run.py CASE.yaml RUN [RUN ...] [--seed S] [--steps N]
       [--climbout DIR]

Run k of ``ssto montecarlo CASE.yaml --seed S`` is the same flight here (its draws depend on
the seed, k and the item's name only, docs/models.md section 10). For each run: how it ended,
the key figures (those of runs.csv), the largest drawn inputs in sigmas and, for a flight to
orbit, the climb-out's decisions: the climb angle, the hand-over, the cutoff, the measured
drag factor, the relights; and each stretch of the flight over a tracked limit by more than
0.5 %, with its time, Mach numbers and the law that flew it (a fast controller or the
climb-out). ``--climbout DIR`` also writes the climb-out's per-cycle samples
to DIR/climbout-runK.csv (time, state, controls, predicted apogee altitude), to compare a
failing run's decisions with a good one's.
"""

from __future__ import annotations

import argparse
import csv
import math
from pathlib import Path
from typing import Any

import numpy as np

import ssto_cli.guidance.climbout as climbout
from ssto_cli.guidance import montecarlo as gm
from ssto_cli.guidance.law import CONTROLLER_CODES
from ssto_cli.io.cases import load_case
from ssto_cli.model.atmosphere import standard_atmosphere
from ssto_cli.model.dynamics import AscentModel
from ssto_cli.reduced.reduce import reduced_trajectory


def _sigmas(ctx: gm.CampaignContext, inputs: dict[str, float]) -> list[tuple[float, str]]:
    """(drawn value over its sigma, name) of the scalar items with a sigma, largest first."""
    out = []
    for name, item in ctx.dispersions.scalar_items().items():
        sigma = getattr(item, "sigma", None)
        if sigma and name in inputs:
            out.append((inputs[name] / sigma, name))
    return sorted(out, key=lambda x: -abs(x[0]))


def _over_limits(arrays: dict[str, np.ndarray], cons: dict[str, dict[str, float]]) -> None:
    """Print each stretch over a tracked limit by more than 0.5 %, and the law that flew it."""
    laws = {code: name for name, code in CONTROLLER_CODES.items()}
    laws[climbout.CLIMBOUT_CONTROLLER] = "climb-out"
    for name in ("dynamic_pressure", "axial_load", "heating"):
        c = cons[name]
        if not c["max_overshoot"] > 0.005:
            continue
        ratio = np.asarray(arrays[name]) / (c["max"] / (1.0 + c["max_overshoot"]))
        over = np.r_[0, (ratio > 1.005).astype(int), 0]
        edges = np.flatnonzero(np.diff(over))
        for s, e in zip(edges[::2], edges[1::2], strict=True):
            t, mach = arrays["time"], arrays["mach"]
            flown = sorted({laws.get(int(x), str(x)) for x in arrays["controller"][s:e]})
            print(f"  {name} over its limit by up to {100 * (ratio[s:e].max() - 1):.2f} %: "
                  f"t = {t[s]:.1f}-{t[e - 1]:.1f} s, M {mach[s]:.2f}-{mach[e - 1]:.2f}, "
                  f"flown by {', '.join(flown)}")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("case")
    p.add_argument("runs", type=int, nargs="+")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--steps", type=int, default=240)
    p.add_argument("--climbout", type=Path, default=None)
    args = p.parse_args()
    case = load_case(args.case).case
    model = AscentModel(case.vehicle, standard_atmosphere())
    slow = reduced_trajectory(case, model, order=case.guidance.manifold_order,
                              steps=args.steps)
    ctx = gm.CampaignContext(case, model, slow, args.seed, "one-run")
    flown_climbouts: list[Any] = []
    law = climbout.climb_out

    def recorded(*a: Any, **k: Any) -> Any:
        res = law(*a, **k)
        flown_climbouts.append(res)
        return res

    climbout.climb_out = recorded  # the campaign's flight calls it by the module's name
    flown: dict[str, Any] = {}
    figures = gm._figures

    def kept(case_k: Any, flight: Any, arrays: Any, cons: Any) -> Any:  # the run's trajectory
        flown.update(arrays=arrays, cons=cons)
        return figures(case_k, flight, arrays, cons)

    gm._figures = kept
    for k in args.runs:
        flown_climbouts.clear()
        rec = gm.fly_run(ctx, k)
        f = rec["figures"]
        print(f"run {k}: {'success' if rec['success'] else 'failure'} ({rec['end']}): "
              f"{rec['message']}")
        for key in gm.output_columns(case):
            if f.get(key) is not None and not key.startswith("time_over_limit"):
                print(f"  {key} = {f[key]:.6g}")
        _over_limits(flown["arrays"], flown["cons"])
        big = ", ".join(f"{n} {s:+.1f}" for s, n in _sigmas(ctx, rec["inputs"])[:6])
        print(f"  largest draws (sigmas): {big}")
        for name, h in (("density", (50, 60, 70, 80)), ("temperature", (50, 60, 70))):
            vals = ", ".join(f"{x} km {100 * rec['inputs'][f'atmosphere.{name}_{x}km']:+.1f} %"
                             for x in h if f"atmosphere.{name}_{x}km" in rec["inputs"])
            print(f"  {name}: {vals}")
        if flown_climbouts:
            co = flown_climbouts[-1]
            print(f"  climb-out: angle {math.degrees(co.gamma_c):.2f} deg, cutoff t = "
                  f"{co.cutoff_time_s:.2f} s, measured drag factor "
                  f"{co.figures['measured_drag_scale']:.3f}, relights "
                  f"{co.figures.get('relights', 0):.0f}, end {co.end}")
            if args.climbout is not None:
                args.climbout.mkdir(parents=True, exist_ok=True)
                path = args.climbout / f"climbout-run{k}.csv"
                names = list(co.samples)
                with path.open("w", newline="", encoding="utf-8") as fh:
                    w = csv.writer(fh)
                    w.writerow(names)
                    for i in range(co.samples["time"].size):
                        w.writerow([f"{co.samples[n][i]:.9g}" for n in names])
                print(f"  climb-out samples: {path} ('output' is the predicted apogee "
                      f"altitude, m)")


if __name__ == "__main__":
    main()
