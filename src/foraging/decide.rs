//! Phase 2 of the arena's step, robot by robot: the running method's next
//! command, or the behaviour of the robot's state (wander, go home, the
//! fixed turn-away from walls and stations) and then the conflict test,
//! which declares a conflict at the step's decision point; and, once its
//! action is chosen, the method's start. Each robot's decision reads the
//! snapshot and its own record only.

use super::{ALIGNED, Arena, DRIVE_ERROR, RING, wrap};
use super::{Escape, State};
use crate::arena::{MethodClock, layout};
use crate::avoidance::conflict::{Cause, Crowd};
use crate::avoidance::{Active, Around, Command, Sense};
use crate::engine::{Occasion, Request, close_cycle, open_cycle};
use crate::events::Event;
use crate::world::RobotId;
use glam::DVec2;
use rand::Rng;
use std::f64::consts::{FRAC_PI_3, PI, TAU};

impl Arena {
    /// Phase 2 for robot `i`.
    pub(super) fn decide(&mut self, i: usize, t: f64) {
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
        let dt = self.core.scenario.dt();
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
        (self.crowd())
            .nearest_in_cone(i, b.heading(), &self.conflict)
            .map(Cause::Robot)
    }

    /// The other robots at the start of the step.
    pub(super) fn crowd(&self) -> Crowd<'_> {
        Crowd {
            grid: &self.grid,
            pos: &self.snapshot,
        }
    }

    /// A conflict: the cycle closes and the conflict is declared, filed at
    /// the step's decision point; the method begins once its action is
    /// chosen ([`Arena::begin_chosen`]).
    fn start_avoidance(&mut self, i: usize, t: f64, cause: Cause) {
        let core = &mut self.core;
        let b = &mut self.bots[i];
        let id = RobotId(i as u32);
        let learner = &mut core.agents.learners[i];
        let closed = close_cycle(&mut b.cycle, id, learner, t, &mut core.events);
        b.stuck = 0;
        b.escape = Escape::None;
        let pos = self.snapshot[i];
        (b.conflict_point, b.blocker) = match cause {
            Cause::Robot(j) => (self.snapshot[j as usize], Some(j as usize)),
            Cause::Bucket(p) => (p, None),
            Cause::Stuck => (pos + b.heading() * self.conflict.evade_distance, None),
        };
        core.events.push(Event::Conflict { robot: id, t });
        core.decisions.file(Request {
            robot: id,
            t,
            occasion: Occasion::of(cause),
            closed,
        });
    }

    /// Robot `i`'s declared conflict has its action: the cycle opens, with
    /// n_a the other robots within the vicinity radius, and the method
    /// starts and takes its first step (the robot's decision goes on where
    /// it stopped, against the same snapshot).
    pub(super) fn begin_chosen(&mut self, i: usize, t: f64, action: u16) {
        let n_a = self.crowd().count_within(i, self.conflict.vicinity_radius);
        self.bots[i].cycle = Some(open_cycle(t, action, n_a));
        let method = self.core.methods[action as usize];
        self.fill_scratch(i);
        // The methods' streams are set aside while `sense` borrows the arena.
        let mut rngs = std::mem::take(&mut self.core.agents.rng_methods);
        let sense = self.sense(i, t);
        let mut active = method.start(action, &sense, &mut rngs[i]);
        let cmd = method.step(&mut active, &sense, &mut rngs[i]);
        self.core.agents.rng_methods = rngs;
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
            active.until += self.core.scenario.dt();
        }
    }

    /// One decision of the running method.
    fn method_step(&mut self, i: usize, t: f64, active: &mut Active) -> Command {
        let method = self.core.methods[active.action as usize];
        self.fill_scratch(i);
        let mut rngs = std::mem::take(&mut self.core.agents.rng_methods);
        let cmd = method.step(active, &self.sense(i, t), &mut rngs[i]);
        self.core.agents.rng_methods = rngs;
        cmd
    }

    /// The method ended: back to the previous state; the cycle's A ends now.
    pub(super) fn end_avoidance(&mut self, i: usize, t: f64) {
        let b = &mut self.bots[i];
        b.avoiding = None;
        b.wander_heading = b.theta;
        if let Some(c) = &mut b.cycle {
            c.avoid_end = Some(t);
        }
    }

    /// Robots and stations within the vicinity radius of robot `i`.
    fn fill_scratch(&mut self, i: usize) {
        let pos = self.snapshot[i];
        let radius = self.conflict.vicinity_radius;
        let crowd = Crowd {
            grid: &self.grid,
            pos: &self.snapshot,
        };
        crowd.collect_within(i, radius, &mut self.scratch_robots);
        self.scratch_stations.clear();
        self.statics
            .stations_near(pos, radius, &mut self.scratch_stations);
    }

    /// What robot `i`'s method sees (after `fill_scratch`): the robots and,
    /// in the slot the warehouse uses for stored buckets, the stations.
    fn sense(&self, i: usize, t: f64) -> Sense<'_> {
        let b = &self.bots[i];
        Sense {
            frame: &self.frame,
            t,
            pos: self.snapshot[i],
            heading: b.heading(),
            speed: b.speed,
            loaded: true,
            conflict: b.conflict_point,
            blocker: b.blocker.map(|j| self.snapshot[j]),
            around: Around::Listed {
                robots: &self.scratch_robots,
                buckets: &self.scratch_stations,
            },
            target: None,
            target_occupied: false,
        }
    }
}
