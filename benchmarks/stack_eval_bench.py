"""The spline stacks' evaluation on the slow control's own calls: this tree against scipy.

Usage: python benchmarks/stack_eval_bench.py [--repeat 7]

Runs ``ssto reduce configs/paper-qaQ.yaml --order 1`` in this process (the cache off, so that
every slow-control call is made) and records the arguments of every call of the atmosphere's
``SplineStack1D`` and the engine decks' ``SplineStack2D``. Then times, on those recorded
arguments, the stacks' piecewise-polynomial evaluation (``numerics/spline.py``) and scipy's
compiled ``BSpline`` / ``NdBSpline`` with the same stacked coefficients (as the stacks
evaluated through before, once scipy.interpolate was imported), alternately, ``--repeat``
times each; prints the medians of the total over all calls, their ratio, the largest
difference between the two in units of each spline's largest value, and the load average.
"""

import argparse
import os
import statistics
import sys
import tempfile
import time

import numpy as np


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--repeat", type=int, default=7)
    args = parser.parse_args()
    os.environ["SSTO_CACHE_DIR"] = "off"
    from ssto_cli.numerics import spline

    calls: dict[type, list[tuple[object, tuple[np.ndarray, ...]]]] = {
        spline.SplineStack1D: [], spline.SplineStack2D: []}
    originals = {cls: cls.__call__ for cls in calls}
    for cls in calls:
        original = originals[cls]

        def record(self, *a, _original=original, _cls=cls):
            calls[_cls].append((self, tuple(np.array(x, dtype=float) for x in a)))
            return _original(self, *a)

        cls.__call__ = record
    from ssto_cli.cli import app

    with tempfile.TemporaryDirectory() as tmp:
        try:
            app(["reduce", "configs/paper-qaQ.yaml", "--order", "1", "--quiet",
                 "--out", os.path.join(tmp, "r.h5")])
        except SystemExit:
            pass
    for cls, original in originals.items():
        cls.__call__ = original
    from scipy.interpolate import BSpline, NdBSpline

    print(f"load average before: {os.getloadavg()}")
    for cls, recorded in calls.items():
        if not recorded:
            continue
        refs = {}
        for stack, _ in recorded:
            if id(stack) not in refs:
                refs[id(stack)] = _through_scipy(stack, BSpline, NdBSpline)
        points = sum(a[0].size for _, a in recorded)
        worst = 0.0
        for stack, a in recorded:
            new, old = stack(*a), refs[id(stack)](*a)
            scale = np.max(np.abs(old).reshape(old.shape[0], -1), axis=1)
            scale = scale.reshape((-1,) + (1,) * (old.ndim - 1))
            worst = max(worst, float(np.max(np.abs(new - old) / np.spacing(scale))))
        pairs = [(stack, refs[id(stack)], a) for stack, a in recorded]
        times: dict[str, list[float]] = {"numpy (pieces)": [], "scipy": []}
        for _ in range(args.repeat):
            for name, which in (("numpy (pieces)", 0), ("scipy", 1)):
                t0 = time.perf_counter()
                for p in pairs:
                    p[which](*p[2])
                times[name].append(time.perf_counter() - t0)
        med = {k: statistics.median(v) for k, v in times.items()}
        print(f"{cls.__name__}: {len(recorded)} calls, {points} points, {len(refs)} stack(s), "
              f"largest difference {worst:.0f} ULP of the spline's largest value")
        for k, v in med.items():
            print(f"  {k:15s} {1e3 * v:8.2f} ms (median of {args.repeat})")
        print(f"  ratio numpy / scipy {med['numpy (pieces)'] / med['scipy']:.2f}")
    print(f"load average after: {os.getloadavg()}")


def _through_scipy(stack, bspline, ndbspline):
    """scipy's evaluation of a stack's coefficients: (number of splines, *shape of x)."""
    s0 = stack._first
    if hasattr(s0, "knots"):
        ref = bspline(s0.knots, stack._coeffs, s0.degree, extrapolate=False)

        def one(x):
            return np.moveaxis(ref(np.clip(x, s0.x_min, s0.x_max)), -1, 0)
        return one
    ref2 = ndbspline((s0.knots_x, s0.knots_y), stack._coeffs, (s0.degree_x, s0.degree_y),
                     extrapolate=False)

    def two(x, y):
        xb, yb = np.broadcast_arrays(x, y)
        p = np.stack([np.clip(xb, s0.x_min, s0.x_max), np.clip(yb, s0.y_min, s0.y_max)], -1)
        return np.moveaxis(ref2(p), -1, 0)
    return two


if __name__ == "__main__":
    sys.exit(main())
