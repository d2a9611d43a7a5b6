"""B-splines in numpy and CasADi from one set of coefficients (ssto_cli.numerics.spline).

What is proved here: a spline space of degree k reproduces polynomials of degree <= k exactly
(de Boor, A Practical Guide to Splines, ch. IX), so interpolating or fitting a cubic must give
it back everywhere, with exact derivatives; numpy and CasADi (SX, MX, expanded MX) agree to
rounding; CasADi's column-major coefficient layout for 2-D splines matches an independent sum
over the basis functions; arguments are clamped to the range.
"""

from __future__ import annotations

import pickle

import casadi as ca
import numpy as np
import pytest
from scipy.interpolate import BSpline

from ssto_cli.numerics.spline import (
    BSpline1D,
    BSpline2D,
    SplineStack1D,
    SplineStack2D,
    local_forms,
    share_cells,
)

RNG = np.random.default_rng(1976)


def cubic(x):
    return 0.5 - 1.2 * x + 0.7 * x**2 - 0.3 * x**3


def dcubic(x):
    return -1.2 + 1.4 * x - 0.9 * x**2


def bicubic(x, y):
    return 1.0 + x - 2.0 * y + 0.5 * x * y**2 - 0.25 * x**3 * y + 0.1 * y**3 + x**2 * y**3


def bicubic_dx(x, y):
    return 1.0 + 0.5 * y**2 - 0.75 * x**2 * y + 2.0 * x * y**3


def bicubic_dxdy2(x, y):
    return 1.0 + 12.0 * x * y


def eval_symbolic(fn, sym, *values):
    """Evaluate ``fn`` on symbols of type ``sym`` through a casadi.Function."""
    args = [sym.sym(f"a{i}") for i in range(len(values))]
    f = ca.Function("f", args, [fn(*args)])
    return np.array([float(f(*v)) for v in zip(*values, strict=True)])


@pytest.fixture(scope="module")
def wiggly() -> BSpline1D:
    """A cubic spline through irregular data on non-uniform abscissae."""
    x = np.sort(np.concatenate([[0.0, 10.0], RNG.uniform(0.0, 10.0, 18)]))
    return BSpline1D.interpolate(x, np.sin(x) + 0.1 * x**2)


@pytest.fixture(scope="module")
def surface() -> BSpline2D:
    x = np.array([0.0, 0.4, 1.1, 1.5, 2.3, 3.0, 4.0])
    y = np.array([-1.0, -0.2, 0.5, 1.0, 2.0])
    z = np.sin(x)[:, None] * np.cos(y)[None, :] + 0.3 * x[:, None] * y[None, :]
    return BSpline2D.interpolate(x, y, z)


# --- 1-D ---------------------------------------------------------------------------------
def test_interpolation_reproduces_the_data_at_the_nodes():
    x = np.linspace(-3.0, 5.0, 13) ** 3 / 25.0
    y = np.cos(x)
    s = BSpline1D.interpolate(x, y)
    np.testing.assert_allclose(s(x), y, rtol=0, atol=1e-13)
    assert (s.x_min, s.x_max) == (x[0], x[-1])


def test_cubics_are_reproduced_exactly_with_their_derivatives():
    x = np.array([0.0, 0.3, 1.0, 1.2, 2.5, 3.1, 4.0])
    s = BSpline1D.interpolate(x, cubic(x))
    xs = np.linspace(0.0, 4.0, 101)
    np.testing.assert_allclose(s(xs), cubic(xs), atol=1e-13)
    np.testing.assert_allclose(s.derivative(1)(xs), dcubic(xs), atol=1e-12)
    np.testing.assert_allclose(s.derivative(2)(xs), 1.4 - 1.8 * xs, atol=1e-12)
    np.testing.assert_allclose(s.derivative(3)(xs), -1.8, atol=1e-12)


