"""``ssto compare``: results of any kind side by side, with the paper's comparison figures.

Each result file (optimize, reduce or guide) becomes one row of key figures, all measured the
same way from its trajectory arrays (the names of
:data:`ssto_cli.io.results.STANDARD_TRAJECTORY`), so that runs of different kinds compare
like with like:

- fuel to the case's final Mach number (21 in the paper) from the result's summary, in kg and
  as a weight in lbf (the paper's unit), and its difference from the first result, %;
- mass in orbit where the run defines it (optimize);
- time to the final Mach number (first crossing, linearly interpolated);
- per limit (dynamic pressure, axial load, normal load, heating): the largest value, the
  limit, the relative overshoot ``max(0, peak / limit - 1)`` and the time *on* the limit.

The constraint figures cover the ascent from the initial state to the first crossing of the
final Mach number, the part that every kind flies (an optimize result goes on to the edge of
the atmosphere, a reduce result marches past M 21, a guided flight stops there). A limit is
*on* where its value is within :data:`ON_CONSTRAINT_BAND` (0.5 %) of the limit or above it,
the package's one definition of an active limit
(:data:`ssto_cli.results.figures.ACTIVE_FRACTION`): ``|value| >= 0.995 * limit``; the time on
it is the trapezoidal integral of that indicator over time.

Two results are *comparable* when their cases name the same vehicle and the same final Mach
number. The vehicle is identified by the digest of its checked configuration
(:func:`ssto_cli.io.digest.vehicle_digest`: the same for a vehicle given as a file or inline,
whatever the units are spelt in; names and descriptions left out), as the result recorded it
when it was computed (``/case@vehicle``). A result of an older version, which recorded none,
is identified by its vehicle file as found now (resolved against the case file's recorded
path); when that file cannot be found either, the vehicle is unknown and the result is not
comparable: two vehicles of one name need not be the same vehicle. A result that is not
comparable with the first is named on stderr and flagged in its row (``comparable`` false,
``incomparable_reason``), and no fuel difference is given for it.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Final

import numpy as np

from ssto_cli.io.digest import vehicle_digest
from ssto_cli.io.results import Result, Scalar
from ssto_cli.model.constants import G0, LBF
from ssto_cli.results.figures import ACTIVE_FRACTION

__all__ = [
    "CONSTRAINTS",
    "ON_CONSTRAINT_BAND",
    "ComparedRun",
    "CaseFacts",
    "case_facts",
    "compare_rows",
    "constraint_figures",
    "time_to_mach",
]

ON_CONSTRAINT_BAND: Final[float] = 1.0 - ACTIVE_FRACTION
"""A limit is "on" where the constrained value is at least (1 - 0.005) x the limit: active, as
the optimizer's flags, the arcs of a constraint sequence and the slow control say."""

CONSTRAINTS: Final[tuple[tuple[str, str, str], ...]] = (
    ("dynamic_pressure", "Pa", "dynamic pressure q"),
    ("axial_load", "g0", "axial load factor a"),
    ("normal_load", "g0", "normal load factor n"),
    ("heating", "W/m**2", "heating rate Q"),
)
"""(trajectory array, unit, meaning) of the four limits of the paper (Eqs. 5-7)."""


@dataclass(frozen=True)
class CaseFacts:
    """What of a result's case decides whether and how it compares.

    Parameters
    ----------
    limits
        Limit per constraint (SI; load factors in g0), None where the limit is disabled.
    final_mach
        The case's ``target.final_mach``.
    vehicle
        The vehicle's digest (:func:`ssto_cli.io.digest.vehicle_digest`).
    vehicle_label
        A short name of the vehicle for messages.
    problem
        Why the case could not be read (then the other fields are defaults), or ``""``.
    """

    limits: dict[str, float | None]
    final_mach: float
    vehicle: str
    vehicle_label: str
    problem: str = ""


