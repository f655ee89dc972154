//! Phase 3 (decide) for one robot: waypoint driving, conflict detection, the
//! avoidance methods and the cycle timeline.
//!
//! A decision reads only the state at the start of the step (the snapshot,
//! the node loads, the stored buckets) and changes only its own robot,
//! learner and RNG streams; what it asks of shared state (events, the
//! service point it reached, its waypoints' share of the node loads) goes
//! into its [`Intent`], which the step applies in robot-id order. So
//! decisions can run in any order, or in parallel, with the same result.
use crate::avoidance::conflict::{Cause, ConflictParams, Neighbourhood};
use crate::avoidance::{
    Active, Around, CollisionRule, Command, Gather, Method, Phase, Sense, SenseFrame, UNIT_MIN,
    unit_or,
};
use crate::engine::{Occasion, close_cycle, open_cycle};
use crate::events::{Cycle, Event};
use crate::learning::Learner;
use crate::motion::{Kinematics, MoveCheck, clear_of_walls, clear_of_walls_and_buckets, steer};
use crate::planning::Planner;
use crate::world::{
    BucketId, Layout, Mode, NodeId, ParkStage, Plan, Robot, RobotId, Seen, ServiceStage, StationId,
    StoreStage, Task,
};
use glam::DVec2;
use rand_chacha::ChaCha8Rng;

/// Parameters of the step, derived from the scenario once.
#[derive(Debug, Clone, Copy)]
pub(super) struct StepParams {
    /// The caps, and as `dt` the nominal step: the fixed clock's step, or
    /// the events clock's floor (what `dynamic_window` samples over).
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
    /// What a collision does to a running method.
    pub rule: CollisionRule,
    /// What the methods know of the world that does not change.
    pub frame: SenseFrame,
}

/// How a conflict scan vouches for a robot's surroundings at later steps
/// (`Robot::seen`), so that those steps can skip work whose answer it
/// already knows.
///
/// Every robot moves at most `v` u/s. If a scan at time s finds no other
/// robot within D of a robot, then at time s + τ none is within D − 2·v·τ
/// (both may close in); a stored bucket found no nearer than B stays at
/// least B − v·τ away, as buckets only move when carried (a bucket set
/// down later clears the bucket half of the robots' records around it,
/// see [`Horizon::reset_radius`]). These bounds decide three things
/// without looking: the conflict scan is skipped while both exceed the
/// evade distance (it would find nothing); the move check lists no robots
/// when the robot bound exceeds the reach of the list
/// ([`MoveCheck::list_near`]) plus how far the robot moves; its
/// stored-bucket half is skipped when the bucket bound exceeds two bucket
/// radii plus that move. Either way the answer is the one a look would
/// give, so results do not depend on them.
#[derive(Debug, Clone, Copy)]
pub(super) struct Horizon {
    /// Radius of the conflict scan, u (at least the evade distance).
    pub scan: f64,
    /// Fastest a robot moves, with a margin for rounding, u/s.
    pub speed: f64,
    /// Longest time a scan vouches for the next scans, s (the scan radius
    /// is cut to what it needs); 0 turns all three uses off.
    pub max_time: f64,
    pub evade: f64,
    pub bucket_radius: f64,
}

/// Relative slack on a bound, for rounding in the distances.
const BOUND_SLACK: f64 = 1.0 - 1e-9;

impl Horizon {
    /// The horizon for robots moving at most `v_max`, among buckets of
    /// radius `bucket_radius`, with the scan radius `scan` (raised to the
    /// evade distance, and cut to what the longest horizon, `max_time`,
    /// needs at most).
    pub fn new(scan: f64, evade: f64, v_max: f64, max_time: f64, bucket_radius: f64) -> Self {
        let speed = v_max * (1.0 + 1e-6) + 1e-12;
        Horizon {
            scan: scan.min(evade + 2.0 * speed * max_time).max(evade),
            speed,
            max_time,
            evade,
            bucket_radius,
        }
    }

    /// The most a robot moves in a step of `dt` s, u.
    pub fn reach(&self, dt: f64) -> f64 {
        self.speed * dt
    }

    /// No other robot stands nearer than this to a robot whose last scan
    /// saw `seen`, at the start of a step at `t`, u (−∞: nothing vouched).
    #[inline]
    pub fn robots_beyond(&self, seen: &Seen, t: f64) -> f64 {
        if self.max_time <= 0.0 {
            return f64::NEG_INFINITY;
        }
        (seen.robot - 2.0 * self.speed * (t - seen.at)) * BOUND_SLACK
    }

