"""Multipliers of a solve carried onto a refined mesh, to warm-start the next pass.

After a mesh pass the next one solves the same problem on a finer mesh from the previous
solution's states and controls (the primal). IPOPT then starts its duals afresh (a
least-squares estimate and bound multipliers of 1) with its barrier parameter at its
default start, and spends about as many iterations as on the first mesh re-discovering
which limits hold where. Carried over as well, the multipliers let IPOPT start from a
primal-dual point near the new optimum (IPOPT's warm-start options, the point and the
multipliers pushed off their bounds by 1e-9 only: :func:`ssto_cli.ocp.solve_nlp`).

The multipliers of a collocation NLP approximate continuous quantities (Betts, *Practical
Methods for Optimal Control and Estimation Using Nonlinear Programming*, 2nd ed., SIAM 2010,
section 4.11, the costate estimates of a direct transcription):

- the multiplier of a segment's Simpson (or trapezoid) defect approximates the costate over
  the segment, independently of the segment's length;
- the multiplier of a path constraint at a collocation point, of a variable's bound at a
  point, and of the separated Hermite-Simpson form's interpolation condition approximate a
  continuous multiplier times the point's quadrature weight, which is proportional to the
  length of the segment(s) the point belongs to.

So each is carried as a density: divided by its point's weight (1 for the defects), linearly
interpolated in normalized time onto the new points, and multiplied by their weights. Nodes
and midpoints are carried as separate series (their Simpson weights differ by a constant
factor), and a boundary row, a phase duration and a variable fixed at a phase's end (its
multiplier is a costate value, not a density) keep their values.
"""

from __future__ import annotations

import numpy as np

from ssto_cli.ocp.nlp import TranscribedProblem

__all__ = ["carried_multipliers"]


def _node_weights(mesh: np.ndarray) -> np.ndarray:
    h = np.diff(mesh)
    w = np.zeros(len(mesh))
    w[:-1] += 0.5 * h
    w[1:] += 0.5 * h
    return w


def _split_points(points: np.ndarray, mesh: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Indices of the points that are nodes and of those that are segment midpoints."""
    k = np.searchsorted(mesh, points)
    k = np.clip(k, 0, len(mesh) - 1)
    is_node = np.isclose(mesh[k], points, rtol=0.0, atol=1e-12)
    return np.flatnonzero(is_node), np.flatnonzero(~is_node)


def _carry(
    values: np.ndarray, old_at: np.ndarray, old_w: np.ndarray, new_at: np.ndarray,
    new_w: np.ndarray,
) -> np.ndarray:
    if len(old_at) == 0 or len(new_at) == 0:
        return np.zeros(len(new_at))
    if len(old_at) == 1:
        return np.full(len(new_at), values[0] / old_w[0]) * new_w
    return np.interp(new_at, old_at, values / old_w) * new_w


def _carry_points(
    values: np.ndarray, old_points: np.ndarray, old_mesh: np.ndarray, new_points: np.ndarray,
    new_mesh: np.ndarray,
) -> np.ndarray:
    """Point-weighted multipliers (bounds, path rows) from old points onto new ones."""
    out = np.zeros(len(new_points))
    on, om = _split_points(old_points, old_mesh)
    nn, nm = _split_points(new_points, new_mesh)
    wn_old, wn_new = _node_weights(old_mesh), _node_weights(new_mesh)
    out[nn] = _carry(
        values[on], old_points[on], wn_old[np.searchsorted(old_mesh, old_points[on])],
        new_points[nn], wn_new[np.searchsorted(new_mesh, new_points[nn])],
    )
    h_old, h_new = np.diff(old_mesh), np.diff(new_mesh)
    out[nm] = _carry(
        values[om], old_points[om], h_old[np.searchsorted(old_mesh, old_points[om]) - 1],
        new_points[nm], h_new[np.searchsorted(new_mesh, new_points[nm]) - 1],
    )
    return out


def carried_multipliers(
    old: TranscribedProblem, lam_g: np.ndarray, lam_x: np.ndarray, new: TranscribedProblem
) -> tuple[np.ndarray, np.ndarray] | None:
    """The multipliers ``(lam_g, lam_x)`` of a solve on ``old`` carried onto ``new``.

    ``old`` and ``new`` are the same problem and transcription on two meshes. Returns None
    when their constraint layouts do not correspond (a different problem).
    """
    if old.problem is not new.problem or type(old.transcription) is not type(new.transcription):
        return None
    if len(old.blocks) != len(new.blocks) or any(
        (a.kind, a.name, a.phase) != (b.kind, b.name, b.phase)
        for a, b in zip(old.blocks, new.blocks, strict=True)
    ):
        return None
    tr = old.transcription
    g = np.zeros(len(new.lbg))
    for a, b in zip(old.blocks, new.blocks, strict=True):
        va = lam_g[a.start : a.stop]
        if a.kind == "boundary":
            if a.stop - a.start != b.stop - b.start:
                return None
            g[b.start : b.stop] = va
            continue
        mo, mn = old.meshes[a.phase], new.meshes[b.phase]
        if a.kind == "defect":
            # columns: one per segment (at its start), then, separated, one per midpoint
            so, sn = len(mo) - 1, len(mn) - 1
            mid_o, mid_n = 0.5 * (mo[:-1] + mo[1:]), 0.5 * (mn[:-1] + mn[1:])
            out = _carry(va[:so], mid_o, np.ones(so), mid_n, np.ones(sn))
            if len(va) == 2 * so:  # the interpolation conditions: weighted by h
                out = np.concatenate(
                    [out, _carry(va[so:], mid_o, np.diff(mo), mid_n, np.diff(mn))]
                )
            if len(out) != b.stop - b.start:
                return None
            g[b.start : b.stop] = out
        else:  # path rows at collocation points
            g[b.start : b.stop] = _carry_points(va, a.tau, mo, b.tau, mn)
    x = np.zeros(len(new.lbz))
    for p, (lo, ln) in enumerate(zip(old.layouts, new.layouts, strict=True)):
        mo, mn = old.meshes[p], new.meshes[p]
        for sl_o, sl_n, rows, points_o, points_n in (
            (lo.x, ln.x, lo.nx, tr.state_tau(mo), tr.state_tau(mn)),
            (lo.u, ln.u, lo.nu, tr.control_tau(mo), tr.control_tau(mn)),
        ):
            vo = lam_x[sl_o].reshape(rows, -1, order="F")
            vn = np.vstack([_carry_points(row, points_o, mo, points_n, mn) for row in vo])
            lbn = new.lbz[sl_n].reshape(rows, -1, order="F")
            ubn = new.ubz[sl_n].reshape(rows, -1, order="F")
            for end in (0, -1):  # a value fixed at an end: its multiplier is a costate value
                fixed = lbn[:, end] == ubn[:, end]
                vn[fixed, end] = vo[fixed, end]
            x[sl_n] = vn.ravel(order="F")
        x[ln.t] = lam_x[lo.t]
    return g, x
