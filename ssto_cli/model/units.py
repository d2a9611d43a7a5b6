"""Unit strings at the edges: text such as ``"2000 lbf/ft**2"`` to an SI float, and back.

One pint registry serves the whole package; only the case reader and the report layer call
this module. Inside the package every quantity is a plain SI float (m, kg, s, N, Pa, K, W, rad).

``BTU`` (and ``Btu``) in a unit string means the International Table BTU (1055.05585262 J),
the unit of the paper's heating constant; pint's own ``BTU`` is the ISO 31-4 value
1055.056 J, so the text is rewritten to pint's ``Btu_it`` before parsing.

pint costs about half a second to import and build its registry, more than most commands'
work, so the plain case (a number, a space, one of the units of :data:`FAST_UNITS`) is read
from that table, whose factors are pint's own (a test holds each one to pint's conversion,
bit for bit); anything else (other units, expressions, offsets, errors) goes to pint.
"""

from __future__ import annotations

import math
import re
import reprlib
from dataclasses import dataclass
from functools import lru_cache
from typing import TYPE_CHECKING, Final

if TYPE_CHECKING:
    import pint

__all__ = [
    "DIMENSIONS",
    "FAST_UNITS",
    "UnitError",
    "Dimension",
    "magnitude_in",
    "parse_quantity",
    "format_quantity",
    "registry",
    "short_repr",
]


class UnitError(ValueError):
    """A unit string that does not parse, or has the wrong dimension."""


_REPR = reprlib.Repr()
for _key, _value in dict(maxlevel=3, maxdict=4, maxlist=4, maxtuple=4, maxset=4, maxstring=50,
                         maxother=50, maxlong=40).items():
    setattr(_REPR, _key, _value)


def short_repr(value: object, limit: int = 60) -> str:
    """``repr(value)``, shortened: never the whole of a long or deeply nested value.

    The cost is bounded too (``reprlib`` stops at a few items and levels), so a value built
    from YAML aliases that expands to gigabytes is described in a line.
    """
    text = _REPR.repr(value)
    return text if len(text) <= limit else text[:limit - 3] + "..."


@dataclass(frozen=True)
class Dimension:
    """A physical dimension the case files use.

    Parameters
    ----------
    name
        Short name used in messages (``"pressure"``).
    pint_dimensionality
        pint's dimensionality string (``"[mass] / [length] / [time] ** 2"``).
    si_unit
        The SI unit inside the package (``"Pa"``).
    paper_unit
        The paper's English unit for display (``"lbf/ft**2"``).
    example
        An example string for error messages.
    """

    name: str
    pint_dimensionality: str
    si_unit: str
    paper_unit: str
    example: str


DIMENSIONS: Final[dict[str, Dimension]] = {
    d.name: d
    for d in (
        Dimension("length", "[length]", "m", "ft", "354000 ft"),
        Dimension("mass", "[mass]", "kg", "slug", "8703 slug"),
        Dimension("force", "[mass] * [length] / [time] ** 2", "N", "lbf", "280000 lbf"),
        Dimension(
            "pressure", "[mass] / [length] / [time] ** 2", "Pa", "lbf/ft**2", "2000 lbf/ft**2"
        ),
        Dimension("heat_flux", "[mass] / [time] ** 3", "W/m**2", "BTU/ft**2/s", "400 BTU/ft**2/s"),
        Dimension("acceleration", "[length] / [time] ** 2", "m/s**2", "g0", "1 g0"),
        Dimension("velocity", "[length] / [time]", "m/s", "ft/s", "10000 ft/s"),
        Dimension("time", "[time]", "s", "s", "450 s"),
        Dimension("angle", "", "rad", "deg", "2 deg"),
        Dimension("angular_rate", "1 / [time]", "rad/s", "rad/s", "0.103 rad/s"),
        Dimension("frequency", "1 / [time]", "Hz", "Hz", "10 Hz"),
        Dimension("area", "[length] ** 2", "m**2", "ft**2", "6000 ft**2"),
        Dimension("temperature", "[temperature]", "K", "K", "1500 K"),
        Dimension("specific_energy", "[length] ** 2 / [time] ** 2", "J/kg", "J/kg", "120 MJ/kg"),
        Dimension(
            "specific_heat",
            "[length] ** 2 / [time] ** 2 / [temperature]",
            "J/kg/K",
            "J/kg/K",
            "1090 J/kg/K",
        ),
    )
}

_BTU = re.compile(r"\b(BTU|Btu)\b")
_ANGLE_UNITS: Final[tuple[str, ...]] = ("radian", "degree", "arcminute", "arcsecond", "turn")


@lru_cache(maxsize=1)
def registry() -> pint.UnitRegistry:
    """Return the package's single pint registry (imported and built at the first call)."""
    import pint

    return pint.UnitRegistry(autoconvert_offset_to_baseunit=True)


