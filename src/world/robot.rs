//! Robots: kinematic state, the task with its progress, mode (program or
//! avoidance, with a running method's state) and the open avoidance cycle.
//!
//! A task carries its own stage, so a robot cannot be "parked" on a delivery
//! or "being served" while storing a bucket: each variant of [`Task`] lists
//! only the stages it has, with the times and counters they need.

use crate::world::Layout;
use crate::world::ids::{BucketId, NodeId, RequestId, RobotId, StationId};
use glam::DVec2;

/// The kinds of task the allocator gives.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum TaskKind {
    Deliver,
    Refill,
    Store,
    Park,
}

impl TaskKind {
    pub const ALL: [TaskKind; 4] = [
        TaskKind::Deliver,
        TaskKind::Refill,
        TaskKind::Store,
        TaskKind::Park,
    ];

    pub fn name(self) -> &'static str {
        match self {
            TaskKind::Deliver => "deliver",
            TaskKind::Refill => "refill",
            TaskKind::Store => "store",
            TaskKind::Park => "park",
        }
    }
}

/// Progress of a deliver or refill task.
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(u8)]
pub enum ServiceStage {
    /// Driving to the bucket, stored on storage spot `spot`.
    ToBucket { spot: NodeId },
    /// Picking the bucket up from `spot` until `until`, s.
    PickingUp { spot: NodeId, until: f64 },
    /// Carrying the bucket to the station's service point (through the
    /// station's queue: robots are served in the order they reach it).
    ToStation,
    /// Holding the service point: `served` items (letters or bundles) are
    /// done; the current one ends at `item_until`, s (None between items,
    /// while the station is busy).
    Serving {
        served: u32,
        item_until: Option<f64>,
    },
}

/// Progress of a store task.
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(u8)]
pub enum StoreStage {
    /// Driving to the storage spot.
    ToSpot,
    /// Setting the bucket down until `until`, s.
    SettingDown { until: f64 },
}

/// Progress of a park task.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ParkStage {
    /// Driving to the storage spot.
    ToSpot,
    /// Waiting on it; the allocator retries at `Robot::retry_at`.
    Parked,
}

/// A robot's current task and how far it has got.
///
/// `Task` and its stages carry a plain one-byte tag (`repr(u8)`): without
/// it the compiler folds the tags into spare values of the request list's
/// capacity and the stages' fields, and every test of the stage, done for
/// every robot at every step, took a dozen instructions to decode them.
#[derive(Debug, Clone, PartialEq)]
#[repr(u8)]
pub enum Task {
    /// No task; the allocator retries at `Robot::retry_at`.
    Idle,
    /// Bring `bucket` to word station `station` and place the claimed letters.
    Deliver {
        bucket: BucketId,
        station: StationId,
        requests: Vec<RequestId>,
        stage: ServiceStage,
    },
    /// Bring `bucket` to letter station `station` and load `bundles` bundles.
    Refill {
        bucket: BucketId,
        station: StationId,
        bundles: u32,
        stage: ServiceStage,
    },
    /// Put the carried `bucket` down on storage spot `spot`.
    Store {
        bucket: BucketId,
        spot: NodeId,
        stage: StoreStage,
    },
    /// Get out of the way: wait on storage spot `spot`.
    Park { spot: NodeId, stage: ParkStage },
}

impl Task {
    pub fn kind(&self) -> Option<TaskKind> {
        match self {
            Task::Idle => None,
            Task::Deliver { .. } => Some(TaskKind::Deliver),
            Task::Refill { .. } => Some(TaskKind::Refill),
            Task::Store { .. } => Some(TaskKind::Store),
            Task::Park { .. } => Some(TaskKind::Park),
        }
    }

    /// The stage, without its data.
    pub fn stage(&self) -> Stage {
        match self {
            Task::Idle => Stage::Idle,
            Task::Deliver { stage, .. } | Task::Refill { stage, .. } => match stage {
                ServiceStage::ToBucket { .. } => Stage::ToBucket,
                ServiceStage::PickingUp { .. } => Stage::Handling,
                ServiceStage::ToStation => Stage::ToStation,
                ServiceStage::Serving { .. } => Stage::Serving,
            },
            Task::Store { stage, .. } => match stage {
                StoreStage::ToSpot => Stage::ToSpot,
                StoreStage::SettingDown { .. } => Stage::Handling,
            },
            Task::Park { stage, .. } => match stage {
                ParkStage::ToSpot => Stage::ToSpot,
                ParkStage::Parked => Stage::Parked,
            },
        }
    }

