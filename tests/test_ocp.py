"""The generic collocation layer on problems whose optimum is known in closed form."""

import numpy as np
import pytest
from scipy.optimize import brentq

from ssto_cli import ocp

G = 9.80665


def _double_integrator(duration=(1.0, 1.0), path=(), final_x=1.0, v0=0.0, vf=0.0, name="move"):
    return ocp.Phase(
        name,
        states=(ocp.Variable("x"), ocp.Variable("v")),
        controls=(ocp.Variable("u", scale=6.0),),
        dynamics=lambda x, u: [x[1], u[0]],
        path=path,
        duration=duration,
        initial_bounds={"x": (0, 0), "v": (v0, v0)},
        final_bounds={"x": (final_x, final_x), "v": (vf, vf)},
        lagrange=lambda x, u: 0.5 * u[0] ** 2,
    )


def _line_guess(x0, x1, nu=1, t1=1.0):
    return ocp.PhaseGuess(np.array([0.0, t1]), np.array([x0, x1], float).T, np.zeros((nu, 2)))


ALL = ["hermite-simpson", "hermite-simpson-separated", "trapezoid"]


@pytest.mark.parametrize("transcription", ALL)
def test_minimum_energy_double_integrator(transcription):
    """min int u^2/2, x'' = u, rest to rest over unit distance and time: u = 6 - 12 t, J = 6."""
    problem = ocp.Problem((_double_integrator(),), objective=lambda e: 0)
    sol = ocp.solve(
        problem,
        [_line_guess([0, 0], [1, 0])],
        segments=10,
        transcription=transcription,
        tolerance=1e-7,
    )
    assert sol.success, sol.message
    # the trapezoid is second order: its quadrature of u^2 carries an O(h^2) error
    assert sol.objective == pytest.approx(6.0, rel=1e-5 if transcription != "trapezoid" else 5e-4)
    t, x, u = sol.phases[0].sample(3)
    # trapezoidal controls are first order at the ends (Betts 2010, 4.6.3)
    np.testing.assert_allclose(
        u[0], 6 - 12 * t, atol=2e-2 if transcription != "trapezoid" else 6e-2
    )
    np.testing.assert_allclose(x[0], 3 * t**2 - 2 * t**3, atol=1e-4)


@pytest.mark.parametrize("transcription", ALL)
def test_bryson_denham_state_constraint(transcription):
    """Bryson-Denham: x <= l = 1/9 on an arc; J* = 4/(9 l) = 4 (Bryson and Ho 1975, 3.11)."""
    ell = 1.0 / 9.0
    path = (ocp.PathConstraint("position", lambda x, u: x[0], upper=ell, scale=ell, units="m"),)
    phase = _double_integrator(path=path, final_x=0.0, v0=1.0, vf=-1.0)
    problem = ocp.Problem((phase,), objective=lambda e: 0)
    sol = ocp.solve(
        problem,
        [_line_guess([0, 1], [0, -1])],
        segments=30,
        transcription=transcription,
        tolerance=1e-6,
    )
    assert sol.success, sol.message
    assert sol.objective == pytest.approx(4.0, rel=2e-3)
    report = ocp.verify(problem, sol, state_tolerance=1e-3, path_tolerance=1e-2)
    assert report.passed, report.message


def _brachistochrone(xf=10.0, yf=-5.0):
    """Minimum-time slide under gravity (states x, y, v; control theta from vertical)."""
    import casadi as ca

    phase = ocp.Phase(
        "slide",
        states=(ocp.Variable("x", 10.0), ocp.Variable("y", 5.0), ocp.Variable("v", 10.0)),
        controls=(ocp.Variable("theta", 1.0, 0.0, np.pi),),
        dynamics=lambda s, u: [s[2] * ca.sin(u[0]), -s[2] * ca.cos(u[0]), G * ca.cos(u[0])],
        duration=(0.5, 10.0),
        initial_bounds={"x": (0, 0), "y": (0, 0), "v": (0, 0)},
        final_bounds={"x": (xf, xf), "y": (yf, yf)},
    )
    return ocp.Problem((phase,), objective=lambda e: e[0].tf)


