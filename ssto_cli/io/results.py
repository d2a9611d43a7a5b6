"""Result files: one HDF5 file per run, written whole and atomically, read back the same.

A run (optimize, reduce, guide, ...) produces a :class:`~ssto_cli.results.record.Result`
(re-exported here with the other record types of :mod:`ssto_cli.results`): what kind of run
it was, whether it met its success criteria and why not, named 1-D arrays with units, scalar
key figures, the case text that produced it and provenance (versions, command line, times).
:func:`write_result` writes it to a temporary file next to the target and renames it into
place, so an interrupted run never leaves a half-written file under the final name.

Layout (``format_version`` 2; also in ``docs/cli.md``)::

    /                      attrs: kind, success, status, message, format_version
    /case                  attrs: name, path, sha256, yaml (the case file, verbatim)
    /provenance            attrs: package_version, python, numpy, scipy, casadi, ipopt, h5py,
                                  platform, command_line, start_time (ISO 8601 UTC),
                                  wall_time_s, and any extra (solver options)
    /trajectory/<name>     1-D float64 datasets, attrs: units, description
    /summary/<name>        scalar datasets, attrs: units, description;
    /summary/<name>/<key>  a group of scalars for a per-item figure (max_overshoot)
    /<group>/<name>        further groups of 1-D datasets (e.g. a re-simulation), same attrs

Units are SI strings (``"m"``, ``"kg"``, ``"Pa"``, ``"W/m**2"``, ``"rad"``), ``"g0"`` for
load factors and ``"1"`` for dimensionless values.

Files of an earlier layout are read in today's names (:data:`RENAMED`): format 1 called the
speed V ``velocity``; :func:`read_result` returns it as ``speed``.
"""

from __future__ import annotations

import contextlib
import math
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any, Final

import numpy as np

from ssto_cli.io.outputs import remove_stale_temporaries, temporary_path
from ssto_cli.results.figures import trajectory_key_figures
from ssto_cli.results.quantities import STANDARD_TRAJECTORY
from ssto_cli.results.record import (
    RESERVED_GROUPS,
    CaseRecord,
    Provenance,
    Result,
    Scalar,
    Series,
    Stopwatch,
    SummaryValue,
    collect_provenance,
    ipopt_version,
)

__all__ = [
    "FORMAT_VERSION",
    "RENAMED",
    "RESERVED_GROUPS",
    "STANDARD_TRAJECTORY",
    "CaseRecord",
    "Provenance",
    "Result",
    "ResultFileError",
    "Scalar",
    "Series",
    "Stopwatch",
    "SummaryValue",
    "collect_provenance",
    "ipopt_version",
    "read_result",
    "summary_json",
    "summary_units",
    "trajectory_key_figures",
    "write_result",
]

FORMAT_VERSION: Final[int] = 2
"""Version of the file layout; raised when a name or meaning changes."""

RENAMED: Final[dict[int, dict[str, str]]] = {1: {"velocity": "speed"}}
"""Trajectory arrays renamed since a format version: old name -> today's, by the last version
that used the old name. :func:`read_result` reads older files in today's names."""


def _current_names(arrays: dict[str, Series], version: int) -> dict[str, Series]:
    """``arrays`` of a file of format ``version`` under today's names (order kept)."""
    renamed: dict[str, str] = {}
    for since, names in RENAMED.items():
        if version <= since:
            renamed.update(names)
    return {renamed.get(name, name) if renamed.get(name) not in arrays else name: series
            for name, series in arrays.items()}


class ResultFileError(Exception):
    """A result file that is missing, unreadable or not in this tool's layout."""

    def __init__(self, path: Path | str, message: str) -> None:
        self.path = Path(path)
        self.message = message
        super().__init__(f"{self.path}: {message}")


# --- writing --------------------------------------------------------------------------------
def _attr(value: Any) -> Any:
    if isinstance(value, bool | np.bool_):
        return np.bool_(value)
    return value


