"""The compiled functions of a model the guidance loop evaluates, built once per process.

A flight evaluates a handful of CasADi functions of two models: the guidance's own (the
nominal one, the same in every flight of a case) and the flown one. Building such a function
(the model's expressions in SX, common subexpressions, a ``casadi.Function``) takes
milliseconds to tens of milliseconds; evaluating it by CasADi's virtual machine takes several
times longer than the same function in machine code (:func:`ssto_cli.numerics.compiled.native`).
:class:`ModelFunctions` therefore keeps each built function for the life of the process:

* for a model without run parameters (the guidance's, or a flown model that is a plain
  one), per model object;
* for a campaign run's flown model (:func:`ssto_cli.model.dispersion.perturbed_model`), per
  the model it was drawn from and the perturbed parts: the run's numbers (factors, the
  atmosphere profiles' B-spline coefficients) are the function's last input
  (:class:`ssto_cli.model.dispersion.FlownParameters`), bound per run, so that one function,
  compiled once to machine code and kept on disk, serves every run of a campaign; its values
  are the run's model's (the same operations in the same order).

Across processes a model without run parameters finds its functions' libraries
(:func:`ssto_cli.numerics.compiled.load_native`) by :func:`library_key`, a digest of what they
are built from: the code that builds them, the versions of what it runs on and the model's
data. A process that finds a library neither builds the function's expressions nor
serializes them (about 2 s of every ``ssto guide``, docs/benchmarks.md).
"""

from __future__ import annotations

import hashlib
import pickle
import platform
from collections.abc import Callable, Sequence
from functools import cache
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np

from ssto_cli.model.dispersion import flown_parameters
from ssto_cli.model.dynamics import AscentModel
from ssto_cli.numerics.compiled import Compiled, load_native, native
from ssto_cli.numerics.spline import local_forms
from ssto_cli.results.record import package_digest

__all__ = ["ModelFunctions", "code_digest", "library_key", "model_digest"]

KEY_FORMAT = "guidance-function-1"
"""Version of :func:`library_key`'s layout (part of the key)."""

SOURCES: tuple[str, ...] = ("guidance", "model", "numerics")
"""The subpackages whose code builds the functions: the builders, the model's expressions
and the splines' SX forms (their sources and data files are hashed, :func:`code_digest`)."""

_BUILT: dict[tuple[Any, ...], tuple[Any, ca.Function]] = {}
"""(what the function depends on, its name) -> (an object kept alive with it, the function)."""
_BUILT_MAX = 256

Builder = Callable[[AscentModel], tuple[Sequence[ca.SX], Sequence[ca.SX]]]
"""Inputs and outputs of a function, from the model to write its expressions with."""


class ModelFunctions:
    """Compiled functions of one model, each built once per process.

    Parameters
    ----------
    model
        The model.
    native_directory
        Where the functions are compiled to machine code (None: CasADi's virtual machine).
    """

    def __init__(self, model: AscentModel, native_directory: Path | None = None) -> None:
        self.model = model
        self.native_directory = native_directory
        self.parameters = flown_parameters(model)
        self._p: ca.SX | None = None
        if self.parameters is not None:
            self._p = ca.SX.sym("p", len(self.parameters.values))
            # the ids stay the objects' own while the objects are kept (in _BUILT)
            self._key: tuple[Any, ...] = ("flown", self.parameters.key, native_directory)
            self._keep: Any = self.parameters.base
        else:
            self._key, self._keep = ("model", id(model), native_directory), model
        self._symbolic: AscentModel | None = None
        self._model_digest: str | None | bool = False  # False: not computed yet

    def _expression_model(self) -> AscentModel:
        if self._symbolic is None:
            self._symbolic = (self.model if self.parameters is None or self._p is None
                              else self.parameters.symbolic(self._p))
        return self._symbolic

    def function(self, name: str, build: Builder, cse: bool = False,
                 derivatives: bool = False) -> Compiled:
        """The function ``name`` of the model, built by ``build`` the first time.

        ``cse``: common subexpressions eliminated (:meth:`Compiled.from_expressions`).
        The model's splines are written in their SX form (cell polynomials,
        :func:`ssto_cli.numerics.spline.local_forms`; a flown model's parametric profiles
        stay ``bspline`` nodes), their cells found by arithmetic on the uniform grid unless
        ``derivatives``: ``build`` differentiates the expressions (CasADi cannot
        differentiate that look-up; it can its default scan of the grid, the same cell).
        """
        key = (*self._key, name)
        hit = _BUILT.get(key)
        if hit is None:
            library = self._library_key(name, build, cse, derivatives)
            fn = (None if library is None
                  else load_native(name, library, self.native_directory))
            if fn is None:
                with local_forms(exact_lookup=not derivatives):
                    inputs, outputs = build(self._expression_model())
                if self._p is not None:
                    inputs = [*inputs, self._p]
                fn = _function(name, list(inputs), list(outputs), cse, self.native_directory,
                               library)
            if len(_BUILT) >= _BUILT_MAX:
                _BUILT.clear()
            hit = _BUILT[key] = (self._keep, fn)
        return Compiled(hit[1], None if self.parameters is None else self.parameters.values)

    def _library_key(self, name: str, build: Builder, cse: bool, derivatives: bool
                     ) -> str | None:
        """:func:`library_key` of the function, or None where it is named as built.

        None without a directory to compile into, for a campaign run's flown model (its
        function is built once per process and named by its serialized form) and when the
        model or the builder cannot be digested.
        """
        if self.native_directory is None or self.parameters is not None:
            return None
        if self._model_digest is False:
            self._model_digest = model_digest(self.model)
        digest = self._model_digest
        if not isinstance(digest, str):
            return None
        return library_key(name, build, cse, derivatives, digest)


