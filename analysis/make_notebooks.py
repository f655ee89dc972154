#!/usr/bin/env python3
"""Writes the analysis notebooks (analysis/*.ipynb) from the cell sources below.

The notebooks are generated so that they stay reviewable: edit this file,
then run ``python analysis/make_notebooks.py`` and commit both. They are
written without outputs and with stable cell ids, so regenerating an
unchanged file gives identical bytes. ``--check`` exits 1 if a committed
notebook differs from what this script writes (``analysis/run_notebooks.sh``
executes them on a small sweep).
"""

from __future__ import annotations

import sys
from pathlib import Path

import nbformat
from nbformat.v4 import new_code_cell, new_markdown_cell, new_notebook

HERE = Path(__file__).resolve().parent

SETUP = """\
import sys
from pathlib import Path

# broth_data.py sits next to the notebooks (analysis/); find it from the repo root too.
for d in (Path.cwd(), Path.cwd() / "analysis", Path.cwd().parent / "analysis"):
    if (d / "broth_data.py").exists():
        sys.path.insert(0, str(d))
        break
import broth_data as bd
import matplotlib.pyplot as plt
import polars as pl

pl.Config.set_tbl_rows(40)
pl.Config.set_tbl_cols(12)
"""


def describe_cell(var: str = "runs") -> str:
    return f"""\
seeds = {var}.group_by(bd.sweep_keys(SWEEP) or ["scenario_hash"]).len()["len"]
print(f"{{{var}.height}} runs from {{SWEEP}}; {{seeds.min()}}..{{seeds.max()}} seeds per point; "
      f"duration {{{var}['duration'][0]:g}} s, measured over [{{{var}['warmup'][0]:g}}, {{{var}['duration'][0]:g}}] s")
"""


def fig6() -> list:
    return [
        new_markdown_cell(
            """\
# Figure 6: letters placed vs group size, per method

Mirrors the paper's Figure 6 (§5.2.1; Douchan & Kaminka 2016): homogeneous
swarms of each reactive method (Repel, Noise, Aggression, BestEvade,
Original), *Random* (every robot draws a method at every conflict) and
EI-adaptation (stateless Q-learning, α 0.5, ε 0.1), at 10 to 40 robots.
Each point is the mean over seeds with its 95% confidence interval
(Student t), drawn as a band.

The sweep:

```sh
broth sweep scenarios/paper/fig6-methods-by-group-size.toml --out analysis/sweeps/fig6-methods-by-group-size
```

The folder is read from `$BROTH_SWEEP_DIR`, else
`$BROTH_SWEEPS/fig6-methods-by-group-size` (default `analysis/sweeps/`).
The figure is saved as `fig6_group_size.png` (in `$BROTH_FIGURE_DIR`, default
the notebook's folder)."""
        ),
        new_code_cell(SETUP),
        new_code_cell(
            """\
SWEEP = bd.sweep_dir("fig6-methods-by-group-size", env="BROTH_SWEEP_DIR")
runs = bd.load_runs(SWEEP)
"""
            + describe_cell()
        ),
        new_code_cell(
            """\
# Method names: fixed:K is the K-th entry of avoidance.actions.
actions = runs["avoidance.actions"][0]
selectors = bd.manifest(SWEEP)["extra"]["plan"]["axes"]["avoidance.selector"]
labels = {s: bd.method_label(s, actions) for s in selectors}
runs = runs.with_columns(pl.col("avoidance.selector").replace_strict(labels).alias("method"))
stats = bd.mean_ci(runs, ["method", "world.robots"], "letters_placed")
stats"""
        ),
        new_code_cell(
            """\
fig, ax = plt.subplots(figsize=(7, 4.5))
for sel in selectors:
    name = labels[sel]
    s = stats.filter(pl.col("method") == name).sort("world.robots")
    if s.is_empty():
        continue
    x = s["world.robots"].to_numpy()
    line, = ax.plot(x, s["letters_placed_mean"].to_numpy(), marker="o", label=name)
    ax.fill_between(x, s["letters_placed_lo"].to_numpy(), s["letters_placed_hi"].to_numpy(),
                    color=line.get_color(), alpha=0.15, linewidth=0)
ax.set_xlabel("group size (robots)")
ax.set_ylabel("letters placed (mean, 95% CI)")
ax.set_xticks(sorted(runs["world.robots"].unique().to_list()))
ax.set_title(f"Figure 6: methods by group size ({stats['n'].min()}+ seeds per point)")
ax.legend(fontsize="small", ncol=2)
ax.grid(alpha=0.3)
fig.tight_layout()
out = bd.figure_path("fig6_group_size.png")
fig.savefig(out, dpi=120)
print("saved", out)"""
        ),
    ]


def mix_stats_cell() -> str:
    return """\
def mix_stats(runs):
    \"\"\"Mean and 95% CI of the action-0 time fraction (in %) and letters placed, per p.\"\"\"
    r = runs.with_columns(
        pl.col("avoidance.selector").map_elements(bd.selector_p, return_dtype=pl.Float64).alias("p"),
        (pl.col("action0_fraction_time") * 100).alias("be20_percent"),
    )
    return bd.mean_ci(r, "p", ["be20_percent", "letters_placed"]).sort("be20_percent_mean")


def point_stats(runs, by):
    r = runs.with_columns((pl.col("action0_fraction_time") * 100).alias("be20_percent"))
    return bd.mean_ci(r, by, ["be20_percent", "letters_placed"])


def draw_mix(ax, s, label, **kw):
    \"\"\"A mix as a line through its p points, with the letters CI as error bars.\"\"\"
    x, y = s["be20_percent_mean"].to_numpy(), s["letters_placed_mean"].to_numpy()
    yerr = [y - s["letters_placed_lo"].to_numpy(), s["letters_placed_hi"].to_numpy() - y]
    ax.errorbar(x, y, yerr=yerr, marker="o", markersize=4, capsize=2, label=label, **kw)


def draw_point(ax, row, label, marker):
    \"\"\"A learner as one point with x and y 95% CI error bars.\"\"\"
    x, y = row["be20_percent_mean"], row["letters_placed_mean"]
    ax.errorbar([x], [y],
                xerr=[[x - row["be20_percent_lo"]], [row["be20_percent_hi"] - x]],
                yerr=[[y - row["letters_placed_lo"]], [row["letters_placed_hi"] - y]],
                marker=marker, markersize=9, linestyle="none", capsize=3, label=label)
"""


def fig7() -> list:
    return [
        new_markdown_cell(
            """\
# Figure 7: letters placed vs fraction of action 0, individual and population mixes

Mirrors the paper's Figure 7 (§5.2.1): 20 robots choosing between BestEvade
for 20 ms (BE20, action 0) and for 2000 ms (BE2000, action 1).

- *Individual mix*: every robot takes BE20 with probability p at every conflict.
- *Population mix*: round(p·20) robots always take BE20, the others always BE2000.
- *EI-adaptation* (α 0.5, ε 0.1) and *EI-learning* (α 0.05, ε 0.02): learners, drawn as points.

The x-axis is the swarm's share of avoidance time spent on BE20 (the runs
table's `action0_fraction_time`), as in the paper; every p (and learner) is
drawn at its mean, with 95% confidence intervals. Sweeps:

```sh
for s in fig7-individual-mix fig7-population-mix fig7-ei-learners; do
  broth sweep scenarios/paper/$s.toml --out analysis/sweeps/$s
done
```

Folders: `$BROTH_SWEEP_FIG7_INDIVIDUAL_MIX`, `$BROTH_SWEEP_FIG7_POPULATION_MIX`,
`$BROTH_SWEEP_FIG7_EI_LEARNERS`, else `$BROTH_SWEEPS/<name>` (default
`analysis/sweeps/`). Saves `fig7_mixes.png`."""
        ),
        new_code_cell(SETUP),
        new_code_cell(
            """\
dirs = {name: bd.sweep_dir(name) for name in ("fig7-individual-mix", "fig7-population-mix", "fig7-ei-learners")}
individual = bd.load_runs(dirs["fig7-individual-mix"])
population = bd.load_runs(dirs["fig7-population-mix"])
learners = bd.load_runs_optional(dirs["fig7-ei-learners"])
for name, r in [("individual mix", individual), ("population mix", population), ("learners", learners)]:
    if r is not None:
        print(f"{name}: {r.height} runs, duration {r['duration'][0]:g} s, warmup {r['warmup'][0]:g} s")"""
        ),
        new_code_cell(mix_stats_cell()),
        new_code_cell(
            """\
ind, pop = mix_stats(individual), mix_stats(population)
pts = point_stats(learners, "avoidance.selector") if learners is not None else None
pop"""
        ),
        new_code_cell(
            """\
fig, ax = plt.subplots(figsize=(7, 4.5))
draw_mix(ax, ind, "individual mix")
draw_mix(ax, pop, "population mix")
if pts is not None:
    for row, marker in zip(pts.iter_rows(named=True), "*Dsv^"):
        draw_point(ax, row, bd.method_label(row["avoidance.selector"]), marker)
ax.set_xlabel("time on BE20 (% of avoidance time)")
ax.set_ylabel("letters placed (mean, 95% CI)")
ax.set_xlim(-3, 103)
ax.set_title("Figure 7: BE20 / BE2000 mixes and EI learners, 20 robots")
ax.legend(fontsize="small")
ax.grid(alpha=0.3)
fig.tight_layout()
out = bd.figure_path("fig7_mixes.png")
fig.savefig(out, dpi=120)
print("saved", out)"""
        ),
    ]


