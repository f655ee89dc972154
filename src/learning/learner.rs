//! One robot's decision maker: its policy, its Q-values and its cycle history.

use super::reward::{CycleCosts, CycleHistory, RewardSpec};
use super::selector::Selector;
use super::update::{ctql_update, q_update};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use std::fmt;

/// What one robot does at a conflict: a scenario's [`Selector`] resolved for
/// that robot. A population mix is a property of a group, not of a robot:
/// each of its robots gets `Fixed` (see [`Policy::for_robot`]), so no
/// robot's policy is a mix.
#[derive(Debug, Clone, PartialEq)]
pub enum Policy {
    Fixed(u16),
    Random,
    IndividualMix(Vec<f64>),
    QLearning {
        alpha: f64,
        epsilon: f64,
    },
    Ctql {
        tau: f64,
        epsilon: f64,
        gamma: f64,
    },
    /// The action comes from outside the engine at every conflict.
    External,
}

impl Policy {
    /// The policy of one robot of a group on `selector`; `on_zero` says
    /// whether a population mix put this robot on action 0 (it is read for
    /// population mixes only).
    pub fn for_robot(selector: &Selector, on_zero: bool) -> Policy {
        match selector {
            Selector::Fixed(k) => Policy::Fixed(*k),
            Selector::Random => Policy::Random,
            Selector::IndividualMix(w) => Policy::IndividualMix(w.clone()),
            Selector::PopulationMix(_) => Policy::Fixed(if on_zero { 0 } else { 1 }),
            Selector::QLearning { alpha, epsilon } => Policy::QLearning {
                alpha: *alpha,
                epsilon: *epsilon,
            },
            Selector::Ctql {
                tau,
                epsilon,
                gamma,
            } => Policy::Ctql {
                tau: *tau,
                epsilon: *epsilon,
                gamma: *gamma,
            },
            Selector::External => Policy::External,
        }
    }

    /// Does this policy learn (keep Q-values)?
    pub fn learns(&self) -> bool {
        matches!(self, Policy::QLearning { .. } | Policy::Ctql { .. })
    }

    /// The selector that gives every robot this policy (for its text).
    fn as_selector(&self) -> Selector {
        match self {
            Policy::Fixed(k) => Selector::Fixed(*k),
            Policy::Random => Selector::Random,
            Policy::IndividualMix(w) => Selector::IndividualMix(w.clone()),
            &Policy::QLearning { alpha, epsilon } => Selector::QLearning { alpha, epsilon },
            &Policy::Ctql {
                tau,
                epsilon,
                gamma,
            } => Selector::Ctql {
                tau,
                epsilon,
                gamma,
            },
            Policy::External => Selector::External,
        }
    }
}

/// As the selector of the same name writes itself (`fixed:1`, `random`, ...).
impl fmt::Display for Policy {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.as_selector().fmt(f)
    }
}

/// A robot's learner.
#[derive(Debug, Clone)]
pub struct Learner {
    pub policy: Policy,
    pub n_actions: u16,
    /// Q-value per action (0 at the start; only learning selectors change them).
    pub q: Vec<f64>,
    pub spec: RewardSpec,
    pub history: CycleHistory,
}

impl Learner {
    pub fn new(policy: Policy, n_actions: usize, spec: RewardSpec) -> Self {
        Learner {
            policy,
            n_actions: n_actions as u16,
            q: vec![0.0; n_actions],
            spec,
            history: CycleHistory::new(n_actions),
        }
    }

    /// The greedy action, ties broken uniformly by the robot's own RNG.
    fn greedy(&self, rng: &mut ChaCha8Rng) -> u16 {
        let best = self.q.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let ties: Vec<u16> = (0..self.n_actions)
            .filter(|&k| self.q[k as usize] == best)
            .collect();
        if ties.len() == 1 {
            ties[0]
        } else {
            ties[rng.random_range(0..ties.len())]
        }
    }

    /// The action for a new conflict, or None when it comes from outside
    /// the engine ([`Policy::External`]).
    pub fn choose(&mut self, rng: &mut ChaCha8Rng) -> Option<u16> {
        Some(match &self.policy {
            Policy::Fixed(k) => *k,
            Policy::Random => rng.random_range(0..self.n_actions),
            Policy::IndividualMix(w) => {
                let u: f64 = rng.random();
                let mut acc = 0.0;
                for (k, &x) in w.iter().enumerate() {
                    acc += x;
                    if u < acc {
                        return Some(k as u16);
                    }
                }
                (w.len() - 1) as u16
            }
            Policy::QLearning { epsilon, .. } | Policy::Ctql { epsilon, .. } => {
                if rng.random_bool(*epsilon) {
                    rng.random_range(0..self.n_actions)
                } else {
                    self.greedy(rng)
                }
            }
            Policy::External => return None,
        })
    }

    /// Learns from a closed cycle; returns its costs (reward = −cost).
    pub fn observe(&mut self, action: u16, a: f64, p: f64, n_a: u32) -> CycleCosts {
        let costs = self.history.record(&self.spec, action, a, p, n_a);
        let k = action as usize;
        match self.policy {
            Policy::QLearning { alpha, .. } => self.q[k] = q_update(self.q[k], alpha, -costs.cost),
            Policy::Ctql { tau, gamma, .. } => {
                let max_q = self.q.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                let a0 = match self.spec.kind {
                    super::RewardKind::Ei => 0.0,
                    super::RewardKind::Aei => costs.a0,
                };
                self.q[k] = ctql_update(self.q[k], max_q, a, p, n_a, a0, tau, gamma);
            }
            _ => {}
        }
        costs
    }
}
