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
use crate::avoidance::conflict::Cause;
use crate::events::Cycle;
use crate::world::RobotId;
use glam::DVec2;

/// What brought a robot to a decision.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Occasion {
    /// Another robot in the heading cone within the evade distance.
    Robot,
    /// A stored bucket in a loaded robot's cone (the warehouse).
    Obstacle,
    /// Refused moves in a row past `avoidance.stuck_decisions`.
    Stuck,
    /// A collision while a method ran, under `avoidance.collision_rule =
    /// "redeclare"`: a new conflict declared at once.
    Collision,
}

impl Occasion {
    /// The occasion of a conflict the cone test or the stuck count found.
    pub fn of(cause: Cause) -> Occasion {
        match cause {
            Cause::Robot(_) => Occasion::Robot,
            Cause::Bucket(_) => Occasion::Obstacle,
            Cause::Stuck => Occasion::Stuck,
        }
    }
}

/// A robot that must choose an action now.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Request {
    pub robot: RobotId,
    /// Simulated time of the conflict, s.
    pub t: f64,
    pub occasion: Occasion,
    /// The cycle the conflict closed (the robot's previous one), if any.
    pub closed: Option<Cycle>,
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
        if self.requests.is_empty() {
            return true;
        }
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
    /// the decision point empty for the next one (its lists keep their
    /// room: a crowded run files conflicts at most steps). Called once
    /// [`Decisions::ready`] is true.
    pub(crate) fn take(&mut self) -> Vec<(Request, u16)> {
        if self.requests.is_empty() {
            return Vec::new();
        }
        self.asked = false;
        (self.requests.drain(..))
            .zip(self.actions.drain(..))
            .map(|(r, a)| (r, a.expect("every request was answered")))
            .collect()
    }
}

/// What a deciding robot senses at its decision, as a fixed-length vector
/// for a policy outside the engine. Both environments fill it the same
/// way (lengths in the environment's unit: u in the warehouse, cm in the
/// arena).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Observation {
    /// Other robots within the vicinity radius (the cycle's n_a).
    pub n_a: u32,
    /// Distance from the robot to the conflict's point: the blocking
    /// robot or bucket, or a point the evade distance ahead when stuck or
    /// after a collision.
    pub conflict_distance: f64,
    /// Bearing of that point from the robot's facing at the start of the
    /// step, rad in (-π, π] (positive: to the left). The warehouse's cone
    /// looks along that facing; the arena's along the heading its
    /// behaviour turned to in the same decision, so there the bearing can
    /// lie outside the cone.
    pub conflict_bearing: f64,
    /// The robot's own speed.
    pub speed: f64,
    /// Is it carrying (a bucket; an item in the arena)?
    pub loaded: bool,
    pub occasion: Occasion,
    /// Time since its previous conflict (since the run's start if none), s.
    pub since_last: f64,
    /// Its previous cycle, closed by this conflict: action, A and P.
    pub previous: Option<(u16, f64, f64)>,
}

impl Observation {
    /// The names of [`Observation::to_array`]'s entries, in order.
    pub const FIELDS: [&'static str; 13] = [
        "n_a",
        "conflict_distance",
        "conflict_bearing",
        "speed",
        "loaded",
        "occasion_robot",
        "occasion_obstacle",
        "occasion_stuck",
        "occasion_collision",
        "since_last_conflict",
        "previous_action",
        "previous_a",
        "previous_p",
    ];

    /// The observation of robot `req.robot` at position `pos` facing
    /// `heading` (a unit vector), with the conflict's point `point`.
    pub fn new(
        req: &Request,
        pos: DVec2,
        heading: DVec2,
        point: DVec2,
        speed: f64,
        loaded: bool,
        n_a: u32,
    ) -> Observation {
        let d = point - pos;
        let bearing = if d.length_squared() > 0.0 {
            heading.angle_to(d)
        } else {
            0.0
        };
        Observation {
            n_a,
            conflict_distance: d.length(),
            conflict_bearing: bearing,
            speed,
            loaded,
            occasion: req.occasion,
            since_last: req.t - req.closed.map_or(0.0, |c| c.start),
            previous: req.closed.map(|c| (c.action, c.a, c.p)),
        }
    }

    /// The entries named by [`Observation::FIELDS`]: flags as 0 or 1, the
    /// previous action as -1 and its A and P as 0 when there is none.
    pub fn to_array(&self) -> [f64; 13] {
        let flag = |b: bool| if b { 1.0 } else { 0.0 };
        let (action, a, p) = self
            .previous
            .map_or((-1.0, 0.0, 0.0), |(k, a, p)| (f64::from(k), a, p));
        [
            f64::from(self.n_a),
            self.conflict_distance,
            self.conflict_bearing,
            self.speed,
            flag(self.loaded),
            flag(self.occasion == Occasion::Robot),
            flag(self.occasion == Occasion::Obstacle),
            flag(self.occasion == Occasion::Stuck),
            flag(self.occasion == Occasion::Collision),
            self.since_last,
            action,
            a,
            p,
        ]
    }
}