def _cycloid_time(xf=10.0, drop=5.0):
    th = brentq(lambda th: (th - np.sin(th)) / (1 - np.cos(th)) - xf / drop, 1e-3, 2 * np.pi - 1e-3)
    radius = drop / (1 - np.cos(th))
    return th * np.sqrt(radius / G)


def test_brachistochrone_free_final_time_both_transcriptions_agree():
    problem = _brachistochrone()
    guess = ocp.PhaseGuess(
        np.array([0.0, 2.0]), np.array([[0, 10], [0, -5], [0, 9.9]], float), np.full((1, 2), 1.5)
    )
    t_exact = _cycloid_time()
    hs = ocp.solve(problem, [guess], segments=20, tolerance=1e-7)
    sep = ocp.solve(
        problem, [guess], segments=20, tolerance=1e-7, transcription="hermite-simpson-separated"
    )
    tz = ocp.solve(problem, [guess], segments=20, transcription="trapezoid", tolerance=1e-6)
    assert hs.success and sep.success and tz.success, (hs.message, sep.message, tz.message)
    assert hs.final_time == pytest.approx(t_exact, rel=1e-6)
    # the two Hermite-Simpson forms discretize alike: the same optimum on the same meshes
    assert sep.final_time == pytest.approx(hs.final_time, rel=1e-9)
    assert [len(m) for m in sep.meshes] == [len(m) for m in hs.meshes]
    assert tz.final_time == pytest.approx(t_exact, rel=1e-4)
    report = ocp.verify(problem, hs)
    assert report.passed and report.max_state_error < 1e-5, report.message


def test_two_linked_phases_reproduce_the_single_phase_optimum():
    first = ocp.Phase(
        "first",
        states=(ocp.Variable("x"), ocp.Variable("v")),
        controls=(ocp.Variable("u", 6.0),),
        dynamics=lambda x, u: [x[1], u[0]],
        duration=(0.05, 0.95),
        initial_bounds={"x": (0, 0), "v": (0, 0)},
        lagrange=lambda x, u: 0.5 * u[0] ** 2,
    )
    second = ocp.Phase(
        "second",
        states=first.states,
        controls=first.controls,
        dynamics=first.dynamics,
        duration=(0.05, 0.95),
        final_bounds={"x": (1, 1), "v": (0, 0)},
        lagrange=first.lagrange,
    )
    total = ocp.BoundaryConstraint("total time", lambda e: e[1].tf, 1.0, 1.0)
    problem = ocp.Problem((first, second), objective=lambda e: 0, boundary=(total,))
    g1 = ocp.PhaseGuess(np.array([0.0, 0.4]), np.array([[0, 0.3], [0, 1]], float), np.zeros((1, 2)))
    g2 = ocp.PhaseGuess(np.array([0.0, 0.6]), np.array([[0.3, 1], [1, 0]], float), np.zeros((1, 2)))
    sol = ocp.solve(problem, [g1, g2], segments=8)
    assert sol.success, sol.message
    assert sol.objective == pytest.approx(6.0, rel=1e-6)
    assert sol.phases[1].t0 == pytest.approx(sol.phases[0].tf)
    np.testing.assert_allclose(sol.phases[1].x[:, 0], sol.phases[0].x[:, -1], atol=1e-9)


def test_infeasible_problem_names_the_constraint():
    path = (ocp.PathConstraint("position", lambda x, u: x[0], upper=0.5, scale=1.0, units="m"),)
    problem = ocp.Problem((_double_integrator(path=path),), objective=lambda e: 0)
    sol = ocp.solve(
        problem,
        [_line_guess([0, 0], [1, 0])],
        segments=10,
        options=ocp.SolverOptions(max_iterations=200),
    )
    assert not sol.success
    assert "position" in sol.message or "x" in sol.message
    assert sol.violations, "a failed solve must list violated constraints"