FAST_UNITS: Final[dict[str, tuple[str, float, float]]] = {
    # unit as written: (pint dimensionality, 1 unit in SI, 1 SI unit in it), pint's floats
    "ft": ("[length]", 0.30479999999999996, 3.2808398950131235),
    "m": ("[length]", 1.0, 1.0),
    "km": ("[length]", 1000.0, 0.001),
    "nmi": ("[length]", 1852.0, 0.0005399568034557236),
    "mi": ("[length]", 1609.344, 0.0006213711922373339),
    "kft": ("[length]", 304.79999999999995, 0.0032808398950131233),
    "lbf": ("[mass] * [length] / [time] ** 2", 4.4482216152605005, 0.22480894309971053),
    "N": ("[mass] * [length] / [time] ** 2", 1.0, 1.0),
    "kN": ("[mass] * [length] / [time] ** 2", 1000.0, 0.001),
    "lb": ("[mass]", 0.4535923700000001, 2.2046226218487757),
    "kg": ("[mass]", 1.0, 1.0),
    "slug": ("[mass]", 14.59390293720637, 0.06852176585679173),
    "Pa": ("[mass] / [length] / [time] ** 2", 1.0, 1.0),
    "kPa": ("[mass] / [length] / [time] ** 2", 1000.0, 0.001),
    "psi": ("[mass] / [length] / [time] ** 2", 6894.7572931683635, 0.0001450377377302092),
    "lbf/ft**2": ("[mass] / [length] / [time] ** 2", 47.88025898033586, 0.02088543423315013),
    "BTU/ft**2/s": ("[mass] / [time] ** 3", 11356.526682226979, 8.80550918411529e-05),
    "W/m**2": ("[mass] / [time] ** 3", 1.0, 1.0),
    "kW/m**2": ("[mass] / [time] ** 3", 1000.0, 0.001),
    "g0": ("[length] / [time] ** 2", 9.80665, 0.10197162129779283),
    "m/s**2": ("[length] / [time] ** 2", 1.0, 1.0),
    "ft/s**2": ("[length] / [time] ** 2", 0.30479999999999996, 3.2808398950131235),
    "ft/s": ("[length] / [time]", 0.30479999999999996, 3.2808398950131235),
    "m/s": ("[length] / [time]", 1.0, 1.0),
    "knot": ("[length] / [time]", 0.5144444444444445, 1.9438444924406049),
    "s": ("[time]", 1.0, 1.0),
    "min": ("[time]", 60.0, 0.016666666666666666),
    "h": ("[time]", 3600.0, 0.0002777777777777778),
    "deg": ("", 0.017453292519943295, 57.29577951308232),
    "rad": ("", 1.0, 1.0),
    "rad/s": ("1 / [time]", 1.0, 1.0),
    "deg/s": ("1 / [time]", 0.017453292519943295, 57.29577951308232),
    "Hz": ("1 / [time]", 1.0, 1.0),
    "K": ("[temperature]", 1.0, 1.0),
    "J/kg": ("[length] ** 2 / [time] ** 2", 1.0, 1.0),
    "MJ/kg": ("[length] ** 2 / [time] ** 2", 1000000.0, 1e-06),
    "ft**2": ("[length] ** 2", 0.09290303999999999, 10.763910416709724),
    "m**2": ("[length] ** 2", 1.0, 1.0),
    "J/kg/K": ("[length] ** 2 / [time] ** 2 / [temperature]", 1.0, 1.0),
}
"""The units read without pint, each with its dimension and pint's two conversion factors."""

_PLAIN = re.compile(r"\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s+(\S+)\s*")


def _fast_si(text: str, dim: Dimension) -> float | None:
    """The SI value of ``"<number> <unit>"`` with a unit of :data:`FAST_UNITS` of the dimension.

    None for any other text, which pint then reads (and explains, if it is wrong).
    """
    plain = _PLAIN.fullmatch(text)
    entry = FAST_UNITS.get(plain.group(2)) if plain else None
    if plain is None or entry is None or entry[0] != dim.pint_dimensionality:
        return None
    return float(plain.group(1)) * entry[1]


_SLIPS: Final[dict[str, str]] = {
    "psf": "lbf/ft**2", "PSF": "lbf/ft**2", "NM": "nmi", "Nm": "nmi", "n.mi.": "nmi",
    "n.mi": "nmi", "nmile": "nmi", "gee": "g0", "gs": "g0", "G": "g0", "Gs": "g0",
    "btu": "BTU", "Btus": "BTU", "BTUs": "BTU", "sec": "s", "secs": "s", "kts": "knot",
}
"""Unit spellings that pint does not know (or reads as something else) and what was meant."""

_KNOWN: Final[tuple[str, ...]] = (
    "ft", "m", "km", "nmi", "mi", "kft", "lbf", "N", "kN", "lb", "kg", "slug", "Pa", "kPa",
    "psi", "lbf/ft**2", "BTU/ft**2/s", "W/m**2", "kW/m**2", "g0", "m/s**2", "ft/s**2", "ft/s",
    "m/s", "knot", "s", "min", "h", "deg", "rad", "rad/s", "deg/s", "Hz", "K", "J/kg", "MJ/kg",
    "ft**2", "m**2",
)


