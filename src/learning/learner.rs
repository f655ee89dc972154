//! One robot's decision maker: its selector, its Q-values and its cycle history.

use super::reward::{CycleCosts, CycleHistory, RewardSpec};
use super::selector::Selector;
use super::update::{ctql_update, q_update};
use rand::Rng;
use rand_chacha::ChaCha8Rng;

/// A robot's learner. Population mixes are resolved to `Fixed` per robot
/// before a learner is built.
#[derive(Debug, Clone)]
pub struct Learner {
    pub selector: Selector,
    pub n_actions: u16,
    /// Q-value per action (0 at the start; only learning selectors change them).
    pub q: Vec<f64>,
    pub spec: RewardSpec,
    pub history: CycleHistory,
}

impl Learner {
    pub fn new(selector: Selector, n_actions: usize, spec: RewardSpec) -> Self {
        Learner {
            selector,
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

    /// The action for a new conflict.
    pub fn choose(&mut self, rng: &mut ChaCha8Rng) -> u16 {
        match &self.selector {
            Selector::Fixed(k) => *k,
            Selector::Random => rng.random_range(0..self.n_actions),
            Selector::IndividualMix(w) => {
                let u: f64 = rng.random();
                let mut acc = 0.0;
                for (k, &x) in w.iter().enumerate() {
                    acc += x;
                    if u < acc {
                        return k as u16;
                    }
                }
                (w.len() - 1) as u16
            }
            Selector::PopulationMix(_) => unreachable!("population mixes are resolved per robot"),
            Selector::QLearning { epsilon, .. } | Selector::Ctql { epsilon, .. } => {
                if rng.random_bool(*epsilon) {
                    rng.random_range(0..self.n_actions)
                } else {
                    self.greedy(rng)
                }
            }
        }
    }

    /// Learns from a closed cycle; returns its costs (reward = −cost).
    pub fn observe(&mut self, action: u16, a: f64, p: f64, n_a: u32) -> CycleCosts {
        let costs = self.history.record(&self.spec, action, a, p, n_a);
        let k = action as usize;
        match self.selector {
            Selector::QLearning { alpha, .. } => {
                self.q[k] = q_update(self.q[k], alpha, -costs.cost)
            }
            Selector::Ctql { tau, gamma, .. } => {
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
