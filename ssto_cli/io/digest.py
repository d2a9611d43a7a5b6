"""Content digests that do not depend on how a case or vehicle is spelled or where it lives.

A digest is the SHA-256 of the canonical JSON (sorted keys, SI values as the schemas hold
them) of a checked configuration, so ``"1 g0"`` and ``"9.80665 m/s**2"`` give the same digest
while a changed limit gives another. Names and descriptions are left out: they label a case
or vehicle, they do not change what is computed. Values equal to the schema's defaults are
left out too (a field given at its default value is the same case as the field left out),
so a field that a later version of the tool adds, with a default, changes no digest.
``ssto compare`` uses the vehicle digest to tell whether two results flew the same vehicle;
``ssto sweep`` names each case's result file by the case digest, so a rerun finds the cases
it has already run.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Any

__all__ = ["canonical_case", "canonical_digest", "case_digest", "vehicle_digest"]

_LABELS = frozenset({"name", "description"})


def canonical_digest(data: Any) -> str:
    """Hex SHA-256 of the canonical JSON of ``data`` (sorted keys, no spaces)."""
    text = json.dumps(data, sort_keys=True, separators=(",", ":"), allow_nan=True, default=str)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def vehicle_digest(vehicle: Any, case_path: Path | str, *, defaults: bool = False) -> str:
    """Digest of a case's vehicle section: the checked vehicle, whether a file or inline.

    Parameters
    ----------
    vehicle
        The ``vehicle`` of a :class:`ssto_cli.io.schema.CaseConfig`: a ``VehicleFile`` or an
        inline mapping.
    case_path
        The case file's path; a vehicle file is resolved against its directory.
    defaults
        Keep the values at the schema's defaults (for :func:`case_digest`: a changed default
        changes what is computed).

    Returns
    -------
    str
        ``sha256:<hex>`` of the checked vehicle configuration without its name and
        description; for a vehicle file that cannot be read, ``file:<name>``; for an inline
        vehicle that does not validate, the digest of the mapping as written.
    """
    from pydantic import ValidationError

    from ssto_cli.io import vehicle_config as vc
    from ssto_cli.io.schema import VehicleFile

    try:
        if isinstance(vehicle, VehicleFile):
            path = Path(case_path).parent / vehicle.file
            if not path.is_file():
                return f"file:{Path(vehicle.file).name}"
            config = vc.load_vehicle_file(path)
        else:
            config = vc.VehicleConfig.model_validate(vehicle)
    except (ValidationError, OSError, ValueError, TypeError):
        if isinstance(vehicle, VehicleFile):
            return f"file:{Path(vehicle.file).name}"
        return "sha256:" + canonical_digest(vehicle)
    dumped = {k: v for k, v in config.model_dump(mode="json",
                                                 exclude_defaults=not defaults).items()
              if k not in _LABELS}
    return "sha256:" + canonical_digest(dumped)


def canonical_case(config: Any, case_path: Path | str, *, defaults: bool = True
                   ) -> dict[str, Any]:
    """A checked case as digested: its JSON dump without the labels, the vehicle by its digest.

    Parameters
    ----------
    config
        A checked :class:`ssto_cli.io.schema.CaseConfig`.
    case_path
        The case file's path (a vehicle file is resolved against its directory).
    defaults
        Keep the values at the schema's defaults, the vehicle's included (:func:`case_digest`);
        without them, the case as it was asked for (the sweep's case ids).
    """
    dumped = {k: v for k, v in config.model_dump(mode="json", exclude_defaults=not defaults
                                                 ).items() if k not in _LABELS}
    dumped["vehicle"] = vehicle_digest(config.vehicle, case_path, defaults=defaults)
    return dumped


def case_digest(config: Any, case_path: Path | str) -> str:
    """Digest of the resolved case with every default filled in: what a run computes.

    Unlike the sweep's case ids (values at their defaults left out, so that an id names the
    case as it was asked for), every field counts here, the defaults included, and the
    vehicle with its own defaults: a result whose recorded digest differs from this one was
    computed for another case, if only because a default changed. ``config`` and
    ``case_path`` as for :func:`canonical_case`; returns ``sha256:<hex>``.
    """
    return "sha256:" + canonical_digest(canonical_case(config, case_path))
