"""The Hessian of the Lagrangian and the constraints' Jacobian assembled from per-point ones.

For a transcription whose constraints and objective are *linear* in the outputs P_j of the
point functions F(y_j) (y_j the state and control at collocation point j), with coefficients
that depend on the phase durations alone -- the separated Hermite-Simpson form and the
trapezoid -- the Lagrangian is

    L(z) = Phi(z, P(z)),    Phi(z, P) = sigma f(z, P) + lambda' g(z, P),   linear in P,

and, with c = dPhi/dP (a function of z through the durations only, linearly),

    d2L/dz2 = d2Phi/dz2 |_P  +  JP' (d2Phi/dP dz)  +  (d2Phi/dP dz)' JP
              +  sum_j  Y_j' [ d2/dy2 (c_j' F)(y_j) ] Y_j,

JP = dP/dz (block diagonal by points), Y_j = dy_j/dz (a scaled selection). The first three
terms involve no point function beyond its values and first derivatives; the last is one small
dense Hessian per point, computed by a mapped SX function of (y, c_j). CasADi's own exact
Hessian differentiates the whole MX graph, point calls included, which for the ascent's
spline look-ups is several times dearer. The assembled matrix is the exact Hessian (no
approximation); the test suite compares it with CasADi's at random points.

:func:`assembled_hessian` returns a ``casadi.Callback`` for ``nlpsol``'s ``hess_lag`` option,
or None when the transcription is not linear in its points; :func:`assembled_jacobian` one for
``jac_g`` (the constraints and dg/dz = dG/dz |_P + dG/dP JP, the same linearity). Both
evaluate each point's derivatives once per iterate (the Hessian reusing the Jacobian's point
values and Jacobians at the same z) through CasADi's buffers, and can be given the per-point
functions compiled to machine code (``compiler``, :func:`point_functions`). CasADi's own
Jacobian and Hessian of the MX graph evaluate the point derivatives in every direction of a
colouring of the whole matrix, most of them zero at a given point.
"""

from __future__ import annotations

import hashlib
import types
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

__all__ = ["assembled_hessian", "assembled_jacobian", "derivatives_key", "point_functions"]


@dataclass
class _Record:
    fn: ca.Function
    n: int
    sym: Any  # MX (n_out, n): the point outputs, stacked f; g; L
    x: Any
    u: Any


def _sparsity_triplets(sp: ca.Sparsity) -> tuple[np.ndarray, np.ndarray]:
    rows, cols = sp.get_triplet()
    return np.asarray(rows, dtype=np.int64), np.asarray(cols, dtype=np.int64)


Compiler = Callable[..., ca.Function]

_POINT_FUNCTIONS: dict[tuple[int, int], tuple[Any, ...]] = {}
"""Per-point functions by (point function, compiler): a phase's are the same on every mesh."""
_KEPT = 32
"""Most entries of :data:`_POINT_FUNCTIONS`."""


def point_functions(fn: ca.Function, compiler: Compiler | None = None
                    ) -> tuple[ca.Function, ca.Function]:
    """(jacobian, hessian) of the point function ``fn(x, u) -> (f, g, L)`` at one point.

    At a point y = (x, u): ``jacobian(y)`` gives the outputs stacked and their dense
    Jacobian in y; ``hessian(y, w)`` the dense Hessian in y of w' (outputs). Built once per
    point function (and passed once through ``compiler``), then kept. A ``compiler`` with a
    ``load(name, key)`` method (``ssto_cli.numerics.compiled.NativeCompiler``) is asked
    first for the two by a key, :func:`derivatives_key` of ``fn``, and given that key with
    the functions it compiles: a process that finds them builds neither their expressions
    nor their serialized forms (about 0.35 s of CPU a phase, docs/benchmarks.md).
    """
    key = (id(fn), id(compiler))
    hit = _POINT_FUNCTIONS.get(key)
    if hit is not None and hit[0] is fn and hit[1] is compiler:
        return hit[2], hit[3]
    load = getattr(compiler, "load", None)
    digest = derivatives_key(fn) if load is not None else None
    jacobian = hessian = None
    if load is not None and digest is not None:
        jacobian, hessian = (load(f"{fn.name()}_{k}", digest) for k in ("pj", "ph"))
    if jacobian is None or hessian is None:
        jacobian, hessian = _derivatives(fn)
        if compiler is not None:
            options = {} if digest is None else {"key": digest}
            jacobian, hessian = compiler(jacobian, **options), compiler(hessian, **options)
    if len(_POINT_FUNCTIONS) >= _KEPT:  # a sweep's cases: the oldest phases' go first
        del _POINT_FUNCTIONS[next(iter(_POINT_FUNCTIONS))]
    _POINT_FUNCTIONS[key] = (fn, compiler, jacobian, hessian)
    return jacobian, hessian