    /// The same for stored buckets, u.
    #[inline]
    pub fn buckets_beyond(&self, seen: &Seen, t: f64) -> f64 {
        if self.max_time <= 0.0 {
            return f64::NEG_INFINITY;
        }
        (seen.bucket - self.speed * (t - seen.at)) * BOUND_SLACK
    }

    /// Would a conflict scan at `t` find nothing, by the last one's bounds
    /// (the stored buckets count when `loaded`)?
    #[inline]
    pub fn scan_needless(&self, seen: &Seen, t: f64, loaded: bool) -> bool {
        self.robots_beyond(seen, t) > self.evade
            && (!loaded || self.buckets_beyond(seen, t) > self.evade)
    }

    /// How far a robot whose last scan saw `seen` scans: the scan radius,
    /// or only the evade distance when that scan saw a robot within it.
    /// A scan finds the same conflict out to either (the cone ends at the
    /// evade distance); the farther one buys bounds that spare later
    /// scans and checks, which a robot with another that near seldom
    /// gets to use.
    #[inline]
    pub fn radius(&self, seen: &Seen) -> f64 {
        if seen.robot < self.evade {
            self.evade
        } else {
            self.scan
        }
    }

    /// A bucket set down at some spot: the robots within this distance of
    /// it (at the start of the step it appears in) lose the bucket half of
    /// their records. A robot farther away stays farther than the scan
    /// radius less its own moves from it, which is all a record claims.
    pub fn reset_radius(&self) -> f64 {
        self.scan * (1.0 + 1e-9)
    }
}

/// What every decision of a step reads; fixed while decisions run.
pub(super) struct Ctx<'a> {
    /// Simulated time at the start of the step, s.
    pub t: f64,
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
    /// The decision declared a conflict and waits at the decision point
    /// for its action ([`resume`] goes on with it): what set it off, and
    /// the cycle it closed.
    pub declared: Option<(Occasion, Option<Cycle>)>,
}

/// One robot's own state, which its decision changes.
pub(super) struct Agent<'a> {
    pub i: usize,
    pub robot: &'a mut Robot,
    pub learner: &'a mut Learner,
    pub rng_method: &'a mut ChaCha8Rng,
}

/// A decision in progress: the context, the robot and where its effects go.
pub(super) struct Decision<'c, 'a> {
    pub c: &'c Ctx<'c>,
    pub a: Agent<'a>,
    /// Node loads at the start of the step.
    pub loads: &'a [u16],
    pub ws: &'a mut Workspace,
    pub out: &'a mut Intent,
}

/// Slack on "a planned time has passed", s (times are sums of steps).
const DUE: f64 = 1e-9;

impl Decision<'_, '_> {
    /// The robot's update at this step: the running method, or (in program
    /// mode) the conflict test along its current facing and then, when its
    /// planned time has passed, the waypoint driver. The decision sets the
    /// robot's heading and target velocity; the step's length is known only
    /// once every robot has decided, and the velocity follows the target
    /// within the momentum cap over it ([`prepare_move`]).
    ///
    /// Conflicts are tested only in program mode: a running method is not
    /// re-triggered by the cone. A robot whose method ends in this update
    /// is back in its task at once and tests its cone along the direction
    /// it still faces (the method's) before its driver turns it.
    pub fn run(&mut self) {
        if let Mode::Avoidance(mut active) = self.a.robot.mode {
            if active.phase == Phase::Pending {
                self.begin_method(active.action);
                return;
            }
            match self.method_step(&mut active) {
                Command::Done => self.end_avoidance(),
                cmd => {
                    self.a.robot.mode = Mode::Avoidance(active);
                    self.apply_command(cmd);
                    return;
                }
            }
        }
        self.program();
    }

    /// Program mode: the conflict test along the current facing, then the
    /// driver if its planned time has passed; a robot not driving a leg
    /// (at a station, handling a bucket, parked or idle) brakes and tests
    /// nothing.
    fn program(&mut self) {
        if !self.a.robot.task.driving() {
            let r = &mut *self.a.robot;
            r.target_vel = DVec2::ZERO;
            r.plan = Plan::Now;
            return;
        }
        if let Some(cause) = self.detect() {
            self.start_avoidance(cause);
            return;
        }
        let r = &*self.a.robot;
        let due = match r.plan {
            Plan::Now => true,
            Plan::Until(u) => self.c.t + DUE >= u,
            Plan::Stopped => r.speed == 0.0,
        };
        if due {
            self.navigate();
        }
    }