def test_least_squares_fit_recovers_a_cubic_and_a_spline_of_its_own_space():
    x = np.linspace(0.0, 4.0, 60)
    knots = [0.7, 1.5, 2.2, 3.4]
    s = BSpline1D.fit(x, cubic(x) + 0.0, knots)
    np.testing.assert_allclose(s(x), cubic(x), atol=1e-12)
    # Noise-free data from a spline with the same knots are fitted exactly.
    t = np.concatenate([[0.0] * 4, knots, [4.0] * 4])
    c = RNG.normal(size=t.size - 4)
    target = BSpline(t, c, 3)
    fitted = BSpline1D.fit(x, target(x), knots)
    np.testing.assert_allclose(fitted.coeffs, c, atol=1e-10)


@pytest.mark.parametrize("sym", [ca.SX, ca.MX], ids=["SX", "MX"])
@pytest.mark.parametrize("order", [0, 1, 2])
def test_numpy_and_casadi_agree(wiggly, sym, order):
    s = wiggly.derivative(order)
    x = RNG.uniform(s.x_min, s.x_max, 200)
    reference = s(x)
    symbolic = eval_symbolic(s, sym, x)
    np.testing.assert_allclose(
        symbolic, reference, rtol=1e-12, atol=1e-12 * np.abs(reference).max()
    )


def test_casadi_derivatives_are_the_derivative_splines(wiggly):
    """jacobian and hessian through the call node equal derivative(1), derivative(2)."""
    x = ca.SX.sym("x")
    e = wiggly(x)
    f = ca.Function("f", [x], [ca.jacobian(e, x), ca.hessian(e, x)[0]])
    pts = RNG.uniform(wiggly.x_min, wiggly.x_max, 50)
    d1 = np.array([float(f(p)[0]) for p in pts])
    d2 = np.array([float(f(p)[1]) for p in pts])
    np.testing.assert_allclose(d1, wiggly.derivative(1)(pts), rtol=1e-11, atol=1e-11)
    np.testing.assert_allclose(d2, wiggly.derivative(2)(pts), rtol=1e-10, atol=1e-10)


def test_derivative_matches_finite_differences(wiggly):
    x = RNG.uniform(wiggly.x_min + 0.01, wiggly.x_max - 0.01, 50)
    h = 1e-6
    fd = (wiggly(x + h) - wiggly(x - h)) / (2 * h)
    np.testing.assert_allclose(wiggly.derivative(1)(x), fd, rtol=1e-6, atol=1e-7)
    d1 = wiggly.derivative(1)
    fd2 = (d1(x + h) - d1(x - h)) / (2 * h)
    np.testing.assert_allclose(wiggly.derivative(2)(x), fd2, rtol=1e-6, atol=1e-6)


def test_expanded_mx_function_and_matrix_arguments(wiggly):
    x = ca.MX.sym("x")
    f = ca.Function("f", [x], [wiggly(x) ** 2])
    g = f.expand()  # an MX graph with the spline must expand (the call node stays)
    assert isinstance(g, ca.Function) and g.is_a("SXFunction")
    assert float(g(2.5)) == pytest.approx(float(wiggly(2.5)) ** 2, rel=1e-14)
    m = ca.SX.sym("m", 2, 3)
    values = RNG.uniform(0.0, 10.0, (2, 3))
    out = np.array(ca.Function("fm", [m], [wiggly(m)])(values))
    np.testing.assert_allclose(out, wiggly(values), rtol=1e-13)
    assert np.ndim(wiggly(2.5)) == 0 and isinstance(wiggly(2.5), float)


def test_arguments_are_clamped_in_numpy_and_casadi(wiggly):
    lo, hi = wiggly.x_min, wiggly.x_max
    outside = np.array([lo - 5.0, lo - 1e-9, hi + 1e-9, hi + 100.0])
    expected = np.array([wiggly(lo), wiggly(lo), wiggly(hi), wiggly(hi)])
    np.testing.assert_array_equal(wiggly(outside), expected)
    # casadi.bspline alone would return 0 out there.
    np.testing.assert_allclose(eval_symbolic(wiggly, ca.SX, outside), expected, rtol=1e-13)
    x = ca.SX.sym("x")
    slope = ca.Function("d", [x], [ca.jacobian(wiggly(x), x)])
    assert float(slope(hi + 1.0)) == 0.0 and float(slope(lo - 1.0)) == 0.0
    # derivative() is the derivative spline at the clamped argument: the boundary slope.
    assert wiggly.derivative(1)(hi + 1.0) == pytest.approx(wiggly.derivative(1)(hi))