    /// The waypoint the robot is driving to, if it is driving: the final
    /// waypoint of the current leg.
    pub fn goal(&self, layout: &Layout) -> Option<NodeId> {
        match self {
            Task::Deliver { station, stage, .. } | Task::Refill { station, stage, .. } => {
                match stage {
                    ServiceStage::ToBucket { spot } => Some(*spot),
                    ServiceStage::ToStation => Some(layout.stations[station.idx()].service),
                    _ => None,
                }
            }
            Task::Store {
                spot,
                stage: StoreStage::ToSpot,
                ..
            }
            | Task::Park {
                spot,
                stage: ParkStage::ToSpot,
            } => Some(*spot),
            _ => None,
        }
    }

    /// Whether the robot is driving a leg: whether [`Self::goal`] is Some,
    /// without looking up the station.
    #[inline]
    pub fn driving(&self) -> bool {
        matches!(
            self,
            Task::Deliver {
                stage: ServiceStage::ToBucket { .. } | ServiceStage::ToStation,
                ..
            } | Task::Refill {
                stage: ServiceStage::ToBucket { .. } | ServiceStage::ToStation,
                ..
            } | Task::Store {
                stage: StoreStage::ToSpot,
                ..
            } | Task::Park {
                stage: ParkStage::ToSpot,
                ..
            }
        )
    }

    /// The station a deliver or refill task ends at.
    pub fn station(&self) -> Option<StationId> {
        match self {
            Task::Deliver { station, .. } | Task::Refill { station, .. } => Some(*station),
            _ => None,
        }
    }
}

/// Where a robot is within its task (the stage of [`Task`] without its data).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stage {
    /// Waiting for a task.
    Idle,
    /// Driving to the bucket it will pick up.
    ToBucket,
    /// Picking up or setting down a bucket.
    Handling,
    /// Driving to its station's service point (through the station's
    /// queue: robots are served in the order they reach it).
    ToStation,
    /// Being served at the station.
    Serving,
    /// Driving to a storage spot (store or park).
    ToSpot,
    /// Parked on a storage spot.
    Parked,
}

/// A robot's standing duty for the allocator: delivery first, refilling as
/// the fallback; the duty sticks until the allocation rules switch it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Duty {
    Deliver,
    Refill,
}

/// Program or avoidance.
#[derive(Debug, Clone, PartialEq)]
pub enum Mode {
    Program,
    Avoidance(Active),
}

/// Phases an avoidance method can be in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    /// Driving in `Active::dir` until `Active::until`.
    Cruise,
    /// Driving on in `Active::dir` while the next waypoint is occupied; the
    /// robot looks again at its next update (`Active::until` is when the
    /// wait began).
    Wait,
    /// Stopped until the blocker leaves the cone, at most until `Active::until`.
    Hold,
    /// Chosen at a collision during a method (the paper's rule): the method
    /// starts at the robot's first decision after the collision penalty.
    Pending,
}

/// A running avoidance method: the robot's avoidance state (the methods
/// themselves live in `avoidance`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Active {
    /// Index of the action in the scenario's action set.
    pub action: u16,
    /// Time the method started, s.
    pub started: f64,
    pub phase: Phase,
    /// End of the current phase, s.
    pub until: f64,
    /// Unit direction of the current cruise.
    pub dir: DVec2,
    /// A collision zeroed the method's drive (the original's rule): the
    /// robot stands still until the current phase ends.
    pub frozen: bool,
}

/// When the waypoint driver next decides (it keeps its target velocity in
/// between, and only looks for conflicts).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Plan {
    /// At the next update.
    Now,
    /// At the first update at or after this time, s.
    Until(f64),
    /// At the first update at which the robot has stopped.
    Stopped,
}

