//! Metrics collected from events and per-step states over the measurement
//! window [warmup, duration], and an optional time series over the whole run.
//!
//! Definitions: *letters placed* counts letters put into words in the window;
//! *coordination overhead* CO = Σ_i (time robot i spent in avoidance in the
//! window) / window length (Def. 1, Eq. 3); *Σ EI* is the sum over robots of
//! each robot's mean EI over its cycles closed in the window (the paper's
//! EI_tot). *Diversity* is the mean, over pairs of robots that spent time
//! in avoidance, of the total-variation distance between their
//! distributions of avoidance time over actions: 0 when every robot mixes
//! its actions in the same proportions (a homogeneous swarm, or every robot
//! on the same random mix), 1 when every pair uses disjoint actions; a
//! population mix of two fixed halves gives about 0.5. A cycle belongs to the window in which it closes; cycles still
//! open at the end of the run are not counted.

use crate::events::{Cycle, Event};
use crate::learning::Learner;
use crate::scenario::Scenario;
use crate::world::{Mode, TaskKind, World};

mod value;

pub use value::Value;

/// Per-action statistics of one robot.
#[derive(Debug, Clone, Default)]
pub struct ActionStats {
    pub cycles: u64,
    /// Σ A, s.
    pub sum_a: f64,
    /// Σ P, s.
    pub sum_p: f64,
    pub sum_ei: f64,
    pub sum_aei: f64,
    pub sum_reward: f64,
}

/// Everything measured about one robot.
#[derive(Debug, Clone, Default)]
pub struct RobotStats {
    /// Distance driven, u.
    pub distance: f64,
    pub tasks: [u64; 4],
    /// Time in program / avoidance / blocked, s.
    pub time_program: f64,
    pub time_avoidance: f64,
    pub time_blocked: f64,
    pub collisions: u64,
    pub conflicts: u64,
    pub letters_placed: u64,
    /// Items brought home (foraging arena).
    pub items_collected: u64,
    pub preempted: u64,
    pub actions: Vec<ActionStats>,
}

impl RobotStats {
    fn cycles(&self) -> u64 {
        self.actions.iter().map(|a| a.cycles).sum()
    }
    fn sum(&self, f: impl Fn(&ActionStats) -> f64) -> f64 {
        self.actions.iter().map(f).sum()
    }
    fn mean(&self, f: impl Fn(&ActionStats) -> f64) -> f64 {
        let n = self.cycles();
        if n == 0 {
            f64::NAN
        } else {
            self.sum(f) / n as f64
        }
    }
    /// Fraction of this robot's cycles (or of its avoidance time) on action 0.
    fn action0_fraction(&self, by_time: bool) -> f64 {
        let pick = |a: &ActionStats| if by_time { a.sum_a } else { a.cycles as f64 };
        let total = self.sum(pick);
        if total > 0.0 {
            pick(&self.actions[0]) / total
        } else {
            f64::NAN
        }
    }
}

/// Counts in one bin of the optional time series.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SeriesBin {
    pub letters_placed: u64,
    pub words_completed: u64,
    pub collisions: u64,
    pub conflicts: u64,
}

/// The collector of one run.
#[derive(Debug, Clone)]
pub struct Collector {
    pub warmup: f64,
    pub duration: f64,
    /// Width of the time-series bins, s (None: no series). Bins cover the
    /// whole run, [0, duration), whatever the warm-up.
    pub series_interval: Option<f64>,
    pub series: Vec<SeriesBin>,
    pub letters_placed: u64,
    pub words_completed: u64,
    pub collisions: u64,
    pub conflicts: u64,
    /// Items brought home in the window: Some in the foraging arena, whose
    /// metrics then replace the warehouse's letters, words and tasks.
    pub items_collected: Option<u64>,
    pub robots: Vec<RobotStats>,
}

impl Collector {
    pub fn new(s: &Scenario, n_robots: usize, n_actions: usize) -> Self {
        let robot = RobotStats {
            actions: vec![ActionStats::default(); n_actions],
            ..Default::default()
        };
        Collector {
            warmup: s.warmup,
            duration: s.duration,
            series_interval: None,
            series: Vec::new(),
            letters_placed: 0,
            words_completed: 0,
            collisions: 0,
            conflicts: 0,
            items_collected: None,
            robots: vec![robot; n_robots],
        }
    }