def fig9() -> list:
    return [
        new_markdown_cell(
            """\
# Figure 9: AEI approximations with Q-learning and continuous-time Q-learning

Mirrors the paper's Figure 9 (§5.3): 20 robots choosing between BE20 (action
0) and BE2000 (action 1), learning with the AEI-hat reward under each
approximation of A0 (§4.1; A0 = 0 is the EI reward), with stateless
Q-learning (α 0.05, ε 0.02; top) and continuous-time Q-learning (Algorithm 1,
τ 10 s, ε 0.02; bottom). The line is the population mix of Figure 7; every
approximation is one point at its mean share of avoidance time on BE20, with
95% confidence intervals. Sweeps:

```sh
for s in fig9-aei-q-learning fig9-aei-ctql fig7-population-mix; do
  broth sweep scenarios/paper/$s.toml --out analysis/sweeps/$s
done
```

Folders: `$BROTH_SWEEP_FIG9_AEI_Q_LEARNING`, `$BROTH_SWEEP_FIG9_AEI_CTQL`,
`$BROTH_SWEEP_FIG7_POPULATION_MIX`, else `$BROTH_SWEEPS/<name>`. Saves
`fig9_learners.png`."""
        ),
        new_code_cell(SETUP),
        new_code_cell(
            """\
q = bd.load_runs(bd.sweep_dir("fig9-aei-q-learning"))
ctql = bd.load_runs(bd.sweep_dir("fig9-aei-ctql"))
population = bd.load_runs_optional(bd.sweep_dir("fig7-population-mix"))
for name, r in [("Q-learning", q), ("CTQL", ctql), ("population mix", population)]:
    if r is not None:
        print(f"{name}: {r.height} runs, duration {r['duration'][0]:g} s, warmup {r['warmup'][0]:g} s")"""
        ),
        new_code_cell(mix_stats_cell()),
        new_code_cell(
            """\
order = list(bd.A0_LABELS)
q_pts, ctql_pts = point_stats(q, "learning.a0"), point_stats(ctql, "learning.a0")
pop = mix_stats(population) if population is not None else None
pl.concat([q_pts.with_columns(pl.lit("q_learning").alias("learner")),
           ctql_pts.with_columns(pl.lit("ctql").alias("learner"))])"""
        ),
        new_code_cell(
            """\
fig, axes = plt.subplots(2, 1, figsize=(7, 8), sharex=True)
for ax, pts, title in [(axes[0], q_pts, "stateless Q-learning (α 0.05, ε 0.02)"),
                       (axes[1], ctql_pts, "continuous-time Q-learning (τ 10 s, ε 0.02)")]:
    if pop is not None:
        draw_mix(ax, pop, "population mix", color="0.5")
    rows = {r["learning.a0"]: r for r in pts.iter_rows(named=True)}
    for a0, marker in zip([a for a in order if a in rows] + [a for a in rows if a not in order], "*Dsv^<>ph"):
        draw_point(ax, rows[a0], bd.A0_LABELS.get(a0, a0), marker)
    ax.set_title(f"Figure 9: AEI approximations, {title}", fontsize="medium")
    ax.set_ylabel("letters placed (mean, 95% CI)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize="x-small")
axes[1].set_xlabel("time on BE20 (% of avoidance time)")
axes[1].set_xlim(-3, 103)
fig.tight_layout()
out = bd.figure_path("fig9_learners.png")
fig.savefig(out, dpi=120)
print("saved", out)"""
        ),
    ]


def co_vs_letters() -> list:
    return [
        new_markdown_cell(
            """\
# Coordination overhead vs letters placed (Theorem 1)

The paper's Theorem 1 (§3.3.1) shows that, under its cost and gain
assumptions, the swarm's utility is a *linear decreasing* function of the
coordination overhead,

$$U(h^C) = -\\alpha T \\cdot CO(h^C) + T(\\alpha - n\\beta),$$

with $CO = \\frac{1}{T}\\sum_i \\sum_j A_i(h^j)$ the swarm's total avoidance
time over the task time. Here each run is a point: `coordination_overhead`
(Σ avoidance time of all robots / measured window, so between 0 and n) against
`letters_placed` over the same window. We fit a least-squares line over all
runs and, since the intercept $T(\\alpha - n\\beta)$ depends on the group size
$n$, one per group size, and report $R^2$.

Default sweep: Figure 6's (methods × group sizes), from `$BROTH_SWEEP_DIR`,
else `$BROTH_SWEEPS/fig6-methods-by-group-size`; any sweep folder works.
Saves `co_vs_letters.png`."""
        ),
        new_code_cell(SETUP),
        new_code_cell(
            """\
SWEEP = bd.sweep_dir("fig6-methods-by-group-size", env="BROTH_SWEEP_DIR")
runs = bd.load_runs(SWEEP)
"""
            + describe_cell()
        ),
        new_code_cell(
            """\
b, a, r2 = bd.fit_line(runs["coordination_overhead"], runs["letters_placed"])
print(f"all runs: letters = {a:.2f} {b:+.3f} * CO, R^2 = {r2:.3f} ({runs.height} runs)")
fits = []
for (n,), g in sorted(runs.group_by(["world.robots"]), key=lambda kv: kv[0][0]):
    gb, ga, gr2 = bd.fit_line(g["coordination_overhead"], g["letters_placed"])
    fits.append({"world.robots": n, "runs": g.height, "slope": gb, "intercept": ga, "r2": gr2})
fits = pl.DataFrame(fits)
fits"""
        ),
        new_code_cell(
            """\
fig, ax = plt.subplots(figsize=(7, 4.5))
sizes = fits["world.robots"].to_list()
for i, n in enumerate(sizes):
    g = runs.filter(pl.col("world.robots") == n)
    color = f"C{i % 10}"
    ax.scatter(g["coordination_overhead"], g["letters_placed"], s=14, alpha=0.6, color=color, label=f"{n} robots")
    f = fits.row(i, named=True)
    if len(sizes) > 1 and f["slope"] == f["slope"]:  # a per-size line, when it exists (not NaN)
        xs = [g["coordination_overhead"].min(), g["coordination_overhead"].max()]
        ax.plot(xs, [f["intercept"] + f["slope"] * x for x in xs], color=color, linewidth=1,
                linestyle="--", label=f"fit, {n} robots: R² {f['r2']:.2f}")
if b == b:
    xs = [runs["coordination_overhead"].min(), runs["coordination_overhead"].max()]
    ax.plot(xs, [a + b * x for x in xs], color="black", linewidth=1.5,
            label=f"least squares, all runs: R² {r2:.2f}")
ax.set_xlabel("coordination overhead CO (Σ avoidance time / window)")
ax.set_ylabel("letters placed")
ax.set_title("CO vs letters placed (Theorem 1: linear, decreasing)")
ax.legend(fontsize="x-small")
ax.grid(alpha=0.3)
fig.tight_layout()
out = bd.figure_path("co_vs_letters.png")
fig.savefig(out, dpi=120)
print("saved", out)"""
        ),
    ]


