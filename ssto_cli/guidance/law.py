"""The composite guidance law (paper Eq. 20) and the constraint tracker.

A guidance cycle has two parts:

* the **supervisor** (:meth:`Guidance.decide`), evaluated once per guidance update: it reads
  the slow control at the current (E, m) from the tabulated slow manifold, picks the fast
  controller (the distinguished output) and sets the throttles and the engine mode;
* the **fast law** (:meth:`Guidance.command`): the lift of Eq. (20), L = L_s + L_f, computed in
  one piece by the feedback-linearizing Eq. (27) about the slow-manifold point, turned into an
  angle of attack by inverting C_L(M, alpha) q S + T sin(alpha) = L at the current state and
  clipped to the case's alpha limits. It is evaluated at each update and held (sample and hold)
  or continuously inside the integration.

Composite law (``law: composite``): reference y_ref = h(r_s) at the current (E, m), with the
slow manifold of the case's order (gamma_s = 0 or gamma_1); throttles and mode from the slow
control (its optimal switching); the output is the case's, or with ``output: active`` the
controller of the slow solution's active limit (altitude where none is active).

Constraint tracker (``law: tracker``): the active limit of the slow solution picks the
controller and its reference is the limit itself (q_max, the level axial load limit, Q_max);
the air-breather at full throttle, rocket off; the ramjet-to-scramjet switch where their
maximum thrusts are equal. Where the slow solution has no limit active (between its arcs) the
tracker takes the limit the flown state is nearest to (largest value/limit, with the level
axial load for the axial limit): on the q line a rising axial load takes over when it
reaches its limit, not when the slow solution's next arc begins.

No chattering: the supervisor takes a new controller only after the slow solution has asked
for it for ``switch_dwell`` seconds without a break, and the tracker's engine mode only moves
forward (ramjet to scramjet), at the first update where the next mode's maximum thrust is at
least the current one's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

from ssto_cli.guidance.airdata import AirData, AirDataErrors
from ssto_cli.guidance.fast import (
    OUTPUTS,
    FastController,
    LiftInverter,
    OutputModels,
    PDGains,
)
from ssto_cli.model.case import CONSTRAINT_NAMES, Case
from ssto_cli.model.dispersion import flown_parameters
from ssto_cli.model.dynamics import AscentModel
from ssto_cli.numerics.compiled import Compiled
from ssto_cli.reduced.reduce import SlowManifold, SlowPoint

__all__ = ["CONTROLLER_CODES", "Command", "Decision", "Guidance"]

CONTROLLER_CODES = {name: k for k, name in enumerate(OUTPUTS)}
"""Integer code of each fast controller in result files: 0 altitude, 1 dynamic pressure,
2 heating, 3 level axial load."""

_TRACKED = {"dynamic_pressure", "axial_load", "heating"}
_SEQUENCE = ("dynamic_pressure", "axial_load", "heating")
"""The order in which the ascent meets the tracked limits as its energy grows."""
_LATER = {name: _SEQUENCE[k + 1:] for k, name in enumerate(_SEQUENCE)}
"""The limits of :data:`_SEQUENCE` after each one."""
_new = tuple.__new__
"""A named tuple made from its fields' tuple: ``_new(Decision, (...))`` is ``Decision(...)``
without the Python-level ``__new__`` of ``typing.NamedTuple`` (a guidance update makes
several: 7 % of a dispersed flight's time, sampled)."""
LIMIT_THROTTLE_TIME = 5.0
"""Time constant (s) of the return to a limit under the limit throttle (q and Q)."""
LIMIT_THROTTLE_DEADBAND = 0.005
"""The limit throttle acts on q and Q above (1 + this) times their limits, where the lift loop
has fallen behind; below that the lift loop holds them alone."""
LIMIT_THROTTLE_SLEW = 0.5
"""Largest change of the limit throttle, per second."""
LIMIT_THROTTLE_MIN = 0.2
"""Lowest air-breather throttle the limit throttle sets."""
_MEASURED = {"dynamic_pressure", "heating"}
"""Outputs an air-data system measures (the level axial load is a model quantity)."""


class Decision(NamedTuple):
    """What the supervisor set at an update and holds until the next.

    A named tuple (made at every guidance update: cheaper than a frozen dataclass).
    """

    controller: str
    mode: int
    eta_ab: float
    """The air-breather's throttle flown."""
    eta_r: float
    eta_ab_plan: float | None = None
    """The law's own air-breather throttle when the limit throttle flies less (else None)."""

    @property
    def planned_eta_ab(self) -> float:
        """The throttle the fast controllers' outputs are evaluated at (the law's own)."""
        return self.eta_ab if self.eta_ab_plan is None else self.eta_ab_plan


class Command(NamedTuple):
    """The guidance law's output at one state (a tuple, as :class:`Decision`)."""

    alpha: float
    """Angle of attack flown (clipped to the limits), rad."""
    alpha_wanted: float
    """Angle of attack that would give the commanded normal force, rad."""
    saturated: int
    """-1 at the lower alpha limit, +1 at the upper or at the normal-load limit, 0 inside."""
    lift: float
    """Commanded normal force L + T sin(alpha) (Eq. 27), N."""
    output: float
    """The distinguished output y = h(r) at the state."""
    reference: float
    """Its reference y_ref."""
    slow: SlowPoint
    """The slow control at the state's (E, m)."""


@dataclass
class Guidance:
    """Composite guidance or constraint tracker for one case.

    Parameters
    ----------
    model
        The flown equations of motion.
    case
        The case: limits, alpha limits and the guidance settings (``case.guidance``).
    manifold
        The tabulated slow manifold of the case's order.
    """

    model: AscentModel
    case: Case
    manifold: SlowManifold
    measurement_model: AscentModel | None = None
    """With ``guidance.measured_outputs``: the flown model, read for q and Q (air data)."""
    outputs: OutputModels = field(init=False)
    inverter: LiftInverter = field(init=False)
    _controller: str | None = field(init=False, default=None)
    _candidate: tuple[str, float] | None = field(init=False, default=None)
    _mode: int | None = field(init=False, default=None)
    _slow_memo: tuple[float, float, SlowPoint] | None = field(init=False, default=None)
    _energy_memo: tuple[float, float, float] = field(init=False, default=(math.nan, math.nan,
                                                                          math.nan))
    _alpha_flown: float | None = field(init=False, default=None)
    _decided_mode: int = field(init=False, default=0)
    _eta_flown: float | None = field(init=False, default=None)
    axial_bias: float = field(init=False, default=0.0)
    """Filtered difference between the flown and the level axial load, g0."""
    airdata: AirData | None = field(init=False, default=None)
    """With ``guidance.air_data_fusion`` or ``guidance.limit_margin``: the estimates and margins."""
    _held: dict[str, float] = field(init=False, default_factory=dict)
    _limit: dict[str, float] = field(init=False, default_factory=dict)
    _hold: dict[str, float] = field(init=False, default_factory=dict)
    """:meth:`held_limit` of every limit, made when the held values change (read several
    times an update)."""
    _enabled: dict[str, bool] = field(init=False, default_factory=dict)

    def __post_init__(self) -> None:
        g = self.case.guidance
        if g.output != "active" and g.output not in OUTPUTS:
            raise ValueError(f"unknown guidance output {g.output!r}")
        # the guidance's own model is the same in every flight of the case: its functions in
        # machine code, compiled once into the cache; the flown one's too where they serve
        # every run of a campaign (ssto_cli.guidance.functions), else the VM's
        from ssto_cli.reduced.cache import native_directory

        where = native_directory()
        self.outputs = OutputModels(self.model, where)
        flown = self.measurement_model
        self.measured = (OutputModels(flown, where if flown is self.model
                                      or flown_parameters(flown) is not None else None)
                         if g.measured_outputs and flown is not None else None)
        self.inverter = LiftInverter(self.model, where)
        if (self.measured is not None and self.case.dispersions is not None
                and (g.air_data_fusion or g.limit_margin > 0.0)):
            self.airdata = AirData(AirDataErrors.from_dispersions(self.case.dispersions),
                                   self.measured, self.outputs, g.air_data_fusion,
                                   g.limit_margin)
        aero = self.model.vehicle.aero
        c = self.case.controls
        self.alpha_range = (max(c.alpha_min, aero.alpha_min), min(c.alpha_max, aero.alpha_max))
        self.controllers = {
            name: FastController(name, getattr(g, name)) for name in OUTPUTS
        }
        # their gains, and the fused command of each engine mode (LiftInverter.command, of
        # the inverter flown: a campaign's law takes its process's), read every update
        self._gains = {name: PDGains(c.gains.k_p, c.gains.k_d)
                       for name, c in self.controllers.items()}
        self._commands: dict[int, Compiled] = {}
        # the limits, looked up once (the supervisor reads them several times an update)
        cons = self.case.constraints
        self._limit = {name: cons.by_name(name).limit for name in CONSTRAINT_NAMES}
        self._hold = dict(self._limit)
        self._enabled = {name: cons.by_name(name).enabled for name in CONSTRAINT_NAMES}
        # the guidance settings every update reads, looked up once (the same numbers)
        self._law = g.law
        self._tracker = g.law == "tracker"
        self._limit_throttle_on = bool(g.limit_throttle)
        self._throttle_step = LIMIT_THROTTLE_SLEW * g.update_period
        self._axial_tau = g.axial_load_correction
        self._output = g.output

    @property
    def law(self) -> str:
        """``composite`` or ``tracker``."""
        return self.case.guidance.law

    # --- supervisor ---------------------------------------------------------------------------
    def value(self, name: str, radius: float, energy: float, mass: float, mode: int,
              eta_ab: float = 1.0, eta_r: float = 0.0) -> float:
        """Output ``name`` at the state: measured (q, Q with air data) or from the model."""
        if self.measured is not None and name in _MEASURED:
            if self.airdata is not None:
                return self.airdata.value(name, radius, energy, mass)
            return self.measured.evaluate(name, radius, energy, mass).value
        return self.outputs.value(name, radius, energy, mass, mode, eta_ab, eta_r)

    def _nearest_limit(self, state: tuple[float, float, float, float],
                       energy: float | None = None) -> str | None:
        """The enabled tracked limit the state is closest to (largest value / limit)."""
        ratios = self._ratios(state, _SEQUENCE, energy)
        return max(ratios, key=ratios.__getitem__) if ratios else None

    def _wanted_controller(self, slow: SlowPoint, state: tuple[float, float, float, float],
                           energy: float | None = None) -> str | None:
        output = self._output
        if self._law == "composite" and output != "active":
            return output
        if slow.active in _TRACKED:
            return slow.active
        if self._law == "composite":
            return "altitude"
        # tracker, between the slow solution's arcs: the limit the state is nearest to
        return self._nearest_limit(state, energy)

    def _select(self, t: float, slow: SlowPoint, state: tuple[float, float, float, float],
                energy: float | None = None) -> str:
        wanted = self._wanted_controller(slow, state, energy)
        if self._controller is None:  # first update: take it at once
            self._controller = wanted or "dynamic_pressure"
            return self._controller
        if self._law == "tracker":
            over = self._most_exceeded(state, energy)
            if over is not None and over != self._controller:
                # a limit the flight has gone over by more than the tracked one's is taken at
                # once: the dwell is against blips, not against overshoots
                self._controller, self._candidate = over, None
                return over
        if self._law == "tracker" and not self._forward(wanted):
            wanted = None  # the tracker climbs the limits in sequence and never goes back
        if (wanted is not None and wanted != self._controller and self._law == "tracker"
                and self.case.guidance.binding_switch and self._controller in _SEQUENCE):
            ratios = self._ratios(state, (self._controller, wanted), energy)
            if ratios.get(wanted, math.inf) < ratios.get(self._controller, -math.inf):
                wanted = None  # the asked-for limit binds less than the tracked one: not yet
        if wanted is None or wanted == self._controller:
            self._candidate = None
            return self._controller
        if self._candidate is None or self._candidate[0] != wanted:
            self._candidate = (wanted, t)
        if t - self._candidate[1] >= self.case.guidance.switch_dwell - 1e-9:
            self._controller, self._candidate = wanted, None
        return self._controller

    def _forward(self, name: str | None) -> bool:
        """Whether ``name`` comes after the tracked limit in the sequence q, a, Q."""
        if name is None or name not in _SEQUENCE or self._controller not in _SEQUENCE:
            return name is not None
        return _SEQUENCE.index(name) > _SEQUENCE.index(self._controller)

    def _ratios(self, state: tuple[float, float, float, float],
                names: tuple[str, ...] = _SEQUENCE, energy: float | None = None
                ) -> dict[str, float]:
        """Value / limit of the enabled tracked limits among ``names`` at the state.

        The level value of the output (measured q and Q with air data on); for the axial load
        the larger of the level value and the load flown since the last update (the level
        axial load lags it where the flight is not level), both at the air-breather's throttle
        flown: where the limit throttle holds q or Q by cutting it, the axial load at full
        throttle is not what the vehicle flies, and read as binding it would keep the lift
        loop on the axial load while the throttle holds the later limit (a stall, the vehicle
        barely accelerating on a cut engine).
        """
        if energy is None:
            energy = self._energy(state[0], state[2])
        out = {}
        for name in names:
            ratio = self._ratio(name, state, energy)
            if ratio is not None:
                out[name] = ratio
        return out

    def _ratio(self, name: str, state: tuple[float, float, float, float], energy: float
               ) -> float | None:
        """:meth:`_ratios` of one limit (None where it is not enabled)."""
        if not self._enabled[name]:
            return None
        v, _, r, m = state
        mode = self._mode if self._mode is not None else 0
        if name != "axial_load":
            return self.value(name, r, energy, m, mode) / self._hold[name]
        eta = self._eta_flown if self._eta_flown is not None else 1.0  # the throttle flown
        value = self.value(name, r, energy, m, mode, eta)
        if self._alpha_flown is not None:
            source = self.measured if self.measured is not None else self.outputs
            value = max(value, source.flown_axial_load(v, r, m, self._alpha_flown, mode, eta))
        return value / self._hold[name]

    def held_limit(self, name: str) -> float:
        """The value the guidance holds limit ``name`` at (below it by the margin, if any)."""
        return self._hold[name]

    def _update_held(self, state: tuple[float, float, float, float],
                     energy: float | None = None) -> None:
        airdata = self.airdata
        if airdata is None:
            return
        v, _, r, m = state
        if energy is None:
            energy = self._energy(v, r)
        # the limit throttle's forces at this state in the estimates' call (at the last
        # update's engine mode: the one this update keeps but at a switch)
        airdata.forces_at = (None if self._alpha_flown is None or not self._limit_throttle_on
                             else (v, self._alpha_flown, self._decided_mode))
        f_q, f_a, f_heat = airdata.held_fractions(r, energy, m)  # in _SEQUENCE's order
        limit, held, hold = self._limit, self._held, self._hold
        # the tables updated in place (read by reference() and the supervisor's ratios)
        hold["dynamic_pressure"] = held["dynamic_pressure"] = limit["dynamic_pressure"] * f_q
        hold["axial_load"] = held["axial_load"] = limit["axial_load"] * f_a
        hold["heating"] = held["heating"] = limit["heating"] * f_heat

    def _most_exceeded(self, state: tuple[float, float, float, float],
                       energy: float | None = None) -> str | None:
        """A later limit of the sequence q, a, Q reached by more than the tracked one's.

        Only forward in the order the ascent meets the limits (as energy grows: q, then the
        axial load, then heating), so two limits both near 1 cannot chatter. Only the later
        limits are evaluated, and the tracked one only when one of them is reached.
        """
        if energy is None:
            energy = self._energy(state[0], state[2])
        # the largest ratio of the later limits, the first of equal ones (as max() takes)
        name, largest = None, -math.inf
        for later in _LATER.get(self._controller or "", _SEQUENCE):
            ratio = self._ratio(later, state, energy)
            if ratio is not None and (name is None or ratio > largest):
                name, largest = later, ratio
        if name is None or largest < 1.0:
            return None
        current = None
        if self._controller in _SEQUENCE:
            current = self._ratio(self._controller, state, energy)
        return name if largest > (-math.inf if current is None else current) else None

    def _tracker_mode(self, speed: float, radius: float) -> int:
        engine = self.model.vehicle.engine
        if self._mode is None:
            fc = self.model.flight_condition(speed, radius)
            self._mode = int(engine.preferred_mode(fc.mach, fc.altitude))
        elif self._mode + 1 < len(engine.modes):
            thrust = self.outputs.max_thrusts(speed, radius)
            if thrust[self._mode + 1] >= thrust[self._mode]:
                self._mode += 1
        return self._mode

    def _energy(self, speed: float, radius: float) -> float:
        """E(V, r) of the model (the last one kept: an update asks for it at one state)."""
        memo = self._energy_memo
        if memo[0] == speed and memo[1] == radius:
            return memo[2]
        energy = float(self.model.specific_energy(speed, radius))
        self._energy_memo = (speed, radius, energy)
        return energy

    def slow_point(self, energy: float, mass: float) -> SlowPoint:
        """The slow control at (E, m) (the last one is kept: decide and command share it)."""
        memo = self._slow_memo
        if memo is not None and memo[0] == energy and memo[1] == mass:
            return memo[2]
        point = self.manifold(energy, mass)
        self._slow_memo = (energy, mass, point)
        return point

    def decide(self, t: float, state: tuple[float, float, float, float]) -> Decision:
        """The supervisor at an update: controller, engine mode and throttles."""
        v, _, r, m = state
        energy = self._energy(v, r)
        self._update_held(state, energy)
        slow = self.slow_point(energy, m)
        if self._tracker:
            mode = self._tracker_mode(v, r)
            d = _new(Decision, (self._select(t, slow, state, energy), mode, 1.0, 0.0, None))
        else:
            d = _new(Decision, (self._select(t, slow, state, energy), slow.mode,
                                slow.eta_ab, slow.eta_r, None))
        if self._limit_throttle_on:
            d = self._limit_throttle(state, d, energy)
        self._update_axial_bias(state, d, energy)
        self._decided_mode = d.mode
        return d

    def _limit_throttle(self, state: tuple[float, float, float, float], d: Decision,
                        energy: float | None = None) -> Decision:
        """The air-breather throttled below the law's setting where a limit is exceeded.

        For each enabled limit of q, axial load and heating (measured with air data on) that
        is reached: the throttle that brings it back, and the smallest of them (never above
        the law's own, never below ``LIMIT_THROTTLE_MIN``, moving by at most
        ``LIMIT_THROTTLE_SLEW`` per second). The axial load is linear in the thrust:
        eta <- eta_flown + (a_max - a) m g0 / T_max, from the first update over the limit
        until the throttle is back at the law's. q and Q act above ``LIMIT_THROTTLE_DEADBAND``
        over their limits, bringing them back to that band. q and Q follow the speed:
        with q' / q = 2 V' / V - beta r', Q' / Q = 3 V' / V - beta r' / 2 and
        V' = (T cos(alpha) - D) / m - g sin(gamma), the thrust that gives y' = -(y - y_hold) /
        ``LIMIT_THROTTLE_TIME``. L, D, T_max and beta are the guidance's model at the state.
        """
        prev = self._eta_flown if self._eta_flown is not None else d.eta_ab
        if self._alpha_flown is None or d.eta_ab <= 0.0:
            self._eta_flown = d.eta_ab
            return d
        v, gamma, r, m = state
        if energy is None:
            energy = self._energy(v, r)
        wanted = d.eta_ab
        alpha = self._alpha_flown
        lift, drag, t_max, beta = self.outputs.forces(v, r, alpha, d.mode)
        if t_max <= 0.0:
            return d
        g = self.model.mu / r**2
        # the estimates read directly where the air data give them (as :meth:`value` does)
        airdata = self.airdata if self.measured is not None else None
        estimates = airdata.estimates(r, energy, m) if airdata is not None else None
        for name, k, at in (("dynamic_pressure", 2.0, 0), ("heating", 3.0, 2)):
            if not self._enabled[name]:
                continue
            y = (estimates[at] if estimates is not None
                 else self.value(name, r, energy, m, d.mode))
            hold = (1.0 + LIMIT_THROTTLE_DEADBAND) * self._hold[name]
            if y <= hold:
                continue
            rate = -(y - hold) / LIMIT_THROTTLE_TIME / y  # wanted y'/y
            climb = beta * v * math.sin(gamma) * (1.0 if k == 2.0 else 0.5)
            v_dot = v / k * (rate + climb)
            thrust = (m * (v_dot + g * math.sin(gamma)) + drag) / math.cos(alpha)
            wanted = min(wanted, thrust / t_max)
        if self._enabled["axial_load"]:
            source = self.measured if self.measured is not None else self.outputs
            a = source.flown_axial_load(v, r, m, alpha, d.mode, prev, d.eta_r)
            a_max = self._hold["axial_load"]
            if a > a_max or prev < d.eta_ab:  # over the limit, or coming back up
                wanted = min(wanted, prev + (a_max - a) * m * self.model.g0 / t_max)
        step = self._throttle_step
        eta = min(d.eta_ab, max(LIMIT_THROTTLE_MIN, prev - step, min(wanted, prev + step)))
        self._eta_flown = eta
        if eta >= d.eta_ab:
            return d
        return _new(Decision, (d.controller, d.mode, eta, d.eta_r, d.eta_ab))

    def flown(self, alpha: float) -> None:
        """Tell the law the angle of attack flown until the next update."""
        self._alpha_flown = alpha

    def _update_axial_bias(self, state: tuple[float, float, float, float], d: Decision,
                           energy: float | None = None) -> None:
        """Low-pass the flown-minus-level axial load for the reference correction."""
        tau = self._axial_tau
        if tau <= 0.0 or d.controller != "axial_load" or self._alpha_flown is None:
            return
        v, _, r, m = state
        if energy is None:
            energy = self._energy(v, r)
        # the flown load: measured (accelerometers) with air data on, else the model's
        source = self.measured if self.measured is not None else self.outputs
        flown = source.flown_axial_load(v, r, m, self._alpha_flown, d.mode, d.eta_ab, d.eta_r)
        # at the flown throttle, as the flown load: what the limit throttle takes off is not a
        # model error to correct (at the law's throttle it would read as one, and raise the
        # reference while q or Q is being throttled back)
        level = self.outputs.evaluate("axial_load", r, energy, m, d.mode, d.eta_ab,
                                      d.eta_r).value
        w = min(1.0, self.case.guidance.update_period / tau)
        self.axial_bias += w * ((flown - level) - self.axial_bias)

    # --- fast law -----------------------------------------------------------------------------
    def reference(self, decision: Decision, slow: SlowPoint, energy: float, mass: float) -> float:
        """y_ref of the decision's controller: the limit (tracker) or h(r_s) (composite)."""
        name = decision.controller
        bias = self.axial_bias if name == "axial_load" else 0.0
        if self._tracker and name in _TRACKED:
            return self._hold[name] - bias
        r_s = self.model.earth_radius + slow.altitude
        y_s = self.outputs.evaluate(name, r_s, energy, mass, decision.mode,
                                    decision.planned_eta_ab, decision.eta_r).value
        if name in self._held and self._enabled[name]:
            y_s = min(y_s, self._held[name])  # the margin below an active limit
        return y_s - bias

    def command(self, state: tuple[float, float, float, float], decision: Decision) -> Command:
        """The composite lift (Eqs. 20, 27) and the angle of attack that gives it."""
        v, gamma, r, m = state
        model = self.model
        g0 = model.g0
        # E and the slow point of the state decide() was given, read from their memos here
        memo = self._energy_memo
        energy = memo[2] if memo[0] == v and memo[1] == r else self._energy(v, r)
        kept = self._slow_memo
        slow = (kept[2] if kept is not None and kept[0] == energy and kept[1] == m
                else self.slow_point(energy, m))
        y_ref = self.reference(decision, slow, energy, m)
        name, mode = decision.controller, decision.mode
        measured = (self.value(name, r, energy, m, mode)
                    if self.measured is not None and name in _MEASURED else None)
        plan = decision.eta_ab_plan  # decision.planned_eta_ab, without its property
        # the output at the law's throttle, then Eq. (27) and its inversion in one compiled
        # call (LiftInverter.command: FastController.lift and the inverter's operations)
        out = self.outputs.evaluate(name, r, energy, m, mode,
                                    decision.eta_ab if plan is None else plan, decision.eta_r)
        k_p, k_d = self._gains[name]
        fn = self._commands.get(mode)
        if fn is None:
            fn = self._commands[mode] = self.inverter.command(mode)
        lift, wanted = fn.call(v, gamma, r, m, model.earth_radius + slow.altitude,
                               slow.flight_path_angle, slow.velocity, slow.lift,
                               out.value if measured is None else measured, y_ref, out.h1,
                               out.h2, k_p, k_d, decision.eta_ab, decision.eta_r)
        sat = 0
        if self._enabled["normal_load"] and abs(lift) > self._limit["normal_load"] * m * g0:
            # the normal-load limit bounds the lift command (|n| ~ |L| / (m g0) at small alpha)
            flown = math.copysign(self._limit["normal_load"] * m * g0, lift)
            alpha, _, _ = self.inverter(v, r, flown, decision.mode, decision.eta_ab,
                                        decision.eta_r)
            sat = 1 if lift > 0 else -1
        else:
            alpha = wanted
        lo, hi = self.alpha_range
        if not math.isfinite(alpha):
            alpha = hi if lift > 0 else lo
        if alpha < lo - 1e-9:
            sat = -1
        elif alpha > hi + 1e-9:
            sat = 1
        y = out.value if measured is None else measured
        return _new(Command, (min(max(alpha, lo), hi), wanted, sat, lift, y, y_ref, slow))
