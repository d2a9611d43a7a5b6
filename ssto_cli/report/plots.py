"""Figures (PNG, matplotlib's Agg back end) in the style of the paper's Figs. 2-6.

Axes are in the paper's units (altitude in 1000 ft, speed in 1000 ft/s, q in lbf/ft^2, Q in
BTU/ft^2/s, loads in g0) so that the figures can be held beside the paper's. Every function
takes plain arrays in SI (as the result files store them) and writes one PNG.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ssto_cli.model import constants

__all__ = ["corridor_lines", "plot_altitude_speed", "plot_constraints", "plot_controls"]

_KFT = 1000.0 * constants.FT
_KFPS = 1000.0 * constants.FT


def _pyplot() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(plt: Any, fig: Any, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def corridor_lines(
    q_max: float | None, heating_max: float | None, speeds: np.ndarray
) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Altitude of the q = q_max and Q = Q_max boundaries over ``speeds`` (m/s), m.

    On a boundary the density is fixed by the speed: rho = 2 q_max / V^2 for dynamic
    pressure (Eq. 5) and rho = (Q_max / (K V^3))^2 for heating (Eq. 7); the altitude is where
    the smooth US 1976 model has that density.
    """
    from ssto_cli.model.atmosphere import altitude_for_density

    out: dict[str, tuple[np.ndarray, np.ndarray]] = {}

    def line(rho: np.ndarray) -> np.ndarray:
        h = np.full(rho.shape, np.nan)
        for i, r in enumerate(rho):
            try:
                h[i] = altitude_for_density(float(r))
            except ValueError:
                pass
        h[h < 0.0] = np.nan  # no boundary below sea level (slow flight: denser than the ground)
        return h

    if q_max:
        out["q"] = (speeds, line(2.0 * q_max / speeds**2))
    if heating_max:
        out["Q"] = (speeds, line((heating_max / (constants.HEATING_K * speeds**3)) ** 2))
    return out


def plot_altitude_speed(
    path: Path,
    runs: Sequence[tuple[str, Mapping[str, np.ndarray]]],
    q_max: float | None = None,
    heating_max: float | None = None,
    title: str = "Altitude against speed",
) -> Path:
    """Altitude against speed of one or more runs with the q and Q boundaries (Fig. 2).

    Parameters
    ----------
    path
        The PNG to write.
    runs
        (label, arrays) pairs; arrays hold ``speed`` (m/s) and ``altitude`` (m).
    q_max, heating_max
        Limits whose boundaries to draw (Pa, W/m^2), or None.
    title
        Figure title.
    """
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(8, 5.5))
    vmax = max(float(np.nanmax(a["speed"])) for _, a in runs)
    vmin = min(float(np.nanmin(a["speed"])) for _, a in runs)
    speeds = np.linspace(max(vmin, 300.0), vmax, 200)
    styles = {"q": ("k--", "q = {:.0f} lbf/ft$^2$"), "Q": ("k:", "Q = {:.0f} BTU/ft$^2$/s")}
    limits = {"q": (q_max or 0) / constants.PSF, "Q": (heating_max or 0) / constants.BTU_FT2_S}
    for key, (v, h) in corridor_lines(q_max, heating_max, speeds).items():
        style, label = styles[key]
        ax.plot(v / _KFPS, h / _KFT, style, lw=1, label=label.format(limits[key]))
    for label, a in runs:
        ax.plot(
            np.asarray(a["speed"]) / _KFPS, np.asarray(a["altitude"]) / _KFT, lw=1.6, label=label
        )
    for _, a in runs:  # the ramjet-to-scramjet switch
        for k in _switches(a):
            ax.plot(np.asarray(a["speed"])[k] / _KFPS, np.asarray(a["altitude"])[k] / _KFT,
                    "kx", ms=7)
    ax.plot([], [], "kx", ms=7, label="ramjet to scramjet")
    ax.set_xlabel("speed (1000 ft/s)")
    ax.set_ylabel("altitude (1000 ft)")
    ax.set_ylim(bottom=0.0)
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.text(0.01, 0.01, "No axial-load (1 g) boundary is drawn: the axial load depends on "
             "thrust, drag and mass, not on speed and altitude alone.", fontsize=7)
    return _save(plt, fig, path)


def _switches(a: Mapping[str, np.ndarray]) -> list[int]:
    """Samples where the air-breathing mode changes (ramjet to scramjet)."""
    if "mode" not in a:
        return []
    return [int(k) + 1 for k in np.flatnonzero(np.diff(np.asarray(a["mode"])) != 0)]


def _mark_switches(axes: Any, runs: Sequence[tuple[str, Mapping[str, np.ndarray]]]) -> None:
    """A dotted vertical line at each mode switch, on every panel (time on the x axis)."""
    for _, a in runs:
        for k in _switches(a):
            for ax in axes:
                ax.axvline(float(np.asarray(a["time"])[k]), color="0.4", ls=":", lw=0.9)
    axes[0].plot([], [], color="0.4", ls=":", lw=0.9, label="ramjet to scramjet")


def plot_constraints(
    path: Path,
    runs: Sequence[tuple[str, Mapping[str, np.ndarray]]],
    limits: Mapping[str, float | None],
    title: str = "Constraint histories",
) -> Path:
    """q, axial and normal load, and heating against time, each with its limit (Fig. 6)."""
    plt = _pyplot()
    panels = [
        ("dynamic_pressure", "q (lbf/ft$^2$)", constants.PSF),
        ("axial_load", "axial load (g0)", 1.0),
        ("normal_load", "normal load (g0)", 1.0),
        ("heating", "Q (BTU/ft$^2$/s)", constants.BTU_FT2_S),
    ]
    fig, axes = plt.subplots(4, 1, figsize=(8, 9), sharex=True)
    for ax, (key, label, unit) in zip(axes, panels, strict=True):
        for name, a in runs:
            if key in a:
                ax.plot(a["time"], np.asarray(a[key]) / unit, lw=1.3, label=name)
        lim = limits.get(key)
        if lim:
            ax.axhline(lim / unit, color="k", ls="--", lw=0.8, label="limit")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    _mark_switches(axes, runs)
    axes[0].legend(fontsize=8)
    axes[0].set_title(title)
    axes[-1].set_xlabel("time (s)")
    return _save(plt, fig, path)


def plot_controls(
    path: Path,
    runs: Sequence[tuple[str, Mapping[str, np.ndarray]]],
    title: str = "Controls",
) -> Path:
    """Angle of attack and the two throttles against time."""
    plt = _pyplot()
    fig, axes = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    for name, a in runs:
        axes[0].plot(a["time"], np.degrees(a["alpha"]), lw=1.3, label=name)
        if "throttle_airbreather" in a:
            axes[1].plot(a["time"], a["throttle_airbreather"], lw=1.3, label=name)
        if "throttle_rocket" in a:
            axes[2].plot(a["time"], a["throttle_rocket"], lw=1.3, label=name)
    for ax, label in zip(
        axes, ("alpha (deg)", "air-breather throttle", "rocket throttle"), strict=True
    ):
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    for ax in axes[1:]:  # throttles on their whole range: solver noise of 1e-7 stays flat
        ax.set_ylim(-0.05, 1.05)
    _mark_switches(axes, runs)
    axes[0].legend(fontsize=8)
    axes[0].set_title(title)
    axes[-1].set_xlabel("time (s)")
    return _save(plt, fig, path)
