"""The paper's comparison figures (Figs. 2-6) from a set of results, for ``ssto compare --plot``.

Each figure is drawn only from results that support it; :func:`comparison_figures` returns
the figures written and, for each one skipped, why:

========  =====================================  ============================================
file      like the paper's                       needs
========  =====================================  ============================================
fig2      Fig. 2: altitude against speed      any result with altitude and speed
          with the q and Q corridor
fig3      Fig. 3: reduced against full order     a reduce and an optimize result
fig4      Fig. 4: dynamic-pressure response      a guide result (q against time, with the
          against time                           slow solution's q where it carries it)
fig5      Fig. 5: slow-manifold tracking         a guide result with ``slow_altitude``
fig6      Fig. 6: constraints along the ascent,  any result with a constraint array and a
          each over its limit, against Mach      limit
========  =====================================  ============================================

Units on the axes are the paper's (1000 ft, 1000 ft/s, lbf/ft^2), as in
:mod:`ssto_cli.report.plots`, whose altitude-speed figure is reused for Fig. 2.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ssto_cli.model import constants
from ssto_cli.report.plots import _pyplot, _save, plot_altitude_speed

if TYPE_CHECKING:
    from ssto_cli.batch.compare import ComparedRun

__all__ = [
    "FIGURES", "comparison_figures", "plot_dynamic_pressure_response",
    "plot_slow_manifold_tracking",
]

FIGURES: dict[str, str] = {
    "fig2_altitude_speed": "altitude against speed with the q/Q corridor (Fig. 2)",
    "fig3_reduced_full": "reduced against full order (Fig. 3)",
    "fig4_dynamic_pressure": "dynamic-pressure response against time (Fig. 4)",
    "fig5_slow_manifold": "slow-manifold tracking: altitude and slow altitude (Fig. 5)",
    "fig6_constraints": "constraints over their limits against Mach (Fig. 6)",
}
"""File stem -> what the figure shows."""

_KFT = 1000.0 * constants.FT


def _has(run: ComparedRun, *names: str) -> bool:
    arrays = [run.array(n) for n in names]
    return all(a is not None and a.size for a in arrays)


def _fig3(path: Path, reduced: Sequence[ComparedRun], full: ComparedRun) -> Path:
    """Altitude against speed of reduced and full order, and their difference at equal speed.

    The difference is taken over the full-order ascent up to its largest speed (before the
    climb-out) and up to the final Mach number.
    """
    plt = _pyplot()
    fig, (ax, dx) = plt.subplots(2, 1, figsize=(8, 7.5), sharex=True,
                                 gridspec_kw={"height_ratios": [3, 1.4]})
    f = full.arrays
    final_mach = full.facts.final_mach if np.isfinite(full.facts.final_mach) else 21.0
    i_top = int(np.argmax(f["speed"]))
    v_f, h_f, m_f = f["speed"][: i_top + 1], f["altitude"][: i_top + 1], f["mach"][: i_top + 1]
    v_end = float(np.interp(final_mach, m_f, v_f)) if m_f[-1] >= final_mach else float(v_f[-1])
    ax.plot(f["speed"] / _KFT, f["altitude"] / _KFT, lw=1.8, label=f"full order ({full.label})")
    for run in reduced:
        r = run.arrays
        ax.plot(r["speed"] / _KFT, r["altitude"] / _KFT, lw=1.4, ls="--",
                label=f"reduced order ({run.label})")
        v = np.linspace(float(max(v_f[0], r["speed"][0])), v_end, 300)
        dh = np.interp(v, r["speed"], r["altitude"]) - np.interp(v, v_f, h_f)
        dx.plot(v / _KFT, dh / _KFT, lw=1.3, label=run.label)
    ax.set_ylabel("altitude (1000 ft)")
    ax.set_title("Reduced- against full-order ascent (cf. Fig. 3)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    dx.axhline(0.0, color="k", lw=0.6)
    dx.set_ylabel("reduced - full\n(1000 ft)")
    dx.set_xlabel("speed (1000 ft/s)")
    dx.grid(alpha=0.3)
    return _save(plt, fig, path)


FIG4_WINDOW_S = 150.0
"""Time span of Fig. 4's upper panel: the response to the initial error, as in the paper."""