def _write_series_group(group: Any, series: Mapping[str, Series]) -> None:
    """Write 1-D datasets with ``units``, ``description`` and the CF ``long_name``.

    A ``time`` array is made the group's dimension scale, so that netCDF readers (xarray with
    h5netcdf) see a time axis instead of ``phony_dim_0``.
    """
    for name, s in series.items():
        ds = group.create_dataset(name, data=s.values)
        ds.attrs["units"] = s.units
        ds.attrs["description"] = s.description
        ds.attrs["long_name"] = s.description or name
    if "time" in series:
        time = group["time"]
        time.make_scale("time")
        for name in series:
            if name != "time":
                group[name].dims[0].attach_scale(time)


def _write_scalar(group: Any, name: str, scalar: Scalar) -> None:
    value = scalar.value
    if isinstance(value, str):
        ds = group.create_dataset(name, data=value)
    elif isinstance(value, bool | np.bool_):
        ds = group.create_dataset(name, data=np.bool_(value))
    elif isinstance(value, int | np.integer):
        ds = group.create_dataset(name, data=np.int64(value))
    else:
        ds = group.create_dataset(name, data=np.float64(value))
    ds.attrs["units"] = scalar.units
    ds.attrs["description"] = scalar.description


def _write_trajectory(h5: Any, result: Result) -> None:
    _write_series_group(h5.create_group("trajectory"), result.arrays)


def _write_summary(h5: Any, result: Result) -> None:
    group = h5.create_group("summary")
    for name, value in result.summary.items():
        if isinstance(value, Scalar):
            _write_scalar(group, name, value)
        else:
            sub = group.create_group(name)
            for key, scalar in value.items():
                _write_scalar(sub, key, scalar)


def _write_all(h5: Any, result: Result) -> None:
    h5.attrs["kind"] = result.kind
    h5.attrs["success"] = np.bool_(result.success)
    h5.attrs["status"] = result.status
    h5.attrs["message"] = result.message
    h5.attrs["format_version"] = np.int64(FORMAT_VERSION)
    case = h5.create_group("case")
    if result.case is not None:
        case.attrs["name"] = result.case.name
        case.attrs["path"] = result.case.path
        case.attrs["sha256"] = result.case.sha256
        case.attrs["yaml"] = result.case.yaml
        case.attrs["digest"] = result.case.digest
        case.attrs["vehicle"] = result.case.vehicle
    prov = h5.create_group("provenance")
    if result.provenance is not None:
        p = result.provenance
        for key in ("package_version", "python", "numpy", "scipy", "casadi", "ipopt", "h5py",
                    "platform", "command_line", "start_time", "code_digest"):
            prov.attrs[key] = getattr(p, key)
        prov.attrs["wall_time_s"] = np.float64(p.wall_time_s)
        for key, value in p.extra.items():
            prov.attrs[key] = value
    _write_trajectory(h5, result)
    _write_summary(h5, result)
    for name, series in result.groups.items():
        _write_series_group(h5.create_group(name), series)


def write_result(path: Path | str, result: Result, *, overwrite: bool = True) -> Path:
    """Write a result to one HDF5 file, atomically.

    The file is written to ``.<name>.tmp-<host>-<pid>`` in the target's directory, flushed to
    disk and renamed into place; if anything fails the temporary file is removed and no file
    appears under ``path``. Temporaries of ``path`` that processes killed while writing left
    behind are removed first (:func:`ssto_cli.io.outputs.remove_stale_temporaries`).

    Parameters
    ----------
    path
        The result file to create. Its directory must exist.
    result
        What to write.
    overwrite
        If False, an existing file at ``path`` is never replaced: ``FileExistsError`` is
        raised (the check and the rename are one atomic step where the file system has hard
        links).

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    FileExistsError
        ``overwrite`` is False and ``path`` exists.
    ValueError
        The result does not fit the layout (see :meth:`Result.check`).
    OSError
        The directory is missing or not writable.
    """
    import h5py

    path = Path(path)
    result.check()
    if not overwrite and path.exists():
        raise FileExistsError(f"{path} exists")
    remove_stale_temporaries(path)
    tmp = temporary_path(path)
    try:
        with h5py.File(tmp, "w") as h5:
            _write_all(h5, result)
        with open(tmp, "rb+") as fh:
            os.fsync(fh.fileno())
        if overwrite:
            os.replace(tmp, path)
        else:
            try:
                os.link(tmp, path)  # fails if path exists: no silent overwrite
            except FileExistsError:
                raise
            except OSError:
                if path.exists():
                    raise FileExistsError(f"{path} exists") from None
                os.replace(tmp, path)
    finally:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()
    return path