    /// Keeps a time series of counts in bins of `interval` s.
    pub fn keep_series(&mut self, interval: f64) {
        let n = (self.duration / interval - 1e-9).ceil().max(1.0) as usize;
        self.series_interval = Some(interval);
        self.series = vec![SeriesBin::default(); n];
    }

    /// The series bin of time `t`, if a series is kept.
    fn bin(&mut self, t: f64) -> Option<&mut SeriesBin> {
        let w = self.series_interval?;
        let k = ((t + 1e-9) / w).floor() as usize;
        self.series.get_mut(k)
    }

    /// Bins of the series: (start, end, counts).
    pub fn series_bins(&self) -> Vec<(f64, f64, SeriesBin)> {
        let Some(w) = self.series_interval else {
            return Vec::new();
        };
        self.series
            .iter()
            .enumerate()
            .map(|(k, b)| (k as f64 * w, ((k + 1) as f64 * w).min(self.duration), *b))
            .collect()
    }

    #[inline]
    fn in_window(&self, t: f64) -> bool {
        t >= self.warmup - 1e-9 && t < self.duration
    }

    /// Length of the measurement window, s.
    pub fn window(&self) -> f64 {
        self.duration - self.warmup
    }

    /// Distance driven by robot `i` during the step at `t`.
    pub fn add_distance(&mut self, i: usize, d: f64, t: f64) {
        if self.in_window(t) {
            self.robots[i].distance += d;
        }
    }

    /// Per-step time accounting: each step goes to blocked, avoidance or program.
    pub fn on_step(&mut self, world: &World, t: f64, dt: f64) {
        self.on_step_states(
            t,
            dt,
            world
                .robots
                .iter()
                .map(|r| (t < r.blocked_until, matches!(r.mode, Mode::Avoidance(_)))),
        );
    }

    /// Per-step time accounting from each robot's (blocked, avoiding) state.
    pub fn on_step_states(&mut self, t: f64, dt: f64, states: impl Iterator<Item = (bool, bool)>) {
        if !self.in_window(t) {
            return;
        }
        for ((blocked, avoiding), s) in states.zip(&mut self.robots) {
            if blocked {
                s.time_blocked += dt;
            } else if avoiding {
                s.time_avoidance += dt;
            } else {
                s.time_program += dt;
            }
        }
    }

    pub fn on_event(&mut self, e: &Event) {
        if self.series_interval.is_some() {
            match *e {
                Event::Conflict { t, .. } => self.bin(t).into_iter().for_each(|b| b.conflicts += 1),
                Event::Collision { t, .. } => {
                    self.bin(t).into_iter().for_each(|b| b.collisions += 1)
                }
                Event::LetterPlaced { t, .. } => {
                    self.bin(t).into_iter().for_each(|b| b.letters_placed += 1)
                }
                Event::WordCompleted { t, .. } => {
                    self.bin(t).into_iter().for_each(|b| b.words_completed += 1)
                }
                // The arena's deliveries go where the warehouse's letters do.
                Event::ItemDelivered { t, .. } => {
                    self.bin(t).into_iter().for_each(|b| b.letters_placed += 1)
                }
                _ => {}
            }
        }
        match *e {
            Event::Conflict { robot, t } if self.in_window(t) => {
                self.conflicts += 1;
                self.robots[robot.idx()].conflicts += 1;
            }
            Event::Collision { robot, t } if self.in_window(t) => {
                self.collisions += 1;
                self.robots[robot.idx()].collisions += 1;
            }
            Event::LetterPlaced { robot, t, .. } if self.in_window(t) => {
                self.letters_placed += 1;
                self.robots[robot.idx()].letters_placed += 1;
            }
            Event::WordCompleted { t, .. } if self.in_window(t) => self.words_completed += 1,
            Event::TaskDone { robot, kind, t } if self.in_window(t) => {
                let k = TaskKind::ALL
                    .iter()
                    .position(|&x| x == kind)
                    .expect("task kind");
                self.robots[robot.idx()].tasks[k] += 1;
            }
            Event::ItemDelivered { robot, t } if self.in_window(t) => {
                if let Some(n) = &mut self.items_collected {
                    *n += 1;
                }
                self.robots[robot.idx()].items_collected += 1;
            }
            Event::CycleEnd(c) if self.in_window(c.end) => self.on_cycle(&c),
            _ => {}
        }
    }

