"""The ``ssto montecarlo`` driver: a dispersion campaign from a case file to its tables and figures.

:func:`run_montecarlo` builds the slow trajectory once, flies the nominal flight and the
campaign's runs (:mod:`ssto_cli.guidance.montecarlo`), and writes under the campaign
directory:

* ``runs/run-NNNNNN.json``: one file per finished run (its drawn inputs, profiles, key
  figures and envelope), kept for resuming;
* ``runs.csv`` and ``runs.h5``: the per-run table (``run``, ``success``, ``end``, the drawn
  inputs, the key figures named as ``ssto show --json`` and sweep summaries name them);
* ``summary.csv`` and ``summary.json`` (success rate with its 95 % Clopper-Pearson interval,
  mean, sigma, 1st / 50th / 99th percentiles of each figure; the nominal flight; the
  sensitivities and the strongest driver of each figure), ``sensitivity.csv``;
* ``campaign.json``: the campaign's fingerprint, so a directory of another campaign is
  refused rather than mixed.
"""

from __future__ import annotations

import csv
import hashlib
import json
import math
import os
import tempfile
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ssto_cli import __version__
from ssto_cli.guidance import montecarlo as gm
from ssto_cli.guidance.campaign_stats import sensitivity, strongest_drivers, summary
from ssto_cli.guidance.montecarlo import (
    OUTPUT_COLUMNS,
    CampaignContext,
    fly_nominal,
    input_columns,
)
from ssto_cli.io.cases import LoadedCase
from ssto_cli.model.atmosphere import standard_atmosphere
from ssto_cli.model.dynamics import AscentModel
from ssto_cli.reduced.reduce import reduced_trajectory
from ssto_cli.runtime import raise_if_interrupted

__all__ = ["CampaignReport", "campaign_fingerprint", "foreign_campaign", "load_finished",
           "run_campaign", "run_montecarlo", "write_run", "write_tables"]


def campaign_fingerprint(loaded: LoadedCase, seed: int) -> str:
    """Digest of what makes run k the same flight: the case text, the seed, the version."""
    text = json.dumps({"case": loaded.sha256, "seed": int(seed), "version": __version__})
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:16]


def foreign_campaign(out: Path, fingerprint: str) -> str | None:
    """A message when ``out`` holds another campaign (another case, seed or version)."""
    path = out / "campaign.json"
    if not path.is_file():
        return None
    try:
        theirs = json.loads(path.read_text(encoding="utf-8")).get("fingerprint")
    except (OSError, ValueError):
        return None
    if theirs == fingerprint:
        return None
    return (f"{out} holds another campaign (fingerprint {theirs}, this one {fingerprint}: "
            "another case file, seed or version); give another --out")


@dataclass
class CampaignReport:
    """What a campaign wrote and found, and what its figures need."""

    out: Path
    summary: dict[str, Any]
    records: list[dict[str, Any]]
    envelope_speeds: np.ndarray = field(default_factory=lambda: np.zeros(0))
    nominal_arrays: dict[str, np.ndarray] = field(default_factory=dict)


def _write_csv(path: Path, columns: Sequence[str], rows: Sequence[Sequence[Any]]) -> None:
    with path.open("w", newline="", encoding="utf-8") as f:
        w = csv.writer(f)
        w.writerow(columns)
        for row in rows:
            w.writerow(["" if isinstance(v, float) and math.isnan(v) else
                        (f"{v:.10g}" if isinstance(v, float) else v) for v in row])


def _write_h5(path: Path, columns: Sequence[str], rows: Sequence[Sequence[Any]],
              attrs: dict[str, Any]) -> None:
    import h5py

    with h5py.File(path, "w") as f:
        for k, v in attrs.items():
            f.attrs[k] = json.dumps(v)
        for j, name in enumerate(columns):
            values = [row[j] for row in rows]
            if name == "end":
                f.create_dataset(name, data=np.array(values, dtype=h5py.string_dtype()))
            elif name == "success":
                f.create_dataset(name, data=np.array(values, dtype=bool))
            elif name == "run":
                f.create_dataset(name, data=np.array(values, dtype=np.int64))
            else:
                f.create_dataset(name, data=np.array(values, dtype=float))