    /// Conflict detection against the snapshot (docs/model.md), along the
    /// robot's current facing. A robot whose last scan's bounds keep
    /// everything beyond the evade distance skips the scan: it would find
    /// nothing ([`Horizon`]).
    fn detect(&mut self) -> Option<Cause> {
        let (c, t) = (self.c, self.c.t);
        let r = &*self.a.robot;
        let p = &c.p.conflict;
        if r.stuck > p.stuck_decisions {
            return Some(Cause::Stuck);
        }
        let loaded = r.carrying.is_some();
        let h = &c.p.horizon;
        if h.scan_needless(&r.seen, t, loaded) {
            return None;
        }
        let (cause, seen) =
            c.near
                .find_conflict(self.a.i, r.heading, loaded, p, h.radius(&r.seen), None);
        self.a.robot.seen = Seen {
            at: t,
            robot: seen.robot,
            bucket: seen.bucket.unwrap_or(0.0),
        };
        cause
    }

    /// A conflict: the cycle closes and the conflict is declared; the
    /// decision stops here until the step's decision point has the action
    /// ([`Decision::begin_chosen`]).
    fn start_avoidance(&mut self, cause: Cause) {
        let (i, t) = (self.a.i, self.c.t);
        let r = &mut *self.a.robot;
        let closed = close_cycle(&mut r.cycle, r.id, self.a.learner, t, &mut self.out.events);
        let pos = self.c.near.robot_pos[i];
        let (point, blocker) = match cause {
            Cause::Robot(j) => (self.c.near.robot_pos[j as usize], Some(RobotId(j))),
            Cause::Bucket(p) => (p, None),
            Cause::Stuck => (pos + r.heading * self.c.p.conflict.evade_distance, None),
        };
        r.conflict_point = point;
        r.blocker = blocker;
        self.out.events.push(Event::Conflict {
            robot: RobotId(i as u32),
            t,
        });
        self.out.declared = Some((Occasion::of(cause), closed));
    }

    /// The declared conflict's action is chosen: the cycle opens and its
    /// method starts.
    fn begin_chosen(&mut self, action: u16) {
        let t = self.c.t;
        self.a.robot.cycle = Some(open_cycle(t, action, 0));
        // n_a: the other robots within the vicinity radius, which the
        // method's sense gathers (`Neighbourhood::count_within` would count
        // the same).
        let n_a = self.begin_method(action);
        let vicinity = self.c.p.conflict.vicinity_radius;
        debug_assert_eq!(n_a, self.c.near.count_within(self.a.i, vicinity));
        if let Some(c) = &mut self.a.robot.cycle {
            c.n_a = n_a;
        }
    }

    /// Starts the method of `action` (at a conflict, or when the penalty of
    /// a collision that declared a new conflict ends) and takes its first
    /// step. Returns the number of robots within the vicinity radius (n_a):
    /// those its sense gathered, or, when it read none
    /// ([`Method::start_senses`], [`Gather`]), their count.
    fn begin_method(&mut self, action: u16) -> u32 {
        let i = self.a.i;
        let r = &mut *self.a.robot;
        r.stuck = 0;
        r.frustration = 0.0;
        let method = self.c.methods[action as usize];
        let ((active, cmd), gathered) = self.with_sense(method.start_senses(), |s, rng| {
            let mut active = method.start(action, s, rng);
            let cmd = method.step(&mut active, s, rng);
            (active, cmd)
        });
        let n_a = gathered.map_or_else(
            || (self.c.near).count_within(i, self.c.p.conflict.vicinity_radius),
            |n| n as u32,
        );
        self.a.robot.mode = Mode::Avoidance(active);
        if cmd == Command::Done {
            // Over at once: back to the program, whose driver decides in
            // the same update (the cone, just tested, is not tested again).
            self.end_avoidance();
            if self.a.robot.task.driving() {
                self.navigate();
            }
        } else {
            self.apply_command(cmd);
        }
        n_a
    }