def test_invalid_splines_are_rejected():
    with pytest.raises(ValueError, match="coefficients"):
        BSpline1D(np.array([0, 0, 0, 0, 1, 1, 1, 1.0]), np.ones(5), 3, 0.0, 1.0)
    with pytest.raises(ValueError, match="base interval"):
        BSpline1D(np.array([0, 0, 0, 0, 1, 1, 1, 1.0]), np.ones(4), 3, 0.0, 2.0)
    s = BSpline1D.interpolate(np.arange(5.0), np.arange(5.0) ** 2)
    with pytest.raises(ValueError, match="order"):
        s.derivative(4)


def test_pickle_round_trip_rebuilds_the_casadi_function(wiggly):
    x = ca.SX.sym("x")
    wiggly(x)  # build and cache the CasADi function
    clone = pickle.loads(pickle.dumps(wiggly))
    assert clone(3.3) == wiggly(3.3)
    assert float(ca.Function("f", [x], [clone(x)])(3.3)) == pytest.approx(wiggly(3.3), rel=1e-14)


# --- 2-D ---------------------------------------------------------------------------------
def test_2d_interpolation_reproduces_the_grid(surface):
    x = np.array([0.0, 0.4, 1.1, 1.5, 2.3, 3.0, 4.0])
    y = np.array([-1.0, -0.2, 0.5, 1.0, 2.0])
    z = np.sin(x)[:, None] * np.cos(y)[None, :] + 0.3 * x[:, None] * y[None, :]
    np.testing.assert_allclose(surface(x[:, None], y[None, :]), z, atol=1e-13)


def test_2d_bicubics_are_reproduced_exactly_with_their_partials():
    x = np.array([0.0, 0.5, 0.9, 1.7, 2.0, 2.6])
    y = np.array([-1.0, -0.4, 0.1, 0.8, 1.5])
    s = BSpline2D.interpolate(x, y, bicubic(x[:, None], y[None, :]))
    xs = RNG.uniform(0.0, 2.6, 300)
    ys = RNG.uniform(-1.0, 1.5, 300)
    np.testing.assert_allclose(s(xs, ys), bicubic(xs, ys), atol=1e-12)
    np.testing.assert_allclose(s.partial(1, 0)(xs, ys), bicubic_dx(xs, ys), atol=1e-11)
    np.testing.assert_allclose(s.partial(1, 2)(xs, ys), bicubic_dxdy2(xs, ys), atol=1e-10)


def test_2d_casadi_layout_is_column_major_over_the_basis(surface):
    """CasADi's value equals sum_ij c_ij B_i(x) B_j(y) computed from scipy's 1-D bases."""
    xs = RNG.uniform(surface.x_min, surface.x_max, 40)
    ys = RNG.uniform(surface.y_min, surface.y_max, 40)
    bx = BSpline.design_matrix(xs, surface.knots_x, surface.degree_x).toarray()
    by = BSpline.design_matrix(ys, surface.knots_y, surface.degree_y).toarray()
    basis_sum = np.einsum("pi,ij,pj->p", bx, surface.coeffs, by)
    symbolic = eval_symbolic(surface, ca.MX, xs, ys)
    np.testing.assert_allclose(symbolic, basis_sum, rtol=1e-12, atol=1e-13)
    # A non-square coefficient matrix: a row-major layout would fail the check above.
    assert surface.coeffs.shape[0] != surface.coeffs.shape[1]


@pytest.mark.parametrize("sym", [ca.SX, ca.MX], ids=["SX", "MX"])
@pytest.mark.parametrize("orders", [(0, 0), (1, 0), (0, 1), (2, 1)])
def test_2d_numpy_and_casadi_agree(surface, sym, orders):
    s = surface.partial(*orders)
    xs = RNG.uniform(s.x_min, s.x_max, 100)
    ys = RNG.uniform(s.y_min, s.y_max, 100)
    reference = s(xs, ys)
    symbolic = eval_symbolic(s, sym, xs, ys)
    np.testing.assert_allclose(
        symbolic, reference, rtol=1e-12, atol=1e-12 * np.abs(reference).max()
    )


