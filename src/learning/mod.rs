//! Selectors, rewards and learners: which avoidance action a robot takes at
//! each conflict, and what it learns from its cycles (docs/model.md).
//!
//! * [`Selector`] is the closed set of selectors as written in a scenario.
//! * [`reward`] computes EI and AEI-hat with the A0 estimators.
//! * [`q_update`] (stateless Q-learning) and [`ctql_update`] (continuous-time
//!   Q-learning) are the two update rules.
//! * [`Learner`] is one robot's decision maker; it sees only its own cycles.
//! * [`LearningParams`] is the scenario's `[learning]` table.

mod learner;
mod params;
pub mod reward;
mod selector;
mod update;

pub use learner::{Learner, Policy};
pub use params::LearningParams;
pub use reward::{A0Estimator, CycleHistory, RewardKind, RewardSpec, UnknownName};
pub use selector::{LearningDefaults, Selector, SelectorError, SelectorSpec, allowed};
pub use update::{ctql_update, q_update};

#[cfg(test)]
mod tests;