    /// The method ended: back to the program; the cycle's A ends now. The
    /// robot takes the waypoint nearest to where it is as its last one and
    /// its driver decides at once.
    fn end_avoidance(&mut self) {
        let r = &mut *self.a.robot;
        r.mode = Mode::Program;
        r.plan = Plan::Now;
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
        self.with_sense(around, |s, rng| method.step(active, s, rng))
            .0
    }

    /// Runs `f` with what the robot's method sees and its random stream:
    /// with `around`, the robots and stored buckets within the vicinity
    /// radius, gathered from the snapshot into the workspace's lists when
    /// the method first reads them, and whether another robot stands on its
    /// next waypoint; without (a start or step that reads neither, see
    /// `Method::start_senses`, `Method::step_senses`) nothing around and
    /// the waypoint free. Also returns how many robots were gathered, if
    /// the method read them.
    fn with_sense<T>(
        &mut self,
        around: bool,
        f: impl FnOnce(&Sense<'_>, &mut ChaCha8Rng) -> T,
    ) -> (T, Option<usize>) {
        let (c, i) = (self.c, self.a.i);
        let r = &*self.a.robot;
        if !around {
            return (
                f(&sense(c, i, r, Around::NONE, false), self.a.rng_method),
                None,
            );
        }
        let (radius, loaded) = (c.p.conflict.vicinity_radius, r.carrying.is_some());
        let fill = |robots: &mut Vec<DVec2>, buckets: &mut Vec<DVec2>| {
            c.near.collect_near(i, radius, loaded, robots, buckets)
        };
        let ws = &mut *self.ws;
        let buffers = (
            std::mem::take(&mut ws.robots),
            std::mem::take(&mut ws.buckets),
        );
        let gather = Gather::new(&fill, buffers);
        let out = f(
            &sense(c, i, r, Around::Gathered(&gather), true),
            self.a.rng_method,
        );
        let gathered = gather.robots_gathered();
        (ws.robots, ws.buckets) = gather.into_buffers();
        (out, gathered)
    }

    /// A method's command: the robot faces its direction and targets its
    /// velocity (reached within the momentum cap over the step).
    fn apply_command(&mut self, cmd: Command) {
        let v_max = self.c.p.kin.v_max;
        let r = &mut *self.a.robot;
        r.target_vel = match cmd {
            Command::Move(dir) => {
                r.heading = dir;
                dir * v_max
            }
            Command::Steer(v) => {
                r.heading = unit_or(v, r.heading);
                r.heading * v.length().min(v_max)
            }
            Command::Stop | Command::Done => DVec2::ZERO,
        };
    }

    /// The waypoint driver's decision (its planned time has passed): the
    /// original's rules (docs/model.md, section 5).
    fn navigate(&mut self) {
        let c = self.c;
        let tol = c.p.tol;
        let goal = |r: &Robot| r.task.goal(c.layout).expect("a driving task has a goal");
        let r = &*self.a.robot;
        let next = match r.next {
            Some(n) => n,
            None => {
                // After a rejoin, at the start, or after a waypoint: the last
                // waypoint if the robot is not on it, else the next hop.
                let last = r.last;
                let on_last = r.pos.distance(c.layout.pos[last.idx()]) < tol && r.speed == 0.0;
                if !on_last {
                    self.set_next(last);
                    last
                } else if last == goal(r) {
                    self.stand();
                    self.arrive();
                    return;
                } else {
                    match self.plan(last, goal(r)) {
                        Some(n) => self.set_next(n),
                        None => self.stand(),
                    }
                    // Taking the next waypoint is the whole decision.
                    return;
                }
            }
        };
        let r = &*self.a.robot;
        let target = r.next_pos;
        let d = r.pos.distance(target);
        if d < tol && r.speed == 0.0 {
            // Arrived: the next waypoint, and nothing else in this update.
            let r = &mut *self.a.robot;
            r.last = next;
            r.next = None;
            r.frustration = 0.0;
            self.stand();
            let r = &*self.a.robot;
            if next == goal(r) {
                self.arrive();
            } else if let Some(n) = self.plan(next, goal(r)) {
                self.set_next(n);
            }
            return;
        }
        self.drive(d);
    }

    /// Targets standstill and decides again at the next update.
    fn stand(&mut self) {
        let r = &mut *self.a.robot;
        r.target_vel = DVec2::ZERO;
        r.plan = Plan::Now;
    }

    fn set_next(&mut self, n: NodeId) {
        let r = &mut *self.a.robot;
        r.next = Some(n);
        r.next_pos = self.c.layout.pos[n.idx()];
    }

    /// The driver toward the next waypoint, `d` u away, as the original
    /// drives: if the point `d` ahead along its facing misses the waypoint
    /// (by the arrival distance or more) or leaves the map, it turns to face
    /// the waypoint and, if moving, stops first; if it cannot stop within
    /// `d` it stops and raises its frustration; otherwise it targets its top
    /// speed, with a plan: cruise until the slow-down if the speed-up and
    /// an equal slow-down fit in `d`, else accelerate blind for the time
    /// that covers half of `d` toward +x or +y, and re-decide at every
    /// update toward −x or −y.
    fn drive(&mut self, d: f64) {
        let c = self.c;
        let (kin, tol, t) = (c.p.kin, c.p.tol, c.t);
        let r = &mut *self.a.robot;
        let ahead = r.pos + r.heading * d;
        let off_map = ahead.x < 0.0 || ahead.y < 0.0 || ahead.x > c.p.width || ahead.y > c.p.length;
        if ahead.distance(r.next_pos) >= tol || off_map {
            if d > UNIT_MIN {
                r.heading = (r.next_pos - r.pos) / d;
            }
            if r.speed > 0.0 {
                r.target_vel = DVec2::ZERO;
                r.plan = Plan::Stopped;
                return;
            }
        }
        let (v_cap, a_cap) = kin.caps(r.frustration);
        let v = r.speed;
        if v * v / (2.0 * a_cap) > d {
            r.target_vel = DVec2::ZERO;
            r.plan = Plan::Stopped;
            r.frustration = (r.frustration + 1.0) / 2.0;
            return;
        }
        r.target_vel = r.heading * v_cap;
        let t_up = ((v_cap - v) / a_cap).max(0.0);
        let d_up = v * t_up + 0.5 * a_cap * t_up * t_up;
        let h = r.heading;
        let positive = if h.x.abs() >= h.y.abs() {
            h.x > 0.0
        } else {
            h.y > 0.0
        };
        r.plan = if 2.0 * d_up <= d {
            Plan::Until(t + t_up + (d - 2.0 * d_up) / v_cap)
        } else if positive {
            Plan::Until(t + ((v * v + a_cap * d).sqrt() - v) / a_cap)
        } else {
            Plan::Now
        };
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
/// blocked robot stays put, any other decides.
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
    let mut d = Decision {
        c,
        a,
        loads,
        ws,
        out,
    };
    d.run();
    // Waypoints unchanged: nothing for the apply phase to move (a declared
    // conflict's decision goes on in `resume`, which checks).
    if d.out.declared.is_none() && (d.a.robot.last, d.a.robot.next) == before {
        d.out.before = None;
    }
}

/// A decision that declared a conflict goes on with the chosen `action`,
/// after the step's decision point: the method begins, in the same context
/// (nothing has moved since the decide phase).
pub(super) fn resume(
    c: &Ctx<'_>,
    loads: &[u16],
    a: Agent<'_>,
    ws: &mut Workspace,
    out: &mut Intent,
    action: u16,
) {
    let mut d = Decision {
        c,
        a,
        loads,
        ws,
        out,
    };
    d.begin_chosen(action);
    if d.out.before == Some((d.a.robot.last, d.a.robot.next)) {
        d.out.before = None;
    }
}

/// Once the step's length `dt` is known: robot `i`'s velocity follows its
/// target within the momentum cap (a_max·dt), and a robot that will move
/// gets the snapshot half of its move check (`motion::collision`) in its
/// intent. A blocked robot stands still.
pub(super) fn prepare_move(c: &Ctx<'_>, dt: f64, i: usize, r: &mut Robot, out: &mut Intent) {
    out.step = None;
    if c.t < r.blocked_until {
        return;
    }
    let kin = c.p.kin;
    let old = r.vel;
    r.vel = steer(r.vel, r.target_vel, kin.a_max * dt);
    r.speed = r.vel.length();
    if r.vel == DVec2::ZERO && old == DVec2::ZERO {
        return;
    }
    // The exact position under the capped acceleration: the velocity
    // changes at a_max until it reaches its target (within the step or at
    // its end), then holds.
    let dv = (r.vel - old).length();
    let ramp = if dv > 0.0 {
        (dv / (kin.a_max * dt)).min(1.0)
    } else {
        0.0
    };
    let to = r.pos + ((old + r.vel) * (0.5 * ramp) + r.vel * (1.0 - ramp)) * dt;
    // What the last conflict scan vouches for spares looking ([`Horizon`]):
    // a robot nearer to `to` than the list's reach, or a stored bucket
    // nearer than two bucket radii, is nearer to the start than that plus
    // the move. (Compared squared: a square root here sat on the step's
    // critical path.)
    let loaded = r.carrying.is_some();
    let h = &c.p.horizon;
    let moved2 = to.distance_squared(c.check.robot_pos[i]);
    let beyond_move = |room: f64| room > 0.0 && room * room > moved2;
    if beyond_move(h.robots_beyond(&r.seen, c.t) - c.check.near_reach()) {
        out.near.clear();
    } else {
        c.check.list_near(i, to, &mut out.near);
    }
    let bucket_room = h.buckets_beyond(&r.seen, c.t) - 2.0 * h.bucket_radius * (1.0 + 1e-9);
    let clear = if !loaded || beyond_move(bucket_room) {
        clear_of_walls(to, loaded, &c.check)
    } else {
        clear_of_walls_and_buckets(to, loaded, &c.check)
    };
    out.step = Some((to, clear));
}

/// When robot `r` next has something due, from the state its decision at
/// time `t` left (the original's events: a planned end of a drive or of
/// its acceleration, a method's phase ending, a penalty's end, a pickup or
/// set-down, a station's service, a retry of the allocator). A decision
/// time already past is no event: a driver or a method that decides again
/// at every update does so at the updates the other events bring (only a
/// method that has yet to start and `dynamic_window` ask for the next
/// update at once, `t`).
pub(super) fn next_event(
    r: &Robot,
    stations: &[crate::world::Station],
    methods: &[Method],
    t: f64,
    a_max: f64,
) -> f64 {
    if r.blocked_until > t {
        return r.blocked_until;
    }
    // The velocity reaching its target (the end of an acceleration).
    let reached = |r: &Robot| {
        let dv = (r.target_vel - r.vel).length();
        if dv > 0.0 {
            t + dv / a_max
        } else {
            f64::INFINITY
        }
    };
    let later = |u: f64| if u > t { u } else { t };
    match &r.task {
        Task::Deliver { stage, station, .. } | Task::Refill { stage, station, .. } => match stage {
            ServiceStage::PickingUp { until, .. } => return later(*until),
            ServiceStage::Serving { item_until, .. } => {
                return later(item_until.unwrap_or(stations[station.idx()].busy_until));
            }
            _ => {}
        },
        Task::Store {
            stage: StoreStage::SettingDown { until },
            ..
        } => return later(*until),
        Task::Idle
        | Task::Park {
            stage: ParkStage::Parked,
            ..
        } => return later(r.retry_at).min(reached(r)),
        _ => {}
    }
    // A time at or before `t` has passed: no event of its own.
    let pending = |u: f64| if u > t { u } else { f64::INFINITY };
    let own = match &r.mode {
        Mode::Avoidance(a) => match (a.phase, methods[a.action as usize]) {
            // Started at the next update; or decided at every update.
            (Phase::Pending, _) | (_, Method::DynamicWindow { .. }) => t,
            _ => pending(a.until),
        },
        Mode::Program => match r.plan {
            Plan::Until(u) => pending(u),
            Plan::Now | Plan::Stopped => f64::INFINITY,
        },
    };
    own.min(reached(r))
}

/// What robot `i`'s method sees: `around` it, and whether another robot
/// stands on its next waypoint (looked at only with `look`).
fn sense<'w>(c: &Ctx<'w>, i: usize, r: &Robot, around: Around<'w>, look: bool) -> Sense<'w> {
    let p = c.p;
    let target = r.next.map(|_| r.next_pos);
    let occupied = look && target.is_some_and(|q| c.near.occupied(i, q, 2.0 * p.robot_radius));
    Sense {
        frame: &p.frame,
        t: c.t,
        pos: c.near.robot_pos[i],
        heading: r.heading,
        speed: r.speed,
        loaded: r.carrying.is_some(),
        conflict: r.conflict_point,
        blocker: r.blocker.map(|b| c.near.robot_pos[b.idx()]),
        around,
        target,
        target_occupied: occupied,
    }
}