def write_tables(out: Path, records: Sequence[dict[str, Any]], inputs: Sequence[str],
                 meta: dict[str, Any], outputs: Sequence[str] = OUTPUT_COLUMNS
                 ) -> dict[str, Any]:
    """Write runs.csv, runs.h5, summary.csv, sensitivity.csv and summary.json under ``out``.

    ``outputs`` are the key figures of the per-run table (with the climb-out's of a flight to
    orbit, :func:`ssto_cli.guidance.montecarlo.output_columns`); those beyond
    :data:`OUTPUT_COLUMNS` are summarized too. Returns the summary, with ``sensitivity``,
    ``drivers`` and ``meta`` added.
    """
    from ssto_cli.guidance.campaign_stats import SUMMARY_FIGURES, per_run_table

    columns, rows = per_run_table(records, inputs, outputs)
    _write_csv(out / "runs.csv", columns, rows)
    _write_h5(out / "runs.h5", columns, rows, meta)
    figures = (*SUMMARY_FIGURES, *(n for n in outputs if n not in OUTPUT_COLUMNS))
    s = summary(records, figures)
    _write_csv(out / "summary.csv", ["figure", "n", "mean", "sigma", "p1", "p50", "p99"],
               [[name, st["n"], st["mean"], st["sigma"], st["p1"], st["p50"], st["p99"]]
                for name, st in s["figures"].items()])
    sens = sensitivity(records, inputs, figures)
    used = [n for n in inputs if any(n in row for row in sens.values())]
    _write_csv(out / "sensitivity.csv", ["figure", *used],
               [[fig, *[row.get(n, math.nan) for n in used]] for fig, row in sens.items()])
    s["sensitivity"] = sens
    s["drivers"] = {fig: {"input": name, "spearman": rho}
                    for fig, (name, rho) in strongest_drivers(sens).items()}
    s.update(meta)
    (out / "summary.json").write_text(json.dumps(s, indent=1) + "\n", encoding="utf-8")
    return s


# --- storage and pools ---------------------------------------------------------------------
def _run_path(out: Path, run: int) -> Path:
    return out / "runs" / f"run-{run:06d}.json"


def write_run(out: Path, record: dict[str, Any]) -> Path:
    """Write one run's record atomically (a temporary file renamed into place)."""
    path = _run_path(out, record["run"])
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=".run-", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            json.dump(record, f, separators=(",", ":"))
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def load_finished(out: Path, fingerprint: str, runs: int) -> dict[int, dict[str, Any]]:
    """Finished runs below ``runs`` under ``out`` whose fingerprint matches (others ignored)."""
    found: dict[int, dict[str, Any]] = {}
    folder = out / "runs"
    if not folder.is_dir():
        return found
    for path in folder.glob("run-*.json"):
        try:
            record = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            continue  # a damaged file: the run is flown again
        k = record.get("run")
        if record.get("fingerprint") == fingerprint and isinstance(k, int) and 0 <= k < runs:
            found[k] = record
    return found


