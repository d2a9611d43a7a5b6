"""The case-file model: pydantic classes that check a case and turn it into SI dataclasses.

A case file has the sections ``name``, ``description``, ``vehicle``, ``initial``,
``constraints``, ``target``, ``controls``, ``guidance`` and ``numerics`` (reference and
defaults in ``docs/cli.md``). Every section forbids unknown keys, so a misspelt key is an error,
not a silently ignored setting.

Every dimensional value is a string with a unit (``"2000 lbf/ft**2"``, ``"100 nmi"``,
``"0 deg"``), read by :func:`ssto_cli.model.units.parse_quantity` and held here already in
SI; a bare number for a dimensional value is an error naming the dimension it wants.
Dimensionless values (Mach number, damping ratio, tolerance, counts) are bare numbers. Load
limits are written as accelerations (``"1 g0"``) and held as load factors in g0.

``CaseConfig.to_domain`` resolves what needs the models (the vehicle file, the altitude at
which the initial dynamic pressure is met) and returns the frozen dataclasses of
:mod:`ssto_cli.model.case`. Problems found there are raised as :class:`CaseFieldError`, naming the
dotted field, the way :func:`validation_problems` names the fields of a pydantic error.
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterable
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import (
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Discriminator,
    Field,
    StrictBool,
    Tag,
    ValidationError,
    field_validator,
    model_validator,
)
from pydantic_core import PydanticCustomError

from ssto_cli.io.dispersions import DispersionsConfig
from ssto_cli.io.quantities import quantity_parser
from ssto_cli.model.constants import G0
from ssto_cli.model.units import format_quantity, parse_quantity, short_repr

__all__ = [
    "MAX_FINAL_MACH",
    "MAX_ITERATIONS_LIMIT",
    "MAX_ORBIT_ALTITUDE",
    "MAX_MESH_NODES",
    "MAX_REFINEMENTS_LIMIT",
    "MAX_UPDATE_RATE_HZ",
    "CaseConfig",
    "CaseFieldError",
    "ConstraintsConfig",
    "ControlsConfig",
    "ControllerGainsConfig",
    "GuidanceConfig",
    "InitialConfig",
    "NumericsConfig",
    "TargetConfig",
    "VehicleFile",
    "short_repr",
    "validation_problems",
]

MAX_MESH_NODES = 5000
"""Largest first mesh accepted. A 5000-node Hermite-Simpson mesh of the 5-state ascent already
has about 50,000 NLP variables; more is a typo or a request for hours of IPOPT."""

MAX_ITERATIONS_LIMIT = 100_000
"""Largest IPOPT iteration limit accepted (a converging solve of this problem takes hundreds)."""

MAX_REFINEMENTS_LIMIT = 50
"""Largest number of mesh-refinement passes accepted."""

MAX_FINAL_MACH = 30.0
"""Largest target.final_mach accepted. The circular orbital speed at the edge of the
atmosphere (7.84 km/s at 108 km) is Mach 25-28 at the US 1976 speeds of sound of 280-310 m/s
between 90 and 110 km; fuel counted to Mach 30 already asks for more than orbital speed."""

MAX_ORBIT_ALTITUDE = 35_786_000.0
"""Largest target.orbit_altitude (and atmosphere_edge) accepted, m: the geostationary
altitude, the highest Earth orbit in common use. Higher orbits than the vehicle can reach
(2000 n.mi., say) are accepted and fail with exit code 1; a value past this is a slip."""

MAX_UPDATE_RATE_HZ = 1000.0
"""Largest guidance update rate accepted: a closed-loop flight of some 1000 s at more than
1 kHz means millions of guidance cycles for no gain over the fast loop's 1 rad/s."""


# --- errors ---------------------------------------------------------------------------------
class CaseFieldError(ValueError):
    """Problems with named fields of a case, found after the schema check.

    Parameters
    ----------
    problems
        ``(field, message)`` pairs; ``field`` is a dotted path such as
        ``"initial.dynamic_pressure"``.
    file
        The file the problems are in, when it is not the case file itself (a vehicle file).
    """

    def __init__(self, problems: Iterable[tuple[str, str]], file: Path | None = None) -> None:
        self.problems: list[tuple[str, str]] = list(problems)
        self.file = file
        super().__init__("; ".join(f"{f}: {m}" for f, m in self.problems))


_TAGS = frozenset({"vehicle-file", "vehicle-inline", "sweep-list", "sweep-range", "[key]"})
"""Tags of tagged unions (left out of dotted field names)."""

