"""Load broth sweep folders with polars, and the small statistics the notebooks use.

A sweep folder (``broth sweep SCENARIO --out DIR``) is a hive-partitioned
Parquet dataset::

    DIR/manifest.json
    DIR/runs/<key>=<value>/.../part-<run_id>.parquet     one row per run
    DIR/robots/<key>=<value>/.../part-<run_id>.parquet   one row per robot
    DIR/cycles/...                                       with --cycles
    DIR/series/<key>=<value>/.../part-<run_id>.parquet   with --series SECONDS:
                                                         one row per run and time bin

Part files do not repeat the partition columns (Hive convention); values in
the paths are plain text (``20``, ``0.5``, ``population_mix:0.3``) with
``%XX`` escapes for characters outside ``A-Za-z0-9._-:+``.

Partition columns: polars' own hive parsing (``scan(dir)``, the default) was
checked against our paths with polars 2.2: it recovers every swept key, with
``:`` kept (``population_mix:0.3``, ``fixed:0``), ``%XX`` escapes decoded
(``a%20b%2Fc`` -> ``a b/c``), integer keys as Int64 (``world.robots``),
float keys as Float64 (``learning.alpha``), and a key whose values mix
numbers and words as String. ``scan_paths(dir)`` parses the path segments
itself (same rules, one type per key) and is kept as a fallback for other
polars versions and as a cross-check (``check_partitions``).

Where the notebooks look for sweeps:

- ``BROTH_SWEEPS``: a folder holding one sweep per paper scenario, each named
  after the scenario file's stem (``fig6-methods-by-group-size`` ...);
  default ``analysis/sweeps`` in the repository.
- ``BROTH_SWEEP_<STEM>`` (stem upper-cased, ``-`` -> ``_``, e.g.
  ``BROTH_SWEEP_FIG7_POPULATION_MIX``): one sweep folder, overriding the above.
- ``BROTH_SWEEP_DIR``: the sweep folder of a one-sweep notebook (Figure 6,
  CO vs letters).
- ``BROTH_FIGURE_DIR``: where figures are saved (default: the current folder,
  i.e. next to the notebook).
- ``BROTH_VALIDATION_NO_SERIES``: set (to anything but ``0`` or empty) by
  ``run_notebooks.sh`` when the broth binary has no ``--series`` flag; the
  validation notebook then skips what needs the ``series`` table, with a note,
  instead of failing.

The validation notebook also reads the original simulator's measurements,
``data/reference/alphasoup-original-runs.csv`` (``reference_runs``) and
``data/reference/alphasoup-best-evade-runs.csv`` (``reference_best_evade_runs``;
their README says how they were made).
"""

from __future__ import annotations

import json
import math
import os
import re
from pathlib import Path
from urllib.parse import unquote

import polars as pl

REPO = Path(__file__).resolve().parent.parent
DEFAULT_SWEEPS = REPO / "analysis" / "sweeps"
TABLES = ("runs", "robots", "cycles", "series")
REFERENCE_CSV = REPO / "data" / "reference" / "alphasoup-original-runs.csv"
REFERENCE_BE_CSV = REPO / "data" / "reference" / "alphasoup-best-evade-runs.csv"


# ---------------------------------------------------------------- locations


def sweeps_root() -> Path:
    """The folder holding one sweep per scenario (``$BROTH_SWEEPS``)."""
    return Path(os.environ.get("BROTH_SWEEPS") or DEFAULT_SWEEPS)


def sweep_dir(stem: str, env: str | None = None) -> Path:
    """The sweep folder of the scenario ``stem``.

    ``$env`` (if given and set) wins, then ``$BROTH_SWEEP_<STEM>``, then
    ``$BROTH_SWEEPS/<stem>``.
    """
    for var in (env, "BROTH_SWEEP_" + re.sub(r"[^A-Za-z0-9]", "_", stem).upper()):
        if var and os.environ.get(var):
            return Path(os.environ[var])
    return sweeps_root() / stem


def figure_path(name: str) -> Path:
    """Where to save the figure ``name`` (``$BROTH_FIGURE_DIR`` or the current folder)."""
    d = Path(os.environ.get("BROTH_FIGURE_DIR") or ".")
    d.mkdir(parents=True, exist_ok=True)
    return d / name


# ---------------------------------------------------------------- reading


def manifest(dir: str | Path) -> dict:
    """``DIR/manifest.json`` as a dict."""
    return json.loads((Path(dir) / "manifest.json").read_text())


def sweep_keys(dir: str | Path) -> list[str]:
    """The swept keys recorded in the manifest (``extra.sweep_keys``)."""
    try:
        return list(manifest(dir).get("extra", {}).get("sweep_keys", []))
    except FileNotFoundError:
        return []