def test_error_estimate_falls_with_refinement_at_the_scheme_order():
    problem = _brachistochrone()
    guess = ocp.PhaseGuess(
        np.array([0.0, 2.0]), np.array([[0, 10], [0, -5], [0, 9.9]], float), np.full((1, 2), 1.5)
    )
    errs = []
    for n in (8, 16):
        sol = ocp.solve(problem, [guess], segments=n, max_refinements=0, tolerance=1.0)
        errs.append(ocp.mesh_errors(sol.phases[0]).max())
    # Hermite-Simpson: local error ~ h^5 per segment -> halving h cuts it by ~32 (allow 8)
    assert errs[0] / errs[1] > 8


def test_the_error_estimates_gauss_rule_is_numpys_to_the_bit():
    import importlib

    verify = importlib.import_module("ssto_cli.ocp.verify")  # the module, not ocp.verify
    x, w = np.polynomial.legendre.leggauss(5)
    assert np.array_equal(verify._GL_X, 0.5 * (x + 1.0))
    assert np.array_equal(verify._GL_W, 0.5 * w)


def test_the_mapped_point_function_is_all_with_only_the_phases_outputs():
    import casadi as ca

    constraint = ocp.PathConstraint("speed", lambda x, u: x[1] * u[0], -2.0, 2.0)
    with_path = _double_integrator(path=(constraint,))
    no_cost = ocp.Phase("free", states=with_path.states, controls=with_path.controls,
                        dynamics=lambda x, u: [x[1], u[0]], duration=(1.0, 1.0))
    rng = np.random.default_rng(0)
    x, u = rng.normal(size=(2, 1)), rng.normal(size=(1, 1))
    for phase, outputs in ((with_path, ("f", "g", "L")), (no_cost, ("f",))):
        fns = phase.functions()
        full = [np.asarray(v, float) for v in fns["all"].call([ca.DM(x), ca.DM(u)])]
        points = [np.asarray(v, float) for v in fns["points"].call([ca.DM(x), ca.DM(u)])]
        assert fns["points"].n_out() == len(outputs)
        for k, name in enumerate(outputs):
            assert np.array_equal(points[k], full[("f", "g", "L").index(name)])
    assert not np.any(full[1].size)  # no path: g has no rows
    assert np.array_equal(full[2], [[0.0]])  # no running cost: L is 0


def test_a_path_overshoot_splits_its_segment_in_proportion_and_its_neighbours():
    # a corner of the controls inside a segment: the overshoot falls as h, so a segment
    # 6 times over the path tolerance is cut in 6, and its neighbours in two (the corner
    # moves by up to a segment when solved again); a state error alone splits no neighbour
    mesh = np.linspace(0.0, 1.0, 6)
    quiet = np.zeros(5)
    path = np.array([0.0, 0.0, 6e-3, 0.0, 0.0])
    new = ocp.refine_mesh(mesh, quiet, 1e-6, 4, path, 1e-3)
    counts = [int(np.sum((new > a + 1e-12) & (new < b - 1e-12))) + 1
              for a, b in zip(mesh[:-1], mesh[1:], strict=True)]
    assert counts == [1, 2, 6, 2, 1], counts
    assert len(ocp.refine_mesh(mesh, quiet, 1e-6, 4, path * 0.5, 1e-2)) == len(mesh)


def test_a_refined_mesh_is_graded():
    # one segment cut in eight beside a long one: the long one is halved until it is at most
    # four times its neighbour, and nothing else changes
    mesh = np.array([0.0, 0.1, 1.0])
    new = ocp.refine_mesh(mesh, np.array([0.05, 0.0]), 1e-6, 4)
    h = np.diff(new)
    assert np.all(h[1:] <= 4 * h[:-1] * (1 + 1e-9)) and np.all(h[:-1] <= 4 * h[1:] * (1 + 1e-9))
    assert np.count_nonzero(new <= 0.1 + 1e-12) == 9  # the cut segment: 8 parts
    assert new[-1] == 1.0 and len(new) > 10