    fn on_cycle(&mut self, c: &Cycle) {
        let r = &mut self.robots[c.robot.idx()];
        if c.preempted {
            r.preempted += 1;
        }
        let a = &mut r.actions[c.action as usize];
        a.cycles += 1;
        a.sum_a += c.a;
        a.sum_p += c.p;
        a.sum_ei += c.ei;
        a.sum_aei += c.aei;
        a.sum_reward += c.reward;
    }

    /// The swarm's fraction of action 0 by cycles or by avoidance time.
    fn swarm_action0(&self, by_time: bool) -> f64 {
        let pick = |a: &ActionStats| if by_time { a.sum_a } else { a.cycles as f64 };
        let total: f64 = self.robots.iter().map(|r| r.sum(pick)).sum();
        let zero: f64 = self.robots.iter().map(|r| pick(&r.actions[0])).sum();
        if total > 0.0 { zero / total } else { f64::NAN }
    }

    /// Mean pairwise total-variation distance of robots' action-time mixes
    /// (over the robots that spent time avoiding).
    fn diversity(&self) -> f64 {
        let mixes: Vec<Vec<f64>> = self
            .robots
            .iter()
            .filter_map(|r| {
                let total = r.sum(|a| a.sum_a);
                (total > 0.0).then(|| r.actions.iter().map(|a| a.sum_a / total).collect())
            })
            .collect();
        mean_total_variation(&mixes)
    }

    /// The run-level metrics, in column order.
    pub fn run_metrics(&self, wall_seconds: f64) -> Vec<(String, Value)> {
        let window = self.window();
        let cycles: u64 = self.robots.iter().map(RobotStats::cycles).sum();
        let preempted: u64 = self.robots.iter().map(|r| r.preempted).sum();
        let avoid: f64 = self.robots.iter().map(|r| r.time_avoidance).sum();
        let sum_ei: f64 = self
            .robots
            .iter()
            .map(|r| r.mean(|a| a.sum_ei))
            .filter(|x| x.is_finite())
            .sum();
        let sum_a: f64 = self.robots.iter().map(|r| r.sum(|a| a.sum_a)).sum();
        let sum_p: f64 = self.robots.iter().map(|r| r.sum(|a| a.sum_p)).sum();
        let per_cycle = |x: f64| {
            if cycles > 0 {
                x / cycles as f64
            } else {
                f64::NAN
            }
        };
        let distance: f64 = self.robots.iter().map(|r| r.distance).sum();
        let tasks = |k: usize| self.robots.iter().map(|r| r.tasks[k]).sum::<u64>() as i64;
        let time = |f: fn(&RobotStats) -> f64| self.robots.iter().map(f).sum::<f64>();
        let sim_rate = if wall_seconds > 0.0 {
            self.duration / wall_seconds
        } else {
            f64::NAN
        };
        let mut m = vec![
            (
                "letters_placed".to_string(),
                Value::I64(self.letters_placed as i64),
            ),
            (
                "words_completed".into(),
                Value::I64(self.words_completed as i64),
            ),
            (
                "letters_per_second".into(),
                Value::F64(self.letters_placed as f64 / window),
            ),
            ("collisions".into(), Value::I64(self.collisions as i64)),
            ("conflicts".into(), Value::I64(self.conflicts as i64)),
            ("cycles".into(), Value::I64(cycles as i64)),
            (
                "preempted_share".into(),
                Value::F64(if cycles > 0 {
                    preempted as f64 / cycles as f64
                } else {
                    f64::NAN
                }),
            ),
            ("coordination_overhead".into(), Value::F64(avoid / window)),
            ("sum_ei".into(), Value::F64(sum_ei)),
            (
                "mean_reward".into(),
                Value::F64(per_cycle(
                    self.robots.iter().map(|r| r.sum(|a| a.sum_reward)).sum(),
                )),
            ),
            (
                "action0_fraction_cycles".into(),
                Value::F64(self.swarm_action0(false)),
            ),
            (
                "action0_fraction_time".into(),
                Value::F64(self.swarm_action0(true)),
            ),
            ("diversity".into(), Value::F64(self.diversity())),
            ("mean_a".into(), Value::F64(per_cycle(sum_a))),
            ("mean_p".into(), Value::F64(per_cycle(sum_p))),
            ("distance".into(), Value::F64(distance)),
            ("time_program".into(), Value::F64(time(|r| r.time_program))),
            (
                "time_avoidance".into(),
                Value::F64(time(|r| r.time_avoidance)),
            ),
            ("time_blocked".into(), Value::F64(time(|r| r.time_blocked))),
        ];
        for (k, kind) in TaskKind::ALL.iter().enumerate() {
            m.push((format!("tasks_{}", kind.name()), Value::I64(tasks(k))));
        }
        m.push(("sim_seconds_per_wall_second".into(), Value::F64(sim_rate)));
        m.push(("wall_seconds".into(), Value::F64(wall_seconds)));
        if let Some(items) = self.items_collected {
            m.retain(|(k, _)| !warehouse_only(k));
            m.insert(0, ("items_collected".into(), Value::I64(items as i64)));
            m.insert(
                1,
                (
                    "items_per_minute".into(),
                    Value::F64(60.0 * items as f64 / window),
                ),
            );
        }
        m
    }

