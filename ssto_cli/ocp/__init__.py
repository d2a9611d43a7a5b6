"""A small direct-collocation layer for optimal control on CasADi and IPOPT.

It knows nothing of aerospace planes. Pose a problem as phases with states, controls,
dynamics and constraints (:mod:`ssto_cli.ocp.problem`), pick a transcription
(:mod:`ssto_cli.ocp.transcription`), and call :func:`solve`, which refines the mesh until the
local error estimate is under a tolerance; then :func:`verify` re-integrates the result
independently. See ``docs/ocp.md`` for a worked example.
"""

from ssto_cli.ocp.nlp import (
    PhaseGuess,
    SolveInterrupted,
    SolverOptions,
    TranscribedProblem,
    clear_stop,
    request_stop,
    solve_nlp,
    stop_requested,
    transcribe,
)
from ssto_cli.ocp.problem import (
    BoundaryConstraint,
    PathConstraint,
    Phase,
    PhaseEnds,
    Problem,
    Variable,
)
from ssto_cli.ocp.refine import prepare, refine_mesh, solve, uniform_mesh
from ssto_cli.ocp.solution import PhaseSolution, Solution, Violation
from ssto_cli.ocp.spikes import ControlSpike, control_spikes
from ssto_cli.ocp.transcription import (
    TRANSCRIPTIONS,
    HermiteSimpson,
    SeparatedHermiteSimpson,
    Transcription,
    Trapezoid,
)
from ssto_cli.ocp.verify import VerificationReport, mesh_errors, verify

__all__ = [
    "BoundaryConstraint",
    "ControlSpike",
    "HermiteSimpson",
    "PathConstraint",
    "Phase",
    "PhaseEnds",
    "PhaseGuess",
    "PhaseSolution",
    "Problem",
    "SeparatedHermiteSimpson",
    "SolveInterrupted",
    "Solution",
    "SolverOptions",
    "TRANSCRIPTIONS",
    "TranscribedProblem",
    "Transcription",
    "Trapezoid",
    "Variable",
    "VerificationReport",
    "Violation",
    "clear_stop",
    "control_spikes",
    "mesh_errors",
    "refine_mesh",
    "request_stop",
    "prepare",
    "solve",
    "solve_nlp",
    "stop_requested",
    "transcribe",
    "uniform_mesh",
    "verify",
]