def test_the_pass_whose_limits_hold_best_is_kept(monkeypatch):
    # a control corner on a limit can move between passes: when the last pass overshoots a
    # limit between its points more than an earlier one within the mesh tolerance, the
    # earlier one is returned, and the message says so
    from ssto_cli.ocp import refine

    script = iter([2e-3, 2e-2])
    monkeypatch.setattr(
        refine, "segment_path_violations", lambda ps: np.full(len(ps.t) - 1, next(script))
    )
    problem = ocp.Problem((_double_integrator(),), objective=lambda e: 0)
    sol = ocp.solve(problem, [_line_guess([0, 0], [1, 0])], segments=10, tolerance=1e-7,
                    path_tolerance=1e-3, max_refinements=1)
    assert [h["max_path_violation"] for h in sol.history] == [2e-3, 2e-2]
    assert len(sol.meshes[0]) == 11, "the first pass's mesh"
    assert "pass 0 of 1 kept" in sol.message
    assert sol.stats["max_path_violation_between_nodes"] == 2e-3


def test_warm_start_on_the_same_mesh_takes_fewer_iterations():
    problem = _brachistochrone()
    guess = ocp.PhaseGuess(
        np.array([0.0, 2.0]), np.array([[0, 10], [0, -5], [0, 9.9]], float), np.full((1, 2), 1.5)
    )
    cold = ocp.solve(problem, [guess], segments=20, max_refinements=0, tolerance=1.0)
    warm = ocp.solve(problem, [guess], segments=20, max_refinements=0, tolerance=1.0, warm=cold)
    assert warm.success
    assert warm.iterations < cold.iterations
    assert warm.final_time == pytest.approx(cold.final_time, rel=1e-8)


def test_a_warm_start_at_the_optimum_returns_it_and_one_short_of_it_iterates(monkeypatch):
    # on the same mesh IPOPT is first checked at 0 iterations (no exact Hessian built): at the
    # optimum that is the answer; from a point short of it, the full solve follows
    from ssto_cli.ocp import refine

    calls: list[tuple[int, str]] = []
    real = refine.solve_nlp

    def spy(tp, z0, options, *lam):
        calls.append((options.max_iterations, options.extra.get("hessian_approximation", "")))
        return real(tp, z0, options, *lam)

    monkeypatch.setattr(refine, "solve_nlp", spy)
    problem = _brachistochrone()
    guess = ocp.PhaseGuess(
        np.array([0.0, 2.0]), np.array([[0, 10], [0, -5], [0, 9.9]], float), np.full((1, 2), 1.5)
    )
    kw = {"segments": 20, "max_refinements": 0, "tolerance": 1.0}
    cold = ocp.solve(problem, [guess], **kw)
    calls.clear()
    again = ocp.solve(problem, [guess], warm=cold, **kw)
    assert again.success and again.iterations == 0
    assert np.array_equal(again.z, cold.z)
    assert calls == [(0, "limited-memory")], "the check alone, the exact Hessian never built"
    short = ocp.solve(problem, [guess], options=ocp.SolverOptions(max_iterations=3), **kw)
    assert not short.success
    calls.clear()
    resumed = ocp.solve(problem, [guess], warm=short, **kw)
    assert calls == [(0, "limited-memory"), (3000, "")]
    assert resumed.success and resumed.iterations > 0
    assert resumed.objective == pytest.approx(cold.objective, rel=1e-8)


def test_starts_on_one_mesh_share_the_nlp_and_stay_independent():
    """A multi-start builds the NLP once; each start's solve is its own (not the last one's)."""
    problem = _brachistochrone()

    def guess(t1, vf):
        return ocp.PhaseGuess(np.array([0.0, t1]), np.array([[0, 10], [0, -5], [0, vf]], float),
                              np.full((1, 2), 1.5))

    first = ocp.solve(problem, [guess(2.0, 9.9)], segments=20, max_refinements=0)
    second = ocp.solve(problem, [guess(4.0, 3.0)], segments=20, max_refinements=0)
    again = ocp.solve(problem, [guess(2.0, 9.9)], segments=20, max_refinements=0)
    assert second.build_time < 0.2 * first.build_time  # the NLP and its solver reused
    assert second.iterations != first.iterations  # from its own guess
    assert again.iterations == first.iterations and np.array_equal(again.z, first.z)
    assert second.final_time == pytest.approx(first.final_time, rel=1e-8)
    other = ocp.solve(problem, [guess(2.0, 9.9)], segments=21, max_refinements=0)
    assert other.build_time > 0.2 * first.build_time  # another mesh, another NLP