def plot_dynamic_pressure_response(path: Path, guided: Sequence[ComparedRun]) -> Path:
    """Dynamic pressure of guided flights against time, with their slow solutions (Fig. 4).

    The upper panel shows the first :data:`FIG4_WINDOW_S` seconds (the response to the
    initial error), the lower one the whole flight; each slow solution is drawn dotted in its
    flight's colour.
    """
    plt = _pyplot()
    fig, axes = plt.subplots(2, 1, figsize=(8, 8))
    for k, ax in enumerate(axes):
        limit_drawn = False
        for run in guided:
            a = run.arrays
            t = a["time"]
            keep = t <= t[0] + FIG4_WINDOW_S if k == 0 else np.ones(t.shape, bool)
            (line,) = ax.plot(t[keep], a["dynamic_pressure"][keep] / constants.PSF, lw=1.4,
                              label=run.label)
            if "slow_dynamic_pressure" in a:
                ax.plot(t[keep], a["slow_dynamic_pressure"][keep] / constants.PSF, lw=1.0,
                        ls=":", color=line.get_color(), label=f"{run.label}: slow solution")
            lim = run.facts.limits.get("dynamic_pressure")
            if lim and not limit_drawn:
                ax.axhline(lim / constants.PSF, color="k", ls="--", lw=0.8, label="q limit")
                limit_drawn = True
        ax.set_ylabel("dynamic pressure (lbf/ft$^2$)")
        ax.grid(alpha=0.3)
    axes[0].set_title(f"Dynamic-pressure response (cf. Fig. 4): first {FIG4_WINDOW_S:g} s")
    axes[0].legend(fontsize=7)
    axes[1].set_title("the whole flight")
    axes[1].set_xlabel("time (s)")
    return _save(plt, fig, path)