def part_files(dir: str | Path, table: str = "runs") -> list[Path]:
    """Every finished part file of ``table``, sorted (temporary files start with ``.``)."""
    root = Path(dir) / table
    return sorted(p for p in root.rglob("*.parquet") if not p.name.startswith("."))


def _require(dir: str | Path, table: str) -> None:
    if not part_files(dir, table):
        raise FileNotFoundError(
            f"no {table} part files under {Path(dir) / table}: run "
            f"`broth sweep SCENARIO --out {dir}` first (or set BROTH_SWEEPS / BROTH_SWEEP_DIR)"
        )


def scan(dir: str | Path, table: str = "runs") -> pl.LazyFrame:
    """One table of a sweep folder as a LazyFrame, partition columns from the paths (polars' hive parsing).

    A ``broth run --out DIR`` folder (``DIR/<table>.parquet``, no partitions) works too.
    """
    single = Path(dir) / f"{table}.parquet"
    if not part_files(dir, table) and single.is_file():
        return pl.scan_parquet(single)
    _require(dir, table)
    return pl.scan_parquet(
        f"{Path(dir)}/{table}/**/*.parquet",
        hive_partitioning=True,
        try_parse_hive_dates=False,
    )


def _typed(values: list[str]) -> pl.DataType:
    """One type for a partition key: Int64 if every value is an integer, else Float64 if every value is a number, else String."""

    def ok(f) -> bool:
        try:
            for v in values:
                f(v)
            return True
        except ValueError:
            return False

    if ok(int):
        return pl.Int64
    if ok(float):
        return pl.Float64
    return pl.String


def scan_paths(dir: str | Path, table: str = "runs") -> pl.LazyFrame:
    """Like ``scan`` but parses ``key=value`` path segments itself (%XX decoded)."""
    _require(dir, table)
    base = Path(dir) / table
    files = part_files(dir, table)
    parts: list[dict[str, str]] = []
    for f in files:
        seg = {}
        for s in f.relative_to(base).parent.parts:
            if "=" in s:
                k, v = s.split("=", 1)
                seg[unquote(k)] = unquote(v)
        parts.append(seg)
    keys = list(dict.fromkeys(k for p in parts for k in p))
    types = {k: _typed([p[k] for p in parts if k in p]) for k in keys}
    frames = [
        pl.scan_parquet(f).with_columns(
            [pl.lit(p.get(k)).cast(types[k]).alias(k) for k in keys]
        )
        for f, p in zip(files, parts)
    ]
    return pl.concat(frames, how="diagonal_relaxed")


def load(dir: str | Path, table: str = "runs") -> pl.DataFrame:
    """One table of a sweep folder as a DataFrame."""
    return scan(dir, table).collect()


def load_runs(dir: str | Path) -> pl.DataFrame:
    """The runs table: one row per run, parameters as dotted columns (``world.robots``)."""
    return load(dir, "runs")


def load_robots(dir: str | Path) -> pl.DataFrame:
    """The robots table: one row per robot of each run."""
    return load(dir, "robots")


def load_series(dir: str | Path) -> pl.DataFrame:
    """The series table (``broth sweep ... --series SECONDS``): one row per run and time bin.

    Columns ``run_id``, ``scenario_hash``, ``seed``, ``t_start``, ``t_end`` (s),
    ``letters_placed``, ``words_completed``, ``collisions``, ``conflicts``
    (counts within the bin), plus the partition columns of the sweep. The
    bins cover [0, duration) whatever the warm-up.
    """
    return load(dir, "series")


def has_table(dir: str | Path, table: str) -> bool:
    """Whether the folder holds ``table``: a finished part file of a sweep, or a run's ``<table>.parquet``."""
    return bool(part_files(dir, table)) or (Path(dir) / f"{table}.parquet").is_file()


def load_runs_optional(dir: str | Path) -> pl.DataFrame | None:
    """The runs table, or None (with a note) when the folder holds no runs yet."""
    if not part_files(dir, "runs"):
        print(f"note: no runs under {Path(dir) / 'runs'}; skipping that part of the figure")
        return None
    return load_runs(dir)


def check_partitions(dir: str | Path, table: str = "runs") -> pl.DataFrame:
    """Asserts that polars' hive parsing and ``scan_paths`` give the same table; returns it."""
    a = scan(dir, table).collect()
    b = scan_paths(dir, table).collect().select(a.columns)
    keys = ["run_id", *(k for k in ("robot", "t_start") if k in a.columns)]  # one row per key
    a, b = a.sort(keys), b.sort(keys)
    if a.schema != b.schema:
        raise AssertionError(f"schemas differ:\n{a.schema}\n{b.schema}")
    if not a.equals(b):
        raise AssertionError("hive parsing and path parsing give different rows")
    return a


