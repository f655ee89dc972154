//! Phase 3 (decide) for one robot: waypoint driving, conflict detection, the
//! avoidance methods and the cycle timeline.
//!
//! A decision reads only the state at the start of the step (the snapshot,
//! the node loads, the stored buckets) and changes only its own robot,
//! learner and RNG streams; what it asks of shared state (events, the
//! service point it reached, its waypoints' share of the node loads) goes
//! into its [`Intent`], which the step applies in robot-id order. So
//! decisions can run in any order, or in parallel, with the same result.
use crate::avoidance::conflict::{Cause, Clearance, ConflictParams, Neighbourhood};
use crate::avoidance::{Active, Command, Method, Sense, UNIT_MIN, unit_or};
use crate::events::{Cycle, Event};
use crate::learning::Learner;
use crate::motion::{
    Kinematics, MoveCheck, clear_of_walls, clear_of_walls_and_buckets, drive_speed, near_radius,
    steer,
};
use crate::planning::Planner;
use crate::world::robot::OpenCycle;
use crate::world::{
    BucketId, Layout, Mode, NodeId, ParkStage, Robot, RobotId, ServiceStage, StationId, StoreStage,
    Task,
};
use glam::DVec2;
use rand_chacha::ChaCha8Rng;

/// Speed below which a robot counts as stopped, u/s.
const STOPPED: f64 = 1e-6;

/// Parameters of the step, derived from the scenario once.
#[derive(Debug, Clone, Copy)]
pub(super) struct StepParams {
    pub kin: Kinematics,
    pub conflict: ConflictParams,
    /// Distance within which a waypoint is reached (a third of the
    /// scenario's tolerance), u.
    pub tol: f64,
    /// Robot radius, u.
    pub robot_radius: f64,
    /// Map size, u.
    pub width: f64,
    pub length: f64,
    /// Time to pick up or set down a bucket, s.
    pub pickup_time: f64,
    pub horizon: Horizon,
}

/// How far ahead a conflict scan vouches for a robot's surroundings
/// (`Robot::clear_until`), so that the steps after it can skip the scan.
///
/// Every robot moves at most `reach` a step. If a scan at step s finds no
/// other robot within D of a robot, then at step s + m none is within
/// D − 2·m·reach (both may close in); a stored bucket found no nearer than
/// B stays at least B − m·reach away, as buckets only move when carried
/// (a bucket set down later resets the horizons around it, see
/// [`Horizon::reset_radius`]). While both bounds exceed the evade distance,
/// the scan would find no conflict, so it is skipped. The same bounds
/// stand for the move check's list of robots it could touch (when its
/// radius is within the evade distance) and for its stored-bucket half
/// (when the evade distance less one step's reach is at least two bucket
/// radii); otherwise those are done in full.
#[derive(Debug, Clone, Copy)]
pub(super) struct Horizon {
    /// Radius of the conflict scan, u (at least the evade distance).
    pub scan: f64,
    /// Most a robot moves in one step, with a margin for rounding, u.
    pub reach: f64,
    /// Longest horizon, in steps from the scan's (included); 0 turns
    /// horizons off.
    pub max_steps: u64,
    /// A horizon also stands for the move check's list of nearby robots.
    pub covers_near: bool,
    /// A horizon that vouches for stored buckets also stands for the move
    /// check's stored-bucket half.
    pub covers_buckets: bool,
}

impl Horizon {
    /// The horizon for robots of radius `robot_radius` moving at most
    /// `reach` a step, among buckets of radius `bucket_radius`, with the
    /// scan radius `scan` (raised to the evade distance, and to what the
    /// longest horizon needs at most).
    pub fn new(scan: f64, evade: f64, reach: f64, robot_radius: f64, bucket_radius: f64) -> Self {
        let margin = reach * (1.0 + 1e-6) + 1e-12;
        let max_steps = MAX_HORIZON;
        Horizon {
            scan: scan.min(evade + 2.0 * margin * max_steps as f64).max(evade),
            reach: margin,
            max_steps,
            covers_near: near_radius(robot_radius, reach) <= evade,
            covers_buckets: evade - margin >= 2.0 * bucket_radius * (1.0 + 1e-9),
        }
    }

