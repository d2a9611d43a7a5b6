"""Tensor-product B-splines evaluated alike by numpy and CasADi, from one set of coefficients.

A spline is held as its knot vector(s), coefficients and degree(s). Numeric arguments (floats,
numpy arrays) are evaluated in numpy (or on Python floats for one point) by the arithmetic of
``scipy.interpolate``'s ``BSpline`` and ``NdBSpline``, to their values bit for bit, and the
stacks (:class:`SplineStack1D`, :class:`SplineStack2D`) in piecewise-polynomial form, to
rounding; CasADi arguments
(``SX``, ``MX``, ``DM``) with the native ``casadi.bspline`` node. Both read the same arrays, so
the optimizer and the simulator see the same function, and derivatives
(:meth:`BSpline1D.derivative`, :meth:`BSpline2D.partial`) are splines built from the same
coefficients (by the formula of scipy's ``splder``, bit for bit).

Fits
----
The constructors :meth:`BSpline1D.interpolate`, :meth:`BSpline1D.fit` and
:meth:`BSpline2D.interpolate` fit with ``scipy.interpolate`` (``make_interp_spline``,
``make_lsq_spline``) and keep the knots and coefficients in the disk cache
(:mod:`ssto_cli.numerics.cachedir`, subdirectory ``splines``) under the SHA-256 of the data,
the fit's parameters, this module's source and the numpy and scipy versions; a later fit of
the same data reads them back. So a command whose splines were fitted before never imports
``scipy.interpolate`` (about 0.5-0.9 s) to build or evaluate its model.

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

SX form
-------
Inside :func:`local_forms` a spline whose breakpoints lie on a uniform grid (the fitted
atmosphere, the engine decks) is instead written in SX as the polynomial of the argument's
cell: the cell index j = floor((x - x_min) / h) (held in range), the local coordinate
s = (x - x_min) / h - j - 1/2 and the cell's Taylor coefficients about its middle, read from
a table by one call node (a degree-0 ``casadi.bspline`` of j), then Horner's rule; in 2-D the
tensor product, coefficient c_ab of s^a t^b. The value is the same polynomial piece as the
B-spline's (to rounding, about 1e-15 relative), and so are its derivatives; but floor has zero
derivative, so CasADi's Jacobians and Hessians are SX arithmetic in s, not calls of derivative
B-splines. Splines of one grid can share one table (:func:`share_cells`), and look-ups at
structurally equal arguments are one call, so that an expression pays one call per table and
point. The Taylor coefficients are c_m = h^m s^(m)(middle) / m!, from the B-spline basis
functions' derivatives at the cells' middles (a cell lies inside one knot interval,
since the cells are the grid's). This is what the optimizer's point functions use; they spend
most of IPOPT's time in such derivatives.

Sources: C. de Boor, *A Practical Guide to Splines*, rev. ed., Springer, 2001 (B-spline
definitions, derivative formula); scipy.interpolate (``make_interp_spline``, ``make_lsq_spline``,
``BSpline``); CasADi ``bspline`` (coefficients of a tensor-product spline in column-major order:
the first dimension's basis index runs fastest).
"""

from __future__ import annotations

import bisect
import hashlib
import math
import os
import tempfile
import threading
import zipfile
from collections import deque
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from functools import cache, cached_property
from pathlib import Path
from typing import TYPE_CHECKING, Any

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike

from ssto_cli.numerics import xp
from ssto_cli.numerics.cachedir import cache_directory

if TYPE_CHECKING:
    from scipy.interpolate import BSpline

__all__ = ["BSpline1D", "BSpline2D", "SplineStack1D", "SplineStack2D", "local_form",
           "local_forms", "pchip_coefficients", "share_cells"]

# Derived objects rebuilt on demand (CasADi functions and Python lists are not pickled).
_CACHE_KEYS = ("_casadi_function", "_casadi_local", "_lists", "_uniform_grid")


# --- numeric evaluation -------------------------------------------------------------------
# scipy.interpolate evaluates a B-spline (BSpline, NdBSpline) by finding each point's knot
# interval and the k + 1 B-splines non-zero there by the Cox-de Boor recursion, then summing
# the coefficients times those values in the order of the basis index. The functions below do
# the same arithmetic in the same order, element-wise in numpy (or on Python floats for one
# point), so that their values are scipy's bit for bit (tests/test_spline.py holds them to it)
# without importing scipy.interpolate, whose import costs more than a command's start-up work.


def _intervals(t: np.ndarray, k: int, x: np.ndarray) -> np.ndarray:
    """Index l of each point's knot interval, t[l] <= x < t[l + 1], held in [k, n - 1]."""
    ell = np.searchsorted(t, x, side="right") - 1
    return np.clip(ell, k, t.size - k - 2)


def _basis(t: np.ndarray, k: int, ell: np.ndarray, x: np.ndarray) -> list[np.ndarray]:
    """The k + 1 B-splines of degree k non-zero at x (B_{l-k}, ..., B_l), by Cox-de Boor."""
    h = [np.ones_like(x)]
    for j in range(1, k + 1):
        hh = h
        h = [np.zeros_like(x)] + [h[0]] * j
        for n in range(1, j + 1):
            xb, xa = t[ell + n], t[ell + n - j]
            d = xb - xa
            if np.all(d != 0.0):
                w = hh[n - 1] / d
                h[n - 1] = h[n - 1] + w * (xb - x)
                h[n] = w * (x - xa)
            else:  # a repeated knot: that B-spline is zero
                w = np.divide(hh[n - 1], d, out=np.zeros_like(x), where=d != 0.0)
                h[n - 1] = np.where(d != 0.0, h[n - 1] + w * (xb - x), h[n - 1])
                h[n] = np.where(d != 0.0, w * (x - xa), 0.0)
    return h


