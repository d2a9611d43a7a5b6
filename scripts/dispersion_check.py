"""The constraint trackers flown off their model: density, drag and thrust dispersions.

Usage: python scripts/dispersion_check.py [--cases paper-tracker paper-tracker-high]

For each tracker case the slow manifold is built once on the nominal model; each flight then
flies a dispersed vehicle (``ssto_cli.model.dispersion``) with the guidance's outputs computed from
the model at the state, and again with q, Q and the axial load measured on the flown vehicle
(``guidance.measured_outputs``). Prints a markdown table: fuel to M 21 against the nominal
optimum of paper-qaQ (59,939 kg, ``ssto optimize configs/paper-qaQ.yaml``), the largest
overshoot of q, the axial load and Q, and how the flight ended.
"""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

import numpy as np

from ssto_cli.guidance.law import Guidance
from ssto_cli.guidance.simulate import TIME_LIMIT_FACTOR, constraint_report, flight_arrays, fly
from ssto_cli.io.cases import load_case
from ssto_cli.model.atmosphere import standard_atmosphere
from ssto_cli.model.case import Dispersion
from ssto_cli.model.dispersion import dispersed_model
from ssto_cli.model.dynamics import AscentModel
from ssto_cli.reduced.reduce import SlowManifold, reduced_trajectory

ROOT = Path(__file__).resolve().parents[1]
OPTIMUM_KG = 59939.05  # fuel to M 21 of the paper-qaQ optimum (docs/results.md)
DISPERSIONS = [
    ("nominal", Dispersion()),
    ("density +5 %", Dispersion(density=1.05)),
    ("density -5 %", Dispersion(density=0.95)),
    ("drag +5 %", Dispersion(drag=1.05)),
    ("thrust +5 %", Dispersion(thrust=1.05)),
    ("thrust -5 %", Dispersion(thrust=0.95)),
]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", nargs="+", default=["paper-tracker", "paper-tracker-high"])
    args = ap.parse_args()
    print("| case | flown vehicle | outputs | fuel to M 21 vs optimum | overshoot q / a / Q | "
          "end |")
    print("|---|---|---|---|---|---|")
    for name in args.cases:
        case = load_case(ROOT / "configs" / f"{name}.yaml").case
        model = AscentModel(case.vehicle, standard_atmosphere())
        slow = reduced_trajectory(case, model, order=case.guidance.manifold_order)
        manifold = SlowManifold(slow, model)
        t_final = float(np.interp(case.target.final_mach, slow.arrays["mach"],
                                  slow.arrays["time"]))
        for label, d in DISPERSIONS:
            for measured in (False, True):
                if d.nominal and measured:
                    continue
                g = dataclasses.replace(case.guidance, dispersion=d, measured_outputs=measured)
                c = dataclasses.replace(case, guidance=g)
                flown = dispersed_model(model, d)
                law = Guidance(model, c, manifold, measurement_model=flown)
                f = fly(c, flown, law, time_limit=TIME_LIMIT_FACTOR * t_final)
                a = flight_arrays(flown, f.samples, guidance_model=model)
                rep = constraint_report(c, a)
                fuel = a["mass"][0] - a["mass"][-1]
                vs = f"{100 * (fuel / OPTIMUM_KG - 1):+.2f} %" if f.success else "-"
                over = " / ".join(f"{100 * rep[k]['max_overshoot']:.1f}"
                                  for k in ("dynamic_pressure", "axial_load", "heating"))
                end = "M 21" if f.success else f.message.split(" (")[0]
                print(f"| `{name}` | {label} | {'measured' if measured else 'model'} | {vs} | "
                      f"{over} % | {end} |", flush=True)


if __name__ == "__main__":
    main()
