//! The environments a scenario can run in — the warehouse and the foraging
//! arena — as one closed set, and what every finished run offers the output
//! layer whatever its environment.
//!
//! Both environments are built on the engine core (`engine`): the same
//! conflicts, cycles, decision point, avoidance methods, selectors,
//! learners and metrics collector; they differ in the world and its step.
//! The CLI, the sweep runner and the tables see only [`Environment`] (an
//! [`Engine`]) and [`RunOutput`]; the pictures read each world's own state
//! through [`Environment::world`].

pub use crate::engine::ThreadsError;
use crate::engine::{Core, Engine, Observation, Progress, Request};
use crate::foraging::Arena;
use crate::learning::Learner;
use crate::metrics::Collector;
use crate::scenario::{Scenario, Setting};
use crate::sim::{Cycle, Simulation};
use crate::world::RobotId;
use crate::world::robot::OpenCycle;

/// What the tables read of a finished run: the engine core's record,
/// whatever the environment.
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

impl<E: Engine + ?Sized> RunOutput for E {
    fn scenario(&self) -> &Scenario {
        self.core().scenario()
    }
    fn metrics(&self) -> &Collector {
        self.core().metrics()
    }
    fn learners(&self) -> &[Learner] {
        self.core().learners()
    }
    fn groups(&self) -> &[u32] {
        self.core().groups()
    }
    fn cycle_log(&self) -> Option<&[Cycle]> {
        self.core().cycle_log()
    }
}

/// A run in progress, in the environment its scenario chose.
pub enum Environment {
    Warehouse(Box<Simulation>),
    Foraging(Box<Arena>),
}

/// Which world an environment runs, to read its own state (for pictures).
pub enum World<'a> {
    Warehouse(&'a Simulation),
    Foraging(&'a Arena),
}

/// Why an environment could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EnvError {
    /// The arena cannot be built (its layout does not fit its table).
    #[error(transparent)]
    Arena(#[from] crate::foraging::ArenaError),
    /// A number of threads that cannot be had.
    #[error(transparent)]
    Threads(#[from] ThreadsError),
    /// A run with no program to answer its decision points.
    #[error(
        "{key} = \"external\": its robots take their actions from a program that drives the run through its decision points (the library's `Engine::advance` and `Engine::answer`); `broth run`, `replay`, `snapshot` and sweeps run built-in selectors only"
    )]
    External { key: String },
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
    pub fn new(s: &Scenario) -> Result<Environment, EnvError> {
        Ok(match s.setting() {
            Setting::Arena { .. } => Environment::Foraging(Box::new(Arena::new(s)?)),
            Setting::Warehouse { .. } => Environment::Warehouse(Box::new(Simulation::new(s))),
        })
    }

    /// [`Environment::new`] for a run that nobody drives from outside (the
    /// command line, a sweep): refused when a selector is `external`.
    pub fn unattended(s: &Scenario) -> Result<Environment, EnvError> {
        if let Some(key) = s.external_selector() {
            return Err(EnvError::External { key });
        }
        Environment::new(s)
    }

    /// What a robot waiting at a decision point senses.
    pub fn observe(&self, req: &Request) -> Observation {
        each!(self, x => x.observe(req))
    }

    /// The cycles still open (a robot's last conflict, its P still
    /// running), by robot: at the end of a run, the actions the cycle log
    /// does not hold.
    pub fn open_cycles(&self) -> Vec<(RobotId, OpenCycle)> {
        let open = |i: usize, c: &Option<OpenCycle>| c.map(|c| (RobotId(i as u32), c));
        match self {
            Environment::Warehouse(x) => (x.world().robots.iter().enumerate())
                .filter_map(|(i, r)| open(i, &r.cycle))
                .collect(),
            Environment::Foraging(x) => (x.bots().iter().enumerate())
                .filter_map(|(i, b)| open(i, &b.cycle))
                .collect(),
        }
    }

    /// The robots whose actions come from outside (policy `external`).
    pub fn external_robots(&self) -> Vec<RobotId> {
        (self.core().learners().iter().enumerate())
            .filter(|(_, l)| l.policy == crate::learning::Policy::External)
            .map(|(i, _)| RobotId(i as u32))
            .collect()
    }

    /// The world, to read its own state.
    pub fn world(&self) -> World<'_> {
        match self {
            Environment::Warehouse(x) => World::Warehouse(x),
            Environment::Foraging(x) => World::Foraging(x),
        }
    }

    /// Runs the warehouse's decide phase on `threads` threads (see
    /// [`Simulation::set_threads`]); the arena steps on the calling thread
    /// whatever the number. Results do not depend on it.
    pub fn set_threads(&mut self, threads: usize) -> Result<(), EnvError> {
        match self {
            Environment::Warehouse(x) => Ok(x.set_threads(threads)?),
            Environment::Foraging(_) if threads == 0 => Err(ThreadsError::None.into()),
            Environment::Foraging(_) => Ok(()),
        }
    }

    /// Keeps the cycle log (for the `cycles` table).
    pub fn keep_cycles(&mut self, keep: bool) {
        self.core_mut().keep_cycles(keep)
    }

    /// Checks invariants after every step (on by default in debug builds).
    pub fn check_invariants(&mut self, check: bool) {
        self.core_mut().check_invariants(check)
    }

    /// Keeps a time series in bins of `width` s (for the `series` table).
    pub fn keep_series(&mut self, width: f64) {
        self.core_mut().metrics_mut().keep_series(width)
    }

    /// The run's length in the units [`Environment::run`] reports progress
    /// in: milliseconds of simulated time.
    pub fn progress_total(&self) -> u64 {
        (self.core().scenario().duration() * 1000.0).round() as u64
    }

    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.core().steps()
    }

    /// Simulated time, s.
    pub fn t(&self) -> f64 {
        self.core().t()
    }
}

impl Engine for Environment {
    fn core(&self) -> &Core {
        each!(self, x => x.core())
    }
    fn core_mut(&mut self) -> &mut Core {
        each!(self, x => x.core_mut())
    }
    fn advance(&mut self) -> Progress {
        each!(self, x => x.advance())
    }
    fn finished(&self) -> bool {
        each!(self, x => x.finished())
    }
    /// The warehouse runs on its threads ([`Simulation`]'s `run`).
    fn run(&mut self, progress: impl FnMut(u64) + Send) {
        each!(self, x => x.run(progress))
    }
}
