"""A root of a scalar function on a bracket, by Brent's method, without scipy.optimize.

:func:`brent_root` is the algorithm ``zero`` of R. P. Brent, *Algorithms for Minimization
without Derivatives*, Prentice-Hall, 1973, ch. 4 (bisection safeguarding secant and inverse
quadratic interpolation steps), on Python floats. It converges where ``scipy.optimize.brentq``
does, to the same tolerance, but its iterates are its own: the root agrees with brentq's to
that tolerance, not bit for bit. It exists because ``scipy.optimize``'s import costs more than
a warm start's whole build (the initial altitude of every case is solved when it is loaded).
"""

from __future__ import annotations

from collections.abc import Callable

__all__ = ["brent_root"]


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
