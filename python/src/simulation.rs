//! `broth.Simulation`: a run driven step by step from Python, with the
//! robots as a DataFrame, the metrics so far, and the snapshot picture.

use crate::arrow::to_polars;
use crate::errors::broth_error;
use crate::run::{RunOptions, result, start};
use crate::scenario::PyScenario;
use crate::stepping::{Goal, advance, finished};
use crate::values::value_to_py;
use broth::env::{Environment, RunOutput};
use broth::foraging::State;
use broth::output::DataFrame;
use broth::output::tables::WALL_CLOCK_METRICS;
use broth::render::frame::stage_name;
use broth::render::{Frame, Scene, arena, still};
use broth::scenario::Scenario;
use broth::world::Mode;
use polars::prelude::{Column, NamedFrom, Series};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::time::Instant;

/// The largest `scale` a picture takes, px per unit (as `broth snapshot`).
const MAX_SCALE: f64 = 50.0;

/// A run in progress, advanced from Python.
///
/// `Simulation(scenario, seed=None, *, cycles=False, series=None,
/// threads=1)` builds the run at time 0 exactly as `broth.run` does;
/// `step(n)` and `run_until(t)` advance it with the GIL released (Ctrl-C
/// stops them between slices, leaving the run where it got to). Stepped to
/// its end, `result()` holds the tables `broth.run` returns.
#[pyclass(module = "broth", name = "Simulation")]
pub struct PySimulation {
    env: Environment,
    scenario: Scenario,
    /// Wall time spent stepping, s.
    wall: f64,
}

impl PySimulation {
    fn go(&mut self, py: Python<'_>, goal: Goal) -> PyResult<u64> {
        let clock = Instant::now();
        let taken = advance(py, &mut self.env, goal);
        self.wall += clock.elapsed().as_secs_f64();
        taken
    }

    /// The running method's action index and canonical text.
    fn method(&self, action: Option<u16>) -> (Option<u32>, Option<String>) {
        let text = action.and_then(|a| {
            self.scenario
                .avoidance()
                .actions
                .get(usize::from(a))
                .map(|m| m.canonical())
        });
        (action.map(u32::from), text)
    }

    /// The robots' state as a table.
    fn robot_table(&self) -> Result<DataFrame, String> {
        let t = self.env.t();
        let mut c = RobotColumns::default();
        match &self.env {
            Environment::Warehouse(sim) => {
                for (i, r) in sim.world().robots.iter().enumerate() {
                    let action = match &r.mode {
                        Mode::Avoidance(a) => Some(a.action),
                        Mode::Program => None,
                    };
                    c.push(
                        i,
                        (r.pos.x, r.pos.y),
                        r.heading.y.atan2(r.heading.x),
                        r.speed,
                        t < r.blocked_until,
                        r.task.kind().map_or("idle", |k| k.name()),
                        Some(stage_name(r.stage())),
                        self.method(action),
                        r.carrying.is_some(),
                    );
                }
            }
            Environment::Foraging(a) => {
                for (i, b) in a.bots().iter().enumerate() {
                    let task = match b.state {
                        State::Wander => "wander",
                        State::GoHome => "go_home",
                    };
                    c.push(
                        i,
                        (b.pos.x, b.pos.y),
                        b.theta,
                        b.speed,
                        t < b.blocked_until,
                        task,
                        None,
                        self.method(b.avoiding.map(|x| x.action)),
                        b.carrying(),
                    );
                }
            }
        }
        c.frame()
    }
}

/// The snapshot at `scale` px per unit (default: `broth snapshot`'s).
pub fn picture(env: &Environment, scale: Option<f64>) -> PyResult<broth::render::Picture> {
    if let Some(s) = scale
        && !(s > 0.0 && s <= MAX_SCALE)
    {
        return Err(PyValueError::new_err(format!(
            "scale {s}: allowed 0 < scale <= {MAX_SCALE} px per unit"
        )));
    }
    Ok(match env {
        Environment::Warehouse(sim) => still::picture(
            &Scene::of(sim),
            &Frame::capture(sim),
            scale.unwrap_or(still::DEFAULT_SCALE),
            None,
        ),
        Environment::Foraging(a) => arena::picture(a, scale.unwrap_or(arena::DEFAULT_SCALE)),
    })
}

/// The columns of `Simulation.robots()`.
#[derive(Default)]
struct RobotColumns {
    id: Vec<u32>,
    x: Vec<f64>,
    y: Vec<f64>,
    heading: Vec<f64>,
    speed: Vec<f64>,
    mode: Vec<&'static str>,
    blocked: Vec<bool>,
    task: Vec<&'static str>,
    stage: Vec<Option<&'static str>>,
    action: Vec<Option<u32>>,
    method: Vec<Option<String>>,
    loaded: Vec<bool>,
}

impl RobotColumns {
    #[allow(clippy::too_many_arguments)]
    fn push(
        &mut self,
        id: usize,
        (x, y): (f64, f64),
        heading: f64,
        speed: f64,
        blocked: bool,
        task: &'static str,
        stage: Option<&'static str>,
        (action, method): (Option<u32>, Option<String>),
        loaded: bool,
    ) {
        self.id.push(id as u32);
        self.x.push(x);
        self.y.push(y);
        self.heading.push(heading);
        self.speed.push(speed);
        self.mode.push(if action.is_some() {
            "avoidance"
        } else {
            "program"
        });
        self.blocked.push(blocked);
        self.task.push(task);
        self.stage.push(stage);
        self.action.push(action);
        self.method.push(method);
        self.loaded.push(loaded);
    }

