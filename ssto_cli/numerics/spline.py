"""Tensor-product B-splines evaluated alike by numpy and CasADi, from one set of coefficients.

A spline is held as its knot vector(s), coefficients and degree(s). Numeric arguments (floats,
numpy arrays) are evaluated with ``scipy.interpolate``; CasADi arguments (``SX``, ``MX``,
``DM``) with the native ``casadi.bspline`` node. Both read the same arrays, so the optimizer and
the simulator see the same function, and derivatives (:meth:`BSpline1D.derivative`,
:meth:`BSpline2D.partial`) are splines built from the same coefficients.

Range of validity
-----------------
Arguments are **clamped** to the spline's base interval ``[x_min, x_max]`` (per axis in 2D)
before evaluation: beyond it a spline holds its boundary value. This is deliberate. A B-spline
is only defined on its base interval, ``casadi.bspline`` returns 0 outside its knot range, and
scipy extrapolates the end polynomials, which for a fitted table soon leaves the data. Clamping
makes the numpy and CasADi values agree everywhere; the symbolic derivative of a clamped spline
is zero outside the range. A model that must not be clamped should check its range itself.

SX support
----------
``casadi.bspline`` builds an ``MX`` node that cannot be expanded to ``SX`` ("'eval_sx' not
defined for BSpline"); its ``inline`` option does not help (the inlined graph uses a ``low``
lookup node, which cannot be expanded either). Here the node is wrapped once per spline in a
``casadi.Function`` created with ``never_inline=True``. Calling that function with ``SX``
arguments puts a *call node* into the SX graph (CasADi >= 3.6), and an ``MX`` graph that calls
it can be ``expand``-ed: the call stays a call. Jacobians and Hessians are taken through the
call by CasADi, from the derivative B-splines. So ``casadi.Function("f", [x], [spl(x)])`` works
for ``x = SX.sym(...)`` and ``x = MX.sym(...)``, with or without ``expand``.

Sources: C. de Boor, *A Practical Guide to Splines*, rev. ed., Springer, 2001 (B-spline
definitions, derivative formula); scipy.interpolate (``make_interp_spline``, ``make_lsq_spline``,
``BSpline``); CasADi ``bspline`` (coefficients of a tensor-product spline in column-major order:
the first dimension's basis index runs fastest).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Any

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike
from scipy.interpolate import BSpline, NdBSpline, make_interp_spline, make_lsq_spline

from ssto_cli.numerics import xp

__all__ = ["BSpline1D", "BSpline2D", "SplineStack2D"]

# Derived objects rebuilt on demand (CasADi functions and scipy splines are not pickled).
_CACHE_KEYS = ("_casadi_function", "_scipy")


def _readonly(a: ArrayLike) -> np.ndarray:
    arr = np.array(a, dtype=float)
    arr.setflags(write=False)
    return arr


def _check_knots(
    knots: np.ndarray, n_coeffs: int, degree: int, lo: float, hi: float, axis: str
) -> None:
    if knots.ndim != 1 or np.any(np.diff(knots) < 0):
        raise ValueError(f"knots along {axis} must be a non-decreasing 1-D array")
    if degree < 0:
        raise ValueError(f"degree along {axis} must be >= 0, got {degree}")
    if n_coeffs != knots.size - degree - 1:
        raise ValueError(
            f"along {axis}: {knots.size} knots of degree {degree} need "
            f"{knots.size - degree - 1} coefficients, got {n_coeffs}"
        )
    if not (knots[degree] <= lo < hi <= knots[-degree - 1]):
        raise ValueError(
            f"along {axis}: range [{lo}, {hi}] must lie in the base interval "
            f"[{knots[degree]}, {knots[-degree - 1]}]"
        )


def _scalar_or_array(value: np.ndarray, like: Any) -> float | np.ndarray:
    return float(value) if np.ndim(like) == 0 else value


def _call_symbolic(fn: ca.Function, *args: Any) -> Any:
    """Evaluate a scalar CasADi function element-wise on equally shaped CasADi arguments."""
    shaped = [a for a in args if isinstance(a, ca.SX | ca.MX | ca.DM)]
    shape = shaped[0].shape
    for a in shaped[1:]:
        if a.shape != shape:
            raise ValueError(f"symbolic arguments must have one shape, got {shape} and {a.shape}")
    n = shape[0] * shape[1]
    if n == 1:
        return fn(*args)
    rows = [ca.reshape(a, 1, n) if isinstance(a, ca.SX | ca.MX | ca.DM) else a for a in args]
    return ca.reshape(fn.map(n)(*rows), shape[0], shape[1])


@dataclass(frozen=True, eq=False)
class BSpline1D:
    """A spline s(x) of one variable in B-spline form.

    Parameters
    ----------
    knots
        Knot vector t, non-decreasing, length ``len(coeffs) + degree + 1``.
    coeffs
        B-spline coefficients c_i: s(x) = sum_i c_i B_{i,degree}(x).
    degree
        Polynomial degree k (3 for cubic).
    x_min, x_max
        Range to which arguments are clamped; it must lie within the base interval
        ``[knots[degree], knots[-degree-1]]``.

    Notes
    -----
    A cubic spline with simple interior knots is twice continuously differentiable; a knot of
    multiplicity m lowers the continuity there to C^(k-m).
    """

    knots: np.ndarray
    coeffs: np.ndarray
    degree: int
    x_min: float
    x_max: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "knots", _readonly(self.knots))
        object.__setattr__(self, "coeffs", _readonly(self.coeffs))
        object.__setattr__(self, "degree", int(self.degree))
        object.__setattr__(self, "x_min", float(self.x_min))
        object.__setattr__(self, "x_max", float(self.x_max))
        if self.coeffs.ndim != 1:
            raise ValueError("coeffs must be a 1-D array")
        _check_knots(self.knots, self.coeffs.size, self.degree, self.x_min, self.x_max, "x")

    # --- constructors ---------------------------------------------------------------------
    @classmethod
    def from_scipy(cls, spline: BSpline) -> BSpline1D:
        """Wrap a scalar-valued :class:`scipy.interpolate.BSpline` on its base interval.

        Parameters
        ----------
        spline
            A spline with 1-D coefficients.

        Returns
        -------
        BSpline1D
            The same knots, coefficients and degree.
        """
        t, c, k = spline.t, spline.c, spline.k
        return cls(t, c, k, t[k], t[-k - 1])

    @classmethod
    def interpolate(
        cls, x: ArrayLike, y: ArrayLike, degree: int = 3, bc_type: Any = None
    ) -> BSpline1D:
        """Interpolating spline through the points (x_i, y_i).

        Parameters
        ----------
        x
            Strictly increasing abscissae; at least ``degree + 1`` of them.
        y
            Ordinates, same length as ``x``.
        degree
            Polynomial degree.
        bc_type
            End conditions, as for :func:`scipy.interpolate.make_interp_spline` (default:
            not-a-knot for odd degrees), e.g. ``([(1, slope_left)], [(2, 0.0)])``.

        Returns
        -------
        BSpline1D
            The spline on ``[x[0], x[-1]]``.
        """
        return cls.from_scipy(make_interp_spline(x, y, k=degree, bc_type=bc_type))

    @classmethod
    def fit(
        cls,
        x: ArrayLike,
        y: ArrayLike,
        knots_interior: ArrayLike,
        degree: int = 3,
        weights: ArrayLike | None = None,
    ) -> BSpline1D:
        """Least-squares spline with given interior knots.

        The knot vector is ``[x_0]*(degree+1) + knots_interior + [x_n]*(degree+1)`` with
        ``x_0 = min(x)``, ``x_n = max(x)``; the coefficients minimize
        ``sum_i w_i^2 (s(x_i) - y_i)^2`` (:func:`scipy.interpolate.make_lsq_spline`).

        Parameters
        ----------
        x
            Increasing sample abscissae. The interior knots must satisfy the Schoenberg-Whitney
            conditions (enough samples between knots).
        y
            Sample ordinates.
        knots_interior
            Strictly increasing knots inside ``(min(x), max(x))``.
        degree
            Polynomial degree.
        weights
            Optional weights w_i (default 1).

        Returns
        -------
        BSpline1D
            The fitted spline on ``[min(x), max(x)]``.
        """
        x = np.asarray(x, dtype=float)
        inner = np.asarray(knots_interior, dtype=float)
        lo, hi = float(x.min()), float(x.max())
        if inner.size and not (lo < inner.min() and inner.max() < hi):
            raise ValueError("interior knots must lie strictly inside the data range")
        t = np.concatenate([np.full(degree + 1, lo), inner, np.full(degree + 1, hi)])
        return cls.from_scipy(make_lsq_spline(x, y, t, k=degree, w=weights))

    # --- evaluation -----------------------------------------------------------------------
    @cached_property
    def _scipy(self) -> BSpline:
        return BSpline(self.knots, self.coeffs, self.degree, extrapolate=False)

    @cached_property
    def _casadi_function(self) -> ca.Function:
        x = ca.MX.sym("x")
        xc = ca.fmin(ca.fmax(x, self.x_min), self.x_max)
        value = ca.bspline(xc, ca.DM(self.coeffs), [self.knots.tolist()], [self.degree], 1, {})
        # never_inline: called with SX this becomes a call node instead of an (impossible)
        # expansion of the BSpline node; see the module docstring.
        return ca.Function("bspline1d", [x], [value], {"never_inline": True})

    def __call__(self, x: Any) -> Any:
        """Evaluate s(x) at the clamped argument.

        Parameters
        ----------
        x
            Float, numpy array (any shape, vectorized) or CasADi ``SX``/``MX``/``DM`` (scalar
            or matrix, evaluated element-wise).

        Returns
        -------
        float, numpy.ndarray or CasADi expression
            ``s(clip(x, x_min, x_max))``, shaped like ``x``.
        """
        if xp.is_symbolic(x):
            return _call_symbolic(self._casadi_function, x)
        xc = np.clip(np.asarray(x, dtype=float), self.x_min, self.x_max)
        return _scalar_or_array(self._scipy(xc), x)

    def derivative(self, n: int = 1) -> BSpline1D:
        """Return the n-th derivative, a spline of degree ``degree - n`` on the same range.

        Outside ``[x_min, x_max]`` it holds its boundary value (it is the derivative of the
        spline, evaluated at the clamped argument, not the derivative of the clamped spline).

        Parameters
        ----------
        n
            Order, ``0 <= n <= degree``.

        Returns
        -------
        BSpline1D
            d^n s / dx^n.
        """
        if not 0 <= n <= self.degree:
            raise ValueError(f"derivative order must be in [0, {self.degree}], got {n}")
        d = self._scipy.derivative(n) if n else self._scipy
        # scipy keeps trailing padding coefficients; the basis has len(t) - k - 1 functions.
        return BSpline1D(d.t, d.c[: d.t.size - d.k - 1], d.k, self.x_min, self.x_max)

    def __getstate__(self) -> dict[str, Any]:
        return {k: v for k, v in self.__dict__.items() if k not in _CACHE_KEYS}

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)

    def __repr__(self) -> str:
        return (
            f"BSpline1D(degree={self.degree}, n_coeffs={self.coeffs.size}, "
            f"range=[{self.x_min:g}, {self.x_max:g}])"
        )


@dataclass(frozen=True, eq=False)
class BSpline2D:
    """A tensor-product spline s(x, y) = sum_ij c_ij B_i(x) B_j(y).

    Parameters
    ----------
    knots_x, knots_y
        Knot vectors along x and y.
    coeffs
        Coefficient matrix, shape ``(n_x, n_y)`` with ``n_x = len(knots_x) - degree_x - 1``
        (row i: basis function B_i(x)).
    degree_x, degree_y
        Polynomial degree along each axis.
    x_min, x_max, y_min, y_max
        Clamping range along each axis, within the base intervals.
    """

    knots_x: np.ndarray
    knots_y: np.ndarray
    coeffs: np.ndarray
    degree_x: int
    degree_y: int
    x_min: float
    x_max: float
    y_min: float
    y_max: float

    def __post_init__(self) -> None:
        for name in ("knots_x", "knots_y", "coeffs"):
            object.__setattr__(self, name, _readonly(getattr(self, name)))
        for name in ("degree_x", "degree_y"):
            object.__setattr__(self, name, int(getattr(self, name)))
        for name in ("x_min", "x_max", "y_min", "y_max"):
            object.__setattr__(self, name, float(getattr(self, name)))
        if self.coeffs.ndim != 2:
            raise ValueError("coeffs must be a 2-D array (n_x, n_y)")
        nx, ny = self.coeffs.shape
        _check_knots(self.knots_x, nx, self.degree_x, self.x_min, self.x_max, "x")
        _check_knots(self.knots_y, ny, self.degree_y, self.y_min, self.y_max, "y")

    @classmethod
    def interpolate(
        cls,
        x: ArrayLike,
        y: ArrayLike,
        z: ArrayLike,
        degree: tuple[int, int] = (3, 3),
    ) -> BSpline2D:
        """Interpolating tensor-product spline through gridded data z[i, j] at (x[i], y[j]).

        Built axis by axis with not-a-knot end conditions
        (:func:`scipy.interpolate.make_interp_spline`): the coefficient matrix is
        ``A_x^-1 Z A_y^-T``, with A the collocation matrices of each axis.

        Parameters
        ----------
        x
            Strictly increasing grid along the first axis; at least ``degree[0] + 1`` points.
        y
            Strictly increasing grid along the second axis; at least ``degree[1] + 1`` points.
        z
            Values, shape ``(len(x), len(y))``.
        degree
            ``(degree_x, degree_y)``.

        Returns
        -------
        BSpline2D
            The spline on ``[x[0], x[-1]] x [y[0], y[-1]]``.
        """
        x = np.asarray(x, dtype=float)
        y = np.asarray(y, dtype=float)
        z = np.asarray(z, dtype=float)
        if z.shape != (x.size, y.size):
            raise ValueError(f"z must have shape {(x.size, y.size)}, got {z.shape}")
        kx, ky = degree
        along_x = make_interp_spline(x, z, k=kx, axis=0)  # coefficients (n_x, len(y))
        along_y = make_interp_spline(y, along_x.c.T, k=ky, axis=0)  # (n_y, n_x)
        return cls(along_x.t, along_y.t, along_y.c.T, kx, ky, x[0], x[-1], y[0], y[-1])

    @cached_property
    def _scipy(self) -> NdBSpline:
        return NdBSpline(
            (self.knots_x, self.knots_y),
            self.coeffs,
            (self.degree_x, self.degree_y),
            extrapolate=False,
        )

    @cached_property
    def _casadi_function(self) -> ca.Function:
        x = ca.MX.sym("x")
        y = ca.MX.sym("y")
        xc = ca.fmin(ca.fmax(x, self.x_min), self.x_max)
        yc = ca.fmin(ca.fmax(y, self.y_min), self.y_max)
        # casadi.bspline wants the coefficients column-major over (i, j): i runs fastest.
        value = ca.bspline(
            ca.vertcat(xc, yc),
            ca.DM(self.coeffs.flatten(order="F")),
            [self.knots_x.tolist(), self.knots_y.tolist()],
            [self.degree_x, self.degree_y],
            1,
            {},
        )
        return ca.Function("bspline2d", [x, y], [value], {"never_inline": True})

    def __call__(self, x: Any, y: Any) -> Any:
        """Evaluate s(x, y) at the clamped arguments.

        Parameters
        ----------
        x, y
            Floats or numpy arrays (broadcast against each other), or CasADi expressions
            (scalars, or matrices of one shape, evaluated element-wise; a float is allowed
            for the other argument).

        Returns
        -------
        float, numpy.ndarray or CasADi expression
            ``s(clip(x, x_min, x_max), clip(y, y_min, y_max))``.
        """
        if xp.is_symbolic(x, y):
            return _call_symbolic(self._casadi_function, x, y)
        xb, yb = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
        points = np.stack(
            [np.clip(xb, self.x_min, self.x_max), np.clip(yb, self.y_min, self.y_max)], axis=-1
        )
        values = self._scipy(points)
        return float(values) if values.ndim == 0 else values

    def partial(self, dx: int = 0, dy: int = 0) -> BSpline2D:
        """Return the partial derivative d^(dx+dy) s / dx^dx dy^dy as a spline on the same range.

        Parameters
        ----------
        dx
            Order along x, ``0 <= dx <= degree_x``.
        dy
            Order along y, ``0 <= dy <= degree_y``.

        Returns
        -------
        BSpline2D
            The derivative spline (it holds its boundary values outside the range, like
            :meth:`BSpline1D.derivative`).
        """
        if not (0 <= dx <= self.degree_x and 0 <= dy <= self.degree_y):
            raise ValueError(
                f"orders must be in [0, {self.degree_x}] x [0, {self.degree_y}], got {dx}, {dy}"
            )
        tx, c, kx = self.knots_x, self.coeffs, self.degree_x
        if dx:
            d = BSpline(tx, c, kx, axis=0).derivative(dx)
            tx, c, kx = d.t, d.c[: d.t.size - d.k - 1], d.k  # drop scipy's padding
        ty, ky = self.knots_y, self.degree_y
        if dy:
            d = BSpline(ty, c.T, ky, axis=0).derivative(dy)
            ty, c, ky = d.t, d.c[: d.t.size - d.k - 1].T, d.k
        return BSpline2D(tx, ty, c, kx, ky, self.x_min, self.x_max, self.y_min, self.y_max)

    def __getstate__(self) -> dict[str, Any]:
        return {k: v for k, v in self.__dict__.items() if k not in _CACHE_KEYS}

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)

    def __repr__(self) -> str:
        nx, ny = self.coeffs.shape
        return (
            f"BSpline2D(degree=({self.degree_x}, {self.degree_y}), n_coeffs=({nx}, {ny}), "
            f"range=[{self.x_min:g}, {self.x_max:g}] x [{self.y_min:g}, {self.y_max:g}])"
        )


class SplineStack2D:
    """Several :class:`BSpline2D` on the same knots and range, evaluated in one call (numpy).

    One evaluation of the B-spline basis serves every spline (scipy's ``NdBSpline`` with
    vector-valued coefficients): the values are those of each spline called alone.

    Parameters
    ----------
    splines
        The splines; their knots, degrees and ranges must be equal.
    """

    def __init__(self, splines: list[BSpline2D]) -> None:
        s0 = splines[0]
        for s in splines[1:]:
            if not (np.array_equal(s.knots_x, s0.knots_x) and np.array_equal(s.knots_y, s0.knots_y)
                    and (s.degree_x, s.degree_y, s.x_min, s.x_max, s.y_min, s.y_max)
                    == (s0.degree_x, s0.degree_y, s0.x_min, s0.x_max, s0.y_min, s0.y_max)):
                raise ValueError("the splines of a stack must share knots, degrees and range")
        self._first = s0
        self._scipy = NdBSpline((s0.knots_x, s0.knots_y),
                                np.stack([s.coeffs for s in splines], axis=-1),
                                (s0.degree_x, s0.degree_y), extrapolate=False)

    def __call__(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Values at the clamped points: an array (number of splines, *broadcast shape)."""
        s = self._first
        xb, yb = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
        points = np.stack([np.clip(xb, s.x_min, s.x_max), np.clip(yb, s.y_min, s.y_max)],
                          axis=-1)
        return np.moveaxis(self._scipy(points), -1, 0)