def case_facts(result: Result) -> CaseFacts:
    """Read the limits, final Mach number and vehicle identity from a result's case record.

    The recorded case text is checked with the case schema
    (:class:`ssto_cli.io.schema.CaseConfig`) without building the vehicle, so a result stays
    comparable after its vehicle file has moved.
    """
    from pydantic import ValidationError

    from ssto_cli.io.cases import CaseError, read_yaml_mapping
    from ssto_cli.io.schema import CaseConfig, VehicleFile

    empty: dict[str, float | None] = {name: None for name, _, _ in CONSTRAINTS}
    if result.case is None or not result.case.yaml:
        return CaseFacts(empty, math.nan, "", "", "the result holds no case record")
    try:
        config = CaseConfig.model_validate(read_yaml_mapping(result.case.yaml,
                                                             result.case.path or "case"))
    except (CaseError, ValidationError) as exc:
        first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        return CaseFacts(empty, math.nan, "", "", f"its case record does not validate ({first})")
    c = config.constraints
    limits = {
        name: (getattr(c, name).limit if getattr(c, name).enabled else None)
        for name, _, _ in CONSTRAINTS
    }
    if isinstance(config.vehicle, VehicleFile):
        label = Path(config.vehicle.file).name
    else:
        label = str(config.vehicle.get("name", "inline vehicle"))
    vehicle = result.case.vehicle
    if not vehicle.startswith("sha256:"):  # recorded by older versions
        vehicle = vehicle_digest(config.vehicle, result.case.path or ".")
    return CaseFacts(limits, float(config.target.final_mach), vehicle, label)


def _first_crossing(mach: np.ndarray, final_mach: float) -> int | None:
    # 1e-9 relative slack: a simulation's terminal event lands on the final Mach number only
    # to round-off
    above = np.flatnonzero(mach >= final_mach * (1.0 - 1e-9))
    return int(above[0]) if above.size else None


def time_to_mach(arrays: Mapping[str, np.ndarray], final_mach: float) -> float:
    """Time of the first crossing of ``final_mach`` (interpolated), s; NaN if never reached."""
    mach, t = arrays.get("mach"), arrays.get("time")
    if mach is None or t is None or not len(mach):
        return math.nan
    i = _first_crossing(np.asarray(mach), final_mach)
    if i is None:
        return math.nan
    if i == 0 or mach[i] <= final_mach:
        return float(t[i])
    w = (final_mach - mach[i - 1]) / (mach[i] - mach[i - 1])
    return float(t[i - 1] + w * (t[i] - t[i - 1]))


def constraint_figures(
    arrays: Mapping[str, np.ndarray], limits: Mapping[str, float | None], final_mach: float,
    band: float = ON_CONSTRAINT_BAND,
) -> dict[str, float | None]:
    """Peak, limit, overshoot and time on each limit, up to the first crossing of ``final_mach``.

    Parameters
    ----------
    arrays
        Trajectory arrays (``time``, ``mach`` and the constrained quantities), SI.
    limits
        Limit per constraint, None where disabled.
    final_mach
        Where the ascent is cut (the whole trajectory if it is never reached).
    band
        Relative band below the limit that still counts as on it.

    Returns
    -------
    dict
        ``max_<c>``, ``<c>_limit``, ``<c>_overshoot`` (relative, 0 when never above; None
        without a limit) and ``<c>_time_on_s`` (None without a limit) for each constraint;
        None where the array is missing.
    """
    t = np.asarray(arrays.get("time", ()), float)
    mach = arrays.get("mach")
    stop = t.size
    if mach is not None and t.size:
        i = _first_crossing(np.asarray(mach), final_mach)
        if i is not None:
            stop = i + 1
    out: dict[str, float | None] = {}
    for name, _, _ in CONSTRAINTS:
        lim = limits.get(name)
        values = arrays.get(name)
        out[f"{name}_limit"] = lim
        if values is None or not len(values) or not t.size:
            out[f"max_{name}"] = out[f"{name}_overshoot"] = out[f"{name}_time_on_s"] = None
            continue
        v = np.abs(np.asarray(values, float)[:stop])
        peak = float(np.nanmax(v))
        out[f"max_{name}"] = peak
        if lim is None:
            out[f"{name}_overshoot"] = out[f"{name}_time_on_s"] = None
            continue
        out[f"{name}_overshoot"] = max(0.0, peak / lim - 1.0)
        on = (v >= (1.0 - band) * lim).astype(float)
        ts = t[:stop]
        out[f"{name}_time_on_s"] = float(np.sum(np.diff(ts) * 0.5 * (on[1:] + on[:-1])))
    return out