def _basis_at(t: list[float], k: int, ell: int, x: float) -> list[float]:
    """:func:`_basis` at one point, on Python floats (the same arithmetic)."""
    h = [1.0]
    for j in range(1, k + 1):
        hh = h
        h = [0.0] * (j + 1)
        for n in range(1, j + 1):
            xb, xa = t[ell + n], t[ell + n - j]
            if xb == xa:
                h[n] = 0.0
                continue
            w = hh[n - 1] / (xb - xa)
            h[n - 1] += w * (xb - x)
            h[n] = w * (x - xa)
    return h


def _interval_at(t: list[float], k: int, x: float) -> int:
    return min(max(bisect.bisect_right(t, x) - 1, k), len(t) - k - 2)


def _evaluate_1d(t: np.ndarray, c: np.ndarray, k: int, x: np.ndarray) -> np.ndarray:
    """sum_a c[l + a - k] B_{l+a-k}(x): shape x.shape + c.shape[1:] (x inside the base interval)."""
    ell = _intervals(t, k, x)
    h = _basis(t, k, ell, x)
    trail = (slice(None),) * x.ndim + (None,) * (c.ndim - 1)
    out = np.zeros(x.shape + c.shape[1:])
    for a in range(k + 1):
        out += c[ell + (a - k)] * h[a][trail]
    return out


def _evaluate_2d(tx: np.ndarray, ty: np.ndarray, c: np.ndarray, kx: int, ky: int,
                 x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """The tensor-product sum over (a, b), b fastest, of c[.., ..] B_a(x) B_b(y) (as NdBSpline)."""
    ix, iy = _intervals(tx, kx, x), _intervals(ty, ky, y)
    bx, by = _basis(tx, kx, ix, x), _basis(ty, ky, iy, y)
    trail = (slice(None),) * x.ndim + (None,) * (c.ndim - 2)
    out = np.zeros(x.shape + c.shape[2:])
    for a in range(kx + 1):
        rows = ix + (a - kx)
        for b in range(ky + 1):
            out += c[rows, iy + (b - ky)] * (bx[a] * by[b])[trail]
    return out


def _differentiate(t: np.ndarray, c: np.ndarray, k: int, n: int
                   ) -> tuple[np.ndarray, np.ndarray, int]:
    """Knots, coefficients (along axis 0) and degree of the n-th derivative (de Boor, ch. X).

    c_i' = k (c_{i+1} - c_i) / (t_{i+k+1} - t_{i+1}) on the knots without the end ones, in the
    order of operations of scipy's ``splder`` (so ``BSpline.derivative``'s values bit for bit).
    """
    for _ in range(n):
        dt = (t[k + 1:-1] - t[1:-k - 1]).reshape((-1,) + (1,) * (c.ndim - 1))
        c = (c[1:] - c[:-1]) * k / dt
        t = t[1:-1]
        k -= 1
    return t, c, k


# --- fitted coefficients, kept on disk ----------------------------------------------------
# The fits (scipy's make_interp_spline and make_lsq_spline: collocation systems solved with
# LAPACK) are done once and their knots and coefficients kept under the SHA-256 of the data,
# the fit's parameters, this module's source and the versions of numpy and scipy, so that a
# process whose splines were fitted before does not import scipy.interpolate to build them.

_FIT_FORMAT = "spline-fit-1"


def _fit_directory() -> Path | None:
    directory = cache_directory()
    return None if directory is None else directory / "splines"


@cache
def _code_digest() -> bytes:
    import scipy  # the package alone (its version); not scipy.interpolate

    h = hashlib.sha256(Path(__file__).read_bytes())
    for part in (_FIT_FORMAT, np.__version__, scipy.__version__):
        h.update(part.encode() + b"\0")
    return h.digest()


def _fit_key(kind: str, arrays: tuple[ArrayLike, ...], params: tuple[Any, ...]) -> str:
    h = hashlib.sha256(_code_digest())
    h.update(f"{kind}\0{params!r}\0".encode())
    for a in arrays:
        arr = np.ascontiguousarray(a, dtype=float)
        h.update(f"{arr.shape}\0".encode())
        h.update(arr.tobytes())
    return h.hexdigest()


def _fitted(kind: str, arrays: tuple[ArrayLike, ...], params: tuple[Any, ...],
            fit: Callable[[], tuple[np.ndarray, ...]]) -> tuple[np.ndarray, ...]:
    """``fit()`` (a tuple of arrays), read from the disk cache when this fit is stored there.

    An unreadable entry is fitted again and replaced; entries are written to a temporary file
    and renamed into place, so a reader never sees a partial one. Without a cache directory
    (``SSTO_CACHE_DIR=off``) or where it cannot be written, the fit is just done.
    """
    directory = _fit_directory()
    if directory is None:
        return fit()
    path = directory / f"{_fit_key(kind, arrays, params)}.npz"
    try:
        with np.load(path, allow_pickle=False) as f:
            return tuple(np.array(f[f"a{i}"]) for i in range(len(f.files)))
    except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile):
        pass
    out = fit()
    try:
        directory.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=path.stem, suffix=".tmp", dir=directory)
        try:
            with os.fdopen(fd, "wb") as f:
                entries: dict[str, Any] = {f"a{i}": a for i, a in enumerate(out)}
                np.savez(f, **entries)
            os.replace(tmp, path)
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise
    except OSError:
        pass
    return out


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


