//! Sweeps: the `[sweep]` axes crossed with the seeds into runs, run in
//! parallel into a hive-partitioned dataset, and summarised; and the
//! bounds on run options that are not scenario keys (`limits`).
//!
//! Run order: axes in key order (the `BTreeMap` order of `[sweep]`), the
//! last key varying fastest, then seeds innermost. A run's id is
//! `scenario::run_id` of its resolved scenario (which includes the seed), so
//! its results do not depend on `--jobs`, `--shard` or the order of runs.
//! The run list is never held whole: runs are resolved one at a time.

mod error;
pub mod limits;
mod runner;
pub mod stats;
pub mod summary;

pub use error::{FolderError, SweepError};
pub use runner::{
    FolderStatus, Progress, RunState, SweepOptions, SweepReport, folder_plan, folder_status,
    prepare_folder, run_prepared, run_prepared_until, run_state, run_sweep,
};

use crate::output::dataset::encode_value;
use crate::scenario::{Scenario, ScenarioErrors, Seeds, flat_params, run_id, with_value};
use sha2::{Digest, Sha256};
use std::collections::BTreeMap;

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

/// One axis combination: its resolved scenario and its partition pairs.
type Combo = (Scenario, Vec<(String, String)>);

/// A sweep's run list, computed run by run: the plan holds the axes and
/// the seeds, never the list itself, so its memory does not depend on the
/// number of runs.
#[derive(Debug, Clone)]
pub struct SweepPlan {
    /// The scenario as loaded (its `seeds` and `sweep` define the plan).
    pub base: Scenario,
    /// Swept keys, in order.
    pub keys: Vec<String>,
    /// Each swept key's values, in `keys` order.
    pub axes: Vec<Vec<toml::Value>>,
    /// `base` with a one-seed list and no axes, the starting point of every resolved run.
    lean: Scenario,
    n_seeds: usize,
    n_combos: usize,
}

/// What makes two sweeps the same plan: every setting but the seeds and
/// the values of the swept keys. Runs of one plan may share a folder;
/// extending its seeds or an axis keeps the plan.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanIdentity {
    /// Hex SHA-256 of `keys` and `fixed`.
    pub hash: String,
    /// The swept keys.
    pub keys: Vec<String>,
    /// Every other parameter with its value.
    pub fixed: BTreeMap<String, serde_json::Value>,
}

impl SweepPlan {
    /// Crosses the axes of `base.sweep` with `base.seeds`.
    pub fn new(base: &Scenario) -> Result<SweepPlan, ScenarioErrors> {
        let keys: Vec<String> = base.sweep().keys().cloned().collect();
        let axes: Vec<Vec<toml::Value>> = base.sweep().values().cloned().collect();
        let n_seeds = match base.seeds() {
            Seeds::Count(n) => usize::try_from(*n).unwrap_or(usize::MAX),
            Seeds::List(v) => v.len(),
        };
        let n_combos = axes.iter().fold(1usize, |n, a| n.saturating_mul(a.len()));
        // Resolved runs carry neither the seed list nor the axes (neither is
        // part of a run's tables or id), so each run costs the same whatever
        // the size of the plan.
        let lean = base.with_plan(Seeds::List(vec![base.seed()]), BTreeMap::new());
        let plan = SweepPlan {
            base: base.clone(),
            keys,
            axes,
            lean,
            n_seeds,
            n_combos,
        };
        // Every value was checked when the scenario was loaded; resolving the
        // first combination catches a plan built by hand.
        if !plan.is_empty() {
            plan.combo(0)?;
        }
        Ok(plan)
    }

    /// Number of runs.
    pub fn len(&self) -> usize {
        self.n_combos.saturating_mul(self.n_seeds)
    }

    /// Whether the plan has no runs.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The seed of position `i` of the seed list.
    fn seed(&self, i: usize) -> u64 {
        match self.base.seeds() {
            Seeds::Count(_) => i as u64,
            Seeds::List(v) => v[i],
        }
    }