_MESSAGES: dict[str, str] = {
    "float_type": "expected a number",
    "float_parsing": "expected a number",
    "finite_number": "expected a finite number",
    "int_type": "expected a whole number",
    "int_parsing": "expected a whole number",
    "int_from_float": "expected a whole number",
    "bool_type": "expected true or false",
    "bool_parsing": "expected true or false",
    "string_type": "expected text",
    "model_type": "expected a mapping (indented 'key: value' lines)",
    "model_attributes_type": "expected a mapping (indented 'key: value' lines)",
    "dict_type": "expected a mapping (indented 'key: value' lines)",
    "list_type": "expected a list",
    "tuple_type": "expected a list",
}


_BOUNDS = frozenset({
    "literal_error", "greater_than", "less_than", "greater_than_equal", "less_than_equal",
    "too_short", "too_long", "string_too_short", "string_too_long",
})


def _dotted(loc: tuple[int | str, ...]) -> str:
    parts: list[str] = []
    for item in loc:
        if item in _TAGS:
            continue
        if isinstance(item, int):
            parts.append(f"[{item}]")
        else:
            parts.append(("." if parts else "") + str(item))
    return "".join(parts) or "(top level)"


_short = short_repr


def _walk(model: type[BaseModel], loc: tuple[int | str, ...]) -> Any:
    """Return the model class or field info that ``loc`` names, or None."""
    current: Any = model
    info: Any = None
    for item in loc:
        if item in _TAGS or isinstance(item, int):
            continue
        fields = getattr(current, "model_fields", None)
        if not fields or item not in fields:
            return None
        info = fields[item]
        current = _model_in(info.annotation)
    return current if info is None else (current, info)


def _allowed_keys(model: type[BaseModel], loc: tuple[int | str, ...]) -> list[str] | None:
    """Keys the model at ``loc`` (the location of the unknown key's parent) accepts."""
    found = _walk(model, loc)
    current = found[0] if isinstance(found, tuple) else found
    fields = getattr(current, "model_fields", None)
    return sorted(fields) if fields else None


def _description(model: type[BaseModel], loc: tuple[int | str, ...]) -> str | None:
    found = _walk(model, loc)
    if isinstance(found, tuple):
        return found[1].description
    return None


def _model_in(annotation: Any) -> type[BaseModel] | None:
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return annotation
    for arg in getattr(annotation, "__args__", ()) or ():
        found = _model_in(arg)
        if found is not None:
            return found
    return None


def validation_problems(
    exc: ValidationError, model: type[BaseModel] | None = None, prefix: str = ""
) -> list[tuple[str, str]]:
    """Turn a pydantic ``ValidationError`` into ``(dotted field, message)`` pairs.

    Parameters
    ----------
    exc
        The error raised by ``model_validate``.
    model
        The model that was validated, to list the accepted keys when a key is unknown.
    prefix
        Dotted path to put before every field (``"vehicle"`` for an inline vehicle).

    Returns
    -------
    list of tuple of str
        One pair per problem, in the order pydantic found them.
    """
    problems: list[tuple[str, str]] = []
    for err in exc.errors(include_url=False):
        loc = tuple(err.get("loc", ()))
        kind = err.get("type", "")
        field = _dotted(loc)
        if prefix:
            field = prefix if field == "(top level)" else f"{prefix}.{field}"
        if kind == "extra_forbidden":
            allowed = _allowed_keys(model, loc[:-1]) if model is not None else None
            message = "unknown key"
            if allowed:
                message += "; expected one of " + ", ".join(allowed)
        elif kind == "missing" and not (loc and isinstance(loc[-1], int)):
            message = "required key is missing"
            described = _description(model, loc) if model is not None else None
            if described:
                message += f"; expected {described}"
        elif kind in _MESSAGES:
            message = _MESSAGES[kind] + f"; got {_short(err.get('input'))}"
        elif kind == "missing":
            message = f"the list is too short: item {int(loc[-1]) + 1} is missing"
        elif kind == "too_short" and err.get("ctx", {}).get("actual_length") == 0 and (
                ctx_type := err["ctx"].get("field_type")) in ("List", "Dictionary"):
            message = ("the list is empty; expected at least one value" if ctx_type == "List"
                       else "the mapping is empty; expected at least one entry")
        elif kind == "value_error":
            message = str(err.get("msg", "")).removeprefix("Value error, ")
        elif kind == "string_pattern_mismatch" and model is not None and (
                described := _description(model, loc)):
            message = f"expected {described}; got {_short(err.get('input'))}"
        elif kind in _BOUNDS:
            message = str(err.get("msg", kind))
            for lead in ("Input should be ", "Tuple should have ", "List should have ",
                         "Dictionary should have ", "String should have "):
                message = message.removeprefix(lead)
            message = "expected " + message.replace(" after validation", "")
            message += f"; got {_short(err.get('input'))}"
        else:
            message = str(err.get("msg", kind))
        problems.append((field, message))
    return problems