# --- the campaign ---------------------------------------------------------------------------
def _batches(todo: list[int], jobs: int) -> list[list[int]]:
    size = max(1, min(8, len(todo) // max(1, 4 * jobs)))
    return [todo[i:i + size] for i in range(0, len(todo), size)]


def _init_worker(ctx: CampaignContext) -> None:
    global _WORKER_CTX
    _WORKER_CTX = ctx


_WORKER_CTX: CampaignContext | None = None


def _worker_batch(runs: list[int]) -> list[dict[str, Any]]:
    assert _WORKER_CTX is not None
    return gm.run_batch(_WORKER_CTX, runs)


def _local_pool(ctx: CampaignContext, batches: list[list[int]], jobs: int
                ) -> Iterable[list[dict[str, Any]]]:
    """The batches on ``jobs - 1`` worker processes and in this process, ``jobs`` in all.

    This process has the campaign's functions built already (the nominal flight) and flies
    batches from the end of the queue while the workers start (a spawned worker imports the
    package and builds its functions first: a few seconds) and take batches from the front,
    two each at a time.
    """
    import multiprocessing
    from collections import deque
    from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait

    queue = deque(batches)
    workers = jobs - 1
    with ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn"),
                             initializer=_init_worker, initargs=(ctx,)) as pool:
        pending: set[Future[list[dict[str, Any]]]] = set()
        try:
            while queue or pending:
                while queue and len(pending) < 2 * workers:
                    pending.add(pool.submit(_worker_batch, queue.popleft()))
                done = {f for f in pending if f.done()}
                if not done and queue:
                    yield gm.run_batch(ctx, queue.pop())
                    continue
                if not done:  # at most a second, then a lost interrupt is looked for
                    done, _ = wait(pending, timeout=1.0, return_when=FIRST_COMPLETED)
                    raise_if_interrupted()
                for f in done:
                    pending.discard(f)
                    yield f.result()
        finally:
            for f in pending:
                f.cancel()


def _dask_pool(ctx: CampaignContext, batches: list[list[int]], address: str
               ) -> Iterable[list[dict[str, Any]]]:
    from distributed import Client, as_completed

    with Client(address) as client:
        shared = client.scatter(ctx, broadcast=True)
        futures = [client.submit(gm.run_batch, shared, b, pure=False) for b in batches]
        try:
            for f in as_completed(futures):
                yield f.result()
        finally:
            client.cancel(futures)


def run_campaign(ctx: CampaignContext, runs: int, out: Path, *, jobs: int = 1,
                 scheduler: str | None = None,
                 progress: Callable[[int, int, int], None] | None = None
                 ) -> list[dict[str, Any]]:
    """Fly the runs 0..runs-1 not yet finished under ``out`` and return every run's record.

    ``jobs`` > 1 flies batches on a local process pool, ``scheduler`` (a Dask scheduler
    address) on a Dask cluster; each finished run is written at once. ``progress(done,
    total, reused)`` is called after each batch.
    """
    records = load_finished(out, ctx.fingerprint, runs)
    reused = len(records)
    todo = [k for k in range(runs) if k not in records]
    if progress is not None:
        progress(len(records), runs, reused)
    if todo:
        serial = scheduler is None and jobs <= 1
        batches = ([[k] for k in todo] if serial  # in process: each run written at once
                   else _batches(todo, jobs if scheduler is None else max(jobs, 2)))
        if scheduler is not None:
            results = _dask_pool(ctx, batches, scheduler)
        elif jobs > 1:
            results = _local_pool(ctx, batches, jobs)
        else:
            results = (gm.run_batch(ctx, b) for b in batches)
        for batch in results:
            for record in batch:
                write_run(out, record)
                records[record["run"]] = record
            raise_if_interrupted()  # one lost in a wait (a weakref callback) stops it here
            if progress is not None:
                progress(len(records), runs, reused)
    return [records[k] for k in range(runs)]



def run_montecarlo(loaded: LoadedCase, out: Path, *, runs: int, seed: int, jobs: int = 1,
                   scheduler: str | None = None, steps: int = 240,
                   progress: Callable[[str, Any], None] | None = None) -> CampaignReport:
    """Run (or resume) the case's dispersion campaign into ``out``.

    ``progress(stage, value)`` is called with ("manifold", None), ("nominal", figures) and
    ("runs", (done, total, reused)).

    Raises
    ------
    ValueError
        When the slow manifold does not reach the final Mach number.
    """
    case = loaded.case
    model = AscentModel(case.vehicle, standard_atmosphere())
    fingerprint = campaign_fingerprint(loaded, seed)
    out.mkdir(parents=True, exist_ok=True)
    (out / "campaign.json").write_text(json.dumps(
        {"fingerprint": fingerprint, "case": str(loaded.path), "case_sha256": loaded.sha256,
         "seed": seed, "version": __version__}, indent=1) + "\n", encoding="utf-8")
    if progress is not None:
        progress("manifold", None)
    slow = reduced_trajectory(case, model, order=case.guidance.manifold_order, steps=steps)
    if not slow.success:
        raise ValueError(f"the slow manifold does not reach M {case.target.final_mach:g}: "
                         f"{slow.message}")
    ctx = CampaignContext(case, model, slow, seed, fingerprint)
    nominal, nominal_arrays = fly_nominal(ctx)
    if progress is not None:
        progress("nominal", nominal)
    records = run_campaign(ctx, runs, out, jobs=jobs, scheduler=scheduler,
                           progress=None if progress is None else
                           (lambda d, n, r: progress("runs", (d, n, r))))
    meta = {"case": str(loaded.path), "seed": seed, "runs": runs, "fingerprint": fingerprint,
            "nominal": nominal}
    s = write_tables(out, records, input_columns(ctx.dispersions), meta,
                     gm.output_columns(case))
    return CampaignReport(out, s, records, ctx.envelope_speeds, nominal_arrays)
