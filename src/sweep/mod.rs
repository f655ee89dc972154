//! Sweeps: the `[sweep]` axes crossed with the seeds into runs, run in
//! parallel into a hive-partitioned dataset, and summarised.
//!
//! Run order: axes in key order (the `BTreeMap` order of `[sweep]`), the
//! last key varying fastest, then seeds innermost. A run's id is
//! `scenario::run_id` of its resolved scenario (which includes the seed), so
//! its results do not depend on `--jobs`, `--shard` or the order of runs.

mod runner;
pub mod stats;
pub mod summary;

pub use runner::{Progress, SweepOptions, run_sweep};

use crate::output::dataset::encode_value;
use crate::scenario::{Scenario, ScenarioErrors, run_id, with_value};

/// One run of a sweep.
#[derive(Debug, Clone)]
pub struct PlannedRun {
    /// Position in the full run list.
    pub index: usize,
    pub seed: u64,
    pub run_id: String,
    /// The resolved scenario (axis values and seed applied).
    pub scenario: Scenario,
    /// Partition (key, encoded value) pairs, in axis order.
    pub partition: Vec<(String, String)>,
}

/// The full run list of a sweep.
#[derive(Debug, Clone)]
pub struct SweepPlan {
    pub base: Scenario,
    /// Swept keys, in order.
    pub keys: Vec<String>,
    pub runs: Vec<PlannedRun>,
}

impl SweepPlan {
    /// Crosses the axes of `base.sweep` with `base.seeds`.
    pub fn new(base: &Scenario) -> Result<SweepPlan, ScenarioErrors> {
        let axes: Vec<(&String, &Vec<toml::Value>)> = base.sweep.iter().collect();
        let keys: Vec<String> = axes.iter().map(|(k, _)| (*k).clone()).collect();
        let seeds = base.seeds.to_vec();
        let mut combos: Vec<Vec<&toml::Value>> = vec![Vec::new()];
        for (_, values) in &axes {
            combos = combos
                .into_iter()
                .flat_map(|c| {
                    values.iter().map(move |v| {
                        let mut c = c.clone();
                        c.push(v);
                        c
                    })
                })
                .collect();
        }
        let mut runs = Vec::with_capacity(combos.len() * seeds.len());
        for combo in combos {
            let mut s = base.clone();
            let mut partition = Vec::with_capacity(keys.len());
            for (k, v) in keys.iter().zip(&combo) {
                s = with_value(&s, k, v)?;
                partition.push((k.clone(), encode_value(v)));
            }
            for &seed in &seeds {
                let mut r = s.clone();
                r.seed = seed;
                runs.push(PlannedRun {
                    index: runs.len(),
                    seed,
                    run_id: run_id(&r),
                    scenario: r,
                    partition: partition.clone(),
                });
            }
        }
        Ok(SweepPlan {
            base: base.clone(),
            keys,
            runs,
        })
    }
}

/// A shard `K/N`: runs whose index is K modulo N.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    pub k: usize,
    pub n: usize,
}

impl std::str::FromStr for Shard {
    type Err = String;
    fn from_str(s: &str) -> Result<Shard, String> {
        let bad = || format!("`{s}` is not a shard; write K/N with 0 <= K < N, e.g. 0/16");
        let (k, n) = s.split_once('/').ok_or_else(bad)?;
        let (k, n): (usize, usize) = (
            k.trim().parse().map_err(|_| bad())?,
            n.trim().parse().map_err(|_| bad())?,
        );
        if n == 0 || k >= n {
            return Err(bad());
        }
        Ok(Shard { k, n })
    }
}

impl Shard {
    pub fn contains(&self, index: usize) -> bool {
        index % self.n == self.k
    }
}
