"""CPU time of building IPOPT for the warm start of ssto optimize on a result's own mesh.

Usage: python benchmarks/warm_build_bench.py RESULT.h5   (a result of configs/paper-qaQ.yaml)

In one process, alternately 4 times each: the NLP transcribed on the mesh the result ended on,
then ``casadi.nlpsol`` built with the exact Hessian of the Lagrangian (what a warm start built
before) and with IPOPT's limited-memory approximation (the 0-iteration check of
``ssto_cli.ocp.refine._solve_warm``). Prints the construction's CPU time (``process_time``)
per run and the medians, and the load average.
"""

import os
import statistics
import sys
import time
from pathlib import Path

import casadi as ca

from ssto_cli.io.cases import load_case
from ssto_cli.io.results import read_result
from ssto_cli.model.atmosphere import standard_atmosphere
from ssto_cli.ocp.refine import _transcription
from ssto_cli.ocp.transcription import TRANSCRIPTIONS
from ssto_cli.optimal import ascent
from ssto_cli.optimal.ascent import AscentModel
from ssto_cli.optimal.optimize import warm_start_meshes

case = load_case(Path("configs/paper-qaQ.yaml")).case
start = read_result(Path(sys.argv[1]))
arrays = {k: s.values for k, s in start.arrays.items()}
meshes = warm_start_meshes(arrays, 2)
model = AscentModel(case.vehicle, standard_atmosphere())
ap = ascent.build_ascent(case, model)
tr = TRANSCRIPTIONS[case.numerics.transcription]()
res = {"exact": [], "limited-memory": []}
for _ in range(4):
    for h in res:
        tp = _transcription(ap.problem, tr, list(meshes), 1)
        c0 = time.process_time()
        ipopt = {"sb": "yes", "print_level": 0, "hessian_approximation": h}
        ca.nlpsol("ocp", "ipopt", tp.nlp, {"print_time": False, "ipopt": ipopt})
        res[h].append(time.process_time() - c0)
for h, v in res.items():
    runs = " ".join(f"{x:.3f}" for x in v)
    print(f"{h}: nlpsol construction CPU {statistics.median(v):.3f} s (median of {len(v)}: {runs})")
print(f"load average {os.getloadavg()[0]:.2f}")
