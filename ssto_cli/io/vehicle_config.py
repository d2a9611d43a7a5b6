"""The vehicle file: a pydantic model of ``configs/vehicles/*.yaml`` and its domain objects.

A vehicle file holds every number of the vehicle: reference area, aerodynamic model, the
air-breathing engine (a cycle to tabulate, or a CSV engine deck) and the rocket. Every section
forbids unknown keys. Every dimensional value is a string with a unit (``"6000 ft**2"``,
``"450 s"``, ``"200000 lbf"``, ``"1500 K"``, ``"119.954 MJ/kg"``), read by
:func:`ssto_cli.model.units.parse_quantity` and held here in SI; a bare number for a dimensional
value is an error naming the field and the dimension it wants. Dimensionless values (Mach numbers,
efficiencies, ratios of specific heats, fuel-air ratios, C_T widths) are bare numbers.

Layout (``configs/vehicles/winged-cone.yaml`` is the worked example; the meaning of each engine
constant is in ``docs/models.md``)::

    name: winged-cone
    reference_area: "6000 ft**2"
    aero:
      model: winged-cone-tm-fit        # winged-cone-polynomial | winged-cone-tm-fit | FILE.csv
    engine:
      cycle: {...}                     # exactly one of cycle (RamScramCycle constants)
      # deck: engines/my-deck.csv      # or deck (ssto_cli.model.vehicle.decks format)
      table: {...}                     # (Mach, altitude) grid the cycle is tabulated on
      smoothing: {...}                 # positive part of C_T, Isp floor
    rocket:
      max_thrust: "200000 lbf"
      specific_impulse: "450 s"

Paths (aero deck, engine deck) are relative to the directory of the vehicle file.
:meth:`VehicleConfig.to_domain` builds the :class:`ssto_cli.model.vehicle.Vehicle`.
"""

from __future__ import annotations

import math
from functools import lru_cache
from pathlib import Path
from typing import Annotated, Any, Final, Literal, get_args

import numpy as np
import yaml
from pydantic import BaseModel, BeforeValidator, ConfigDict, Field, ValidationError, model_validator
from pydantic_core import PydanticCustomError
from pydantic_core.core_schema import ErrorType

from ssto_cli.io.quantities import quantity_parser
from ssto_cli.model.constants import G0

__all__ = [
    "AERO_MODELS",
    "AeroConfig",
    "CaptureAreaConfig",
    "CombustionConfig",
    "CompressionConfig",
    "CycleConfig",
    "EngineConfig",
    "EngineSmoothingConfig",
    "EngineTableConfig",
    "RamjetConfig",
    "RocketConfig",
    "ScramjetConfig",
    "VehicleConfig",
    "VehicleFileError",
    "load_vehicle_file",
]

AERO_MODELS: Final[dict[str, str]] = {
    "winged-cone-polynomial": "polynomial",
    "winged-cone-tm-fit": "tm-fit",
}
"""Built-in aerodynamic model names and the ``WingedConeAero`` variant each selects."""

MAX_TABLE_POINTS: Final[int] = 2000
"""Largest number of grid points per axis of an engine table (a finer grid only costs time)."""


class VehicleFileError(ValueError):
    """A vehicle file that cannot be read as YAML, or is not a mapping.

    Parameters
    ----------
    path
        The file.
    message
        What is wrong.
    """

    def __init__(self, path: Path | str, message: str) -> None:
        self.file = Path(path)
        super().__init__(f"{path}: {message}")


# --- quantities -----------------------------------------------------------------------------
def _unit(dimension: str, *, positive: bool = False, nonnegative: bool = False) -> Any:
    """The validator of a float read from a unit string of ``dimension`` (SI inside)."""
    return BeforeValidator(quantity_parser(dimension, positive=positive, nonnegative=nonnegative))