def validation() -> list:
    return [
        new_markdown_cell(
            """\
# Validation: broth against the original Alphabet Soup and the paper's figures

Two kinds of comparison, each drawn with 95% confidence intervals (Student t)
over seeds:

1. **Against measured runs of the original Java simulator**
   (`data/reference/alphasoup-original-runs.csv` and
   `alphasoup-best-evade-runs.csv`; their README says how they were made):
   broth with the original's evasion (`original`), the greedy allocator and
   the default world.
   - (i) letters placed in a whole 600 s run against the number of robots;
   - (ii) letters placed per 30 s window over the run (windows starting at
     0, 100, …, 500, 570 s) at 10, 20 and 40 robots, from broth's time
     series, with the paper's protocol (the last 30 s) as its own sweep;
   - (iii) words completed in 600 s against the number of robots;
   - (vii) BestEvade in the original: BE20 / BE2000 population mixes at 20
     robots, over whole runs and in the last 30 s, with the share of time
     spent evading;
   - (viii) collisions, evasion, buckets and stations of the `original`
     swarm at 10–40 robots.
   A seed of the original is a sample, not a repeatable run: only
   distributions are compared.
2. **Against the paper's qualitative results** (Kaminka & Douchan, §5):
   (iv) Figure 6, (v) Figure 7 and (vi) Figure 9, from the sweeps of
   `scenarios/paper/`; Figures 7 and 9 also over whole 600 s runs (the sums
   of their time series' bins) beside the paper's last 30 s.

Last, the **targets table**: each target computed, with pass / fail (n/a
when the sweep it needs is not at the size or protocol it is about), saved
as `validation_targets.csv`.

The full-size run, which also renders the figures into `docs/validation/`
(see `docs/validation.md`):

```sh
bash analysis/render_validation.sh      # every sweep at the paper's sizes, then this notebook
```

or by hand:

```sh
broth sweep scenarios/validation/original-by-robots.toml --series 10 --out analysis/sweeps/original-by-robots
broth sweep scenarios/validation/paper-protocol.toml --out analysis/sweeps/paper-protocol
broth sweep scenarios/validation/best-evade-mixes.toml --series 10 --out analysis/sweeps/best-evade-mixes
broth sweep scenarios/paper/fig6-methods-by-group-size.toml --out analysis/sweeps/fig6-methods-by-group-size
for s in scenarios/paper/fig7-*.toml scenarios/paper/fig9-*.toml; do
  broth sweep "$s" --series 10 --out "analysis/sweeps/$(basename "$s" .toml)"
done
```

Folders: `$BROTH_SWEEP_<STEM>` (e.g. `$BROTH_SWEEP_ORIGINAL_BY_ROBOTS`), else
`$BROTH_SWEEPS/<stem>` (default `analysis/sweeps/`). Figures and the table
go to `$BROTH_FIGURE_DIR` (default: the notebook's folder).
`$BROTH_VALIDATION_NO_SERIES` (set by `run_notebooks.sh` when the broth
binary has no `--series`) skips what needs a `series` table — figure (ii),
the decay target, the last 30 s of (vii), the whole runs of Figures 7 and
9 — instead of failing on the missing table."""
        ),
        new_code_cell(SETUP + "\nimport math\nimport os\n\nfrom IPython.display import Markdown, display\n"),
        new_markdown_cell(
            """\
## The data

`original-by-robots`: whole 600 s runs (warm-up 0) at 10–40 robots, with a
`series` table of 10 s bins from which the 30 s windows are summed.
`paper-protocol`: 600 s runs measured over [570, 600] s at 10, 20 and 40
robots. A broth run does not depend on its warm-up (it only moves the
measurement window), so both sweeps' runs of one seed are the same
trajectory; the checks below use that."""
        ),
        new_code_cell(
            """\
REF = bd.reference_runs()
WINDOW = 30.0  # s, the original's windowed measurements
STARTS = sorted(REF.filter(pl.col("window_s") == WINDOW)["warmup_s"].unique().to_list())
NO_SERIES = os.environ.get("BROTH_VALIDATION_NO_SERIES", "") not in ("", "0")

BY_ROBOTS = bd.sweep_dir("original-by-robots")
PROTOCOL = bd.sweep_dir("paper-protocol")
by_robots = bd.load_runs(BY_ROBOTS)
protocol_runs = bd.load_runs(PROTOCOL)
if bd.has_table(BY_ROBOTS, "series"):
    series = bd.load_series(BY_ROBOTS)
elif NO_SERIES:
    series = None
    print("note: this broth has no --series flag (BROTH_VALIDATION_NO_SERIES is set): "
          "figure (ii) and the decay target are skipped")
else:
    raise FileNotFoundError(
        f"no series table under {BY_ROBOTS}: sweep scenarios/validation/original-by-robots.toml "
        "with --series 10 (or set BROTH_VALIDATION_NO_SERIES=1 to skip what needs it)")

for name, folder, r in [("original-by-robots", BY_ROBOTS, by_robots), ("paper-protocol", PROTOCOL, protocol_runs)]:
    dur, wu = bd.protocol(r)
    n = r.group_by("world.robots").len()["len"]
    print(f"{name}: {r.height} runs from {folder}; robots {sorted(r['world.robots'].unique().to_list())}, "
          f"{n.min()}..{n.max()} seeds each; actions {r['avoidance.actions'].unique().to_list()}, "
          f"selector {r['avoidance.selector'].unique().to_list()}; duration {dur:g} s, measured over [{wu:g}, {dur:g}] s")
if series is not None:
    width = series["t_end"] - series["t_start"]
    print(f"series: {series.height} bins of {width.min():g}..{width.max():g} s from {series['run_id'].n_unique()} runs")
print(f"original: {REF.height} runs; whole runs at {sorted(REF.filter(pl.col('window_s') == 600)['robots'].unique().to_list())} robots; "
      f"{WINDOW:g} s windows starting at {[int(s) for s in STARTS]} s at "
      f"{sorted(REF.filter(pl.col('window_s') == WINDOW)['robots'].unique().to_list())} robots")"""
        ),
        new_code_cell(
            """\
TARGETS = []


def _f(x):
    return math.nan if x is None else float(x)


def add_target(target, case, value, compared_with, criterion, ok, note=""):
    \"\"\"One row of the targets table; ok None means not assessed (status n/a).\"\"\"
    v, c = _f(value), _f(compared_with)
    TARGETS.append({
        "target": target, "case": case, "value": v, "compared_with": c,
        "ratio": v / c if not (math.isnan(v) or math.isnan(c) or c == 0) else math.nan,
        "criterion": criterion,
        "status": "n/a" if ok is None else ("pass" if ok else "fail"),
        "note": note,
    })


def mean_at(stats, metric, **where):
    \"\"\"The mean of metric in the stats row matching where (NaN if none).\"\"\"
    s = stats
    for k, v in where.items():
        s = s.filter(pl.col(k) == v)
    return s[f"{metric}_mean"][0] if s.height else math.nan


def protocol_note(d, w, want):
    return "" if (d, w) == want else f"runs of {d:g} s measured from {w:g} s, not {want[0]:g} s from {want[1]:g} s"


def errorbars(ax, stats, x, metric, dx=0.0, **kw):
    \"\"\"Mean and 95% CI of metric per x, as points joined by a line with error bars.\"\"\"
    s = stats.sort(x)
    xs, y = s[x].to_numpy() + dx, s[f"{metric}_mean"].to_numpy()
    yerr = [y - s[f"{metric}_lo"].to_numpy(), s[f"{metric}_hi"].to_numpy() - y]
    return ax.errorbar(xs, y, yerr=yerr, capsize=3, markersize=5, **kw)


def side_by_side(ours, ours_keys, ref, ref_keys, metric, ref_metric=None, digits=1):
    \"\"\"broth's and the original's n, mean and 95% CI of metric (the original's: ref_metric) in one table, with their ratio.\"\"\"
    def cols(who, m):
        return [pl.col("n").alias(f"{who} n"), pl.col(f"{m}_mean").round(digits).alias(f"{who} mean"),
                pl.col(f"{m}_lo").round(digits).alias(f"{who} lo"), pl.col(f"{m}_hi").round(digits).alias(f"{who} hi"),
                pl.col(f"{m}_mean").alias(f"_{who}")]
    a = ref.select([pl.col(k).cast(pl.Float64).alias(k2) for k, k2 in zip(ref_keys, ours_keys)] + cols("original", ref_metric or metric))
    b = ours.select([pl.col(k).cast(pl.Float64) for k in ours_keys] + cols("broth", metric))
    j = a.join(b, on=ours_keys, how="full", coalesce=True).sort(ours_keys)
    return j.with_columns((pl.col("_broth") / pl.col("_original")).round(3).alias("ratio")).drop("_broth", "_original")


def series_of(name, folder, runs):
    \"\"\"The series table of a sweep, checked to hold bins of every run; None (with a note) when there is none and NO_SERIES is set.\"\"\"
    if bd.has_table(folder, "series"):
        s = bd.load_series(folder)
        missing = runs.filter(~pl.col("run_id").is_in(s["run_id"].unique().implode())).height
        if missing:
            raise ValueError(f"{name}: {missing} of {runs.height} runs have no bins in the series table under {folder}: "
                             "sweep it again with --series 10 (render_validation.sh: FORCE=1)")
        return s
    if NO_SERIES:
        print(f"note: no series table under {folder} (BROTH_VALIDATION_NO_SERIES is set): what needs it is skipped")
        return None
    raise FileNotFoundError(f"no series table under {folder}: sweep {name} with --series 10 "
                            "(or set BROTH_VALIDATION_NO_SERIES=1 to skip what needs it)")


def whole_runs(runs, series):
    \"\"\"runs with letters_placed replaced by the sum of all of the run's bins, the whole run from 0 s (None without a series).

    The other columns (action0_fraction_time among them) stay those of the measured window.
    \"\"\"
    if series is None:
        return None
    d, _ = bd.protocol(runs)
    w = bd.series_windows(series, [0.0], d, metrics=("letters_placed",))
    return runs.drop("letters_placed").join(w.select("run_id", "letters_placed"), on="run_id", how="inner")


ORIGINAL = dict(color="black", marker="s", linestyle="--")
BROTH = dict(color="C0", marker="o", linestyle="-")"""
        ),
        new_markdown_cell(
            """\
## (i) Letters placed in 600 s against the number of robots

Whole runs from a cold start. Target: broth's mean within 10% of the
original's at 10, 20, 30 and 40 robots (the grey bars)."""
        ),
        new_code_cell(
            """\
d, w = bd.protocol(by_robots)
whole_note = protocol_note(d, w, (600.0, 0.0))
whole = REF.filter((pl.col("warmup_s") == 0) & (pl.col("window_s") == 600))
ref_whole = bd.mean_ci(whole, "robots", ["letters_placed", "words_completed"])
ours_whole = bd.mean_ci(by_robots, "world.robots", ["letters_placed", "words_completed"])
if whole_note:
    print("note: original-by-robots has", whole_note, "- the totals are not comparable; targets n/a")

fig, ax = plt.subplots(figsize=(7, 4.5))
for i, (n, m) in enumerate(zip(ref_whole["robots"], ref_whole["letters_placed_mean"])):
    ax.fill_between([n - 2.5, n + 2.5], 0.9 * m, 1.1 * m, color="0.88", linewidth=0,
                    label="target: the original's mean ± 10%" if i == 0 else None)
errorbars(ax, ref_whole, "robots", "letters_placed", dx=-0.6,
          label=f"original Alphabet Soup ({ref_whole['n'].min()} seeds)", **ORIGINAL)
errorbars(ax, ours_whole, "world.robots", "letters_placed", dx=0.6,
          label=f"broth ({ours_whole['n'].min()}+ seeds)", **BROTH)
ax.set_xlabel("robots")
ax.set_ylabel(f"letters placed in {d - w:g} s (mean, 95% CI)")
ax.set_xticks(sorted(set(ref_whole["robots"].to_list()) | set(ours_whole["world.robots"].to_list())))
ax.set_ylim(bottom=0)
ax.set_title("(i) Letters placed in a whole run, original evasion")
ax.legend(fontsize="small", loc="best")
ax.grid(alpha=0.3)
fig.tight_layout()
out = bd.figure_path("validation_letters_600s.png")
fig.savefig(out, dpi=120)
print("saved", out)

for n in ref_whole["robots"].to_list():
    ours, ref = mean_at(ours_whole, "letters_placed", **{"world.robots": n}), mean_at(ref_whole, "letters_placed", robots=n)
    ok = None if whole_note or math.isnan(ours) else abs(ours / ref - 1) <= 0.10
    add_target("letters in 600 s", f"{n} robots", ours, ref, "within 10% of the original's mean", ok,
               whole_note or ("" if not math.isnan(ours) else "no broth runs at this size"))
side_by_side(ours_whole, ["world.robots"], ref_whole, ["robots"], "letters_placed")"""
        ),
        new_markdown_cell(
            """\
## (ii) Letters placed per 30 s window over the run

broth's windows are sums of the 10 s bins of the `series` table of
`original-by-robots` (one 600 s run gives every window); the original's are
separate runs reset at the window's start. The diamond at 570 s is the
`paper-protocol` sweep (its own runs, more seeds). Targets: the last 30 s
within 25% of the original's mean at 10, 20 and 40 robots; the decay — at 10
and 20 robots broth's window at 100 s at least 1.4 times its window at 570 s
(the original's ratio is 2.0 and 2.8).

First, the checks that tie the tables together: the bins of a run add up to
its totals over the measured window, and a `paper-protocol` run's letters
equal the same seed's [570, 600) bins."""
        ),
        new_code_cell(
            """\
def check(label, bad, total):
    print(f"check: {label}: " + (f"ok ({total} runs)" if bad == 0 else f"DIFFERS in {bad} of {total} runs"))


if series is not None:
    eps = 1e-6
    metrics = [m for m in ("letters_placed", "words_completed", "collisions", "conflicts") if m in series.columns]
    inside = series.filter(pl.col("t_start") >= w - eps)  # the bins of the measured window [w, d)
    totals = inside.group_by("run_id").agg([pl.col(m).sum().alias(f"{m}_bins") for m in metrics])
    j = by_robots.select("run_id", *metrics).join(totals, on="run_id", how="left")
    for m in metrics:
        check(f"original-by-robots: {m} = the sum of its bins", j.filter(pl.col(m) != pl.col(f"{m}_bins").fill_null(-1)).height, j.height)
    dp, wp = bd.protocol(protocol_runs)
    if dp == d:
        last = bd.series_windows(series, [wp], dp - wp, by="world.robots", metrics=("letters_placed",))
        j = protocol_runs.select("world.robots", "seed", "letters_placed").join(
            last.select("world.robots", "seed", pl.col("letters_placed").alias("from_bins")),
            on=["world.robots", "seed"], how="inner")
        check(f"paper-protocol letters = the same seed's bins from {wp:g} s", j.filter(pl.col("letters_placed") != pl.col("from_bins")).height, j.height)
else:
    print("note: no series table; the checks are skipped")"""
        ),
        new_code_cell(
            """\
windows = REF.filter(pl.col("window_s") == WINDOW)
ref_win = bd.mean_ci(windows, ["robots", "warmup_s"], "letters_placed")
sizes = sorted(windows["robots"].unique().to_list())
dp, wp = bd.protocol(protocol_runs)
last_note = protocol_note(dp, wp, (600.0, 570.0))
ours_last = bd.mean_ci(protocol_runs, "world.robots", "letters_placed")
ours_win = None
if series is None:
    print("note: figure (ii) is skipped: no series table (this broth has no --series flag)")
else:
    win = bd.series_windows(series, STARTS, WINDOW, by="world.robots")
    if win.is_empty():
        print(f"note: the series covers none of the {WINDOW:g} s windows at {STARTS} s (runs of {d:g} s)")
    ours_win = bd.mean_ci(win, ["world.robots", "window_start"], "letters_placed")
    fig, axes = plt.subplots(1, len(sizes), figsize=(4.2 * len(sizes), 4.2), sharey=True, squeeze=False)
    for ax, n in zip(axes[0], sizes):
        errorbars(ax, ref_win.filter(pl.col("robots") == n), "warmup_s", "letters_placed", dx=-6,
                  label=f"original ({ref_win['n'].min()} seeds per window)", **ORIGINAL)
        o = ours_win.filter(pl.col("world.robots") == n)
        if o.height:
            errorbars(ax, o, "window_start", "letters_placed", dx=6,
                      label=f"broth, from the series ({o['n'].min()}+ seeds)", **BROTH)
        p = ours_last.filter(pl.col("world.robots") == n)
        if p.height and not last_note:
            errorbars(ax, p.with_columns(pl.lit(wp).alias("window_start")), "window_start", "letters_placed", dx=16,
                      label=f"broth, paper protocol ({p['n'][0]} seeds)", color="C1", marker="D", linestyle="none")
        ax.set_title(f"{n} robots")
        ax.set_xlabel("window start (s)")
        ax.set_xticks(STARTS)
        ax.tick_params(axis="x", labelsize="small")
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel(f"letters placed in {WINDOW:g} s (mean, 95% CI)")
    axes[0][0].set_ylim(bottom=0)
    legend = {}
    for ax in axes[0]:
        for h, l in zip(*ax.get_legend_handles_labels()):
            legend.setdefault(l, h)
    fig.legend(legend.values(), legend.keys(), loc="lower center", ncol=len(legend), fontsize="small")
    fig.suptitle("(ii) Throughput over the run, original evasion")
    fig.tight_layout(rect=(0, 0.07, 1, 1))
    out = bd.figure_path("validation_letters_windows.png")
    fig.savefig(out, dpi=120)
    print("saved", out)

for n in sizes:
    ours, ref = mean_at(ours_last, "letters_placed", **{"world.robots": n}), mean_at(ref_win, "letters_placed", robots=n, warmup_s=570.0)
    ok = None if last_note or math.isnan(ours) else abs(ours / ref - 1) <= 0.25
    add_target("letters in the last 30 s", f"{n} robots", ours, ref, "within 25% of the original's mean", ok,
               last_note or ("" if not math.isnan(ours) else "no paper-protocol runs at this size"))
for n in (10, 20):
    r100, r570 = mean_at(ref_win, "letters_placed", robots=n, warmup_s=100.0), mean_at(ref_win, "letters_placed", robots=n, warmup_s=570.0)
    note = f"the original: {r100:.1f} / {r570:.1f} = {r100 / r570:.2f}"
    if ours_win is None:
        add_target("decay over the run", f"{n} robots", None, None, "window at 100 s ≥ 1.4 × window at 570 s (broth)", None,
                   "no series table; " + note)
        continue
    a, b = mean_at(ours_win, "letters_placed", **{"world.robots": n, "window_start": 100.0}), mean_at(ours_win, "letters_placed", **{"world.robots": n, "window_start": 570.0})
    ok = None if math.isnan(a) or math.isnan(b) else a >= 1.4 * b
    add_target("decay over the run", f"{n} robots", a, b, "window at 100 s ≥ 1.4 × window at 570 s (broth)", ok,
               note if ok is not None else f"the series does not cover both windows; {note}")
if ours_win is not None:
    display(side_by_side(ours_win, ["world.robots", "window_start"], ref_win, ["robots", "warmup_s"], "letters_placed"))
side_by_side(ours_last, ["world.robots"], ref_win.filter(pl.col("warmup_s") == 570.0), ["robots"], "letters_placed")"""
        ),
        new_markdown_cell(
            """\
## (iii) Words completed in 600 s against the number of robots

No target. Words completed depend on the dictionary and on how word
stations fill their words as much as on the robots; the original completes
few (about 9 at 10 robots, 25 at 20–40), and this figure shows how far
broth is from that."""
        ),
        new_code_cell(
            """\
fig, ax = plt.subplots(figsize=(7, 4.5))
errorbars(ax, ref_whole, "robots", "words_completed", dx=-0.6,
          label=f"original Alphabet Soup ({ref_whole['n'].min()} seeds)", **ORIGINAL)
errorbars(ax, ours_whole, "world.robots", "words_completed", dx=0.6,
          label=f"broth ({ours_whole['n'].min()}+ seeds)", **BROTH)
ax.set_xlabel("robots")
ax.set_ylabel(f"words completed in {d - w:g} s (mean, 95% CI)")
ax.set_xticks(sorted(set(ref_whole["robots"].to_list()) | set(ours_whole["world.robots"].to_list())))
ax.set_ylim(bottom=0)
ax.set_title("(iii) Words completed in a whole run, original evasion")
ax.legend(fontsize="small", loc="best")
ax.grid(alpha=0.3)
fig.tight_layout()
out = bd.figure_path("validation_words_600s.png")
fig.savefig(out, dpi=120)
print("saved", out)
side_by_side(ours_whole, ["world.robots"], ref_whole, ["robots"], "words_completed")"""
        ),
        new_markdown_cell(
            """\
## (iv) Figure 6: methods by group size

The paper's Figure 6 (§5.2.1): homogeneous swarms of Repel, Noise,
Aggression, BestEvade and Original, Random and EI-adaptation, at 10–40
robots, letters placed in the last 30 s. The black squares are the original
simulator with its own evasion under the same protocol (its windows at
570 s). Targets at 20 and 30 robots: Random and EI-adaptation each at least
80% of the better of Original and BestEvade (the top group); Repel, Noise and
Aggression each below 80% of the worst of Original, BestEvade, Random and
EI-adaptation."""
        ),
        new_code_cell(
            """\
FIG6 = bd.sweep_dir("fig6-methods-by-group-size")
fig6 = bd.load_runs(FIG6)
d6, w6 = bd.protocol(fig6)
fig6_note = protocol_note(d6, w6, (600.0, 570.0))
print(f"{fig6.height} runs from {FIG6}; duration {d6:g} s, measured over [{w6:g}, {d6:g}] s")
ORDER6 = ["Repel", "Noise", "Aggression", "BestEvade", "Original", "Random", "EI-adaptation"]
actions6 = fig6["avoidance.actions"][0]
labels6 = {s: bd.method_label(s, actions6) for s in fig6["avoidance.selector"].unique().to_list()}
fig6 = fig6.with_columns(pl.col("avoidance.selector").replace_strict(labels6).alias("method"))
stats6 = bd.mean_ci(fig6, ["method", "world.robots"], "letters_placed")
methods6 = sorted(set(labels6.values()), key=lambda m: (ORDER6.index(m) if m in ORDER6 else len(ORDER6), m))

fig, ax = plt.subplots(figsize=(7.5, 4.8))
for i, name in enumerate(methods6):
    s = stats6.filter(pl.col("method") == name).sort("world.robots")
    x = s["world.robots"].to_numpy()
    line, = ax.plot(x, s["letters_placed_mean"].to_numpy(), marker="o", label=name, color=f"C{i}")
    ax.fill_between(x, s["letters_placed_lo"].to_numpy(), s["letters_placed_hi"].to_numpy(),
                    color=line.get_color(), alpha=0.15, linewidth=0)
if not fig6_note:
    errorbars(ax, ref_win.filter(pl.col("warmup_s") == 570.0), "robots", "letters_placed",
              label=f"original Alphabet Soup, its own evasion ({ref_win['n'].min()} seeds)",
              color="black", marker="s", linestyle="none")
else:
    print("note: Figure 6's sweep has", fig6_note, "- the original's last-30-s points are not drawn")
ax.set_xlabel("group size (robots)")
ax.set_ylabel(f"letters placed in the last {d6 - w6:g} s (mean, 95% CI)")
ax.set_xticks(sorted(fig6["world.robots"].unique().to_list()))
ax.set_ylim(bottom=0)
ax.set_title(f"(iv) Figure 6: methods by group size ({stats6['n'].min()}+ seeds per point)")
ax.legend(fontsize="small", ncol=2)
ax.grid(alpha=0.3)
fig.tight_layout()
out = bd.figure_path("validation_fig6.png")
fig.savefig(out, dpi=120)
print("saved", out)

means6 = {(r["method"], r["world.robots"]): r["letters_placed_mean"] for r in stats6.iter_rows(named=True)}
for n in (20, 30):
    m = lambda name: means6.get((name, n), math.nan)
    missing = [k for k in ("Original", "BestEvade", "Random", "EI-adaptation", "Repel", "Noise", "Aggression") if math.isnan(m(k))]
    gap = "" if not missing else (f"no runs at {n} robots" if len(missing) == 7 else f"no runs of {', '.join(missing)} at {n} robots")
    note = "; ".join(x for x in (gap, fig6_note) if x)
    top = max(m("Original"), m("BestEvade"))
    floor = min(m("Original"), m("BestEvade"), m("Random"), m("EI-adaptation"))
    for name in ("Random", "EI-adaptation"):
        v = m(name)
        ok = None if math.isnan(v) or math.isnan(top) else v >= 0.8 * top
        add_target("Figure 6: adaptive methods in the top group", f"{name}, {n} robots", v, top,
                   "≥ 80% of max(Original, BestEvade)", ok, note)
    for name in ("Repel", "Noise", "Aggression"):
        v = m(name)
        ok = None if math.isnan(v) or math.isnan(floor) else v < 0.8 * floor
        add_target("Figure 6: Repel, Noise, Aggression inferior", f"{name}, {n} robots", v, floor,
                   "< 80% of min(Original, BestEvade, Random, EI-adaptation)", ok, note)
stats6.pivot(on="world.robots", index="method", values="letters_placed_mean", sort_columns=True)"""
        ),
        new_markdown_cell(
            """\
## (v) Figure 7: BE20 / BE2000 mixes

The paper's Figure 7 (§5.2.1): 20 robots choosing between BestEvade for
20 ms (BE20) and for 2000 ms (BE2000), as an individual mix (every robot
takes BE20 with probability p at every conflict) and a population mix
(round(p·20) robots always take BE20), with the EI-adaptation and
EI-learning learners as points; x is the swarm's share of avoidance time on
BE20. Left, the paper's protocol (the last 30 s of 600 s runs); right, the
same runs' whole 600 s from a cold start, the sums of all their 10 s bins
(x stays the share in the last 30 s: the series has no shares). Target: in
each mix some interior p (0 < p < 1) places more letters than both
homogeneous swarms (p = 0 and p = 1), in the last 30 s and over the whole
run."""
        ),
        new_code_cell(mix_stats_cell()),
        new_code_cell(
            """\
individual = bd.load_runs(bd.sweep_dir("fig7-individual-mix"))
population = bd.load_runs(bd.sweep_dir("fig7-population-mix"))
learners = bd.load_runs(bd.sweep_dir("fig7-ei-learners"))
d7, w7 = bd.protocol(population)
fig7_note = protocol_note(d7, w7, (600.0, 570.0))
whole7_note = "" if d7 == 600.0 else f"runs of {d7:g} s, not 600 s"
for name, r in [("individual mix", individual), ("population mix", population), ("learners", learners)]:
    print(f"{name}: {r.height} runs, duration {r['duration'][0]:g} s, warmup {r['warmup'][0]:g} s")
series7 = {name: series_of(name, bd.sweep_dir(name), r) for name, r in
           [("fig7-individual-mix", individual), ("fig7-population-mix", population), ("fig7-ei-learners", learners)]}
individual_w = whole_runs(individual, series7["fig7-individual-mix"])
population_w = whole_runs(population, series7["fig7-population-mix"])
learners_w = whole_runs(learners, series7["fig7-ei-learners"])
ind, pop = mix_stats(individual), mix_stats(population)
pts = point_stats(learners, "avoidance.selector")
ind_w = mix_stats(individual_w) if individual_w is not None else None
pop_w = mix_stats(population_w) if population_w is not None else None
pts_w = point_stats(learners_w, "avoidance.selector") if learners_w is not None else None

fig, axes = plt.subplots(1, 2, figsize=(13, 4.8), sharex=True)
for ax, (i_s, p_s, l_s, what) in zip(axes, [(ind, pop, pts, f"the last {d7 - w7:g} s"),
                                             (ind_w, pop_w, pts_w, f"the whole {d7:g} s run")]):
    if p_s is None:
        ax.text(0.5, 0.5, "no series table: whole runs not drawn", ha="center", va="center", transform=ax.transAxes)
        ax.set_title(f"letters placed in {what}", fontsize="medium")
        continue
    draw_mix(ax, i_s, "individual mix")
    draw_mix(ax, p_s, "population mix")
    for row, marker in zip(l_s.iter_rows(named=True), "*Dsv^"):
        draw_point(ax, row, bd.method_label(row["avoidance.selector"]), marker)
    ax.set_ylabel(f"letters placed in {what} (mean, 95% CI)")
    ax.set_title(f"letters placed in {what}", fontsize="medium")
    ax.legend(fontsize="small")
    ax.grid(alpha=0.3)
for ax in axes:
    ax.set_xlabel(f"time on BE20 in the last {d7 - w7:g} s (% of avoidance time)")
axes[0].set_xlim(-3, 103)
fig.suptitle("(v) Figure 7: BE20 / BE2000 mixes and EI learners, 20 robots")
fig.tight_layout()
out = bd.figure_path("validation_fig7.png")
fig.savefig(out, dpi=120)
print("saved", out)

T6 = "Figure 7: an interior mix beats both homogeneous swarms"


def interior_target(name, s, window, note, share=""):
    ends = s.filter(pl.col("p").is_in([0.0, 1.0]))
    inner = s.filter((pl.col("p") > 0) & (pl.col("p") < 1))
    if ends.height < 2 or inner.is_empty():
        add_target(T6, f"{name}{window}", None, None, "> max(p = 0, p = 1)", None,
                   "the sweep lacks p = 0, p = 1 or an interior p")
        return
    best = inner.sort("letters_placed_mean", descending=True).row(0, named=True)
    homog = ends.sort("letters_placed_mean", descending=True).row(0, named=True)
    apart = "the 95% CIs are apart" if best["letters_placed_lo"] > homog["letters_placed_hi"] else "the 95% CIs overlap"
    add_target(T6, f"{name}{window}, best interior p = {best['p']:g} ({best['be20_percent_mean']:.0f}% BE20{share})",
               best["letters_placed_mean"], homog["letters_placed_mean"], "> max(p = 0, p = 1)",
               best["letters_placed_mean"] > homog["letters_placed_mean"],
               "; ".join(x for x in (f"best homogeneous: p = {homog['p']:g}", apart, note) if x))


for name, s in [("population mix", pop), ("individual mix", ind)]:
    interior_target(name, s, "", fig7_note)
for name, s in [("population mix", pop_w), ("individual mix", ind_w)]:
    if s is None:
        add_target(T6, f"{name}, whole run", None, None, "> max(p = 0, p = 1)", None, "no series table")
    else:
        interior_target(name, s, f", whole {d7:g} s run", whole7_note, f" in the last {d7 - w7:g} s")


def last_and_whole(last, whole, keys):
    \"\"\"Letters in the last 30 s and over the whole run side by side, per point.\"\"\"
    cols = lambda t, tag: [pl.col("letters_placed_mean").round(1).alias(f"{tag} mean"),
                           pl.col("letters_placed_lo").round(1).alias(f"{tag} lo"),
                           pl.col("letters_placed_hi").round(1).alias(f"{tag} hi")]
    a = last.select(*keys, "n", pl.col("be20_percent_mean").round(1).alias("BE20 % (last 30 s)"), *cols(last, "last 30 s"))
    if whole is None:
        return a
    return a.join(whole.select(*keys, *cols(whole, "whole run")), on=keys, how="left")


pl.concat([last_and_whole(ind, ind_w, ["p"]).with_columns(pl.lit("individual").alias("mix")),
           last_and_whole(pop, pop_w, ["p"]).with_columns(pl.lit("population").alias("mix")),
           last_and_whole(pts.rename({"avoidance.selector": "learner"}),
                          pts_w.rename({"avoidance.selector": "learner"}) if pts_w is not None else None,
                          ["learner"]).with_columns(pl.lit("learner").alias("mix"))],
          how="diagonal_relaxed")"""
        ),
        new_markdown_cell(
            """\
## (vi) Figure 9: AEI approximations under Q-learning and CTQL

The paper's Figure 9 (§5.3): the same two actions, learned with the AEI-hat
reward under each approximation of A0 (A0 = 0 is the EI reward), with
stateless Q-learning (α 0.05, ε 0.02; top) and continuous-time Q-learning
(τ 10 s, ε 0.02; bottom), against the population mix. Left, the last 30 s
(the paper's protocol); right, the same runs' whole 600 s from the sums of
their bins, against the population mix's whole runs (x stays the share of
avoidance time on BE20 in the last 30 s). No computed target: the paper's
reading is that the best swarm is heterogeneous and that the outcome depends
on the approximation (docs/validation.md)."""
        ),
        new_code_cell(
            """\
q = bd.load_runs(bd.sweep_dir("fig9-aei-q-learning"))
ctql = bd.load_runs(bd.sweep_dir("fig9-aei-ctql"))
for name, r in [("Q-learning", q), ("CTQL", ctql)]:
    print(f"{name}: {r.height} runs, duration {r['duration'][0]:g} s, warmup {r['warmup'][0]:g} s")
d9, w9 = bd.protocol(q)
q_w = whole_runs(q, series_of("fig9-aei-q-learning", bd.sweep_dir("fig9-aei-q-learning"), q))
ctql_w = whole_runs(ctql, series_of("fig9-aei-ctql", bd.sweep_dir("fig9-aei-ctql"), ctql))
order = list(bd.A0_LABELS)
q_pts, ctql_pts = point_stats(q, "learning.a0"), point_stats(ctql, "learning.a0")
q_pts_w = point_stats(q_w, "learning.a0") if q_w is not None else None
ctql_pts_w = point_stats(ctql_w, "learning.a0") if ctql_w is not None else None

fig, axes = plt.subplots(2, 2, figsize=(13, 8.5), sharex=True)
for row, (last9, whole9, title) in enumerate([(q_pts, q_pts_w, "stateless Q-learning (α 0.05, ε 0.02)"),
                                               (ctql_pts, ctql_pts_w, "continuous-time Q-learning (τ 10 s, ε 0.02)")]):
    for col, (pts9, line9, what) in enumerate([(last9, pop, f"the last {d9 - w9:g} s"), (whole9, pop_w, f"the whole {d9:g} s run")]):
        ax = axes[row][col]
        ax.set_title(f"{title}: {what}", fontsize="medium")
        ax.grid(alpha=0.3)
        if pts9 is None:
            ax.text(0.5, 0.5, "no series table: whole runs not drawn", ha="center", va="center", transform=ax.transAxes)
            continue
        if line9 is not None:
            draw_mix(ax, line9, "population mix", color="0.5")
        rows = {r["learning.a0"]: r for r in pts9.iter_rows(named=True)}
        for a0, marker in zip([a for a in order if a in rows] + [a for a in rows if a not in order], "*Dsv^<>ph"):
            draw_point(ax, rows[a0], bd.A0_LABELS.get(a0, a0), marker)
        ax.set_ylabel(f"letters placed in {what} (mean, 95% CI)")
        ax.legend(fontsize="x-small")
for ax in axes[1]:
    ax.set_xlabel(f"time on BE20 in the last {d9 - w9:g} s (% of avoidance time)")
axes[1][0].set_xlim(-3, 103)
fig.suptitle("(vi) Figure 9: AEI approximations, 20 robots")
fig.tight_layout()
out = bd.figure_path("validation_fig9.png")
fig.savefig(out, dpi=120)
print("saved", out)
pl.concat([last_and_whole(q_pts, q_pts_w, ["learning.a0"]).with_columns(pl.lit("q_learning").alias("learner")),
           last_and_whole(ctql_pts, ctql_pts_w, ["learning.a0"]).with_columns(pl.lit("ctql").alias("learner"))],
          how="diagonal_relaxed")"""
        ),
        new_markdown_cell(
            """\
## (vii) BestEvade in the original: BE20/BE2000 mixes at 20 robots

The original simulator with "Best Evade for D ms" in place of its own
evasion (`data/reference/alphasoup-best-evade-runs.csv`): 20 robots, a
population mix in which round(p·20) robots always use BE20 and the others
BE2000, 15 seeds per p. broth runs the same (`best-evade-mixes`): whole
600 s runs from a cold start, the last 30 s from the sums of the bins
starting at 570, 580 and 590 s of the same runs. x is p, the share of robots
on BE20 (the reference's `be20_share`). Targets, over whole runs: all-BE20
(p = 1) and all-BE2000 (p = 0) within 15% of the original's mean, p = 0.5
within 10%; and broth's own gain from mixing, the better of p = 0.3 and
p = 0.5 at least 1.1 × the better homogeneous swarm (the original's:
about 1.17). Below the targets, with no target: the share of robot time
credited to evasion (`time_evading_share`, defined as the original's
`evade_pct` / 100), and collisions."""
        ),
        new_code_cell(
            """\
BE_MIXES = bd.sweep_dir("best-evade-mixes")
P = pl.col("avoidance.selector").map_elements(bd.selector_p, return_dtype=pl.Float64).alias("p")
be = bd.load_runs(BE_MIXES).with_columns(P)
be_series = series_of("best-evade-mixes", BE_MIXES, be)
dbe, wbe = bd.protocol(be)
be_note = protocol_note(dbe, wbe, (600.0, 0.0))
nbe = be.group_by("p").len()["len"]
print(f"best-evade-mixes: {be.height} runs from {BE_MIXES}; p {sorted(be['p'].unique().to_list())}, "
      f"{nbe.min()}..{nbe.max()} seeds each; actions {be['avoidance.actions'].unique().to_list()}; "
      f"duration {dbe:g} s, measured over [{wbe:g}, {dbe:g}] s")
REF_BE = bd.reference_best_evade_runs().with_columns((pl.col("evade_pct") / 100).alias("evade_share"))
unlabelled = bd.reference_best_evade_runs(labelled=False).height - REF_BE.height
print(f"original with Best Evade: {REF_BE.height} runs at p {sorted(REF_BE['be20_share'].unique().to_list())}"
      + (f"; {unlabelled} rows without a be20_share left out" if unlabelled else ""))
if be_note:
    print("note: best-evade-mixes has", be_note, "- the comparisons with the original are n/a")
ref_be_whole = bd.mean_ci(REF_BE.filter((pl.col("warmup_s") == 0) & (pl.col("window_s") == 600)), "be20_share",
                          ["letters_placed", "evade_share", "collisions"])
ref_be_last = bd.mean_ci(REF_BE.filter((pl.col("warmup_s") == 570) & (pl.col("window_s") == WINDOW)), "be20_share",
                         "letters_placed")
ours_be_whole = bd.mean_ci(be, "p", ["letters_placed", "time_evading_share", "collisions"])
ours_be_last = None
if be_series is not None:
    eps = 1e-6
    inside = be_series.filter(pl.col("t_start") >= wbe - eps).group_by("run_id").agg(pl.col("letters_placed").sum().alias("bins"))
    j = be.select("run_id", "letters_placed").join(inside, on="run_id", how="left")
    check("best-evade-mixes: letters_placed = the sum of its bins", j.filter(pl.col("letters_placed") != pl.col("bins").fill_null(-1)).height, j.height)
    last_be = bd.series_windows(be_series.with_columns(P), [dbe - WINDOW], WINDOW, by="p", metrics=("letters_placed",))
    if dbe == 600.0 and last_be.height:
        ours_be_last = bd.mean_ci(last_be, "p", "letters_placed")
    else:
        print(f"note: runs of {dbe:g} s have no [570, 600] s window: the last 30 s are not compared")
    # The same trajectories as Figure 7's population mix: a broth run does not depend on its warm-up.
    if population_w is not None and d7 == dbe and wbe == 0.0:
        keys = ["p", "seed"]
        a = be.select(*keys, "letters_placed").join(
            population_w.with_columns(P).select(*keys, pl.col("letters_placed").alias("fig7")), on=keys, how="inner")
        check("best-evade-mixes letters = fig7-population-mix's same seeds, whole run from its bins",
              a.filter(pl.col("letters_placed") != pl.col("fig7")).height, a.height)
        if w7 == dbe - WINDOW:
            b = last_be.select(*keys, "letters_placed").join(
                population.with_columns(P).select(*keys, pl.col("letters_placed").alias("fig7")), on=keys, how="inner")
            check(f"best-evade-mixes bins from {dbe - WINDOW:g} s = fig7-population-mix's same seeds' last {WINDOW:g} s",
                  b.filter(pl.col("letters_placed") != pl.col("fig7")).height, b.height)

fig, axes = plt.subplots(1, 2, figsize=(12, 4.6))
for ax, ref_s, ours_s, what in [(axes[0], ref_be_whole, ours_be_whole, f"a whole {dbe:g} s run"),
                                (axes[1], ref_be_last, ours_be_last, f"the last {WINDOW:g} s")]:
    if ax is axes[0]:
        for i, (p_, tol) in enumerate([(0.0, 0.15), (0.5, 0.10), (1.0, 0.15)]):
            m = mean_at(ref_s, "letters_placed", be20_share=p_)
            if not math.isnan(m):
                ax.fill_between([p_ - 0.035, p_ + 0.035], (1 - tol) * m, (1 + tol) * m, color="0.88", linewidth=0,
                                label="target: the original's mean ± 15% (p = 0, 1), ± 10% (p = 0.5)" if i == 0 else None)
    errorbars(ax, ref_s, "be20_share", "letters_placed", dx=-0.012,
              label=f"original Alphabet Soup with Best Evade ({ref_s['n'].min()} seeds)", **ORIGINAL)
    if ours_s is not None:
        errorbars(ax, ours_s, "p", "letters_placed", dx=0.012, label=f"broth ({ours_s['n'].min()}+ seeds)", **BROTH)
    else:
        ax.text(0.5, 0.08, "broth: no series table or no [570, 600] s window", ha="center", transform=ax.transAxes)
    ax.set_xlabel("p, share of robots on BE20 (the others on BE2000)")
    ax.set_ylabel(f"letters placed in {what} (mean, 95% CI)")
    ax.set_title(f"letters placed in {what}", fontsize="medium")
    ax.set_xticks(sorted(set(ref_s["be20_share"].to_list())))
    ax.set_ylim(bottom=0)
    ax.grid(alpha=0.3)
    ax.legend(fontsize="x-small", loc="lower center")
fig.suptitle("(vii) BestEvade in the original: BE20 / BE2000 population mixes, 20 robots")
fig.tight_layout()
out = bd.figure_path("validation_best_evade.png")
fig.savefig(out, dpi=120)
print("saved", out)

T7 = "BestEvade mixes: letters in 600 s"
for p_, tol, case in [(1.0, 0.15, "p = 1 (all BE20)"), (0.0, 0.15, "p = 0 (all BE2000)"), (0.5, 0.10, "p = 0.5")]:
    ours, ref = mean_at(ours_be_whole, "letters_placed", p=p_), mean_at(ref_be_whole, "letters_placed", be20_share=p_)
    ok = None if be_note or math.isnan(ours) or math.isnan(ref) else abs(ours / ref - 1) <= tol
    add_target(T7, case, ours, ref, f"within {tol:.0%} of the original's mean", ok,
               be_note or ("" if not math.isnan(ours) else "no broth runs at this p"))
gain = {p_: mean_at(ours_be_whole, "letters_placed", p=p_) for p_ in (0.0, 0.3, 0.5, 1.0)}
ref_gain = {p_: mean_at(ref_be_whole, "letters_placed", be20_share=p_) for p_ in (0.0, 0.3, 0.5, 1.0)}
if any(math.isnan(v) for v in gain.values()):
    add_target("BestEvade mixes: gain from mixing (broth)", "best of p = 0.3, 0.5 against the better homogeneous swarm",
               None, None, "≥ 1.1 × max(p = 0, p = 1)", None, "the sweep lacks p = 0, 0.3, 0.5 or 1")
else:
    pm = max((0.3, 0.5), key=lambda k: gain[k])
    ph = max((0.0, 1.0), key=lambda k: gain[k])
    rm, rh = max(ref_gain[0.3], ref_gain[0.5]), max(ref_gain[0.0], ref_gain[1.0])
    add_target("BestEvade mixes: gain from mixing (broth)",
               f"best of p = 0.3, 0.5 (p = {pm:g}) against the better homogeneous swarm (p = {ph:g})",
               gain[pm], gain[ph], "≥ 1.1 × max(p = 0, p = 1)", None if be_note else gain[pm] >= 1.1 * gain[ph],
               "; ".join(x for x in (f"the original: {rm:.1f} / {rh:.1f} = {rm / rh:.2f}", be_note) if x))

display(Markdown("Letters placed, whole runs:"))
display(side_by_side(ours_be_whole, ["p"], ref_be_whole, ["be20_share"], "letters_placed"))
if ours_be_last is not None:
    display(Markdown(f"Letters placed, the last {WINDOW:g} s:"))
    display(side_by_side(ours_be_last, ["p"], ref_be_last, ["be20_share"], "letters_placed"))
display(Markdown("Collisions, whole runs (no target):"))
display(side_by_side(ours_be_whole, ["p"], ref_be_whole, ["be20_share"], "collisions"))
display(Markdown("Share of robot time evading, whole runs (no target): broth's `time_evading_share` against the original's `evade_pct` / 100:"))
side_by_side(ours_be_whole, ["p"], ref_be_whole, ["be20_share"], "time_evading_share", ref_metric="evade_share", digits=3)"""
        ),
        new_markdown_cell(
            """\
## (viii) Collisions, evasion, buckets and stations of the `original` swarm

The whole 600 s runs of (i) (`original-by-robots`, 10–40 robots) against the
original's whole runs, on the measures its reports give besides letters and
words: physical collisions, the share of robot time credited to evasion
(broth's `time_evading_share`, the original's `evade_pct` / 100, both
counting the collision penalties that start while evading), bucket pickups
and set-downs on storage spots, and the mean share of the run in which a
letter or word station had no robot to serve. Targets at each size:
collisions within 25% of the original's mean; the evading share within a
factor 1.3 of the original's (ratio in [1/1.3, 1.3]); broth's evading share
rising with the robots (each size above the one before, 10 → 40); bucket
pickups within 20%. Set-downs and the station idle shares are tabled without
a target."""
        ),
        new_code_cell(
            """\
MEASURES8 = [("collisions", "collisions", "collisions"),
             ("time_evading_share", "evade_share", "share of robot time evading"),
             ("bucket_pickups", "bucket_pickups", "bucket pickups"),
             ("bucket_setdowns", "bucket_setdowns", "bucket set-downs"),
             ("letter_station_idle", "letter_station_idle", "letter stations idle (share of the run)"),
             ("word_station_idle", "word_station_idle", "word stations idle (share of the run)")]
ref8 = bd.mean_ci(whole.with_columns((pl.col("evade_pct") / 100).alias("evade_share")), "robots", [r for _, r, _ in MEASURES8])
ours8 = bd.mean_ci(by_robots, "world.robots", [o for o, _, _ in MEASURES8])

fig, axes = plt.subplots(2, 3, figsize=(13, 7.5), sharex=True)
for ax, (o, r, label) in zip(axes.flat, MEASURES8):
    errorbars(ax, ref8, "robots", r, dx=-0.6, label=f"original ({ref8['n'].min()} seeds)", **ORIGINAL)
    errorbars(ax, ours8, "world.robots", o, dx=0.6, label=f"broth ({ours8['n'].min()}+ seeds)", **BROTH)
    ax.set_title(label, fontsize="medium")
    ax.set_ylim(bottom=0)
    ax.grid(alpha=0.3)
for ax in axes[1]:
    ax.set_xlabel("robots")
    ax.set_xticks(sorted(set(ref8["robots"].to_list()) | set(ours8["world.robots"].to_list())))
axes[0][0].legend(fontsize="small")
fig.suptitle(f"(viii) The original swarm over a whole {d:g} s run: collisions, evasion, buckets, stations (mean, 95% CI)")
fig.tight_layout()
out = bd.figure_path("validation_original_measures.png")
fig.savefig(out, dpi=120)
print("saved", out)

for n in ref8["robots"].to_list():
    missing = "" if by_robots.filter(pl.col("world.robots") == n).height else "no broth runs at this size"
    for o, r, tgt, lo, hi, crit in [
            ("collisions", "collisions", "collisions in 600 s", 0.75, 1.25, "within 25% of the original's mean"),
            ("time_evading_share", "evade_share", "share of time evading in 600 s (%)", 1 / 1.3, 1.3,
             "broth's time_evading_share within ×1.3 of the original's evade_pct / 100 (ratio in [1/1.3, 1.3])"),
            ("bucket_pickups", "bucket_pickups", "bucket pickups in 600 s", 0.80, 1.20, "within 20% of the original's mean")]:
        scale = 100.0 if o == "time_evading_share" else 1.0
        ours, ref = mean_at(ours8, o, **{"world.robots": n}) * scale, mean_at(ref8, r, robots=n) * scale
        ok = None if whole_note or missing else lo <= ours / ref <= hi
        add_target(tgt, f"{n} robots", ours, ref, crit, ok, whole_note or missing)
sizes8 = [10, 20, 30, 40]
shares = [mean_at(ours8, "time_evading_share", **{"world.robots": n}) for n in sizes8]
ref_shares = [mean_at(ref8, "evade_share", robots=n) for n in sizes8]
trend = "broth " + " → ".join(f"{100 * v:.1f}" for v in shares) + " %, the original " + " → ".join(f"{100 * v:.1f}" for v in ref_shares) + " %"
missing = any(math.isnan(v) for v in shares)
add_target("share of time evading in 600 s (%)", "rises from 10 to 40 robots (broth)", 100 * shares[-1], 100 * shares[0],
           "broth's share at each of 10, 20, 30, 40 robots above the one before",
           None if whole_note or missing else all(b > a for a, b in zip(shares, shares[1:])),
           "; ".join(x for x in (trend, whole_note, "no broth runs at some size" if missing else "") if x))
for o, r, label in MEASURES8:
    digits = 3 if o in ("time_evading_share", "letter_station_idle", "word_station_idle") else 1
    display(Markdown(f"**{label}**" + ("" if o in ("collisions", "time_evading_share", "bucket_pickups") else " (no target)")))
    display(side_by_side(ours8, ["world.robots"], ref8, ["robots"], o, ref_metric=r, digits=digits))"""
        ),
        new_markdown_cell(
            """\
## Targets

Every target, computed from the sweeps above: `value` is broth's mean,
`compared_with` what the criterion compares it with (the original's mean, or
another broth configuration's), `ratio` their quotient. `n/a` means not
assessed, with the reason in `note`. Saved as `validation_targets.csv`."""
        ),
        new_code_cell(
            """\
targets = pl.DataFrame(TARGETS, schema={"target": pl.String, "case": pl.String, "value": pl.Float64,
                                        "compared_with": pl.Float64, "ratio": pl.Float64, "criterion": pl.String,
                                        "status": pl.String, "note": pl.String})
out = bd.figure_path("validation_targets.csv")
targets.with_columns(pl.col(pl.Float64).fill_nan(None)).write_csv(out, float_precision=3)  # not assessed: empty
counts = {k: targets.filter(pl.col("status") == k).height for k in ("pass", "fail", "n/a")}
print(f"saved {out}: {counts['pass']} pass, {counts['fail']} fail, {counts['n/a']} n/a")


def markdown_table(df):
    def cell(v, col):
        if v is None or (isinstance(v, float) and math.isnan(v)):
            return "–"
        if isinstance(v, float):
            return f"{v:.3f}" if col == "ratio" or abs(v) < 1 else f"{v:.1f}"
        return str(v).replace("|", "/")
    lines = ["| " + " | ".join(df.columns) + " |", "|" + "---|" * len(df.columns)]
    lines += ["| " + " | ".join(cell(v, c) for v, c in zip(row, df.columns)) + " |" for row in df.iter_rows()]
    return "\\n".join(lines)


display(Markdown(markdown_table(targets)))"""
        ),
    ]


