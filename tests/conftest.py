"""Shared fixtures: the paper's case and its model, built once per test session."""

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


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
    """A slow-trajectory cache of the session's own (never the user's), set before any
    fixture runs a command."""
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("SSTO_CACHE_DIR", str(tmp_path_factory.mktemp("ssto-cache")))
        # the compiled functions (named by their source's digest, so safe to share) kept
        # between sessions and test workers: compiled once per checkout, not per session
        mp.setenv("SSTO_NATIVE_DIR", str(ROOT / ".pytest_cache" / "ssto-native"))
        yield
