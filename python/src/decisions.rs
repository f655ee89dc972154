//! `broth._broth.DecisionRun`: a run whose `external` robots take their
//! actions from Python, one call per decision point. `broth.env` builds
//! the PettingZoo environment on it.
//!
//! After each advance Python asks, in two calls, for the deciding robots
//! with their observations (`broth::engine::Observation`, as a flat buffer
//! of float32) and for the cycles closed since the last advance, with
//! their rewards (the cycle a conflict closed, and any cut short by a
//! collision — the arena's preemption), computed by the learner's own code
//! (`learning.reward`, A0, window).

use crate::errors::broth_error;
use crate::run::result;
use crate::scenario::PyScenario;
use crate::simulation::picture;
use broth::engine::{Engine, Observation, Progress, Request};
use broth::env::Environment;
use broth::events::Cycle;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict};
use std::time::Instant;

/// Steps between checks for Ctrl-C while no robot decides.
const STEPS_PER_CHECK: u32 = 20_000;

/// A closed cycle as Python sees it.
fn cycle_dict<'py>(py: Python<'py>, c: &Cycle) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("action", c.action)?;
    d.set_item("a", c.a)?;
    d.set_item("p", c.p)?;
    d.set_item("n_a", c.n_a)?;
    d.set_item("preempted", c.preempted)?;
    d.set_item("start", c.start)?;
    d.set_item("end", c.end)?;
    d.set_item("ei", c.ei)?;
    d.set_item("aei", c.aei)?;
    d.set_item("reward", c.reward)?;
    Ok(d)
}

/// A run driven from Python at its decision points.
#[pyclass(module = "broth", name = "DecisionRun")]
pub struct DecisionRun {
    env: Environment,
    /// The robots whose actions come from Python, by id.
    external: Vec<u32>,
    /// The robots waiting now, in id order.
    waiting: Vec<Request>,
    /// Cycles each robot closed and has not been given yet, by robot id.
    pending: Vec<Vec<Cycle>>,
    /// Cycles given with a request that the cycle log has not shown yet:
    /// (robot, end time's bits).
    given: Vec<(u32, u64)>,
    /// Cycles of the log already looked at.
    seen: usize,
    /// Decisions answered so far.
    decisions: u64,
    wall: f64,
}

impl DecisionRun {
    /// Moves the cycles the log gained into the robots' pending lists,
    /// leaving out those already given with a request.
    fn absorb(&mut self) {
        let log = self.env.core().cycle_log().unwrap_or(&[]);
        let new = &log[self.seen.min(log.len())..];
        self.seen = log.len();
        for &c in new {
            let key = (c.robot.0, c.end.to_bits());
            if let Some(k) = self.given.iter().position(|g| *g == key) {
                self.given.swap_remove(k);
            } else if self.external.binary_search(&c.robot.0).is_ok() {
                self.pending[c.robot.idx()].push(c);
            }
        }
    }
}

#[pymethods]
impl DecisionRun {
    /// A run of `scenario` with `seed` (`None`: the scenario's own). Its
    /// selector, or a group's, must be `external`.
    #[new]
    #[pyo3(signature = (scenario, seed = None))]
    fn new(py: Python<'_>, scenario: PyRef<'_, PyScenario>, seed: Option<i64>) -> PyResult<Self> {
        let s = scenario.seeded(py, seed)?;
        if s.external_selector().is_none() {
            return Err(PyValueError::new_err(
                "no robot takes its actions from outside: set avoidance.selector = \"external\" \
                 (or a group's selector) for the robots the environment's policy drives",
            ));
        }
        let mut env = Environment::new(&s).map_err(|e| broth_error(py, e))?;
        env.keep_cycles(true);
        env.check_invariants(false);
        let external = env.external_robots().iter().map(|r| r.0).collect();
        let n = s.robots() as usize;
        Ok(DecisionRun {
            env,
            external,
            waiting: Vec::new(),
            pending: vec![Vec::new(); n],
            given: Vec::new(),
            seen: 0,
            decisions: 0,
            wall: 0.0,
        })
    }

    /// Runs on to the next decision point at which robots wait, or to the
    /// run's end, with the GIL released; True when robots wait.
    fn advance(&mut self, py: Python<'_>) -> PyResult<bool> {
        if !self.waiting.is_empty() {
            return Err(PyValueError::new_err(
                "robots are waiting for their actions; answer them first",
            ));
        }
        let clock = Instant::now();
        loop {
            let decide = py.detach(|| {
                for _ in 0..STEPS_PER_CHECK {
                    if self.env.finished() {
                        return false;
                    }
                    if self.env.advance() == Progress::Decide {
                        return true;
                    }
                }
                false
            });
            if decide || self.env.finished() {
                self.absorb();
                self.waiting = self.env.core().waiting().copied().collect();
                for req in &self.waiting {
                    if let Some(c) = req.closed {
                        self.given.push((c.robot.0, c.end.to_bits()));
                        self.pending[c.robot.idx()].push(c);
                    }
                }
                self.wall += clock.elapsed().as_secs_f64();
                return Ok(decide);
            }
            py.check_signals()?;
        }
    }