# --- reading --------------------------------------------------------------------------------
def _py(value: Any) -> Any:
    if isinstance(value, bytes):
        return value.decode("utf-8")
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.floating):
        return float(value)
    if isinstance(value, np.ndarray) and value.shape == ():
        return _py(value[()])
    return value


class _Damaged(Exception):
    """A part of a result file that is not in the layout (the message says which)."""


def _text(value: Any, where: str) -> str:
    value = _py(value)
    if not isinstance(value, str):
        raise _Damaged(f"{where} is a {type(value).__name__}; expected text")
    return value


def _group(h5: Any, name: str) -> Any:
    import h5py

    item = h5.get(name)
    if not isinstance(item, h5py.Group):
        raise _Damaged(f"/{name} is {'missing' if item is None else 'not a group'}")
    return item


def _read_series_group(group: Any) -> dict[str, Series]:
    import h5py

    out = {}
    for name, ds in group.items():
        where = f"{group.name}/{name}"
        if not isinstance(ds, h5py.Dataset) or ds.ndim != 1:
            raise _Damaged(f"{where} is not a 1-D array")
        values = ds[()]
        if not (np.issubdtype(values.dtype, np.number) or values.dtype == np.bool_):
            raise _Damaged(f"{where} holds {values.dtype}; expected numbers")
        out[name] = Series(values, _text(ds.attrs.get("units", ""), f"{where} units"),
                           _text(ds.attrs.get("description", ""), f"{where} description"))
    if len({s.values.size for s in out.values()}) > 1:
        raise _Damaged(f"the arrays of {group.name} differ in length")
    return out


def _read_scalar(ds: Any) -> Scalar:
    import h5py

    if not isinstance(ds, h5py.Dataset) or ds.shape != ():
        raise _Damaged(f"{ds.name} is not a single value")
    value = _py(ds[()])
    if not isinstance(value, str | bool | int | float):
        raise _Damaged(f"{ds.name} holds a {type(value).__name__}; expected a number or text")
    return Scalar(value, _text(ds.attrs.get("units", ""), f"{ds.name} units"),
                  _text(ds.attrs.get("description", ""), f"{ds.name} description"))


def read_result(path: Path | str) -> Result:
    """Read a result file written by :func:`write_result`, checking its layout.

    Every part is read and checked (groups where groups belong, 1-D numeric arrays of one
    length, single values in the summary, text attributes), so that a damaged file is
    refused here rather than failing in whatever reads it next.

    Raises
    ------
    ResultFileError
        The file is missing, is not HDF5, is not in this tool's layout, or is damaged.
    """
    import h5py

    path = Path(path)
    if not path.exists():
        raise ResultFileError(path, "no such file; expected a result file (.h5) of a run")
    if path.is_dir():
        raise ResultFileError(path, "is a directory; expected a result file (.h5) of a run")
    try:
        h5 = h5py.File(path, "r")
    except OSError as exc:
        raise ResultFileError(path, f"cannot be read as HDF5 ({_short(exc)})") from None
    try:
        with h5:
            return _read_layout(h5, path)
    except ResultFileError:
        raise
    except _Damaged as exc:
        raise ResultFileError(path, f"is not in the layout of a result file: {exc}; expected "
                              "a file written by ssto (it may be damaged)") from None
    except Exception as exc:  # noqa: BLE001 - h5py raises many kinds on damaged bytes
        raise ResultFileError(path, f"is damaged: reading it failed ({type(exc).__name__}: "
                              f"{_short(exc)})") from None


