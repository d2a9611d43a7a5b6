"""Rich tables for the terminal: a resolved case, and the summary of a result file.

Each value is shown in SI (the package's units) and in the paper's English units
(ft, lbf, slug, lbf/ft^2, BTU/ft^2/s, deg), so a case can be checked against the paper at a
glance. Fuel and mass figures are shown as a weight in lbf as well, the way the paper quotes
fuel burned (133,921 lbf to M 21).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import numpy as np
from rich.console import Group
from rich.table import Table
from rich.text import Text

from ssto_cli.model.constants import G0, LBF
from ssto_cli.model.units import DIMENSIONS, format_quantity

if TYPE_CHECKING:
    from ssto_cli.io.results import Result
    from ssto_cli.model.case import Case

__all__ = ["case_table", "result_table", "trajectory_table"]

_UNIT_DIMENSION: dict[str, str] = {
    "m": "length",
    "kg": "mass",
    "N": "force",
    "Pa": "pressure",
    "W/m**2": "heat_flux",
    "m/s": "velocity",
    "s": "time",
    "rad": "angle",
    "m**2": "area",
}


def _si(value: float, unit: str, digits: int = 6) -> str:
    if isinstance(value, float) and not math.isfinite(value):
        return f"{value} {unit}".strip()
    return f"{value:.{digits}g} {unit}".strip()


def _paper(value: float, dimension: str, unit: str | None = None) -> str:
    return format_quantity(value, dimension, unit)


def _plain(*cells: Any) -> list[Text]:
    """Cells as literal text: case descriptions and solver messages may hold '[...]'."""
    return [c if isinstance(c, Text) else Text(str(c)) for c in cells]


def _new_table(title: str, columns: tuple[str, ...]) -> Table:
    table = Table(title=Text(title), title_justify="left", show_lines=False, pad_edge=False)
    for i, name in enumerate(columns):
        table.add_column(name, overflow="fold", no_wrap=(i == 0))
    return table


def case_table(case: Case, source: str | None = None) -> Table:
    """Tabulate a resolved case: every value in SI and in the paper's units.

    Parameters
    ----------
    case
        The domain case (``LoadedCase.case``).
    source
        The case file's path, for the title.

    Returns
    -------
    rich.table.Table
        One block of rows per case-file section; columns: key, SI, paper units, note.
    """
    title = f"Case {case.name!r}" + (f" ({source})" if source else "")
    table = Table(title=Text(title), title_justify="left", pad_edge=False,
                  caption=Text(case.description.strip()) if case.description.strip() else None,
                  caption_justify="left")
    table.add_column("key", no_wrap=True)
    table.add_column("SI", overflow="fold")
    table.add_column("paper units", overflow="fold")
    table.add_column("note", overflow="fold")

    def section(name: str) -> None:
        if table.row_count:
            table.add_section()
        table.add_row(Text(name, style="bold"), *_plain("", "", ""))

    def row(key: str, si: str, paper: str = "", note: str = "") -> None:
        table.add_row(*_plain(f"  {key}", si, paper, note))

    def quantity(key: str, value: float, dimension: str, unit: str | None = None,
                 note: str = "") -> None:
        row(key, _si(value, DIMENSIONS[dimension].si_unit), _paper(value, dimension, unit), note)

    ini = case.initial
    section("initial")
    row("mach", f"{ini.mach:g}", f"{ini.mach:g}")
    quantity("altitude", ini.altitude, "length",
             note=f"q {_paper(ini.dynamic_pressure, 'pressure')} at M {ini.mach:g}")
    quantity("dynamic_pressure", ini.dynamic_pressure, "pressure")
    quantity("speed", ini.velocity, "velocity", note="M a(h)")
    quantity("mass", ini.mass, "mass", note=f"W {_paper(ini.mass * G0, 'force')}")
    quantity("flight_path_angle", ini.flight_path_angle, "angle")

    section("constraints")
    for name in ("dynamic_pressure", "axial_load", "normal_load", "heating"):
        con = case.constraints.by_name(name)
        state = "on" if con.enabled else "off"
        if name == "dynamic_pressure":
            quantity(name, con.limit, "pressure", note=state)
        elif name == "heating":
            quantity(name, con.limit, "heat_flux", note=state)
        else:
            row(name, _si(con.limit * G0, "m/s**2"), f"{con.limit:g} g0", state)

    t = case.target
    section("target")
    quantity("orbit_altitude", t.orbit_altitude, "length", "nmi",
             note=_paper(t.orbit_altitude, "length"))
    quantity("atmosphere_edge", t.atmosphere_edge, "length")
    row("final_mach", f"{t.final_mach:g}", f"{t.final_mach:g}", "fuel counted to here")

    section("controls")
    quantity("alpha_min", case.controls.alpha_min, "angle")
    quantity("alpha_max", case.controls.alpha_max, "angle")

    g = case.guidance
    section("guidance")
    for name in ("altitude", "dynamic_pressure", "heating", "axial_load"):
        gains = getattr(g, name)
        row(name, f"{gains.omega_n:g} rad/s", f"zeta {gains.zeta:g}",
            f"k_P {gains.k_p:.4g}/s**2 k_D {gains.k_d:.4g} s")
    row("update_rate", _si(g.update_rate, "Hz"), "", f"every {g.update_period:g} s")
    row("manifold_order", str(g.manifold_order))
    row("law", g.law, "", "composite (Eq. 20)" if g.law == "composite" else "constraint tracker")
    if g.law == "composite":
        row("output", g.output)
    row("update", g.update)
    row("saturation_timeout", _si(g.saturation_timeout, "s"))
    row("switch_dwell", _si(g.switch_dwell, "s"))
    row("axial_load_correction", _si(g.axial_load_correction, "s") if g.axial_load_correction
        else "off")

    n = case.numerics
    section("numerics")
    row("transcription", n.transcription)
    row("mesh_nodes", str(n.mesh_nodes))
    row("tolerance", f"{n.tolerance:g}", "", "state error between nodes")
    row("max_iterations", str(n.max_iterations))
    row("max_refinements", str(n.max_refinements))

    v = case.vehicle
    section(f"vehicle {v.name}")
    quantity("reference_area", v.reference_area, "area")
    quantity("rocket thrust", v.rocket.max_thrust, "force")
    row("rocket Isp", _si(v.rocket.specific_impulse, "s"))
    modes = getattr(v.engine, "modes", ())
    if modes:
        row("engine modes", ", ".join(modes))
    aero = v.aero
    if hasattr(aero, "alpha_min") and hasattr(aero, "alpha_max"):
        row("aero alpha range", f"{aero.alpha_min:.4g} to {aero.alpha_max:.4g} rad",
            f"{math.degrees(aero.alpha_min):.4g} to {math.degrees(aero.alpha_max):.4g} deg")
    return table


def _figure_cells(value: Any, units: str) -> tuple[str, str]:
    """SI and paper-unit text of one summary figure."""
    if isinstance(value, bool) or isinstance(value, str):
        return str(value), ""
    if isinstance(value, int):
        return f"{value} {units if units != '1' else ''}".strip(), ""
    if not math.isfinite(value):
        return "n/a", ""
    si = _si(value, "" if units == "1" else units)
    dimension = _UNIT_DIMENSION.get(units)
    if units == "kg":
        return si, f"{value * G0 / LBF:.6g} lbf (weight)"
    if dimension is None:
        return si, ""
    return si, _paper(value, dimension)


def result_table(result: Result, source: str | None = None) -> Group:
    """Summarize what a result file says: outcome, case, provenance, then the key figures.

    Parameters
    ----------
    result
        The result read back from its file.
    source
        The file's path, for the title.

    Returns
    -------
    rich.console.Group
        A key/value grid (outcome, message, case, times, software) followed by a table of
        the summary figures in SI and in the paper's units.
    """
    from ssto_cli.io.results import Scalar

    about = Table.grid(padding=(0, 2))
    about.add_column(style="bold", no_wrap=True)
    about.add_column(overflow="fold")
    outcome = Text("success", style="green") if result.success else Text("FAILED", style="red")
    rows: list[tuple[str, str | Text]] = [
        ("result", Text(source or "", style="bold")),
        ("kind", result.kind),
        ("outcome", outcome),
    ]
    if result.status:
        rows.append(("status", result.status))
    rows.append(("message", result.message or ""))
    if result.case is not None:
        rows.append(("case", f"{result.case.name} ({result.case.path}), "
                             f"sha256 {result.case.sha256[:16]}..."))
    p = result.provenance
    if p is not None:
        rows.append(("started", f"{p.start_time}, wall time {_si(p.wall_time_s, 's', 4)}"))
        rows.append((
            "software",
            f"ssto-cli {p.package_version}, python {p.python}, numpy {p.numpy}, scipy {p.scipy},"
            f" casadi {p.casadi}, ipopt {p.ipopt}, h5py {p.h5py}",
        ))
        rows.append(("command", p.command_line))
    for key, cell in rows:
        about.add_row(*_plain(key, cell))

    figures = _new_table("Summary", ("figure", "SI", "paper units"))
    for name, value in result.summary.items():
        if isinstance(value, Scalar):
            figures.add_row(*_plain(name, *_figure_cells(value.value, value.units)))
        else:
            for key, scalar in value.items():
                figures.add_row(*_plain(f"{name}.{key}",
                                        *_figure_cells(scalar.value, scalar.units)))
    return Group(about, figures) if figures.row_count else Group(about)


def trajectory_table(arrays: Mapping[str, Any], title: str = "Trajectory") -> Table:
    """Tabulate trajectory arrays: name, units, points, first, last, min, max.

    Parameters
    ----------
    arrays
        Named :class:`ssto_cli.io.results.Series`.
    title
        Table title.

    Returns
    -------
    rich.table.Table
    """
    table = _new_table(title, ("array", "units", "points", "first", "last", "min", "max"))
    for name, series in arrays.items():
        v = series.values
        if v.size:
            cells = [f"{x:.5g}" for x in (v[0], v[-1], np.nanmin(v), np.nanmax(v))]
        else:
            cells = ["", "", "", ""]
        table.add_row(*_plain(name, series.units, str(v.size), *cells))
    return table