def foraging() -> list:
    return [
        new_markdown_cell(
            """\
# Figures 8 and 10: the Krembot foraging arena

Mirrors the paper's Figures 8 (§5.2.2) and 10 (§5.3) in broth's foraging
arena (docs/model.md, "The foraging arena"): 4 and 8 robots choosing between
BestEvade for 500 ms (BE500, action 0) and for 10 s (BE10000, action 1);
1 h runs, the last 15 min measured; the y-axis is items brought home.

- *Population mix*: round(p · robots) robots always take BE500, the others BE10000 (a line).
- *EI-adaptation* (α 0.5, ε 0.1) and *EI-learning* (α 0.05, ε 0.02): Figure 8's learner points.
- *CTQL* (τ 10 s, ε 0.02) with EI and with the minimum-over-actions A0: Figure 10 adds them.

Every point sits at the swarm's mean share of avoidance time on BE500 (the
runs table's `action0_fraction_time`), with 95% confidence intervals. Sweeps:

```sh
for s in fig8-population-mix fig8-ei-learners fig10-ctql; do
  broth sweep scenarios/paper/$s.toml --out analysis/sweeps/$s
  broth summarize analysis/sweeps/$s --metric items_collected --metric action0_fraction_time
done
```

Folders: `$BROTH_SWEEP_FIG8_POPULATION_MIX`, `$BROTH_SWEEP_FIG8_EI_LEARNERS`,
`$BROTH_SWEEP_FIG10_CTQL`, else `$BROTH_SWEEPS/<name>` (default
`analysis/sweeps/`). Saves `fig8_foraging.png` and `fig10_foraging.png`."""
        ),
        new_code_cell(SETUP),
        new_code_cell(
            """\
population = bd.load_runs(bd.sweep_dir("fig8-population-mix"))
learners = bd.load_runs_optional(bd.sweep_dir("fig8-ei-learners"))
ctql = bd.load_runs_optional(bd.sweep_dir("fig10-ctql"))
for name, r in [("population mix", population), ("EI learners", learners), ("CTQL", ctql)]:
    if r is not None:
        print(f"{name}: {r.height} runs, duration {r['duration'][0]:g} s, warmup {r['warmup'][0]:g} s")"""
        ),
        new_code_cell(
            """\
def with_share(runs):
    return runs.with_columns((pl.col("action0_fraction_time") * 100).alias("be500_percent"))


def mix_stats(runs):
    r = with_share(runs).with_columns(
        pl.col("avoidance.selector").map_elements(bd.selector_p, return_dtype=pl.Float64).alias("p"))
    return bd.mean_ci(r, ["foraging.robots", "p"], ["be500_percent", "items_collected"]).sort(
        ["foraging.robots", "p"])


def point_stats(runs, by):
    return bd.mean_ci(with_share(runs), ["foraging.robots", by], ["be500_percent", "items_collected"])


def draw_mix(ax, s, label, **kw):
    s = s.filter(pl.col("be500_percent_mean").is_not_nan()).sort("be500_percent_mean")
    x, y = s["be500_percent_mean"].to_numpy(), s["items_collected_mean"].to_numpy()
    yerr = [y - s["items_collected_lo"].to_numpy(), s["items_collected_hi"].to_numpy() - y]
    ax.errorbar(x, y, yerr=yerr, marker="o", markersize=4, capsize=2, label=label, **kw)


def draw_point(ax, row, label, marker):
    x, y = row["be500_percent_mean"], row["items_collected_mean"]
    if x != x:  # no avoidance time in the window: no share to place it at
        return
    ax.errorbar([x], [y],
                xerr=[[x - row["be500_percent_lo"]], [row["be500_percent_hi"] - x]],
                yerr=[[y - row["items_collected_lo"]], [row["items_collected_hi"] - y]],
                marker=marker, markersize=9, linestyle="none", capsize=3, label=label)"""
        ),
        new_code_cell(
            """\
pop = mix_stats(population)
ei = point_stats(learners, "avoidance.selector") if learners is not None else None
ct = point_stats(ctql, "learning.a0") if ctql is not None else None
pl.concat([t.select(["foraging.robots", "n", "be500_percent_mean", "items_collected_mean",
                     "items_collected_lo", "items_collected_hi"])
           for t in [pop, ei, ct] if t is not None], how="vertical_relaxed")"""
        ),
        new_code_cell(
            """\
CTQL_LABELS = {"zero": "CTQL, EI", "min_actions": "CTQL, min over actions"}


def figure(number, with_ctql):
    sizes = sorted(pop["foraging.robots"].unique().to_list())
    fig, axes = plt.subplots(len(sizes), 1, figsize=(7, 4 * len(sizes)), squeeze=False)
    for ax, n in zip(axes[:, 0], sizes):
        draw_mix(ax, pop.filter(pl.col("foraging.robots") == n), "population mix", color="0.5")
        markers = iter("*Dsv^<>")
        if ei is not None:
            for row in ei.filter(pl.col("foraging.robots") == n).iter_rows(named=True):
                draw_point(ax, row, bd.method_label(row["avoidance.selector"]), next(markers))
        if with_ctql and ct is not None:
            for row in ct.filter(pl.col("foraging.robots") == n).iter_rows(named=True):
                draw_point(ax, row, CTQL_LABELS.get(row["learning.a0"], row["learning.a0"]), next(markers))
        ax.set_title(f"Figure {number}: {n} robots, BE500 / BE10000", fontsize="medium")
        ax.set_ylabel("items collected, last 15 min (mean, 95% CI)")
        ax.set_xlim(-3, 103)
        ax.grid(alpha=0.3)
        ax.legend(fontsize="x-small")
    axes[-1, 0].set_xlabel("time on BE500 (% of avoidance time)")
    fig.tight_layout()
    out = bd.figure_path(f"fig{number}_foraging.png")
    fig.savefig(out, dpi=120)
    print("saved", out)


figure(8, with_ctql=False)
figure(10, with_ctql=True)"""
        ),
    ]


