"""The slow trajectory's march: this tree's slow control against another tree's, in one process.

Usage:
    python benchmarks/slow_march_bench.py OLD [--rounds 10]

OLD is a source tree of another version. Its ``ssto_cli/reduced/slow.py`` is loaded beside
this tree's (the rest of the package is this tree's, as in ``slow_search_bench.py``), and
``reduced_trajectory`` of paper-qaQ (240 energy steps) is run with one and then the other at
orders 0 and 1, the order of the two swapped every round. Prints the load average before and
after, the median and least CPU time of each march per version, their ratio, and whether the
two versions' trajectories are the same arrays bit for bit.
"""

from __future__ import annotations

import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from slow_search_bench import _load, setup  # noqa: E402


def main() -> None:
    args, versions, case, model = setup(__doc__, 10)
    from ssto_cli.reduced import reduce

    def march(name: str, order: int) -> dict:
        module = versions[name]
        for attr in ("search_slow_controls", "slow_control", "SearchRequest",
                     "infeasible_message"):  # the names reduce.py took from slow.py
            setattr(reduce, attr, getattr(module, attr))
        return reduce.reduced_trajectory(case, model, order=order).arrays

    try:
        found = {name: [march(name, order) for order in (0, 1)] for name in versions}
        times: dict[str, dict[int, list[float]]] = {n: {0: [], 1: []} for n in versions}
        names = list(versions)
        for r in range(args.rounds):
            for name in names[r % 2:] + names[:r % 2]:
                for order in (0, 1):
                    c0 = time.process_time()
                    march(name, order)
                    times[name][order].append(time.process_time() - c0)
    finally:
        march("this", 0)  # reduce.py with this tree's names again
    for order in (0, 1):
        old, this = times["old"][order], times["this"][order]
        print(f"order {order}: CPU old {statistics.median(old):.3f} s, this "
              f"{statistics.median(this):.3f} s (medians of {args.rounds}), ratio "
              f"{statistics.median(this) / statistics.median(old):.3f} ({min(this) / min(old):.3f}"
              f" least)")
    same = all(a.keys() == b.keys() and all((a[k] == b[k]).all() for k in a)
               for a, b in zip(found["old"], found["this"], strict=True))
    print(f"the same trajectories bit for bit: {'yes' if same else 'NO'}")
    print(f"load average after: {_load()}")


if __name__ == "__main__":
    main()
