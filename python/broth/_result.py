"""The result of one run."""

from __future__ import annotations

from dataclasses import dataclass

import polars as pl


@dataclass(frozen=True, eq=False, repr=False)
class RunResult:
    """The tables of one run, as ``broth run --out`` writes them.

    The columns, types and values are those of ``runs.parquet``,
    ``robots.parquet``, ``cycles.parquet`` and ``series.parquet`` for the
    same scenario and seed.
    """

    #: One row: ids, broth's version, every resolved parameter (dotted
    #: column names such as ``world.robots``) and the run's metrics.
    runs: pl.DataFrame
    #: One row per robot.
    robots: pl.DataFrame
    #: One row per closed avoidance cycle (``cycles=True``), else None.
    cycles: pl.DataFrame | None
    #: Counts in time bins (``series=SECONDS``), else None.
    series: pl.DataFrame | None
    #: The wall time the simulation took, s (machine-dependent, so it is
    #: in no table).
    wall_seconds: float

    @property
    def run_id(self) -> str:
        """The run's id: a hash of its resolved scenario and seed."""
        return str(self.runs["run_id"][0])

    def __repr__(self) -> str:
        parts = [f"runs {self.runs.shape[0]}×{self.runs.shape[1]}", f"robots {self.robots.shape[0]}×{self.robots.shape[1]}"]
        for name in ("cycles", "series"):
            t = getattr(self, name)
            if t is not None:
                parts.append(f"{name} {t.shape[0]}×{t.shape[1]}")
        seed = self.runs["seed"][0]
        return f"<broth.RunResult run {self.run_id} seed {seed}: {', '.join(parts)}; {self.wall_seconds:.3f} s wall>"
