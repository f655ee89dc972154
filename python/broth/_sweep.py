"""Sweeps: run one into a folder, and read a finished folder lazily."""

from __future__ import annotations

import logging
import os
import warnings
from typing import Any, Mapping, Union

import polars as pl

from . import _broth
from ._broth import Scenario

log = logging.getLogger("broth")

PathLike = Union[str, "os.PathLike[str]"]


def sweep(
    scenario_or_path: Scenario | PathLike,
    out: PathLike,
    jobs: int | None = None,
    shard: str | tuple[int, int] | None = None,
    set: Mapping[str, Any] | None = None,
    *,
    threads_per_run: int = 1,
    cycles: bool = False,
    series: float | None = None,
    force: bool = False,
) -> pl.LazyFrame:
    """Runs a sweep into the folder ``out``, exactly as ``broth sweep`` does,
    and returns a LazyFrame over its ``runs`` dataset.

    Every ``[sweep]`` key's values are crossed with the seeds; each run's
    rows are written atomically as hive-partitioned Parquet parts, so the
    folder is the one ``broth sweep SCENARIO --out OUT`` makes, and either
    may go on with the other's folder. Runs already finished are skipped
    (a sweep resumes); a folder that holds another plan (another duration,
    other swept keys, another broth), or a single run, is refused with
    ``broth.SweepError`` (``refused`` True) and nothing is run, unless
    ``force`` (which deletes the folder's results first). The same plan
    with more seeds or axis values extends the folder.

    scenario_or_path: a Scenario, or the path of a scenario file.
    jobs: worker threads (default: all cores).
    shard: run only slice K of N, ``"K/N"`` or ``(K, N)``.
    set: overrides, as for ``Scenario.load``.
    threads_per_run: threads of each run's step (for a few large runs).
    cycles, series: also write the ``cycles`` and ``series`` datasets.

    Notes (extending the plan, damaged parts run again) go to the logger
    ``"broth"``. Ctrl-C stops the sweep once the runs in flight are
    finished, and raises ``KeyboardInterrupt``; the same call again goes
    on. Returns ``scan(out)`` (with ``partial=True`` for a shard, whose
    folder other shards complete).
    """
    if isinstance(scenario_or_path, Scenario):
        scenario = scenario_or_path if set is None else scenario_or_path.with_values(set)
    else:
        scenario = Scenario.load(scenario_or_path, set=set)
    report = _broth.run_sweep(
        scenario,
        os.fspath(out),
        jobs,
        shard,
        threads_per_run=threads_per_run,
        cycles=cycles,
        series=series,
        force=force,
    )
    for note in report["notes"]:
        log.info("sweep: %s", note)
    for why in report["damaged"]:
        log.warning("sweep: damaged part, run again: %s", why)
    log.info(
        "sweep: %d runs in the plan, %d in the shard; ran %d, skipped %d already finished; dataset in %s",
        report["planned"],
        report["total"],
        report["ran"],
        report["skipped"],
        os.fspath(out),
    )
    if shard is None:
        return scan(out, "runs")
    with warnings.catch_warnings():
        # Other shards finish the folder: that runs are missing is expected.
        warnings.simplefilter("ignore")
        return scan(out, "runs", partial=True)


def scan(out: PathLike, table: str = "runs", *, partial: bool = False) -> pl.LazyFrame:
    """A LazyFrame over one table of a finished result folder.

    out: a sweep folder (``broth sweep``, ``broth.sweep``) or a run folder
    (``broth run --out``). table: ``"runs"``, ``"robots"``, or
    ``"cycles"`` / ``"series"`` when the folder has them.

    A sweep folder is checked against its plan first: every planned run
    must be finished (its parts match their digests and read back whole),
    or ``broth.SweepError`` names the folder and the runs missing or
    damaged; ``partial=True`` reads the finished runs instead, with a
    warning. Part files of no planned run are left out. The swept keys'
    columns come from the folder names (Hive partitioning), with the types
    the ``runs`` table gives them; they follow the file's columns. A run
    folder's files must match the digests of its manifest.
    """
    info = _broth.dataset(os.fspath(out), table, partial)
    for w in info["warnings"]:
        warnings.warn(w, stacklevel=2)
    if info["kind"] == "run":
        return pl.scan_parquet(info["source"])
    schema = {k: getattr(pl, dtype) for k, dtype in info["hive_schema"].items()}
    frame = pl.scan_parquet(
        info["source"],
        hive_partitioning=True,
        hive_schema=schema or None,
    )
    if info["run_ids"] is not None:
        frame = frame.filter(pl.col("run_id").is_in(info["run_ids"]))
    return frame