def _shuttle():
    import shuttle

    return shuttle


@pytest.mark.parametrize("transcription", ["hermite-simpson", "hermite-simpson-separated"])
def test_shuttle_reentry_reaches_the_published_crossrange_on_a_fixed_mesh(transcription):
    """Betts (2010) example 6.1 on 100 nodes, no refinement: theta_f = 34.1412 deg."""
    sh = _shuttle()
    sol = ocp.solve(
        sh.problem(), [sh.guess()], transcription=transcription, segments=99, max_refinements=0
    )
    # a fixed mesh: IPOPT's convergence is the verdict, the mesh flag is reported beside it
    assert sol.ipopt_success and sol.success, sol.message
    assert sol.mesh_converged is False  # 100 nodes do not reach the default 1e-6
    assert "on a fixed mesh" in sol.message
    assert not sol.control_spikes
    assert np.degrees(-sol.objective) == pytest.approx(sh.PUBLISHED_LATITUDE_DEG, abs=1e-4)
    assert sol.final_time == pytest.approx(sh.PUBLISHED_FINAL_TIME_S, abs=0.01)
    assert sol.build_time > 0 and sol.solve_time > 0


def test_refined_solve_fails_when_the_mesh_misses_its_tolerance():
    sh = _shuttle()
    sol = ocp.solve(sh.problem(), [sh.guess()], segments=20, max_refinements=1, tolerance=1e-9)
    assert sol.ipopt_success and sol.mesh_converged is False
    assert not sol.success
    assert "after 1 refinements" in sol.message


def _spiky_phase_solution(spike):
    """A phase whose bank angle is smooth but for one control point."""
    sh = _shuttle()
    phase = sh.problem().phases[0]
    t = np.linspace(0.0, 100.0, 11)
    tc = np.linspace(0.0, 100.0, 21)
    u = np.vstack([0.3 + 0.001 * tc, -1.0 + 0.002 * tc])
    u[1, 7] += spike
    return ocp.PhaseSolution(
        phase, ocp.HermiteSimpson(), t, np.zeros((6, 11)), np.zeros((6, 11)), tc, u
    )


def test_spike_check_flags_a_lone_control_point_and_nothing_smooth():
    ps = _spiky_phase_solution(-0.5)  # 0.5 rad against a 1.57 rad bank range
    (spike,) = ocp.control_spikes(ps)
    assert (spike.control, spike.index) == ("beta", 7)
    assert spike.value == pytest.approx(ps.u[1, 7])
    assert spike.neighbours == pytest.approx(-1.0 + 0.002 * ps.t_controls[7])
    assert "beta spikes to" in spike.describe()
    assert ocp.control_spikes(_spiky_phase_solution(0.0)) == []
    assert ocp.control_spikes(_spiky_phase_solution(-0.2)) == []  # under 0.2 of the range
    # a switch between the bounds over two points is not a spike
    sw = _spiky_phase_solution(0.0)
    sw.u[1, :10], sw.u[1, 10:] = -1.5, 0.0
    assert ocp.control_spikes(sw) == []
    # a quadratic peak has equal excursions at its neighbours
    qd = _spiky_phase_solution(0.0)
    qd.u[1] = -0.1 - 1e-4 * (qd.t_controls - 50.0) ** 2
    assert ocp.control_spikes(qd) == []


