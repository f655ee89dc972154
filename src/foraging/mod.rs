//! The Krembot foraging arena's engine: robots without localisation
//! wander the table until they touch a station, follow the light home with
//! the item, and resolve conflicts with other robots by the same selectors,
//! methods and learners as the warehouse, over the same engine core
//! (docs/model.md, "The foraging arena"). The table is plain data in
//! `arena`; the robots' records ([`Bot`]) live beside the engine that
//! changes them.
//!
//! [`Arena::advance`](crate::engine::Engine::advance) runs these phases, in
//! order, one file each:
//!
//! 1. **sense** — snapshot robot positions into the uniform grid;
//! 2. **decide** ([`decide`]) — per robot, in id order, reading the
//!    snapshot: a running avoidance method's next command, or the
//!    behaviour of the robot's state (wander, go home, the fixed turn-away
//!    from walls and stations) and then conflict detection, which closes
//!    the open cycle and declares the conflict; sets the robot's heading
//!    and speed;
//!    — **the decision point**: the robots that declared a conflict get
//!    their actions (from their learners, or from outside), and their
//!    methods start;
//! 3. **move** ([`moves`]) — in robot-id order against the positions
//!    already updated: a move into a wall, a station or another robot is
//!    refused (a collision; against a robot the bumper stops the robot for
//!    the collision penalty and cuts a running method short);
//! 4. **items** ([`items`]) — a wandering robot touching a station takes an
//!    item; a robot carrying one inside the home area delivers it;
//! 5. **record** — time accounting and events into the metrics collector;
//!    invariants checked when enabled ([`invariants`]; always in debug
//!    builds).

mod bot;
mod decide;
mod invariants;
mod items;
mod moves;

pub use crate::arena::{ForagingParams, MethodClock};
pub use crate::engine::{Engine, Progress};
pub use bot::{Bot, Escape, State};

use crate::arena::{Statics, layout};
use crate::avoidance::SenseFrame;
use crate::avoidance::conflict::ConflictParams;
use crate::engine::rng::{self, Stream};
use crate::engine::{Core, Observation, Request};
use crate::metrics::Collector;
use crate::motion::Grid;
use crate::scenario::Scenario;
use glam::DVec2;
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use std::f64::consts::{PI, TAU};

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

/// Why an arena cannot be built from a scenario.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ArenaError {
    #[error("the scenario has no [foraging] table")]
    NoTable,
    #[error(transparent)]
    Fit(#[from] layout::FitError),
}

/// A foraging run in progress.
pub struct Arena {
    /// What is not the arena: scenario, actions, agents, clock, metrics,
    /// events, the decision point.
    core: Core,
    /// Where the step in progress stands.
    stage: Stage,
    /// The scenario's `[foraging]` table.
    params: ForagingParams,
    statics: Statics,
    /// Station centres, cm.
    stations: Vec<DVec2>,
    bots: Vec<Bot>,
    /// Items taken from stations and delivered home (whole run).
    items_taken: u64,
    items_delivered: u64,
    /// Steps of the whole run: round(duration / dt).
    total_steps: u64,
    conflict: ConflictParams,
    /// What the methods know of the arena that does not change.
    frame: SenseFrame,
    /// Angular speed at full turn, rad/s.
    omega: f64,
    grid: Grid,
    snapshot: Vec<DVec2>,
    cur_pos: Vec<DVec2>,
    rng_behaviour: Vec<ChaCha8Rng>,
    scratch_robots: Vec<DVec2>,
    scratch_stations: Vec<DVec2>,
}