# --- quantities -----------------------------------------------------------------------------
_ANGLE_UNIT = re.compile(r"\b(rad|radian|radians|deg|degree|degrees)\b")


_quantity = quantity_parser


def _angular_rate(value: Any) -> float:
    si = _quantity("angular_rate", positive=True)(value)
    if not _ANGLE_UNIT.search(str(value)):
        # 1 Hz and 1 rad/s are the same to pint; a natural frequency in Hz is off by 2 pi.
        raise PydanticCustomError(
            "angular_rate_unit",
            "expected an angular rate in an angle per time, such as '0.103 rad/s'; got {text}"
            " (a rate in Hz or 1/s would be ambiguous by a factor of 2 pi)",
            {"text": short_repr(value)},
        )
    return si


_angular_rate.dimension = "angular_rate"  # type: ignore[attr-defined]  # for io.json_schema


def _frequency(value: Any) -> float:
    si = _quantity("frequency", positive=True)(value)
    if _ANGLE_UNIT.search(str(value)):
        raise PydanticCustomError(
            "frequency_unit",
            "expected a frequency in Hz (updates per second), such as '10 Hz'; got {text}",
            {"text": short_repr(value)},
        )
    return si


_frequency.dimension = "frequency"  # type: ignore[attr-defined]


Length = Annotated[float, BeforeValidator(_quantity("length"))]
PositiveLength = Annotated[float, BeforeValidator(_quantity("length", positive=True))]
NonNegativeLength = Annotated[float, BeforeValidator(_quantity("length", nonnegative=True))]
PositiveMass = Annotated[float, BeforeValidator(_quantity("mass", positive=True))]
PositiveForce = Annotated[float, BeforeValidator(_quantity("force", positive=True))]
PositivePressure = Annotated[float, BeforeValidator(_quantity("pressure", positive=True))]
PositiveHeatFlux = Annotated[float, BeforeValidator(_quantity("heat_flux", positive=True))]
LoadFactor = Annotated[
    float, BeforeValidator(_quantity("acceleration", positive=True, scale=G0))
]
"""An acceleration string (``"3 g0"``) held as a load factor in g0."""
Angle = Annotated[float, BeforeValidator(_quantity("angle"))]
AngularRate = Annotated[float, BeforeValidator(_angular_rate)]
Frequency = Annotated[float, BeforeValidator(_frequency)]
PositiveDuration = Annotated[float, BeforeValidator(_quantity("time", positive=True))]
NonNegativeDuration = Annotated[float, BeforeValidator(_quantity("time", nonnegative=True))]
def _not_bool(value: Any) -> Any:
    # YAML reads yes/no/true/false as booleans; pydantic would take them for 1 and 0.
    if isinstance(value, bool):
        raise PydanticCustomError("bool_number", "expected a number; got {text}",
                                  {"text": short_repr(value)})
    return value


PositiveNumber = Annotated[float, BeforeValidator(_not_bool),
                           Field(gt=0.0, allow_inf_nan=False)]
Count = Annotated[int, BeforeValidator(_not_bool)]