/// The cycle a robot is in: opened at a conflict, closed at the next one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OpenCycle {
    /// Time of the conflict that opened it, s.
    pub start: f64,
    /// Index of the chosen action in the action set.
    pub action: u16,
    /// Robots within the vicinity radius at the conflict.
    pub n_a: u32,
    /// When avoidance ended (None while still avoiding), s.
    pub avoid_end: Option<f64>,
}

/// One robot.
#[derive(Debug, Clone)]
pub struct Robot {
    pub id: RobotId,
    /// Centre, u.
    pub pos: DVec2,
    /// Unit desired heading (it may turn at once; the velocity follows
    /// within the momentum cap).
    pub heading: DVec2,
    /// Speed, |vel|, u/s.
    pub speed: f64,
    /// Velocity, u/s (kept from step to step: momentum).
    pub vel: DVec2,
    /// The velocity the driver or the running method drives toward, u/s:
    /// each step the velocity approaches it by at most a_max·dt.
    pub target_vel: DVec2,
    /// When the waypoint driver next decides.
    pub plan: Plan,
    /// Driver frustration f in [0, 1).
    pub frustration: f64,
    pub carrying: Option<BucketId>,
    /// Deliver or refill (see [`Duty`]).
    pub duty: Duty,
    /// The task and its stage.
    pub task: Task,
    /// The waypoint being driven to.
    pub next: Option<NodeId>,
    /// Where `next` is (the layout's position of it, kept with the robot so
    /// that a decision does not look it up every step); stale when `next`
    /// is None.
    pub next_pos: DVec2,
    /// The last waypoint reached.
    pub last: NodeId,
    /// End of a collision penalty, s.
    pub blocked_until: f64,
    /// Earliest time the allocator tries an idle robot again, s.
    pub retry_at: f64,
    pub mode: Mode,
    /// Consecutive decisions whose move was refused.
    pub stuck: u32,
    pub cycle: Option<OpenCycle>,
    /// Where the robot or bucket that set off the current avoidance was, u.
    pub conflict_point: DVec2,
    /// The robot that set off the current avoidance, if one did.
    pub blocker: Option<RobotId>,
    /// What the robot's last conflict scan saw around it (the simulation's
    /// step pipeline keeps it). It only saves work: it never changes what
    /// happens.
    pub seen: Seen,
}

/// What a robot's conflict scan at time `at` saw: no other robot nearer
/// than `robot`, no stored bucket nearer than `bucket` (0 when the scan
/// did not look at buckets, or a bucket was set down near the robot
/// since), each capped at the scan's radius. As robots move at most
/// `v_max` and stored buckets only appear where one is set down, these
/// bound the distances at later steps too (`sim::decide::Horizon`).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Seen {
    /// Time of the scan, s.
    pub at: f64,
    /// Distance to the nearest other robot then, u.
    pub robot: f64,
    /// Distance to the nearest stored bucket then, u.
    pub bucket: f64,
}

impl Robot {
    pub fn new(id: RobotId, pos: DVec2, node: NodeId) -> Self {
        Robot {
            id,
            pos,
            heading: DVec2::Y,
            speed: 0.0,
            vel: DVec2::ZERO,
            target_vel: DVec2::ZERO,
            plan: Plan::Now,
            frustration: 0.0,
            carrying: None,
            duty: Duty::Deliver,
            task: Task::Idle,
            next: None,
            next_pos: pos,
            last: node,
            blocked_until: 0.0,
            retry_at: 0.0,
            mode: Mode::Program,
            stuck: 0,
            cycle: None,
            conflict_point: pos,
            blocker: None,
            seen: Seen::default(),
        }
    }

    /// Is the robot in avoidance mode?
    pub fn avoiding(&self) -> bool {
        matches!(self.mode, Mode::Avoidance(_))
    }

    /// Where the robot is within its task.
    pub fn stage(&self) -> Stage {
        self.task.stage()
    }

    /// Is a service item (letter or bundle) in progress?
    pub fn in_service(&self) -> bool {
        matches!(
            self.task,
            Task::Deliver {
                stage: ServiceStage::Serving {
                    item_until: Some(_),
                    ..
                },
                ..
            } | Task::Refill {
                stage: ServiceStage::Serving {
                    item_until: Some(_),
                    ..
                },
                ..
            }
        )
    }
}
