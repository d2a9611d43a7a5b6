"""Figures of a dispersion campaign (``ssto montecarlo --plot DIR``), in the paper's units.

* ``histograms.png``: fuel to the final Mach number and the overshoot of each limit;
* ``envelope.png``: altitude against speed, the 1-99 % and 10-90 % bands and the median
  of the runs over the nominal flight, with the q and Q boundary lines;
* ``drivers.png``: each overshoot against the drawn input with the largest rank correlation.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ssto_cli.model import constants
from ssto_cli.report.plots import _KFPS, _KFT, _pyplot, _save, corridor_lines

__all__ = ["plot_campaign"]

_OVERSHOOTS = (("max_overshoot.dynamic_pressure", "q overshoot (%)"),
               ("max_overshoot.axial_load", "axial-load overshoot (%)"),
               ("max_overshoot.heating", "heating overshoot (%)"))


def _values(records: Sequence[Mapping[str, Any]], name: str) -> np.ndarray:
    x = np.array([np.nan if r["figures"].get(name) is None else r["figures"][name]
                  for r in records], dtype=float)
    return x[np.isfinite(x)]


def plot_histograms(path: Path, records: Sequence[Mapping[str, Any]], nominal_fuel: float,
                    optimum_fuel: float | None = None) -> Path:
    """Histograms of the fuel burned (lb) and of the overshoot of q, axial load and heating."""
    plt = _pyplot()
    fig, axes = plt.subplots(2, 2, figsize=(9, 6.5))
    ax = axes[0, 0]
    lb = constants.LBM
    fuel = _values(records, "fuel_to_mach21_kg") / lb
    ax.hist(fuel, bins=30, color="C0", alpha=0.8)
    ax.axvline(nominal_fuel / lb, color="k", lw=1.2, label="nominal")
    if optimum_fuel:
        ax.axvline(optimum_fuel / lb, color="C3", ls="--", lw=1.2, label="optimum")
    ax.set_xlabel("fuel to the final Mach number (lb)")
    ax.legend(fontsize=8)
    for ax, (name, label) in zip(axes.flat[1:], _OVERSHOOTS, strict=True):
        x = 100.0 * _values(records, name)
        if x.size:
            ax.hist(x, bins=30, color="C1", alpha=0.8)
            ax.axvline(float(np.percentile(x, 99)), color="k", ls=":", lw=1, label="99th pct")
            ax.axvline(2.0, color="C3", ls="--", lw=1, label="2 %")
            ax.legend(fontsize=8)
        ax.set_xlabel(label)
    for ax in axes.flat:
        ax.set_ylabel("runs")
        ax.grid(alpha=0.3)
    fig.suptitle(f"Dispersion campaign: {len(records)} runs")
    return _save(plt, fig, path)


def plot_envelope(path: Path, speeds: np.ndarray, altitudes: np.ndarray,
                  nominal: Mapping[str, np.ndarray], q_max: float | None,
                  heating_max: float | None) -> Path:
    """Percentile bands of altitude against speed over the nominal flight and the limits."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(8, 5.5))
    v = speeds / _KFPS
    with np.errstate(all="ignore"):
        p = np.nanpercentile(altitudes, [1, 10, 50, 90, 99], axis=0) / _KFT
    ax.fill_between(v, p[0], p[4], color="C0", alpha=0.2, lw=0, label="1-99 % of runs")
    ax.fill_between(v, p[1], p[3], color="C0", alpha=0.35, lw=0, label="10-90 %")
    ax.plot(v, p[2], color="C0", lw=1, label="median")
    ax.plot(np.asarray(nominal["speed"]) / _KFPS, np.asarray(nominal["altitude"]) / _KFT,
            "k", lw=1.2, label="nominal flight")
    line = np.linspace(max(float(speeds[0]), 300.0), float(speeds[-1]), 200)
    for key, (vv, h) in corridor_lines(q_max, heating_max, line).items():
        ax.plot(vv / _KFPS, h / _KFT, "k--" if key == "q" else "k:", lw=0.9,
                label="q limit" if key == "q" else "Q limit")
    ax.set_xlabel("speed (1000 ft/s)")
    ax.set_ylabel("altitude (1000 ft)")
    ax.set_title("Altitude-speed envelope of the campaign")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return _save(plt, fig, path)