@dataclass
class ComparedRun:
    """One result in a comparison: the file, what was read, and its row of figures."""

    path: Path
    result: Result
    facts: CaseFacts
    row: dict[str, Any] = field(default_factory=dict)

    @property
    def label(self) -> str:
        """Kind and case name, as in the table heading and the figure legends."""
        name = self.result.case.name if self.result.case is not None else self.path.stem
        flag = " (not comparable)" if self.row and not self.row.get("comparable", True) else ""
        return f"{self.result.kind}: {name}{flag}"

    def array(self, name: str) -> np.ndarray | None:
        """A trajectory array by name, or None."""
        s = self.result.arrays.get(name)
        return None if s is None else s.values

    @property
    def arrays(self) -> dict[str, np.ndarray]:
        """All trajectory arrays as plain arrays."""
        return {k: s.values for k, s in self.result.arrays.items()}


def _scalar(result: Result, key: str) -> float | None:
    value = result.summary.get(key)
    if isinstance(value, Scalar) and isinstance(value.value, int | float) and not isinstance(
        value.value, bool
    ):
        v = float(value.value)
        return v if math.isfinite(v) else None
    return None


def _finite(value: float | None) -> float | None:
    return value if value is not None and math.isfinite(value) else None


def _incomparable(facts: CaseFacts, ref: CaseFacts, ref_name: str) -> str:
    if facts.problem:
        return facts.problem
    if ref.problem:
        return f"the first result ({ref_name}) cannot be read for comparison: {ref.problem}"
    reasons = []
    unknown = [f"{label}'s vehicle ({f.vehicle_label}: the file is not found from here and the "
               "result records no vehicle digest)"
               for label, f in (("the first", ref), ("this", facts))
               if not f.vehicle.startswith("sha256:")]
    if unknown:
        reasons.append("cannot tell whether the vehicles are the same: unknown "
                       + " and ".join(unknown))
    elif facts.vehicle != ref.vehicle:
        reasons.append(f"a different vehicle ({facts.vehicle_label}, {facts.vehicle[:19]}; "
                       f"the first has {ref.vehicle_label}, {ref.vehicle[:19]})")
    if not math.isclose(facts.final_mach, ref.final_mach, rel_tol=1e-12):
        reasons.append(f"a different final Mach number ({facts.final_mach:g}; the first has "
                       f"{ref.final_mach:g})")
    return " and ".join(reasons)