def _uniform_cells(
    knots: np.ndarray, degree: int, lo: float, hi: float
) -> tuple[float, int] | None:
    """(h, n): cells of width h covering [lo, hi] on each of which the spline is one polynomial.

    The breakpoints (distinct knots inside the base interval) must all lie on one uniform grid
    from ``lo`` (within 1e-9 of a step); h is the smallest gap between them, and a cell is
    then inside one knot interval. None when they do not (or when the cells would exceed
    :data:`MAX_CELLS`).
    """
    t = knots[(knots >= knots[degree]) & (knots <= knots[-degree - 1])]
    breaks = _sorted_unique(np.concatenate([t[(t > lo) & (t < hi)], [lo, hi]]))
    h = float(np.min(np.diff(breaks)))
    steps = (breaks - lo) / h
    if np.max(np.abs(steps - np.round(steps))) > 1e-9 * max(1.0, steps[-1]):
        return None
    n = int(round(steps[-1]))
    return (h, n) if n <= MAX_CELLS else None


def _sorted_unique(values: np.ndarray) -> np.ndarray:
    """The distinct values of a 1-D array in increasing order, as ``np.unique`` returns them.

    ``np.unique`` imports ``numpy.ma`` on its first call (about 13 ms of a command's start-up,
    docs/benchmarks.md), which nothing else here needs.
    """
    s = np.sort(np.asarray(values).ravel())
    if s.size == 0:
        return s
    return s[np.concatenate(([True], s[1:] != s[:-1]))]


MAX_CELLS = 20000
"""Largest number of cells per axis of a spline's local-polynomial form (above it the spline
is evaluated by a call of CasADi's ``bspline`` node)."""


def _cell_coordinate(x: Any, lo: float, h: float, n: int) -> tuple[Any, Any]:
    """(j, s): the cell index and the local coordinate of x in cells of width h from ``lo``.

    j = floor((x - lo) / h), held in [0, n - 1], and s = (x - lo) / h - j - 1/2, in [-1/2, 1/2]
    about the cell's middle. floor has zero derivative, so that s carries all of x's.
    """
    w = (x - lo) / h
    j = ca.fmin(ca.fmax(ca.floor(w), 0.0), float(n - 1))
    return j, w - j - 0.5


def _horner(coeffs: list[Any], s: Any) -> Any:
    """sum_m coeffs[m] s^m by Horner's rule."""
    value = coeffs[-1]
    for c in reversed(coeffs[:-1]):
        value = value * s + c
    return value


def _cell_table(cells: tuple[int, ...], values: np.ndarray, exact: bool = False) -> ca.Function:
    """A CasADi function of the cell indices returning the ``values[j0, j1, ..., :]`` row.

    A piecewise-constant (degree-0) ``casadi.bspline`` on the integer grid, evaluated at the
    cell's middle; called from SX it is a call node whose argument is piecewise constant.
    ``exact``: the cell found by arithmetic on the uniform grid (the node's ``lookup_mode``
    "exact", the same cell) instead of CasADi's default, a scan of the grid below 100 cells
    and a bisection above; CasADi cannot differentiate the node then.
    """
    js = [ca.MX.sym(f"j{d}") for d in range(len(cells))]
    m = values.shape[-1]
    # casadi.bspline: the first dimension's basis index runs fastest, the m outputs fastest of all
    order = list(range(len(cells)))[::-1] + [len(cells)]
    flat = np.transpose(values, order).ravel()
    grid = [np.arange(n + 1, dtype=float).tolist() for n in cells]
    opts = {"lookup_mode": ["exact"] * len(cells)} if exact else {}
    value = ca.bspline(ca.vertcat(*[j + 0.5 for j in js]), ca.DM(flat.tolist()), grid,
                       [0] * len(cells), m, opts)
    return ca.Function("spline_cells", js, [value], {"never_inline": True})


def _taylor_basis(knots: np.ndarray, degree: int, lo: float, h: float, n: int) -> np.ndarray:
    """(n, degree + 1, basis): Taylor coefficients of the basis functions in each cell.

    Entry (c, m, i) is the m-th coefficient, in s = (x - middle) / h, of basis function i at
    the middle of cell c (n cells of width h from ``lo``). Splines on one knot grid (the
    atmosphere's, an engine's tables) share it: it is computed once per grid and process
    (read-only).
    """
    return _taylor_basis_of(np.ascontiguousarray(knots, dtype=float).tobytes(), degree,
                            float(lo), float(h), int(n))