def plot_drivers(path: Path, records: Sequence[Mapping[str, Any]],
                 drivers: Mapping[str, Mapping[str, Any]]) -> Path:
    """Each overshoot against its strongest driver (largest |Spearman rho|)."""
    plt = _pyplot()
    fig, axes = plt.subplots(1, 3, figsize=(12, 4))
    for ax, (name, label) in zip(axes, _OVERSHOOTS, strict=True):
        d = drivers.get(name)
        if d is None:
            ax.set_title(f"{label}: no varying input")
            continue
        x = np.array([r["inputs"].get(d["input"], np.nan) for r in records], dtype=float)
        y = np.array([np.nan if r["figures"].get(name) is None else r["figures"][name]
                      for r in records], dtype=float)
        ax.plot(x, 100.0 * y, ".", ms=3, alpha=0.7)
        ax.set_xlabel(d["input"])
        ax.set_ylabel(label)
        ax.set_title(f"Spearman rho = {d['spearman']:.2f}", fontsize=9)
        ax.grid(alpha=0.3)
    return _save(plt, fig, path)


def plot_campaign(plot_dir: Path, records: Sequence[Mapping[str, Any]], speeds: np.ndarray,
                  nominal: Mapping[str, np.ndarray], nominal_fuel: float,
                  drivers: Mapping[str, Mapping[str, Any]], q_max: float | None,
                  heating_max: float | None, optimum_fuel: float | None = None) -> list[Path]:
    """Write the campaign's three figures into ``plot_dir``."""
    alt = np.array([[np.nan if h is None else h for h in r["envelope_altitude_m"]]
                    for r in records], dtype=float)
    return [plot_histograms(plot_dir / "histograms.png", records, nominal_fuel, optimum_fuel),
            plot_envelope(plot_dir / "envelope.png", speeds, alt, nominal, q_max, heating_max),
            plot_drivers(plot_dir / "drivers.png", records, drivers)]


_SHOWN = (("fuel_to_mach21_kg", "fuel to M final (kg)", 1.0, "{:,.0f}"),
          ("max_overshoot.dynamic_pressure", "q overshoot (%)", 100.0, "{:.2f}"),
          ("max_overshoot.axial_load", "axial-load overshoot (%)", 100.0, "{:.2f}"),
          ("max_overshoot.heating", "heating overshoot (%)", 100.0, "{:.2f}"),
          ("max_normal_load_g", "peak normal load (g0)", 1.0, "{:.3f}"),
          ("saturation_time_s", "time saturated (s)", 1.0, "{:.1f}"),
          ("time_to_final_mach_s", "time to M final (s)", 1.0, "{:.1f}"))


def campaign_table(s: Mapping[str, Any]) -> Any:
    """The summary of a campaign as a rich table: success rate, then figure statistics."""
    from rich.console import Group
    from rich.table import Table
    from rich.text import Text

    low, high = s["success_rate_ci95"]
    ends = ", ".join(f"{v} {k}" for k, v in sorted(s["ends"].items()))
    head = Text(f"{s['successes']} of {s['runs']} flights reached the final Mach number: "
                f"{100 * s['success_rate']:.2f} % (95 % CI {100 * low:.2f}-{100 * high:.2f} %; "
                f"ends: {ends})")
    t = Table(title="Key figures over the runs", title_justify="left")
    for col in ("figure", "nominal", "mean", "sigma", "1 %", "50 %", "99 %", "strongest driver"):
        t.add_column(col)
    nominal = s.get("nominal", {})
    for key, label, scale, fmt in _SHOWN:
        st = s["figures"].get(key)
        if st is None:
            continue
        nom = nominal.get(key)
        d = s.get("drivers", {}).get(key)
        t.add_row(label, "-" if nom is None else fmt.format(scale * nom),
                  *(fmt.format(scale * st[k]) for k in ("mean", "sigma", "p1", "p50", "p99")),
                  "-" if d is None else f"{d['input']} ({d['spearman']:+.2f})")
    return Group(head, t)