def _derivatives(fn: ca.Function) -> tuple[ca.Function, ca.Function]:
    """The (jacobian, hessian) of :func:`point_functions`, built from ``fn``'s SX."""
    nx, nu = fn.size1_in(0), fn.size1_in(1)
    y = ca.SX.sym("y", nx + nu)
    outs = fn(y[:nx], y[nx:])
    stacked = ca.vertcat(*[ca.vec(o) for o in outs])
    w = ca.SX.sym("w", stacked.numel())
    hess, _ = ca.hessian(ca.dot(w, stacked), y)
    jac = ca.jacobian(stacked, y)
    jacobian = ca.Function(f"{fn.name()}_pj", [y], [stacked, ca.densify(jac)])
    hessian = ca.Function(f"{fn.name()}_ph", [y, w], [ca.densify(hess)])
    return jacobian, hessian


def derivatives_key(fn: ca.Function) -> str | None:
    """A digest of what determines :func:`point_functions`' two functions of ``fn``.

    The SHA-256 of ``fn``'s serialized form (which determines it; a third of the size of
    its derivatives' forms and built in a sixth of their time) and of the code of
    :func:`_derivatives` that builds them from it (its bytecode, constants and names: an
    edit of it names other libraries). The CasADi version is in the library's name
    (``ssto_cli.numerics.compiled``). None when ``fn`` cannot be serialized.
    """
    try:
        form = fn.serialize()
    except RuntimeError:
        return None
    h = hashlib.sha256(b"point derivatives\0")
    _hash_code(h, _derivatives.__code__)
    h.update(form.encode())
    return h.hexdigest()


def _hash_code(h: Any, code: types.CodeType) -> None:
    """Feed ``code``'s bytecode, names and constants to ``h``, its nested code objects' too.

    (A nested code object's ``repr`` holds its address, which differs between processes.)
    """
    h.update(code.co_code + b"\0" + repr(code.co_names).encode() + b"\0")
    for const in code.co_consts:
        if isinstance(const, types.CodeType):
            _hash_code(h, const)
        else:
            h.update(repr(const).encode() + b"\0")


class _Buffered:
    """A ``casadi.Function`` called through its buffers (``Function.buffer``).

    The inputs and outputs are numpy arrays of their nonzeros (column-major), bound once:
    no ``DM`` is made per call, which for the point maps' and the Jacobians' tens of
    thousands of values cost more than the evaluation. Each call overwrites the outputs of
    the call before.
    """

    def __init__(self, fn: ca.Function) -> None:
        self.fn = fn
        self._in = [np.zeros(fn.nnz_in(i)) for i in range(fn.n_in())]
        self._out = [np.zeros(fn.nnz_out(i)) for i in range(fn.n_out())]
        self._buffer, self._trigger = fn.buffer()
        for i, a in enumerate(self._in):
            self._buffer.set_arg(i, a.data)
        for i, a in enumerate(self._out):
            self._buffer.set_res(i, a.data)

    def __call__(self, *args: Any) -> list[np.ndarray]:
        for a, v in zip(self._in, args, strict=True):
            a[:] = np.ravel(v, order="F")
        self._trigger()
        return self._out


def _array(view: Any) -> np.ndarray:
    """A buffer callback's argument or result as a numpy array (no copy)."""
    return np.frombuffer(view, dtype=float)