    fn frame(self) -> Result<DataFrame, String> {
        let col = |s: Series| Column::from(s);
        DataFrame::new_infer_height(vec![
            col(Series::new("id".into(), self.id)),
            col(Series::new("x".into(), self.x)),
            col(Series::new("y".into(), self.y)),
            col(Series::new("heading".into(), self.heading)),
            col(Series::new("speed".into(), self.speed)),
            col(Series::new("mode".into(), self.mode)),
            col(Series::new("blocked".into(), self.blocked)),
            col(Series::new("task".into(), self.task)),
            col(Series::new("stage".into(), self.stage)),
            col(Series::new("action".into(), self.action)),
            col(Series::new("method".into(), self.method)),
            col(Series::new("loaded".into(), self.loaded)),
        ])
        .map_err(|e| e.to_string())
    }
}

#[pymethods]
impl PySimulation {
    #[new]
    #[pyo3(
        signature = (scenario, seed = None, *, cycles = false, series = None, threads = Some(1)),
        text_signature = "(scenario, seed=None, *, cycles=False, series=None, threads=1)"
    )]
    fn new(
        py: Python<'_>,
        scenario: PyRef<'_, PyScenario>,
        seed: Option<i64>,
        cycles: bool,
        series: Option<f64>,
        threads: Option<i64>,
    ) -> PyResult<Self> {
        let o = RunOptions {
            cycles,
            series,
            threads,
        };
        let (scenario, env) = start(py, &scenario, seed, &o)?;
        Ok(PySimulation {
            env,
            scenario,
            wall: 0.0,
        })
    }

    /// Takes `n` steps (fewer at the end of the run); returns how many.
    #[pyo3(signature = (n = 1))]
    fn step(&mut self, py: Python<'_>, n: i64) -> PyResult<u64> {
        let n = u64::try_from(n)
            .map_err(|_| PyValueError::new_err(format!("n {n}: the number of steps is >= 0")))?;
        self.go(py, Goal::Steps(n))
    }

    /// Steps until simulated time `t`, s (or the end of the run); returns
    /// the steps taken. A time already passed takes none.
    fn run_until(&mut self, py: Python<'_>, t: f64) -> PyResult<u64> {
        if t.is_nan() {
            return Err(PyValueError::new_err("t is NaN: give a time in seconds"));
        }
        self.go(py, Goal::Time(t))
    }

    /// Simulated time, s.
    #[getter]
    fn time(&self) -> f64 {
        self.env.t()
    }

    /// Steps taken.
    #[getter]
    fn steps(&self) -> u64 {
        self.env.steps()
    }

    /// Whether the run has reached its duration.
    #[getter]
    fn finished(&self) -> bool {
        finished(&self.env)
    }

    /// The run's length, s.
    #[getter]
    fn duration(&self) -> f64 {
        self.scenario.duration()
    }

    /// The run's seed.
    #[getter]
    fn seed(&self) -> u64 {
        self.scenario.seed()
    }

    /// The run's scenario (with its seed).
    #[getter]
    fn scenario(&self) -> PyScenario {
        PyScenario {
            inner: self.scenario.clone(),
        }
    }

    /// Wall time spent stepping so far, s.
    #[getter]
    fn wall_seconds(&self) -> f64 {
        self.wall
    }

    /// One row per robot, now: `id`, position `x`, `y` (u; cm in the
    /// arena), `heading` (rad, from +x), `speed` (per s), `mode`
    /// (`program` or `avoidance`), `blocked` (standing after a collision),
    /// `task` (`deliver`, `refill`, `store`, `park`, `idle`; in the arena
    /// `wander` or `go_home`), `stage` (the warehouse task's stage),
    /// `action` and `method` (the running avoidance method: its index in
    /// the action set and its text; null in program mode), `loaded`
    /// (carrying a bucket, or an item in the arena).
    fn robots<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let table = self.robot_table().map_err(|e| broth_error(py, e))?;
        to_polars(py, table)
    }

    /// The run's metrics so far, `{name: value}`: the metric columns of the
    /// `runs` table, over the measured window up to now.
    fn metrics<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (k, v) in self.env.metrics().run_metrics(self.wall) {
            if !WALL_CLOCK_METRICS.contains(&k.as_str()) {
                d.set_item(k, value_to_py(py, &v)?)?;
            }
        }
        Ok(d)
    }

    /// The cycles still open now, as (robot, start, action): each robot's
    /// last conflict, whose P still runs. At the end of a run these are
    /// the actions its `cycles` table does not hold.
    fn open_cycles(&self) -> Vec<(u32, f64, u16)> {
        (self.env.open_cycles().iter())
            .map(|(r, c)| (r.0, c.start, c.action))
            .collect()
    }

    /// The run's tables now, as `broth.run` returns them at the end.
    fn result<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        result(py, &self.env, self.wall)
    }

    /// The snapshot `broth snapshot` draws, as SVG text, at `scale` px
    /// per unit (default 3 in the warehouse, 6 in the arena).
    #[pyo3(signature = (scale = None))]
    fn svg(&self, scale: Option<f64>) -> PyResult<String> {
        Ok(picture(&self.env, scale)?.to_svg())
    }

    /// The snapshot, for Jupyter.
    fn _repr_svg_(&self) -> PyResult<String> {
        self.svg(None)
    }

    fn __repr__(&self) -> String {
        format!(
            "<broth.Simulation {:?} seed {}: t = {:.2} s of {} s, {} steps, {} robots>",
            self.scenario.name(),
            self.scenario.seed(),
            self.env.t(),
            self.scenario.duration(),
            self.env.steps(),
            self.scenario.robots()
        )
    }
}