def test_a_spiky_local_optimum_is_named_and_refined_away():
    """From a poor guess the compressed form stops at a discrete optimum with one bank spike."""
    sh = _shuttle()
    deg = np.pi / 180
    x0 = [260000.0, 0.0, 0.0, 25600.0, -deg, 90 * deg]
    x1 = [80000.0, 0.0, 0.0, 2500.0, -5 * deg, 90 * deg]
    guess = ocp.PhaseGuess(
        np.array([0.0, 2000.0]), np.array([x0, x1]).T, np.array([[0.0, 0.0], [-45 * deg] * 2])
    )
    fixed = ocp.solve(sh.problem(), [guess], segments=99, max_refinements=0)
    assert fixed.ipopt_success and fixed.control_spikes
    assert "isolated control spike" in fixed.message and "beta spikes to" in fixed.message
    assert np.degrees(-fixed.objective) < sh.PUBLISHED_LATITUDE_DEG - 0.01
    # refinement treats the spike as error even when the error estimate would let it be
    loose = ocp.solve(sh.problem(), [guess], segments=99, max_refinements=1, tolerance=1.0)
    assert len(loose.history) > 1 and loose.history[0]["spikes"] >= 1
    assert not loose.control_spikes and loose.success, loose.message
    assert np.degrees(-loose.objective) == pytest.approx(sh.PUBLISHED_LATITUDE_DEG, abs=1e-3)
    off = ocp.solve(
        sh.problem(), [guess], segments=99, max_refinements=1, tolerance=1.0, spike_threshold=None
    )
    assert len(off.history) == 1


def test_solver_options_route_casadi_options_to_casadi():
    opts = ocp.SolverOptions(extra={"expand": True, "linear_solver": "mumps"})
    assert opts.casadi()["expand"] is True and "expand" not in opts.ipopt()
    assert opts.ipopt()["linear_solver"] == "mumps" and "linear_solver" not in opts.casadi()
    problem = ocp.Problem((_double_integrator(),), objective=lambda e: 0)
    sol = ocp.solve(problem, [_line_guess([0, 0], [1, 0])], segments=10, options=opts)
    assert sol.success and sol.objective == pytest.approx(6.0, rel=1e-5)
    with pytest.raises(ValueError, match="map_threads"):
        ocp.SolverOptions(map_threads=0)


def _hessians(problem, transcription, segments, z_guess, jacobians=None):
    import casadi as ca

    from ssto_cli.ocp.hessian import assembled_hessian, assembled_jacobian

    tp = ocp.transcribe(problem, transcription, [ocp.uniform_mesh(s) for s in segments])
    solver = ca.nlpsol("h", "ipopt", tp.nlp, {"ipopt": {"print_level": 0, "sb": "yes"},
                                              "print_time": False})
    rng = np.random.default_rng(7)
    z = tp.initial_point(z_guess) + 0.01 * rng.standard_normal(tp.z.numel())
    lam = rng.standard_normal(tp.nlp["g"].numel())
    exact = solver.get_function("nlp_hess_l")(z, [], 0.7, lam)
    mine = assembled_hessian(tp)
    if jacobians is not None:  # (constraints, Jacobian): CasADi's and the assembled ones
        g, jac = solver.get_function("nlp_jac_g")(z, [])
        jacobians.append((np.array(g), np.array(ca.densify(jac))))
        g, jac = assembled_jacobian(tp)(z, [])
        jacobians.append((np.array(g), np.array(ca.densify(jac))))
    return (None if mine is None else np.array(ca.densify(mine(z, [], 0.7, lam))),
            np.array(ca.densify(exact)))


