"""A root of a scalar function on a bracket, by Brent's method, without scipy.optimize.

:func:`brentq_root` takes the iterates of ``scipy.optimize.brentq`` (the same steps in the
same floating-point operations, so the same root bit for bit; ``tests/test_roots.py``
compares the two): the optimizer's q-boundary march, whose altitudes start every mesh pass,
keeps its last bits, on which IPOPT's iteration counts depend (docs/benchmarks.md).

:func:`brent_root` is the algorithm ``zero`` of R. P. Brent, *Algorithms for Minimization
without Derivatives*, Prentice-Hall, 1973, ch. 4 (bisection safeguarding secant and inverse
quadratic interpolation steps), on Python floats. It converges where ``scipy.optimize.brentq``
does, to the same tolerance, but its iterates are its own: the root agrees with brentq's to
that tolerance, not bit for bit. It exists because ``scipy.optimize``'s import costs more than
a warm start's whole build (the initial altitude of every case is solved when it is loaded).
"""

from __future__ import annotations

import math
from collections.abc import Callable

__all__ = ["brent_root", "brentq_root"]


def brent_root(f: Callable[[float], float], a: float, b: float, xtol: float = 1e-12,
               rtol: float = 4.0 * 2.0**-52, max_iterations: int = 100) -> float:
    """A zero of f in [a, b], to within ``xtol + rtol |x|`` (f(a), f(b) of opposite signs).

    Parameters
    ----------
    f
        The function, continuous on [a, b].
    a, b
        The bracket; f(a) f(b) <= 0.
    xtol, rtol
        Absolute and relative tolerance: the returned x is within xtol + rtol |x| of a sign
        change of f (Brent's termination test, half the bracket's width below
        (xtol + rtol |x|) / 2 ... the bracket itself below that sum).
    max_iterations
        Evaluations of f after the two at the ends.

    Raises
    ------
    ValueError
        If f(a) and f(b) have the same sign.
    RuntimeError
        If the tolerance is not met within ``max_iterations``.
    """
    fa, fb = f(a), f(b)
    if fa == 0.0:
        return a
    if fb == 0.0:
        return b
    if (fa > 0.0) == (fb > 0.0):
        raise ValueError(f"f({a}) = {fa} and f({b}) = {fb} do not bracket a root")
    c, fc = a, fa
    d = e = b - a
    for _ in range(max_iterations):
        if (fb > 0.0) == (fc > 0.0):  # the root is between a and b: c takes a's place
            c, fc = a, fa
            d = e = b - a
        if abs(fc) < abs(fb):  # b is the best estimate so far
            a, b, c = b, c, b
            fa, fb, fc = fb, fc, fb
        tol = 0.5 * (xtol + rtol * abs(b))
        m = 0.5 * (c - b)
        if abs(m) <= tol or fb == 0.0:
            return b
        if abs(e) >= tol and abs(fa) > abs(fb):
            s = fb / fa
            if a == c:  # secant
                p, q = 2.0 * m * s, 1.0 - s
            else:  # inverse quadratic interpolation through a, b, c
                q, r = fa / fc, fb / fc
                p = s * (2.0 * m * q * (q - r) - (b - a) * (r - 1.0))
                q = (q - 1.0) * (r - 1.0) * (s - 1.0)
            if p > 0.0:
                q = -q
            else:
                p = -p
            if 2.0 * p < min(3.0 * m * q - abs(tol * q), abs(e * q)):
                e, d = d, p / q  # the interpolation is accepted
            else:
                d = e = m  # bisection
        else:
            d = e = m  # bisection
        a, fa = b, fb
        b += d if abs(d) > tol else (tol if m > 0.0 else -tol)
        fb = f(b)
    raise RuntimeError(f"no root to {xtol} + {rtol} |x| within {max_iterations} iterations")


def brentq_root(f: Callable[[float], float], a: float, b: float, xtol: float = 2e-12,
                rtol: float = 4.0 * 2.0**-52, max_iterations: int = 100) -> float:
    """A zero of f in [a, b] as ``scipy.optimize.brentq(f, a, b, xtol, rtol, max_iterations)``.

    Brent's method in the form of scipy's ``brentq`` (the C of ``scipy/optimize/Zeros``:
    the bracket's ends ``pre``/``blk``, inverse quadratic extrapolation or secant steps
    accepted when short, bisection otherwise), each operation as scipy orders it, on Python
    floats (IEEE doubles, as the C): the same iterates and root, bit for bit. The function
    values are taken as floats. The parameters are :func:`brent_root`'s, with brentq's
    defaults (``max_iterations`` its ``maxiter``).

    Raises
    ------
    ValueError
        If f(a) and f(b) have the same sign, a tolerance is out of brentq's range, or f
        returns NaN.
    RuntimeError
        If the tolerance is not met within ``max_iterations``.
    """
    if not xtol > 0.0:
        raise ValueError(f"xtol too small ({xtol:g} <= 0)")
    if rtol < 4.0 * 2.0**-52:
        raise ValueError(f"rtol too small ({rtol:g} < {4.0 * 2.0**-52:g})")

    def value(x: float) -> float:
        y = float(f(x))
        if y != y:
            raise ValueError(f"the function value is NaN at {x!r}")
        return y

    xpre, xcur = float(a), float(b)
    xblk = fblk = spre = scur = 0.0
    fpre, fcur = value(xpre), value(xcur)
    if fpre == 0.0:
        return xpre
    if fcur == 0.0:
        return xcur
    if math.copysign(1.0, fpre) == math.copysign(1.0, fcur):
        raise ValueError(f"f({a}) = {fpre} and f({b}) = {fcur} do not bracket a root")
    for _ in range(max_iterations):
        if fpre != 0.0 and fcur != 0.0 and (
                math.copysign(1.0, fpre) != math.copysign(1.0, fcur)):
            xblk, fblk = xpre, fpre
            spre = scur = xcur - xpre
        if abs(fblk) < abs(fcur):
            xpre, xcur, xblk = xcur, xblk, xcur
            fpre, fcur, fblk = fcur, fblk, fcur
        delta = (xtol + rtol * abs(xcur)) / 2.0
        sbis = (xblk - xcur) / 2.0
        if fcur == 0.0 or abs(sbis) < delta:
            return xcur
        if abs(spre) > delta and abs(fcur) < abs(fpre):
            if xpre == xblk:  # secant
                stry = -fcur * (xcur - xpre) / (fcur - fpre)
            else:  # inverse quadratic extrapolation
                dpre = (fpre - fcur) / (xpre - xcur)
                dblk = (fblk - fcur) / (xblk - xcur)
                stry = -fcur * (fblk * dblk - fpre * dpre) / (dblk * dpre * (fblk - fpre))
            if 2.0 * abs(stry) < min(abs(spre), 3.0 * abs(sbis) - delta):
                spre, scur = scur, stry  # the short step is taken
            else:
                spre = scur = sbis  # bisection
        else:
            spre = scur = sbis  # bisection
        xpre, fpre = xcur, fcur
        if abs(scur) > delta:
            xcur += scur
        else:
            xcur += delta if sbis > 0.0 else -delta
        fcur = value(xcur)
    raise RuntimeError(f"no root to {xtol} + {rtol} |x| within {max_iterations} iterations")
