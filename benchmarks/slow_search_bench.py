"""One Eq. (21) search: this tree's slow control against another tree's, in one process.

Usage:
    python benchmarks/slow_search_bench.py OLD [--rounds 30]

OLD is a source tree of another version (for example ``git archive <commit> | tar -x -C
OLD``). Its ``ssto_cli/reduced/slow.py`` is loaded beside this tree's (the rest of the
package is this tree's), and the two are called alternately on the 20 slow states of the
paper-qaQ ascent that ``reduce_bench.py`` times (each round: the 20 states, 3 calls each,
one version then the other, the order swapped every round). Both feel the same load, so
their ratio is steadier under load than two processes'. Prints the load average before and
after, the median and least CPU time of one search per version over the rounds, their
ratio, and whether the two gave the same slow controls (every field and the flight at the
chosen point, bit for bit; otherwise whether the settings and active limits are the same, and
the largest relative difference of the numbers).
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _load() -> str:
    return " ".join(f"{x:.2f}" for x in os.getloadavg())


def _module(path: Path, name: str) -> object:
    spec = importlib.util.spec_from_file_location(name, path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module  # (its dataclasses look their module up)
    spec.loader.exec_module(module)
    return module


def setup(doc: str | None, rounds: int) -> tuple:
    """The command line (OLD, ``--rounds``), the two versions' ``slow`` modules, paper-qaQ's
    case and model; the load average printed."""
    ap = argparse.ArgumentParser(description=doc)
    ap.add_argument("old", type=Path, help="the other version's source tree")
    ap.add_argument("--rounds", type=int, default=rounds)
    args = ap.parse_args()
    print(f"load average before: {_load()}", flush=True)
    sys.path.insert(0, str(ROOT))
    from ssto_cli.io.cases import load_case
    from ssto_cli.model.atmosphere import standard_atmosphere
    from ssto_cli.model.dynamics import AscentModel
    from ssto_cli.reduced import slow

    versions = {"old": _module(args.old.resolve() / "ssto_cli" / "reduced" / "slow.py",
                               "slow_old"), "this": slow}
    case = load_case(ROOT / "configs" / "paper-qaQ.yaml").case
    return args, versions, case, AscentModel(case.vehicle, standard_atmosphere())


def main() -> None:
    args, versions, case, model = setup(__doc__, 30)
    import numpy as np

    from ssto_cli.reduced.reduce import reduced_trajectory
    a = reduced_trajectory(case, model, order=0).arrays
    span = (0.5 * case.initial.altitude, case.target.atmosphere_edge)
    states = [(a["energy"][k], a["mass"][k])
              for k in np.linspace(0, len(a["energy"]) - 1, 20).astype(int)]

    def search(module: object) -> list:
        return [module.slow_control(model, case.constraints, e, m, span)  # type: ignore[attr-defined]
                for e, m in states]

    found = {}
    for name, module in versions.items():  # compiled and warm before the timing
        found[name] = [(s.altitude, s.alpha, s.eta_ab, s.eta_r, s.mode, s.objective, s.active,
                        sorted(s.flight.items())) for s in search(module)]
    times: dict[str, list[float]] = {name: [] for name in versions}
    names = list(versions)
    for r in range(args.rounds):
        for name in names[r % 2:] + names[:r % 2]:
            c0 = time.process_time()
            for _ in range(3):
                search(versions[name])
            times[name].append((time.process_time() - c0) / (3 * len(states)))
    med = {name: statistics.median(t) for name, t in times.items()}
    for name, t in times.items():
        print(f"one search, {name}: CPU {1e3 * med[name]:.3f} ms (median of {args.rounds} "
              f"rounds), least {1e3 * min(t):.3f} ms")
    print(f"ratio this / old: {med['this'] / med['old']:.3f} (medians), "
          f"{min(times['this']) / min(times['old']):.3f} (least)")
    if found["old"] == found["this"]:
        print("the same slow controls: yes, bit for bit")
    else:  # the same settings and active limits, the numbers to within what?
        same = all(a[2:5] + (a[6],) == b[2:5] + (b[6],) and [k for k, _ in a[7]] == [
            k for k, _ in b[7]] for a, b in zip(found["old"], found["this"], strict=True))
        worst = max(abs(x - y) / max(abs(x), abs(y), 1e-300)
                    for a, b in zip(found["old"], found["this"], strict=True)
                    for x, y in [(a[0], b[0]), (a[1], b[1]), (a[5], b[5])]
                    + [(u, w) for (_, u), (_, w) in zip(a[7], b[7], strict=True)] if x != y)
        print(f"the same slow controls: {'the same settings and limits' if same else 'NO'}, "
              f"the numbers to {worst:.2g} relative (the largest difference)")
    print(f"load average after: {_load()}")


if __name__ == "__main__":
    main()
