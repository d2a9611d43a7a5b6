"""The :class:`~ssto_cli.results.record.Result` of a guided flight, built where it is flown.

:func:`guide_result` flies a case in closed loop (:func:`ssto_cli.guidance.simulate.guide`)
and returns the result ``ssto guide`` writes: the flight's arrays, the overshoot and time over
each limit, the tracking figures and the provenance.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any

from ssto_cli.guidance.simulate import GuideOutcome
from ssto_cli.guidance.simulate import guide as fly_guided
from ssto_cli.model.atmosphere import standard_atmosphere
from ssto_cli.model.case import Case
from ssto_cli.model.dynamics import AscentModel
from ssto_cli.reduced.cache import cached_reduced_trajectory
from ssto_cli.reduced.reduce import ReducedTrajectory
from ssto_cli.results.figures import trajectory_key_figures
from ssto_cli.results.quantities import figure, figure_group, series
from ssto_cli.results.record import CaseRecord, Result, Stopwatch, SummaryValue

if TYPE_CHECKING:
    from ssto_cli.guidance.climbout import OrbitOutcome

__all__ = ["guide_result", "outcome_result"]


def guide_result(
    case: Case,
    *,
    steps: int = 240,
    slow: ReducedTrajectory | None = None,
    model: AscentModel | None = None,
    record: CaseRecord | None = None,
    progress: Callable[[str, Any], None] | None = None,
) -> Result:
    """Fly ``case`` under its guidance law; the result as ``ssto guide`` writes it.

    Parameters
    ----------
    case
        The resolved case (its ``guidance`` section chooses the law).
    steps
        Energy steps of the slow trajectory the guidance follows.
    slow
        A slow trajectory computed for the case already (a reduce result's), used instead.
    model
        The nominal ascent model; default: the case's vehicle in the US 1976 atmosphere.
    record
        The case file that produced ``case``, kept in the result.
    progress
        As for :func:`ssto_cli.guidance.simulate.guide`.

    Returns
    -------
    Result
        ``success`` False (status ``No_Slow_Manifold``, no trajectory) when the slow manifold
        does not reach the final Mach number.
    """
    clock = Stopwatch()
    model = model or AscentModel(case.vehicle, standard_atmosphere())
    entry = None
    if slow is None:  # the case's slow trajectory, from the cache when it holds this computation
        slow, entry = cached_reduced_trajectory(
            case, model, case.guidance.manifold_order, steps,
            progress=None if progress is None else (lambda k, n: progress("manifold", (k, n))))
        if entry is not None and progress is not None:
            progress("manifold_cache", (str(entry),))
    slow_time = clock.elapsed()
    to_orbit = None
    try:
        if case.target.stop == "orbit":  # on past the final Mach number: the climb-out
            from ssto_cli.guidance.climbout import guide_to_orbit

            to_orbit = guide_to_orbit(case, model, steps=steps, progress=progress, slow=slow)
            outcome = to_orbit.tracking
        else:
            outcome = fly_guided(case, model, steps=steps, progress=progress, slow=slow)
    except ValueError as exc:
        return Result("guide", False, str(exc), {}, {}, record, clock.provenance(),
                      status="No_Slow_Manifold")
    return outcome_result(outcome, case, record=record, clock=clock, steps=steps,
                          manifold_time_s=slow_time, cached=entry is not None,
                          to_orbit=to_orbit)


def outcome_result(outcome: GuideOutcome, case: Case, *, record: CaseRecord | None = None,
                   clock: Stopwatch | None = None, steps: int = 240,
                   manifold_time_s: float | None = None, cached: bool = False,
                   to_orbit: OrbitOutcome | None = None) -> Result:
    """The result of a guided flight (:func:`ssto_cli.guidance.simulate.guide`'s outcome).

    ``manifold_time_s``: the wall time of the slow trajectory when it was computed (or read
    from the cache, ``cached``) before the flight; by default the outcome's own. ``to_orbit``:
    the flight on to orbit (:func:`ssto_cli.guidance.climbout.guide_to_orbit`), whose arrays,
    limits, outcome and orbit figures the result then holds.
    """
    g, f, a, tr = case.guidance, outcome.flight, outcome.arrays, outcome.tracking
    flown = a if to_orbit is None else to_orbit.arrays
    arrays = series(flown)
    summary: dict[str, SummaryValue] = dict(trajectory_key_figures(arrays,
                                                                   case.target.final_mach))
    cons = outcome.constraints if to_orbit is None else to_orbit.constraints
    for name, key in (("max_overshoot", "max_overshoot"),
                      ("time_over_limit_s", "time_over_limit_s"), ("limit", "limit")):
        summary[name] = figure_group(name, {k: v[key] for k, v in cons.items()})
    switches = "; ".join(f"{w} at M {m:.2f}" for _, m, w in f.switches)
    summary.update(
        law=figure("law", g.law),
        output=figure("output", g.output if g.law == "composite" else "active limit"),
        manifold_order=figure("manifold_order", g.manifold_order),
        update=figure("update", f"{g.update} at {g.update_rate:g} Hz"),
        update_rate_hz=figure("update_rate_hz", float(g.update_rate)),
        end=figure("end", f.end if to_orbit is None else to_orbit.end),
        time_to_final_mach_s=figure("time_to_final_mach_s",
                                    float(a["time"][-1]) if f.success else float("nan")),
        updates=figure("updates", f.updates),
        rhs_evaluations=figure("rhs_evaluations", f.rhs_evaluations),
        flight_wall_time_s=figure("flight_wall_time_s", f.wall_time_s),
        manifold_wall_time_s=figure(
            "manifold_wall_time_s",
            outcome.manifold_time_s if manifold_time_s is None else manifold_time_s,
            note=" (read from the cache)" if cached else ""),
        saturation_time_s=figure("saturation_time_s", f.saturation_time_s),
        longest_saturation_s=figure("longest_saturation_s", f.longest_saturation_s),
        rms_altitude_error_m=figure("rms_altitude_error_m", tr["rms_altitude_error_m"]),
        max_altitude_error_m=figure("max_altitude_error_m", tr["max_altitude_error_m"]),
        rms_altitude_error_settled_m=figure("rms_altitude_error_settled_m",
                                            tr["rms_altitude_error_settled_m"],
                                            settling_time_s=tr["settling_time_s"]),
        rms_output_error_settled=figure("rms_output_error_settled",
                                        tr["rms_output_error_settled"]),
        switches=figure("switches", switches),
    )
    if to_orbit is not None:  # the climb-out and the insertion (docs/models.md, section 9)
        from ssto_cli.guidance.climbout import orbit_summary

        for key, value in orbit_summary(case, to_orbit).items():
            summary[key] = (figure_group(key, value) if isinstance(value, dict)
                            else figure(key, value))
    success, message, end = ((f.success, f.message, f.end) if to_orbit is None
                             else (to_orbit.success, to_orbit.message, to_orbit.end))
    clock = clock or Stopwatch()
    return Result("guide", success, message, arrays, summary, record,
                  clock.provenance(extra={"steps": steps}), status=end)
