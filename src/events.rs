//! Events the step emits and cycles it closes: the one channel from the
//! mechanics (`sim`) to their observers (`metrics`, the cycle log, writers).
//! It sits below both, so neither imports the other for it.

use crate::learning::Learner;
use crate::world::robot::OpenCycle;
use crate::world::{BucketId, RobotId, StationId, TaskKind};

/// One closed avoidance cycle (docs/model.md).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cycle {
    pub robot: RobotId,
    /// Time of the conflict that opened it, s.
    pub start: f64,
    /// Index of the action taken.
    pub action: u16,
    /// Avoidance time, s.
    pub a: f64,
    /// Program time, s (0 when preempted).
    pub p: f64,
    /// Robots within the vicinity radius at the conflict.
    pub n_a: u32,
    /// Closed by a conflict during avoidance.
    pub preempted: bool,
    /// Time it was closed, s.
    pub end: f64,
    /// EI = A / (A + P) (Eq. 5).
    pub ei: f64,
    /// AEI-hat = (A + n_a · A0) / (A + P) with the scenario's A0 estimator.
    pub aei: f64,
    /// The learner's reward, −cost (EI or AEI-hat, windowed if configured).
    pub reward: f64,
}

impl Cycle {
    /// Closes `robot`'s open cycle `c` at time `t` (a new conflict, or a
    /// bumper hit during avoidance, which leaves P = 0): its learner observes
    /// it, and the closed cycle is what a `CycleEnd` event carries. Both
    /// environments close cycles through this one rule.
    pub fn close(c: OpenCycle, robot: RobotId, t: f64, learner: &mut Learner) -> Cycle {
        let (a, p, preempted) = match c.avoid_end {
            None => (t - c.start, 0.0, true),
            Some(end) => (end - c.start, t - end, false),
        };
        let costs = learner.observe(c.action, a, p, c.n_a);
        Cycle {
            robot,
            start: c.start,
            action: c.action,
            a,
            p,
            n_a: c.n_a,
            preempted,
            end: t,
            ei: costs.ei,
            aei: costs.aei,
            reward: -costs.cost,
        }
    }
}

/// Something that happened during a step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Event {
    Conflict {
        robot: RobotId,
        t: f64,
    },
    CycleEnd(Cycle),
    /// A refused move: the robot stands still for the collision penalty.
    Collision {
        robot: RobotId,
        t: f64,
        /// The robot was in avoidance mode when it collided (read before the
        /// collision preempts its method), so that the whole penalty can be
        /// credited to evasion, as the original credits it.
        avoiding: bool,
    },
    LetterPlaced {
        robot: RobotId,
        station: StationId,
        t: f64,
    },
    WordCompleted {
        station: StationId,
        t: f64,
    },
    TaskDone {
        robot: RobotId,
        kind: TaskKind,
        t: f64,
    },
    /// Warehouse: a robot finished lifting a bucket from its storage spot.
    BucketPickedUp {
        robot: RobotId,
        bucket: BucketId,
        t: f64,
    },
    /// Warehouse: a robot finished setting a bucket down on a storage spot.
    BucketSetDown {
        robot: RobotId,
        bucket: BucketId,
        t: f64,
    },
    /// Foraging arena: a robot touched a station and took an item.
    ItemTaken {
        robot: RobotId,
        t: f64,
    },
    /// Foraging arena: a robot brought its item into the home area.
    ItemDelivered {
        robot: RobotId,
        t: f64,
    },
}