def _short(exc: BaseException, limit: int = 160) -> str:
    text = " ".join(str(exc).split())
    return text if len(text) <= limit else text[:limit - 3] + "..."


def _read_layout(h5: Any, path: Path) -> Result:
    import h5py

    attrs = {k: _py(v) for k, v in h5.attrs.items()}
    if "kind" not in attrs or "format_version" not in attrs:
        raise ResultFileError(
            path, "is HDF5 but not an ssto result file (no 'kind'/'format_version' attrs)"
        )
    version = attrs["format_version"]
    if isinstance(version, bool) or not isinstance(version, int):
        raise _Damaged("the format_version attribute is not a whole number")
    if version > FORMAT_VERSION:
        raise ResultFileError(
            path, f"has format_version {version}; this version of the tool reads up to "
            f"{FORMAT_VERSION}"
        )
    kind = _text(attrs["kind"], "the kind attribute")
    if not kind:
        raise _Damaged("the kind attribute is empty")
    c = {k: _py(v) for k, v in _group(h5, "case").attrs.items()}
    case = None
    if "sha256" in c:
        case = CaseRecord(**{k: _text(c.get(k, ""), f"/case {k}")
                             for k in ("name", "sha256", "yaml", "path", "digest",
                                       "vehicle")})
    p = {k: _py(v) for k, v in _group(h5, "provenance").attrs.items()}
    provenance = None
    if "start_time" in p:
        names = ("package_version", "python", "numpy", "scipy", "casadi", "ipopt", "h5py",
                 "platform", "command_line", "start_time", "code_digest")
        wall = p.pop("wall_time_s", math.nan)
        if isinstance(wall, bool) or not isinstance(wall, int | float):
            raise _Damaged("/provenance wall_time_s is not a number")
        provenance = Provenance(
            **{n: _text(p.pop(n, ""), f"/provenance {n}") for n in names},
            wall_time_s=float(wall),
            extra={k: str(v) for k, v in p.items()},
        )
    arrays = _current_names(_read_series_group(_group(h5, "trajectory")), version)
    summary: dict[str, SummaryValue] = {}
    for name, item in _group(h5, "summary").items():
        if isinstance(item, h5py.Group):
            summary[name] = {k: _read_scalar(ds) for k, ds in item.items()}
        else:
            summary[name] = _read_scalar(item)
    groups = {}
    for name, item in h5.items():
        if name in RESERVED_GROUPS:
            continue
        if not isinstance(item, h5py.Group):
            raise _Damaged(f"/{name} is not a group of arrays")
        groups[name] = _read_series_group(item)
    success = attrs.get("success", False)
    if not isinstance(success, bool | int):
        raise _Damaged("the success attribute is not true or false")
    return Result(
        kind=kind,
        success=bool(success),
        message=_text(attrs.get("message", ""), "the message attribute"),
        status=_text(attrs.get("status", ""), "the status attribute"),
        arrays=arrays,
        summary=summary,
        case=case,
        provenance=provenance,
        groups=groups,
    )


# --- JSON -----------------------------------------------------------------------------------
_TRAJECTORY_KEYS: Final[tuple[str, ...]] = (
    "fuel_to_mach21_kg",
    "max_dynamic_pressure_pa",
    "max_heating_w_m2",
    "max_axial_load_g",
    "max_normal_load_g",
)


