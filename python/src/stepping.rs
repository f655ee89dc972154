//! Advancing a run from Python: in slices of steps with the GIL released,
//! checking for signals (Ctrl-C) between slices, so other Python threads
//! run meanwhile and an interrupt stops the run within a slice.
//!
//! A slice is sized to take about [`SLICE`] of wall time, whatever the
//! world's size. The steps taken are the steps the run takes in one go:
//! where it stops between slices changes nothing.

use broth::engine::Engine;
use broth::env::Environment;
use pyo3::prelude::*;
use std::time::{Duration, Instant};

/// The wall time a slice aims at.
const SLICE: Duration = Duration::from_millis(50);
/// Steps in the first slice.
const FIRST_SLICE: u64 = 64;

/// Whether the run has reached its duration.
pub fn finished(env: &Environment) -> bool {
    env.finished()
}

/// How far to go.
#[derive(Debug, Clone, Copy)]
pub enum Goal {
    /// Until simulated time reaches this, s (or the run its end).
    Time(f64),
    /// This many more steps (or fewer, at the end of the run).
    Steps(u64),
}

/// Steps `env` toward `goal`; returns the steps taken. Raises what
/// `check_signals` raises (`KeyboardInterrupt` on Ctrl-C) between slices,
/// leaving the run where that slice ended.
pub fn advance(py: Python<'_>, env: &mut Environment, goal: Goal) -> PyResult<u64> {
    let start = env.steps();
    let mut slice = FIRST_SLICE;
    loop {
        let done = env.steps() - start;
        let left = match goal {
            Goal::Steps(n) => n - done,
            Goal::Time(_) => u64::MAX,
        };
        let until = match goal {
            Goal::Time(t) => t,
            Goal::Steps(_) => f64::INFINITY,
        };
        if left == 0 || finished(env) || env.t() >= until - 1e-9 {
            return Ok(done);
        }
        let n = slice.min(left);
        let clock = Instant::now();
        py.detach(|| {
            for _ in 0..n {
                if finished(env) || env.t() >= until - 1e-9 {
                    break;
                }
                env.step();
            }
        });
        py.check_signals()?;
        // Aim the next slice at SLICE of wall time, changing by at most 4x.
        let took = clock.elapsed().as_secs_f64().max(1e-6);
        let aim = slice as f64 * SLICE.as_secs_f64() / took;
        slice = (aim.clamp(slice as f64 / 4.0, slice as f64 * 4.0) as u64).max(1);
    }
}