def python_api() -> list:
    return [
        new_markdown_cell(
            """\
# broth from Python: a sweep into a plot, and a learner written in Python

Two uses of the Python package (`pip install './python[env]'`; see
`python/README.md`):

1. **A sweep from Python**: the paper's Figure 7 population-mix sweep run
   with `broth.sweep` (the same folder as `broth sweep` writes) and read
   back as a polars LazyFrame, letters placed over whole runs against the
   share p of BE20 robots.
2. **A tabular learner written in Python** on the PettingZoo environment
   (`broth.env`): every robot's selector is `external`, and a Python
   stateless ε-greedy Q-learner with the paper's EI-adaptation settings
   (α 0.5, ε 0.1) picks BE20 or BE2000 at each conflict from the
   environment's EI reward. It is the algorithm of broth's built-in
   `ei_adaptation`, so over the same seeds the two should agree within
   noise; the last cell says whether they do.

`BROTH_PY_SEEDS` and `BROTH_PY_DURATION` set the size (default 10 seeds of
600 s; `analysis/run_notebooks.sh` runs it small)."""
        ),
        new_code_cell(
            SETUP
            + """\
import os
import time

import numpy as np

import broth
from broth.env import parallel_env

SEEDS = int(os.environ.get("BROTH_PY_SEEDS", "10"))
DURATION = float(os.environ.get("BROTH_PY_DURATION", "600"))
REPO = bd.REPO
print(f"broth {broth.__version__}: {SEEDS} seeds of {DURATION:g} s")
"""
        ),
        new_markdown_cell("## 1. A sweep from Python"),
        new_code_cell(
            """\
base = broth.Scenario.load(
    REPO / "scenarios/paper/fig7-population-mix.toml",
    set={"duration": DURATION, "warmup": 0.0, "seeds": SEEDS},
)
out = bd.sweeps_root() / "python-api-population-mix"
runs = broth.sweep(base, out).collect()
runs = runs.with_columns(
    pl.col("avoidance.selector").str.split(":").list.get(1).cast(pl.Float64).alias("p")
)
stats = (
    runs.group_by("p")
    .agg(
        pl.col("letters_placed").mean().alias("mean"),
        (pl.col("letters_placed").std() / pl.len().sqrt() * 1.96).alias("ci"),
    )
    .sort("p")
)
fig, ax = plt.subplots(figsize=(6, 3.5))
ax.errorbar(stats["p"], stats["mean"], yerr=stats["ci"].fill_null(0.0), marker="o", capsize=3)
ax.set_xlabel("p, share of robots on BE20 (the rest BE2000)")
ax.set_ylabel("letters placed (whole run)")
ax.set_title(f"Population mix from broth.sweep: 20 robots, {SEEDS} seeds, {DURATION:g} s")
fig.tight_layout()
fig.savefig(bd.figure_path("python_api_sweep.png"), dpi=120)
stats
"""
        ),
        new_markdown_cell(
            """\
## 2. A tabular learner in Python against the built-in `ei_adaptation`

The learner keeps one Q-value per robot and action, starting at 0. At a
robot's conflict it takes a uniform action with probability ε, otherwise
the greedy one (ties broken uniformly). When one of its cycles closes the
environment hands it that cycle's reward (−EI's cost, the same number the
built-in learner learns from) and the cycle's action (`infos[a]["cycle"]`):
Q ← (1 − α)·Q + α·r. Its random numbers are NumPy's, not broth's, so its
runs are other draws of the same algorithm, not copies of the built-in's."""
        ),
        new_code_cell(
            """\
ACTIONS = ["best_evade:0.02", "best_evade:2.0"]
ALPHA, EPSILON = 0.5, 0.1


def scenario(selector):
    return broth.Scenario.default(
        set={"duration": DURATION, "avoidance.actions": ACTIONS, "avoidance.selector": selector}
    )


def python_learner(seed):
    \"\"\"One episode with the Python learner; its runs table, decisions and wall time.\"\"\"
    rng = np.random.default_rng(seed)
    env = parallel_env(scenario("external"), seed=seed)
    q = {a: np.zeros(len(ACTIONS)) for a in env.possible_agents}
    obs, infos = env.reset()
    clock = time.perf_counter()
    while env.agents:
        actions = {}
        for a in env.deciding:
            if rng.random() < EPSILON:
                actions[a] = int(rng.integers(len(ACTIONS)))
            else:
                best = np.flatnonzero(q[a] == q[a].max())
                actions[a] = int(rng.choice(best))
        obs, rewards, _, _, infos = env.step(actions)
        for a, info in infos.items():
            c = info["cycle"]
            if c is not None:
                k = c["action"]
                q[a][k] = (1 - ALPHA) * q[a][k] + ALPHA * rewards[a]
    wall = time.perf_counter() - clock
    return env.result().runs, env.decisions, wall


rows = []
for seed in range(SEEDS):
    py_runs, decisions, wall = python_learner(seed)
    builtin = broth.run(scenario("ei_adaptation"), seed=seed)
    for who, r, w in (("Python learner", py_runs, wall), ("built-in ei_adaptation", builtin.runs, builtin.wall_seconds)):
        rows.append({"learner": who, "seed": seed, "letters": r["letters_placed"][0],
                     "conflicts": r["conflicts"][0], "wall_s": w})
compare = pl.DataFrame(rows)
compare.group_by("learner").agg(
    pl.col("letters").mean().alias("letters (mean)"),
    pl.col("letters").std().alias("sd"),
    pl.col("conflicts").mean().alias("conflicts (mean)"),
    pl.col("wall_s").mean().alias("wall s (mean)"),
).sort("learner")
"""
        ),
        new_code_cell(
            """\
a = compare.filter(pl.col("learner") == "Python learner")["letters"].to_numpy().astype(float)
b = compare.filter(pl.col("learner") == "built-in ei_adaptation")["letters"].to_numpy().astype(float)
se = np.sqrt(a.var(ddof=1) / len(a) + b.var(ddof=1) / len(b)) if len(a) > 1 else float("nan")
t = (a.mean() - b.mean()) / se if se and np.isfinite(se) and se > 0 else float("nan")
fig, ax = plt.subplots(figsize=(5, 3.5))
ax.boxplot([a, b], tick_labels=["Python learner", "built-in ei_adaptation"])
ax.set_ylabel("letters placed (whole run)")
ax.set_title(f"The same algorithm, two implementations ({SEEDS} seeds)")
fig.tight_layout()
fig.savefig(bd.figure_path("python_api_learner.png"), dpi=120)
if not np.isfinite(t):
    print("too few seeds to compare")
elif abs(t) < 2:
    print(f"they agree within noise: {a.mean():.1f} vs {b.mean():.1f} letters, Welch t = {t:.2f} (|t| < 2)")
else:
    print(f"they differ: {a.mean():.1f} vs {b.mean():.1f} letters, Welch t = {t:.2f} (|t| >= 2)")
"""
        ),
    ]


