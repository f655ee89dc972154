//! Regression tests with fixed seeds, checked with Welch tests and a golden
//! summary:
//!
//! * `tests/data/regression.toml`: BE20 / BE2000 at 20 robots (homogeneous
//!   p = 0 and p = 1, the population mixes p = 0.3 and 0.5 and
//!   EI-adaptation, 20 seeds, whole 600 s runs from a cold start, the
//!   protocol of the original's Best Evade runs): the shape of the mix
//!   curve the original shows (an interior mix beats both homogeneous
//!   swarms), and a golden summary (`tests/golden/regression_summary.csv`)
//!   that flags any unintended change in the numbers;
//! * `tests/data/fig6-fidelity.toml`: the Figure 6 action set at 20 and 30
//!   robots, 600 s runs from a cold start with a 10 s series, 20 seeds: the
//!   `original` method against the original simulator's measured runs
//!   (`data/reference/`) at 30 robots over whole runs, and the Figure 6
//!   ordering in the paper's protocol, the last 30 s of each run (the
//!   heterogeneous Random and EI-adaptation swarms among the top
//!   performers; Repel, Noise and Aggression collapse, over the last 30 s
//!   and over whole runs alike).
//!
//! To accept an intended change of the golden summary, run
//! `UPDATE_GOLDEN=1 cargo test --test tests regression` and review the diff
//! of the golden file.

use super::{TempDir, root};
use broth::output::dataset::read_dataset;
use broth::output::frame::values;
use broth::output::{DataFrame, Table, Value};
use broth::scenario::load;
use broth::sweep::stats::{describe, significantly_greater, t975, welch};
use broth::sweep::summary::summarize;
use broth::sweep::{Shard, SweepOptions, SweepPlan, run_sweep};
use std::sync::OnceLock;

/// Rewrite the golden summary instead of comparing with it.
fn update_golden() -> bool {
    std::env::var_os("UPDATE_GOLDEN").is_some_and(|v| v != "0" && !v.is_empty())
}

/// The runs table of the BE20/BE2000 regression sweep (run once per test binary).
fn runs() -> &'static DataFrame {
    static RUNS: OnceLock<DataFrame> = OnceLock::new();
    RUNS.get_or_init(|| sweep_tables("tests/data/regression.toml", None).0)
}

/// The seeds of the Figure 6 fidelity sweep.
const FIG6_SEEDS: usize = 20;

/// The runs and series tables of the Figure 6 fidelity sweep (run once per
/// test binary).
fn fig6_tables() -> &'static (DataFrame, Option<DataFrame>) {
    static TABLES: OnceLock<(DataFrame, Option<DataFrame>)> = OnceLock::new();
    TABLES.get_or_init(|| sweep_tables("tests/data/fig6-fidelity.toml", Some(10.0)))
}

/// Runs a sweep file into a temporary folder and reads its runs table, and
/// its series table when `series` gives the bins' width in seconds.
fn sweep_tables(file: &str, series: Option<f64>) -> (DataFrame, Option<DataFrame>) {
    {
        let base = load(&root().join(file), &[]).unwrap_or_else(|e| panic!("{e}"));
        let plan = SweepPlan::new(&base).unwrap_or_else(|e| panic!("{e}"));
        let dir = TempDir::new("regression");
        let opts = SweepOptions {
            out: dir.path().to_path_buf(),
            jobs: 2,
            threads_per_run: 1,
            shard: Shard { k: 0, n: 1 },
            force: false,
            optional: series
                .map(|w| (Table::Series, serde_json::json!(w)))
                .into_iter()
                .collect(),
        };
        run_sweep(&plan, &opts, |_| {}).unwrap();
        let runs = read_dataset(dir.path(), Table::Runs).unwrap();
        let series = series.map(|_| read_dataset(dir.path(), Table::Series).unwrap());
        (runs, series)
    }
}

