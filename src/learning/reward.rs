//! Rewards (docs/model.md, the paper's §4.1 and §4.3): EI, AEI-hat with the A0
//! estimators, and optional averaging over the last W cycles. The learner
//! maximises r = −cost.

use std::collections::VecDeque;
use std::fmt;

/// Which cost a learner minimises.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RewardKind {
    /// EI = A / (A + P) (Eq. 5).
    Ei,
    /// AEI-hat = (A + n_a · A0) / (A + P) (§4.1).
    Aei,
}

/// Estimators of A0, the avoidance time a robot's action costs each of its
/// neighbours (§4.1).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum A0Estimator {
    /// A0 = 0: AEI-hat equals EI.
    Zero,
    /// A0 = A of this cycle.
    Same,
    /// Mean A over all of this robot's cycles.
    AvgTime,
    /// Mean over actions of the per-action mean A.
    AvgActions,
    /// Least per-action mean A.
    MinActions,
    /// Greatest per-action mean A.
    MaxActions,
}

impl A0Estimator {
    /// Every estimator, in the order of `NAMES`.
    pub const ALL: [A0Estimator; 6] = [
        A0Estimator::Zero,
        A0Estimator::Same,
        A0Estimator::AvgTime,
        A0Estimator::AvgActions,
        A0Estimator::MinActions,
        A0Estimator::MaxActions,
    ];

    /// The names `learning.a0` accepts, in the order of `ALL`.
    pub const NAMES: [&'static str; 6] = [
        "zero",
        "same",
        "avg_time",
        "avg_actions",
        "min_actions",
        "max_actions",
    ];

    /// The estimator's scenario name, e.g. `avg_time`.
    pub fn name(self) -> &'static str {
        Self::NAMES[self as usize]
    }

    /// The estimator with this scenario name, if there is one.
    pub fn from_name(s: &str) -> Option<A0Estimator> {
        Self::NAMES
            .iter()
            .position(|n| *n == s)
            .map(|i| Self::ALL[i])
    }

    /// Parses a scenario name; the message says what is allowed.
    pub fn parse(s: &str) -> Result<A0Estimator, UnknownName> {
        Self::from_name(s).ok_or_else(|| UnknownName {
            what: "A0 estimator",
            name: s.to_string(),
            allowed: &Self::NAMES,
        })
    }
}

/// A name that is not in a closed set of `learning`: what was asked for,
/// the name given and the names allowed.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown {what} `{name}`; allowed: {allowed}", allowed = allowed.join(", "))]
pub struct UnknownName {
    pub what: &'static str,
    pub name: String,
    pub allowed: &'static [&'static str],
}

impl fmt::Display for A0Estimator {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl RewardKind {
    /// Every reward, in the order of `NAMES`.
    pub const ALL: [RewardKind; 2] = [RewardKind::Ei, RewardKind::Aei];

    /// The names `learning.reward` accepts, in the order of `ALL`.
    pub const NAMES: [&'static str; 2] = ["ei", "aei"];

    /// The reward's scenario name, e.g. `aei`.
    pub fn name(self) -> &'static str {
        Self::NAMES[self as usize]
    }

    /// The reward with this scenario name, if there is one.
    pub fn from_name(s: &str) -> Option<RewardKind> {
        Self::NAMES
            .iter()
            .position(|n| *n == s)
            .map(|i| Self::ALL[i])
    }

    /// Parses a scenario name; the message says what is allowed.
    pub fn parse(s: &str) -> Result<RewardKind, UnknownName> {
        Self::from_name(s).ok_or_else(|| UnknownName {
            what: "reward",
            name: s.to_string(),
            allowed: &Self::NAMES,
        })
    }
}

impl fmt::Display for RewardKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Rewards and estimators serialise as their scenario names.
impl serde::Serialize for RewardKind {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.serialize_str(self.name())
    }
}

impl serde::Serialize for A0Estimator {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.serialize_str(self.name())
    }
}

/// The reward a learner uses.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RewardSpec {
    pub kind: RewardKind,
    pub a0: A0Estimator,
    /// Cycles averaged into the cost; 0 = this cycle only.
    pub window: usize,
}

