//! The Krembot foraging arena: a walled table with item stations and a lit
//! home corner, where robots without localisation wander until they touch a
//! station, follow the light home with the item, and resolve conflicts with
//! other robots by the same selectors, methods and learners as the warehouse
//! (docs/model.md, "The foraging arena").
//!
//! [`Arena::step`] runs these phases, in order:
//!
//! 1. **sense** — snapshot robot positions into the uniform grid;
//! 2. **decide** — per robot, in id order, reading the snapshot: a running
//!    avoidance method's next command, or the behaviour of the robot's state
//!    (wander, go home, the fixed turn-away from walls and stations) and then
//!    conflict detection, which closes the open cycle and asks the selector
//!    for an action; sets the robot's heading and speed;
//! 3. **move** — in robot-id order against the positions already updated:
//!    a move into a wall, a station or another robot is refused (a
//!    collision; against a robot the bumper stops the robot for the
//!    collision penalty and cuts a running method short);
//! 4. **items** — a wandering robot touching a station takes an item; a robot
//!    carrying one inside the home area delivers it;
//! 5. **record** — time accounting and events into the metrics collector;
//!    invariants checked when enabled (always in debug builds).

pub use crate::arena::{ForagingParams, MethodClock};

use crate::arena::{Statics, layout};
use crate::avoidance::conflict::{Cause, ConflictParams, in_cone};
use crate::avoidance::{Active, Command, Method, Sense};
use crate::events::{Cycle, Event};
use crate::learning::Learner;
use crate::metrics::Collector;
use crate::motion::Grid;
use crate::scenario::Scenario;
use crate::sim::rng;
use crate::world::RobotId;
use crate::world::robot::OpenCycle;
use glam::DVec2;
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use std::f64::consts::{FRAC_PI_3, PI, TAU};

#[cfg(test)]
mod tests;

/// Proximity sensors in the ring (and light sensors round the body).
pub const RING: usize = 8;
/// How close to a station a robot's body must come to take an item, cm.
pub const TOUCH: f64 = 0.5;
/// Heading error under which a turn-away is done, rad.
const ALIGNED: f64 = 0.05;
/// Heading error above which the robot turns in place before driving, rad.
const DRIVE_ERROR: f64 = std::f64::consts::FRAC_PI_4;

/// A robot's task state (what a conflict returns to).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum State {
    /// Searching for a station by a random walk (LED magenta).
    Wander,
    /// Carrying an item home by the light (LED blue).
    GoHome,
}

/// The fixed behaviour at a wall or a station in the way.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Escape {
    None,
    /// Turning in place toward this heading, rad.
    Turn(f64),
    /// Driving straight on until this time, s.
    Straight(f64),
}

/// One robot.
#[derive(Debug, Clone, PartialEq)]
pub struct Bot {
    pub pos: DVec2,
    /// Heading, rad.
    pub theta: f64,
    /// Linear speed along the heading, cm/s (never negative).
    pub speed: f64,
    pub state: State,
    /// The method running while resolving a conflict (LED red).
    pub avoiding: Option<Active>,
    pub carrying: bool,
    pub escape: Escape,
    /// Wandering heading, rad, and when it next changes, s.
    pub wander_heading: f64,
    pub next_turn: f64,
    /// Standing still after a bumper hit until this time, s.
    pub blocked_until: f64,
    /// Refused moves in a row.
    pub stuck: u32,
    pub cycle: Option<OpenCycle>,
    /// Where the conflict was, and the robot that caused it.
    pub conflict_point: DVec2,
    pub blocker: Option<usize>,
}

impl Bot {
    /// Unit heading vector.
    pub fn heading(&self) -> DVec2 {
        DVec2::from_angle(self.theta)
    }
}

