"""Compare a reduced-order result with a full-order optimum of the same case (cf. Fig. 3).

Usage: python scripts/compare_reduced.py REDUCE.h5 OPTIMIZE.h5 [--plot FIG.png]

Prints the altitude difference at equal speed over M 3 to M 21 (the terminal climb
excluded), the difference in fuel to M 21, and where the two part; with --plot, the paper's
Fig. 3: both in altitude against speed.
"""

import argparse
from pathlib import Path

import numpy as np

from ssto_cli.io.results import read_result, summary_json
from ssto_cli.model import constants as C


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("reduced", type=Path)
    ap.add_argument("full", type=Path)
    ap.add_argument("--plot", type=Path, default=None)
    args = ap.parse_args()
    red, full = read_result(args.reduced), read_result(args.full)
    r = {k: s.values for k, s in red.arrays.items()}
    f = {k: s.values for k, s in full.arrays.items()}
    v21 = float(np.interp(21.0, f["mach"], f["speed"]))
    v = np.linspace(f["speed"][0] * 1.02, v21, 400)
    i_full = np.argmax(f["speed"])  # the full-order speed rises until the climb-out
    h_full = np.interp(v, f["speed"][: i_full + 1], f["altitude"][: i_full + 1])
    h_red = np.interp(v, r["speed"], r["altitude"])
    dh = h_red - h_full
    fr, ff = summary_json(red)["fuel_to_mach21_kg"], summary_json(full)["fuel_to_mach21_kg"]
    k = int(np.argmax(np.abs(dh)))
    print(f"altitude difference (reduced - full) over M 3-21 at equal speed: "
          f"RMS {np.sqrt(np.mean(dh**2)):.0f} m, largest {dh[k]:+.0f} m at V = {v[k]:.0f} m/s "
          f"(M {np.interp(v[k], f['speed'], f['mach']):.1f})")
    print(f"fuel to M 21: reduced {fr * C.G0 / C.LBF:,.0f} lbf, full {ff * C.G0 / C.LBF:,.0f} lbf,"
          f" difference {100 * (fr / ff - 1):+.2f} %")
    apart = np.flatnonzero(np.abs(dh) > 500.0)
    if apart.size:
        print(f"they part by more than 500 m from V = {v[apart[0]]:.0f} m/s "
              f"(M {np.interp(v[apart[0]], f['speed'], f['mach']):.1f})")
    else:
        print("they stay within 500 m of each other up to M 21")
    if args.plot:
        from ssto_cli.report import plots

        plots.plot_altitude_speed(
            args.plot, [("full order (ssto optimize)", f), ("reduced order (ssto reduce)", r)],
            95760.518, 4542610.67, title="Reduced- against full-order ascent (cf. Fig. 3)")


if __name__ == "__main__":
    main()
