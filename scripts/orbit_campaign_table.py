"""The markdown row of a campaign flown to orbit, as docs/results.md quotes it.

Usage: python scripts/orbit_campaign_table.py DIR [--runs N]

DIR is an `ssto montecarlo --out DIR` directory of a `target.stop: orbit` case; the row is
computed from DIR/runs/run-*.json (runs 0..N-1, all the finished ones by default, so a
campaign still flying can be read): runs, reach-orbit rate with its exact 95 % Clopper-Pearson
interval, the apogee error in absolute value p50 / p99 / largest over the runs that reach the
edge and its p99 over the whole campaign (a run that never reaches the edge counts as an
infinite error), the mass in orbit mean +- sigma (1-99 %), the whole flight's overshoots p50 /
p99 (q, axial load, heating), the hand-over Mach (1-99 %) and the insertion burn p50 over the
runs that reach the orbit. Percentiles interpolate linearly between order statistics.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np
from scipy.stats import beta


def _ci(k: int, n: int) -> tuple[float, float]:
    lo = 0.0 if k == 0 else float(beta.ppf(0.025, k, n - k + 1))
    hi = 1.0 if k == n else float(beta.ppf(0.975, k + 1, n - k))
    return lo, hi


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("dir", type=Path)
    p.add_argument("--runs", type=int, default=None)
    args = p.parse_args()
    recs = [json.loads(f.read_text()) for f in sorted((args.dir / "runs").glob("run-*.json"))]
    recs = sorted(recs, key=lambda r: r["run"])
    if args.runs is not None:
        recs = [r for r in recs if r["run"] < args.runs]
    n = len(recs)
    ok = [r for r in recs if r["success"]]

    def fig(rs: list[dict], key: str) -> np.ndarray:
        return np.array([r["figures"].get(key) for r in rs
                         if r["figures"].get(key) is not None], float)

    edge = [r for r in recs if r["figures"].get("mass_at_edge_kg") is not None]
    err = np.abs(fig(edge, "apogee_error_m"))
    err_all = np.concatenate([err, np.full(n - err.size, math.inf)])
    lo, hi = _ci(len(ok), n)
    mass = fig(ok, "mass_in_orbit_kg")
    over = []
    for name in ("dynamic_pressure", "axial_load", "heating"):
        x = 100 * fig(recs, f"max_overshoot.{name}")
        over.append(f"{np.percentile(x, 50):.2f} / {np.percentile(x, 99):.2f}")
    mach = fig(ok, "climbout_start_mach")
    burn = fig(ok, "insertion_delta_v_m_s")
    p99_all = np.percentile(err_all, 99, method="linear") if n else math.nan
    print(f"| {n} | {len(ok)} of {n} ({100 * lo:.1f}-{100 * hi:.1f} %) | "
          f"{np.percentile(err, 50):.0f} / {np.percentile(err, 99):.0f} / {err.max():.0f} m "
          f"({err.size} runs at the edge; p99 over the campaign "
          f"{'never reaches the edge' if not math.isfinite(p99_all) else f'{p99_all:.0f} m'}) | "
          f"{mass.mean():,.0f} +- {mass.std(ddof=1):,.0f} kg "
          f"({np.percentile(mass, 1):,.0f}-{np.percentile(mass, 99):,.0f}) | "
          f"{', '.join(over)} % | M {np.percentile(mach, 1):.2f}-{np.percentile(mach, 99):.2f} | "
          f"{np.percentile(burn, 50):.1f} m/s |")
    failed = [f"{r['run']} ({r['end']})" for r in recs if not r["success"]]
    print("failed runs:", ", ".join(failed) if failed else "none")
    wall = fig(recs, "flight_wall_time_s")
    print(f"flight wall time per run: median {np.median(wall):.1f} s")


if __name__ == "__main__":
    main()