/// A foraging run in progress.
pub struct Arena {
    pub scenario: Scenario,
    /// The scenario's `[foraging]` table.
    pub params: ForagingParams,
    pub statics: Statics,
    /// Station centres, cm.
    pub stations: Vec<DVec2>,
    pub bots: Vec<Bot>,
    pub methods: Vec<Method>,
    pub learners: Vec<Learner>,
    pub groups: Vec<u32>,
    /// Items taken from stations and delivered home (whole run).
    pub items_taken: u64,
    pub items_delivered: u64,
    pub t: f64,
    pub steps: u64,
    pub total_steps: u64,
    pub metrics: Collector,
    pub events: Vec<Event>,
    pub cycle_log: Vec<Cycle>,
    pub keep_cycles: bool,
    pub check_invariants: bool,
    conflict: ConflictParams,
    /// Angular speed at full turn, rad/s.
    omega: f64,
    grid: Grid,
    snapshot: Vec<DVec2>,
    cur_pos: Vec<DVec2>,
    rng_methods: Vec<ChaCha8Rng>,
    rng_learners: Vec<ChaCha8Rng>,
    rng_behaviour: Vec<ChaCha8Rng>,
    scratch_robots: Vec<DVec2>,
    scratch_stations: Vec<DVec2>,
}

/// `a` wrapped into (-π, π].
fn wrap(a: f64) -> f64 {
    let mut x = a.rem_euclid(TAU);
    if x > PI {
        x -= TAU;
    }
    x
}

impl Arena {
    /// Builds the initial state of a foraging run from a validated scenario.
    pub fn new(s: &Scenario) -> Result<Arena, String> {
        let f = s.foraging.ok_or("the scenario has no [foraging] table")?;
        layout::check_fits(&f)?;
        let seed = s.seed;
        let stations = layout::stations(&f);
        let statics = Statics::new(f.width, f.height, &stations, f.station_radius);
        let starts = layout::starts(&f, &stations, &mut rng::stream(seed, "layout", 0));
        let methods = s.avoidance.actions.clone();
        let n = starts.len();
        let (learners, groups) = crate::sim::build_learners(s, n);
        let mut rng_behaviour: Vec<ChaCha8Rng> = (0..n as u64)
            .map(|i| rng::stream(seed, "robot.behaviour", i))
            .collect();
        let bots = starts
            .iter()
            .zip(&mut rng_behaviour)
            .map(|(&(pos, theta), rng)| Bot {
                pos,
                theta,
                speed: 0.0,
                state: State::Wander,
                avoiding: None,
                carrying: false,
                escape: Escape::None,
                wander_heading: theta,
                next_turn: f.wander_interval * rng.random_range(0.5..1.5),
                blocked_until: 0.0,
                stuck: 0,
                cycle: None,
                conflict_point: pos,
                blocker: None,
            })
            .collect();
        let evade = s.avoidance.evade_distance * f.robot_radius;
        let conflict = ConflictParams {
            evade_distance: evade,
            cone_cos: s.avoidance.cone_half_angle.cos(),
            vicinity_radius: s.avoidance.vicinity * evade,
            stuck_decisions: s.avoidance.stuck_decisions,
        };
        let cell = evade
            .max(2.0 * f.robot_radius + 2.0 * f.max_velocity * s.dt)
            .max(1.0);
        let mut metrics = Collector::new(s, n, methods.len());
        metrics.items_collected = Some(0);
        let cur_pos: Vec<DVec2> = starts.iter().map(|p| p.0).collect();
        let arena = Arena {
            scenario: s.clone(),
            omega: PI / f.turn_time,
            grid: Grid::new(f.width, f.height, cell),
            params: f,
            statics,
            stations,
            bots,
            methods,
            learners,
            groups,
            items_taken: 0,
            items_delivered: 0,
            t: 0.0,
            steps: 0,
            total_steps: (s.duration / s.dt).round() as u64,
            metrics,
            events: Vec::new(),
            cycle_log: Vec::new(),
            keep_cycles: false,
            check_invariants: cfg!(debug_assertions),
            conflict,
            snapshot: cur_pos.clone(),
            cur_pos,
            rng_methods: (0..n as u64)
                .map(|i| rng::stream(seed, "robot.methods", i))
                .collect(),
            rng_learners: (0..n as u64)
                .map(|i| rng::stream(seed, "robot.learner", i))
                .collect(),
            rng_behaviour,
            scratch_robots: Vec::new(),
            scratch_stations: Vec::new(),
        };
        if arena.check_invariants {
            arena.check().map_err(|e| format!("initial state: {e}"))?;
        }
        Ok(arena)
    }