@pytest.mark.parametrize("transcription", [ocp.SeparatedHermiteSimpson(), ocp.Trapezoid()])
def test_assembled_hessian_is_casadis_exact_one(transcription):
    """Per-point derivatives assembled equal CasADi's Hessian of the Lagrangian and Jacobian."""
    sh = _shuttle()
    jacobians: list = []
    mine, exact = _hessians(sh.problem(), transcription, [12], [sh.guess()], jacobians)
    np.testing.assert_allclose(mine, exact, rtol=1e-9, atol=1e-9 * np.abs(exact).max())
    (g_ref, j_ref), (g, j) = jacobians
    np.testing.assert_allclose(g, g_ref, rtol=1e-12, atol=1e-12 * np.abs(g_ref).max())
    np.testing.assert_allclose(j, j_ref, rtol=1e-9, atol=1e-9 * np.abs(j_ref).max())
    # path constraints, a running cost and control smoothing
    ell = 1.0 / 9.0
    path = (ocp.PathConstraint("position", lambda x, u: x[0] ** 2, upper=ell, scale=ell),)
    phase = _double_integrator(path=path, final_x=0.0, v0=1.0, vf=-1.0)
    phase = type(phase)(**{**phase.__dict__, "control_smoothing": 0.1,
                           "lagrange": lambda x, u: 0.5 * u[0] ** 2 * (1 + x[1] ** 2)})
    problem = ocp.Problem((phase,), objective=lambda e: 0)
    jacobians = []
    mine, exact = _hessians(problem, transcription, [6], [_line_guess([0, 1], [0, -1])],
                            jacobians)
    np.testing.assert_allclose(mine, exact, rtol=1e-9, atol=1e-12)
    (g_ref, j_ref), (g, j) = jacobians
    np.testing.assert_allclose(g, g_ref, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(j, j_ref, rtol=1e-9, atol=1e-12)


def test_assembled_hessian_solves_alike_and_declines_the_compressed_form():
    sh = _shuttle()
    assert _hessians(sh.problem(), ocp.HermiteSimpson(), [6], [sh.guess()])[0] is None
    opts = ocp.SolverOptions(hessian="assembled")
    sol = ocp.solve(sh.problem(), [sh.guess()], transcription="hermite-simpson-separated",
                    segments=49, max_refinements=0, options=opts)
    ref = ocp.solve(sh.problem(), [sh.guess()], transcription="hermite-simpson-separated",
                    segments=49, max_refinements=0)
    assert sol.success and sol.objective == pytest.approx(ref.objective, rel=1e-9)
    with pytest.raises(ValueError, match="hessian"):
        ocp.SolverOptions(hessian="bfgs")


def _bryson_denham_on(segments, transcription):
    ell = 1.0 / 9.0
    path = (ocp.PathConstraint("position", lambda x, u: x[0], upper=ell, scale=ell, units="m"),)
    problem = ocp.Problem((_double_integrator(path=path, final_x=0.0, v0=1.0, vf=-1.0),),
                          objective=lambda e: 0)
    tr = ocp.TRANSCRIPTIONS[transcription]()
    tp = ocp.transcribe(problem, tr, [ocp.uniform_mesh(segments)])
    return problem, tr, tp


@pytest.mark.parametrize("transcription", ALL)
def test_carried_multipliers_are_the_solves_own_on_its_mesh(transcription):
    from ssto_cli.ocp.multipliers import carried_multipliers

    problem, tr, tp = _bryson_denham_on(12, transcription)
    opts = ocp.SolverOptions()
    sol = ocp.solve_nlp(tp, tp.initial_point([_line_guess([0, 1], [0, -1])]), opts)
    assert sol.success
    again = ocp.transcribe(problem, tr, [ocp.uniform_mesh(12)])
    lam_g, lam_x = carried_multipliers(tp, sol.lam_g, sol.lam_x, again)
    np.testing.assert_allclose(lam_g, sol.lam_g, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(lam_x, sol.lam_x, rtol=1e-12, atol=1e-14)
    other, _, other_tp = _bryson_denham_on(12, transcription)
    assert carried_multipliers(tp, sol.lam_g, sol.lam_x, other_tp) is None  # another problem


@pytest.mark.parametrize("transcription", ALL)
def test_a_pass_warm_started_with_carried_multipliers_reaches_the_same_optimum_sooner(
    transcription,
):
    """On a mesh of every segment halved, from the coarse solve's states, controls and duals."""
    from ssto_cli.ocp.multipliers import carried_multipliers

    problem, tr, coarse = _bryson_denham_on(20, transcription)
    opts = ocp.SolverOptions()
    sol = ocp.solve_nlp(coarse, coarse.initial_point([_line_guess([0, 1], [0, -1])]), opts)
    fine = ocp.transcribe(problem, tr, [ocp.uniform_mesh(40)])
    z0 = fine.initial_point([ocp.PhaseGuess.from_phase_solution(sol.phases[0])])
    cold = ocp.solve_nlp(fine, z0, opts)
    warm = ocp.solve_nlp(fine, z0, opts, *carried_multipliers(coarse, sol.lam_g, sol.lam_x, fine))
    assert cold.success and warm.success
    assert warm.iterations < cold.iterations
    assert warm.objective == pytest.approx(cold.objective, rel=1e-7)
    np.testing.assert_allclose(warm.z, cold.z, atol=1e-5)