/// Letters placed in the paper's protocol (the bins starting at or after
/// 570 s, summed per run) by the runs of one selector at `robots` robots
/// in the Figure 6 sweep, one value per seed.
fn last_30s_letters(selector: &str, robots: i64) -> Vec<f64> {
    let t = fig6_tables()
        .1
        .as_ref()
        .expect("the Figure 6 sweep keeps its series");
    let column = |name: &str| values(t, name).unwrap_or_else(|e| panic!("{e}"));
    let mut per_run: std::collections::BTreeMap<String, f64> = Default::default();
    let rows = column("run_id")
        .into_iter()
        .zip(column("avoidance.selector"))
        .zip(column("world.robots"))
        .zip(column("t_start"))
        .zip(column("letters_placed"));
    for ((((id, sel), n), t0), l) in rows {
        let (Value::Str(id), Value::Str(sel), Value::I64(n), Value::F64(t0), Value::I64(l)) =
            (id, sel, n, t0, l)
        else {
            panic!("unexpected column types in the series table");
        };
        if sel == selector && n == robots {
            *per_run.entry(id).or_default() += if t0 >= 570.0 { l as f64 } else { 0.0 };
        }
    }
    assert_eq!(per_run.len(), FIG6_SEEDS, "{selector} ({robots} robots)");
    per_run.into_values().collect()
}

/// Letters placed by the runs of one selector in the BE20/BE2000 sweep.
fn letters(selector: &str) -> Vec<f64> {
    letters_in(runs(), selector, 20)
}

/// Letters placed by the runs of one selector in a runs table (of one
/// group size, when `robots` is given).
fn letters_in(t: &DataFrame, selector: &str, seeds: usize) -> Vec<f64> {
    letters_at(t, selector, None, seeds)
}

fn letters_at(t: &DataFrame, selector: &str, robots: Option<i64>, seeds: usize) -> Vec<f64> {
    let column = |name: &str| values(t, name).unwrap_or_else(|e| panic!("{e}"));
    let sel: Vec<String> = column("avoidance.selector")
        .into_iter()
        .map(|v| match v {
            Value::Str(s) => s,
            other => panic!("avoidance.selector holds {other:?}"),
        })
        .collect();
    let letters: Vec<i64> = column("letters_placed")
        .into_iter()
        .map(|v| match v {
            Value::I64(n) => n,
            other => panic!("letters_placed holds {other:?}"),
        })
        .collect();
    let n: Vec<i64> = match robots {
        Some(_) => column("world.robots")
            .into_iter()
            .map(|v| match v {
                Value::I64(n) => n,
                other => panic!("no integer world.robots column: {other:?}"),
            })
            .collect(),
        None => vec![0; sel.len()],
    };
    let v: Vec<f64> = sel
        .iter()
        .zip(&letters)
        .zip(&n)
        .filter(|((s, _), k)| *s == selector && robots.is_none_or(|r| **k == r))
        .map(|((_, &l), _)| l as f64)
        .collect();
    assert_eq!(
        v.len(),
        seeds,
        "{selector} ({robots:?} robots): {seeds} seeds"
    );
    v
}

/// The original simulator's heterogeneity gain with Best Evade plugged in
/// (`data/reference/alphasoup-best-evade-runs.csv`): over whole 600 s runs
/// at 20 robots, the better of the population mixes p = 0.3 and p = 0.5
/// places significantly more letters than each homogeneous swarm (Welch,
/// one-sided, 20 seeds); EI-adaptation beats the all-BE2000 swarm too.
#[test]
fn an_interior_mix_beats_both_homogeneous_swarms() {
    let (be2000, mix3, mix5, be20, ei) = (
        letters("population_mix:0.0"),
        letters("population_mix:0.3"),
        letters("population_mix:0.5"),
        letters("population_mix:1.0"),
        letters("ei_adaptation"),
    );
    let m = |v: &[f64]| describe(v).mean;
    let mix = if m(&mix3) >= m(&mix5) { &mix3 } else { &mix5 };
    for (name, homogeneous) in [("all-BE2000", &be2000), ("all-BE20", &be20)] {
        assert!(
            significantly_greater(mix, homogeneous),
            "the better mix {} vs {name} {}",
            m(mix),
            m(homogeneous)
        );
    }
    assert!(
        significantly_greater(&ei, &be2000),
        "EI-adaptation {} vs BE2000 {}",
        m(&ei),
        m(&be2000)
    );
}

/// The measured runs of the original simulator at `robots` robots, whole
/// 600 s runs from a cold start.
fn original_runs(robots: i64) -> Vec<f64> {
    let text = std::fs::read_to_string(root().join("data/reference/alphasoup-original-runs.csv"))
        .expect("reference runs");
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().expect("header").split(',').collect();
    let col = |name: &str| head.iter().position(|h| *h == name).expect(name);
    let (r, w0, w, l) = (
        col("robots"),
        col("warmup_s"),
        col("window_s"),
        col("letters_placed"),
    );
    lines
        .map(|line| line.split(',').collect::<Vec<_>>())
        .filter(|f| {
            f[r].parse::<i64>() == Ok(robots)
                && f[w0].parse::<f64>() == Ok(0.0)
                && f[w].parse::<f64>() == Ok(600.0)
        })
        .map(|f| f[l].parse::<f64>().expect("letters"))
        .collect()
}