    /// Steps, from the scan's (included), during which `seen` keeps every
    /// robot and stored bucket beyond `evade`; 0 when the scan's own step is
    /// not covered.
    pub fn steps(&self, seen: Clearance, evade: f64) -> u64 {
        let slack = |d: f64| (d.min(self.scan) - evade) * (1.0 - 1e-9);
        let robots = slack(seen.robot);
        let buckets = seen.bucket.map_or(f64::INFINITY, slack);
        let none = robots.is_nan() || buckets.is_nan() || robots <= 0.0 || buckets <= 0.0;
        if none || self.max_steps == 0 {
            return 0;
        }
        // Both are positive here, so the cast's truncation is the floor.
        let more = (robots / (2.0 * self.reach)).min(buckets / self.reach);
        1 + (more as u64).min(self.max_steps - 1)
    }

    /// A bucket set down at some spot: the robots within this distance of
    /// it (at the start of the step it appears in) lose their horizons. A
    /// robot farther away stays beyond the evade distance for `max_steps`.
    pub fn reset_radius(&self, evade: f64) -> f64 {
        evade + self.reach * self.max_steps as f64
    }
}

/// The longest horizon a conflict scan gives, steps.
const MAX_HORIZON: u64 = 16;

/// What every decision of a step reads; fixed while decisions run.
pub(super) struct Ctx<'a> {
    /// Simulated time at the start of the step, s.
    pub t: f64,
    /// The step's number (steps taken before it).
    pub step: u64,
    pub p: &'a StepParams,
    pub layout: &'a Layout,
    /// Bucket stored on each storage node.
    pub stored_at: &'a [Option<BucketId>],
    pub near: Neighbourhood<'a>,
    /// The snapshot half of the move check.
    pub check: MoveCheck<'a>,
    pub methods: &'a [Method],
}

/// Scratch space of a decision: the planner's arrays and the sensed lists.
/// Nothing in it outlives a decision's use of it, so which workspace (which
/// thread's) a decision uses cannot reach results.
#[derive(Debug, Clone)]
pub(super) struct Workspace {
    pub planner: Planner,
    pub robots: Vec<DVec2>,
    pub buckets: Vec<DVec2>,
}

/// What a decision asks of shared state.
#[derive(Debug, Clone, Default)]
pub(super) struct Intent {
    pub events: Vec<Event>,
    /// The station whose service point the robot reached and now holds.
    pub holds: Option<StationId>,
    /// The robot's last and next waypoints at the start of the step (its
    /// entries in the node loads until the intent is applied); None once
    /// the decision left them as they were.
    pub before: Option<(NodeId, Option<NodeId>)>,
    /// Where the robot's velocity takes it this step (None: it stands
    /// still), and whether the walls and stored buckets let it get there.
    pub step: Option<(DVec2, bool)>,
    /// The robots that move could touch (`MoveCheck::list_near`), checked
    /// at their current positions in the move phase.
    pub near: Vec<u32>,
}

/// One robot's own state, which its decision changes.
pub(super) struct Agent<'a> {
    pub i: usize,
    pub robot: &'a mut Robot,
    pub learner: &'a mut Learner,
    pub rng_method: &'a mut ChaCha8Rng,
    pub rng_learner: &'a mut ChaCha8Rng,
}

/// A decision in progress: the context, the robot and where its effects go.
pub(super) struct Decision<'c, 'a> {
    pub c: &'c Ctx<'c>,
    pub a: Agent<'a>,
    /// Node loads at the start of the step.
    pub loads: &'a [u16],
    pub ws: &'a mut Workspace,
    pub out: &'a mut Intent,
    /// `out.near` was filled this step (by the conflict scan).
    pub listed: bool,
}