    /// Has the run reached its duration?
    pub fn finished(&self) -> bool {
        self.steps >= self.total_steps
    }

    /// Runs to the end, calling `progress(steps_done)` now and then.
    pub fn run(&mut self, mut progress: impl FnMut(u64)) {
        while !self.finished() {
            self.step();
            if self.steps.is_multiple_of(1000) {
                progress(self.steps);
            }
        }
        progress(self.steps);
    }

    /// One fixed time step; see the module docs for its phases.
    pub fn step(&mut self) {
        let t = self.t;
        let dt = self.scenario.dt;
        self.snapshot.copy_from_slice(&self.cur_pos);
        self.grid.rebuild(self.snapshot.iter().copied());
        for i in 0..self.bots.len() {
            self.decide(i, t);
        }
        for i in 0..self.bots.len() {
            self.move_bot(i, t);
        }
        for i in 0..self.bots.len() {
            self.items(i, t);
        }
        self.metrics.on_step_states(
            t,
            dt,
            self.bots
                .iter()
                .map(|b| (t < b.blocked_until, b.avoiding.is_some())),
        );
        for e in self.events.drain(..) {
            self.metrics.on_event(&e);
            if let (true, Event::CycleEnd(c)) = (self.keep_cycles, &e) {
                self.cycle_log.push(*c);
            }
        }
        self.steps += 1;
        self.t = self.steps as f64 * dt;
        if self.check_invariants
            && let Err(e) = self.check()
        {
            panic!(
                "invariant broken after step {} (t = {:.2} s): {e}",
                self.steps, self.t
            );
        }
    }

    /// Phase 2 for robot `i`.
    fn decide(&mut self, i: usize, t: f64) {
        if t < self.bots[i].blocked_until {
            self.bots[i].speed = 0.0;
            return;
        }
        if let Some(mut active) = self.bots[i].avoiding {
            let cmd = self.method_step(i, t, &mut active);
            if cmd != Command::Done {
                self.apply(i, cmd);
                self.hold_clock_while_turning(i, &mut active, cmd);
                self.bots[i].avoiding = Some(active);
                if !(self.bots[i].speed > 0.0 && self.wall_ahead(i)) {
                    return;
                }
            }
            // Done, or driving at a wall: back to the state, whose fixed
            // behaviour turns the robot away.
            self.end_avoidance(i, t);
            self.behave(i, t);
            return;
        }
        let before = (self.bots[i].theta, self.bots[i].speed);
        self.behave(i, t);
        if self.bots[i].speed > 0.0
            && let Some(cause) = self.detect(i)
        {
            // The method starts from the step's starting heading and speed.
            (self.bots[i].theta, self.bots[i].speed) = before;
            self.start_avoidance(i, t, cause);
        }
    }

    /// Whether a wall or (going home) a station is within sensor range
    /// ahead — on the front sensor or the two beside it — or touches the
    /// body on the side the robot faces: the fixed behaviour's trigger.
    fn wall_ahead(&self, i: usize) -> bool {
        let b = &self.bots[i];
        let f = &self.params;
        let posts = b.state == State::GoHome;
        let pos = self.snapshot[i];
        let reach = f.robot_radius + f.sensor_range;
        let side = TAU / RING as f64;
        let seen = [0.0, -side, side].iter().any(|&a| {
            self.statics
                .cast(pos, DVec2::from_angle(b.theta + a), reach, posts)
                .is_some()
        });
        seen || (self.statics.distance(pos) < f.robot_radius + 1e-3
            && self
                .statics
                .ring(pos, b.theta, RING, f.robot_radius, 1e-3, posts)
                .is_some_and(|h| h.dir.dot(b.heading()) > 0.0))
    }

