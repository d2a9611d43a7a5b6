"""CasADi functions evaluated from Python at microsecond cost.

The guidance loop evaluates the equations of motion and the fast controllers tens of thousands
of times per flight, one state at a time. Calling the numpy model costs about 140 us per state
(each spline look-up pays numpy's per-call overhead); calling a ``casadi.Function`` the usual
way costs 30-40 us (argument conversion). CasADi's buffer interface (``Function.buffer()``,
CasADi >= 3.6) binds numpy arrays to the function's inputs and outputs once, after which an
evaluation is a C call of about 3 us for the full Eq. (1) right-hand side (measured in
``benchmarks/guide_bench.py``).

The expressions are built from the same model code as the optimizer's (``ssto_cli.model.dynamics``
with CasADi symbols), so the simulated vehicle is the optimized one.
"""

from __future__ import annotations

from collections.abc import Sequence

import casadi as ca
import numpy as np

__all__ = ["Compiled", "Vectorized"]


class Compiled:
    """A ``casadi.Function`` with dense vector inputs and outputs, called through buffers.

    Parameters
    ----------
    function
        The function; every input and output is a dense column (or scalar).

    Notes
    -----
    Not re-entrant: the input and output arrays are shared, so one instance must not be
    called from two threads at once. Each call returns a fresh copy of the output.
    """

    def __init__(self, function: ca.Function) -> None:
        self.function = function
        self._in = [np.zeros(function.nnz_in(i)) for i in range(function.n_in())]
        self._out = [np.zeros(function.nnz_out(i)) for i in range(function.n_out())]
        self._buffer, self._trigger = function.buffer()
        for i, a in enumerate(self._in):
            self._buffer.set_arg(i, a.data)
        for i, a in enumerate(self._out):
            self._buffer.set_res(i, a.data)

    @classmethod
    def from_expressions(cls, name: str, inputs: Sequence[ca.SX], outputs: Sequence[ca.SX],
                         cse: bool = False) -> Compiled:
        """Build from SX symbols and expressions.

        ``cse``: common subexpressions eliminated first (``casadi.cse``; the same values to
        rounding, fewer instructions where the expressions repeat terms, as the unrolled
        Newton iterations and the Runge-Kutta stages of the guidance do).
        """
        outs = [ca.cse(o) for o in outputs] if cse else list(outputs)
        return cls(ca.Function(name, list(inputs), outs))

    def first(self, *args: float | Sequence[float] | np.ndarray) -> np.ndarray:
        """Evaluate and return the first output (a fresh 1-D array)."""
        for buf, value in zip(self._in, args, strict=True):
            buf[:] = value
        self._trigger()
        return self._out[0].copy()


class Vectorized:
    """A scalar ``casadi.Function`` evaluated at many points in one call, through buffers.

    Every input and output of ``function`` is a scalar or a dense column. A call broadcasts
    its arguments (numpy) against each other; the inputs named in ``shared`` must be scalars
    (one value for all points, e.g. the mass), the others are flattened to the points. The
    function is mapped (``Function.map``, serial) over the number of points, one map per
    number of points, kept and called through :class:`Compiled`: a call of 100 points costs
    one C call of the CasADi virtual machine, not 100 Python-level calls.

    Parameters
    ----------
    function
        The scalar function.
    shared
        Indices of the inputs that are the same at every point.

    Notes
    -----
    Not re-entrant (see :class:`Compiled`).
    """

    def __init__(self, function: ca.Function, shared: Sequence[int] = ()) -> None:
        self.function = function
        self.shared = tuple(shared)
        self._maps: dict[int, Compiled] = {}

    @classmethod
    def from_expressions(cls, name: str, inputs: Sequence[ca.SX], outputs: Sequence[ca.SX],
                         shared: Sequence[int] = ()) -> Vectorized:
        """Build from SX symbols and expressions, common subexpressions eliminated.

        ``casadi.cse`` merges the repeated subexpressions (an expression graph with unrolled
        iterations recomputes each iteration's terms that do not depend on the iterate: a
        third fewer instructions for the slow control's Eq. 21); the values are the same.
        """
        return cls(ca.Function(name, list(inputs), [ca.cse(o) for o in outputs]), shared)

    def __call__(self, *args: float | np.ndarray) -> np.ndarray:
        """Outputs at the broadcast points: an array (rows of the outputs, *points' shape)."""
        varying = [np.asarray(a, float) for i, a in enumerate(args) if i not in self.shared]
        shape = np.broadcast_shapes(*(a.shape for a in varying))
        n = max(int(np.prod(shape)), 1)
        fn = self._maps.get(n)
        if fn is None:
            fn = self._maps[n] = Compiled(self.function.map(
                f"{self.function.name()}_{n}", "serial", n, list(self.shared), []))
        flat = [float(a) if i in self.shared else np.broadcast_to(np.asarray(a, float), shape)
                .ravel() for i, a in enumerate(args)]
        out = fn.first(*flat)
        return out.reshape((n, -1)).T.reshape((-1, *shape))