impl Decision<'_, '_> {
    /// Decides the robot's velocity for this step.
    ///
    /// Conflicts are tested only in program mode: a running method is not
    /// re-triggered by the cone (only a physical collision cuts it short, in
    /// the move phase), and a robot whose method ended this decision looks
    /// for conflicts from its next decision on.
    pub fn run(&mut self) {
        match self.a.robot.mode {
            Mode::Avoidance(mut active) => match self.method_step(&mut active) {
                Command::Done => {
                    self.end_avoidance();
                    self.navigate();
                }
                cmd => {
                    self.a.robot.mode = Mode::Avoidance(active);
                    self.apply_command(cmd);
                }
            },
            Mode::Program => {
                let before = (self.a.robot.vel, self.a.robot.speed);
                let moving = self.navigate();
                if moving && let Some(cause) = self.detect() {
                    // The method steers from this step's starting velocity:
                    // one change of at most a_max·dt per step.
                    let r = &mut *self.a.robot;
                    (r.vel, r.speed) = before;
                    self.start_avoidance(cause);
                }
            }
        }
    }

    /// Conflict detection against the snapshot (docs/model.md).
    /// The same scan lists the robots the move could touch, when the
    /// evade distance covers that radius. A robot whose horizon covers the
    /// step skips the scan: it would find nothing ([`Horizon`]).
    fn detect(&mut self) -> Option<Cause> {
        let (c, step) = (self.c, self.c.step);
        let r = &*self.a.robot;
        let p = &c.p.conflict;
        if r.stuck > p.stuck_decisions {
            return Some(Cause::Stuck);
        }
        let loaded = r.carrying.is_some();
        if r.clear_until > step && (!loaded || r.clear_of_buckets) {
            return None;
        }
        let radius = c.check.near_radius();
        self.listed = radius <= p.evade_distance;
        let near = self.listed.then_some((&mut self.out.near, radius));
        let h = &c.p.horizon;
        let (cause, seen) = c
            .near
            .find_conflict(self.a.i, r.heading, loaded, p, h.scan, near);
        let r = &mut *self.a.robot;
        let steps = if cause.is_none() {
            h.steps(seen, p.evade_distance)
        } else {
            0
        };
        r.clear_until = if steps > 0 { step + steps } else { 0 };
        r.clear_of_buckets = loaded;
        cause
    }

    /// A conflict: close the cycle, choose an action, start its method.
    fn start_avoidance(&mut self, cause: Cause) {
        let (i, t) = (self.a.i, self.c.t);
        close_cycle(self.a.robot, self.a.learner, t, &mut self.out.events);
        let action = self.a.learner.choose(self.a.rng_learner);
        let conflict = &self.c.p.conflict;
        let pos = self.c.near.robot_pos[i];
        let r = &mut *self.a.robot;
        r.stuck = 0;
        r.frustration = 0.0;
        let (point, blocker) = match cause {
            Cause::Robot(j) => (self.c.near.robot_pos[j as usize], Some(RobotId(j))),
            Cause::Bucket(p) => (p, None),
            Cause::Stuck => (pos + r.heading * conflict.evade_distance, None),
        };
        r.conflict_point = point;
        r.blocker = blocker;
        self.out.events.push(Event::Conflict {
            robot: RobotId(i as u32),
            t,
        });
        let method = self.c.methods[action as usize];
        let (active, cmd) = {
            let sense = sense(self.c, i, self.a.robot, self.ws, true);
            let mut active = method.start(action, &sense, self.a.rng_method);
            let cmd = method.step(&mut active, &sense, self.a.rng_method);
            (active, cmd)
        };
        // n_a: the other robots within the vicinity radius, which the sense
        // above gathered (`Neighbourhood::count_within` would count the same).
        let n_a = self.ws.robots.len() as u32;
        debug_assert_eq!(n_a, self.c.near.count_within(i, conflict.vicinity_radius));
        self.a.robot.cycle = Some(OpenCycle {
            start: t,
            action,
            n_a,
            avoid_end: None,
        });
        self.a.robot.mode = Mode::Avoidance(active);
        if cmd == Command::Done {
            self.end_avoidance();
        } else {
            self.apply_command(cmd);
        }
    }

