"""Shared fixtures: the paper's case and its model, built once per test session."""

import os
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

# pytest rewrites the assertions of every test module at import and keeps the rewritten code
# in tests/__pycache__, unless bytecode writing is off (PYTHONDONTWRITEBYTECODE, set on this
# project's machine): then each run, and each xdist worker of a run, rewrites all of them
# again, 1.3 s of CPU per process (3.5 s against 2.2 s for `pytest --collect-only`,
# docs/benchmarks.md). The tests' rewritten modules are written whatever the environment says;
# the test run's subprocesses (the `ssto` commands) still follow it.
sys.dont_write_bytecode = False


@pytest.fixture(scope="session")
def paper_case():
    from ssto_cli.io.cases import load_case

    return load_case(ROOT / "configs" / "paper.yaml").case


@pytest.fixture(scope="session")
def paper_model(paper_case):
    from ssto_cli.model.atmosphere import standard_atmosphere
    from ssto_cli.model.dynamics import AscentModel

    return AscentModel(paper_case.vehicle, standard_atmosphere())


@pytest.fixture(scope="session", autouse=True)
def _slow_trajectory_cache(tmp_path_factory):
    """A slow-trajectory cache of the test run's own (never the user's), set before any
    fixture runs a command.

    Under pytest-xdist it is one directory for all the workers of the run (in the run's base
    directory, the parent of each worker's own): a slow trajectory is computed by the first
    worker that needs it and read by the others. The cache is safe for that: entries are keyed
    by the digest of everything they depend on and renamed into place whole
    (ssto_cli.reduced.cache).
    """
    if os.environ.get("PYTEST_XDIST_WORKER"):
        where = tmp_path_factory.getbasetemp().parent / "ssto-cache"
        where.mkdir(exist_ok=True)
    else:
        where = tmp_path_factory.mktemp("ssto-cache")
    kept = _kept_cache()
    # the fitted splines (named by the digest of the fit's data and code) kept between runs
    # too: a fresh run's first process would fit the decks and the atmosphere again
    try:
        (where / "splines").symlink_to(kept / "splines", target_is_directory=True)
    except FileExistsError:  # another worker of the run linked it first
        pass
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("SSTO_CACHE_DIR", str(where))
        # the compiled functions (named by their source's digest, so safe to share) kept
        # between sessions, test workers and checkouts: compiled once, not per session
        mp.setenv("SSTO_NATIVE_DIR", str(kept / "native"))
        yield


def _kept_cache() -> Path:
    """Where the test runs keep what is safe to share, by digest, between runs and checkouts.

    The compiled functions and the fitted splines, which are named by the digest of all they
    depend on and renamed into place whole (``ssto_cli.numerics.compiled.native``,
    ``ssto_cli.numerics.spline``): ``$XDG_CACHE_HOME/ssto-cli/tests`` (by default
    ``~/.cache/ssto-cli/tests``), so that a fresh clone reads what another checkout of the
    same code compiled; the checkout's ``.pytest_cache`` where that cannot be written.
    Deleting either is always safe.
    """
    base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "ssto-cli" / "tests"
    for where in (base, ROOT / ".pytest_cache" / "ssto-kept"):
        try:
            for part in ("native", "splines"):
                (where / part).mkdir(parents=True, exist_ok=True)
            if os.access(where / "native", os.W_OK) and os.access(where / "splines", os.W_OK):
                return where
        except OSError:
            continue
    return where


# The tests, or the groups of tests sharing a module fixture (named by one member), that take
# longest, longest first: from `pytest -n 2 --durations=40` (docs/benchmarks.md, the test
# wall). They are dealt out to the xdist workers before the rest, so that the short tests
# fill in at the end and both workers finish together, instead of one worker running a long
# test collected late while the other idles. A name that matches no test only loses its place.
LONG_FIRST = (
    "test_optimize.py::test_quick_case_converges_through_the_cli",  # quick_result, ~5 tests
    "test_sweep.py::test_interrupted_sweep_reruns_only_what_is_not_finished",
    "test_optimize.py::test_orbit_out_of_reach_exits_1_and_names_what_fails",
    "test_sweep.py::test_a_failing_case_does_not_stop_the_others",
    "test_montecarlo.py::test_dispersed_runs_differ_and_their_inputs_do_not_depend_on_jobs",
    "test_guide.py::test_small_guided_flight_through_the_cli_reaches_its_end_within_its_limits",
    "test_sweep.py::test_sweep_on_a_dask_local_cluster",
    "test_faults.py::test_a_sweep_reruns_a_case_whose_result_is_damaged",
    "test_montecarlo.py::test_a_campaign_to_orbit_carries_the_climb_out_figures",
    "test_climbout.py::test_climbout_from_the_heating_arc_reaches_the_edge_on_the_transfer",
    "test_compare.py::test_real_reduce_results_through_the_cli",
    "test_faults.py::test_random_bytes_inside_a_result_never_crash",
    "test_faults.py::test_a_second_sweep_is_refused_and_cases_die_with_a_killed_sweep",
    "test_sweep.py::test_unreachable_scheduler_is_bad_input",
    "test_montecarlo.py::test_montecarlo_command_writes_the_contract_table",
    "test_ocp.py::test_a_spiky_local_optimum_is_named_and_refined_away",
    "test_compare.py::test_cli_plots_what_the_results_support",
)


def _module_fixture_group(item: pytest.Item) -> str | None:
    """The test's module when it uses a module-scoped fixture (None otherwise)."""
    defs = getattr(item, "_fixtureinfo", None)
    if defs is None:
        return None
    for name in item.fixturenames:
        fixturedefs = defs.name2fixturedefs.get(name)
        if fixturedefs and fixturedefs[-1].scope == "module":
            return item.nodeid.split("::", 1)[0]
    return None


def _rank(nodeid: str) -> int:
    short = nodeid.split("/")[-1]
    for i, prefix in enumerate(LONG_FIRST):
        if short.startswith(prefix):
            return i
    return len(LONG_FIRST)


def pytest_configure(config: pytest.Config) -> None:
    config.addinivalue_line("markers", "xdist_group(name): run on one xdist worker "
                            "(--dist loadgroup); set by pytest_collection_modifyitems")


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Group the tests that share a module-scoped fixture and put the long ones first.

    The tests of a module that use one of its module-scoped fixtures (a solved case, a
    flight) are marked ``xdist_group`` with the module's path, so ``--dist loadgroup`` (as
    ``make test`` runs) sends them to one worker, which builds the fixture once instead of
    once on each worker. The groups and the other tests are then ordered by :data:`LONG_FIRST`
    (stable otherwise; a group's tests stay together and in their order, so a module fixture
    is still built once in a serial run).
    """
    units: dict[str, list[pytest.Item]] = {}
    for item in items:
        group = _module_fixture_group(item)
        if group is not None:
            item.add_marker(pytest.mark.xdist_group(group))
        units.setdefault(group or item.nodeid, []).append(item)
    ordered = sorted(units.values(), key=lambda unit: min(_rank(i.nodeid) for i in unit))
    items[:] = [item for unit in ordered for item in unit]