/// Where a step stands: before its first phase, or at its decision point
/// (after phase 2).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Stage {
    Start,
    Conflicts,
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
    /// It fails only for a scenario that validation would refuse.
    pub fn new(s: &Scenario) -> Result<Arena, ArenaError> {
        let f = s.foraging().ok_or(ArenaError::NoTable)?;
        layout::check_fits(f)?;
        let seed = s.seed();
        let stations = layout::stations(f);
        let statics = Statics::new(f.width, f.height, &stations, f.station_radius);
        let starts = layout::starts(f, &stations, &mut rng::stream(seed, Stream::Layout, 0));
        let n = starts.len();
        let mut rng_behaviour = rng::per_robot(seed, Stream::RobotBehaviour, n);
        let bots = starts
            .iter()
            .zip(&mut rng_behaviour)
            .map(|(&(pos, theta), rng)| Bot {
                pos,
                theta,
                speed: 0.0,
                state: State::Wander,
                avoiding: None,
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
        let evade = s.avoidance().evade_distance * f.robot_radius;
        let conflict = ConflictParams {
            evade_distance: evade,
            cone_cos: s.avoidance().cone_half_angle.cos(),
            vicinity_radius: s.avoidance().vicinity * evade,
            stuck_decisions: s.avoidance().stuck_decisions,
        };
        let cell = evade
            .max(2.0 * f.robot_radius + 2.0 * f.max_velocity * s.dt())
            .max(1.0);
        let metrics = Collector::new(s, n, s.avoidance().actions.len());
        let cur_pos: Vec<DVec2> = starts.iter().map(|p| p.0).collect();
        let arena = Arena {
            core: Core::new(s, n, metrics),
            stage: Stage::Start,
            omega: PI / f.turn_time,
            grid: Grid::new(f.width, f.height, cell),
            params: *f,
            statics,
            stations,
            bots,
            items_taken: 0,
            items_delivered: 0,
            total_steps: (s.duration() / s.dt()).round() as u64,
            conflict,
            frame: SenseFrame::new(
                s.dt(),
                f.width,
                f.height,
                &conflict,
                f.robot_radius,
                f.station_radius,
                f.max_velocity,
                f.max_acceleration,
            ),
            snapshot: cur_pos.clone(),
            cur_pos,
            rng_behaviour,
            scratch_robots: Vec::new(),
            scratch_stations: Vec::new(),
        };
        if arena.core.check_invariants
            && let Err(e) = arena.check()
        {
            panic!("invariant broken in the initial state: {e}");
        }
        Ok(arena)
    }

    /// The scenario's `[foraging]` table.
    pub fn params(&self) -> &ForagingParams {
        &self.params
    }

    /// The walls and station cylinders.
    pub fn statics(&self) -> &Statics {
        &self.statics
    }

    /// Station centres, cm.
    pub fn stations(&self) -> &[DVec2] {
        &self.stations
    }

    /// The robots.
    pub fn bots(&self) -> &[Bot] {
        &self.bots
    }

    /// The robots, to change: for tests and set-ups that plant a state
    /// (the invariants are checked after the next step).
    pub fn bots_mut(&mut self) -> &mut [Bot] {
        &mut self.bots
    }

    /// Items taken from stations and delivered home (whole run).
    pub fn items_moved(&self) -> (u64, u64) {
        (self.items_taken, self.items_delivered)
    }

    /// Steps of the whole run: round(duration / dt).
    pub fn total_steps(&self) -> u64 {
        self.total_steps
    }

    /// Robot positions as moves are applied (the same as the robots'
    /// own between steps).
    pub fn positions(&self) -> &[DVec2] {
        &self.cur_pos
    }

    /// Places robot `i` at `pos` facing `theta` (rad), standing still: for
    /// tests and set-ups that start from a chosen pose.
    pub fn place(&mut self, i: usize, pos: DVec2, theta: f64) {
        let b = &mut self.bots[i];
        (b.pos, b.theta, b.wander_heading, b.speed) = (pos, theta, theta, 0.0);
        self.cur_pos[i] = pos;
    }

    /// What robot `req.robot`, waiting at the decision point, senses
    /// ([`Observation`]).
    pub fn observe(&self, req: &Request) -> Observation {
        let i = req.robot.idx();
        let b = &self.bots[i];
        let n_a = self.crowd().count_within(i, self.conflict.vicinity_radius);
        let pos = self.snapshot[i];
        Observation::new(
            req,
            pos,
            b.heading(),
            b.conflict_point,
            b.speed,
            b.carrying(),
            n_a,
        )
    }

    /// Phases 1 and 2; the conflicts declared are filed at the decision
    /// point.
    fn through_decide(&mut self) {
        let t = self.core.t;
        self.snapshot.copy_from_slice(&self.cur_pos);
        self.grid.rebuild(self.snapshot.iter().copied());
        for i in 0..self.bots.len() {
            self.decide(i, t);
        }
    }

    /// The chosen methods begin, then phases 3 to 5; the clock moves on.
    fn finish_step(&mut self) {
        let t = self.core.t;
        let dt = self.core.scenario.dt();
        for (req, action) in self.core.decisions.take() {
            self.begin_chosen(req.robot.idx(), t, action);
        }
        for i in 0..self.bots.len() {
            self.move_bot(i, t);
        }
        for i in 0..self.bots.len() {
            self.items(i, t);
        }
        self.core.metrics.on_step_states(
            t,
            dt,
            self.bots
                .iter()
                .map(|b| (t < b.blocked_until, b.avoiding.is_some())),
        );
        self.core.drain_events();
        self.core.steps += 1;
        self.core.t = self.core.steps as f64 * dt;
        if self.core.check_invariants {
            self.core.assert_invariants(self.check());
        }
    }
}

impl Engine for Arena {
    fn core(&self) -> &Core {
        &self.core
    }

    fn core_mut(&mut self) -> &mut Core {
        &mut self.core
    }

    /// The run ends after `round(duration / dt)` fixed steps.
    fn finished(&self) -> bool {
        self.core.steps >= self.total_steps
    }

    /// The step's phases (see the module docs) up to its decision point when
    /// a robot waits for an action from outside, or to the step's end.
    fn advance(&mut self) -> Progress {
        if self.stage == Stage::Start {
            self.through_decide();
            self.stage = Stage::Conflicts;
        }
        let core = &mut self.core;
        if !core.decisions.ready(&mut core.agents) {
            return Progress::Decide;
        }
        self.finish_step();
        self.stage = Stage::Start;
        Progress::Stepped
    }
}
