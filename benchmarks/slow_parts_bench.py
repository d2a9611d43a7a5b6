"""Parts of the slow control and of a guide run: where the time goes.

Usage: python benchmarks/slow_parts_bench.py [--repeat 5] [--guide] [--search]

* The compiled Eq. (21) objective of the slow control (``reduced.slow._compiled_objective``)
  on 496 points of the paper-qaQ ascent's flight envelope, in CasADi's virtual machine and as
  machine code (``numerics.compiled.native``, compiled into a temporary directory), called
  alternately through the buffer interface; median per point over ``--repeat`` rounds of 50
  calls, and the largest difference between the two.
* With ``--guide``: one ``ssto guide configs/paper-tracker.yaml`` in this process, the slow
  trajectory computed (a fresh cache directory holding only the compiled slow control), timed
  by part: the imports and the case, the slow trajectory, the closed-loop flight, the result
  file.
* With ``--search``: one slow-control search (as ``reduce_bench.py`` times it) by part: the
  compiled evaluation (atmosphere, engine decks and Eq. 21 in one C call per grid) and the
  rest (the search's own numpy and Python), with the points evaluated per search; medians
  over ``--repeat`` rounds (wall time, or with ``--cpu`` the process's CPU time, steadier
  under load).

Prints the load average before and after.
"""

import argparse
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CLOCK = time.perf_counter
"""The clock of ``--search``: wall time, or with ``--cpu`` the process's CPU time."""


def _load() -> str:
    return " ".join(f"{x:.2f}" for x in os.getloadavg())


def _timed(owner: object, name: str, label: str, parts: dict[str, float],
           count: tuple[dict[str, int], int] | None = None) -> None:
    """Replace ``owner.name`` by a wrapper that adds its time to ``parts[label]`` (and, with
    ``count = (points, i)``, the size of its argument ``i`` to ``points[label]``, or the
    argument itself when it is an int: the number of points)."""
    fn = getattr(owner, name)

    def wrapper(*args: object, **kw: object) -> object:
        t = CLOCK()
        try:
            return fn(*args, **kw)
        finally:
            parts[label] = parts.get(label, 0.0) + CLOCK() - t
            if count is not None:
                import numpy as np

                value = args[count[1]]
                size = value if isinstance(value, int) else int(np.size(value))
                count[0][label] = count[0].get(label, 0) + size
    setattr(owner, name, wrapper)


def objective(repeat: int) -> None:
    import numpy as np

    from ssto_cli.io.cases import load_case
    from ssto_cli.model.atmosphere import standard_atmosphere
    from ssto_cli.model.dynamics import AscentModel
    from ssto_cli.numerics.compiled import Compiled, native
    from ssto_cli.reduced import slow

    case = load_case(ROOT / "configs" / "paper-qaQ.yaml").case
    model = AscentModel(case.vehicle, standard_atmosphere())
    os.environ["SSTO_CACHE_DIR"] = "off"  # the function in CasADi's virtual machine
    slow._COMPILED.clear()
    vm = slow._compiled_objective(model).function
    with tempfile.TemporaryDirectory() as tmp:
        c = native(vm, Path(tmp))
    if c is vm:
        print("no C compiler: nothing to compare")
        return
    n = 496
    rng = np.random.default_rng(0)
    # (h, E, m, throttles, mode, limits: slow._INPUTS) over the ascent's envelope
    v = rng.uniform(900, 6000, n)
    h = rng.uniform(1.2e4, 6e4, n)
    energy = 0.5 * v**2 - model.mu / (model.earth_radius + h)
    limits = [np.full(n, x) for x in slow._limits(case.constraints)[:, 0]]
    args = [h, energy, np.full(n, 1.2e5), np.ones(n), np.zeros(n),
            rng.integers(0, len(model.vehicle.engine.modes), n).astype(float), *limits]
    fns = {"virtual machine": Compiled(vm.map(n)), "machine code": Compiled(c.map(n))}
    per: dict[str, list[float]] = {k: [] for k in fns}
    for _ in range(repeat):
        for name, fn in fns.items():
            fn.first(*args)
            t0 = time.perf_counter()
            for _ in range(50):
                fn.first(*args)
            per[name].append((time.perf_counter() - t0) / 50 / n)
    a, b = (fn.first(*args) for fn in fns.values())
    for name, t in per.items():
        print(f"Eq. (21) objective, {name}: {1e6 * statistics.median(t):.2f} us a point")
    finite = np.isfinite(a) & np.isfinite(b)
    rest = "equal" if np.array_equal(a[~finite], b[~finite], equal_nan=True) else "DIFFER"
    print(f"largest difference: {float(np.max(a[finite] - b[finite], initial=0.0)):.3g}, "
          f"{float(np.min(a[finite] - b[finite], initial=0.0)):.3g} (finite values; the "
          f"others {rest})")


