"""The held update interval without scipy.integrate: solve_ivp's result, bit for bit."""

from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import RK45, solve_ivp

from ssto_cli.guidance import interval
from ssto_cli.guidance.interval import held_interval

QUICK = Path(__file__).resolve().parents[1] / "configs" / "small" / "montecarlo-quick.yaml"


def test_the_tableau_is_scipys():
    for name in ("A", "B", "C", "E", "P"):
        ours, theirs = getattr(interval, name), getattr(RK45, name)
        assert ours.shape == theirs.shape and np.array_equal(ours, theirs), name


def _oscillator(omega):
    def fun(t, y):
        return np.array([y[1], -omega ** 2 * y[0] + 0.1 * y[2], -0.3 * y[2]])
    return fun


def _events(level):
    def up(t, y):
        return y[0] - level

    def down(t, y):
        return y[2] - 0.5

    up.terminal, up.direction = True, 1.0
    down.terminal, down.direction = True, -1.0
    return [up, down]


def test_an_interval_is_solve_ivps_result_bit_for_bit():
    """Intervals with no event, with an event located by the dense output, and the ones
    left to solve_ivp (a rejected step): the end time, the state and the event as solve_ivp
    gives them."""
    rng = np.random.default_rng(6)
    rtol, atol = 1e-9, np.array([1e-7, 1e-10, 1e-5])
    seen = {"none": 0, "event": 0, "left": 0}
    for _ in range(300):
        omega, level = rng.uniform(0.5, 3.0), rng.uniform(-0.5, 0.9)
        y0 = np.array([rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0), rng.uniform(0.4, 1.0)])
        t0 = float(rng.uniform(0.0, 100.0))
        t1 = t0 + float(rng.choice([0.01, 0.05, 0.1]))
        span = t1 - t0
        fun, events = _oscillator(omega), _events(level)
        ours = held_interval(fun, t0, t1, y0, rtol, atol, events)
        ref = solve_ivp(fun, (t0, t1), y0, method="RK45", rtol=rtol, atol=atol,
                        first_step=span, max_step=span, events=events)
        if ours is None:
            seen["left"] += 1
            continue
        assert ours.nfev == ref.nfev == 7
        if ref.status == 1:
            k = next(i for i, te in enumerate(ref.t_events) if te.size)
            assert ours.event == k
            assert ours.t == float(ref.t_events[k][0])
            assert ours.y == tuple(ref.y_events[k][0].tolist())
            seen["event"] += 1
        else:
            assert ref.status == 0 and ours.event is None
            assert ours.t == float(ref.t[-1]) and ours.y == tuple(ref.y[:, -1].tolist())
            seen["none"] += 1
    assert min(seen.values()) > 0, seen


def test_a_guided_flight_is_the_flight_with_solve_ivp_at_every_fallback(monkeypatch):
    """The quick case's guided flight, its last interval (the final Mach number) by
    held_interval, is the flight with solve_ivp there, every sample bit for bit."""
    from ssto_cli.guidance import simulate
    from ssto_cli.guidance.law import Guidance
    from ssto_cli.io.cases import load_case
    from ssto_cli.model.atmosphere import standard_atmosphere
    from ssto_cli.model.dynamics import AscentModel
    from ssto_cli.reduced.reduce import SlowManifold, reduced_trajectory

    case = load_case(QUICK).case
    model = AscentModel(case.vehicle, standard_atmosphere())
    slow = reduced_trajectory(case, model, order=case.guidance.manifold_order, steps=40)
    manifold = SlowManifold(slow, model)
    calls = []

    def counted(*args, **kwargs):
        out = held_interval(*args, **kwargs)
        calls.append(out)
        return out

    monkeypatch.setattr(simulate, "held_interval", counted)
    ours = simulate.fly(case, model, Guidance(model, case, manifold), time_limit=600.0)
    assert ours.end == "final_mach" and any(c is not None and c.event == 0 for c in calls)
    monkeypatch.setattr(simulate, "held_interval", lambda *args, **kwargs: None)
    ref = simulate.fly(case, model, Guidance(model, case, manifold), time_limit=600.0)
    assert ref.end == ours.end and ref.message == ours.message and ref.updates == ours.updates
    assert ref.rhs_evaluations == ours.rhs_evaluations
    for name, values in ref.samples.items():
        assert np.array_equal(values, ours.samples[name], equal_nan=True), name


@pytest.mark.parametrize("module", ["ssto_cli.guidance.simulate", "ssto_cli.guidance.result"])
def test_the_guided_flight_imports_no_scipy_integrate(module):
    import subprocess
    import sys

    code = (f"import sys, {module}; "
            "print('scipy.integrate' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "False"