NOTEBOOKS = {
    "fig6_group_size.ipynb": fig6,
    "fig7_mixes.ipynb": fig7,
    "fig9_learners.ipynb": fig9,
    "fig8_fig10_foraging.ipynb": foraging,
    "co_vs_letters.ipynb": co_vs_letters,
    "validation.ipynb": validation,
    "python_api.ipynb": python_api,
}


def build(name: str, cells: list) -> nbformat.NotebookNode:
    nb = new_notebook(cells=cells)
    stem = name.removesuffix(".ipynb").replace("_", "-")
    for i, c in enumerate(nb.cells):
        c.id = f"{stem}-{i}"  # stable ids: regenerating gives the same file
    nb.metadata = {
        "kernelspec": {"name": "python3", "display_name": "Python 3", "language": "python"},
        "language_info": {"name": "python"},
    }
    nbformat.validate(nb)
    return nb


def main() -> int:
    check = "--check" in sys.argv[1:]
    stale = []
    for name, cells in NOTEBOOKS.items():
        path = HERE / name
        text = nbformat.writes(build(name, cells())) + "\n"
        if check:
            if not path.exists() or path.read_text() != text:
                stale.append(name)
        else:
            path.write_text(text)
            print("wrote", path.relative_to(HERE.parent))
    if stale:
        print("out of date (run python analysis/make_notebooks.py):", ", ".join(stale))
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