    /// The behaviour of the robot's state, with the fixed turn-away from
    /// static obstacles; sets heading and speed.
    fn behave(&mut self, i: usize, t: f64) {
        let f = self.params;
        let pos = self.snapshot[i];
        if let Escape::Straight(until) = self.bots[i].escape
            && t >= until
        {
            self.bots[i].escape = Escape::None;
        }
        if self.bots[i].escape != Escape::None || self.wall_ahead(i) {
            if !matches!(self.bots[i].escape, Escape::Turn(_)) && self.wall_ahead(i) {
                let posts = self.bots[i].state == State::GoHome;
                let theta = self.bots[i].theta;
                let hit =
                    self.statics
                        .ring(pos, theta, RING, f.robot_radius, f.sensor_range, posts);
                let away = match hit {
                    Some(h) => (-h.dir).to_angle(),
                    None => theta + PI,
                };
                let spread = self.rng_behaviour[i].random_range(-FRAC_PI_3..FRAC_PI_3);
                self.bots[i].escape = Escape::Turn(wrap(away + spread));
            }
            match self.bots[i].escape {
                Escape::Turn(target) => {
                    self.drive(i, target, 0.0);
                    if wrap(target - self.bots[i].theta).abs() < ALIGNED {
                        self.bots[i].escape = Escape::Straight(t + f.escape_time);
                    }
                }
                Escape::Straight(_) => {
                    let theta = self.bots[i].theta;
                    self.drive(i, theta, f.max_velocity);
                }
                Escape::None => {}
            }
            return;
        }
        let v = f.max_velocity;
        let target = match self.bots[i].state {
            State::Wander => {
                if let Some(s) = self
                    .statics
                    .station_in_sight(pos, f.robot_radius, f.sensor_range)
                {
                    (s - pos).to_angle()
                } else {
                    let b = &mut self.bots[i];
                    if t >= b.next_turn {
                        let rng = &mut self.rng_behaviour[i];
                        b.wander_heading =
                            wrap(b.wander_heading + rng.random_range(-1.0..=1.0) * f.wander_angle);
                        b.next_turn = t + f.wander_interval * rng.random_range(0.5..1.5);
                    }
                    b.wander_heading
                }
            }
            State::GoHome => self.light_heading(i),
        };
        self.drive(i, target, v);
    }

    /// The heading of the light gradient at robot `i`: the sum of its light
    /// sensors' directions weighted by what each reads.
    fn light_heading(&self, i: usize) -> f64 {
        let f = &self.params;
        let b = &self.bots[i];
        let lamp = layout::home();
        let h2 = f.lamp_height * f.lamp_height;
        let mut g = DVec2::ZERO;
        for k in 0..RING {
            let u = DVec2::from_angle(b.theta + k as f64 * TAU / RING as f64);
            let p = self.snapshot[i] + u * f.robot_radius;
            g += u / (p.distance_squared(lamp) + h2);
        }
        if g.length_squared() > 0.0 {
            g.to_angle()
        } else {
            b.theta
        }
    }

    /// Differential drive toward `heading` at up to `speed`: turn at most
    /// the full angular speed, drive only while facing within 45° of the
    /// goal (slower the more there is to turn; otherwise turn in place),
    /// speed changing at most `max_acceleration · dt`.
    fn drive(&mut self, i: usize, heading: f64, speed: f64) {
        self.drive_within(i, heading, speed, DRIVE_ERROR);
    }

    /// `drive`, moving only once the heading is within `tolerance` of the goal.
    fn drive_within(&mut self, i: usize, heading: f64, speed: f64, tolerance: f64) {
        let dt = self.scenario.dt;
        let f = &self.params;
        let b = &mut self.bots[i];
        let err = wrap(heading - b.theta);
        let turn = err.clamp(-self.omega * dt, self.omega * dt);
        b.theta = wrap(b.theta + turn);
        let left = wrap(heading - b.theta);
        let want = if left.abs() < tolerance {
            speed.min(f.max_velocity) * left.cos()
        } else {
            0.0
        };
        let dv = f.max_acceleration * dt;
        b.speed = want.clamp(b.speed - dv, b.speed + dv).max(0.0);
    }