def test_2d_partials_match_finite_differences_and_casadi_jacobians(surface):
    xs = RNG.uniform(0.1, 3.9, 30)
    ys = RNG.uniform(-0.9, 1.9, 30)
    h = 1e-6
    fdx = (surface(xs + h, ys) - surface(xs - h, ys)) / (2 * h)
    fdy = (surface(xs, ys + h) - surface(xs, ys - h)) / (2 * h)
    np.testing.assert_allclose(surface.partial(1, 0)(xs, ys), fdx, rtol=1e-6, atol=1e-7)
    np.testing.assert_allclose(surface.partial(0, 1)(xs, ys), fdy, rtol=1e-6, atol=1e-7)
    x, y = ca.SX.sym("x"), ca.SX.sym("y")
    e = surface(x, y)
    hess, grad = ca.hessian(e, ca.vertcat(x, y))
    f = ca.Function("f", [x, y], [grad, hess])
    for px, py in zip(xs[:5], ys[:5], strict=True):
        g, hm = (np.array(v) for v in f(px, py))
        np.testing.assert_allclose(
            g.ravel(), [surface.partial(1, 0)(px, py), surface.partial(0, 1)(px, py)], rtol=1e-11
        )
        np.testing.assert_allclose(hm[0, 1], surface.partial(1, 1)(px, py), rtol=1e-10)
        np.testing.assert_allclose(hm[1, 1], surface.partial(0, 2)(px, py), rtol=1e-10)


def test_2d_clamping_and_broadcasting(surface):
    assert surface(-3.0, 0.5) == surface(surface.x_min, 0.5)
    assert surface(1.0, 9.0) == surface(1.0, surface.y_max)
    x = ca.MX.sym("x")
    f = ca.Function("f", [x], [surface(x, 7.0)])
    assert float(f(10.0)) == pytest.approx(surface(surface.x_max, surface.y_max), rel=1e-13)
    grid = surface(np.linspace(0, 4, 5)[:, None], np.linspace(-1, 2, 3)[None, :])
    assert grid.shape == (5, 3)


# --- the SX form (local polynomials of each cell, a table look-up) --------------------------
@pytest.fixture(scope="module")
def on_grid() -> tuple[BSpline1D, BSpline2D, BSpline2D]:
    """Splines whose knots lie on uniform grids (not-a-knot ends give double-width cells)."""
    x = np.linspace(-2.0, 6.0, 17)
    y = np.linspace(0.0, 3.0, 7)
    s1 = BSpline1D.interpolate(x, np.sin(x) + 0.1 * x**2)
    z = np.sin(x)[:, None] * np.cos(y)[None, :] + 0.05 * x[:, None] * y[None, :] ** 2
    return s1, BSpline2D.interpolate(x, y, z), BSpline2D.interpolate(x, y, np.exp(-z))


def _value_and_derivatives(spline, n_args, local):
    args = [ca.SX.sym(f"a{i}") for i in range(n_args)]
    if local:
        with local_forms():
            value = spline(*args)
    else:
        value = spline(*args)
    v = ca.vertcat(*args)
    jac = ca.jacobian(value, v)
    hess = ca.hessian(value, v)[0]
    return ca.Function("f", args, [value, jac, hess])


@pytest.mark.parametrize("which", [0, 1])
def test_sx_form_equals_the_bspline_node_with_its_derivatives(on_grid, which):
    spline = on_grid[which]
    n_args = 1 if which == 0 else 2
    lo = [spline.x_min] + ([spline.y_min] if n_args == 2 else [])
    hi = [spline.x_max] + ([spline.y_max] if n_args == 2 else [])
    local = _value_and_derivatives(spline, n_args, True)
    node = _value_and_derivatives(spline, n_args, False)
    assert local.is_a("SXFunction")
    points = [RNG.uniform(a - 0.5, b + 0.5, 300) for a, b in zip(lo, hi, strict=True)]
    knots = np.unique(spline.knots if n_args == 1 else spline.knots_x)
    points[0][:knots.size] = knots  # on the cells' edges too
    for p in zip(*points, strict=True):
        for a, b in zip(local(*p), node(*p), strict=True):
            np.testing.assert_allclose(np.array(a), np.array(b), rtol=1e-11, atol=1e-11)


