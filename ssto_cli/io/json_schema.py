"""The JSON Schema of a case file, for editors that check YAML as it is written.

Generated from the pydantic model of the case file (:class:`ssto_cli.io.schema.CaseConfig`),
so it cannot drift from what ``ssto validate`` accepts, except where a check needs the models
(a vehicle file's content, the initial altitude). A dimensional field is a string holding a
number and a unit of its dimension (``"2000 lbf/ft**2"``): the schema says so, with the
dimension (``x-dimension``), its SI unit and an example, where pydantic alone would call it a
number (the SI float the field holds once read).
"""

from __future__ import annotations

from typing import Any

from pydantic import BaseModel
from pydantic.json_schema import GenerateJsonSchema, JsonSchemaValue
from pydantic_core import core_schema

from ssto_cli.model.units import DIMENSIONS

__all__ = ["QUANTITY_PATTERN", "case_json_schema", "file_json_schema"]

QUANTITY_PATTERN = r"^\s*[-+]?(\d+(\.\d*)?|\.\d+)([eE][-+]?\d+)?\s*[^\s\d.+-].*$"
"""A number followed by a unit (``"354000 ft"``, ``"1 g0"``, ``"-0.5 deg"``)."""


class _UnitStrings(GenerateJsonSchema):
    """Dimensional fields as strings with a unit, as the case file writes them."""

    def function_before_schema(self, schema: core_schema.BeforeValidatorFunctionSchema
                               ) -> JsonSchemaValue:
        dimension = getattr(schema["function"]["function"], "dimension", None)
        if dimension is None:
            return super().function_before_schema(schema)
        d = DIMENSIONS[dimension]
        return {"type": "string", "pattern": QUANTITY_PATTERN, "x-dimension": d.name,
                "description": f"a {d.name.replace('_', ' ')} with its unit, such as "
                               f"'{d.example}' (held in {d.si_unit})"}


_BOUNDS = {"gt": "exclusiveMinimum", "ge": "minimum", "lt": "exclusiveMaximum",
           "le": "maximum"}
"""pydantic's names of a number's bounds -> JSON Schema's. pydantic writes its own where a
bound sits on a union member (``start: "slow-end" | a positive number``)."""


def _standard_bounds(node: Any) -> Any:
    """``node`` with pydantic's bound keywords (``gt``, ...) as JSON Schema's, recursively."""
    if isinstance(node, list):
        return [_standard_bounds(item) for item in node]
    if not isinstance(node, dict):
        return node
    numeric = node.get("type") in ("number", "integer")
    return {(_BOUNDS[k] if numeric and k in _BOUNDS and not isinstance(v, dict | list) else k):
            _standard_bounds(v) for k, v in node.items()}


def file_json_schema(model: type[BaseModel], title: str) -> dict[str, Any]:
    """The JSON Schema (draft 2020-12) of a file checked by ``model``, as a JSON-ready mapping."""
    schema = _standard_bounds(model.model_json_schema(schema_generator=_UnitStrings))
    return {"$schema": "https://json-schema.org/draft/2020-12/schema", **schema, "title": title}


def case_json_schema() -> dict[str, Any]:
    """The case file's JSON Schema (draft 2020-12), as a JSON-ready mapping."""
    from ssto_cli.io.schema import CaseConfig

    return file_json_schema(CaseConfig, "ssto-cli case file")