    /// A method's command as heading and speed. A method's direction is
    /// turned to in place before the robot drives off (as the fixed
    /// turn-away does): the direction points away from the robots around,
    /// but the headings on the way to it may point into them, and a bumper
    /// hit there would end the method before it had moved.
    fn apply(&mut self, i: usize, cmd: Command) {
        let v = self.params.max_velocity;
        match cmd {
            Command::Move(dir) => self.drive_within(i, dir.to_angle(), v, ALIGNED),
            Command::Steer(vel) if vel.length_squared() > 0.0 => {
                self.drive(i, vel.to_angle(), vel.length())
            }
            Command::Steer(_) | Command::Stop | Command::Done => {
                let theta = self.bots[i].theta;
                self.drive(i, theta, 0.0)
            }
        }
    }

    /// Conflict detection against the snapshot: the nearest other robot in
    /// the heading cone within the evade distance (ties by lower id), or
    /// being stuck.
    fn detect(&self, i: usize) -> Option<Cause> {
        let b = &self.bots[i];
        if b.stuck > self.conflict.stuck_decisions {
            return Some(Cause::Stuck);
        }
        let pos = self.snapshot[i];
        let heading = b.heading();
        let mut best: Option<(f64, u32)> = None;
        self.grid
            .for_each_near(pos, self.conflict.evade_distance, |j| {
                if j as usize != i {
                    let q = self.snapshot[j as usize];
                    if in_cone(pos, heading, q, &self.conflict) {
                        let d2 = q.distance_squared(pos);
                        if best.is_none_or(|(bd, bj)| d2 < bd || (d2 == bd && j < bj)) {
                            best = Some((d2, j));
                        }
                    }
                }
            });
        best.map(|(_, j)| Cause::Robot(j))
    }

    /// Closes robot `i`'s open cycle at `t` and hands it to its learner.
    fn close_cycle(&mut self, i: usize, t: f64) {
        if let Some(c) = self.bots[i].cycle.take() {
            let cycle = Cycle::close(c, RobotId(i as u32), t, &mut self.learners[i]);
            self.events.push(Event::CycleEnd(cycle));
        }
    }

    /// A conflict: close the cycle, choose an action, start its method.
    fn start_avoidance(&mut self, i: usize, t: f64, cause: Cause) {
        self.close_cycle(i, t);
        let action = self.learners[i].choose(&mut self.rng_learners[i]);
        let pos = self.snapshot[i];
        // n_a: robots other than i within the vicinity radius.
        let radius = self.conflict.vicinity_radius;
        let mut n_a = 0;
        self.grid.for_each_near(pos, radius, |j| {
            if j as usize != i && self.snapshot[j as usize].distance_squared(pos) <= radius * radius
            {
                n_a += 1;
            }
        });
        let b = &mut self.bots[i];
        b.stuck = 0;
        b.escape = Escape::None;
        b.cycle = Some(OpenCycle {
            start: t,
            action,
            n_a,
            avoid_end: None,
        });
        (b.conflict_point, b.blocker) = match cause {
            Cause::Robot(j) => (self.snapshot[j as usize], Some(j as usize)),
            Cause::Bucket(p) => (p, None),
            Cause::Stuck => (pos + b.heading() * self.conflict.evade_distance, None),
        };
        self.events.push(Event::Conflict {
            robot: RobotId(i as u32),
            t,
        });
        let method = self.methods[action as usize];
        self.fill_scratch(i);
        // The methods' streams are set aside while `sense` borrows the arena.
        let mut rngs = std::mem::take(&mut self.rng_methods);
        let sense = self.sense(i, t);
        let mut active = method.start(action, &sense, &mut rngs[i]);
        let cmd = method.step(&mut active, &sense, &mut rngs[i]);
        self.rng_methods = rngs;
        if cmd == Command::Done {
            self.bots[i].avoiding = Some(active);
            self.end_avoidance(i, t);
        } else {
            self.apply(i, cmd);
            self.hold_clock_while_turning(i, &mut active, cmd);
            self.bots[i].avoiding = Some(active);
        }
    }

