"""The collocation layer against a hand-written CasADi script of the same transcription.

Usage: python benchmarks/ocp_peer_bench.py [--repeat 5] [--nodes 100 200 400 800]
                                           [--transcription hermite-simpson]

Both solve the shuttle reentry (tests/shuttle.py; Betts 2010, example 6.1) by compressed
Hermite-Simpson on a uniform mesh without refinement, from the same guess with the same IPOPT
options: benchmarks/peer/shuttle_layer.py through ``ssto_cli.ocp`` (no verification),
benchmarks/peer/shuttle_casadi.py with CasADi alone. Each figure is the whole process (Python
start, imports, build, solve), the median of --repeat runs, the two run alternately; the ratio
is layer / peer. Beside the wall times, the CPU time (user + system) of each process, median
of the same runs: on a loaded machine the wall time is mostly waiting for a core, the CPU
time much less so. Both print their optimum, which must agree. The load average is printed
before and after.
"""

import argparse
import os
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent / "peer"


def _load() -> str:
    la = os.getloadavg()
    return f"load average {la[0]:.2f} {la[1]:.2f} {la[2]:.2f}"


def _cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def _run(script: str, *args: str) -> tuple[float, float, str]:
    """(wall, CPU, output) of one process."""
    c0, t0 = _cpu(), time.perf_counter()
    out = subprocess.run([sys.executable, str(HERE / script), *args], check=True,
                         capture_output=True, text=True).stdout.strip()
    return time.perf_counter() - t0, _cpu() - c0, out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--nodes", type=int, nargs="+", default=[100, 200, 400, 800])
    ap.add_argument("--transcription", default="hermite-simpson")
    args = ap.parse_args()
    print(_load())
    print("| nodes | layer (s) | CasADi script (s) | ratio | layer CPU (s) | script CPU (s) "
          "| CPU ratio | layer optimum (deg, iterations) | script optimum |")
    print("|---|---|---|---|---|---|---|---|---|")
    for n in args.nodes:
        lay, peer, lay_cpu, peer_cpu = [], [], [], []
        for _ in range(args.repeat):
            t, c, out_l = _run("shuttle_layer.py", str(n), args.transcription)
            lay.append(t)
            lay_cpu.append(c)
            t, c, out_p = _run("shuttle_casadi.py", str(n))
            peer.append(t)
            peer_cpu.append(c)
        ml, mp = statistics.median(lay), statistics.median(peer)
        cl, cp = statistics.median(lay_cpu), statistics.median(peer_cpu)
        print(f"| {n} | {ml:.2f} | {mp:.2f} | {ml / mp:.2f} | {cl:.2f} | {cp:.2f} | "
              f"{cl / cp:.2f} | {out_l} | {out_p} |", flush=True)
    print(_load())


if __name__ == "__main__":
    main()