@cache
def _taylor_basis_of(knots_bytes: bytes, degree: int, lo: float, h: float, n: int
                     ) -> np.ndarray:
    """:func:`_taylor_basis` of the knots given as their float64 bytes (a hashable key)."""
    knots = np.frombuffer(knots_bytes, dtype=float)
    eye = np.eye(knots.size - degree - 1)
    mids = lo + (np.arange(n) + 0.5) * h
    parts = []
    for m in range(degree + 1):
        t, c, k = _differentiate(knots, eye, degree, m)
        parts.append(_evaluate_1d(t, c, k, mids) * h**m / math.factorial(m))
    out = np.stack(parts, axis=1)
    out.flags.writeable = False
    return out


class _CellGroup:
    """Splines on one grid whose SX forms read one shared cell table (:func:`share_cells`)."""

    def __init__(self, splines: tuple[Any, ...]) -> None:
        self.splines = splines
        self._tables: dict[bool, tuple[ca.Function, list[int]]] = {}

    def table(self, exact: bool = False) -> tuple[ca.Function, list[int]]:
        """The table and each spline's first column; ``exact`` as :func:`_cell_table`."""
        held = self._tables.get(exact)
        if held is None:
            parts = [s._taylor_table() for s in self.splines]
            firsts = np.cumsum([0] + [p.shape[-1] for p in parts[:-1]]).tolist()
            values = np.concatenate(parts, axis=-1)
            cells = tuple(n for _, n in self.splines[0]._cells())
            held = self._tables[exact] = (_cell_table(cells, values, exact), firsts)
        return held

    def __getstate__(self) -> dict[str, Any]:
        return {"splines": self.splines, "_table": None}  # (the pickled form of before)

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.splines = state["splines"]
        self._tables = {}


def _table_of(spline: Any) -> tuple[ca.Function, int]:
    """The cell table a spline's SX form reads, and the column of its first coefficient."""
    group = spline.__dict__.get("_cell_group")
    if group is None:
        group = _CellGroup((spline,))
        object.__setattr__(spline, "_cell_group", group)
    table, firsts = group.table(_LOCAL.exact)
    return table, firsts[next(i for i, s in enumerate(group.splines) if s is spline)]


def share_cells(*splines: Any) -> None:
    """Let splines on one knot grid share one cell look-up in their SX forms.

    Each spline's SX form (module docstring, "SX form") reads its cell's polynomial from a
    table through one call node; splines evaluated at the same argument (an atmosphere's
    density and speed of sound at one altitude, an engine's thrust coefficient and specific
    impulse at one Mach number and altitude) then share that call, which CasADi's common
    subexpression elimination merges, and its derivatives. Splines that are not on one grid
    (knots, degrees, clamping range) or have no SX form are left alone.
    """
    keyed: dict[Any, list[Any]] = {}
    for s in splines:
        if s._cells() is not None:
            keyed.setdefault(repr(s._grid_key()), []).append(s)
    for members in keyed.values():
        group = _CellGroup(tuple(members))
        for s in members:
            s.__dict__.pop("_casadi_local", None)
            object.__setattr__(s, "_cell_group", group)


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


class _LocalForms(threading.local):
    def __init__(self) -> None:
        self.depth = 0
        self.exact = False
        self.memo: dict[int, tuple[ca.Function, deque[tuple[tuple[Any, ...], Any]]]] = {}


_LOCAL = _LocalForms()


@contextmanager
def local_forms(exact_lookup: bool = False) -> Iterator[None]:
    """Within this block, splines called with CasADi arguments give their SX form.

    The SX form (module docstring) has no call of CasADi's ``bspline`` node: only a
    piecewise-constant table look-up whose argument, the cell index, has zero derivative,
    so the Jacobians and Hessians of an expression are SX arithmetic but for that look-up.
    Look-ups of one table at structurally equal arguments are one call (the last
    :data:`_MEMO` of each table are remembered). Outside the block the spline is the
    ``bspline`` call node. Re-entrant; per thread.

    ``exact_lookup``: the tables find the cell by arithmetic (:func:`_cell_table`), for
    expressions that are evaluated and not differentiated (the slow control's grids, where
    it makes a point about a tenth cheaper): CasADi's derivative of such a look-up fails.
    """
    _LOCAL.depth += 1
    exact, _LOCAL.exact = _LOCAL.exact, exact_lookup
    try:
        yield
    finally:
        _LOCAL.depth -= 1
        _LOCAL.exact = exact


def _local_active() -> bool:
    return _LOCAL.depth > 0


def local_form() -> tuple[bool, bool]:
    """(inside :func:`local_forms`, its ``exact_lookup``): the form splines take here.

    For a cache of expressions built from splines, which must keep one per form.
    """
    return _LOCAL.depth > 0, _LOCAL.depth > 0 and _LOCAL.exact


_MEMO = 32
"""Look-ups remembered per table, to be shared by later look-ups at equal arguments."""


def _lookup(table: ca.Function, args: tuple[Any, ...]) -> Any:
    """``table(*args)``, one call node for structurally equal ``args``."""
    held = _LOCAL.memo.get(id(table))
    if held is None or held[0] is not table:
        held = _LOCAL.memo[id(table)] = (table, deque(maxlen=_MEMO))
    entries = held[1]
    for prev, out in entries:
        if all(ca.is_equal(a, b, _EQUAL_DEPTH) for a, b in zip(args, prev, strict=True)):
            return out
    out = table(*args)
    entries.append((args, out))
    return out


_EQUAL_DEPTH = 64
"""Depth to which two look-up arguments are compared (``casadi.is_equal``)."""


