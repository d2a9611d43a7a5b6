"""Solve the q_max x Q_max grid of the optimize issue and print one line per point.

Usage: python scripts/grid_check.py [--out runs/grid.csv] [--vehicle FILE] [--points q/Q,...]

Each point is configs/paper.yaml with constraints.dynamic_pressure.limit = q_max, the initial
dynamic pressure = q_max and constraints.heating.limit = Q_max. Each line also says which
terminal mode the optimum took after M 21 (:func:`terminal_mode`).
"""

import argparse
import csv
import sys
import time
from pathlib import Path

import numpy as np
import yaml

from ssto_cli.io.cases import parse_case_text
from ssto_cli.io.results import Series, trajectory_key_figures
from ssto_cli.model import constants as C
from ssto_cli.optimal.optimize import run_optimize

ROOT = Path(__file__).resolve().parents[1]
Q_MAX = (1500, 1750, 2000, 2250, 2500)
HEAT_MAX = (300, 400, 500)


EDGE_BAND_M = 1000.0
"""Within this of the edge of the atmosphere, the flight is 'at the edge'."""


def terminal_mode(arrays: dict, case, final_mach: float = 21.0) -> dict:
    """The optimum's terminal climb after ``final_mach``: where the rocket burns, and how.

    ``rocket_low_kg`` and ``rocket_high_kg``: rocket propellant burned below and above 80 km
    (T_r/(g0 Isp_r) integrated, from the throttle and the maximum thrust); ``edge_time_s``:
    time within 1 km of the edge; ``edge_gamma_deg``: the flight-path angle at the end. The
    mode: ``powered climb`` when the rocket burns mostly below 80 km, ``zoom, late burn`` when
    mostly above, ``tangential`` when the flight rides the edge for more than 60 s, ``air-
    breathing zoom`` when the rocket burns under 100 kg after M 21.
    """
    t, mach, h = arrays["time"], arrays["mach"], arrays["altitude"]
    edge, rocket = case.target.atmosphere_edge, case.vehicle.rocket
    eta_r = arrays["throttle_rocket"]
    start = int(np.argmax(mach >= final_mach))
    sel = slice(start, None)
    flow = eta_r[sel] * rocket.max_thrust / (C.G0 * rocket.specific_impulse)
    dt = np.diff(t[sel], append=t[sel][-1])
    low = float(np.sum((flow * dt)[h[sel] < 80e3]))
    high = float(np.sum((flow * dt)[h[sel] >= 80e3]))
    at_edge = float(np.sum(dt[h[sel] > edge - EDGE_BAND_M]))
    if at_edge > 60.0:
        mode = "tangential"
    elif low + high < 100.0:
        mode = "air-breathing zoom"
    else:
        mode = "powered climb" if low >= high else "zoom, late burn"
    return {"terminal_mode": mode, "rocket_low_kg": round(low), "rocket_high_kg": round(high),
            "edge_time_s": round(at_edge, 1),
            "edge_gamma_deg": round(float(np.degrees(arrays["flight_path_angle"][-1])), 3)}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--out", type=Path, default=None)
    ap.add_argument("--vehicle", type=Path, default=None,
                    help="a vehicle file in place of paper.yaml's")
    ap.add_argument("--points", default=None,
                    help="only these points, as q_max/Q_max pairs: 2000/400,1500/500")
    args = ap.parse_args()
    base = yaml.safe_load((ROOT / "configs" / "paper.yaml").read_text())
    if args.vehicle is not None:
        base["vehicle"] = dict(base["vehicle"], file=str(args.vehicle.resolve()))
    points = [(q, heat) for q in Q_MAX for heat in HEAT_MAX]
    if args.points:
        points = [tuple(int(v) for v in p.split("/")) for p in args.points.split(",")]
    rows = []
    for q, heat in points:
        d = dict(base)
        d["name"] = f"grid-q{q}-Q{heat}"
        d["initial"] = dict(base["initial"], dynamic_pressure=f"{q} lbf/ft**2")
        d["constraints"] = dict(base["constraints"])
        d["constraints"]["dynamic_pressure"] = {"limit": f"{q} lbf/ft**2", "enabled": True}
        d["constraints"]["heating"] = {"limit": f"{heat} BTU/ft**2/s", "enabled": True}
        _, case = parse_case_text(yaml.safe_dump(d), ROOT / "configs" / "grid.yaml")
        t0 = time.perf_counter()
        o = run_optimize(case)
        wall = time.perf_counter() - t0
        kf = trajectory_key_figures({k: Series(v, "") for k, v in o.arrays.items()}, 21.0)
        fuel = kf["fuel_to_mach21_kg"].value * C.G0 / C.LBF
        row = {
            "q_max_psf": q, "Q_max_btu": heat, "success": o.success,
            "fuel_to_m21_lbf": round(fuel), "mass_in_orbit_kg": round(o.mass_in_orbit),
            "iterations": o.solution.iterations, "wall_s": round(wall, 1),
            "sequence": " > ".join(f"{a.constraint}" for a in o.arcs),
            **terminal_mode(o.arrays, case),
        }
        rows.append(row)
        print(row, flush=True)
        if not o.success:
            print("   ", o.message, flush=True)
    if args.out:
        with args.out.open("w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(rows[0]))
            w.writeheader()
            w.writerows(rows)
    return 0 if all(r["success"] for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
