"""ssto schema: the case file's JSON Schema, with dimensional fields as strings with a unit."""

import json
import re
from pathlib import Path

import yaml
from typer.testing import CliRunner

from ssto_cli.cli import app
from ssto_cli.io.json_schema import QUANTITY_PATTERN
from ssto_cli.io.schema import CaseConfig

ROOT = Path(__file__).resolve().parents[1]
runner = CliRunner()


def _schema() -> dict:
    res = runner.invoke(app, ["schema"])
    assert res.exit_code == 0, res.output
    return json.loads(res.stdout)


def test_schema_is_one_json_object_of_the_case_file():
    schema = _schema()
    assert schema["$schema"].endswith("2020-12/schema")
    assert set(schema["properties"]) == set(CaseConfig.model_fields)
    assert schema["additionalProperties"] is False


def test_dimensional_fields_are_strings_with_their_dimension():
    defs = _schema()["$defs"]
    limit = defs["DynamicPressureLimit"]["properties"]["limit"]
    assert limit["type"] == "string" and limit["x-dimension"] == "pressure"
    rate = defs["GuidanceConfig"]["properties"]["update_rate"]
    assert rate["type"] == "string" and rate["x-dimension"] == "frequency"
    gains = defs["ControllerGainsConfig"]["properties"]
    assert gains["omega_n"]["x-dimension"] == "angular_rate"
    assert defs["InitialConfig"]["properties"]["mach"]["type"] == "number"  # dimensionless


def _dimensional(schema: dict, node: object, value: object, path: str, seen: list) -> None:
    """Check ``value`` (from a case file) against the dimensional parts of ``node``."""
    if not isinstance(node, dict):
        return
    if "$ref" in node:
        node = schema["$defs"][node["$ref"].rsplit("/", 1)[-1]]
    for alt in node.get("anyOf", []):
        _dimensional(schema, alt, value, path, seen)
    if "x-dimension" in node and isinstance(value, str):
        assert re.match(node["pattern"], value), (path, value)
        seen.append(path)
    if isinstance(value, dict):
        for key, sub in value.items():
            _dimensional(schema, node.get("properties", {}).get(key), sub, f"{path}.{key}", seen)


def test_the_paper_case_matches_the_unit_patterns():
    schema = _schema()
    case = yaml.safe_load((ROOT / "configs" / "paper.yaml").read_text())
    seen: list[str] = []
    _dimensional(schema, schema, case, "", seen)
    assert ".constraints.dynamic_pressure.limit" in seen and len(seen) >= 8
    assert not re.match(QUANTITY_PATTERN, "2000")  # a bare number is no quantity


def _keys(node: object) -> set[str]:
    if isinstance(node, list):
        return set().union(*map(_keys, node)) if node else set()
    if not isinstance(node, dict):
        return set()
    return set(node).union(*map(_keys, node.values()))


def test_bounds_use_the_keywords_of_json_schema():
    schema = _schema()
    # pydantic names bounds gt/ge/lt/le where they sit on a union member; JSON Schema does not
    # know those words, and an editor would skip the check
    assert not {"gt", "ge", "lt", "le"} & _keys(schema)
    start = schema["$defs"]["ClimbOutConfig"]["properties"]["start"]["anyOf"]
    assert {"type": "number", "exclusiveMinimum": 0.0} in start