    /// The scenario and partition of axis combination `c` (the last key varying fastest).
    fn combo(&self, c: usize) -> Result<Combo, ScenarioErrors> {
        let mut digits = vec![0; self.axes.len()];
        let mut rest = c;
        for (d, axis) in digits.iter_mut().zip(&self.axes).rev() {
            *d = rest % axis.len();
            rest /= axis.len();
        }
        let mut s = self.lean.clone();
        let mut partition = Vec::with_capacity(self.keys.len());
        for ((k, axis), &d) in self.keys.iter().zip(&self.axes).zip(&digits) {
            s = with_value(&s, k, &axis[d])?;
            partition.push((k.clone(), encode_value(&axis[d])));
        }
        Ok((s, partition))
    }

    fn resolve(&self, index: usize, combo: &(Scenario, Vec<(String, String)>)) -> PlannedRun {
        let seed = self.seed(index % self.n_seeds);
        let r = combo.0.with_seed(seed);
        PlannedRun {
            index,
            seed,
            run_id: run_id(&r),
            scenario: r,
            partition: combo.1.clone(),
        }
    }

    /// Run `index` of the plan.
    pub fn run(&self, index: usize) -> Result<PlannedRun, ScenarioErrors> {
        assert!(
            index < self.len(),
            "run {index} of a plan of {}",
            self.len()
        );
        Ok(self.resolve(index, &self.combo(index / self.n_seeds)?))
    }

    /// Number of runs in `shard`.
    pub fn shard_len(&self, shard: Shard) -> usize {
        let n = self.len();
        if shard.k >= n {
            0
        } else {
            (n - shard.k).div_ceil(shard.n)
        }
    }

    /// The runs of `shard`, in plan order, resolved one at a time.
    pub fn shard_runs(&self, shard: Shard) -> ShardRuns<'_> {
        ShardRuns {
            plan: self,
            next: shard.k,
            step: shard.n,
            combo: None,
        }
    }

    /// Every run, in plan order.
    pub fn runs(&self) -> ShardRuns<'_> {
        self.shard_runs(Shard { k: 0, n: 1 })
    }

    /// The plan's identity (see [`PlanIdentity`]).
    pub fn identity(&self) -> PlanIdentity {
        let fixed: BTreeMap<String, serde_json::Value> = flat_params(&self.base)
            .into_iter()
            .filter(|(k, _)| k != "seed" && !self.keys.contains(k))
            .map(|(k, v)| {
                (
                    k,
                    serde_json::to_value(&v).unwrap_or(serde_json::Value::Null),
                )
            })
            .collect();
        let text = serde_json::json!({ "keys": self.keys, "fixed": fixed }).to_string();
        let hash = Sha256::digest(text.as_bytes())
            .iter()
            .map(|b| format!("{b:02x}"))
            .collect();
        PlanIdentity {
            hash,
            keys: self.keys.clone(),
            fixed,
        }
    }
}

/// The runs of one shard, resolved lazily (see [`SweepPlan::shard_runs`]).
#[derive(Debug)]
pub struct ShardRuns<'a> {
    plan: &'a SweepPlan,
    next: usize,
    step: usize,
    /// The last axis combination resolved, by number.
    combo: Option<(usize, Combo)>,
}

impl Iterator for ShardRuns<'_> {
    type Item = Result<PlannedRun, ScenarioErrors>;

    fn next(&mut self) -> Option<Self::Item> {
        let index = self.next;
        if index >= self.plan.len() {
            return None;
        }
        self.next = index.saturating_add(self.step);
        let c = index / self.plan.n_seeds;
        if self.combo.as_ref().is_none_or(|(k, _)| *k != c) {
            match self.plan.combo(c) {
                Ok(combo) => self.combo = Some((c, combo)),
                Err(e) => return Some(Err(e)),
            }
        }
        let combo = &self.combo.as_ref().expect("combo just resolved").1;
        Some(Ok(self.plan.resolve(index, combo)))
    }
}

/// A shard `K/N`: runs whose index is K modulo N.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    pub k: usize,
    pub n: usize,
}

/// A shard string that is not `K/N` with 0 <= K < N.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("`{text}` is not a shard; write K/N with 0 <= K < N, e.g. 0/16")]
pub struct ShardError {
    /// The string as given.
    pub text: String,
}

impl std::str::FromStr for Shard {
    type Err = ShardError;
    fn from_str(s: &str) -> Result<Shard, ShardError> {
        let bad = || ShardError {
            text: s.to_string(),
        };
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
