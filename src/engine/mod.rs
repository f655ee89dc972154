//! The engine core both environments are built on: the run's state that
//! is not its world ([`Core`]: scenario, action set, agents, clock, events,
//! metrics, the cycle log, the decision point), the RNG tree ([`rng`]), the
//! robots as decision makers ([`Agents`]: learners, groups, streams), the
//! conflict → method → cycle lifecycle's shared steps ([`close_cycle`],
//! [`open_cycle`], [`Decisions`]), and the run loop ([`Engine`]).
//!
//! The warehouse (`sim`) and the arena (`foraging`) supply their world,
//! sensing, motion and tasks; each step of either runs its phases up to its
//! decision point, where the robots that met a conflict wait for an
//! action ([`decisions`]), then on to its end. [`Engine::advance`] stops at
//! a decision point only when a robot's action must come from outside
//! (its policy is `external`); answering it ([`Engine::answer`]) and
//! advancing again resume the step.

mod agents;
mod broken;
pub mod decisions;
pub mod rng;

pub use agents::{Agents, close_cycle, open_cycle};
pub use broken::{Broken, ThreadsError};
pub use decisions::{DecisionError, Decisions, Observation, Occasion, Request};

use crate::avoidance::Method;
use crate::events::{Cycle, Event};
use crate::learning::Learner;
use crate::metrics::Collector;
use crate::scenario::Scenario;
use crate::world::RobotId;

/// A run's state that is not its world.
pub struct Core {
    pub(crate) scenario: Scenario,
    /// The action set.
    pub(crate) methods: Vec<Method>,
    pub(crate) agents: Agents,
    /// Simulated time at the start of the next step, s.
    pub(crate) t: f64,
    /// Steps taken.
    pub(crate) steps: u64,
    pub(crate) metrics: Collector,
    /// Events of the current step (drained into the metrics each step).
    pub(crate) events: Vec<Event>,
    /// Closed cycles, kept when `keep_cycles` is set.
    pub(crate) cycle_log: Vec<Cycle>,
    pub(crate) keep_cycles: bool,
    /// Check invariants after every step (default: on in debug builds).
    pub(crate) check_invariants: bool,
    pub(crate) decisions: Decisions,
}

impl Core {
    /// The state of a run of `n` robots at time 0, with its collector.
    pub(crate) fn new(s: &Scenario, n: usize, metrics: Collector) -> Core {
        Core {
            scenario: s.clone(),
            methods: s.avoidance().actions.clone(),
            agents: Agents::new(s, n),
            t: 0.0,
            steps: 0,
            metrics,
            events: Vec::new(),
            cycle_log: Vec::new(),
            keep_cycles: false,
            check_invariants: cfg!(debug_assertions),
            decisions: Decisions::default(),
        }
    }

    /// The run's scenario.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// The action set.
    pub fn methods(&self) -> &[Method] {
        &self.methods
    }

    /// One learner per robot.
    pub fn learners(&self) -> &[Learner] {
        &self.agents.learners
    }

    /// Each robot's selector group: index into `avoidance.groups`, or
    /// `groups.len()` for robots on the default selector.
    pub fn groups(&self) -> &[u32] {
        &self.agents.groups
    }

    /// Simulated time at the start of the next step, s.
    pub fn t(&self) -> f64 {
        self.t
    }

    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// The run's metrics so far.
    pub fn metrics(&self) -> &Collector {
        &self.metrics
    }

    /// The run's metrics, to ask for a time series.
    pub fn metrics_mut(&mut self) -> &mut Collector {
        &mut self.metrics
    }

    /// The closed cycles, when the cycle log is kept.
    pub fn cycle_log(&self) -> Option<&[Cycle]> {
        self.keep_cycles.then_some(self.cycle_log.as_slice())
    }

    /// The cycles closed since the last call (when the cycle log is kept),
    /// taken out of the log.
    pub fn take_cycles(&mut self) -> Vec<Cycle> {
        std::mem::take(&mut self.cycle_log)
    }

    /// Keeps the cycle log (for the `cycles` table).
    pub fn keep_cycles(&mut self, keep: bool) {
        self.keep_cycles = keep;
    }

