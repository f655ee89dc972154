//! The environments a scenario can run in — the warehouse and the foraging
//! arena — as one closed set, and what every finished run offers the output
//! layer whatever its environment.
//!
//! Both environments run the same conflicts, cycles, avoidance methods,
//! selectors, learners and metrics collector; they differ in the world and
//! its step. `broth run`, the sweep runner and the tables see only
//! [`Environment`] and [`RunOutput`]; `broth replay` and `snapshot` still
//! build [`Simulation`] and [`Arena`] directly (they read each world's own
//! state for its pictures).

use crate::foraging::Arena;
use crate::learning::Learner;
use crate::metrics::Collector;
use crate::scenario::Scenario;
use crate::sim::{Cycle, Simulation};

/// What the tables read of a finished run.
pub trait RunOutput {
    /// The run's scenario.
    fn scenario(&self) -> &Scenario;
    /// The run's metrics.
    fn metrics(&self) -> &Collector;
    /// One learner per robot.
    fn learners(&self) -> &[Learner];
    /// Each robot's selector group.
    fn groups(&self) -> &[u32];
    /// The closed cycles, when the cycle log was kept.
    fn cycle_log(&self) -> Option<&[Cycle]>;
}

impl RunOutput for Simulation {
    fn scenario(&self) -> &Scenario {
        &self.scenario
    }
    fn metrics(&self) -> &Collector {
        &self.metrics
    }
    fn learners(&self) -> &[Learner] {
        &self.learners
    }
    fn groups(&self) -> &[u32] {
        &self.groups
    }
    fn cycle_log(&self) -> Option<&[Cycle]> {
        self.keep_cycles.then_some(self.cycle_log.as_slice())
    }
}

impl RunOutput for Arena {
    fn scenario(&self) -> &Scenario {
        &self.scenario
    }
    fn metrics(&self) -> &Collector {
        &self.metrics
    }
    fn learners(&self) -> &[Learner] {
        &self.learners
    }
    fn groups(&self) -> &[u32] {
        &self.groups
    }
    fn cycle_log(&self) -> Option<&[Cycle]> {
        self.keep_cycles.then_some(self.cycle_log.as_slice())
    }
}

/// A run in progress, in the environment its scenario chose.
pub enum Environment {
    Warehouse(Box<Simulation>),
    Foraging(Box<Arena>),
}

/// Calls `$body` with `$x` bound to the run, whichever environment it is.
macro_rules! each {
    ($self:expr, $x:ident => $body:expr) => {
        match $self {
            Environment::Warehouse($x) => $body,
            Environment::Foraging($x) => $body,
        }
    };
}

impl Environment {
    /// Builds the initial state: the arena when the scenario has a
    /// `[foraging]` table, the warehouse otherwise.
    pub fn new(s: &Scenario) -> Result<Environment, String> {
        Ok(match s.foraging {
            Some(_) => Environment::Foraging(Box::new(Arena::new(s)?)),
            None => Environment::Warehouse(Box::new(Simulation::new(s))),
        })
    }

    /// Runs the warehouse's decide phase on `threads` threads (see
    /// [`Simulation::set_threads`]); the arena steps on the calling thread
    /// whatever the number. Results do not depend on it.
    pub fn set_threads(&mut self, threads: usize) -> Result<(), String> {
        match self {
            Environment::Warehouse(x) => x.set_threads(threads),
            Environment::Foraging(_) if threads == 0 => {
                Err("the number of threads must be at least 1".into())
            }
            Environment::Foraging(_) => Ok(()),
        }
    }

    /// Keeps the cycle log (for the `cycles` table).
    pub fn keep_cycles(&mut self, keep: bool) {
        each!(self, x => x.keep_cycles = keep)
    }

    /// Checks invariants after every step (on by default in debug builds).
    pub fn check_invariants(&mut self, check: bool) {
        each!(self, x => x.check_invariants = check)
    }

    /// Keeps a time series in bins of `width` s (for the `series` table).
    pub fn keep_series(&mut self, width: f64) {
        each!(self, x => x.metrics.keep_series(width))
    }

    /// The run's length in the units [`Environment::run`] reports progress
    /// in: milliseconds of simulated time.
    pub fn progress_total(&self) -> u64 {
        (self.scenario().duration * 1000.0).round() as u64
    }

    /// Steps taken.
    pub fn steps(&self) -> u64 {
        each!(self, x => x.steps)
    }

    /// Simulated time, s.
    pub fn t(&self) -> f64 {
        each!(self, x => x.t)
    }

    /// One time step.
    pub fn step(&mut self) {
        each!(self, x => x.step())
    }

    /// Runs to the end, calling `progress(ms_done)` (milliseconds of
    /// simulated time) now and then.
    pub fn run(&mut self, mut progress: impl FnMut(u64) + Send) {
        match self {
            Environment::Warehouse(x) => x.run(progress),
            Environment::Foraging(x) => {
                let dt = x.scenario.dt;
                x.run(|steps| progress((steps as f64 * dt * 1000.0) as u64))
            }
        }
    }
}

impl RunOutput for Environment {
    fn scenario(&self) -> &Scenario {
        each!(self, x => x.scenario())
    }
    fn metrics(&self) -> &Collector {
        each!(self, x => x.metrics())
    }
    fn learners(&self) -> &[Learner] {
        each!(self, x => RunOutput::learners(x.as_ref()))
    }
    fn groups(&self) -> &[u32] {
        each!(self, x => RunOutput::groups(x.as_ref()))
    }
    fn cycle_log(&self) -> Option<&[Cycle]> {
        each!(self, x => RunOutput::cycle_log(x.as_ref()))
    }
}
