"""Unit strings: the table read without pint gives pint's values, bit for bit."""

import subprocess
import sys
from pathlib import Path

import pytest

from ssto_cli.model import units
from ssto_cli.model.units import DIMENSIONS, FAST_UNITS, UnitError, format_quantity, parse_quantity

ROOT = Path(__file__).resolve().parents[1]
VALUES = ("0", "1", "2000", "-2", "0.103", "1.5e3", "3.7e-05", "280000", "13553.2", ".5",
          "123456.789", "1E2")


def _dimensions_of(unit: str) -> list[str]:
    return [name for name, d in DIMENSIONS.items() if d.pint_dimensionality == FAST_UNITS[unit][0]]


def _by_pint(text: str, dimension: str) -> float:
    return float(units._parse(text).to(DIMENSIONS[dimension].si_unit).magnitude)


@pytest.mark.parametrize("unit", sorted(FAST_UNITS))
def test_fast_units_read_as_pint_reads_them(unit):
    dims = _dimensions_of(unit)
    assert dims, unit
    for dimension in dims:
        for number in VALUES:
            text = f"{number} {unit}"
            assert parse_quantity(text, dimension) == _by_pint(text, dimension), text


@pytest.mark.parametrize("unit", sorted(FAST_UNITS))
def test_fast_units_format_as_pint_formats_them(unit):
    for dimension in _dimensions_of(unit):
        si = DIMENSIONS[dimension].si_unit
        for value in (0.0, 1.0, 95760.518, 4.5426e6, -0.017, 1.0 / 3.0):
            q = units.registry().Quantity(value, si).to(units._BTU.sub("Btu_it", unit))
            expected = f"{q.magnitude:.17g} {unit}"
            assert format_quantity(value, dimension, unit, digits=17) == expected


def test_other_text_goes_to_pint():
    assert parse_quantity("2000 lbf / ft**2", "pressure") == parse_quantity("2000 lbf/ft**2",
                                                                            "pressure")
    assert parse_quantity("1 mile", "length") == 1609.344
    assert parse_quantity("0 degC", "temperature") == 273.15
    with pytest.raises(UnitError, match="expected a pressure"):
        parse_quantity("2000 ft", "pressure")
    with pytest.raises(UnitError, match="'g' is the gram"):
        parse_quantity("1 g", "acceleration")
    with pytest.raises(UnitError, match="expected an angle"):
        parse_quantity("2 rad/s", "angle")


def test_loading_a_case_imports_neither_pint_nor_scipy_stats():
    code = ("import sys; from ssto_cli.io.cases import load_case; load_case(sys.argv[1]);"
            "print(sorted(m for m in ('pint', 'scipy.stats') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code, str(ROOT / "configs" / "paper-qaQ.yaml")],
                         capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
