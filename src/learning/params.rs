//! The learners' parameters: the `[learning]` table of a scenario.
//!
//! Each field is the scenario key `learning.<field>`; its unit, description
//! and allowed values are in `scenario::PARAMS`. The struct lives here, below
//! `scenario`, so that selectors take their defaults from it without
//! depending on the scenario loader.

use super::{A0Estimator, LearningDefaults, RewardKind};
use serde::Serialize;

/// Learners and rewards (docs/model.md).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LearningParams {
    /// `learning.reward` in `PARAMS`.
    pub reward: RewardKind,
    /// `learning.a0` in `PARAMS`.
    pub a0: A0Estimator,
    /// `learning.alpha` in `PARAMS`.
    pub alpha: f64,
    /// `learning.epsilon` in `PARAMS`.
    pub epsilon: f64,
    /// `learning.tau` in `PARAMS`.
    pub tau: f64,
    /// `learning.gamma` in `PARAMS`.
    pub gamma: f64,
    /// `learning.window` in `PARAMS`.
    pub window: u32,
}

impl LearningParams {
    /// The parameters the `q_learning` and `ctql` selectors take from `[learning]`.
    pub fn selector_params(&self) -> LearningDefaults {
        LearningDefaults {
            alpha: self.alpha,
            epsilon: self.epsilon,
            tau: self.tau,
            gamma: self.gamma,
        }
    }
}

impl Default for LearningParams {
    fn default() -> Self {
        LearningParams {
            reward: RewardKind::Ei,
            a0: A0Estimator::Zero,
            alpha: 0.05,
            epsilon: 0.02,
            tau: 10.0,
            gamma: 0.0,
            window: 0,
        }
    }
}