    /// The method ended: back to the program; the cycle's A ends now.
    fn end_avoidance(&mut self) {
        let r = &mut *self.a.robot;
        r.mode = Mode::Program;
        if let Some(c) = &mut r.cycle {
            c.avoid_end = Some(self.c.t);
        }
        let n = rejoin_node(self.c.layout, self.c.stored_at, self.a.robot);
        let r = &mut *self.a.robot;
        r.next = None;
        r.last = n;
    }

    /// One decision of the running method.
    fn method_step(&mut self, active: &mut Active) -> Command {
        let method = self.c.methods[active.action as usize];
        let around = method.step_senses(active, self.c.t);
        let sense = sense(self.c, self.a.i, self.a.robot, self.ws, around);
        method.step(active, &sense, self.a.rng_method)
    }

    /// Applies a method's command within the momentum cap.
    fn apply_command(&mut self, cmd: Command) {
        let kin = self.c.p.kin;
        let dv = kin.a_max * kin.dt;
        let r = &mut *self.a.robot;
        let desired = match cmd {
            Command::Move(dir) => {
                r.heading = dir;
                dir * kin.v_max
            }
            Command::Steer(v) => {
                r.heading = unit_or(v, r.heading);
                r.heading * v.length().min(kin.v_max)
            }
            Command::Stop | Command::Done => DVec2::ZERO,
        };
        r.vel = steer(r.vel, desired, dv);
        r.speed = r.vel.length();
    }

    /// Brakes toward standstill (within the momentum cap).
    fn brake(&mut self) {
        let kin = self.c.p.kin;
        let r = &mut *self.a.robot;
        r.vel = steer(r.vel, DVec2::ZERO, kin.a_max * kin.dt);
        r.speed = r.vel.length();
    }

    /// Program mode: drive toward the next waypoint, replanning at each one.
    /// Returns whether the robot moves this step.
    fn navigate(&mut self) -> bool {
        let (c, kin) = (self.c, self.c.p.kin);
        let tol = c.p.tol;
        let stopped = kin.a_max * kin.dt + STOPPED;
        // The goal is looked up only where it is used (planning, and on
        // reaching a waypoint): at a station it is a station record, which in
        // a big world is seldom in cache.
        let task = &self.a.robot.task;
        debug_assert_eq!(task.driving(), task.goal(c.layout).is_some());
        if !task.driving() {
            self.brake();
            return false;
        }
        // Most decisions drive on toward a waypoint not yet reached.
        let r = &*self.a.robot;
        if r.next.is_some() {
            let d = r.pos.distance(r.next_pos);
            if !(d <= tol && r.speed <= stopped) {
                return self.drive(d);
            }
        }
        let goal = |r: &Robot| r.task.goal(c.layout).expect("a driving task has a goal");
        for _ in 0..3 {
            let r = &*self.a.robot;
            let next = match r.next {
                Some(n) => n,
                None => {
                    let last = r.last;
                    let at_last = r.pos.distance(c.layout.pos[last.idx()]) <= tol;
                    let hop = if !at_last {
                        Some(last)
                    } else {
                        self.plan(last, goal(r))
                    };
                    match hop {
                        Some(n) => {
                            self.a.robot.next = Some(n);
                            self.a.robot.next_pos = c.layout.pos[n.idx()];
                            n
                        }
                        None if at_last && last == goal(self.a.robot) => {
                            self.arrive();
                            return false;
                        }
                        None => {
                            self.brake();
                            return false;
                        }
                    }
                }
            };
            let r = &*self.a.robot;
            let target = r.next_pos;
            let d = r.pos.distance(target);
            if d <= tol && r.speed <= stopped {
                // Arrived at the waypoint: replan from it.
                let r = &mut *self.a.robot;
                r.last = next;
                r.next = None;
                r.frustration = 0.0;
                r.speed = 0.0;
                r.vel = DVec2::ZERO;
                if next == goal(r) {
                    self.arrive();
                    return false;
                }
                continue;
            }
            return self.drive(d);
        }
        false
    }