PositiveArea = Annotated[float, _unit("area", positive=True)]
PositivePressure = Annotated[float, _unit("pressure", positive=True)]
NonNegativePressure = Annotated[float, _unit("pressure", nonnegative=True)]
PositiveForce = Annotated[float, _unit("force", positive=True)]
PositiveTime = Annotated[float, _unit("time", positive=True)]
NonNegativeTime = Annotated[float, _unit("time", nonnegative=True)]
PositiveTemperature = Annotated[float, _unit("temperature", positive=True)]
NonNegativeTemperature = Annotated[float, _unit("temperature", nonnegative=True)]
PositiveSpecificEnergy = Annotated[float, _unit("specific_energy", positive=True)]
PositiveSpecificHeat = Annotated[float, _unit("specific_heat", positive=True)]
Length = Annotated[float, _unit("length")]
PositiveLength = Annotated[float, _unit("length", positive=True)]
Angle = Annotated[float, _unit("angle")]
PositiveNumber = Annotated[float, Field(gt=0.0, allow_inf_nan=False)]
Efficiency = Annotated[float, Field(gt=0.0, le=1.0, allow_inf_nan=False)]
HeatRatio = Annotated[float, Field(gt=1.0, le=5.0 / 3.0, allow_inf_nan=False)]


class _Section(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


# --- aerodynamics ---------------------------------------------------------------------------
class AeroConfig(_Section):
    """Aerodynamic model.

    Parameters
    ----------
    model
        ``winged-cone-polynomial`` (Keshmiri et al. 2005 hypersonic fits to TM 102610),
        ``winged-cone-tm-fit`` (those fits blended into fits to the TM's own hypersonic curves)
        or the path of a CSV aero deck (``ssto_cli.model.vehicle.decks``), relative to the vehicle
        file.
    alpha_range
        Angle-of-attack range of the winged-cone fits (default: the module's 0-12 deg).
    blend_mach
        Mach range of the TM-fit blend (default: the module's M 6-10).
    convex_below
        Angle of attack below which the polynomial drag fit is continued by its quadratic
        Taylor expansion, making it convex (``WingedConeAero.convex_below``); absent: the
        fit as published.
    """

    model: str = Field(min_length=1)
    alpha_range: tuple[Angle, Angle] | None = None
    blend_mach: tuple[PositiveNumber, PositiveNumber] | None = None
    convex_below: Angle | None = None

    @model_validator(mode="after")
    def _known_model(self) -> AeroConfig:
        if self.model not in AERO_MODELS and not self.model.lower().endswith(".csv"):
            raise ValueError(
                f"unknown aero model {self.model!r}; expected one of "
                f"{', '.join(AERO_MODELS)} or the path of a CSV aero deck (ending in .csv)"
            )
        if self.model.lower().endswith(".csv") and (
            self.alpha_range is not None or self.blend_mach is not None
            or self.convex_below is not None
        ):
            raise ValueError("alpha_range and blend_mach apply to the winged-cone models only")
        if self.alpha_range is not None and not self.alpha_range[0] < self.alpha_range[1]:
            raise ValueError("alpha_range must be [lower, upper] with lower below upper")
        if self.blend_mach is not None and not self.blend_mach[0] < self.blend_mach[1]:
            raise ValueError("blend_mach must be [start, end] with start below end")
        return self


# --- engine cycle ---------------------------------------------------------------------------
class CompressionConfig(_Section):
    """Compression process: gas properties and efficiency eta_c."""

    cp: PositiveSpecificHeat
    gamma: HeatRatio
    efficiency: Efficiency


class CombustionConfig(_Section):
    """Combustion products: gas properties and burner efficiency eta_b."""

    cp: PositiveSpecificHeat
    gamma: HeatRatio
    efficiency: Efficiency


class RamjetConfig(_Section):
    """Ramjet mode: subsonic combustor-entry Mach number and exit-temperature cap."""

    combustor_entry_mach: Annotated[float, Field(ge=0.0, lt=1.0, allow_inf_nan=False)]
    combustor_exit_temperature_max: PositiveTemperature


class ScramjetConfig(_Section):
    """Scramjet mode: supersonic combustor-entry Mach number and entry-temperature cap.

    ``dissociation``: ``equilibrium`` (the default) limits the heat release by the
    equilibrium dissociation of water at the combustor exit; ``none`` releases it all.
    """

    combustor_entry_mach: Annotated[float, Field(gt=1.0, allow_inf_nan=False)]
    combustor_entry_temperature_max: PositiveTemperature
    dissociation: Literal["equilibrium", "none"] = "equilibrium"


class CaptureAreaConfig(_Section):
    """Capture-area schedule A_c(M): nodes, log-linear in ln M between them.

    ``extrapolation`` says what happens beyond the end nodes: ``hold`` (the default) keeps
    the end node's area, ``linear`` continues the end segments' power laws.
    """

    mach: list[PositiveNumber] = Field(min_length=1)
    area: list[PositiveArea] = Field(min_length=1)
    extrapolation: Literal["hold", "linear"] = "hold"

    @model_validator(mode="after")
    def _nodes(self) -> CaptureAreaConfig:
        if len(self.mach) != len(self.area):
            raise ValueError(
                f"mach and area need the same number of nodes; got {len(self.mach)} and "
                f"{len(self.area)}"
            )
        if any(b <= a for a, b in zip(self.mach, self.mach[1:], strict=False)):
            raise ValueError(f"capture-area Mach nodes must increase; got {self.mach}")
        return self


class CycleConfig(_Section):
    """Constants of the two-mode ramjet/scramjet cycle (``RamScramCycle``)."""

    fuel_heating_value: PositiveSpecificEnergy
    stoichiometric_fuel_air_ratio: Annotated[float, Field(gt=0.0, lt=1.0, allow_inf_nan=False)]
    equivalence_ratio: PositiveNumber
    compression: CompressionConfig
    combustion: CombustionConfig
    expansion_efficiency: Efficiency
    ramjet: RamjetConfig
    scramjet: ScramjetConfig
    cap_smoothing: NonNegativeTemperature
    capture_area: CaptureAreaConfig

    def to_cycle(self) -> Any:
        """Build the :class:`ssto_cli.model.vehicle.propulsion.RamScramCycle` of these constants."""
        from ssto_cli.model.vehicle.propulsion import CaptureAreaSchedule, GasModel, RamScramCycle

        return RamScramCycle(
            fuel_heating_value=self.fuel_heating_value,
            stoichiometric_fuel_air_ratio=self.stoichiometric_fuel_air_ratio,
            equivalence_ratio=self.equivalence_ratio,
            compression_gas=GasModel(self.compression.cp, self.compression.gamma),
            combustion_gas=GasModel(self.combustion.cp, self.combustion.gamma),
            compression_efficiency=self.compression.efficiency,
            burner_efficiency=self.combustion.efficiency,
            expansion_efficiency=self.expansion_efficiency,
            ramjet_entry_mach=self.ramjet.combustor_entry_mach,
            ramjet_exit_temperature_max=self.ramjet.combustor_exit_temperature_max,
            scramjet_entry_mach=self.scramjet.combustor_entry_mach,
            scramjet_entry_temperature_max=self.scramjet.combustor_entry_temperature_max,
            capture_area=CaptureAreaSchedule(tuple(self.capture_area.mach),
                                             tuple(self.capture_area.area),
                                             self.capture_area.extrapolation),
            cap_smoothing=self.cap_smoothing,
            scramjet_dissociation=self.scramjet.dissociation == "equilibrium",
        )


def _grid(start: float, stop: float, step: float) -> np.ndarray:
    n = int(math.ceil((stop - start) / step - 1e-9)) + 1
    return np.linspace(start, stop, n)


class EngineTableConfig(_Section):
    """The (Mach, altitude) grid on which a cycle is tabulated.

    The grid runs from the first to the second value in equal steps no longer than the step
    given (the step is shortened to fit the range exactly).
    """

    mach: tuple[PositiveNumber, PositiveNumber]
    mach_step: PositiveNumber
    altitude: tuple[Length, Length]
    altitude_step: PositiveLength

    @model_validator(mode="after")
    def _sizes(self) -> EngineTableConfig:
        for name, (lo, hi), step in (
            ("mach", self.mach, self.mach_step), ("altitude", self.altitude, self.altitude_step)
        ):
            if not lo < hi:
                raise ValueError(f"{name} must be [start, stop] with start below stop")
            n = (hi - lo) / step + 1
            if n < 4:
                raise ValueError(f"{name}_step leaves fewer than 4 grid points (bicubic splines)")
            if n > MAX_TABLE_POINTS:
                raise ValueError(
                    f"{name}_step gives {n:.0f} grid points; at most {MAX_TABLE_POINTS} accepted"
                )
        return self

    def mach_grid(self) -> np.ndarray:
        """Mach grid vector."""
        return _grid(*self.mach, self.mach_step)

    def altitude_grid(self) -> np.ndarray:
        """Altitude grid vector, m."""
        return _grid(*self.altitude, self.altitude_step)


class EngineSmoothingConfig(_Section):
    """Smoothing of the tabulated engine (``TabulatedEngine``).

    Parameters
    ----------
    thrust_coefficient
        Width of the smooth positive part of C_T (dimensionless, on S_ref).
    isp_floor
        Lower bound of Isp.
    isp_floor_width
        Width of the smooth maximum with the floor.
    """

    thrust_coefficient: PositiveNumber
    isp_floor: PositiveTime
    isp_floor_width: PositiveTime


class OperabilityConfig(_Section):
    """Combustion-sustainment limit: thrust fades from full to zero as q falls.

    Parameters
    ----------
    full_thrust_above
        Dynamic pressure at and above which the engine gives its full tabulated thrust.
    no_thrust_below
        Dynamic pressure at and below which it gives none.
    """

    full_thrust_above: PositivePressure
    no_thrust_below: NonNegativePressure

    @model_validator(mode="after")
    def _ordered(self) -> OperabilityConfig:
        if not self.no_thrust_below < self.full_thrust_above:
            raise ValueError("no_thrust_below must be below full_thrust_above")
        return self


class EngineConfig(_Section):
    """Air-breathing engine: a cycle tabulated on ``table``, or a CSV engine deck."""

    cycle: CycleConfig | None = None
    deck: str | None = Field(default=None, min_length=1)
    table: EngineTableConfig | None = None
    smoothing: EngineSmoothingConfig
    operability: OperabilityConfig | None = None

    @model_validator(mode="after")
    def _one_source(self) -> EngineConfig:
        if (self.cycle is None) == (self.deck is None):
            raise ValueError(
                "give exactly one of cycle (engine-cycle constants) or deck (path of a CSV "
                "engine deck)"
            )
        if self.cycle is not None and self.table is None:
            raise ValueError("a cycle needs a table (the Mach-altitude grid to tabulate it on)")
        if self.deck is not None and self.table is not None:
            raise ValueError("a deck brings its own grid; leave out table")
        return self


class RocketConfig(_Section):
    """Throttleable rocket: maximum thrust and (throttle-independent) Isp."""

    max_thrust: PositiveForce
    specific_impulse: PositiveTime


class VehicleConfig(_Section):
    """A whole vehicle file.

    Parameters
    ----------
    name
        Label for tables and result files.
    description
        Free text.
    reference_area
        Aerodynamic reference area S_ref.
    dry_weight
        Weight of the vehicle without propellant (a force, e.g. "120000 lbf"; optional): the
        mass can fall no lower, in flight or in orbit.
    aero, engine, rocket
        The sections above.
    """

    name: str = Field(min_length=1)
    description: str = ""
    reference_area: PositiveArea
    dry_weight: PositiveForce | None = None
    aero: AeroConfig
    engine: EngineConfig
    rocket: RocketConfig

    # -- domain objects -------------------------------------------------------------------
    def build_aero(self, base_dir: Path | str) -> Any:
        """Build the aerodynamic model (``WingedConeAero`` or ``TabulatedAero``)."""
        from ssto_cli.model.vehicle.aero import WingedConeAero
        from ssto_cli.model.vehicle.decks import read_aero_deck

        a = self.aero
        if a.model in AERO_MODELS:
            extra: dict[str, Any] = {}
            if a.alpha_range is not None:
                extra.update(alpha_min=a.alpha_range[0], alpha_max=a.alpha_range[1])
            if a.blend_mach is not None:
                extra.update(blend_mach=tuple(a.blend_mach))
            if a.convex_below is not None:
                extra.update(convex_below=a.convex_below)
            return WingedConeAero(variant=AERO_MODELS[a.model], **extra)  # type: ignore[arg-type]
        return read_aero_deck(Path(base_dir) / a.model).to_model()

    def build_engine(self, base_dir: Path | str, atmosphere: Any = None) -> Any:
        """Build the engine section's :class:`ssto_cli.model.vehicle.propulsion.TabulatedEngine`.

        Parameters
        ----------
        base_dir
            Directory the deck path is relative to.
        atmosphere
            Smooth atmosphere for T = C_T q S_ref (default: the standard atmosphere).
        """
        from ssto_cli.model.vehicle.decks import read_engine_deck
        from ssto_cli.model.vehicle.propulsion import TabulatedEngine

        e = self.engine
        if atmosphere is None:
            from ssto_cli.model.atmosphere import standard_atmosphere

            atmosphere = standard_atmosphere()
        options = dict(
            atmosphere=atmosphere,
            thrust_coefficient_smoothing=e.smoothing.thrust_coefficient,
            isp_floor=e.smoothing.isp_floor,
            isp_floor_smoothing=e.smoothing.isp_floor_width,
            operability=(
                None if e.operability is None
                else (e.operability.no_thrust_below, e.operability.full_thrust_above)
            ),
        )
        if e.cycle is not None:
            assert e.table is not None
            return TabulatedEngine.from_cycle(
                e.cycle.to_cycle(), self.reference_area, e.table.mach_grid(),
                e.table.altitude_grid(), **options,
            )
        assert e.deck is not None
        deck = read_engine_deck(Path(base_dir) / e.deck)
        return TabulatedEngine.from_deck(deck, self.reference_area, **options)

    def to_domain(self, base_dir: Path | str, atmosphere: Any = None) -> Any:
        """Build the :class:`ssto_cli.model.vehicle.Vehicle`.

        Parameters
        ----------
        base_dir
            Directory of the vehicle file (deck paths are relative to it).
        atmosphere
            Smooth atmosphere of the engine's T = C_T q S_ref (default: standard).

        Returns
        -------
        ssto_cli.model.vehicle.Vehicle

        Raises
        ------
        ssto_cli.model.vehicle.decks.DeckError
            When a deck file is missing or malformed (the message names file, line, column).
        """
        from ssto_cli.model.vehicle import Rocket, Vehicle

        return Vehicle(
            name=self.name,
            reference_area=self.reference_area,
            aero=self.build_aero(base_dir),
            engine=self.build_engine(base_dir, atmosphere),
            rocket=Rocket(self.rocket.max_thrust, self.rocket.specific_impulse),
            dry_mass=0.0 if self.dry_weight is None else self.dry_weight / G0,
        )


# --- file -----------------------------------------------------------------------------------
_CORE_ERROR_TYPES: Final[frozenset[str]] = frozenset(get_args(ErrorType))


def _retitled(exc: ValidationError, title: str) -> ValidationError:
    """Return the same validation errors, titled with the file name."""
    details: list[Any] = []
    for err in exc.errors(include_url=False):
        kind = err["type"]
        ctx = err.get("ctx")
        if kind in _CORE_ERROR_TYPES:
            detail: dict[str, Any] = {"type": kind, "loc": err["loc"], "input": err["input"]}
            if ctx:
                detail["ctx"] = ctx
        else:
            detail = {
                "type": PydanticCustomError(kind, err["msg"]), "loc": err["loc"],
                "input": err["input"],
            }
        details.append(detail)
    try:
        return ValidationError.from_exception_data(title, details)
    except (TypeError, ValueError, KeyError):
        return exc


def load_vehicle_file(path: Path | str) -> VehicleConfig:
    """Read and check a vehicle file.

    Parameters
    ----------
    path
        The YAML file.

    Returns
    -------
    VehicleConfig

    Raises
    ------
    VehicleFileError
        When the file cannot be read or is not a YAML mapping (the message names the file
        and, for a YAML error, the line).
    pydantic.ValidationError
        When the content does not validate; its title is the file name and each error names
        the dotted field.
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        reason = exc.strerror or exc
        raise VehicleFileError(path, f"cannot read the vehicle file ({reason})") from None
    except UnicodeDecodeError:
        raise VehicleFileError(path, "not a UTF-8 text file") from None
    try:
        return _vehicle_config(text)
    except ValidationError as exc:
        raise _retitled(exc, str(path)) from None
    except _NotAMapping as exc:
        raise VehicleFileError(
            path, f"expected a mapping of vehicle sections; got {exc.args[0]}"
        ) from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
        problem = getattr(exc, "problem", None) or str(exc)
        raise VehicleFileError(path, f"not valid YAML{where}: {problem}") from None


class _NotAMapping(ValueError):
    """A vehicle file whose YAML is not a mapping (the type's name as the argument)."""


@lru_cache(maxsize=8)
def _vehicle_config(text: str) -> VehicleConfig:
    """The checked vehicle of a vehicle file's text, kept for the next read of the same text.

    A run reads its vehicle file more than once (the vehicle it builds, the case and vehicle
    digests of its result, the input files it lists); the text decides the configuration,
    which is frozen, so each later read is a look-up. Errors are raised, not kept.
    """
    from ssto_cli.io.cases import load_yaml

    data = load_yaml(text, unique_keys=False)
    if not isinstance(data, dict):
        raise _NotAMapping(type(data).__name__)
    return VehicleConfig.model_validate(data)