    /// One row of metrics per robot, in column order; `groups[i]` is robot
    /// i's selector group.
    pub fn robot_metrics(&self, learners: &[Learner], groups: &[u32]) -> Vec<Vec<(String, Value)>> {
        self.robots
            .iter()
            .enumerate()
            .map(|(i, r)| {
                let mut m = vec![
                    ("robot".to_string(), Value::I64(i as i64)),
                    ("group".into(), Value::I64(groups[i] as i64)),
                    (
                        "selector".into(),
                        Value::Str(learners[i].selector.to_string()),
                    ),
                    ("distance".into(), Value::F64(r.distance)),
                    ("letters_placed".into(), Value::I64(r.letters_placed as i64)),
                    ("collisions".into(), Value::I64(r.collisions as i64)),
                    ("conflicts".into(), Value::I64(r.conflicts as i64)),
                    ("cycles".into(), Value::I64(r.cycles() as i64)),
                    ("preempted".into(), Value::I64(r.preempted as i64)),
                    ("time_program".into(), Value::F64(r.time_program)),
                    ("time_avoidance".into(), Value::F64(r.time_avoidance)),
                    ("time_blocked".into(), Value::F64(r.time_blocked)),
                    ("mean_a".into(), Value::F64(r.mean(|a| a.sum_a))),
                    ("mean_p".into(), Value::F64(r.mean(|a| a.sum_p))),
                    ("mean_ei".into(), Value::F64(r.mean(|a| a.sum_ei))),
                    ("mean_aei".into(), Value::F64(r.mean(|a| a.sum_aei))),
                    ("mean_reward".into(), Value::F64(r.mean(|a| a.sum_reward))),
                    (
                        "action0_fraction_cycles".into(),
                        Value::F64(r.action0_fraction(false)),
                    ),
                    (
                        "action0_fraction_time".into(),
                        Value::F64(r.action0_fraction(true)),
                    ),
                ];
                for (k, kind) in TaskKind::ALL.iter().enumerate() {
                    m.push((
                        format!("tasks_{}", kind.name()),
                        Value::I64(r.tasks[k] as i64),
                    ));
                }
                if self.items_collected.is_some() {
                    m.retain(|(k, _)| !warehouse_only(k));
                    m.insert(
                        4,
                        (
                            "items_collected".into(),
                            Value::I64(r.items_collected as i64),
                        ),
                    );
                }
                for (k, a) in r.actions.iter().enumerate() {
                    let mean = |x: f64| {
                        if a.cycles > 0 {
                            x / a.cycles as f64
                        } else {
                            f64::NAN
                        }
                    };
                    m.push((format!("action{k}_cycles"), Value::I64(a.cycles as i64)));
                    m.push((format!("action{k}_avoidance_time"), Value::F64(a.sum_a)));
                    m.push((format!("action{k}_mean_a"), Value::F64(mean(a.sum_a))));
                    m.push((format!("action{k}_mean_p"), Value::F64(mean(a.sum_p))));
                    m.push((format!("action{k}_mean_ei"), Value::F64(mean(a.sum_ei))));
                    m.push((format!("action{k}_mean_aei"), Value::F64(mean(a.sum_aei))));
                    m.push((format!("action{k}_q"), Value::F64(learners[i].q[k])));
                }
                m
            })
            .collect()
    }
}

