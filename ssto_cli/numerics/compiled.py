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

import hashlib
import os
import platform
import re
import shutil
import struct
import subprocess
import tempfile
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path

import casadi as ca
import numpy as np

__all__ = ["Compiled", "NativeCompiler", "Vectorized", "load_native", "native"]

NATIVE_FLAGS = ("-O2", "-shared", "-fPIC")
"""The C compiler's flags for :func:`native` (no fast-math: the arithmetic stays IEEE)."""


def _library(name: str, defining: bytes, directory: Path) -> Path:
    """The library of function ``name`` that ``defining`` determines (:func:`native`)."""
    h = hashlib.sha256(defining)
    for part in (os.environ.get("CC") or "cc", *NATIVE_FLAGS, platform.machine(),
                 ca.__version__):
        h.update(b"\0" + part.encode())
    return directory / f"{name}-{h.hexdigest()[:32]}.so"


def load_native(name: str, key: str, directory: Path | None) -> ca.Function | None:
    """The library that :func:`native` compiled for ``name`` and ``key``, or None.

    Loading it (``casadi.external``, about a millisecond) needs no ``casadi.Function``: a
    caller whose function costs more to build than to load (the slow control's, with its
    spline tables) looks it up by ``key`` first and builds the function only when it is not
    there.
    """
    if directory is None or shutil.which(os.environ.get("CC") or "cc") is None:
        return None
    library = _library(name, b"key\0" + key.encode(), directory)
    if not library.exists():
        return None
    try:
        return ca.external(name, str(library))
    except RuntimeError:
        return None


def native(function: ca.Function, directory: Path | None, key: str | None = None
           ) -> ca.Function:
    """The function as machine code: CasADi's C source, compiled once into ``directory``.

    The library in ``directory`` is named by the SHA-256 of the function's serialized form
    (``Function.serialize``, which determines it, and is about 5 times cheaper to make than
    its C source: 8.4 ms against 49 ms for the level axial load, quiet machine), the compiler,
    the flags, the machine and the CasADi version. A process that finds it loads it
    (``casadi.external``) in about a millisecond; otherwise CasADi generates the function's C source
    (``CodeGenerator``) and the C compiler (``$CC``, else ``cc``) compiles it with
    :data:`NATIVE_FLAGS`, written under a temporary name and renamed into place (a
    concurrent process sees a whole library or none); one process at a time generates and
    compiles a given library, the others that need it meanwhile wait and load it
    (:func:`_compiling`). The values are CasADi's virtual machine's: the same operations in
    the same order, in C.

    With ``key`` the library is named by it instead of the serialized form: a digest of
    everything that determines the function, which the caller vouches for (:func:`load_native`
    finds the library by it without the function).

    Returns ``function`` itself (evaluated by CasADi's virtual machine) when ``directory``
    is None, or when there is no C compiler or the compilation or loading fails.
    """
    if directory is None:
        return function
    compiler = os.environ.get("CC") or "cc"
    if shutil.which(compiler) is None:
        return function
    name = function.name()
    try:
        library = _library(name, function.serialize().encode() if key is None
                           else b"key\0" + key.encode(), directory)
        if library.exists():
            return ca.external(name, str(library))
        directory.mkdir(parents=True, exist_ok=True)
        with _compiling(library):
            if not library.exists():  # not made by another process while this one waited
                _compile(function, compiler, library)
        return ca.external(name, str(library))
    except (OSError, subprocess.SubprocessError, RuntimeError):
        return function


class NativeCompiler:
    """:func:`native` and :func:`load_native` bound to one directory.

    ``compiler(function, key=None)`` is ``native(function, directory, key)``;
    ``compiler.load(name, key)`` is ``load_native(name, key, directory)``: a caller that can
    name a function's library by a key finds it before building the function (the
    optimizer's per-point derivatives, ``ssto_cli.ocp.hessian.point_functions``).
    """

    def __init__(self, directory: Path | None) -> None:
        self.directory = directory

    def __call__(self, function: ca.Function, key: str | None = None) -> ca.Function:
        """``function`` as machine code (:func:`native`)."""
        return native(function, self.directory, key)

    def load(self, name: str, key: str) -> ca.Function | None:
        """The library compiled for ``name`` and ``key``, or None (:func:`load_native`)."""
        return load_native(name, key, self.directory)

    def __repr__(self) -> str:
        return f"NativeCompiler({str(self.directory)!r})"