def plot_slow_manifold_tracking(path: Path, guided: Sequence[ComparedRun]) -> Path:
    """Altitude and flight-path angle of guided flights beside the slow manifold (Fig. 5).

    Panels: altitude and slow-manifold altitude, their difference, and (where the flights
    carry it) the flight-path angle with the slow one.
    """
    plt = _pyplot()
    with_gamma = [r for r in guided if _has(r, "flight_path_angle", "slow_flight_path_angle")]
    n = 3 if with_gamma else 2
    fig, axes = plt.subplots(n, 1, figsize=(8, 3.4 * n), sharex=True, squeeze=False)
    ax, ex = axes[0, 0], axes[1, 0]
    for run in guided:
        a = run.arrays
        (line,) = ax.plot(a["time"], a["altitude"] / _KFT, lw=1.4, label=f"{run.label}: altitude")
        ax.plot(a["time"], a["slow_altitude"] / _KFT, lw=1.0, ls="--", color=line.get_color(),
                label=f"{run.label}: slow-manifold altitude")
        ex.plot(a["time"], (a["altitude"] - a["slow_altitude"]) / constants.FT, lw=1.2,
                color=line.get_color(), label=run.label)
    ax.set_ylabel("altitude (1000 ft)")
    ax.set_title("Slow-manifold tracking (cf. Fig. 5)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ex.axhline(0.0, color="k", lw=0.6)
    ex.set_ylabel("altitude - slow\naltitude (ft)")
    ex.grid(alpha=0.3)
    if with_gamma:
        gx = axes[2, 0]
        for run in with_gamma:
            a = run.arrays
            (line,) = gx.plot(a["time"], np.degrees(a["flight_path_angle"]), lw=1.4,
                              label=f"{run.label}: gamma")
            gx.plot(a["time"], np.degrees(a["slow_flight_path_angle"]), lw=1.0, ls="--",
                    color=line.get_color(), label=f"{run.label}: slow gamma")
        gx.set_ylabel("flight-path angle (deg)")
        gx.grid(alpha=0.3)
        gx.legend(fontsize=8)
    axes[-1, 0].set_xlabel("time (s)")
    return _save(plt, fig, path)


def _first_crossing(mach: np.ndarray, final_mach: float) -> int:
    """Samples up to and with the first reaching ``final_mach`` (all of them if never)."""
    if not np.isfinite(final_mach):
        return len(mach)
    above = np.flatnonzero(np.asarray(mach) >= final_mach)
    return int(above[0]) + 1 if above.size else len(mach)


def _fig6(path: Path, runs: Sequence[ComparedRun]) -> Path:
    from ssto_cli.batch.compare import CONSTRAINTS

    plt = _pyplot()
    fig, axes = plt.subplots(len(CONSTRAINTS), 1, figsize=(8, 9), sharex=True)
    for ax, (name, _, meaning) in zip(axes, CONSTRAINTS, strict=True):
        for run in runs:
            lim = run.facts.limits.get(name)
            if lim and _has(run, name, "mach"):
                a = run.arrays
                # up to the first crossing of the final Mach number: past it an optimum's
                # terminal climb slows down and its line would fold back over the ascent
                end = _first_crossing(a["mach"], run.facts.final_mach)
                ax.plot(a["mach"][:end], np.abs(a[name][:end]) / lim, lw=1.3, label=run.label)
        ax.axhline(1.0, color="k", ls="--", lw=0.8)
        ax.set_ylabel(f"{meaning.split()[-1]} / limit")
        ax.set_ylim(bottom=0.0)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    axes[0].set_title("Constraints along the ascent, over their limits (cf. Fig. 6)")
    axes[-1].set_xlabel("Mach number")
    return _save(plt, fig, path)


def comparison_figures(
    directory: Path, runs: Sequence[ComparedRun]
) -> tuple[dict[str, Path], dict[str, str]]:
    """Write the comparison figures the results support.

    Parameters
    ----------
    directory
        Where to write ``<stem>.png`` (it must exist).
    runs
        The compared results (the first is the reference: its limits draw the corridor).

    Returns
    -------
    tuple of dict
        Stem -> path of each figure written, and stem -> reason of each figure skipped.
    """
    written: dict[str, Path] = {}
    skipped: dict[str, str] = {}
    flown = [r for r in runs if _has(r, "speed", "altitude")]
    if flown:
        lim = flown[0].facts.limits
        written["fig2_altitude_speed"] = plot_altitude_speed(
            directory / "fig2_altitude_speed.png", [(r.label, r.arrays) for r in flown],
            lim.get("dynamic_pressure"), lim.get("heating"),
            title="Altitude against speed (cf. Fig. 2)")
    else:
        skipped["fig2_altitude_speed"] = "no result has altitude and speed arrays"
    reduced = [r for r in flown if r.result.kind == "reduce"]
    full = [r for r in flown if r.result.kind == "optimize" and _has(r, "mach")]
    if reduced and full:
        written["fig3_reduced_full"] = _fig3(directory / "fig3_reduced_full.png", reduced, full[0])
    else:
        missing = " and ".join(k for k, v in (("reduce", reduced), ("optimize", full)) if not v)
        skipped["fig3_reduced_full"] = f"needs a reduce and an optimize result; no {missing} " \
                                       "result given"
    guided = [r for r in runs if r.result.kind == "guide" and _has(r, "time", "dynamic_pressure")]
    if guided:
        written["fig4_dynamic_pressure"] = plot_dynamic_pressure_response(
            directory / "fig4_dynamic_pressure.png", guided)
    else:
        skipped["fig4_dynamic_pressure"] = "needs a guide result (dynamic pressure against time)"
    tracking = [r for r in guided if _has(r, "altitude", "slow_altitude")]
    if tracking:
        written["fig5_slow_manifold"] = plot_slow_manifold_tracking(
            directory / "fig5_slow_manifold.png", tracking)
    else:
        skipped["fig5_slow_manifold"] = "needs a guide result with slow_altitude"
    limited = [r for r in runs if _has(r, "mach") and any(
        r.facts.limits.get(name) and _has(r, name) for name in r.facts.limits)]
    if limited:
        written["fig6_constraints"] = _fig6(directory / "fig6_constraints.png", limited)
    else:
        skipped["fig6_constraints"] = "no result has a constraint array with a limit"
    return written, skipped
