"""The optimum's check read back only for the very solution, case and tolerances it was made for."""

import dataclasses

import numpy as np

from ssto_cli import ocp
from ssto_cli.optimal.verification import forget_checks, verified


def _solved() -> tuple[ocp.Problem, ocp.Solution]:
    # x'' = u from rest at 0 to rest at 1 in unit time, a path limit on the speed
    phase = ocp.Phase(
        "move",
        states=(ocp.Variable("x"), ocp.Variable("v")),
        controls=(ocp.Variable("u", scale=6.0),),
        dynamics=lambda x, u: [x[1], u[0]],
        path=(ocp.PathConstraint("speed", lambda x, u: x[1], upper=1.4),),
        duration=(1.0, 1.0),
        initial_bounds={"x": (0, 0), "v": (0, 0)},
        final_bounds={"x": (1, 1), "v": (0, 0)},
        lagrange=lambda x, u: 0.5 * u[0] ** 2,
    )
    problem = ocp.Problem((phase,), objective=lambda ends: 0)
    guess = ocp.PhaseGuess(np.array([0.0, 1.0]), np.array([[0.0, 1.0], [0.0, 0.0]]),
                           np.zeros((1, 2)))
    return problem, ocp.solve(problem, [guess], segments=8, max_refinements=0)


def test_the_check_is_read_back_for_the_same_solution_only(tmp_path):
    problem, sol = _solved()
    direct = ocp.verify(problem, sol, state_tolerance=1e-3, path_tolerance=1e-2)
    first, reused = verified(problem, sol, {"case": 1}, 1e-3, 1e-2, tmp_path)
    assert not reused and first == direct
    again, reused = verified(problem, sol, {"case": 1}, 1e-3, 1e-2, tmp_path)
    assert reused and again == direct  # every field, the violations too, to the bit
    assert direct.path_violations  # the limit is crossed between nodes: a list to read back

    moved = dataclasses.replace(sol, phases=[dataclasses.replace(
        sol.phases[0], x=sol.phases[0].x + np.where(np.arange(sol.phases[0].x.size) == 5,
                                                     1e-15, 0.0).reshape(sol.phases[0].x.shape))])
    for args in ((problem, moved, {"case": 1}, 1e-3, 1e-2),  # a state moved by 1e-15
                 (problem, sol, {"case": 2}, 1e-3, 1e-2),  # another case
                 (problem, sol, {"case": 1}, 1e-4, 1e-2)):  # another tolerance
        _, reused = verified(*args, tmp_path)
        assert not reused


def test_no_cache_no_reuse(monkeypatch):
    monkeypatch.setenv("SSTO_CACHE_DIR", "off")
    problem, sol = _solved()
    for _ in range(2):
        _, reused = verified(problem, sol, {"case": 1}, 1e-3, 1e-2)
        assert not reused


def test_forgotten_checks_run_again(monkeypatch, tmp_path):
    monkeypatch.setenv("SSTO_CACHE_DIR", str(tmp_path))
    problem, sol = _solved()
    assert [verified(problem, sol, {"case": 1}, 1e-3, 1e-2)[1] for _ in range(2)] == [False, True]
    forget_checks()
    assert not (tmp_path / "verification").exists()
    assert not verified(problem, sol, {"case": 1}, 1e-3, 1e-2)[1]