@contextmanager
def _compiling(library: Path) -> Iterator[None]:
    """Held while ``library`` is generated and compiled: one process at a time does it.

    An exclusive ``flock`` on ``library``'s ``.lock`` file beside it (left in place: a lock
    file removed while another process waits on it would let a third one compile beside it).
    Processes that need the same library at once (the jobs of a sweep, the workers of a test
    run, their first case each) wait for the first one's compilation, seconds of CPU for the
    larger functions, instead of each doing it again. Without ``fcntl`` (not POSIX), no lock.
    """
    try:
        import fcntl
    except ImportError:
        yield
        return
    with open(library.with_suffix(".lock"), "a") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(lock, fcntl.LOCK_UN)


def _compile(function: ca.Function, compiler: str, library: Path) -> None:
    """CasADi's C source of ``function`` compiled into ``library``, renamed into place whole.

    The source's large constant tables (the splines' coefficients: 8.4 of the 8.6 MB of C of
    each of the optimizer's engine-mode Hessians and of the slow control's Eq. (21), two thirds
    of their 500,000 entries NaN) go into the library as their bytes (:func:`_tables_as_bytes`)
    instead of as decimal literals for the compiler to parse: 1.6 s of compiler CPU against 8.5 s
    for one of them, the same machine code and the same values bit for bit. Where that source
    does not compile (an assembler without ``.incbin``), CasADi's own is compiled.
    """
    name = function.name()
    with tempfile.TemporaryDirectory() as tmp:
        gen = ca.CodeGenerator(f"{name}.c", {"with_header": False})
        gen.add(function)
        gen.generate(tmp + os.sep)
        source = Path(tmp, f"{name}.c")
        fd, partial = tempfile.mkstemp(dir=library.parent, suffix=".so.partial")
        os.close(fd)
        try:
            sources = [source]
            tabled = _tables_as_bytes(source.read_text(), Path(tmp))
            if tabled is not None:
                sources.insert(0, Path(tmp, f"{name}_tables.c"))
                sources[0].write_text(tabled)
            for i, src in enumerate(sources):
                try:
                    subprocess.run([compiler, *NATIVE_FLAGS, str(src), "-o", partial, "-lm"],
                                   check=True, capture_output=True, timeout=120)
                    break
                except subprocess.CalledProcessError:
                    if i == len(sources) - 1:
                        raise
            os.replace(partial, library)
        finally:
            Path(partial).unlink(missing_ok=True)


_TABLE = re.compile(r"static const casadi_real (casadi_c\d+)\[(\d+)\] = \s*\{([^}]*)\};")
"""A constant table of CasADi's generated C: its name, its length and its values."""

_TABLE_MIN = 512
"""Tables of fewer entries stay literals."""


def _tables_as_bytes(source: str, directory: Path) -> str | None:
    """``source`` with its large constant tables read from files of their bytes, or None.

    Each table of at least :data:`_TABLE_MIN` entries becomes a declaration of the same name
    bound (by an assembler label, hidden from outside the library) to the bytes of its values,
    written into ``directory`` and included by the assembler (``.incbin``). The values are
    the literals read as Python reads them (correctly rounded, as the C compiler does; CasADi
    writes 17 digits, so each literal is one double exactly) and CasADi's ``casadi_nan`` and
    ``casadi_inf`` as NaN and infinity (C's ``NAN`` and ``INFINITY``). None when there is no
    such table, when a table holds anything else, when ``casadi_real`` is not ``double``, or
    when the directory's path cannot be written in an assembler string.
    """
    if "#define casadi_real double" not in source or "\\" in str(directory) \
            or '"' in str(directory):
        return None
    changed = False

    def as_bytes(m: re.Match[str]) -> str:
        nonlocal changed
        name, n, body = m.group(1), int(m.group(2)), m.group(3)
        if n < _TABLE_MIN:
            return m.group(0)
        text = body.replace("casadi_nan", "nan").replace("casadi_inf", "inf").split(",")
        values = np.array(text, dtype=np.float64)  # ValueError: not only numbers
        if values.size != n:
            raise ValueError(name)
        data = directory / f"{name}.bin"
        data.write_bytes(values.tobytes())
        label = f"ssto_table_{name}"
        changed = True
        return (f'extern const casadi_real {name}[{n}] __asm__("{label}") '
                f'__attribute__((visibility("hidden")));\n'
                f'__asm__(".section .rodata\\n.balign 8\\n.globl {label}\\n.hidden {label}\\n'
                f'.type {label}, @object\\n.size {label}, {8 * n}\\n{label}:\\n'
                f'.incbin \\"{data}\\"\\n.previous\\n");')

    try:
        out = _TABLE.sub(as_bytes, source)
    except ValueError:
        return None
    return out if changed else None