# --- sections -------------------------------------------------------------------------------
class _Section(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class VehicleFile(_Section):
    """A reference to a vehicle file (``configs/vehicles/*.yaml``).

    Parameters
    ----------
    file
        Path of the vehicle file, relative to the directory of the case file.
    """

    file: str = Field(min_length=1)


def _vehicle_kind(value: Any) -> str | None:
    if isinstance(value, dict):
        return "vehicle-file" if "file" in value else "vehicle-inline"
    if isinstance(value, VehicleFile):
        return "vehicle-file"
    return None


VehicleSection = Annotated[
    Annotated[VehicleFile, Tag("vehicle-file")] | Annotated[dict[str, Any], Tag("vehicle-inline")],
    Discriminator(
        _vehicle_kind,
        custom_error_type="vehicle_section",
        custom_error_message=(
            "expected either 'file: vehicles/NAME.yaml' or an inline vehicle mapping"
        ),
    ),
]


class InitialConfig(_Section):
    """The state at the start of the ascent.

    Give the Mach number, exactly one of ``dynamic_pressure`` (the altitude is then where the
    standard atmosphere meets it at that Mach number) or ``altitude``, exactly one of
    ``weight`` or ``mass``, and the flight-path angle (default ``"0 deg"``).
    """

    mach: PositiveNumber = Field(description="the Mach number, a bare number such as 3.0")
    dynamic_pressure: PositivePressure | None = None
    altitude: NonNegativeLength | None = None
    weight: PositiveForce | None = None
    mass: PositiveMass | None = None
    flight_path_angle: Angle = 0.0

    @model_validator(mode="after")
    def _exactly_one(self) -> InitialConfig:
        if (self.dynamic_pressure is None) == (self.altitude is None):
            raise PydanticCustomError(
                "initial_altitude",
                "give exactly one of dynamic_pressure (such as '2000 lbf/ft**2') or altitude "
                "(such as '13.5 km')",
            )
        if (self.weight is None) == (self.mass is None):
            raise PydanticCustomError(
                "initial_mass",
                "give exactly one of weight (such as '280000 lbf') or mass (such as '8703 slug')",
            )
        return self

    @field_validator("flight_path_angle")
    @classmethod
    def _not_vertical(cls, value: float) -> float:
        if abs(value) >= math.pi / 2:
            raise ValueError(
                f"expected an angle strictly between -90 deg and 90 deg; got "
                f"{format_quantity(value, 'angle')}"
            )
        return value

    @property
    def resolved_mass(self) -> float:
        """Mass in kg: the given mass, or the weight divided by g0."""
        return self.mass if self.mass is not None else float(self.weight) / G0  # type: ignore[arg-type]


def _limit(kind: str, example: str) -> Any:
    return Field(description=f"upper limit, a {kind} such as {example!r}")


class DynamicPressureLimit(_Section):
    """Dynamic-pressure limit q <= q_max (paper: 2000 lbf/ft^2)."""

    limit: PositivePressure = _limit("pressure", "2000 lbf/ft**2")
    enabled: StrictBool = True


class LoadLimit(_Section):
    """Load-factor limit, written as an acceleration (``"1 g0"``) and held in g0."""

    limit: LoadFactor = _limit("acceleration", "1 g0")
    enabled: StrictBool = True


class HeatingLimit(_Section):
    """Heating-rate limit Q <= Q_max (Eq. 7; paper: 400 BTU/ft^2/s)."""

    limit: PositiveHeatFlux = _limit("heat flux", "400 BTU/ft**2/s")
    enabled: StrictBool = True


class ConstraintsConfig(_Section):
    """The path constraints; each defaults to the paper's limit, enabled."""

    dynamic_pressure: DynamicPressureLimit = Field(
        default_factory=lambda: DynamicPressureLimit.model_validate({"limit": "2000 lbf/ft**2"})
    )
    axial_load: LoadLimit = Field(
        default_factory=lambda: LoadLimit.model_validate({"limit": "1 g0"}))
    normal_load: LoadLimit = Field(
        default_factory=lambda: LoadLimit.model_validate({"limit": "3 g0"}))
    heating: HeatingLimit = Field(
        default_factory=lambda: HeatingLimit.model_validate({"limit": "400 BTU/ft**2/s"}))


class TargetConfig(_Section):
    """Target orbit, edge of the atmosphere and the Mach number where fuel is counted."""

    orbit_altitude: PositiveLength = Field(
        default_factory=lambda: parse_quantity("100 nmi", "length")
    )
    atmosphere_edge: PositiveLength = Field(
        default_factory=lambda: parse_quantity("354000 ft", "length")
    )
    final_mach: PositiveNumber = Field(21.0, le=MAX_FINAL_MACH)
    stop: Literal["final_mach", "orbit"] = "final_mach"

    @field_validator("orbit_altitude", "atmosphere_edge")
    @classmethod
    def _in_low_orbit(cls, value: float) -> float:
        if value > MAX_ORBIT_ALTITUDE:
            raise ValueError(
                f"expected at most {format_quantity(MAX_ORBIT_ALTITUDE, 'length', 'km')} (the "
                f"geostationary altitude); got {format_quantity(value, 'length', 'km')}"
            )
        return value

    def orbit_problem(self) -> tuple[str, str] | None:
        """The field and message if the orbit is not above the edge of the atmosphere.

        The field blamed is the one the case sets (the orbit altitude if both or neither).
        """
        if self.atmosphere_edge < self.orbit_altitude:
            return None
        blamed = ("atmosphere_edge" if "orbit_altitude" not in self.model_fields_set
                  and "atmosphere_edge" in self.model_fields_set else "orbit_altitude")
        orbit = format_quantity(self.orbit_altitude, "length", "nmi")
        edge = format_quantity(self.atmosphere_edge, "length", "ft")
        message = (f"the orbit altitude ({orbit}) is not above the edge of the atmosphere "
                   f"({edge}); expected an orbit above target.atmosphere_edge")
        if self.orbit_altitude < 1.0:
            message += " ('nm' is the nanometre; write nmi for nautical miles)"
        return f"target.{blamed}", message


class ControlsConfig(_Section):
    """Bounds on the controls (the paper gives none; the aero fits hold for 0-12 deg)."""

    alpha_limits: tuple[Angle, Angle] = (0.0, math.radians(12.0))

    @field_validator("alpha_limits")
    @classmethod
    def _ordered(cls, value: tuple[float, float]) -> tuple[float, float]:
        low, high = value
        if not low < high:
            raise ValueError("expected [lower, upper] with lower below upper, such as "
                             "['0 deg', '12 deg']")
        if max(abs(low), abs(high)) >= math.pi / 2:
            raise ValueError("angle-of-attack limits must lie strictly between -90 deg and 90 deg")
        return value


class ControllerGainsConfig(_Section):
    """Gains of one fast controller: natural frequency and damping of the closed loop."""

    omega_n: AngularRate = 0.103
    zeta: PositiveNumber = 0.78


class DispersionConfig(_Section):
    """Scale factors of the flown vehicle and atmosphere against the guidance's model."""

    density: PositiveNumber = 1.0
    lift: PositiveNumber = 1.0
    drag: PositiveNumber = 1.0
    thrust: PositiveNumber = 1.0

    @field_validator("density", "lift", "drag", "thrust")
    @classmethod
    def _sane_factor(cls, value: float) -> float:
        if not 0.5 <= value <= 2.0:
            raise ValueError(f"expected a factor between 0.5 and 2 (1 is nominal); got {value:g}")
        return value


class ClimbOutConfig(_Section):
    """The climb-out law of a guided flight to orbit (``target.stop: orbit``)."""

    start: Literal["slow-end", "predicted"] | PositiveNumber = "slow-end"
    flight_path_angles: list[Angle] = Field(
        default_factory=lambda: [math.radians(x) for x in (0.5, 1.0, 2.0, 3.0, 4.0, 6.0)],
        min_length=1)
    pitch_time_constant: PositiveDuration = 10.0
    update_rate: Frequency = 1.0
    apogee_tolerance: PositiveLength = 1852.0
    vernier_throttle: Annotated[float, Field(gt=0.0, le=1.0, allow_inf_nan=False)] = 0.05
    time_limit: PositiveDuration = 1500.0
    handover_interval: PositiveDuration = 10.0
    cutoff_margin: NonNegativeLength = 3.0 * 1852.0
    cutoff_drag_margin: Annotated[float, Field(ge=0.0, lt=1.0, allow_inf_nan=False)] = 0.15

    @field_validator("flight_path_angles")
    @classmethod
    def _climbing(cls, value: list[float]) -> list[float]:
        if any(not 0.0 < x < math.radians(45.0) for x in value):
            raise ValueError("expected climb angles between 0 deg and 45 deg, such as "
                             "['2 deg', '4 deg']")
        return value


class GuidanceConfig(_Section):
    """Composite guidance and constraint tracker settings."""

    altitude: ControllerGainsConfig = Field(default_factory=ControllerGainsConfig)
    dynamic_pressure: ControllerGainsConfig = Field(default_factory=ControllerGainsConfig)
    heating: ControllerGainsConfig = Field(default_factory=ControllerGainsConfig)
    axial_load: ControllerGainsConfig = Field(default_factory=ControllerGainsConfig)
    update_rate: Frequency = 10.0
    manifold_order: Literal[0, 1] = 1
    law: Literal["composite", "tracker"] = "composite"
    output: Literal["active", "altitude", "dynamic_pressure", "heating", "axial_load"] = "active"
    update: Literal["sample-and-hold", "continuous"] = "sample-and-hold"
    saturation_timeout: PositiveDuration = 30.0
    switch_dwell: PositiveDuration = 1.0
    axial_load_correction: NonNegativeDuration = 0.0
    measured_outputs: bool = False
    limit_throttle: bool = False
    binding_switch: bool = False
    air_data_fusion: bool = False
    limit_margin: float = Field(default=0.0, ge=0.0, le=6.0)
    dispersion: DispersionConfig = Field(default_factory=DispersionConfig)
    climbout: ClimbOutConfig = Field(default_factory=ClimbOutConfig)

    @field_validator("update_rate")
    @classmethod
    def _sane_rate(cls, value: float) -> float:
        if value > MAX_UPDATE_RATE_HZ:
            raise ValueError(
                f"{value:g} Hz is beyond the limit of {MAX_UPDATE_RATE_HZ:g} Hz this tool accepts "
                "(millions of guidance cycles for a loop of about 1 rad/s); expected at most "
                f"{MAX_UPDATE_RATE_HZ:g} Hz"
            )
        return value


class NumericsConfig(_Section):
    """Settings of the direct-collocation optimizer."""

    mesh_nodes: Count = 60
    tolerance: Annotated[float, BeforeValidator(_not_bool)] = Field(
        default=1e-6, gt=0.0, lt=1.0, allow_inf_nan=False
    )
    max_iterations: Count = 3000
    max_refinements: Count = 5
    transcription: Literal["hermite-simpson", "hermite-simpson-separated", "trapezoid"] = (
        "hermite-simpson-separated"
    )

    @field_validator("mesh_nodes")
    @classmethod
    def _sane_mesh(cls, value: int) -> int:
        if value < 5:
            raise ValueError(f"expected at least 5 nodes; got {value}")
        if value > MAX_MESH_NODES:
            raise ValueError(
                f"{value} nodes is beyond the limit of {MAX_MESH_NODES} this tool accepts "
                "(an absurd first mesh: hours of IPOPT and gigabytes of memory); expected at "
                f"most {MAX_MESH_NODES}: start coarser and let mesh refinement add nodes"
            )
        return value

    @field_validator("max_iterations")
    @classmethod
    def _sane_iterations(cls, value: int) -> int:
        if value < 1:
            raise ValueError(f"expected at least 1 iteration; got {value}")
        if value > MAX_ITERATIONS_LIMIT:
            raise ValueError(
                f"{value} iterations is beyond the limit of {MAX_ITERATIONS_LIMIT} this tool "
                "accepts (a solve that has not converged in hundreds of iterations will not in "
                f"a hundred thousand); expected at most {MAX_ITERATIONS_LIMIT}"
            )
        return value

    @field_validator("max_refinements")
    @classmethod
    def _sane_refinements(cls, value: int) -> int:
        if value < 0:
            raise ValueError(f"expected zero or more refinement passes; got {value}")
        if value > MAX_REFINEMENTS_LIMIT:
            raise ValueError(
                f"{value} refinement passes is beyond the limit of {MAX_REFINEMENTS_LIMIT} this "
                f"tool accepts; expected at most {MAX_REFINEMENTS_LIMIT}"
            )
        return value


_NAME = r"[A-Za-z0-9][A-Za-z0-9._-]{0,63}"


class CaseConfig(_Section):
    """A whole case file.

    Only ``vehicle`` and ``initial`` are required; every other section defaults to the
    paper's values (listed in ``docs/cli.md``). ``name`` defaults to the case file's stem.
    """

    name: str | None = None
    description: str = ""
    vehicle: VehicleSection = Field(
        description="'file: vehicles/NAME.yaml' (relative to the case file) or an inline vehicle"
    )
    initial: InitialConfig = Field(
        description="the initial state: mach, dynamic_pressure or altitude, weight or mass, "
        "flight_path_angle"
    )
    constraints: ConstraintsConfig = Field(default_factory=ConstraintsConfig)
    target: TargetConfig = Field(default_factory=TargetConfig)
    controls: ControlsConfig = Field(default_factory=ControlsConfig)
    guidance: GuidanceConfig = Field(default_factory=GuidanceConfig)
    numerics: NumericsConfig = Field(default_factory=NumericsConfig)
    dispersions: DispersionsConfig | None = None

    @field_validator("name")
    @classmethod
    def _file_name_safe(cls, value: str | None) -> str | None:
        if value is not None and not re.fullmatch(_NAME, value):
            raise ValueError(
                "expected a short name (up to 64 characters) of letters, digits, '.', '_' and "
                f"'-', starting with a letter or digit, usable in a file name; got {value!r}"
            )
        return value

    # -- resolution -----------------------------------------------------------------------
    def vehicle_path(self, case_path: Path) -> Path | None:
        """Path of the vehicle file (resolved against the case file's directory), if any."""
        if isinstance(self.vehicle, VehicleFile):
            return (Path(case_path).parent / self.vehicle.file).resolve()
        return None

    def build_vehicle(self, case_path: Path) -> Any:
        """Read and build the vehicle (``ssto_cli.model.vehicle.Vehicle``).

        Raises
        ------
        CaseFieldError
            When the vehicle file is missing or does not validate, or the inline vehicle
            does not validate.
        """
        from ssto_cli.io import vehicle_config as vc  # lazy: the vehicle schema is heavy

        path = self.vehicle_path(case_path)
        if path is None:
            try:
                config = vc.VehicleConfig.model_validate(self.vehicle)
            except ValidationError as exc:
                raise CaseFieldError(
                    validation_problems(exc, vc.VehicleConfig, prefix="vehicle")
                ) from None
            base_dir, field, file = Path(case_path).parent, "vehicle", None
        else:
            if not path.is_file():
                what = "is a directory" if path.is_dir() else "does not exist"
                raise CaseFieldError(
                    [("vehicle.file", f"the vehicle file {path} {what}; expected a vehicle "
                      "YAML file, relative to the case file's directory")]
                )
            try:
                config = vc.load_vehicle_file(path)
            except ValidationError as exc:
                problems = validation_problems(exc, vc.VehicleConfig)
                raise CaseFieldError(problems, file=path) from None
            except (OSError, ValueError, TypeError) as exc:
                raise CaseFieldError([("", _own_message(exc, path))], file=path) from None
            base_dir, field, file = path.parent, "", path
        try:
            return config.to_domain(base_dir)
        except ValidationError as exc:
            raise CaseFieldError(validation_problems(exc, vc.VehicleConfig), file=file) from None
        except (OSError, ValueError, TypeError) as exc:
            text = _error_text(exc)
            if getattr(exc, "path", None) is not None:  # a deck error names its own file
                text = f"in a data file the vehicle names: {text}"
            raise CaseFieldError([(field, text)], file=file) from None

    def to_domain(self, case_path: Path | str) -> Any:
        """Resolve the case into the SI dataclasses of :mod:`ssto_cli.model.case`.

        Parameters
        ----------
        case_path
            Path of the case file; relative vehicle paths and the default name come from it.

        Returns
        -------
        ssto_cli.model.case.Case

        Raises
        ------
        CaseFieldError
            When the vehicle cannot be built, or the standard atmosphere cannot meet the
            initial condition, or sections disagree with one another.
        """
        from ssto_cli.model import case as domain

        case_path = Path(case_path)
        initial = self._initial_condition()
        problems: list[tuple[str, str]] = []
        if initial.altitude < 0.0:
            problems.append((
                "initial.altitude" if self.initial.altitude is not None
                else "initial.dynamic_pressure",
                f"the initial altitude {format_quantity(initial.altitude, 'length')} is below "
                "the surface; expected a state in flight",
            ))
        if not initial.altitude < self.target.atmosphere_edge:
            problems.append((
                "initial.altitude" if self.initial.altitude is not None
                else "initial.dynamic_pressure",
                f"the initial altitude {format_quantity(initial.altitude, 'length')} is not "
                f"below target.atmosphere_edge "
                f"({format_quantity(self.target.atmosphere_edge, 'length')})",
            ))
        orbit = self.target.orbit_problem()
        if orbit is not None:
            problems.append(orbit)
        g = self.guidance
        for name, on in (("air_data_fusion", g.air_data_fusion),
                         ("limit_margin", g.limit_margin > 0.0)):
            if on and not g.measured_outputs:
                problems.append((f"guidance.{name}", "acts on the measured q and Q; expected "
                                 "guidance.measured_outputs: true with it"))
            elif on and self.dispersions is None:
                problems.append((
                    f"guidance.{name}",
                    "sized from the sensor and atmosphere errors of the case's dispersions: "
                    "block; expected a dispersions: block with a measurement: part, or leave "
                    f"guidance.{name} off",
                ))
        if not self.target.final_mach > self.initial.mach:
            problems.append((
                "target.final_mach",
                f"expected a Mach number above initial.mach ({self.initial.mach:g}); "
                f"got {self.target.final_mach:g}",
            ))
        if problems:
            raise CaseFieldError(problems)
        vehicle = self.build_vehicle(case_path)
        unknown = ([] if self.dispersions is None
                   else self.dispersions.unknown_modes(tuple(vehicle.engine.modes)))
        if unknown:
            raise CaseFieldError([(f"dispersions.propulsion.{k}",
                                   "unknown engine; expected one of "
                                   + ", ".join((*vehicle.engine.modes, "rocket")))
                                  for k in unknown])
        dry = float(getattr(vehicle, "dry_mass", 0.0) or 0.0)
        if dry > 0.0 and not self.initial.resolved_mass > dry:
            given = "weight" if self.initial.weight is not None else "mass"
            raise CaseFieldError([(
                f"initial.{given}",
                f"the initial {given} (a weight of "
                f"{format_quantity(self.initial.resolved_mass * G0, 'force')}) is not above the "
                "vehicle's dry weight "
                f"({format_quantity(dry * G0, 'force')}); expected the dry weight plus the "
                "propellant",
            )])

        c = self.constraints
        g = self.guidance
        n = self.numerics

        def gains(x: ControllerGainsConfig) -> domain.ControllerGains:
            return domain.ControllerGains(omega_n=x.omega_n, zeta=x.zeta)

        return domain.Case(
            name=self.name or case_path.stem,
            description=self.description,
            vehicle=vehicle,
            initial=initial,
            constraints=domain.Constraints(
                dynamic_pressure=domain.Constraint(c.dynamic_pressure.limit,
                                                   c.dynamic_pressure.enabled),
                axial_load=domain.Constraint(c.axial_load.limit, c.axial_load.enabled),
                normal_load=domain.Constraint(c.normal_load.limit, c.normal_load.enabled),
                heating=domain.Constraint(c.heating.limit, c.heating.enabled),
            ),
            target=domain.Target(
                orbit_altitude=self.target.orbit_altitude,
                atmosphere_edge=self.target.atmosphere_edge,
                final_mach=self.target.final_mach,
                stop=self.target.stop,
            ),
            controls=domain.Controls(
                alpha_min=self.controls.alpha_limits[0], alpha_max=self.controls.alpha_limits[1]
            ),
            guidance=domain.GuidanceGains(
                altitude=gains(g.altitude),
                dynamic_pressure=gains(g.dynamic_pressure),
                heating=gains(g.heating),
                axial_load=gains(g.axial_load),
                update_rate=g.update_rate,
                manifold_order=g.manifold_order,
                law=g.law,
                output=g.output,
                update=g.update,
                saturation_timeout=g.saturation_timeout,
                switch_dwell=g.switch_dwell,
                axial_load_correction=g.axial_load_correction,
                measured_outputs=g.measured_outputs,
                limit_throttle=g.limit_throttle,
                binding_switch=g.binding_switch,
                air_data_fusion=g.air_data_fusion,
                limit_margin=g.limit_margin,
                dispersion=domain.Dispersion(**g.dispersion.model_dump()),
                climbout=domain.ClimbOut(
                    start=g.climbout.start if isinstance(g.climbout.start, str)
                    else f"{g.climbout.start:.17g}",
                    flight_path_angles=tuple(g.climbout.flight_path_angles),
                    pitch_time_constant=g.climbout.pitch_time_constant,
                    update_rate=g.climbout.update_rate,
                    apogee_tolerance=g.climbout.apogee_tolerance,
                    vernier_throttle=g.climbout.vernier_throttle,
                    time_limit=g.climbout.time_limit,
                    handover_interval=g.climbout.handover_interval,
                    cutoff_margin=g.climbout.cutoff_margin,
                    cutoff_drag_margin=g.climbout.cutoff_drag_margin,
                ),
            ),
            numerics=domain.Numerics(
                mesh_nodes=n.mesh_nodes,
                tolerance=n.tolerance,
                max_iterations=n.max_iterations,
                max_refinements=n.max_refinements,
                transcription=n.transcription,
            ),
            dispersions=None if self.dispersions is None else self.dispersions.to_domain(),
        )

    def _initial_condition(self) -> Any:
        """Return the initial state in SI, the altitude found from q and M when q is given."""
        from ssto_cli.model import atmosphere
        from ssto_cli.model.case import InitialCondition

        ini = self.initial
        atm = atmosphere.standard_atmosphere()
        if ini.dynamic_pressure is not None:
            try:
                altitude = float(atmosphere.altitude_for_dynamic_pressure(ini.dynamic_pressure,
                                                                          ini.mach))
            except atmosphere.AtmosphereRangeError as exc:
                raise CaseFieldError([(
                    "initial.dynamic_pressure",
                    f"no altitude of the standard atmosphere gives q = "
                    f"{format_quantity(ini.dynamic_pressure, 'pressure')} at M {ini.mach:g} "
                    f"({exc}); expected a dynamic pressure the atmosphere can meet at that Mach "
                    "number",
                )]) from None
            field = "initial.dynamic_pressure"
        else:
            altitude = float(ini.altitude)  # type: ignore[arg-type]
            field = "initial.altitude"
        try:
            rho = float(atm.density(altitude))
            sound = float(atm.speed_of_sound(altitude))
        except (ValueError, ArithmeticError) as exc:
            raise CaseFieldError([(
                field,
                f"the standard atmosphere is not defined at the initial altitude "
                f"{format_quantity(altitude, 'length')} ({exc})",
            )]) from None
        if not (math.isfinite(rho) and math.isfinite(sound) and rho > 0 and sound > 0):
            raise CaseFieldError([(
                field,
                f"the standard atmosphere is not defined at the initial altitude "
                f"{format_quantity(altitude, 'length')}",
            )])
        velocity = ini.mach * sound
        return InitialCondition(
            mach=ini.mach,
            altitude=altitude,
            velocity=velocity,
            mass=ini.resolved_mass,
            flight_path_angle=ini.flight_path_angle,
            dynamic_pressure=0.5 * rho * velocity**2,
        )


def _own_message(exc: BaseException, path: Path) -> str:
    """Return the text of an error about ``path`` without a leading ``"<path>: "``."""
    text = _error_text(exc)
    for prefix in {str(getattr(exc, "file", "")), str(path)}:
        if prefix and text.startswith(prefix + ": "):
            return text[len(prefix) + 2:]
    return text


def _error_text(exc: BaseException) -> str:
    text = str(exc).strip()
    return text or type(exc).__name__
