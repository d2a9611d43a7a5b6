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
"""

from __future__ import annotations

import hashlib
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import casadi as ca

from ssto_cli.model.dispersion import flown_parameters
from ssto_cli.model.dynamics import AscentModel
from ssto_cli.numerics.compiled import Compiled, load_native, native
from ssto_cli.numerics.spline import local_forms

__all__ = ["ModelFunctions"]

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
            with local_forms(exact_lookup=not derivatives):
                inputs, outputs = build(self._expression_model())
            if self._p is not None:
                inputs = [*inputs, self._p]
            fn = _function(name, list(inputs), list(outputs), cse, self.native_directory)
            if len(_BUILT) >= _BUILT_MAX:
                _BUILT.clear()
            hit = _BUILT[key] = (self._keep, fn)
        return Compiled(hit[1], None if self.parameters is None else self.parameters.values)


def _function(name: str, inputs: list[ca.SX], outputs: list[ca.SX], cse: bool,
              directory: Path | None) -> ca.Function:
    """The function of ``outputs``, their common subexpressions eliminated if ``cse``, native.

    Eliminating the common subexpressions (``casadi.cse``) costs several times what
    serializing the function does (0.08-0.7 s a function of the guidance, 2.7 s for a
    flight's functions, docs/benchmarks.md), and its result is fixed by the expressions it is
    given: a function with ``cse`` is therefore looked up by the digest of the serialized form
    of the function as built (:func:`ssto_cli.numerics.compiled.load_native`), and the
    elimination done only when its library has to be compiled (or there is no directory to
    compile into). The library is the same function's either way: the values do not change.
    """
    if not cse:
        return native(ca.Function(name, inputs, outputs), directory)
    built = ca.Function(name, inputs, outputs)
    key = "cse:" + hashlib.sha256(built.serialize().encode()).hexdigest()
    found = load_native(name, key, directory)
    if found is not None:
        return found
    return native(ca.Function(name, inputs, [ca.cse(o) for o in outputs]), directory, key)

