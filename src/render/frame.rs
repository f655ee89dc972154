//! What the pictures draw: the fixed [`Scene`] (map, lanes, storage spots,
//! stations) and a [`Frame`] of the moving state, both read from a
//! [`Simulation`] without changing it.

use crate::engine::Engine;
use crate::sim::Simulation;
use crate::world::{Mode, NodeKind, Place, Stage, StationKind, Task, TaskKind};
use glam::DVec2;

/// A lane of the waypoint graph.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lane {
    /// Waypoint indices of the two ends.
    pub a: u32,
    pub b: u32,
    pub from: DVec2,
    pub to: DVec2,
    /// Travel is allowed only from `from` to `to`.
    pub one_way: bool,
}

/// What a waypoint is, for drawing. [`Waypoint::code`] is its form in the
/// replay page's `nodes.kind` column, which `viewer.html` reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Waypoint {
    /// A waypoint of the travel rows, columns and aisles.
    Travel,
    /// A storage spot, drawn as a square outline.
    Storage,
    /// A waypoint of a station's queue.
    Queue,
}

impl Waypoint {
    /// The viewer's code: 0 travel, 1 storage spot, 2 station queue.
    pub fn code(self) -> u8 {
        match self {
            Waypoint::Travel => 0,
            Waypoint::Storage => 1,
            Waypoint::Queue => 2,
        }
    }
}

impl From<NodeKind> for Waypoint {
    fn from(k: NodeKind) -> Waypoint {
        match k {
            NodeKind::Travel => Waypoint::Travel,
            NodeKind::Storage => Waypoint::Storage,
            NodeKind::Queue(..) => Waypoint::Queue,
        }
    }
}

/// A station's fixed site.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Site {
    pub kind: StationKind,
    pub pos: DVec2,
    /// Queue waypoints: approach, service, exit.
    pub queue: [DVec2; 3],
}

/// The fixed part of the picture.
#[derive(Debug, Clone)]
pub struct Scene {
    /// Scenario name and seed, for titles.
    pub name: String,
    pub seed: u64,
    pub duration: f64,
    /// Map size, u.
    pub width: f64,
    pub length: f64,
    pub robot_radius: f64,
    pub bucket_radius: f64,
    pub station_radius: f64,
    pub bucket_capacity: u32,
    /// Waypoints: position and what the waypoint is.
    pub nodes: Vec<(DVec2, Waypoint)>,
    /// Each lane once; a two-way lane is listed once with `one_way` false.
    pub lanes: Vec<Lane>,
    pub sites: Vec<Site>,
    /// The action set, by its scenario strings.
    pub actions: Vec<String>,
    pub n_robots: usize,
    pub n_buckets: usize,
}

impl Scene {
    /// Reads the fixed part of a run.
    pub fn of(sim: &Simulation) -> Scene {
        let l = &sim.world().layout;
        let w = sim.table();
        let nodes = (0..l.n_nodes())
            .map(|i| (l.pos[i], Waypoint::from(l.kind[i])))
            .collect();
        let mut lanes = Vec::new();
        for a in 0..l.n_nodes() {
            for (b, _) in l.out_edges(crate::world::NodeId(a as u32)) {
                let b = b.idx();
                let back = l
                    .out_edges(crate::world::NodeId(b as u32))
                    .any(|(c, _)| c.idx() == a);
                if back && b < a {
                    continue; // the two-way lane is listed from its lower end
                }
                lanes.push(Lane {
                    a: a as u32,
                    b: b as u32,
                    from: l.pos[a],
                    to: l.pos[b],
                    one_way: !back,
                });
            }
        }
        let sites = l
            .stations
            .iter()
            .map(|s| Site {
                kind: s.kind,
                pos: s.pos,
                queue: [
                    l.pos[s.approach.idx()],
                    l.pos[s.service.idx()],
                    l.pos[s.exit.idx()],
                ],
            })
            .collect();
        Scene {
            name: sim.core().scenario().name().to_string(),
            seed: sim.core().scenario().seed(),
            duration: sim.core().scenario().duration(),
            width: l.size.width,
            length: l.size.length,
            robot_radius: w.robot_radius,
            bucket_radius: w.bucket_radius,
            station_radius: w.station_radius,
            bucket_capacity: w.bucket_capacity,
            nodes,
            lanes,
            sites,
            actions: sim.core().methods().iter().map(|m| m.to_string()).collect(),
            n_robots: sim.world().robots.len(),
            n_buckets: sim.world().buckets.len(),
        }
    }
}