    /// Under `foraging.method_clock = "facing"`, a decision in which robot
    /// `i` (after `apply`) still does not face the direction its method
    /// drives in — it only turned in place toward it — does not count
    /// toward the method's time: the end of the method's phase moves on by
    /// one step. Under `"start"` nothing changes.
    fn hold_clock_while_turning(&self, i: usize, active: &mut Active, cmd: Command) {
        if self.params.method_clock == MethodClock::Facing
            && let Command::Move(dir) = cmd
            && wrap(dir.to_angle() - self.bots[i].theta).abs() >= ALIGNED
        {
            active.until += self.scenario.dt;
        }
    }

    /// One decision of the running method.
    fn method_step(&mut self, i: usize, t: f64, active: &mut Active) -> Command {
        let method = self.methods[active.action as usize];
        self.fill_scratch(i);
        let mut rngs = std::mem::take(&mut self.rng_methods);
        let cmd = method.step(active, &self.sense(i, t), &mut rngs[i]);
        self.rng_methods = rngs;
        cmd
    }

    /// The method ended: back to the previous state; the cycle's A ends now.
    fn end_avoidance(&mut self, i: usize, t: f64) {
        let b = &mut self.bots[i];
        b.avoiding = None;
        b.wander_heading = b.theta;
        if let Some(c) = &mut b.cycle {
            c.avoid_end = Some(t);
        }
    }

    /// A bumper hit while a method runs: the method and its cycle end (A =
    /// the whole cycle, P = 0), as in the warehouse.
    fn preempt(&mut self, i: usize, t: f64) {
        self.close_cycle(i, t);
        let b = &mut self.bots[i];
        b.avoiding = None;
        b.wander_heading = b.theta;
    }

    /// Robots and stations within the vicinity radius of robot `i`.
    fn fill_scratch(&mut self, i: usize) {
        let pos = self.snapshot[i];
        let radius = self.conflict.vicinity_radius;
        let r2 = radius * radius;
        self.scratch_robots.clear();
        let (snap, out) = (&self.snapshot, &mut self.scratch_robots);
        self.grid.for_each_near(pos, radius, |j| {
            let q = snap[j as usize];
            if j as usize != i && q.distance_squared(pos) <= r2 {
                out.push(q);
            }
        });
        self.scratch_stations.clear();
        self.statics
            .stations_near(pos, radius, &mut self.scratch_stations);
    }