    /// The waiting robots' ids and their observations (float32, row by
    /// row, `len(OBSERVATION_FIELDS)` per robot).
    fn decision<'py>(&self, py: Python<'py>) -> (Vec<u32>, Bound<'py, PyBytes>) {
        let n = self.waiting.len();
        let mut ids = Vec::with_capacity(n);
        let mut obs = Vec::with_capacity(n * Observation::FIELDS.len() * 4);
        for req in &self.waiting {
            ids.push(req.robot.0);
            for x in self.env.observe(req).to_array() {
                obs.extend_from_slice(&(x as f32).to_le_bytes());
            }
        }
        (ids, PyBytes::new(py, &obs))
    }

    /// The robots that closed cycles since the last call, in id order, with
    /// the sum of those cycles' rewards and the last of them.
    #[allow(clippy::type_complexity)]
    fn rewards<'py>(
        &mut self,
        py: Python<'py>,
    ) -> PyResult<(Vec<u32>, Vec<f64>, Vec<Bound<'py, PyDict>>)> {
        let (mut ids, mut rewards, mut last) = (Vec::new(), Vec::new(), Vec::new());
        for &i in &self.external {
            let cycles = std::mem::take(&mut self.pending[i as usize]);
            if let Some(c) = cycles.last() {
                ids.push(i);
                rewards.push(cycles.iter().map(|c| c.reward).sum());
                last.push(cycle_dict(py, c)?);
            }
        }
        Ok((ids, rewards, last))
    }

    /// Gives the waiting robots their actions, in the order `decision`
    /// listed them. Refused as a whole, changing nothing, when an action is
    /// out of range or the count is wrong.
    fn answer(&mut self, actions: Vec<i64>) -> PyResult<()> {
        if self.waiting.is_empty() {
            return Err(PyValueError::new_err(
                "no robot is waiting for an action; the run is at its end or was not advanced",
            ));
        }
        if actions.len() != self.waiting.len() {
            return Err(PyValueError::new_err(format!(
                "{} actions for {} waiting robots",
                actions.len(),
                self.waiting.len()
            )));
        }
        let k = self.env.core().methods().len() as i64;
        let mut given = Vec::with_capacity(actions.len());
        for (req, &a) in self.waiting.iter().zip(&actions) {
            if !(0..k).contains(&a) {
                return Err(PyValueError::new_err(format!(
                    "robot {}: action {a} does not exist; the action set has {k} action(s), so it must be in 0..{k}",
                    req.robot.0
                )));
            }
            given.push((req.robot, a as u16));
        }
        self.env
            .answer(&given)
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        self.decisions += given.len() as u64;
        self.waiting.clear();
        Ok(())
    }

    /// The robots whose actions come from Python.
    #[getter]
    fn external(&self) -> Vec<u32> {
        self.external.clone()
    }

    /// The size of the action set.
    #[getter]
    fn n_actions(&self) -> usize {
        self.env.core().methods().len()
    }

    /// The action set, as the scenario writes it.
    #[getter]
    fn actions(&self) -> Vec<String> {
        self.env
            .core()
            .methods()
            .iter()
            .map(|m| m.to_string())
            .collect()
    }

    /// Simulated time, s.
    #[getter]
    fn time(&self) -> f64 {
        self.env.t()
    }

    /// Has the run reached its duration?
    #[getter]
    fn finished(&self) -> bool {
        self.env.finished()
    }

    /// Decisions answered so far.
    #[getter]
    fn decisions(&self) -> u64 {
        self.decisions
    }

    /// Letters placed so far (items brought home in the arena).
    #[getter]
    fn delivered(&self) -> u64 {
        let m = self.env.core().metrics();
        match m.yield_ {
            broth::metrics::Yield::Letters => m.letters_placed,
            broth::metrics::Yield::Items { collected } => collected,
        }
    }

    /// The run's tables (as `broth.run` returns them; the cycles table holds
    /// the cycles closed so far).
    fn result<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        result(py, &self.env, self.wall)
    }

    /// The snapshot of the world now, as SVG (`scale` px per unit; the
    /// default and bounds are `Simulation.svg`'s).
    #[pyo3(signature = (scale = None))]
    fn svg(&self, scale: Option<f64>) -> PyResult<String> {
        Ok(picture(&self.env, scale)?.to_svg())
    }
}

/// The names of an observation's entries, in order.
pub fn observation_fields() -> Vec<&'static str> {
    Observation::FIELDS.to_vec()
}