@pytest.mark.parametrize("which", [0, 1])
def test_sx_form_with_the_exact_look_up_is_the_sx_form(on_grid, which):
    """The cell found by arithmetic (``exact_lookup``, the slow control's): the same values
    bit for bit, in and beyond the range, on the cells' edges too."""
    spline = on_grid[which]
    args = [ca.SX.sym(f"a{i}") for i in range(1 if which == 0 else 2)]
    with local_forms():
        plain = ca.Function("f", args, [spline(*args)])
    with local_forms(exact_lookup=True):
        exact = ca.Function("f", args, [spline(*args)])
    with local_forms():  # the plain form again after the block, which CasADi differentiates
        value = spline(*args)
        again = ca.Function("f", args, [value])
    slope = ca.Function("d", args, [ca.jacobian(value, ca.vertcat(*args))])
    assert np.isfinite(np.array(slope(*[0.5] * len(args)))).all()
    lo = [spline.x_min] + ([spline.y_min] if which else [])
    hi = [spline.x_max] + ([spline.y_max] if which else [])
    points = [RNG.uniform(a - 0.5, b + 0.5, 300) for a, b in zip(lo, hi, strict=True)]
    knots = np.unique(spline.knots if which == 0 else spline.knots_x)
    points[0][:knots.size] = knots
    for p in zip(*points, strict=True):
        assert float(exact(*p)) == float(plain(*p)) == float(again(*p))


def test_sx_form_has_one_look_up_per_grid_and_argument(on_grid):
    s1, s2a, s2b = on_grid
    share_cells(s2a, s2b)
    x, y = ca.SX.sym("x"), ca.SX.sym("y")

    def calls(f):
        return sum(f.instruction_id(k) == ca.OP_CALL for k in range(f.n_instructions()))

    with local_forms():
        e = s2a(x, y) + s2b(x, y) * s2a(x, y) + s1(x) + s1(x * 1.0)
    f = ca.Function("f", [x, y], [e])
    assert calls(f) == 2  # one table for the two shared 2-D splines, one for the 1-D
    assert calls(ca.Function("g", [x, y], [s2a(x, y) + s2b(x, y)])) == 2  # bspline nodes
    # matrix arguments element by element, and MX through the SX function
    with local_forms():
        xm = ca.SX.sym("xm", 2, 3)
        m = ca.Function("m", [xm], [s1(xm)])
        xmx = ca.MX.sym("xmx", 2)
        mx = ca.Function("mx", [xmx], [s1(xmx)])
    pts = RNG.uniform(-2.0, 6.0, (2, 3))
    np.testing.assert_allclose(np.array(m(pts)), s1(pts), rtol=1e-12)
    np.testing.assert_allclose(np.array(mx(pts[:, 0])).ravel(), s1(pts[:, 0]), rtol=1e-12)
    # pickling keeps the sharing and rebuilds the table
    again = pickle.loads(pickle.dumps(s2b))
    with local_forms():
        np.testing.assert_allclose(float(ca.Function("p", [x, y], [again(x, y)])(1.3, 0.7)),
                                   s2b(1.3, 0.7), rtol=1e-12)


def test_knots_off_a_uniform_grid_keep_the_bspline_node(wiggly):
    x = ca.SX.sym("x")
    with local_forms():
        f = ca.Function("f", [x], [wiggly(x)])
    assert wiggly._cells() is None
    assert "_casadi_local" not in wiggly.__dict__ and "_casadi_function" in wiggly.__dict__
    np.testing.assert_allclose(float(f(3.3)), wiggly(3.3), rtol=1e-12)


def _close(a, b, ulps=64):
    """a equals b to rounding: within ``ulps`` units in the last place of b's largest value
    (of each spline's, for the values of a stack: b of shape (splines, ...))."""
    scale = np.max(np.abs(b).reshape(b.shape[0], -1), axis=1) if b.ndim > 1 else np.abs(b).max()
    scale = np.reshape(scale, (-1,) + (1,) * (b.ndim - 1)) if b.ndim > 1 else scale
    return a.shape == b.shape and bool(np.all(np.abs(a - b) <= ulps * np.spacing(scale)))