/// Metrics of the warehouse's letters, words and tasks, left out of the arena's rows.
fn warehouse_only(key: &str) -> bool {
    matches!(
        key,
        "letters_placed" | "words_completed" | "letters_per_second"
    ) || key.starts_with("tasks_")
}

/// Mean total-variation distance ½·Σₐ|pₐ − qₐ| over all pairs of the
/// distributions `mixes` (each over the same actions); NaN for fewer than
/// two.
///
/// Summed action by action, and for one action the pairs' |xᵢ − xⱼ| sum
/// to Σₖ (2k − n + 1)·x₍ₖ₎ over the values sorted ascending (x₍ₖ₎ is
/// greater than the k before it and less than the n − 1 − k after it):
/// O(n log n) instead of the n²/2 pairs (at 10,000 robots those took a
/// third of a second at the end of every run, 4 % of a 30 s run), and
/// closer to the exact value: against rational arithmetic on random mixes
/// of 500–3,000 robots, relative errors of 2–4·10⁻¹⁶ against 3·10⁻¹⁵ to
/// 5·10⁻¹⁴ for the sum over pairs.
fn mean_total_variation(mixes: &[Vec<f64>]) -> f64 {
    let n = mixes.len();
    if n < 2 {
        return f64::NAN;
    }
    let actions = mixes[0].len();
    debug_assert!(mixes.iter().all(|m| m.len() == actions));
    let mut column = Vec::with_capacity(n);
    let mut sum = 0.0;
    for a in 0..actions {
        column.clear();
        column.extend(mixes.iter().map(|m| m[a]));
        column.sort_by(f64::total_cmp);
        let lower = (n - 1) as f64;
        sum += column
            .iter()
            .enumerate()
            .map(|(k, x)| (2.0 * k as f64 - lower) * x)
            .sum::<f64>();
    }
    0.5 * sum / (n as f64 * (n - 1) as f64 / 2.0)
}

#[cfg(test)]
mod tests {
    use super::mean_total_variation;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// The definition: every pair.
    fn pairwise(mixes: &[Vec<f64>]) -> f64 {
        let n = mixes.len();
        let mut sum = 0.0;
        for i in 0..n {
            for j in i + 1..n {
                let tv: f64 = mixes[i]
                    .iter()
                    .zip(&mixes[j])
                    .map(|(a, b)| (a - b).abs())
                    .sum();
                sum += 0.5 * tv;
            }
        }
        sum / (n * (n - 1) / 2) as f64
    }

    /// The sorted sum agrees with every pair's distance, on random mixes of
    /// 1 to 6 actions over 2 to 300 robots, with ties and pure mixes.
    #[test]
    fn mean_total_variation_matches_the_pairs() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        for case in 0..200 {
            let n = rng.random_range(2..300);
            let k = rng.random_range(1..=6);
            let mixes: Vec<Vec<f64>> = (0..n)
                .map(|_| {
                    // Every fourth case draws from a few pure mixes (ties).
                    let w: Vec<f64> = if case % 4 == 0 {
                        let hot = rng.random_range(0..k);
                        (0..k).map(|a| (a == hot) as u8 as f64).collect()
                    } else {
                        (0..k).map(|_| rng.random::<f64>()).collect()
                    };
                    let total: f64 = w.iter().sum();
                    w.iter().map(|x| x / total).collect()
                })
                .collect();
            let (fast, slow) = (mean_total_variation(&mixes), pairwise(&mixes));
            assert!(
                (fast - slow).abs() <= 1e-12 * slow.max(1.0),
                "case {case}: {n} robots, {k} actions: {fast} against {slow}"
            );
        }
        assert!(mean_total_variation(&[vec![1.0]]).is_nan());
        let halves = [vec![1.0, 0.0], vec![0.0, 1.0], vec![1.0, 0.0]];
        assert_eq!(mean_total_variation(&halves), 2.0 / 3.0);
    }
}
