//! The decision point: the robots that must choose an avoidance method in
//! this step, and their actions.
//!
//! A step does not ask a robot's learner the moment it meets a conflict.
//! It declares the conflict (closing the robot's open cycle), and files a
//! [`Request`]; once every robot has decided, the requests are answered —
//! by each robot's built-in learner, or, for robots whose policy is
//! [`Policy::External`](crate::learning::Policy::External), by the caller
//! through [`Decisions::answer`] — and only then do the chosen methods
//! begin. Because a robot's decision reads only the state at the start of
//! its step and its own record, answering after everyone decided gives
//! the same bits as answering at once, so the built-in selectors and an
//! outside one take the same path.

use super::agents::Agents;
use crate::world::RobotId;

/// What brought a robot to a decision.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Occasion {
    /// A conflict found by the cone test, or being stuck.
    Conflict,
    /// A collision while a method ran, under `avoidance.collision_rule =
    /// "redeclare"`: a new conflict declared at once.
    Collision,
}

/// A robot that must choose an action now.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Request {
    pub robot: RobotId,
    /// Simulated time of the conflict, s.
    pub t: f64,
    pub occasion: Occasion,
}

/// Bad answers to a decision point; an answer that is refused changes
/// nothing.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum DecisionError {
    #[error("no robot is waiting for an action now; advance the run first")]
    NothingToDecide,
    #[error("robot {robot} is not deciding now; the deciding robots are {waiting:?}")]
    NotDeciding { robot: u32, waiting: Vec<u32> },
    #[error("robot {robot} was given two actions")]
    Twice { robot: u32 },
    #[error(
        "robot {robot}: action {action} does not exist; the action set has {n_actions} action(s), so it must be in 0..{n_actions}"
    )]
    OutOfRange {
        robot: u32,
        action: u16,
        n_actions: u16,
    },
    #[error("robots {missing:?} are deciding and were given no action")]
    Missing { missing: Vec<u32> },
}

/// The decision point of the step in progress.
#[derive(Debug, Clone, Default)]
pub struct Decisions {
    requests: Vec<Request>,
    actions: Vec<Option<u16>>,
    /// The built-in learners have answered their requests.
    asked: bool,
}

impl Decisions {
    /// Files a request (in robot-id order within a decision point).
    pub(crate) fn file(&mut self, r: Request) {
        self.requests.push(r);
        self.actions.push(None);
    }

    /// Lets every built-in learner answer its robot's request (once per
    /// decision point); true when every request has its action.
    pub(crate) fn ready(&mut self, agents: &mut Agents) -> bool {
        if !self.asked {
            for (r, a) in self.requests.iter().zip(&mut self.actions) {
                *a = agents.choose(r.robot.idx());
            }
            self.asked = true;
        }
        self.actions.iter().all(Option::is_some)
    }

    /// The requests waiting for an action from outside, in robot-id order.
    pub fn waiting(&self) -> impl Iterator<Item = &Request> {
        (self.requests.iter().zip(&self.actions))
            .filter(|(_, a)| a.is_none())
            .map(|(r, _)| r)
    }

    /// Gives the waiting robots their actions: exactly one action, in
    /// `0..n_actions`, for each waiting robot. Refused as a whole, changing
    /// nothing, when any part is wrong.
    pub fn answer(
        &mut self,
        given: &[(RobotId, u16)],
        n_actions: u16,
    ) -> Result<(), DecisionError> {
        let waiting: Vec<u32> = self.waiting().map(|r| r.robot.0).collect();
        if waiting.is_empty() {
            return Err(DecisionError::NothingToDecide);
        }
        let mut slot = vec![None; self.requests.len()];
        for &(robot, action) in given {
            let k = (self.requests.iter().zip(&self.actions))
                .position(|(r, a)| r.robot == robot && a.is_none())
                .ok_or_else(|| DecisionError::NotDeciding {
                    robot: robot.0,
                    waiting: waiting.clone(),
                })?;
            if action >= n_actions {
                return Err(DecisionError::OutOfRange {
                    robot: robot.0,
                    action,
                    n_actions,
                });
            }
            if slot[k].replace(action).is_some() {
                return Err(DecisionError::Twice { robot: robot.0 });
            }
        }
        let missing: Vec<u32> = (self.requests.iter().zip(&self.actions).zip(&slot))
            .filter(|((_, a), s)| a.is_none() && s.is_none())
            .map(|((r, _), _)| r.robot.0)
            .collect();
        if !missing.is_empty() {
            return Err(DecisionError::Missing { missing });
        }
        for (a, s) in self.actions.iter_mut().zip(slot) {
            if a.is_none() {
                *a = s;
            }
        }
        Ok(())
    }

    /// The answered requests with their actions, in filing order, leaving
    /// the decision point empty for the next one. Called once
    /// [`Decisions::ready`] is true.
    pub(crate) fn take(&mut self) -> Vec<(Request, u16)> {
        self.asked = false;
        let actions = std::mem::take(&mut self.actions);
        std::mem::take(&mut self.requests)
            .into_iter()
            .zip(actions)
            .map(|(r, a)| (r, a.expect("every request was answered")))
            .collect()
    }
}