    /// What robot `i`'s method sees (after `fill_scratch`): the robots and,
    /// in the slot the warehouse uses for stored buckets, the stations.
    fn sense(&self, i: usize, t: f64) -> Sense<'_> {
        let b = &self.bots[i];
        let f = &self.params;
        Sense {
            t,
            pos: self.snapshot[i],
            heading: b.heading(),
            speed: b.speed,
            dt: self.scenario.dt,
            loaded: true,
            conflict: b.conflict_point,
            blocker: b.blocker.map(|j| self.snapshot[j]),
            robots: &self.scratch_robots,
            buckets: &self.scratch_stations,
            width: f.width,
            length: f.height,
            sense_radius: self.conflict.vicinity_radius,
            target: None,
            target_occupied: false,
            evade_distance: self.conflict.evade_distance,
            cone_cos: self.conflict.cone_cos,
            robot_radius: f.robot_radius,
            obstacle_radius: f.station_radius,
            v_max: f.max_velocity,
            a_max: f.max_acceleration,
        }
    }

    /// Phase 3 for robot `i`: the move, or a refused one. A move into a
    /// wall or station stops at contact (found by bisection, so that a
    /// robot seeking a station touches it); a move into another robot is
    /// refused: a bumper hit.
    fn move_bot(&mut self, i: usize, t: f64) {
        let f = self.params;
        let dt = self.scenario.dt;
        let b = &self.bots[i];
        if b.speed <= 0.0 {
            return;
        }
        let r = f.robot_radius;
        let from = b.pos;
        let step = b.heading() * b.speed * dt;
        let mut to = from + step;
        let mut contact = false;
        if self.statics.distance(to) < r {
            contact = true;
            let (mut lo, mut hi) = (0.0, 1.0);
            for _ in 0..8 {
                let mid = 0.5 * (lo + hi);
                if self.statics.distance(from + step * mid) >= r {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            to = from + step * lo;
        }
        let mut hits_robot = false;
        let (cur, grid) = (&self.cur_pos, &self.grid);
        grid.for_each_near(to, 2.0 * r + 2.0 * f.max_velocity * dt, |j| {
            hits_robot |= j as usize != i && cur[j as usize].distance_squared(to) < 4.0 * r * r;
        });
        if hits_robot {
            let b = &mut self.bots[i];
            b.speed = 0.0;
            b.stuck += 1;
            b.blocked_until = t + f.collision_penalty;
            // Read before the preemption below ends the method.
            let avoiding = b.avoiding.is_some();
            self.events.push(Event::Collision {
                robot: RobotId(i as u32),
                t,
                avoiding,
            });
            if avoiding {
                self.preempt(i, t);
            }
            return;
        }
        let moved = from.distance(to);
        self.metrics.add_distance(i, moved, t);
        let b = &mut self.bots[i];
        b.pos = to;
        self.cur_pos[i] = to;
        if contact {
            b.speed = 0.0;
        }
        if moved > 1e-9 {
            b.stuck = 0;
        }
    }

    /// Phase 4 for robot `i`: taking and delivering items.
    fn items(&mut self, i: usize, t: f64) {
        let f = self.params;
        let pos = self.cur_pos[i];
        let b = &mut self.bots[i];
        match b.state {
            State::Wander => {
                if self
                    .statics
                    .touched_station(pos, f.robot_radius, TOUCH)
                    .is_some()
                {
                    b.state = State::GoHome;
                    b.carrying = true;
                    self.items_taken += 1;
                    self.events.push(Event::ItemTaken {
                        robot: RobotId(i as u32),
                        t,
                    });
                }
            }
            State::GoHome => {
                if pos.distance(layout::home()) <= f.home_radius {
                    b.state = State::Wander;
                    b.carrying = false;
                    let away = (pos - layout::home()).to_angle();
                    b.wander_heading =
                        wrap(away + self.rng_behaviour[i].random_range(-FRAC_PI_3..FRAC_PI_3));
                    self.items_delivered += 1;
                    self.events.push(Event::ItemDelivered {
                        robot: RobotId(i as u32),
                        t,
                    });
                }
            }
        }
    }

    /// The invariants: robots inside the table, apart from each other and
    /// from the statics, finite state, and items conserved (taken =
    /// delivered + carried).
    pub fn check(&self) -> Result<(), String> {
        let f = &self.params;
        let r = f.robot_radius;
        let eps = 1e-6;
        for (i, b) in self.bots.iter().enumerate() {
            if !(b.pos.is_finite() && b.theta.is_finite() && b.speed.is_finite()) {
                return Err(format!("robot {i} has a non-finite state {b:?}"));
            }
            if b.pos.x < r - eps
                || b.pos.y < r - eps
                || b.pos.x > f.width - r + eps
                || b.pos.y > f.height - r + eps
            {
                return Err(format!("robot {i} at {:?} is off the table", b.pos));
            }
            if self.statics.distance(b.pos) < r - eps {
                return Err(format!(
                    "robot {i} at {:?} overlaps a wall or station",
                    b.pos
                ));
            }
            for (j, c) in self.bots.iter().enumerate().skip(i + 1) {
                if b.pos.distance(c.pos) < 2.0 * r - eps {
                    return Err(format!(
                        "robots {i} and {j} overlap at {:?} and {:?}",
                        b.pos, c.pos
                    ));
                }
            }
            if b.carrying != (b.state == State::GoHome) {
                return Err(format!(
                    "robot {i} carries {} in state {:?}",
                    b.carrying, b.state
                ));
            }
            if self.cur_pos[i] != b.pos {
                return Err(format!("robot {i}'s position copy is stale"));
            }
        }
        let carried = self.bots.iter().filter(|b| b.carrying).count() as u64;
        if self.items_taken != self.items_delivered + carried {
            return Err(format!(
                "items not conserved: {} taken, {} delivered, {carried} carried",
                self.items_taken, self.items_delivered
            ));
        }
        Ok(())
    }
}