def compare_rows(runs: Sequence[tuple[Path, Result]]) -> list[ComparedRun]:
    """Compute the comparison row of every result, the first being the reference.

    Row keys (SI; ``null`` in JSON where not defined): ``file``, ``kind``, ``case``,
    ``success``, ``comparable``, ``incomparable_reason``, ``vehicle``, ``final_mach``,
    ``fuel_to_mach21_kg``, ``fuel_to_mach21_lbf`` (as a weight), ``fuel_difference_pct``
    (from the first result; null when not comparable), ``mass_in_orbit_kg``,
    ``mass_in_orbit_difference_pct`` (from the first result's, null when not comparable),
    ``apogee_error_m`` (a guided flight to orbit), ``time_to_mach21_s`` and, per constraint
    ``c`` of :data:`CONSTRAINTS`, ``max_<c>``, ``<c>_limit``, ``<c>_overshoot``,
    ``<c>_time_on_s``; ``on_band`` is :data:`ON_CONSTRAINT_BAND`.
    """
    compared = [ComparedRun(Path(p), r, case_facts(r)) for p, r in runs]
    if not compared:
        return compared
    ref = compared[0]
    fuel_ref = _scalar(ref.result, "fuel_to_mach21_kg")
    orbit_ref = _scalar(ref.result, "mass_in_orbit_kg")
    for k, run in enumerate(compared):
        facts = run.facts
        reason = "" if k == 0 and not facts.problem else _incomparable(facts, ref.facts,
                                                                        str(ref.path))
        fuel = _scalar(run.result, "fuel_to_mach21_kg")
        final_mach = facts.final_mach if math.isfinite(facts.final_mach) else 21.0
        diff = None
        if not reason and fuel is not None and fuel_ref:
            diff = 100.0 * (fuel / fuel_ref - 1.0)
        in_orbit = _finite(_scalar(run.result, "mass_in_orbit_kg"))
        orbit_diff = None
        if not reason and in_orbit is not None and orbit_ref:
            orbit_diff = 100.0 * (in_orbit / orbit_ref - 1.0)
        row: dict[str, Any] = {
            "file": str(run.path),
            "kind": run.result.kind,
            "case": run.result.case.name if run.result.case is not None else None,
            "success": bool(run.result.success),
            "comparable": not reason,
            "incomparable_reason": reason,
            "vehicle": facts.vehicle_label,
            "final_mach": _finite(facts.final_mach),
            "fuel_to_mach21_kg": fuel,
            "fuel_to_mach21_lbf": None if fuel is None else fuel * G0 / LBF,
            "fuel_difference_pct": diff,
            "mass_in_orbit_kg": _scalar(run.result, "mass_in_orbit_kg"),
            "mass_in_orbit_difference_pct": orbit_diff,
            "apogee_error_m": _finite(_scalar(run.result, "apogee_error_m")),
            "time_to_mach21_s": _finite(time_to_mach(run.arrays, final_mach)),
        }
        row.update(constraint_figures(run.arrays, facts.limits, final_mach))
        row["on_band"] = ON_CONSTRAINT_BAND
        run.row = row
    return compared


# --- output ---------------------------------------------------------------------------------
def row_keys() -> list[str]:
    """The row keys in output order (JSON and CSV)."""
    keys = ["file", "kind", "case", "success", "comparable", "incomparable_reason", "vehicle",
            "final_mach", "fuel_to_mach21_kg", "fuel_to_mach21_lbf", "fuel_difference_pct",
            "mass_in_orbit_kg", "mass_in_orbit_difference_pct", "apogee_error_m",
            "time_to_mach21_s"]
    for name, _, _ in CONSTRAINTS:
        keys += [f"max_{name}", f"{name}_limit", f"{name}_overshoot", f"{name}_time_on_s"]
    return [*keys, "on_band"]


def row_units() -> dict[str, str]:
    """The units of each numeric row key.

    ``"1"`` is a dimensionless ratio (an overshoot: a fraction of its limit); ``"%"`` only in
    the keys that say ``_pct``.
    """
    units = {"final_mach": "1", "fuel_to_mach21_kg": "kg", "fuel_to_mach21_lbf": "lbf",
             "fuel_difference_pct": "%", "mass_in_orbit_kg": "kg",
             "mass_in_orbit_difference_pct": "%", "apogee_error_m": "m",
             "time_to_mach21_s": "s"}
    for name, unit, _ in CONSTRAINTS:
        units |= {f"max_{name}": unit, f"{name}_limit": unit, f"{name}_overshoot": "1",
                  f"{name}_time_on_s": "s"}
    return units | {"on_band": "1"}


def rows_csv(rows: Sequence[Mapping[str, Any]]) -> str:
    """The rows as CSV text; empty cells where not defined.

    The header is :func:`row_keys`, each numeric key with its units (``heating_overshoot
    [1]``, ``fuel_to_mach21_kg [kg]``).
    """
    import csv
    import io

    units = row_units()
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=row_keys(), lineterminator="\n")
    writer.writerow({k: f"{k} [{units[k]}]" if k in units else k for k in row_keys()})
    for row in rows:
        writer.writerow({k: "" if row.get(k) is None else row.get(k) for k in row_keys()})
    return buffer.getvalue()