class _PointBlock:
    """One recorded map: its point functions' derivatives and where they land in z."""

    def __init__(self, rec: _Record, z: Any, nz: int, p_offset: int,
                 compiler: Compiler | None = None) -> None:
        fn = rec.fn
        nx, nu = fn.size1_in(0), fn.size1_in(1)
        self.n, self.ny = rec.n, nx + nu
        self.p_offset = p_offset
        self.n_out = rec.sym.shape[0]
        jacobian, hessian = point_functions(fn, compiler)
        self.jacobian = _Buffered(jacobian.map(self.n))
        self.hessian = _Buffered(hessian.map(self.n))
        # y_j = S z[idx]: each entry of y one scaled NLP variable
        yexpr = ca.vec(ca.vertcat(rec.x, rec.u))
        sel = ca.Function("sel", [z], [ca.jacobian(yexpr, z)])(np.zeros(nz))
        r, c = _sparsity_triplets(sel.sparsity())
        vals = np.asarray(sel.nonzeros(), float)
        if len(r) != yexpr.numel() or len(set(r.tolist())) != len(r):
            raise ValueError("a point's states and controls must each be one NLP variable")
        order = np.argsort(r)
        self.idx = c[order].reshape(self.n, self.ny).T  # (ny, n) z index of y[a] at point j
        self.scale = vals[order].reshape(self.n, self.ny).T

    def y_values(self, z: np.ndarray) -> np.ndarray:
        return z[self.idx] * self.scale


class _Points:
    """The point values and Jacobians of an NLP's blocks at the last z asked for.

    IPOPT asks for the constraints' Jacobian and then the Lagrangian's Hessian at the same
    iterate: the Hessian reads what the Jacobian evaluated.
    """

    def __init__(self, blocks: list[_PointBlock]) -> None:
        self.blocks = blocks
        self._z: np.ndarray | None = None
        self._at: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []

    def at(self, z: np.ndarray) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
        """(y (ny, n), values (n_out, n), Jacobian (n_out, n, ny)) of each block at ``z``."""
        if self._z is None or not np.array_equal(self._z, z):
            self._at = []
            for b in self.blocks:
                y = b.y_values(z)
                v, j = b.jacobian(y)  # nonzeros, column-major: (out, point), (out, point y)
                self._at.append((y, v.reshape(b.n, b.n_out).T,
                                 j.reshape(b.n * b.ny, b.n_out).T.reshape(b.n_out, b.n, b.ny)))
            self._z = z.copy()
        return self._at


def _point_form(tp: Any) -> tuple[list[_Record], Any, Any] | None:
    """(records, f, g) of ``tp`` with its point outputs as symbols, or None if not linear.

    Kept on ``tp``: the assembled Hessian and Jacobian of one NLP share it.
    """
    if not getattr(tp.transcription, "linear_in_points", False):
        return None
    kept = getattr(tp, "_point_form_cache", None)
    if kept is not None:
        return kept
    records: list[_Record] = []

    def evaluate(fn: ca.Function, n: int, x: Any, u: Any):
        sizes = [fn.size1_out(i) for i in range(fn.n_out())]
        sym = ca.MX.sym(f"P{len(records)}", sum(sizes), n)
        records.append(_Record(fn, n, sym, x, u))
        parts, row = [], 0
        for m in sizes:
            parts.append(sym[row : row + m, :])
            row += m
        return tuple(parts)

    f_p, g_p = tp.point_form(evaluate)
    tp._point_form_cache = (records, f_p, g_p)
    return tp._point_form_cache


def _points(tp: Any, records: list[_Record], compiler: Compiler | None) -> _Points:
    """The point evaluations of ``tp``, shared by its assembled Hessian and Jacobian."""
    kept = getattr(tp, "_points_cache", None)
    if kept is not None and kept[0] is compiler:
        return kept[1]
    blocks, off = [], 0
    for r in records:
        blocks.append(_PointBlock(r, tp.z, tp.z.numel(), off, compiler))
        off += r.sym.numel()
    tp._points_cache = (compiler, _Points(blocks))
    return tp._points_cache[1]


def assembled_hessian(tp: Any, compiler: Compiler | None = None) -> ca.Callback | None:
    """A ``hess_lag`` callback for the transcribed problem ``tp``, or None if not applicable.

    ``compiler``: see :func:`point_functions`.
    """
    form = _point_form(tp)
    return None if form is None else _AssembledHessian(tp, *form, compiler)


def assembled_jacobian(tp: Any, compiler: Compiler | None = None) -> ca.Callback | None:
    """A ``jac_g`` callback (constraints and their Jacobian) for ``tp``, or None.

    With g(z) = G(z, P(z)), G linear in the point outputs P with coefficients depending on
    the durations alone: dg/dz = dG/dz |_P + dG/dP JP, JP block diagonal by points (each
    point's dense Jacobian in its y, :func:`point_functions`). ``compiler``: see there.
    """
    form = _point_form(tp)
    return None if form is None else _AssembledJacobian(tp, *form, compiler)