def _call_local(spline: Any, local_sx: Any, *args: Any) -> Any:
    """A spline's SX form on CasADi arguments: element-wise in SX, through its function in MX."""
    shaped = [a for a in args if isinstance(a, ca.SX | ca.MX | ca.DM)]
    if not all(isinstance(a, ca.SX | ca.DM) for a in shaped):
        return _call_symbolic(spline._casadi_local, *args)
    shape = shaped[0].shape
    for a in shaped[1:]:
        if a.shape != shape:
            raise ValueError(f"symbolic arguments must have one shape, got {shape} and {a.shape}")
    out = ca.SX(shape[0], shape[1])
    for i in range(shape[0]):
        for k in range(shape[1]):
            out[i, k] = local_sx(*[ca.SX(a[i, k]) if isinstance(a, ca.SX | ca.DM) else a
                                   for a in args])
    return out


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
        def fit() -> tuple[np.ndarray, ...]:
            from scipy.interpolate import make_interp_spline

            spline = make_interp_spline(x, y, k=degree, bc_type=bc_type)
            return spline.t, spline.c

        t, c = _fitted("interpolate-1d", (x, y), (degree, bc_type), fit)
        return cls(t, c, degree, t[degree], t[-degree - 1])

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

        def fit() -> tuple[np.ndarray, ...]:
            from scipy.interpolate import make_lsq_spline

            spline = make_lsq_spline(x, y, t, k=degree, w=weights)
            return spline.t, spline.c

        arrays = (x, y, t) if weights is None else (x, y, t, weights)
        knots, c = _fitted("least-squares-1d", arrays, (degree, weights is None), fit)
        return cls(knots, c, degree, knots[degree], knots[-degree - 1])

    # --- evaluation -----------------------------------------------------------------------
    @cached_property
    def _lists(self) -> tuple[list[float], list[float]]:
        return self.knots.tolist(), self.coeffs.tolist()

    def _at(self, x: float) -> float:
        """s(x) at one point inside the range, on Python floats (as :func:`_evaluate_1d`)."""
        t, c = self._lists
        k = self.degree
        ell = _interval_at(t, k, x)
        h = _basis_at(t, k, ell, x)
        out = 0.0
        for a in range(k + 1):
            out += c[ell + a - k] * h[a]
        return out

    @cached_property
    def _casadi_function(self) -> ca.Function:
        x = ca.MX.sym("x")
        xc = ca.fmin(ca.fmax(x, self.x_min), self.x_max)
        value = ca.bspline(xc, ca.DM(self.coeffs), [self.knots.tolist()], [self.degree], 1, {})
        # never_inline: called with SX this becomes a call node instead of an (impossible)
        # expansion of the BSpline node; see the module docstring.
        return ca.Function("bspline1d", [x], [value], {"never_inline": True})

    def _cells(self) -> tuple[tuple[float, int], ...] | None:
        return self._uniform_grid

    @cached_property
    def _uniform_grid(self) -> tuple[tuple[float, int], ...] | None:
        """(h, n) of the cells of the SX form, or None (:func:`_uniform_cells`); kept."""
        cells = _uniform_cells(self.knots, self.degree, self.x_min, self.x_max)
        return None if cells is None else (cells,)

    def _grid_key(self) -> tuple[Any, ...]:
        return (self._cells(), self.degree, self.x_min, self.x_max)

    def _taylor_table(self) -> np.ndarray:
        """(cells, degree + 1): each cell's polynomial in s = (x - middle) / h."""
        cells = self._cells()
        assert cells is not None
        ((h, n),) = cells
        d = _taylor_basis(self.knots, self.degree, self.x_min, h, n)
        return d @ self.coeffs

    def _local_sx(self, x: Any) -> Any:
        """s(x) for an SX scalar x as its cell's polynomial (module docstring, "SX form")."""
        cells = self._cells()
        assert cells is not None
        ((h, n),) = cells
        table, first = _table_of(self)
        j, s = _cell_coordinate(ca.fmin(ca.fmax(x, self.x_min), self.x_max), self.x_min, h, n)
        c = _lookup(table, (j,))
        return _horner([c[first + m] for m in range(self.degree + 1)], s)

    @cached_property
    def _casadi_local(self) -> ca.Function:
        x = ca.SX.sym("x")
        with local_forms():
            return ca.Function("bspline1d", [x], [self._local_sx(x)])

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
            if _local_active() and self._cells() is not None:
                return _call_local(self, self._local_sx, x)
            return _call_symbolic(self._casadi_function, x)
        xc = np.clip(np.asarray(x, dtype=float), self.x_min, self.x_max)
        if xc.ndim == 0:
            return self._at(float(xc))
        return _evaluate_1d(self.knots, self.coeffs, self.degree, xc)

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
        t, c, k = _differentiate(self.knots, self.coeffs, self.degree, n)
        return BSpline1D(t, c, k, self.x_min, self.x_max)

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

        def fit() -> tuple[np.ndarray, ...]:
            from scipy.interpolate import make_interp_spline

            along_x = make_interp_spline(x, z, k=kx, axis=0)  # coefficients (n_x, len(y))
            along_y = make_interp_spline(y, along_x.c.T, k=ky, axis=0)  # (n_y, n_x)
            return along_x.t, along_y.t, along_y.c.T

        tx, ty, c = _fitted("interpolate-2d", (x, y, z), (kx, ky), fit)
        return cls(tx, ty, c, kx, ky, x[0], x[-1], y[0], y[-1])

    @cached_property
    def _lists(self) -> tuple[list[float], list[float], list[list[float]]]:
        return self.knots_x.tolist(), self.knots_y.tolist(), self.coeffs.tolist()

    def _at(self, x: float, y: float) -> float:
        """s(x, y) at one point inside the range, on Python floats (as :func:`_evaluate_2d`)."""
        tx, ty, c = self._lists
        kx, ky = self.degree_x, self.degree_y
        ix, iy = _interval_at(tx, kx, x), _interval_at(ty, ky, y)
        bx, by = _basis_at(tx, kx, ix, x), _basis_at(ty, ky, iy, y)
        out = 0.0
        for a in range(kx + 1):
            row = c[ix + a - kx]
            for b in range(ky + 1):
                out += row[iy + b - ky] * (bx[a] * by[b])
        return out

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

    def _cells(self) -> tuple[tuple[float, int], ...] | None:
        return self._uniform_grid

    @cached_property
    def _uniform_grid(self) -> tuple[tuple[float, int], ...] | None:
        """((h, n) in x, (h, n) in y) of the cells of the SX form, or None; kept."""
        cx = _uniform_cells(self.knots_x, self.degree_x, self.x_min, self.x_max)
        cy = _uniform_cells(self.knots_y, self.degree_y, self.y_min, self.y_max)
        return None if cx is None or cy is None else (cx, cy)

    def _grid_key(self) -> tuple[Any, ...]:
        return (self._cells(), self.degree_x, self.degree_y, self.x_min, self.x_max,
                self.y_min, self.y_max)

    def _taylor_table(self) -> np.ndarray:
        """(cells x, cells y, (degree_x + 1) (degree_y + 1)): each cell's polynomial.

        Column a (degree_y + 1) + b holds the coefficient of s^a t^b, s and t measured from
        the cell's middle in cell widths.
        """
        cells = self._cells()
        assert cells is not None
        (hx, nx), (hy, ny) = cells
        dx = _taylor_basis(self.knots_x, self.degree_x, self.x_min, hx, nx)
        dy = _taylor_basis(self.knots_y, self.degree_y, self.y_min, hy, ny)
        (ka, nbx), (kb, nby) = dx.shape[1:], dy.shape[1:]
        left = dx.reshape(nx * ka, nbx) @ self.coeffs
        t = (left @ dy.reshape(ny * kb, nby).T).reshape(nx, ka, ny, kb)
        return t.transpose(0, 2, 1, 3).reshape(nx, ny, ka * kb)

    def _local_sx(self, x: Any, y: Any) -> Any:
        """s(x, y) for SX scalars as its cell's polynomial (module docstring, "SX form")."""
        cells = self._cells()
        assert cells is not None
        (hx, nx), (hy, ny) = cells
        ky = self.degree_y
        table, first = _table_of(self)
        jx, s = _cell_coordinate(ca.fmin(ca.fmax(x, self.x_min), self.x_max), self.x_min, hx, nx)
        jy, t = _cell_coordinate(ca.fmin(ca.fmax(y, self.y_min), self.y_max), self.y_min, hy, ny)
        c = _lookup(table, (jx, jy))
        rows = [_horner([c[first + a * (ky + 1) + b] for b in range(ky + 1)], t)
                for a in range(self.degree_x + 1)]
        return _horner(rows, s)

    @cached_property
    def _casadi_local(self) -> ca.Function:
        x, y = ca.SX.sym("x"), ca.SX.sym("y")
        with local_forms():
            return ca.Function("bspline2d", [x, y], [self._local_sx(x, y)])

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
            if _local_active() and self._cells() is not None:
                return _call_local(self, self._local_sx, x, y)
            return _call_symbolic(self._casadi_function, x, y)
        xb, yb = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
        xc, yc = np.clip(xb, self.x_min, self.x_max), np.clip(yb, self.y_min, self.y_max)
        if xc.ndim == 0:
            return self._at(float(xc), float(yc))
        return _evaluate_2d(self.knots_x, self.knots_y, self.coeffs, self.degree_x,
                            self.degree_y, xc, yc)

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
        tx, c, kx = _differentiate(self.knots_x, self.coeffs, self.degree_x, dx)
        ty, ct, ky = _differentiate(self.knots_y, c.T, self.degree_y, dy)
        c = ct.T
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