def guide() -> None:
    t0 = time.perf_counter()
    from ssto_cli.cli import app
    from ssto_cli.guidance import result as guide_result
    from ssto_cli.guidance import simulate
    from ssto_cli.io import results
    from ssto_cli.io.cases import load_case

    load_case(ROOT / "configs" / "paper-tracker.yaml")
    parts = {"imports and the case": time.perf_counter() - t0}

    _timed(guide_result, "cached_reduced_trajectory", "the slow trajectory", parts)
    _timed(simulate, "fly", "the closed-loop flight", parts)
    _timed(results, "write_result", "the result file", parts)
    with tempfile.TemporaryDirectory() as tmp:
        os.environ["SSTO_CACHE_DIR"] = tmp
        from ssto_cli.model.atmosphere import standard_atmosphere
        from ssto_cli.model.dynamics import AscentModel
        from ssto_cli.reduced.slow import _compiled_objective  # compiled before the timing

        case = load_case(ROOT / "configs" / "paper-tracker.yaml").case
        _compiled_objective(AscentModel(case.vehicle, standard_atmosphere()))
        sys.argv = ["ssto", "guide", str(ROOT / "configs" / "paper-tracker.yaml"), "--out",
                    str(Path(tmp) / "guide.h5"), "-q"]
        t1 = time.perf_counter()
        try:
            app()
        except SystemExit:
            pass
        parts["the command, in all"] = time.perf_counter() - t1
    for label, t in parts.items():
        print(f"guide, {label}: {t:.2f} s")


def search(repeat: int) -> None:
    """One slow-control search (the reduce_bench's: 20 points along the paper-qaQ ascent, 5
    calls each) by part: the compiled evaluation and the rest (the search's own numpy and
    Python)."""
    import numpy as np

    from ssto_cli.io.cases import load_case
    from ssto_cli.model.atmosphere import standard_atmosphere
    from ssto_cli.model.dynamics import AscentModel
    from ssto_cli.numerics.compiled import Vectorized
    from ssto_cli.reduced import slow
    from ssto_cli.reduced.reduce import reduced_trajectory

    case = load_case(ROOT / "configs" / "paper-qaQ.yaml").case
    model = AscentModel(case.vehicle, standard_atmosphere())
    a = reduced_trajectory(case, model, order=0).arrays
    span = (0.5 * case.initial.altitude, case.target.atmosphere_edge)
    at = np.linspace(0, len(a["energy"]) - 1, 20).astype(int)
    parts: dict[str, float] = {}
    points: dict[str, int] = {}

    _timed(Vectorized, "evaluate", "compiled evaluation", parts, (points, 1))
    rounds: dict[str, list[float]] = {}
    calls = 5 * at.size
    for k in at:  # compiled and warm before the timing
        slow.slow_control(model, case.constraints, a["energy"][k], a["mass"][k], span)
    for _ in range(repeat):
        parts.clear()
        points.clear()
        t0 = CLOCK()
        for k in at:
            for _ in range(5):
                slow.slow_control(model, case.constraints, a["energy"][k], a["mass"][k], span)
        total = CLOCK() - t0
        rounds.setdefault("one search, in all", []).append(total / calls)
        for label, t in parts.items():
            rounds.setdefault(label, []).append(t / calls)
        rounds.setdefault("the rest", []).append((total - sum(parts.values())) / calls)
    for label, ts in rounds.items():
        count = f", {points[label] / calls:.0f} points" if label in points else ""
        print(f"search, {label}: {statistics.median(ts) * 1e6:.0f} us{count}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--guide", action="store_true")
    ap.add_argument("--search", action="store_true", help="one search by part")
    ap.add_argument("--cpu", action="store_true",
                    help="--search in CPU time (time.process_time) instead of wall time")
    args = ap.parse_args()
    if args.cpu:
        global CLOCK
        CLOCK = time.process_time
    print(f"load average before: {_load()}", flush=True)
    if args.guide:
        guide()
    if args.search:
        search(args.repeat)
    objective(args.repeat)
    print(f"load average after: {_load()}")


if __name__ == "__main__":
    main()
