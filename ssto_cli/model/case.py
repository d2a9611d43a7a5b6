"""The domain form of a case: what one run of the tool is asked to do, in SI.

A case file (YAML, read by :mod:`ssto_cli.io.cases`, checked by :mod:`ssto_cli.io.schema`) is
turned into the frozen dataclasses below by ``CaseConfig.to_domain``. Everything here is a plain
float in SI units (m, kg, s, N, Pa, W/m^2, rad, rad/s, Hz) or a dimensionless number; load
limits are load factors in units of g0 (paper Eqs. 6a, 6b divide by m g_o). Nothing in this
module knows about YAML, pydantic or unit strings.

The paper's case ("Aerospace Plane Guidance Using Time-Scale Decomposition and Feedback
Linearization", section on the vehicle model and the minimum-fuel ascent): start at M 3.0 on
q = 2000 lbf/ft^2 with W = 280,000 lbf and gamma = 0; limits q <= 2000 lbf/ft^2,
|a| <= 1 g0, |n| <= 3 g0, Q <= 400 BTU/ft^2/s; circular orbit at 100 n.mi.; edge of the
sensible atmosphere at 354,000 ft; fuel counted to M 21.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

from ssto_cli.model.constants import R_EARTH
from ssto_cli.model.uncertainty import Dispersions
from ssto_cli.model.vehicle import Vehicle

__all__ = [
    "CONSTRAINT_NAMES",
    "Case",
    "ClimbOut",
    "Constraint",
    "Constraints",
    "Controls",
    "ControllerGains",
    "GuidanceGains",
    "InitialCondition",
    "Numerics",
    "Target",
    "Transcription",
]

Transcription = Literal["hermite-simpson", "hermite-simpson-separated", "trapezoid"]
"""Direct-collocation transcriptions the optimizer offers."""

CONSTRAINT_NAMES: tuple[str, ...] = ("dynamic_pressure", "axial_load", "normal_load", "heating")
"""The path constraints of the paper (Eqs. 5-7), in the order the paper lists them."""


@dataclass(frozen=True)
class InitialCondition:
    """State at the start of the ascent (paper: M 3, q = 2000 lbf/ft^2, W = 280,000 lbf).

    Parameters
    ----------
    mach
        Mach number M, dimensionless.
    altitude
        Geometric altitude h above the spherical Earth's surface, m. When the case gives a
        dynamic pressure instead, this is the altitude where q(h, M) equals it.
    velocity
        Speed V = M a(h), m/s.
    mass
        Mass m, kg (W / g0 when the case gives a weight).
    flight_path_angle
        Flight-path angle gamma, rad.
    dynamic_pressure
        q = rho(h) V^2 / 2 at that state, Pa (given, or implied by the altitude).
    """

    mach: float
    altitude: float
    velocity: float
    mass: float
    flight_path_angle: float
    dynamic_pressure: float

    @property
    def radius(self) -> float:
        """Radius r = R_E + h, m."""
        return R_EARTH + self.altitude


@dataclass(frozen=True)
class Constraint:
    """One path constraint: its upper limit and whether the run enforces it.

    Parameters
    ----------
    limit
        Upper limit in the constraint's unit: Pa for dynamic pressure, W/m^2 for heating,
        load factor in g0 (dimensionless) for axial and normal load.
    enabled
        False leaves the constraint out of the optimization and the guidance; it is still
        evaluated and reported.
    """

    limit: float
    enabled: bool = True


@dataclass(frozen=True)
class Constraints:
    """The path constraints of the paper.

    Parameters
    ----------
    dynamic_pressure
        q <= q_max, Pa (paper: 2000 lbf/ft^2).
    axial_load
        |a| <= a_max, load factor in g0 along the body axis (Eq. 6a; paper: 1).
    normal_load
        |n| <= n_max, load factor in g0 normal to the body axis (Eq. 6b; paper: 3).
    heating
        Q <= Q_max, W/m^2 (Eq. 7; paper: 400 BTU/ft^2/s).
    """

    dynamic_pressure: Constraint
    axial_load: Constraint
    normal_load: Constraint
    heating: Constraint

    def enabled_names(self) -> tuple[str, ...]:
        """Names (from :data:`CONSTRAINT_NAMES`) of the constraints the run enforces."""
        return tuple(n for n in CONSTRAINT_NAMES if getattr(self, n).enabled)

    def by_name(self, name: str) -> Constraint:
        """Return the constraint called ``name`` (a member of :data:`CONSTRAINT_NAMES`)."""
        if name not in CONSTRAINT_NAMES:
            raise KeyError(f"no constraint {name!r}; the constraints are {CONSTRAINT_NAMES}")
        return getattr(self, name)


@dataclass(frozen=True)
class Target:
    """Where the ascent ends and where fuel is counted.

    Parameters
    ----------
    orbit_altitude
        Altitude of the circular target orbit above the surface, m (paper: 100 n.mi.).
    atmosphere_edge
        Altitude of the edge of the sensible atmosphere, where Eq. (3) is applied, m
        (paper: 354,000 ft).
    final_mach
        Mach number up to which fuel is counted for the paper's comparison (paper: 21).
    stop
        Where a guided flight ends: ``final_mach`` (the paper's comparison) or ``orbit``
        (the climb-out law to the edge of the atmosphere on the transfer to the orbit).
    """

    orbit_altitude: float
    atmosphere_edge: float
    final_mach: float
    stop: Literal["final_mach", "orbit"] = "final_mach"

    @property
    def orbit_radius(self) -> float:
        """Radius of the target orbit r_LEO = R_E + h_orbit, m."""
        return R_EARTH + self.orbit_altitude

    @property
    def edge_radius(self) -> float:
        """Radius of the edge of the atmosphere r_e = R_E + h_edge, m."""
        return R_EARTH + self.atmosphere_edge


@dataclass(frozen=True)
class Controls:
    """Bounds on the controls shared by the optimizer, the slow solver and the guidance.

    Parameters
    ----------
    alpha_min, alpha_max
        Angle-of-attack range, rad. The paper gives none; the aerodynamic fits hold for
        0-12 deg (errata item 13), which is the default.
    """

    alpha_min: float
    alpha_max: float


@dataclass(frozen=True)
class ControllerGains:
    """Gains of one feedback-linearized fast controller (Eq. 27 of the paper).

    The PD law k_P (1 + k_D s) on the distinguished output makes the output error obey
    e'' + k_P k_D e' + k_P e = 0, so omega_n^2 = k_P and 2 zeta omega_n = k_P k_D
    (errata item 7).

    Parameters
    ----------
    omega_n
        Natural frequency of the closed fast loop, rad/s (paper, Fig. 4: 0.103 low gain,
        1.03 high gain).
    zeta
        Damping ratio (paper: 0.780).
    """

    omega_n: float
    zeta: float

    @property
    def k_p(self) -> float:
        """Proportional gain k_P = omega_n^2, 1/s^2."""
        return self.omega_n**2

    @property
    def k_d(self) -> float:
        """Derivative time constant k_D = 2 zeta / omega_n, s."""
        return 2.0 * self.zeta / self.omega_n


@dataclass(frozen=True)
class Dispersion:
    """Scale factors of the flown vehicle and atmosphere against the model (1 = nominal).

    Applied by :func:`ssto_cli.model.dispersion.dispersed_model`: ``density`` multiplies rho(h)
    (and with it the air-breather's thrust), ``lift`` and ``drag`` C_L and C_D, ``thrust``
    every maximum thrust at unchanged specific impulse.
    """

    density: float = 1.0
    lift: float = 1.0
    drag: float = 1.0
    thrust: float = 1.0

    @property
    def nominal(self) -> bool:
        """True when every factor is 1."""
        return (self.density, self.lift, self.drag, self.thrust) == (1.0, 1.0, 1.0, 1.0)


@dataclass(frozen=True)
class ClimbOut:
    """Settings of the climb-out law (``ssto_cli.guidance.climbout``).

    Parameters
    ----------
    start
        Where the constraint tracking hands over: ``slow-end`` (the end of the slow
        solution), ``predicted`` (where the predicted mass in orbit of a climb-out from the
        state stops growing, checked every ``handover_interval`` from ``target.final_mach``
        on) or a Mach number (at most the slow solution's end).
    flight_path_angles
        Candidate climb angles, rad; the law takes the one with the largest predicted mass
        in orbit.
    pitch_time_constant
        Time constant of the flight-path-angle law, s.
    update_rate
        Predictor-corrector cycles per second, Hz.
    apogee_tolerance
        Largest apogee error at the edge for success, m.
    vernier_throttle
        Rocket throttle of the coast's apogee correction.
    time_limit
        Longest climb-out, s.
    handover_interval
        Time between the hand-over checks of ``start: predicted``, s.
    cutoff_margin
        The engines are cut when the predicted apogee is this far below the orbit, m; the
        coast's vernier, predicting with the measured drag, raises it to the orbit.
    cutoff_drag_margin
        The cut is predicted with the drag this fraction below the measured one (the least
        drag the flown vehicle may have), so a vehicle with less drag than measured under
        power still reaches the edge below the orbit.
    """

    start: str = "slow-end"
    flight_path_angles: tuple[float, ...] = tuple(math.radians(x) for x in (0.5, 1.0, 2.0,
                                                                            3.0, 4.0, 6.0))
    pitch_time_constant: float = 10.0
    update_rate: float = 1.0
    apogee_tolerance: float = 1852.0
    vernier_throttle: float = 0.05
    time_limit: float = 1500.0
    handover_interval: float = 10.0
    cutoff_margin: float = 3.0 * 1852.0
    cutoff_drag_margin: float = 0.15


@dataclass(frozen=True)
class GuidanceGains:
    """Settings of the composite guidance law (Eq. 20) and the constraint tracker.

    Parameters
    ----------
    altitude, dynamic_pressure, heating, axial_load
        Gains of the fast controller that tracks each distinguished output (Eqs. 28-32).
    update_rate
        Guidance updates per second, Hz (the paper gives none; errata item 13).
    manifold_order
        Order of the slow-manifold approximation: 0 (gamma_s = 0) or 1 (Eq. 23a).
    law
        ``composite``: slow control plus fast controller (Eq. 20); ``tracker``: the constraint
        tracker (the active limit of the slow solution picks its controller, full thrust).
    output
        Distinguished output of the composite law's fast controller: one of ``altitude``,
        ``dynamic_pressure``, ``heating``, ``axial_load`` (level axial load, Eq. 32), or
        ``active`` (the controller of the slow solution's active limit; altitude where none).
    update
        ``sample-and-hold``: the law is evaluated at each update and the angle of attack held;
        ``continuous``: the fast law is evaluated continuously (the controller choice and the
        engine mode still change only at updates).
    saturation_timeout
        A flight whose angle-of-attack command stays saturated longer than this fails, s.
    switch_dwell
        A new controller is taken only after the slow solution has asked for it this long, s.
    axial_load_correction
        Time constant of the low-passed flown-minus-level axial load subtracted from the axial
        controller's reference, s (0: off, the paper's law).
    measured_outputs
        The fast controllers read q and Q from the flown vehicle (air data) instead of the
        model at the measured state.
    limit_throttle
        Throttle the air-breather below the law's setting where a limit is exceeded and lift
        alone cannot bring it back (``docs/models.md``, section 9).
    binding_switch
        The tracker takes a later limit the slow solution asks for only once that limit
        binds at least as much as the tracked one.
    air_data_fusion
        q and Q estimated from all the air data at hand, blended by inverse variance: the
        measured q with the model atmosphere's q at the navigation state, the measured Q with
        the heating implied by that q estimate and the navigation speed (``docs/models.md``,
        section 9); the errors assumed are the case's ``dispersions`` (its 1-sigma values).
    limit_margin
        k: the guidance holds each of q, axial load and heating k sigma of its estimate's bias
        below the limit (0: at the limit).
    dispersion
        The flown vehicle and atmosphere against the guidance's model
        (:class:`ssto_cli.model.dispersion.Dispersion`).
    climbout
        The climb-out law of a flight to orbit (:class:`ClimbOut`).
    """

    altitude: ControllerGains
    dynamic_pressure: ControllerGains
    heating: ControllerGains
    axial_load: ControllerGains
    update_rate: float
    manifold_order: Literal[0, 1]
    law: Literal["composite", "tracker"]
    output: str
    update: Literal["sample-and-hold", "continuous"]
    saturation_timeout: float
    switch_dwell: float
    axial_load_correction: float
    measured_outputs: bool
    limit_throttle: bool
    binding_switch: bool
    air_data_fusion: bool
    limit_margin: float
    dispersion: Dispersion
    climbout: ClimbOut
    # no defaults here: the case file's schema (ssto_cli.io.schema.GuidanceConfig) holds them,
    # once, and always passes every field

    @property
    def update_period(self) -> float:
        """Time between guidance updates, s."""
        return 1.0 / self.update_rate


@dataclass(frozen=True)
class Numerics:
    """Settings of the direct-collocation optimizer.

    Parameters
    ----------
    mesh_nodes
        Number of collocation nodes of the first mesh.
    tolerance
        Mesh-refinement target: largest relative error of the state between nodes.
    max_iterations
        IPOPT iteration limit per solve.
    max_refinements
        Largest number of mesh-refinement passes after the first solve.
    transcription
        The collocation scheme.
    """

    mesh_nodes: int
    tolerance: float
    max_iterations: int
    max_refinements: int
    transcription: Transcription


@dataclass(frozen=True)
class Case:
    """Everything one run needs, in SI.

    Parameters
    ----------
    name
        Short label for file names and tables.
    description
        Free text from the case file.
    vehicle
        The vehicle model.
    initial
        State at the start of the ascent.
    constraints
        The path constraints.
    target
        Orbit, edge of the atmosphere and the Mach number where fuel is counted.
    controls
        Control bounds.
    guidance
        Guidance-law settings.
    numerics
        Optimizer settings.
    dispersions
        The uncertain inputs of a dispersion campaign, or None.
    """

    name: str
    vehicle: Vehicle
    initial: InitialCondition
    constraints: Constraints
    target: Target
    controls: Controls
    guidance: GuidanceGains
    numerics: Numerics
    description: str = field(default="")
    dispersions: Dispersions | None = None
    """What a Monte Carlo campaign draws (``ssto montecarlo``); None without the block."""

    def __post_init__(self) -> None:
        values = (
            self.initial.mach,
            self.initial.altitude,
            self.initial.velocity,
            self.initial.mass,
            self.target.orbit_altitude,
        )
        if not all(math.isfinite(v) for v in values):
            raise ValueError("a case holds only finite initial and target values")