def _suggestion(text: str, unknown: str) -> str:
    """``; did you mean ...?`` for a unit name pint does not know, or ""."""
    import difflib

    tail = text.strip().split(None, 1)[1] if len(text.strip().split(None, 1)) == 2 else ""
    meant = _SLIPS.get(tail.strip()) or _SLIPS.get(unknown)
    if meant is None:
        close = difflib.get_close_matches(tail.strip() or unknown, _KNOWN, n=1, cutoff=0.6)
        meant = close[0] if close else None
    return f"; did you mean {meant!r}?" if meant else ""


def _parse(text: str) -> pint.Quantity:
    import pint

    ureg = registry()
    try:
        q: pint.Quantity = ureg.Quantity(_BTU.sub("Btu_it", text.strip()))
    except pint.errors.UndefinedUnitError as exc:
        unknown = str(getattr(exc, "unit_names", "") or "")
        unknown = unknown if isinstance(unknown, str) else ""
        raise UnitError(f"cannot read {short_repr(text)} as a quantity with a unit "
                        f"({str(exc)[:120]}){_suggestion(text, unknown)}") from None
    except (pint.errors.PintError, AttributeError, TypeError, SyntaxError, ValueError) as exc:
        raise UnitError(f"cannot read {short_repr(text)} as a quantity with a unit "
                        f"({str(exc)[:120]})") from None
    return q


def parse_quantity(text: str, dimension: str) -> float:
    """Parse a quantity with a unit and return its SI value.

    Parameters
    ----------
    text
        A number followed by a unit, e.g. ``"2000 lbf/ft**2"``, ``"95.76 kPa"``,
        ``"100 nmi"``, ``"400 BTU/ft**2/s"``, ``"0.103 rad/s"``.
    dimension
        A key of :data:`DIMENSIONS`.

    Returns
    -------
    float
        The value in the dimension's SI unit.

    Raises
    ------
    UnitError
        When the text is not a number with a unit, or its unit is of another dimension.

    Examples
    --------
    >>> round(parse_quantity("2000 lbf/ft**2", "pressure"), 3)
    95760.518
    """
    dim = DIMENSIONS[dimension]
    if not isinstance(text, str):
        raise UnitError(
            f"expected a {dim.name} with a unit, such as {dim.example!r}; "
            f"got the bare value {short_repr(text)}"
        )
    fast = _fast_si(text, dim)
    if fast is not None:
        return fast
    q = _parse(text)
    unit_names = [str(u) for u in q.unit_items()] if hasattr(q, "unit_items") else []
    if dimension == "angle":
        # pint treats angles as dimensionless: demand an explicit angle unit.
        if not q.dimensionless or not any(str(u) in _ANGLE_UNITS for u, _ in q.unit_items()):
            raise UnitError(f"expected an angle with a unit, such as {dim.example!r}; got "
                            f"{short_repr(text)}")
    else:
        if not unit_names or q.dimensionless:
            raise UnitError(
                f"expected a {dim.name} with a unit, such as {dim.example!r}; got "
                f"{short_repr(text)}"
            )
        if q.dimensionality != registry().get_dimensionality(dim.pint_dimensionality):
            hint = ""
            if dimension == "acceleration" and q.dimensionality == registry().get_dimensionality(
                    "[mass]"):
                hint = "; 'g' is the gram: write g0 for standard gravity, such as '1 g0'"
            else:
                meant = _SLIPS.get(text.strip().split(None, 1)[-1].strip())
                hint = f"; did you mean {meant!r}?" if meant else ""
            raise UnitError(
                f"expected a {dim.name} (for example {dim.example!r}); {short_repr(text)} is a "
                f"{q.dimensionality}{hint}"
            )
    value = float(q.to(dim.si_unit).magnitude)
    return value


def magnitude_in(text: str, unit: str) -> float:
    """Return the magnitude of a quantity text in ``unit`` (any unit of the same dimension).

    Examples
    --------
    >>> round(magnitude_in("95.76052 kPa", "lbf/ft**2"), 3)
    2000.0
    """
    import pint

    q = _parse(text)
    try:
        return float(q.to(_parse(f"1 {unit}").units).magnitude)
    except pint.errors.DimensionalityError:
        raise UnitError(f"{short_repr(text)} is not of the dimension of "
                        f"{short_repr(unit)}") from None


def format_quantity(
    value_si: float, dimension: str, unit: str | None = None, digits: int = 6
) -> str:
    """Format an SI value in another unit of the same dimension (the paper's by default).

    Examples
    --------
    >>> format_quantity(95760.518, "pressure")
    '2000 lbf/ft**2'
    """
    dim = DIMENSIONS[dimension]
    target = unit or dim.paper_unit
    if not math.isfinite(value_si):
        return f"{value_si} {target}"
    entry = FAST_UNITS.get(target)
    if entry is not None and entry[0] == dim.pint_dimensionality:
        return f"{value_si * entry[2]:.{digits}g} {target}"
    q = registry().Quantity(value_si, dim.si_unit).to(_BTU.sub("Btu_it", target))
    return f"{q.magnitude:.{digits}g} {target}"