def test_stacks_give_each_spline_alone_to_rounding(wiggly, surface):
    """A stack's one evaluation (the pieces' polynomials) equals each spline called alone to
    rounding, clamped, at flat points, on and beyond the knots and in broadcasting."""
    rng = np.random.default_rng(7)
    other = BSpline1D(wiggly.knots, 1e3 * wiggly.coeffs[::-1].copy(), wiggly.degree,
                      wiggly.x_min, wiggly.x_max)
    x = np.concatenate([rng.uniform(wiggly.x_min - 1.0, wiggly.x_max + 1.0, 257),
                        wiggly.knots])
    v = SplineStack1D([wiggly, other])(x)
    assert v.shape == (2, x.size)
    assert _close(v, np.stack([wiggly(x), other(x)]))
    assert not np.array_equal(v[1], v[0])
    assert _close(SplineStack1D([wiggly])(x[:200].reshape(20, 10)),
                  wiggly(x[:200].reshape(1, 20, 10)))
    assert SplineStack1D([wiggly, other])(0.3).shape == (2,)
    twin = BSpline2D(surface.knots_x, surface.knots_y, 2.0 * surface.coeffs ** 2,
                     surface.degree_x, surface.degree_y, surface.x_min, surface.x_max,
                     surface.y_min, surface.y_max)
    stack = SplineStack2D([surface, twin])
    xs = np.concatenate([rng.uniform(surface.x_min - 1.0, surface.x_max + 1.0, 200),
                         surface.knots_x])
    ys = np.concatenate([rng.uniform(surface.y_min - 1.0, surface.y_max + 1.0, 200),
                         surface.knots_y[:1].repeat(surface.knots_x.size)])
    flat = stack(xs, ys)
    grid = stack(xs[:20, None], ys[None, :10])
    assert flat.shape == (2, xs.size) and grid.shape == (2, 20, 10)
    for k, s in enumerate((surface, twin)):
        assert _close(flat[k], s(xs, ys))
        assert _close(grid[k][None], s(xs[:20, None], ys[None, :10])[None])
    with pytest.raises(ValueError, match="share"):
        SplineStack1D([wiggly, BSpline1D(wiggly.knots, wiggly.coeffs, wiggly.degree,
                                         wiggly.x_min, 0.5 * (wiggly.x_min + wiggly.x_max))])


# --- numpy evaluation against scipy.interpolate, and the fits kept on disk ------------------


def _random_2d(degree):
    x = np.sort(RNG.uniform(0.0, 10.0, 9))
    y = np.sort(RNG.uniform(-3.0, 5.0, 8))
    return BSpline2D.interpolate(x, y, RNG.normal(size=(9, 8)), degree=degree)


def _inside_and_on_knots(knots, lo, hi, n=400):
    on = knots[(knots >= lo) & (knots <= hi)]
    return np.concatenate([RNG.uniform(lo, hi, n), on, [lo, hi]])


@pytest.mark.parametrize("order", [0, 1, 2, 3])
def test_numpy_evaluation_is_scipys_bit_for_bit(wiggly, order):
    """Values (arrays, one point) and derivative splines equal scipy's BSpline exactly."""
    ref = BSpline(wiggly.knots, wiggly.coeffs, wiggly.degree, extrapolate=False)
    ref = ref.derivative(order) if order else ref
    s = wiggly.derivative(order)
    x = _inside_and_on_knots(wiggly.knots, wiggly.x_min, wiggly.x_max)
    expected = ref(x)
    assert np.array_equal(s(x), expected)
    assert np.array_equal(s(x.reshape(-1, 1)), expected.reshape(-1, 1))
    assert [s(float(v)) for v in x[:60]] == expected[:60].tolist()
    n_basis = ref.t.size - ref.k - 1
    assert np.array_equal(s.knots, ref.t) and np.array_equal(s.coeffs, ref.c[:n_basis])