# ---------------------------------------------------------------- validation


def reference_runs(path: str | Path | None = None) -> pl.DataFrame:
    """The original Alphabet Soup's measured runs (``data/reference/alphasoup-original-runs.csv``).

    Columns ``robots``, ``seed``, ``warmup_s``, ``window_s``,
    ``letters_placed``, ``words_completed``, ``collisions``, ``evade_pct``
    (%), ``bucket_pickups``, ``bucket_setdowns``, ``letter_station_idle``,
    ``word_station_idle`` (0-1); one row per run of the original. Whole runs
    have ``warmup_s = 0, window_s = 600``; the 30 s windows have
    ``window_s = 30`` and start at ``warmup_s``.
    """
    return pl.read_csv(
        path or REFERENCE_CSV,
        schema_overrides={"robots": pl.Int64, "seed": pl.Int64, "warmup_s": pl.Float64,
                          "window_s": pl.Float64, "letters_placed": pl.Int64,
                          "words_completed": pl.Int64, "collisions": pl.Int64,
                          "evade_pct": pl.Float64, "bucket_pickups": pl.Int64,
                          "bucket_setdowns": pl.Int64, "letter_station_idle": pl.Float64,
                          "word_station_idle": pl.Float64},
    )


def reference_best_evade_runs(path: str | Path | None = None, labelled: bool = True) -> pl.DataFrame:
    """The original Alphabet Soup with Best Evade in place of its evasion (``data/reference/alphasoup-best-evade-runs.csv``).

    Columns ``robots``, ``be20_share`` (p: the share of robots on BE20, the
    others on BE2000), ``seed``, ``warmup_s``, ``window_s``,
    ``letters_placed``, ``words_completed``, ``collisions``, ``evade_pct``
    (%). Whole runs have ``warmup_s = 0, window_s = 600``, the last 30 s
    ``warmup_s = 570, window_s = 30``. With ``labelled`` (the default) the
    rows without a ``be20_share`` are left out (the README does not describe
    them).
    """
    t = pl.read_csv(
        path or REFERENCE_BE_CSV,
        schema_overrides={"robots": pl.Int64, "be20_share": pl.Float64, "seed": pl.Int64,
                          "warmup_s": pl.Float64, "window_s": pl.Float64,
                          "letters_placed": pl.Int64, "words_completed": pl.Int64,
                          "collisions": pl.Int64, "evade_pct": pl.Float64},
    )
    return t.filter(pl.col("be20_share").is_not_null()) if labelled else t


def series_windows(series: pl.DataFrame, starts, width: float = 30.0, by: list[str] | str = (),
                   metrics=("letters_placed", "words_completed")) -> pl.DataFrame:
    """Sums of a series table's bins over the windows [s, s + width) for each s in ``starts``.

    One row per run (``run_id``, ``seed``, the ``by`` columns) and window,
    with ``window_start`` (s) and the summed ``metrics``. A bin belongs to a
    window when it lies inside it; a window whose bins do not cover all of
    it (the run is shorter, or the bins do not line up with its edges) is
    left out, so a short run yields only the windows it has.
    """
    by = [by] if isinstance(by, str) else list(by)
    keys = ["run_id", "seed", *by]
    eps = 1e-6
    frames = []
    for s in starts:
        s = float(s)
        w = series.filter((pl.col("t_start") >= s - eps) & (pl.col("t_end") <= s + width + eps))
        if w.is_empty():
            continue
        g = (
            w.group_by(keys)
            .agg(
                (pl.col("t_end") - pl.col("t_start")).sum().alias("_covered"),
                *[pl.col(m).sum() for m in metrics],
            )
            .filter((pl.col("_covered") - width).abs() < 1e-6 * max(1.0, width))
            .drop("_covered")
            .with_columns(pl.lit(s).alias("window_start"))
        )
        frames.append(g)
    if not frames:
        schema = {k: series.schema[k] for k in keys} | {m: pl.Int64 for m in metrics}
        return pl.DataFrame(schema=schema | {"window_start": pl.Float64})
    return pl.concat(frames, how="vertical_relaxed").sort(*by, "window_start", "seed")


def protocol(runs: pl.DataFrame) -> tuple[float, float]:
    """A runs table's (duration, warmup), s; raises if its runs differ."""
    d, w = runs["duration"].unique().to_list(), runs["warmup"].unique().to_list()
    if len(d) != 1 or len(w) != 1:
        raise ValueError(f"runs of several protocols: durations {d}, warm-ups {w}")
    return float(d[0]), float(w[0])


# ---------------------------------------------------------------- labels


def selector_p(selector: str) -> float:
    """The p of ``population_mix:p`` / ``individual_mix:p`` (NaN otherwise)."""
    m = re.fullmatch(r"\w+_mix:([0-9.]+)", selector)
    return float(m.group(1)) if m else math.nan