    /// Drives toward the next waypoint, `d` u away: the desired heading
    /// points at it at once; the velocity vector follows within the
    /// momentum cap, and never carries the robot past it within a step.
    /// Returns whether the robot moves this step. (`d` is the length of
    /// `next_pos − pos`, and `speed` that of `vel`, bit for bit, so neither
    /// is computed again.)
    #[inline]
    fn drive(&mut self, d: f64) -> bool {
        let kin = self.c.p.kin;
        let r = &mut *self.a.robot;
        debug_assert_eq!(d.to_bits(), r.pos.distance(r.next_pos).to_bits());
        debug_assert_eq!(r.speed.to_bits(), r.vel.length().to_bits());
        if d > UNIT_MIN {
            r.heading = (r.next_pos - r.pos) / d;
        }
        let speed = drive_speed(r.speed, d, &mut r.frustration, &kin);
        r.vel = steer(r.vel, r.heading * speed, kin.a_max * kin.dt);
        let v = r.vel.length();
        r.speed = if v * kin.dt > d {
            r.vel *= d / (v * kin.dt);
            r.vel.length()
        } else {
            v
        };
        r.speed > 0.0
    }

    /// The next waypoint from `from` toward `goal` (None when there or
    /// unreachable), on the node loads of the step's start without the
    /// robot's own entries there.
    fn plan(&mut self, from: NodeId, goal: NodeId) -> Option<NodeId> {
        let r = &*self.a.robot;
        let (last, next) = self.out.before.unwrap_or((r.last, r.next));
        let own = [last, next.unwrap_or(last)];
        let loaded = r.carrying.is_some();
        let (layout, load) = (self.c.layout, self.loads);
        let planner = &mut self.ws.planner;
        planner
            .next_hop(layout, from, goal, loaded, load, own)
            .or_else(|| {
                if loaded {
                    planner.next_hop(layout, from, goal, false, load, own)
                } else {
                    None
                }
            })
            .map(|(n, _)| n)
    }

    /// The robot reached the goal of its current leg.
    fn arrive(&mut self) {
        let (t, pickup) = (self.c.t, self.c.p.pickup_time);
        let r = &mut *self.a.robot;
        match &mut r.task {
            Task::Deliver { station, stage, .. } | Task::Refill { station, stage, .. } => {
                match *stage {
                    ServiceStage::ToBucket { spot } => {
                        *stage = ServiceStage::PickingUp {
                            spot,
                            until: t + pickup,
                        };
                    }
                    ServiceStage::ToStation => {
                        // At the service point: no one else can be there
                        // (robots cannot overlap), so the robot is served in
                        // arrival order.
                        *stage = ServiceStage::Serving {
                            served: 0,
                            item_until: None,
                        };
                        self.out.holds = Some(*station);
                    }
                    _ => {}
                }
            }
            Task::Store { stage, .. } => {
                *stage = StoreStage::SettingDown { until: t + pickup };
            }
            Task::Park { stage, .. } => {
                *stage = ParkStage::Parked;
                r.retry_at = t + 1.0;
            }
            Task::Idle => {}
        }
    }
}

/// Closes the robot's open cycle at time `t` (a new conflict, or a
/// collision during avoidance): the learner observes it and a `CycleEnd`
/// event carries it to the metrics.
pub(super) fn close_cycle(r: &mut Robot, learner: &mut Learner, t: f64, events: &mut Vec<Event>) {
    if let Some(c) = r.cycle.take() {
        events.push(Event::CycleEnd(Cycle::close(c, r.id, t, learner)));
    }
}