/// How a robot is drawn: its colour.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Look {
    Program,
    Avoidance,
    /// Blocked after a physical collision (whatever its mode).
    Blocked,
}

/// One robot in a frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobotView {
    pub pos: DVec2,
    pub heading: DVec2,
    pub look: Look,
    /// The action being run, while in avoidance.
    pub action: Option<u16>,
    pub carrying: bool,
    pub task: Option<TaskKind>,
    pub stage: Stage,
}

/// One bucket in a frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BucketView {
    pub pos: DVec2,
    pub count: u32,
    /// Stored on a waypoint, or carried by a robot.
    pub place: Place,
}

/// One station in a frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StationView {
    /// Serving a robot, or busy completing a word.
    pub busy: bool,
    /// Robots queued at it: at the approach, driving to or at the service point.
    pub queue: u32,
    /// Robots whose current task ends at it.
    pub assigned: u32,
    /// Word stations: letters still missing from the open words; letter
    /// stations: bundles waiting to go into buckets.
    pub items: u32,
}

/// The moving state at one time.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// Simulated time, s.
    pub t: f64,
    /// Letters placed so far (all time).
    pub letters_placed: u64,
    pub robots: Vec<RobotView>,
    pub buckets: Vec<BucketView>,
    pub stations: Vec<StationView>,
}

/// The station a task ends at.
pub fn task_station(task: &Task) -> Option<usize> {
    match task {
        Task::Deliver { station, .. } | Task::Refill { station, .. } => Some(station.idx()),
        _ => None,
    }
}

impl Frame {
    /// Reads the current state of a run.
    pub fn capture(sim: &Simulation) -> Frame {
        let t = sim.core().t();
        let w = sim.world();
        let robots = w
            .robots
            .iter()
            .map(|r| {
                let action = match &r.mode {
                    Mode::Avoidance(a) => Some(a.action),
                    Mode::Program => None,
                };
                let look = if t < r.blocked_until {
                    Look::Blocked
                } else if action.is_some() {
                    Look::Avoidance
                } else {
                    Look::Program
                };
                RobotView {
                    pos: r.pos,
                    heading: r.heading,
                    look,
                    action,
                    carrying: r.carrying.is_some(),
                    task: r.task.kind(),
                    stage: r.stage(),
                }
            })
            .collect();
        let buckets = w
            .buckets
            .iter()
            .map(|b| BucketView {
                pos: b.pos,
                count: b.count,
                place: b.place,
            })
            .collect();
        let mut stations: Vec<StationView> = w
            .stations
            .iter()
            .map(|s| {
                let serving = s
                    .service_holder
                    .is_some_and(|r| w.robots[r.idx()].in_service());
                let items = match s.kind {
                    StationKind::Word => s.words.iter().map(|wd| wd.remaining).sum(),
                    StationKind::Letter => s.bundles.len() as u32,
                };
                StationView {
                    busy: serving || t < s.busy_until,
                    queue: 0,
                    assigned: s.assigned,
                    items,
                }
            })
            .collect();
        for r in &w.robots {
            let Some(s) = task_station(&r.task) else {
                continue;
            };
            let Some(site) = w.layout.stations.get(s) else {
                continue;
            };
            let in_queue = |n: Option<crate::world::NodeId>| {
                n.is_some_and(|n| [site.approach, site.service, site.exit].contains(&n))
            };
            let queued = r.stage() == Stage::Serving
                || (r.stage() == Stage::ToStation && (in_queue(Some(r.last)) || in_queue(r.next)));
            if queued && let Some(v) = stations.get_mut(s) {
                v.queue += 1;
            }
        }
        Frame {
            t,
            letters_placed: w.letters_placed,
            robots,
            buckets,
            stations,
        }
    }
}

/// A short name of a stage, for the viewer and titles.
pub fn stage_name(s: Stage) -> &'static str {
    match s {
        Stage::Idle => "idle",
        Stage::ToBucket => "to bucket",
        Stage::Handling => "handling bucket",
        Stage::ToStation => "to station",
        Stage::Serving => "being served",
        Stage::ToSpot => "to storage spot",
        Stage::Parked => "parked",
    }
}

/// All stages, in the order of their codes in the replay data.
pub const STAGES: [Stage; 7] = [
    Stage::Idle,
    Stage::ToBucket,
    Stage::Handling,
    Stage::ToStation,
    Stage::Serving,
    Stage::ToSpot,
    Stage::Parked,
];

/// The code of a stage in the replay data.
pub fn stage_code(s: Stage) -> u8 {
    STAGES.iter().position(|&x| x == s).unwrap_or(0) as u8
}