def _method_name(action: str) -> str:
    name, _, arg = action.partition(":")
    pretty = {
        "repel": "Repel",
        "noise": "Noise",
        "aggression": "Aggression",
        "best_evade": "BestEvade",
        "original": "Original",
        "dynamic_window": "DynamicWindow",
    }.get(name, name)
    return pretty


def method_label(selector: str, actions: str | list[str] | None = None) -> str:
    """A readable method name: ``fixed:K`` -> the K-th action (from the runs' ``avoidance.actions``)."""
    if isinstance(actions, str):
        actions = json.loads(actions)
    m = re.fullmatch(r"fixed:(\d+)", selector)
    if m and actions and int(m.group(1)) < len(actions):
        return _method_name(actions[int(m.group(1))])
    return {
        "random": "Random",
        "ei_adaptation": "EI-adaptation",
        "ei_learning": "EI-learning",
        "q_learning": "Q-learning",
        "ctql": "CTQL",
    }.get(selector, selector)


A0_LABELS = {
    "zero": "EI (A0 = 0)",
    "same": "Same action",
    "avg_time": "Average over time",
    "avg_actions": "Average over actions",
    "min_actions": "Minimum over actions",
    "max_actions": "Maximum over actions",
}


# ---------------------------------------------------------------- statistics

# Two-sided 97.5% quantiles of Student's t for 1..30 degrees of freedom (as src/sweep/stats.rs).
_T975 = [
    12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179,
    2.160, 2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064,
    2.060, 2.056, 2.052, 2.048, 2.045, 2.042,
]


def t975(df: float) -> float:
    """The 0.975 quantile of Student's t (table to 30, then Cornish-Fisher), as ``broth summarize``."""
    if df is None or math.isnan(df) or df < 1:
        return math.nan
    if df <= 30:
        lo, hi = math.floor(df), math.ceil(df)
        if lo == hi:
            return _T975[lo - 1]
        a, b = _T975[lo - 1], _T975[hi - 1]
        w = (1 / lo - 1 / df) / (1 / lo - 1 / hi)
        return a + w * (b - a)
    z = 1.959963985
    return (
        z
        + (z**3 + z) / (4 * df)
        + (5 * z**5 + 16 * z**3 + 3 * z) / (96 * df**2)
        + (3 * z**7 + 19 * z**5 + 17 * z**3 - 15 * z) / (384 * df**3)
    )


def mean_ci(df: pl.DataFrame, by: list[str] | str, metrics: list[str] | str) -> pl.DataFrame:
    """Per group of ``by``: n, and for each metric M, ``M_mean``, ``M_sd``, ``M_lo``, ``M_hi`` (95% CI, Student t).

    With one run in a group, sd and the interval are NaN-free: the interval
    collapses to the mean (so small sweeps still plot).
    """
    by = [by] if isinstance(by, str) else list(by)
    metrics = [metrics] if isinstance(metrics, str) else list(metrics)
    aggs = [pl.len().alias("n")]
    for m in metrics:
        x = pl.col(m).cast(pl.Float64)
        aggs += [x.mean().alias(f"{m}_mean"), x.std().alias(f"{m}_sd")]
    out = df.group_by(by).agg(aggs).sort(by)
    out = out.with_columns(
        pl.Series("_t", [t975(n - 1) if n > 1 else 0.0 for n in out["n"]], dtype=pl.Float64)
    )
    cols = []
    for m in metrics:
        half = pl.col(f"{m}_sd").fill_null(0.0).fill_nan(0.0) * pl.col("_t") / pl.col("n").sqrt()
        cols += [
            (pl.col(f"{m}_mean") - half).alias(f"{m}_lo"),
            (pl.col(f"{m}_mean") + half).alias(f"{m}_hi"),
        ]
    return out.with_columns(cols).drop("_t")


def fit_line(x, y) -> tuple[float, float, float]:
    """Least-squares line y = a + b x: returns (b, a, R^2). NaN when x does not vary."""
    xs = [float(v) for v in x]
    ys = [float(v) for v in y]
    n = len(xs)
    if n < 2:
        return math.nan, math.nan, math.nan
    mx, my = sum(xs) / n, sum(ys) / n
    sxx = sum((v - mx) ** 2 for v in xs)
    syy = sum((v - my) ** 2 for v in ys)
    sxy = sum((u - mx) * (v - my) for u, v in zip(xs, ys))
    if sxx == 0:
        return math.nan, math.nan, math.nan
    b = sxy / sxx
    a = my - b * mx
    r2 = (sxy * sxy) / (sxx * syy) if syy > 0 else math.nan
    return b, a, r2