/// After avoidance a robot does not drive straight back to the waypoint
/// it was heading for: it takes the waypoint geometrically nearest to
/// where it is now (ignoring edge directions), occupied or not, as the
/// original does, and replans from there. A loaded robot passes over
/// storage spots a bucket is stored on (it may not enter them). Returns
/// the waypoint; the caller makes it the robot's last one, with no next.
pub(super) fn rejoin_node(layout: &Layout, stored_at: &[Option<BucketId>], r: &Robot) -> NodeId {
    let loaded = r.carrying.is_some();
    layout
        .nearest_node_where(r.pos, |n| !(loaded && stored_at[n.idx()].is_some()))
        .expect("every point of the map has waypoints near it")
}

/// A robot's decision for the step: its intent records where it stood, a
/// blocked robot stays put, any other decides; a robot that will move gets
/// the snapshot half of its move check (`motion::collision`) in its intent.
pub(super) fn decide_one(
    c: &Ctx<'_>,
    loads: &[u16],
    a: Agent<'_>,
    ws: &mut Workspace,
    out: &mut Intent,
) {
    out.step = None;
    if c.t < a.robot.blocked_until {
        out.before = None;
        a.robot.vel = DVec2::ZERO;
        a.robot.speed = 0.0;
        return;
    }
    let before = (a.robot.last, a.robot.next);
    out.before = Some(before);
    let i = a.i;
    let mut d = Decision {
        c,
        a,
        loads,
        ws,
        out,
        listed: false,
    };
    d.run();
    let (r, listed) = (&*d.a.robot, d.listed);
    // Waypoints unchanged: nothing for the apply phase to move.
    if (r.last, r.next) == before {
        d.out.before = None;
    }
    if r.vel != DVec2::ZERO {
        let to = r.pos + r.vel * c.p.kin.dt;
        let loaded = r.carrying.is_some();
        let h = &c.p.horizon;
        let clear_here = r.clear_until > c.step;
        if !listed {
            if clear_here && h.covers_near {
                d.out.near.clear();
            } else {
                c.check.list_near(i, &mut d.out.near);
            }
        }
        let clear = if clear_here && r.clear_of_buckets && h.covers_buckets {
            clear_of_walls(to, loaded, &c.check)
        } else {
            clear_of_walls_and_buckets(to, loaded, &c.check)
        };
        d.out.step = Some((to, clear));
    }
}

/// What robot `i`'s method sees: its neighbourhood from the snapshot
/// (gathered into the workspace's lists), and whether another robot stands
/// on its next waypoint; without `around` (a step that reads neither, see
/// `Method::step_senses`) the lists are empty and the waypoint free.
fn sense<'w>(c: &Ctx<'_>, i: usize, r: &Robot, ws: &'w mut Workspace, around: bool) -> Sense<'w> {
    let p = c.p;
    let target = r.next.map(|_| r.next_pos);
    let occupied = if around {
        c.near.collect_near(
            i,
            p.conflict.vicinity_radius,
            r.carrying.is_some(),
            &mut ws.robots,
            &mut ws.buckets,
        );
        target.is_some_and(|q| c.near.occupied(i, q, 2.0 * p.robot_radius))
    } else {
        ws.robots.clear();
        ws.buckets.clear();
        false
    };
    Sense {
        t: c.t,
        pos: c.near.robot_pos[i],
        heading: r.heading,
        speed: r.speed,
        dt: p.kin.dt,
        loaded: r.carrying.is_some(),
        conflict: r.conflict_point,
        blocker: r.blocker.map(|b| c.near.robot_pos[b.idx()]),
        robots: &ws.robots,
        buckets: &ws.buckets,
        width: p.width,
        length: p.length,
        sense_radius: p.conflict.vicinity_radius,
        target,
        target_occupied: occupied,
        evade_distance: p.conflict.evade_distance,
        cone_cos: p.conflict.cone_cos,
        robot_radius: p.robot_radius,
        v_max: p.kin.v_max,
        a_max: p.kin.a_max,
    }
}
