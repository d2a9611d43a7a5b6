"""The mesh passes of `ssto optimize` alone, with and without carried multipliers.

Usage: python benchmarks/refine_passes_bench.py [--case configs/paper-qaQ.yaml]
                                                [--carry 10 none] [--start-cache FILE]
                                                [--derivatives compiled vm exact]

Solves the case's first terminal-climb start (climb 1 deg, the best of the four on `paper-qaQ`)
on the first mesh once, then, for each --carry value, the refinement from it as `ssto optimize`
runs it (``ocp.solve`` with the case's tolerances and the passes' IPOPT options
``REFINEMENT_IPOPT`` and ``REFINEMENT_WARM_IPOPT``, where the tree has them, warm-started from
that start on its mesh): ``carry_multipliers`` = the value (a multiple of the mesh tolerance)
or ``none``. Prints each pass (nodes, IPOPT iterations, mesh error, overshoot between nodes,
CPU seconds so far) and for each run the passes, final nodes, iterations, CPU time of the
refinement, objective, final time and fuel to M 21. With --start-cache the start's NLP point
and multipliers are kept in FILE (.npz) and read back by later runs (IPOPT then accepts them in
0 iterations). With --derivatives, each carry value is run once per kind of derivatives:
``compiled`` (the default of ``ssto optimize``: the Hessian and Jacobian assembled from
per-point ones compiled to machine code in the cache's directory of compiled functions), ``vm``
(assembled, the per-point functions in CasADi's virtual machine) and ``exact`` (CasADi's own,
the default here); each IPOPT solve then also prints its CPU seconds and IPOPT's ``t_proc`` of
the Hessian, the Jacobian and the constraints. The start is solved with the first kind. The
load average is printed before and after.
"""

import argparse
import dataclasses
import os
import time
from pathlib import Path

import numpy as np

from ssto_cli import ocp
from ssto_cli.io.cases import load_case
from ssto_cli.model.atmosphere import standard_atmosphere
from ssto_cli.model.dynamics import AscentModel
from ssto_cli.ocp import refine
from ssto_cli.optimal import ascent, optimize
from ssto_cli.optimal.optimize import initial_meshes, solver_options, verification_tolerances
from ssto_cli.results.figures import trajectory_key_figures
from ssto_cli.results.quantities import series

ROOT = Path(__file__).resolve().parents[1]


def _load() -> str:
    la = os.getloadavg()
    return f"load average {la[0]:.2f} {la[1]:.2f} {la[2]:.2f}"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--case", type=Path, default=ROOT / "configs" / "paper-qaQ.yaml")
    ap.add_argument("--carry", nargs="+", default=["10", "none"])
    ap.add_argument("--start-cache", type=Path, default=None)
    ap.add_argument("--derivatives", nargs="+", default=["exact"],
                    choices=["compiled", "vm", "exact"])
    args = ap.parse_args()
    print(_load(), flush=True)
    case = load_case(args.case).case
    _, path_tol = verification_tolerances(case.numerics.tolerance)
    model = AscentModel(case.vehicle, standard_atmosphere())
    asc = ascent.build_ascent(case, model)
    meshes = initial_meshes(case, len(asc.problem.phases))
    kinds = {
        "exact": ocp.SolverOptions(max_iterations=case.numerics.max_iterations),
        "vm": ocp.SolverOptions(max_iterations=case.numerics.max_iterations, hessian="assembled"),
        "compiled": solver_options(case),
    }
    options = kinds[args.derivatives[0]]
    tr = ocp.TRANSCRIPTIONS[case.numerics.transcription]()
    if args.start_cache is not None and args.start_cache.exists():
        d = np.load(args.start_cache)
        tp = ocp.transcribe(asc.problem, tr, meshes)
        start = ocp.solve_nlp(tp, d["z"], options, d["lam_g"], d["lam_x"])
    else:
        march = ascent.q_boundary_march(asc)
        start = ocp.solve(asc.problem, ascent.guess_with_climb(asc, *march, climb_deg=1.0),
                          transcription=tr, meshes=meshes, max_refinements=0, options=options)
        if args.start_cache is not None:
            np.savez(args.start_cache, z=start.z, lam_g=start.lam_g, lam_x=start.lam_x)
    print(f"start: {start.iterations} IPOPT iterations, objective {start.objective:.4f}",
          flush=True)
    real_solve_nlp = refine.solve_nlp

    def timed_solve_nlp(tp, z0, opts, *rest):
        c = time.process_time()
        sol = real_solve_nlp(tp, z0, opts, *rest)
        st = sol.stats
        print(f"    IPOPT {sol.iterations} iterations, {time.process_time() - c:.2f} s CPU; "
              f"t_proc Hessian {st.get('t_proc_nlp_hess_l', 0.0):.3f} s, Jacobian "
              f"{st.get('t_proc_nlp_jac_g', 0.0):.3f} s, constraints "
              f"{st.get('t_proc_nlp_g', 0.0):.3f} s", flush=True)
        return sol

    refine.solve_nlp = timed_solve_nlp
    # the passes' own IPOPT options, as ssto optimize gives them (none in earlier trees)
    refinement = getattr(optimize, "REFINEMENT_IPOPT", {})
    warm = ({"warm_extra": optimize.REFINEMENT_WARM_IPOPT}
            if hasattr(optimize, "REFINEMENT_WARM_IPOPT") else {})
    for kind, carry in [(k, c) for k in args.derivatives for c in args.carry]:
        options = dataclasses.replace(kinds[kind], extra={**kinds[kind].extra, **refinement},
                                      **warm)
        print(f"derivatives {kind}, carry {carry}:", flush=True)
        c0 = time.process_time()

        def progress(h: dict, c0: float = c0) -> None:
            print(f"  pass {int(h['pass'])}: {int(h['nodes'])} nodes, {int(h['iterations'])} "
                  f"iterations, mesh error {h['max_error']:.3g}, overshoot "
                  f"{100 * h['max_path_violation']:.3g} %, {time.process_time() - c0:.1f} s CPU",
                  flush=True)

        sol = ocp.solve(asc.problem, ascent.initial_guess(asc), transcription=tr,
                        tolerance=case.numerics.tolerance, path_tolerance=path_tol / 5.0,
                        max_nodes=case.numerics.mesh_nodes * 20, options=options,
                        meshes=meshes, max_refinements=case.numerics.max_refinements,
                        warm=start, progress=progress,
                        carry_multipliers=None if carry == "none" else float(carry))
        cpu = time.process_time() - c0
        kf = dict(trajectory_key_figures(series(ascent.trajectory_arrays(asc, sol)),
                                         case.target.final_mach))
        fuel = getattr(kf["fuel_to_mach21_kg"], "value", kf["fuel_to_mach21_kg"])
        nodes = sum(len(m) for m in sol.meshes)
        print(f"derivatives {kind}, carry {carry}: {len(sol.history)} passes, {nodes} "
              f"nodes, {sol.iterations} iterations, {cpu:.1f} s CPU, objective "
              f"{sol.objective:.4f}, t_f {sol.final_time:.2f} s, fuel to M 21 {fuel:.4f} kg, "
              f"success {sol.success}", flush=True)
    print(_load())


if __name__ == "__main__":
    main()
