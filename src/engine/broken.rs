//! The engines' own errors: what an invariant check after a step reports
//! (which invariant broke, with the robots, places and counts involved; a
//! bug's report, not bad input: the step panics with it,
//! `Core::assert_invariants`), and why the threads asked for cannot be had.

use glam::DVec2;

/// A broken invariant of either world.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Broken {
    /// A robot's position, velocity, speed or heading is NaN or infinite.
    #[error("robot {robot} has a non-finite state: {state}")]
    NonFinite { robot: usize, state: String },
    /// A robot's disc reaches past the edge of the map or table.
    #[error("robot {robot} at {pos:?} is outside the map")]
    Outside { robot: usize, pos: DVec2 },
    /// Two robots' discs overlap.
    #[error("robots {a} and {b} overlap: centres {distance:.4} u apart, radius {radius}")]
    Overlap {
        a: usize,
        b: usize,
        distance: f64,
        radius: f64,
    },
    /// A robot overlaps a wall or a station (the arena).
    #[error("robot {robot} at {pos:?} overlaps a wall or station")]
    OnStatic { robot: usize, pos: DVec2 },
    /// A copy of a robot's position (the step's mirror) disagrees with it.
    #[error("robot {robot}'s position {pos:?} disagrees with the step's copy {copy:?}")]
    StaleCopy {
        robot: usize,
        pos: DVec2,
        copy: DVec2,
    },
    /// A robot's copy of its next waypoint's position is not the layout's.
    #[error(
        "robot {robot} keeps {kept:?} as the position of waypoint {waypoint}, which is at {at:?}"
    )]
    WaypointCopy {
        robot: usize,
        kept: DVec2,
        waypoint: usize,
        at: DVec2,
    },
    /// A waypoint's load is not the number of robots on or heading to it.
    #[error("node {node} has a load of {kept} but {counted} robots are on or heading to it")]
    NodeLoad {
        node: usize,
        kept: u32,
        counted: u32,
    },
    /// Letters created differ from those in buckets, at stations, ordered
    /// and placed.
    #[error(
        "letters not conserved: {in_buckets} in buckets + {at_stations} at stations + {ordered} ordered + {placed} placed = {}, but {created} were created",
        in_buckets + at_stations + ordered + placed
    )]
    Letters {
        in_buckets: u64,
        at_stations: u64,
        ordered: u64,
        placed: u64,
        created: u64,
    },
    /// Items taken differ from those delivered and carried (the arena).
    #[error("items not conserved: {taken} taken, {delivered} delivered, {carried} carried")]
    Items {
        taken: u64,
        delivered: u64,
        carried: u64,
    },
    /// A bucket holds more letters than its capacity.
    #[error("bucket {bucket} holds {count} letters, over its capacity {capacity}")]
    OverCapacity {
        bucket: usize,
        count: u32,
        capacity: u32,
    },
    /// A stored bucket's spot names another bucket, or none.
    #[error("bucket {bucket} is stored on spot {spot}, but the spot's index names {named:?}")]
    SpotIndex {
        bucket: usize,
        spot: usize,
        named: Option<usize>,
    },
    /// A stored bucket is missing from the stored-bucket index where it is.
    #[error("stored bucket {bucket} at {pos:?} is not in the stored-bucket index there")]
    NotIndexed { bucket: usize, pos: DVec2 },
    /// The stored-bucket index holds another number of buckets than are
    /// stored.
    #[error("the stored-bucket index holds {indexed} buckets, but {stored} are stored")]
    IndexCount { indexed: usize, stored: usize },
    /// A robot moved farther in a step than its top speed allows.
    #[error(
        "robot {robot} moved {moved} u in the step at t = {t:.4} s, more than the {reach} u its {dt} s allow"
    )]
    TooFar {
        robot: usize,
        moved: f64,
        t: f64,
        reach: f64,
        dt: f64,
    },
    /// A conflict-scan horizon covers a step in which something came
    /// within the distance it vouched for.
    #[error(
        "robot {robot}'s conflict scan at t = {scanned:.4} s vouches for {needed:.4} u around it at the step at t = {t:.4} s, but a {what} is {distance:.4} u from it"
    )]
    Horizon {
        robot: usize,
        scanned: f64,
        t: f64,
        what: &'static str,
        distance: f64,
        needed: f64,
    },
}

/// Why the decide phase cannot have the threads asked for.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ThreadsError {
    /// Zero threads.
    #[error("the number of threads must be at least 1")]
    None,
    /// The thread pool could not be started.
    #[error("cannot start {threads} threads: {reason}")]
    Pool { threads: usize, reason: String },
}