    /// Checks invariants after every step (on by default in debug builds).
    pub fn check_invariants(&mut self, check: bool) {
        self.check_invariants = check;
    }

    /// Is invariant checking on?
    pub fn checks_invariants(&self) -> bool {
        self.check_invariants
    }

    /// The robots waiting for an action from outside (empty unless
    /// [`Engine::advance`] returned [`Progress::Decide`]).
    pub fn waiting(&self) -> impl Iterator<Item = &Request> {
        self.decisions.waiting()
    }

    /// Has the run reached its duration?
    pub fn finished(&self) -> bool {
        self.t >= self.scenario.duration()
    }

    /// The step's events into the metrics (and the cycle log when kept).
    pub(crate) fn drain_events(&mut self) {
        drain_events(
            &mut self.events,
            &mut self.metrics,
            &mut self.cycle_log,
            self.keep_cycles,
        );
    }

    /// Panics with the step and the time when an invariant check after a
    /// step failed.
    pub(crate) fn assert_invariants(&self, checked: Result<(), Broken>) {
        if let Err(e) = checked {
            panic!(
                "invariant broken after step {} (t = {:.2} s): {e}",
                self.steps, self.t
            );
        }
    }
}

/// A step's events into the metrics, and closed cycles into the log when
/// it is kept (borrowing the parts one by one, for a step that holds the
/// rest of its core).
pub(crate) fn drain_events(
    events: &mut Vec<Event>,
    metrics: &mut Collector,
    cycle_log: &mut Vec<Cycle>,
    keep_cycles: bool,
) {
    for e in events.drain(..) {
        metrics.on_event(&e);
        if let (true, Event::CycleEnd(c)) = (keep_cycles, &e) {
            cycle_log.push(*c);
        }
    }
}

/// Where [`Engine::advance`] left the step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Progress {
    /// The step ended.
    Stepped,
    /// The step stopped at a decision point: some robots wait for an action
    /// from outside ([`Core::waiting`]); [`Engine::answer`] them, then
    /// advance again.
    Decide,
}

/// An environment's step over the shared core.
pub trait Engine {
    /// The run's state that is not its world.
    fn core(&self) -> &Core;

    /// The same, to change its settings.
    fn core_mut(&mut self) -> &mut Core;

    /// Runs the current step on to its next decision point at which a
    /// robot waits for an action from outside, or to the step's end.
    fn advance(&mut self) -> Progress;

    /// Has the run reached its duration?
    fn finished(&self) -> bool {
        self.core().finished()
    }

    /// Gives the waiting robots their actions ([`Decisions::answer`]); the
    /// next [`Engine::advance`] goes on with them.
    fn answer(&mut self, actions: &[(RobotId, u16)]) -> Result<(), DecisionError> {
        let core = self.core_mut();
        let n = core.methods.len() as u16;
        core.decisions.answer(actions, n)
    }

    /// One whole step. Every robot's action must come from its built-in
    /// learner: a run with `external` robots steps by [`Engine::advance`].
    fn step(&mut self) {
        if self.advance() == Progress::Decide {
            panic!(
                "robots {:?} wait for an action from outside; step this run with advance and answer",
                self.core().waiting().map(|r| r.robot.0).collect::<Vec<_>>()
            );
        }
    }

    /// Steps until simulated time `until` (or the end of the run).
    fn run_until(&mut self, until: f64) {
        while !self.finished() && self.core().t < until - 1e-9 {
            self.step();
        }
    }

    /// Runs to the end, calling `progress(ms_done)` (milliseconds of
    /// simulated time) every 1000 steps and at the end.
    fn run(&mut self, progress: impl FnMut(u64) + Send) {
        self.run_here(progress)
    }

    /// [`Engine::run`] on the calling thread.
    fn run_here(&mut self, mut progress: impl FnMut(u64)) {
        while !self.finished() {
            self.step();
            if self.core().steps.is_multiple_of(1000) {
                progress((self.core().t * 1000.0) as u64);
            }
        }
        progress((self.core().scenario.duration() * 1000.0).round() as u64);
    }
}