class _AssembledJacobian(ca.Callback):
    def __init__(self, tp: Any, records: list[_Record], f_p: Any, g_p: Any,
                 compiler: Compiler | None = None) -> None:
        ca.Callback.__init__(self)
        z = tp.z
        nz, ng = z.numel(), g_p.numel()
        self.nz, self.ng = nz, ng
        p_all = ca.vertcat(*[ca.vec(r.sym) for r in records])
        self._aux = _Buffered(ca.Function("auxj", [z, p_all],
                                          [g_p, ca.jacobian(g_p, z), ca.jacobian(g_p, p_all)]))
        self.points = _points(tp, records, compiler)
        self.blocks = self.points.blocks
        jz_r, jz_c = _sparsity_triplets(self._aux.fn.sparsity_out(1))
        jp_r, jp_c = _sparsity_triplets(self._aux.fn.sparsity_out(2))
        rows, cols = [jz_r], [jz_c]
        self._cross = []
        for b in self.blocks:
            k = np.flatnonzero((jp_c >= b.p_offset) & (jp_c < b.p_offset + b.n_out * b.n))
            loc = jp_c[k] - b.p_offset
            i_out, j_pt = loc % b.n_out, loc // b.n_out
            self._cross.append((k, i_out, j_pt))
            rows.append(np.broadcast_to(jp_r[k], (b.ny, len(k))).ravel())
            cols.append(b.idx[:, j_pt].ravel())
        r_all, c_all = np.concatenate(rows), np.concatenate(cols)
        key = c_all * ng + r_all  # column-major order, as CasADi keeps nonzeros
        uniq, self._scatter = np.unique(key, return_inverse=True)
        self._sp = ca.Sparsity.triplet(ng, nz, (uniq % ng).tolist(), (uniq // ng).tolist())
        self._nnz = len(uniq)
        self.construct("assembled_jac_g", {})

    def get_n_in(self):
        return 2

    def get_n_out(self):
        return 2

    def get_name_in(self, i):
        return ("x", "p")[i]

    def get_name_out(self, i):
        return ("g", "jac_g_x")[i]

    def get_sparsity_in(self, i):
        return (ca.Sparsity.dense(self.nz, 1), ca.Sparsity.dense(0, 1))[i]

    def get_sparsity_out(self, i):
        return (ca.Sparsity.dense(self.ng, 1), self._sp)[i]

    def has_eval_buffer(self):
        return True

    def eval_buffer(self, arg, res):
        z = _array(arg[0])
        at = self.points.at(z)
        p_all = np.concatenate([v.ravel(order="F") for _, v, _ in at])
        g, jz, jpv = self._aux(z, p_all)
        vals = [jz]
        for b, (_, _, jac), (k, i_out, j_pt) in zip(self.blocks, at, self._cross, strict=True):
            # jac (out, point, y); dG/dP_(i,j) times dP_(i,j)/dz_a = jac[i, j, a] scale_a
            vals.append(((jac[i_out, j_pt, :].T * b.scale[:, j_pt]) * jpv[k][None, :]).ravel())
        if res[0] is not None:
            _array(res[0])[:] = g
        if res[1] is not None:
            _array(res[1])[:] = np.bincount(self._scatter, weights=np.concatenate(vals),
                                            minlength=self._nnz)
        return 0


class _AssembledHessian(ca.Callback):
    def __init__(self, tp: Any, records: list[_Record], f_p: Any, g_p: Any,
                 compiler: Compiler | None = None) -> None:
        ca.Callback.__init__(self)
        z = tp.z
        nz, ng = z.numel(), g_p.numel()
        self.nz, self.ng = nz, ng
        p_all = ca.vertcat(*[ca.vec(r.sym) for r in records])
        sigma = ca.MX.sym("sigma")
        lam = ca.MX.sym("lam", ng)
        phi = sigma * f_p + ca.dot(lam, g_p)
        h_zz, _ = ca.hessian(phi, z)
        c = ca.gradient(phi, p_all)
        h_pz = ca.jacobian(c, z)
        self._aux = _Buffered(ca.Function("aux", [z, p_all, sigma, lam], [h_zz, c, h_pz]))
        self.points = _points(tp, records, compiler)
        self.blocks = self.points.blocks
        # static triplets of every contribution, then the triu pattern and the scatter map
        self._hzz_rc = _sparsity_triplets(self._aux.fn.sparsity_out(0))
        self._hpz_rc = _sparsity_triplets(self._aux.fn.sparsity_out(2))
        rows, cols = [self._hzz_rc[0]], [self._hzz_rc[1]]
        for b in self.blocks:
            ia = np.repeat(b.idx[:, None, :], b.ny, axis=1)  # (ny, ny, n): row a
            ib = np.repeat(b.idx[None, :, :], b.ny, axis=0)  # column b
            rows.append(ia.ravel())
            cols.append(ib.ravel())
        pr, pc = self._hpz_rc
        self._cross = []
        for b in self.blocks:
            mine = (pr >= b.p_offset) & (pr < b.p_offset + b.n_out * b.n)
            k = np.flatnonzero(mine)
            loc = pr[k] - b.p_offset
            i_out, j_pt = loc % b.n_out, loc // b.n_out
            zb = b.idx[:, j_pt]  # (ny, len(k))
            self._cross.append((k, i_out, j_pt))
            rows += [zb.ravel(), np.broadcast_to(pc[k], zb.shape).ravel()]
            cols += [np.broadcast_to(pc[k], zb.shape).ravel(), zb.ravel()]
        r_all, c_all = np.concatenate(rows), np.concatenate(cols)
        # every contribution is given in full (both triangles); IPOPT reads the upper one
        self._upper = r_all <= c_all
        key = c_all[self._upper] * nz + r_all[self._upper]  # column-major order
        uniq, self._scatter = np.unique(key, return_inverse=True)
        self._sp = ca.Sparsity.triplet(nz, nz, (uniq % nz).tolist(), (uniq // nz).tolist())
        # CasADi orders nonzeros column-major, which is the order of ``uniq``
        self._nnz = len(uniq)
        self.construct("assembled_hess_lag", {})

    def get_n_in(self):
        return 4

    def get_n_out(self):
        return 1

    def get_name_in(self, i):
        return ("x", "p", "lam_f", "lam_g")[i]

    def get_name_out(self, i):
        return "hess_gamma_x_x"

    def get_sparsity_in(self, i):
        return (
            ca.Sparsity.dense(self.nz, 1),
            ca.Sparsity.dense(0, 1),
            ca.Sparsity.dense(1, 1),
            ca.Sparsity.dense(self.ng, 1),
        )[i]

    def get_sparsity_out(self, i):
        return self._sp

    def has_eval_buffer(self):
        return True

    def eval_buffer(self, arg, res):
        z = _array(arg[0])
        at = self.points.at(z)  # (y, values, Jacobian (out, point, y)) of each block
        p_all = np.concatenate([v.ravel(order="F") for _, v, _ in at])
        h_zz, c, hpz = self._aux(z, p_all, _array(arg[2]), _array(arg[3]))
        vals = [h_zz.copy()]
        jacs = [jac for _, _, jac in at]
        for b, (y, _, _) in zip(self.blocks, at, strict=True):
            w = c[b.p_offset : b.p_offset + b.n_out * b.n].reshape(b.n, b.n_out).T
            # nonzeros column-major: (a, point b) -> (a, point, b)
            hess = b.hessian(y, w)[0].reshape(b.n * b.ny, b.ny).T.reshape(b.ny, b.n, b.ny)
            scaled = hess.transpose(0, 2, 1) * (b.scale[:, None, :] * b.scale[None, :, :])
            vals.append(scaled.ravel())
        for b, jac, (k, i_out, j_pt) in zip(self.blocks, jacs, self._cross, strict=True):
            # d2Phi/dP dz (row P_(i,j), column t) times dP_(i,j)/dz_b = jac[i, j, b] scale_b
            v = (jac[i_out, j_pt, :].T * b.scale[:, j_pt]) * hpz[k][None, :]  # (ny, len(k))
            vals += [v.ravel(), v.ravel()]
        val = np.concatenate(vals)[self._upper]
        if res[0] is not None:
            _array(res[0])[:] = np.bincount(self._scatter, weights=val, minlength=self._nnz)
        return 0
