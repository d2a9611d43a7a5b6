"""What CasADi's runtime costs a point: a map of a library's function against the map compiled in.

Usage:
    python benchmarks/map_call_bench.py [--points 400] [--calls 2000]

A trivial function (x y) compiled to machine code (``numerics.compiled.native``, a temporary
directory), evaluated at ``--points`` points through its buffers (``Compiled``), ``--calls``
times: once as CasADi's map of the library's function (the runtime sets each point's call up)
and once as the library's own map of the points (one C loop). Prints the CPU time a point of
each, median of 7 repeats, and the load average.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--points", type=int, default=400)
    ap.add_argument("--calls", type=int, default=2000)
    args = ap.parse_args()
    import casadi as ca
    import numpy as np

    from ssto_cli.numerics.compiled import Compiled, native

    print("load average before: " + " ".join(f"{x:.2f}" for x in os.getloadavg()))
    x, y = ca.SX.sym("x"), ca.SX.sym("y")
    fn = ca.Function("product", [x, y], [x * y])
    n = args.points
    with tempfile.TemporaryDirectory() as tmp:
        lib = native(fn, Path(tmp))
        if lib is fn:
            raise SystemExit("no C compiler")
        inner = native(fn.map("product_map", "serial", n, [], []), Path(tmp))
        ways = {"CasADi's map of the library's function": Compiled(lib.map(n)),
                "the library's own map": Compiled(inner)}
        for name, c in ways.items():
            c.first(np.ones(n), np.ones(n))
            runs = []
            for _ in range(7):
                t0 = time.process_time()
                for _ in range(args.calls):
                    c._trigger()
                runs.append((time.process_time() - t0) / (args.calls * n))
            print(f"{name}: {1e6 * statistics.median(runs):.4f} us of CPU a point")
    print("load average after: " + " ".join(f"{x:.2f}" for x in os.getloadavg()))


if __name__ == "__main__":
    main()