def _function(name: str, inputs: list[ca.SX], outputs: list[ca.SX], cse: bool,
              directory: Path | None, key: str | None = None) -> ca.Function:
    """The function of ``outputs``, their common subexpressions eliminated if ``cse``, native.

    With ``key`` (:func:`library_key`) its library is named by the key. Without one,
    eliminating the common subexpressions (``casadi.cse``) costs several times what
    serializing the function does (0.08-0.7 s a function of the guidance, 2.7 s for a
    flight's functions, docs/benchmarks.md), and its result is fixed by the expressions it is
    given: a function with ``cse`` is therefore looked up by the digest of the serialized form
    of the function as built (:func:`ssto_cli.numerics.compiled.load_native`), and the
    elimination done only when its library has to be compiled (or there is no directory to
    compile into). The library is the same function's either way: the values do not change.
    """
    if key is not None:
        return native(ca.Function(name, inputs, [ca.cse(o) for o in outputs] if cse
                                  else outputs), directory, key)
    if not cse:
        return native(ca.Function(name, inputs, outputs), directory)
    built = ca.Function(name, inputs, outputs)
    key = "cse:" + hashlib.sha256(built.serialize().encode()).hexdigest()
    found = load_native(name, key, directory)
    if found is not None:
        return found
    return native(ca.Function(name, inputs, [ca.cse(o) for o in outputs]), directory, key)


@cache
def code_digest(root: Path | None = None) -> str:
    """Hex SHA-256 of the code that builds the functions and what it runs on.

    The sources and data files of :data:`SOURCES` (``root``: another copy of the package,
    :func:`ssto_cli.results.record.package_digest`), :data:`KEY_FORMAT` and the versions of
    Python, numpy, scipy (the step's Runge-Kutta tableau is ``scipy.integrate.RK45``'s) and
    CasADi (which also names the library, with the compiler and its flags).
    """
    import scipy  # the package alone (its version); not scipy.integrate

    h = hashlib.sha256()
    for part in (KEY_FORMAT, platform.python_version(), np.__version__, scipy.__version__,
                 ca.__version__, package_digest(SOURCES, root)):
        h.update(part.encode() + b"\0")
    return h.hexdigest()


def model_digest(model: AscentModel) -> str | None:
    """Hex SHA-256 of the model's data, or None when it cannot be pickled.

    The pickled model: the vehicle (the aerodynamic and engine decks as their fitted splines'
    knots and coefficients, the rocket, the reference area, the masses), the atmosphere's
    splines and the constants (mu, R_E, g0, K); the caches of compiled solvers are not part of
    a pickle, so the digest does not depend on what was evaluated before. The case enters
    only through these: its vehicle (a file or inline) and the constants of its model.
    """
    try:
        data = pickle.dumps(model, protocol=4)
    except (pickle.PicklingError, TypeError, AttributeError):
        return None
    return hashlib.sha256(data).hexdigest()


@cache
def _file_digest(path: str) -> str:
    try:
        return hashlib.sha256(Path(path).read_bytes()).hexdigest()
    except OSError:
        return "unread:" + path


def _builder_digest(build: Builder) -> str | None:
    """What names a builder: its module, qualified name and file, and its closure's values.

    The file's content enters (a builder outside :data:`SOURCES`, such as a test's), and each
    value the builder closes over (the engine mode); None when one of those is not a number
    or a string, so that its function is named as built.
    """
    code = getattr(build, "__code__", None)
    if code is None:
        return None
    cells = []
    for cell in getattr(build, "__closure__", None) or ():
        value = cell.cell_contents
        if type(value) not in (int, float, bool, str):
            return None
        cells.append(f"{type(value).__name__}:{value!r}")
    return "\0".join([build.__module__, build.__qualname__, _file_digest(code.co_filename),
                      *cells])


def library_key(name: str, build: Builder, cse: bool, derivatives: bool, model: str
                ) -> str | None:
    """The key a function's library is found by: what the function is built from.

    The function's name, ``cse`` and ``derivatives`` (:meth:`ModelFunctions.function`), the
    builder (:func:`_builder_digest`), the code (:func:`code_digest`) and the model's data
    (``model``, :func:`model_digest`). None when the builder cannot be named.
    """
    builder = _builder_digest(build)
    if builder is None:
        return None
    h = hashlib.sha256(code_digest().encode())
    for part in (name, str(bool(cse)), str(bool(derivatives)), builder, model):
        h.update(b"\0" + part.encode())
    return f"{KEY_FORMAT}:{h.hexdigest()}"