class Compiled:
    """A ``casadi.Function`` with dense vector inputs and outputs, called through buffers.

    Parameters
    ----------
    function
        The function; every input and output is a dense column (or scalar).

    bound
        The values of the last input, set once (a flight's parameters): the calls give the
        other inputs only.

    Notes
    -----
    Not re-entrant: the input and output arrays are shared, so one instance must not be
    called from two threads at once. Each call returns a fresh copy of the output.
    """

    def __init__(self, function: ca.Function, bound: Sequence[float] | None = None) -> None:
        self.function = function
        # every input (output) a view of one contiguous array, so that :meth:`call` writes
        # (reads) them all in one struct operation
        self._all_in, self._in = _packed([function.nnz_in(i) for i in range(function.n_in())])
        self._all_out, self._out = _packed([function.nnz_out(i)
                                            for i in range(function.n_out())])
        self._buffer, self._trigger = function.buffer()
        for i, a in enumerate(self._in):
            self._buffer.set_arg(i, a.data)
        for i, a in enumerate(self._out):
            self._buffer.set_res(i, a.data)
        free = self._all_in.size
        if bound is not None:
            self._in[-1][:] = bound
            self._in = self._in[:-1]
            free -= int(function.nnz_in(function.n_in() - 1))
        self._pack = struct.Struct(f"{free}d").pack_into
        self._unpack = struct.Struct(f"{self._all_out.size}d").unpack_from
        self._in_bytes = self._all_in.data.cast("B")
        self._out_bytes = self._all_out.data.cast("B")

    @classmethod
    def from_expressions(cls, name: str, inputs: Sequence[ca.SX], outputs: Sequence[ca.SX],
                         cse: bool = False, native_directory: Path | None = None) -> Compiled:
        """Build from SX symbols and expressions.

        ``cse``: common subexpressions eliminated first (``casadi.cse``; the same values to
        rounding, fewer instructions where the expressions repeat terms, as the unrolled
        Newton iterations and the Runge-Kutta stages of the guidance do). With
        ``native_directory`` the function is compiled to machine code there (:func:`native`).
        """
        outs = [ca.cse(o) for o in outputs] if cse else list(outputs)
        return cls(native(ca.Function(name, list(inputs), outs), native_directory))

    def call(self, *values: float) -> tuple[float, ...]:
        """Evaluate at the inputs given as one flat list of floats; all outputs, flat.

        The inputs in order, each vector input as its elements (so ``f(x, (a, b))`` is
        ``call(x, a, b)``); the outputs likewise. The same evaluation as :meth:`first`,
        with the arguments written and the results read by ``struct`` (about 1 us a call
        instead of numpy's per-array assignment and copy).
        """
        self._pack(self._in_bytes, 0, *values)
        self._trigger()
        return self._unpack(self._out_bytes)

    def first(self, *args: float | Sequence[float] | np.ndarray) -> np.ndarray:
        """Evaluate and return the first output (a fresh 1-D array)."""
        for buf, value in zip(self._in, args, strict=True):
            buf[:] = value
        self._trigger()
        return self._out[0].copy()