@pytest.mark.parametrize("degree", [(3, 3), (1, 3), (3, 1), (2, 2)])
def test_2d_numpy_evaluation_is_ndbsplines_bit_for_bit(degree):
    """Every partial of a 2-D spline, at arrays and at one point, equals scipy's NdBSpline of
    scipy's derivative coefficients exactly; a stack does to rounding."""
    from scipy.interpolate import NdBSpline

    s = _random_2d(degree)
    xs = _inside_and_on_knots(s.knots_x, s.x_min, s.x_max)
    ys = RNG.permutation(_inside_and_on_knots(s.knots_y, s.y_min, s.y_max, xs.size - 8 - 2))
    ys = np.resize(ys, xs.shape)
    for dx in range(degree[0] + 1):
        for dy in range(degree[1] + 1):
            tx, c, kx = s.knots_x, s.coeffs, s.degree_x
            if dx:
                d = BSpline(tx, c, kx, axis=0).derivative(dx)
                tx, c, kx = d.t, d.c[: d.t.size - d.k - 1], d.k
            ty, ky = s.knots_y, s.degree_y
            if dy:
                d = BSpline(ty, c.T, ky, axis=0).derivative(dy)
                ty, c, ky = d.t, d.c[: d.t.size - d.k - 1].T, d.k
            expected = NdBSpline((tx, ty), c, (kx, ky), extrapolate=False)(
                np.stack([xs, ys], axis=-1))
            p = s.partial(dx, dy)
            assert np.array_equal(p(xs, ys), expected)
            assert [p(float(a), float(b)) for a, b in zip(xs[:40], ys[:40], strict=True)] == \
                expected[:40].tolist()
    others = [_random_2d(degree) for _ in range(2)]
    same = [BSpline2D(s.knots_x, s.knots_y, o.coeffs, *degree, s.x_min, s.x_max, s.y_min,
                      s.y_max) for o in others]
    ref = NdBSpline((s.knots_x, s.knots_y), np.stack([t.coeffs for t in (s, *same)], axis=-1),
                    degree, extrapolate=False)(np.stack([xs, ys], axis=-1))
    stack = SplineStack2D([s, *same])
    assert _close(stack(xs, ys), ref.T)
    m = xs.size // 2 * 2
    assert _close(stack(xs[:m].reshape(2, -1), ys[:m].reshape(2, -1)),
                  np.moveaxis(ref[:m].reshape(2, -1, 3), -1, 0))


@pytest.mark.parametrize("degree", [0, 1, 2, 3, 5])
def test_1d_stack_is_scipys_bspline_to_rounding(degree):
    """The 1-D stack's values equal scipy's BSpline with the stacked coefficients to
    rounding, inside, on the knots (repeated ones included) and clamped beyond."""
    t = np.concatenate([np.zeros(degree + 1), np.sort(RNG.uniform(0.0, 10.0, 11)),
                        [4.0, 4.0], np.full(degree + 1, 10.0)])
    t.sort()
    n = t.size - degree - 1
    c = RNG.normal(size=(n, 3)) * [1.0, 1e4, 1e-3]
    splines = [BSpline1D(t, c[:, i], degree, 0.0, 10.0) for i in range(3)]
    x = _inside_and_on_knots(t, -1.0, 11.0)
    ref = BSpline(t, c, degree, extrapolate=False)(np.clip(x, 0.0, 10.0)).T
    assert _close(SplineStack1D(splines)(x), ref)
    m = x.size // 2 * 2
    assert _close(SplineStack1D(splines)(x[:m].reshape(2, -1)), ref[:, :m].reshape(3, 2, -1))