/// EI = A / (A + P); 0 when A + P = 0.
pub fn ei(a: f64, p: f64) -> f64 {
    if a + p > 0.0 { a / (a + p) } else { 0.0 }
}

/// AEI-hat = (A + n_a · A0) / (A + P); 0 when A + P = 0.
pub fn aei_hat(a: f64, p: f64, n_a: u32, a0: f64) -> f64 {
    if a + p > 0.0 {
        (a + n_a as f64 * a0) / (a + p)
    } else {
        0.0
    }
}

/// What one robot remembers of its cycles, for the A0 estimators and the window.
#[derive(Debug, Clone, Default)]
pub struct CycleHistory {
    sum_a: Vec<f64>,
    count: Vec<u64>,
    /// (A, Aφ = n_a · A0, P) of the last W cycles.
    recent: VecDeque<(f64, f64, f64)>,
}

/// The costs of one cycle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CycleCosts {
    pub ei: f64,
    pub aei: f64,
    /// The A0 estimate used, s.
    pub a0: f64,
    /// The cost the learner minimises (EI or AEI-hat, averaged over the window).
    pub cost: f64,
}

impl CycleHistory {
    pub fn new(n_actions: usize) -> Self {
        CycleHistory {
            sum_a: vec![0.0; n_actions],
            count: vec![0; n_actions],
            recent: VecDeque::new(),
        }
    }

    fn action_means(&self) -> impl Iterator<Item = f64> + '_ {
        self.sum_a
            .iter()
            .zip(&self.count)
            .filter(|(_, n)| **n > 0)
            .map(|(s, n)| s / *n as f64)
    }

    /// A0 for a cycle whose own A is `a` (history already includes it).
    pub fn a0(&self, est: A0Estimator, a: f64) -> f64 {
        let n: u64 = self.count.iter().sum();
        let k = self.action_means().count();
        match est {
            A0Estimator::Zero => 0.0,
            A0Estimator::Same => a,
            A0Estimator::AvgTime if n > 0 => self.sum_a.iter().sum::<f64>() / n as f64,
            A0Estimator::AvgActions if k > 0 => self.action_means().sum::<f64>() / k as f64,
            A0Estimator::MinActions if k > 0 => self.action_means().fold(f64::INFINITY, f64::min),
            A0Estimator::MaxActions if k > 0 => {
                self.action_means().fold(f64::NEG_INFINITY, f64::max)
            }
            _ => a,
        }
    }

    /// Records a cycle and returns its costs under `spec`. The estimators
    /// include the cycle itself, so they are defined from the first cycle on.
    pub fn record(
        &mut self,
        spec: &RewardSpec,
        action: u16,
        a: f64,
        p: f64,
        n_a: u32,
    ) -> CycleCosts {
        self.sum_a[action as usize] += a;
        self.count[action as usize] += 1;
        let a0 = self.a0(spec.a0, a);
        let (e, ae) = (ei(a, p), aei_hat(a, p, n_a, a0));
        let phi = match spec.kind {
            RewardKind::Ei => 0.0,
            RewardKind::Aei => n_a as f64 * a0,
        };
        let cost = if spec.window == 0 {
            match spec.kind {
                RewardKind::Ei => e,
                RewardKind::Aei => ae,
            }
        } else {
            self.recent.push_back((a, phi, p));
            while self.recent.len() > spec.window {
                self.recent.pop_front();
            }
            let m = self.recent.len() as f64;
            let (sa, sphi, sp) = self
                .recent
                .iter()
                .fold((0.0, 0.0, 0.0), |(x, y, z), &(a, f, p)| {
                    (x + a, y + f, z + p)
                });
            let (ma, mphi, mp) = (sa / m, sphi / m, sp / m);
            if ma + mp > 0.0 {
                (ma + mphi) / (ma + mp)
            } else {
                0.0
            }
        };
        CycleCosts {
            ei: e,
            aei: ae,
            a0,
            cost,
        }
    }
}