def _json_value(value: Any) -> Any:
    value = _py(value)
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def summary_json(result: Result, path: Path | str | None = None) -> dict[str, Any]:
    """Return the ``show --json`` object of a result (keys in ``docs/cli.md``; SI values).

    Always ``kind``, ``success``, ``status``, ``message``, ``case`` (``name``, ``sha256``,
    ``path``), ``wall_time_s``, ``format_version``; ``file`` when ``path`` is given; with a
    trajectory, ``fuel_to_mach21_kg``, ``max_dynamic_pressure_pa``, ``max_heating_w_m2``,
    ``max_axial_load_g``, ``max_normal_load_g``; then every other summary figure (a group of
    figures becomes an object); last ``units``, the units of each figure under its key
    (:func:`summary_units`). Non-finite numbers become ``null``.
    """
    out: dict[str, Any] = {
        "kind": result.kind,
        "success": bool(result.success),
        "status": result.status,
        "message": result.message,
        "case": (
            {"name": result.case.name, "sha256": result.case.sha256, "path": result.case.path,
             "digest": result.case.digest}
            if result.case is not None else None
        ),
        "wall_time_s": (
            _json_value(result.provenance.wall_time_s) if result.provenance is not None else None
        ),
        "code_digest": result.provenance.code_digest if result.provenance is not None else None,
        "format_version": FORMAT_VERSION,
    }
    if path is not None:
        out["file"] = str(path)
    out["inputs"] = case_inputs(result)
    if result.arrays:
        for key in _TRAJECTORY_KEYS:
            value = result.summary.get(key)
            out[key] = _json_value(value.value) if isinstance(value, Scalar) else None
    for key, value in result.summary.items():
        if key in out:
            continue
        if key == "switches" and isinstance(value, Scalar):  # "what at M 4.95; ..."
            text = str(value.value)
            out[key] = [part for part in text.split("; ") if part] if text else []
        elif isinstance(value, Scalar):
            out[key] = _json_value(value.value)
        else:
            out[key] = {k: _json_value(s.value) for k, s in value.items()}
    out["units"] = summary_units(result)
    return out


def summary_units(result: Result) -> dict[str, Any]:
    """The ``units`` of ``show --json``: each figure's units under its key.

    A group's units are an object (``"max_overshoot": {"heating": "1", ...}``).

    ``"1"`` is a dimensionless ratio: an overshoot is a fraction of its limit (0.02 for 2 %),
    never a percent; ``""`` marks text and truth values.
    """
    units: dict[str, Any] = {"wall_time_s": "s"}
    for key, value in result.summary.items():
        units[key] = (value.units if isinstance(value, Scalar)
                      else {k: s.units for k, s in value.items()})
    return units


def case_inputs(result: Result) -> dict[str, Any] | None:
    """Return the inputs of the case a result records, in SI.

    Each limit (None where the case leaves it off), the orbit, the atmosphere edge, the final
    Mach number and the initial mass and Mach number; None when the result holds no case
    record or the record does not validate any more.
    """
    if result.case is None or not result.case.yaml:
        return None
    from pydantic import ValidationError

    from ssto_cli.io.cases import CaseError, read_yaml_mapping
    from ssto_cli.io.schema import CaseConfig
    from ssto_cli.model.constants import G0

    try:
        config = CaseConfig.model_validate(read_yaml_mapping(result.case.yaml,
                                                             result.case.path or "case"))
    except (CaseError, ValidationError):
        return None
    c, t, ic = config.constraints, config.target, config.initial
    limits = {name: (getattr(c, name).limit if getattr(c, name).enabled else None)
              for name in ("dynamic_pressure", "axial_load", "normal_load", "heating")}
    mass = ic.mass if ic.mass is not None else (ic.weight / G0 if ic.weight is not None else None)
    return {
        "limits": limits,
        "limit_units": {"dynamic_pressure": "Pa", "axial_load": "g0", "normal_load": "g0",
                        "heating": "W/m**2"},
        "orbit_altitude_m": t.orbit_altitude,
        "atmosphere_edge_m": t.atmosphere_edge,
        "final_mach": t.final_mach,
        "initial_mach": ic.mach,
        "initial_mass_kg": mass,
    }
