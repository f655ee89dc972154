//! The bounds on the options of a run and a sweep that are not scenario
//! keys: thread counts and the bin width of the `series` table.
//!
//! Every front end (the `broth` binary, the Python package) checks its
//! options here, naming them its own way (`--threads`, `threads=`).

use crate::scenario::Scenario;

/// How many threads a thread option may ask for, per core this process
/// may use: more only adds switching between them (and 65,536 of them take
/// minutes to start).
pub const THREADS_PER_CORE: usize = 4;

/// The most bins a `series` table may have over a run (each bin is a row,
/// held in memory during the run).
pub const MAX_SERIES_BINS: f64 = 1_000_000.0;

/// Cores this process may use (1 when unknown).
pub fn cores() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// Checks a thread count named `name` (a run's threads, a sweep's jobs or
/// threads per run): at least 1 and at most [`THREADS_PER_CORE`] times the
/// cores; `None` means all cores.
pub fn check_threads(name: &str, asked: Option<usize>) -> Result<usize, String> {
    let cores = cores();
    let max = cores * THREADS_PER_CORE;
    match asked {
        None => Ok(cores),
        Some(0) => Err(format!("{name} must be at least 1")),
        Some(n) if n > max => Err(format!(
            "{name} {n}: at most {max} ({THREADS_PER_CORE} per core, and this machine lets broth use {cores} cores)"
        )),
        Some(n) => Ok(n),
    }
}

/// Checks the bin width `w` of a `series` table, named `name`: at least
/// one time step `dt`, and at most [`MAX_SERIES_BINS`] bins over a run of
/// `duration` s.
pub fn check_series(name: &str, w: f64, dt: f64, duration: f64) -> Result<f64, String> {
    if !(w.is_finite() && w >= dt) {
        return Err(format!(
            "{name} {w}: the bin width must be a number of seconds >= the time step dt = {dt} s"
        ));
    }
    let bins = (duration / w).ceil();
    if bins > MAX_SERIES_BINS {
        return Err(format!(
            "{name} {w}: {bins:.0} bins over the {duration} s run; at most {MAX_SERIES_BINS:.0} are allowed: use bins of at least {} s",
            duration / MAX_SERIES_BINS
        ));
    }
    Ok(w)
}

/// The longest run of a sweep plan, s: the scenario's `duration`, or the
/// largest value of a `duration` axis. It sets the number of `series` bins.
pub fn longest_duration(base: &Scenario) -> f64 {
    match base.sweep().get("duration") {
        Some(values) => values
            .iter()
            .filter_map(|v| v.as_float().or(v.as_integer().map(|i| i as f64)))
            .fold(base.duration(), f64::max),
        None => base.duration(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thread_counts_are_bounded_by_the_cores() {
        let max = cores() * THREADS_PER_CORE;
        assert_eq!(check_threads("--jobs", None), Ok(cores()));
        assert_eq!(check_threads("--jobs", Some(1)), Ok(1));
        assert_eq!(check_threads("--jobs", Some(max)), Ok(max));
        assert_eq!(
            check_threads("jobs", Some(0)),
            Err("jobs must be at least 1".to_string())
        );
        let err = check_threads("--threads", Some(max + 1)).unwrap_err();
        assert!(
            err.starts_with(&format!("--threads {}: at most {max}", max + 1)),
            "{err}"
        );
    }

    #[test]
    fn series_bins_are_at_least_a_step_and_at_most_a_million() {
        assert_eq!(check_series("series", 10.0, 0.1, 600.0), Ok(10.0));
        for bad in [0.05, f64::NAN, f64::INFINITY, -1.0] {
            let err = check_series("series", bad, 0.1, 600.0).unwrap_err();
            assert!(err.contains(">= the time step dt = 0.1 s"), "{err}");
        }
        let err = check_series("--series", 0.0001, 0.0001, 1000.0).unwrap_err();
        assert!(err.contains("10000000 bins over the 1000 s run"), "{err}");
    }

    #[test]
    fn the_longest_run_of_a_plan_counts_a_duration_axis() {
        let s = Scenario::default();
        assert_eq!(longest_duration(&s), s.duration());
        let axes = [(
            "duration".to_string(),
            vec![toml::Value::Integer(900), toml::Value::Float(30.0)],
        )];
        let s = s.with_plan(s.seeds().clone(), axes.into_iter().collect());
        assert_eq!(longest_duration(&s), 900.0);
    }
}
