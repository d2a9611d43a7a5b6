"""Where the disk caches live: the slow trajectories, the compiled functions, the fitted splines.

``$SSTO_CACHE_DIR`` if set, else ``$XDG_CACHE_HOME/ssto-cli/slow`` (by default
``~/.cache/ssto-cli/slow``); ``SSTO_CACHE_DIR=off`` switches every cache off. The slow
trajectories are its files (:mod:`ssto_cli.reduced.cache`), the compiled functions its
``native`` subdirectory, the fitted splines' coefficients its ``splines`` subdirectory
(:mod:`ssto_cli.numerics.spline`). Deleting the directory is always safe.
"""

from __future__ import annotations

import os
from pathlib import Path

__all__ = ["CACHE_ENV", "cache_directory"]

CACHE_ENV = "SSTO_CACHE_DIR"
"""Environment variable naming the cache directory; ``off`` switches the cache off."""


def cache_directory() -> Path | None:
    """The cache directory, or None when the cache is switched off."""
    value = os.environ.get(CACHE_ENV)
    if value is not None:
        return None if value.strip().lower() in ("off", "0", "no", "false", "") else Path(value)
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "ssto-cli" / "slow"