def test_pchip_is_scipys_pchip_interpolator():
    """pchip_coefficients are scipy's PchipInterpolator's coefficients bit for bit: monotone
    and oscillating data, flat runs, sign changes at the ends, two and three points."""
    from scipy.interpolate import PchipInterpolator

    from ssto_cli.numerics.spline import pchip_coefficients

    x = np.sort(RNG.uniform(0.0, 5.0, 40))
    cases = [(x, RNG.normal(size=40)), (x, np.cumsum(RNG.uniform(0.0, 1.0, 40))),
             (np.arange(7.0), np.array([0.0, 1.0, 1.0, 2.0, 5.0, 5.0, 4.0])),
             (np.arange(4.0), np.array([0.0, 3.0, 2.9, 0.0])),
             (np.arange(4.0), np.array([0.0, 0.1, 3.0, 2.0])),
             (np.array([0.0, 2.0]), np.array([1.0, -3.0])),
             (np.array([0.0, 1.0, 3.0]), np.array([1.0, 0.0, 1.0]))]
    for xx, yy in cases:
        assert np.array_equal(pchip_coefficients(xx, yy), PchipInterpolator(xx, yy).c)
    with pytest.raises(ValueError, match="increasing"):
        pchip_coefficients([0.0, 1.0, 1.0], [0.0, 1.0, 2.0])


def test_taylor_tables_are_scipys_derivatives_bit_for_bit(wiggly):
    """The cells' Taylor coefficients (SX form) are those of scipy's derivative splines."""
    import math

    from ssto_cli.numerics.spline import _taylor_basis

    k, t = wiggly.degree, wiggly.knots
    basis = BSpline(t, np.eye(t.size - k - 1), k, extrapolate=False)
    lo, h, n = wiggly.x_min, (wiggly.x_max - wiggly.x_min) / 37, 37
    mids = lo + (np.arange(n) + 0.5) * h
    expected = np.stack([(basis.derivative(m) if m else basis)(mids) * h**m / math.factorial(m)
                         for m in range(k + 1)], axis=1)
    assert np.array_equal(_taylor_basis(t, k, lo, h, n), expected)


def test_fits_are_kept_on_disk_and_read_back_unchanged(tmp_path, monkeypatch):
    """A fit is stored once under its digest; a later one of the same data reads it back (the
    same arrays bit for bit); other data is another entry; a damaged entry is fitted again."""
    from scipy.interpolate import make_lsq_spline

    monkeypatch.setenv("SSTO_CACHE_DIR", str(tmp_path))
    x = np.linspace(0.0, 1.0, 200)
    y = np.sin(5.0 * x)
    inner = np.linspace(0.1, 0.9, 9)
    first = BSpline1D.fit(x, y, inner)
    entries = list((tmp_path / "splines").glob("*.npz"))
    assert len(entries) == 1
    again = BSpline1D.fit(x, y, inner)
    ref = make_lsq_spline(x, y, np.r_[[0.0] * 4, inner, [1.0] * 4], k=3)
    assert np.array_equal(again.coeffs, ref.c) and np.array_equal(first.coeffs, ref.c)
    BSpline1D.fit(x, y + 1.0, inner)
    assert len(list((tmp_path / "splines").glob("*.npz"))) == 2
    entries[0].write_bytes(b"damaged")
    assert np.array_equal(BSpline1D.fit(x, y, inner).coeffs, ref.c)
    monkeypatch.setenv("SSTO_CACHE_DIR", "off")
    assert np.array_equal(BSpline1D.fit(x, y, inner).coeffs, ref.c)


def test_a_loaded_case_needs_no_scipy_interpolate_once_its_fits_are_kept(tmp_path):
    """The start-up of a command: the case loaded, the reduced-order module imported, the
    model built and evaluated, without importing scipy.interpolate when the fits are in the
    cache (a fresh process each)."""
    import os
    import subprocess
    import sys
    from pathlib import Path

    code = ("import sys; from ssto_cli.io.cases import load_case; "
            "c = load_case('configs/paper-qaQ.yaml'); "
            "import ssto_cli.reduced.reduce; "
            "from ssto_cli.model.atmosphere import standard_atmosphere as s; "
            "print(s().density(3.0e4), 'scipy.interpolate' in sys.modules)")
    root = Path(__file__).resolve().parents[1]
    env = {**os.environ, "SSTO_CACHE_DIR": str(tmp_path)}
    runs = [subprocess.run([sys.executable, "-c", code], cwd=root, env=env, check=True,
                           capture_output=True, text=True).stdout.split() for _ in range(2)]
    assert runs[0][1] == "True" and runs[1][1] == "False"
    assert runs[0][0] == runs[1][0]