/// broth's `original` swarm at 30 robots places as many letters in 600 s
/// as the original simulator: within 10 % of its mean, and not
/// distinguishable from its runs by a Welch test (docs/validation.md has
/// the other robot counts).
#[test]
fn original_method_matches_the_original_simulator_at_30_robots() {
    let ours = letters_at(&fig6_tables().0, "fixed:4", Some(30), FIG6_SEEDS);
    let theirs = original_runs(30);
    assert_eq!(theirs.len(), 10, "the reference has 10 runs at 30 robots");
    let (a, b) = (describe(&ours).mean, describe(&theirs).mean);
    assert!(
        (a / b - 1.0).abs() <= 0.10,
        "broth {a:.1} letters vs the original's {b:.1}: more than 10 % apart"
    );
    let (t, df) = welch(&ours, &theirs);
    assert!(
        t.abs() <= t975(df),
        "broth {a:.1} vs the original {b:.1}: Welch t = {t:.2} (df {df:.1}) is significant"
    );
}

/// The paper's Figure 6 at 20 and 30 robots, in the paper's protocol (the
/// last 30 s of a 600 s run): Random and EI-adaptation each place at least
/// 80 % of the better of Original and BestEvade. Repel, Noise and
/// Aggression each stay below 80 % of the weakest of those four, and
/// significantly below Original, Random and EI-adaptation, over the last
/// 30 s and over whole runs alike.
#[test]
fn figure_6_heterogeneous_swarms_are_among_the_best() {
    let m = |v: &[f64]| describe(v).mean;
    let whole = |sel: &str, robots| letters_at(&fig6_tables().0, sel, Some(robots), FIG6_SEEDS);
    for robots in [20, 30] {
        for (protocol, l) in [
            (
                "last 30 s",
                &last_30s_letters as &dyn Fn(&str, i64) -> Vec<f64>,
            ),
            ("whole runs", &whole),
        ] {
            let l = |sel: &str| l(sel, robots);
            let (repel, noise, aggression, best_evade, original, random, ei) = (
                l("fixed:0"),
                l("fixed:1"),
                l("fixed:2"),
                l("fixed:3"),
                l("fixed:4"),
                l("random"),
                l("ei_adaptation"),
            );
            if protocol == "last 30 s" {
                let best = m(&original).max(m(&best_evade));
                for (name, v) in [("Random", &random), ("EI-adaptation", &ei)] {
                    assert!(
                        m(v) >= 0.8 * best,
                        "{robots} robots, {protocol}: {name} {} < 80 % of {best}",
                        m(v)
                    );
                }
            }
            let weakest = [&original, &best_evade, &random, &ei]
                .iter()
                .map(|v| m(v))
                .fold(f64::INFINITY, f64::min);
            for (low, w) in [
                ("Repel", &repel),
                ("Noise", &noise),
                ("Aggression", &aggression),
            ] {
                assert!(
                    m(w) < 0.8 * weakest,
                    "{robots} robots, {protocol}: {low} {} >= 80 % of {weakest}",
                    m(w)
                );
                for (name, v) in [
                    ("Original", &original),
                    ("Random", &random),
                    ("EI-adaptation", &ei),
                ] {
                    assert!(
                        significantly_greater(v, w),
                        "{robots} robots, {protocol}: {name} {} vs {low} {}",
                        m(v),
                        m(w)
                    );
                }
            }
        }
    }
}

#[test]
fn golden_summary() {
    let by = vec!["avoidance.selector".to_string()];
    let metrics: Vec<String> = [
        "letters_placed",
        "words_completed",
        "collisions",
        "conflicts",
        "coordination_overhead",
        "action0_fraction_time",
        "diversity",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let csv = summarize(runs(), &by, &metrics).unwrap().to_csv();
    let path = root().join("tests/golden/regression_summary.csv");
    if update_golden() {
        std::fs::write(&path, &csv).unwrap();
        eprintln!("rewrote {}", path.display());
        return;
    }
    let want = std::fs::read_to_string(&path).unwrap_or_else(|e| {
        panic!(
            "{}: {e} (run with UPDATE_GOLDEN=1 to create it)",
            path.display()
        )
    });
    assert_eq!(
        csv, want,
        "the regression summary changed; if that is intended, regenerate it (see the module docs)"
    );
}