def _packed(sizes: Sequence[int]) -> tuple[np.ndarray, list[np.ndarray]]:
    """One zero array of ``sum(sizes)`` and its consecutive views of the given sizes."""
    whole = np.zeros(sum(sizes))
    offsets = np.cumsum([0, *sizes])
    return whole, [whole[a:b] for a, b in zip(offsets[:-1], offsets[1:], strict=True)]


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
    chunk
        Points a call of ``function`` evaluates: 1 for a scalar function, else ``function``
        is the scalar function's map of ``chunk`` points (``Function.map``, compiled with it
        by :func:`native`), each input a row of ``chunk`` values and each output a matrix of
        ``chunk`` columns; it is mapped over ``n / chunk`` chunks, so :meth:`inputs` and
        :meth:`evaluate` take a multiple of ``chunk`` points. A map of a library's function
        costs about a quarter of a microsecond a point to call it (CasADi's runtime sets up
        each call), a map inside the library almost nothing: with ``chunk`` points a call,
        that cost is paid once per chunk. The values are the same.

    Notes
    -----
    Not re-entrant (see :class:`Compiled`).
    """

    def __init__(self, function: ca.Function, shared: Sequence[int] = (), chunk: int = 1
                 ) -> None:
        self.function = function
        self.shared = tuple(shared)
        self.chunk = int(chunk)
        if self.chunk != 1 and self.shared:
            raise ValueError("Vectorized: chunk with shared inputs")
        self._maps: dict[int, Compiled] = {}
        self._views: dict[int, np.ndarray] = {}  # :meth:`inputs`

    @classmethod
    def from_expressions(cls, name: str, inputs: Sequence[ca.SX], outputs: Sequence[ca.SX],
                         shared: Sequence[int] = (), native_directory: Path | None = None,
                         native_key: str | None = None) -> Vectorized:
        """Build from SX symbols and expressions, common subexpressions eliminated.

        ``casadi.cse`` merges the repeated subexpressions (an expression graph with unrolled
        iterations recomputes each iteration's terms that do not depend on the iterate: a
        third fewer instructions for the slow control's Eq. 21); the values are the same.
        With ``native_directory`` the function is compiled to machine code there
        (:func:`native`, its library named by ``native_key`` when given).
        """
        fn = ca.Function(name, list(inputs), [ca.cse(o) for o in outputs])
        return cls(native(fn, native_directory, native_key), shared)

    def _mapped(self, n: int) -> Compiled:
        fn = self._maps.get(n)
        if fn is None:
            if n % self.chunk:
                raise ValueError(f"Vectorized: {n} points, not a multiple of {self.chunk}")
            fn = self._maps[n] = Compiled(self.function.map(
                f"{self.function.name()}_{n}", "serial", n // self.chunk, list(self.shared),
                []))
        return fn

    def inputs(self, n: int) -> np.ndarray:
        """The input array of the map of ``n`` points, to fill before :meth:`evaluate`.

        An array (inputs, n), a view of the map's own buffers: row i is input i at the
        points. Only for a function whose every input is a scalar (a row of ``chunk``) and
        none ``shared``.
        """
        view = self._views.get(n)
        if view is None:
            if self.shared:
                raise ValueError("inputs(): not with shared inputs")
            view = self._views[n] = self._mapped(n)._all_in.reshape((self.function.n_in(), n))
        return view

    def evaluate(self, n: int) -> np.ndarray:
        """Evaluate the map of ``n`` points at its :meth:`inputs`: the outputs (rows, n).

        The same values as :meth:`__call__` at those inputs, without its per-input copies: a
        fresh array, the outputs' elements as rows, the points as columns.
        """
        fn = self._mapped(n)
        fn._trigger()
        return fn._all_out.reshape((n, -1)).T.copy()

    def __call__(self, *args: float | np.ndarray) -> np.ndarray:
        """Outputs at the broadcast points: an array (rows of the outputs, *points' shape).

        With ``chunk`` over 1 the points are padded to a multiple of it (with the first
        point's inputs, its outputs discarded).
        """
        if self.chunk != 1:
            shape = np.broadcast_shapes(*(np.shape(a) for a in args))
            n = int(np.prod(shape))
            size = max(-(-n // self.chunk) * self.chunk, self.chunk)
            x = self.inputs(size)
            for row, a in zip(x, args, strict=True):
                row[:n] = np.broadcast_to(np.asarray(a, float), shape).ravel()
                row[n:] = row[0] if n else 0.0
            return self.evaluate(size)[:, :n].reshape((-1, *shape))
        first = args[0]
        if (not self.shared and isinstance(first, np.ndarray) and first.ndim == 1 and first.size
                and all(isinstance(a, np.ndarray) and a.shape == first.shape for a in args)):
            # the points already flat (the slow control's grids): the buffers take them as
            # they are
            n = first.size
            return self._mapped(n).first(*args).reshape((n, -1)).T
        varying = [np.asarray(a, float) for i, a in enumerate(args) if i not in self.shared]
        shape = np.broadcast_shapes(*(a.shape for a in varying))
        n = max(int(np.prod(shape)), 1)
        fn = self._mapped(n)
        flat = [float(a) if i in self.shared else np.broadcast_to(np.asarray(a, float), shape)
                .ravel() for i, a in enumerate(args)]
        out = fn.first(*flat)
        return out.reshape((n, -1)).T.reshape((-1, *shape))