def _pieces(t: np.ndarray, k: int, lo: float, hi: float
            ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(inner, middles, breaks) of the pieces covering [lo, hi].

    The pieces are the knot intervals of the base interval that meet [lo, hi]; ``breaks``
    are their ends, ``inner`` the breaks strictly between lo and hi (the point x lies in piece
    ``searchsorted(inner, x, side="right")``: on a break, the piece to its right).
    """
    breaks = _sorted_unique(t[k:t.size - k])
    first = max(int(np.searchsorted(breaks, lo, side="right")) - 1, 0)
    last = min(int(np.searchsorted(breaks, hi, side="left")), breaks.size - 1)
    breaks = breaks[first:last + 1]
    return breaks[1:-1].copy(), 0.5 * (breaks[:-1] + breaks[1:]), breaks


# The stacks' calls are many and small (a hundred or so points each in the slow control's
# searches), so that numpy's per-call overhead, not its arithmetic, sets their cost: a call
# is the fewest numpy calls that do the work (np.minimum / np.maximum rather than np.clip,
# np.take rather than fancy indexing), and the polynomials are summed by one contraction of
# each point's powers of its offsets with its gathered coefficients (np.einsum in 1-D,
# np.matmul over the points in 2-D, the faster of the two in benchmarks/stack_eval_bench.py),
# not Horner's rule's 2k array operations. The offsets are at most half a knot interval,
# from the interval's middle; the values agree with the B-splines' to a few units in the
# last place (tests/test_spline.py, and the benchmark's figure).


def _powers(d: np.ndarray, k: int) -> np.ndarray:
    """(points, k + 1): d^k, ..., d, 1 of each point's offset d."""
    p = np.empty((d.size, k + 1))
    p[:, k] = 1.0
    if k:
        p[:, k - 1] = d
    for i in range(k - 2, -1, -1):
        np.multiply(p[:, i + 1], d, out=p[:, i])
    return p


class SplineStack1D:
    """Several :class:`BSpline1D` on the same knots and range, evaluated in one call (numpy).

    The stacks serve the slow control's searches, many points at a time. Each spline is held
    in its piecewise-polynomial form: on each knot interval, the Taylor coefficients
    c_m = s^(m)(middle) / m! about the interval's middle (the derivative splines of
    :meth:`BSpline1D.derivative` evaluated there), computed once. A call finds each point's
    interval (one ``searchsorted``), gathers the coefficients of every spline there in one
    look-up and sums them (the powers of the offset from the middle times the coefficients,
    one contraction): about ten numpy calls whatever the number of splines, and no import
    of ``scipy.interpolate`` (benchmarks/stack_eval_bench.py times it against scipy's
    ``BSpline``). The values are each spline's alone to rounding (a few units in the last
    place; tests/test_spline.py), not bit for bit.

    Parameters
    ----------
    splines
        The splines; their knots, degrees and ranges must be equal.
    """

    def __init__(self, splines: list[BSpline1D]) -> None:
        s0 = splines[0]
        for s in splines[1:]:
            if not (np.array_equal(s.knots, s0.knots)
                    and (s.degree, s.x_min, s.x_max) == (s0.degree, s0.x_min, s0.x_max)):
                raise ValueError("the splines of a stack must share knots, degree and range")
        self._first = s0
        t, k = s0.knots, s0.degree
        coeffs = self._coeffs = np.stack([s.coeffs for s in splines], axis=-1)
        self._inner, self._middles, _ = _pieces(t, k, s0.x_min, s0.x_max)
        # (pieces, k + 1, splines): the highest power first, in Horner's order
        rows = []
        with np.errstate(divide="ignore", invalid="ignore"):  # B-splines of empty support
            for m in range(k, -1, -1):
                tm, cm, km = _differentiate(t, coeffs, k, m)
                rows.append(_evaluate_1d(tm, cm, km, self._middles) / math.factorial(m))
        self._table = np.ascontiguousarray(np.stack(rows, axis=1))

    def __call__(self, x: np.ndarray) -> np.ndarray:
        """Values at the clamped points: an array (number of splines, *shape of x)."""
        s = self._first
        xa = np.asarray(x, dtype=float)
        xc = np.minimum(np.maximum(xa.reshape(-1), s.x_min), s.x_max)
        j = np.searchsorted(self._inner, xc, side="right")
        d = xc - np.take(self._middles, j)
        g = np.take(self._table, j, axis=0)  # (points, k + 1, splines)
        value = np.einsum("pk,pks->sp", _powers(d, s.degree), g)
        return value if xa.ndim == 1 else value.reshape(value.shape[:1] + xa.shape)


class SplineStack2D:
    """Several :class:`BSpline2D` on the same knots and range, evaluated in one call (numpy).

    Like :class:`SplineStack1D`, in piecewise-polynomial form: on each cell of the knot
    intervals' tensor grid, the coefficients c_ab = d^(a+b) s / dx^a dy^b (middle) / (a! b!)
    of (x - x_mid)^a (y - y_mid)^b, computed once from the partial-derivative splines
    (:meth:`BSpline2D.partial`); a call gathers every spline's coefficients at each point's
    cell in one look-up and sums them (the products of the powers of the offsets in x and y
    times the coefficients, one matrix product). The values are each spline's alone to
    rounding.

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
        kx, ky = s0.degree_x, s0.degree_y
        coeffs = self._coeffs = np.stack([s.coeffs for s in splines], axis=-1)  # (n_x, n_y, .)
        self._ix, self._mx, _ = _pieces(s0.knots_x, kx, s0.x_min, s0.x_max)
        self._iy, self._my, _ = _pieces(s0.knots_y, ky, s0.y_min, s0.y_max)
        gx, gy = np.meshgrid(self._mx, self._my, indexing="ij")
        table = np.empty((self._mx.size, self._my.size, kx + 1, ky + 1, len(splines)))
        with np.errstate(divide="ignore", invalid="ignore"):  # B-splines of empty support
            for a in range(kx + 1):
                tx, ca_, kxa = _differentiate(s0.knots_x, coeffs, kx, a)
                for b in range(ky + 1):
                    ty, cb, kyb = _differentiate(s0.knots_y, np.swapaxes(ca_, 0, 1), ky, b)
                    values = _evaluate_2d(tx, ty, np.swapaxes(cb, 0, 1), kxa, kyb, gx, gy)
                    table[:, :, kx - a, ky - b] = values / (math.factorial(a) * math.factorial(b))
        # (cells, (k_x + 1) (k_y + 1), splines), cell jx * (number along y) + jy, row
        # a (k_y + 1) + b the coefficient of dx^(k_x - a) dy^(k_y - b)
        self._table = table.reshape((-1, (kx + 1) * (ky + 1), len(splines)))

    def __call__(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Values at the clamped points: an array (number of splines, *broadcast shape)."""
        s = self._first
        xa, ya = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
        if xa.shape != ya.shape:
            xa, ya = np.broadcast_arrays(xa, ya)
        shape = xa.shape
        xc = np.minimum(np.maximum(xa.reshape(-1), s.x_min), s.x_max)
        yc = np.minimum(np.maximum(ya.reshape(-1), s.y_min), s.y_max)
        jx = np.searchsorted(self._ix, xc, side="right")
        jy = np.searchsorted(self._iy, yc, side="right")
        dx = xc - np.take(self._mx, jx)
        dy = yc - np.take(self._my, jy)
        jx *= self._my.size
        jx += jy
        g = np.take(self._table, jx, axis=0)  # (points, (k_x + 1) (k_y + 1), splines)
        u = np.multiply(_powers(dx, s.degree_x)[:, :, None], _powers(dy, s.degree_y)[:, None, :])
        value = np.matmul(u.reshape(u.shape[0], 1, -1), g)[:, 0]
        return value.T if len(shape) == 1 else value.T.reshape(value.shape[1:] + shape)


def _pchip_end_slope(h0: np.ndarray, h1: np.ndarray, m0: np.ndarray, m1: np.ndarray
                     ) -> np.ndarray:
    """PCHIP's end derivative: the one-sided three-point estimate, made shape-preserving."""
    d = ((2.0 * h0 + h1) * m0 - h0 * m1) / (h0 + h1)
    zero = np.sign(d) != np.sign(m0)
    three = ~zero & (np.sign(m0) != np.sign(m1)) & (np.abs(d) > 3.0 * np.abs(m0))
    return np.where(zero, 0.0, np.where(three, 3.0 * m0, d))


def pchip_coefficients(x: ArrayLike, y: ArrayLike) -> np.ndarray:
    """Local power-basis coefficients (4, n - 1) of the PCHIP interpolant of y(x).

    The monotone piecewise-cubic Hermite interpolant of Fritsch and Carlson, as scipy's
    ``PchipInterpolator`` builds it, in the same arithmetic: with h_k = x_(k+1) - x_k and
    slopes m_k, the derivative at an interior point is 0 where m_(k-1) and m_k differ in sign
    or either is 0, else the weighted harmonic mean 1/d_k = (w1/m_(k-1) + w2/m_k)/(w1 + w2),
    w1 = 2 h_k + h_(k-1), w2 = h_k + 2 h_(k-1); at the ends the one-sided three-point
    estimate, set to 0 if its sign differs from the end slope's, to 3 m if the first two
    slopes differ in sign and it exceeds 3 |m| (C. Moler, *Numerical Computing with MATLAB*,
    sec. 3.6, ``pchiptx``); two points give the straight line. Row i of the result is the
    coefficient of (x - x_k)^(3 - i) on [x_k, x_(k+1)] (scipy's ``PPoly.c``).

    Sources: F. N. Fritsch and R. E. Carlson, "Monotone piecewise cubic interpolation",
    SIAM J. Numer. Anal. 17 (1980) 238-246; F. N. Fritsch and J. Butland, "A method for
    constructing local monotone piecewise cubic interpolants", SIAM J. Sci. Stat. Comput. 5
    (1984) 300-304 (the weighted harmonic mean); scipy.interpolate ``PchipInterpolator``.
    """
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    if x.ndim != 1 or x.size < 2 or y.shape != x.shape or np.any(np.diff(x) <= 0.0):
        raise ValueError("PCHIP needs a strictly increasing x of at least 2 points and y alike")
    h = x[1:] - x[:-1]
    m = (y[1:] - y[:-1]) / h
    if x.size == 2:
        d = np.array([m[0], m[0]])
    else:
        sm = np.sign(m)
        flat = (sm[1:] != sm[:-1]) | (m[1:] == 0.0) | (m[:-1] == 0.0)
        w1 = 2.0 * h[1:] + h[:-1]
        w2 = h[1:] + 2.0 * h[:-1]
        with np.errstate(divide="ignore", invalid="ignore"):
            whmean = (w1 / m[:-1] + w2 / m[1:]) / (w1 + w2)
            inner = np.where(flat, 0.0, 1.0 / whmean)
        d = np.concatenate([_pchip_end_slope(h[:1], h[1:2], m[:1], m[1:2]), inner,
                            _pchip_end_slope(h[-1:], h[-2:-1], m[-1:], m[-2:-1])])
    # the cubic Hermite piece of each interval (scipy's CubicHermiteSpline)
    slope = np.diff(y) / h
    t = (d[:-1] + d[1:] - 2.0 * slope) / h
    return np.stack((t / h, (slope - d[:-1]) / h - t, d[:-1], y[:-1]))
