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
//!
//! *Time evading share* credits evasion as the original Alphabet Soup
//! simulator's "% in Evade" does: the robot-time in avoidance mode while not
//! blocked, plus the whole collision penalty of every collision that started
//! while the robot was avoiding (clipped to the window), over robots ×
//! window length. A *station's idle share* is the part of the window in
//! which no robot held its service point, accounted step by step with each
//! step's own length.

use crate::events::{Cycle, Event};
use crate::learning::Learner;
use crate::scenario::{Scenario, Setting};
use crate::world::{Mode, Station, StationKind, TaskKind, World};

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

/// What is measured about one station.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StationStats {
    pub kind: StationKind,
    /// Time in the window with no robot at the service point, s.
    pub idle: f64,
}

/// Counts in one bin of the optional time series.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SeriesBin {
    pub letters_placed: u64,
    pub words_completed: u64,
    pub collisions: u64,
    pub conflicts: u64,
}

/// What a run's environment delivers, counted in the window.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Yield {
    /// The warehouse: letters placed and words completed (their own fields).
    Letters,
    /// The foraging arena: items brought home.
    Items { collected: u64 },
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
    /// What the run's environment delivers: the warehouse's letters and
    /// words, or the arena's items (whose metrics then replace the
    /// warehouse's letters, words and tasks).
    pub yield_: Yield,
    /// Buckets lifted and set down in the window (warehouse).
    pub bucket_pickups: u64,
    pub bucket_setdowns: u64,
    /// The standstill after a collision, s: the world's `collision_penalty`,
    /// or the arena's.
    pub collision_penalty: f64,
    /// Σ over collisions that started in avoidance mode of the part of
    /// their penalty inside the window, s.
    pub evading_penalty: f64,
    pub robots: Vec<RobotStats>,
    /// One entry per station (none in the arena), in station-id order.
    pub stations: Vec<StationStats>,
}

impl Collector {
    pub fn new(s: &Scenario, n_robots: usize, n_actions: usize) -> Self {
        let robot = RobotStats {
            actions: vec![ActionStats::default(); n_actions],
            ..Default::default()
        };
        Collector {
            warmup: s.warmup(),
            duration: s.duration(),
            series_interval: None,
            series: Vec::new(),
            letters_placed: 0,
            words_completed: 0,
            collisions: 0,
            conflicts: 0,
            yield_: match s.foraging() {
                Some(_) => Yield::Items { collected: 0 },
                None => Yield::Letters,
            },
            bucket_pickups: 0,
            bucket_setdowns: 0,
            collision_penalty: match s.setting() {
                Setting::Arena { foraging } => foraging.collision_penalty,
                Setting::Warehouse { world, .. } => world.collision_penalty,
            },
            evading_penalty: 0.0,
            robots: vec![robot; n_robots],
            stations: Vec::new(),
        }
    }

    /// Measures the idle time of these stations (the warehouse's, in id order).
    pub fn watch_stations(&mut self, stations: &[Station]) {
        self.stations = stations
            .iter()
            .map(|st| StationStats {
                kind: st.kind,
                idle: 0.0,
            })
            .collect();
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

    /// The part of the step [t, t + dt] inside the window, s: all of it
    /// (`dt` itself) for a step that starts in the window and ends by its
    /// end; a step that straddles the warm-up counts from the warm-up on.
    fn window_part(&self, t: f64, dt: f64) -> f64 {
        if self.in_window(t) && t + dt <= self.duration + 1e-9 {
            dt
        } else {
            ((t + dt).min(self.duration) - t.max(self.warmup)).max(0.0)
        }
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

    /// The overlap of [start, end) with the window, s.
    fn clip(&self, start: f64, end: f64) -> f64 {
        (end.min(self.duration) - start.max(self.warmup)).max(0.0)
    }

    /// Per-step time accounting: each robot's step goes to blocked,
    /// avoidance or program, and each station's to idle or not.
    pub fn on_step(&mut self, world: &World, t: f64, dt: f64) {
        self.on_step_states(
            t,
            dt,
            world
                .robots
                .iter()
                .map(|r| (t < r.blocked_until, matches!(r.mode, Mode::Avoidance(_)))),
        );
        self.on_step_stations(
            t,
            dt,
            world.stations.iter().map(|st| st.service_holder.is_none()),
        );
    }

    /// Per-step station accounting from whether each watched station, in
    /// id order, has no robot at its service point during the step at `t`
    /// of length `dt`.
    pub fn on_step_stations(&mut self, t: f64, dt: f64, idle: impl Iterator<Item = bool>) {
        let dt = self.window_part(t, dt);
        if dt <= 0.0 {
            return;
        }
        for (idle, st) in idle.zip(&mut self.stations) {
            if idle {
                st.idle += dt;
            }
        }
    }

    /// Per-step time accounting from each robot's (blocked, avoiding) state.
    pub fn on_step_states(&mut self, t: f64, dt: f64, states: impl Iterator<Item = (bool, bool)>) {
        let dt = self.window_part(t, dt);
        if dt <= 0.0 {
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
            Event::Collision { robot, t, avoiding } => {
                if self.in_window(t) {
                    self.collisions += 1;
                    self.robots[robot.idx()].collisions += 1;
                }
                // The whole penalty is evasion's, whatever the robot's
                // mode while it stands still (the per-step accounting
                // counts that time as blocked).
                if avoiding {
                    self.evading_penalty += self.clip(t, t + self.collision_penalty);
                }
            }
            Event::LetterPlaced { robot, t, .. } if self.in_window(t) => {
                self.letters_placed += 1;
                self.robots[robot.idx()].letters_placed += 1;
            }
            Event::WordCompleted { t, .. } if self.in_window(t) => self.words_completed += 1,
            Event::BucketPickedUp { t, .. } if self.in_window(t) => self.bucket_pickups += 1,
            Event::BucketSetDown { t, .. } if self.in_window(t) => self.bucket_setdowns += 1,
            Event::TaskDone { robot, kind, t } if self.in_window(t) => {
                let k = TaskKind::ALL
                    .iter()
                    .position(|&x| x == kind)
                    .expect("task kind");
                self.robots[robot.idx()].tasks[k] += 1;
            }
            Event::ItemDelivered { robot, t } if self.in_window(t) => {
                if let Yield::Items { collected } = &mut self.yield_ {
                    *collected += 1;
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

    /// The mean, over stations of `kind`, of their idle share of the window
    /// (NaN without such stations).
    fn station_idle(&self, kind: StationKind) -> f64 {
        let (n, idle) = self
            .stations
            .iter()
            .filter(|st| st.kind == kind)
            .fold((0usize, 0.0), |(n, sum), st| (n + 1, sum + st.idle));
        if n > 0 {
            idle / (n as f64 * self.window())
        } else {
            f64::NAN
        }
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
            (
                "time_evading_share".into(),
                Value::F64((avoid + self.evading_penalty) / (self.robots.len() as f64 * window)),
            ),
        ];
        for (k, kind) in TaskKind::ALL.iter().enumerate() {
            m.push((format!("tasks_{}", kind.name()), Value::I64(tasks(k))));
        }
        m.push((
            "bucket_pickups".into(),
            Value::I64(self.bucket_pickups as i64),
        ));
        m.push((
            "bucket_setdowns".into(),
            Value::I64(self.bucket_setdowns as i64),
        ));
        m.push((
            "letter_station_idle".into(),
            Value::F64(self.station_idle(StationKind::Letter)),
        ));
        m.push((
            "word_station_idle".into(),
            Value::F64(self.station_idle(StationKind::Word)),
        ));
        m.push(("sim_seconds_per_wall_second".into(), Value::F64(sim_rate)));
        m.push(("wall_seconds".into(), Value::F64(wall_seconds)));
        if let Yield::Items { collected: items } = self.yield_ {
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
                        Value::Str(learners[i].policy.to_string()),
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
                if matches!(self.yield_, Yield::Items { .. }) {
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

/// Metrics of the warehouse's letters, words, tasks, buckets and stations,
/// left out of the arena's rows.
fn warehouse_only(key: &str) -> bool {
    matches!(
        key,
        "letters_placed"
            | "words_completed"
            | "letters_per_second"
            | "bucket_pickups"
            | "bucket_setdowns"
            | "letter_station_idle"
            | "word_station_idle"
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
    use super::{Collector, Value, mean_total_variation};
    use crate::events::Event;
    use crate::scenario::Scenario;
    use crate::world::{BucketId, RobotId, Station, StationKind};
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// A collector of `robots` robots over the window [10, 20] s, with a
    /// collision penalty of 0.5 s.
    fn collector(robots: usize) -> Collector {
        let s = set(
            &window(),
            "world.collision_penalty",
            toml::Value::Float(0.5),
        );
        Collector::new(&s, robots, 1)
    }

    /// The default scenario measured over [10, 20] s.
    fn window() -> Scenario {
        let s = set(&Scenario::default(), "duration", toml::Value::Float(20.0));
        set(&s, "warmup", toml::Value::Float(10.0))
    }

    /// `s` with `key` set to `value`, validated.
    fn set(s: &Scenario, key: &str, value: toml::Value) -> Scenario {
        crate::scenario::with_value(s, key, &value).unwrap_or_else(|e| panic!("{e}"))
    }

    /// The run metric called `key`, if the row has it.
    fn metric(c: &Collector, key: &str) -> Option<Value> {
        c.run_metrics(0.0)
            .into_iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v)
    }

    fn float(c: &Collector, key: &str) -> f64 {
        match metric(c, key) {
            Some(Value::F64(x)) => x,
            other => panic!("{key} = {other:?}"),
        }
    }

    fn collision(robot: u32, t: f64, avoiding: bool) -> Event {
        Event::Collision {
            robot: RobotId(robot),
            t,
            avoiding,
        }
    }

    /// A collision that starts in avoidance mode credits its whole penalty
    /// to evasion, clipped to the window at either end; one that starts in
    /// program mode credits nothing, and blocked time never counts as
    /// avoidance, whatever the robot's mode.
    #[test]
    fn collisions_while_avoiding_credit_their_penalty_within_the_window() {
        let mut c = collector(2);
        for e in [
            collision(0, 12.0, true),  // 0.5, whole
            collision(1, 9.75, true),  // 0.25: [10, 10.25]
            collision(0, 19.75, true), // 0.25: [19.75, 20]
            collision(1, 15.0, false), // program mode: nothing
            collision(0, 5.0, true),   // before the window
            collision(1, 20.0, true),  // after it
        ] {
            c.on_event(&e);
        }
        assert_eq!(c.evading_penalty, 1.0);
        // Only the three in [10, 20) are counted as collisions.
        assert_eq!(metric(&c, "collisions"), Some(Value::I64(3)));
        // Steps of varying length: robot 0 avoiding and free for 2 + 1 s,
        // robot 1 avoiding but blocked (no credit) for 2 s, program for 1 s.
        c.on_step_states(10.0, 2.0, [(false, true), (true, true)].into_iter());
        c.on_step_states(12.0, 1.0, [(false, true), (false, false)].into_iter());
        // Outside the window: not counted.
        c.on_step_states(20.0, 4.0, [(false, true), (false, true)].into_iter());
        let share = float(&c, "time_evading_share");
        assert!(
            (share - (3.0 + 1.0) / (2.0 * 10.0)).abs() < 1e-12,
            "{share}"
        );
        // The existing measure is unchanged: avoidance time only.
        assert_eq!(float(&c, "coordination_overhead"), 3.0 / 10.0);
    }

    /// Without collisions in avoidance mode the share is the avoidance
    /// time alone.
    #[test]
    fn collisions_in_program_mode_credit_nothing() {
        let mut c = collector(1);
        c.on_event(&collision(0, 11.0, false));
        c.on_step_states(10.0, 2.5, [(false, true)].into_iter());
        assert_eq!(c.evading_penalty, 0.0);
        assert_eq!(float(&c, "time_evading_share"), 0.25);
    }

    /// Idle shares from a hand-built sequence of steps of varying length:
    /// two letter stations and a word station.
    #[test]
    fn station_idle_shares_follow_the_steps() {
        let mut c = collector(1);
        c.watch_stations(&[
            Station::new(StationKind::Letter),
            Station::new(StationKind::Word),
            Station::new(StationKind::Letter),
        ]);
        // (t, dt, idle of letter A, word C, letter B)
        for (t, dt, idle) in [
            (8.0, 2.0, [true, true, true]), // before the window
            (10.0, 2.5, [true, true, false]),
            (12.5, 5.0, [true, false, true]),
            (17.5, 2.5, [false, false, true]),
            (20.0, 1.0, [true, true, true]), // after it
        ] {
            c.on_step_stations(t, dt, idle.into_iter());
        }
        // A idle 7.5 s, B 7.5 s of 10: 0.75; C 2.5 s: 0.25.
        assert_eq!(float(&c, "letter_station_idle"), 0.75);
        assert_eq!(float(&c, "word_station_idle"), 0.25);
        // No stations watched: not a number.
        assert!(float(&collector(1), "letter_station_idle").is_nan());
    }

    /// Pickups and set-downs count in the window only.
    #[test]
    fn bucket_pickups_and_setdowns_count_in_the_window() {
        let mut c = collector(1);
        let (robot, bucket) = (RobotId(0), BucketId(3));
        for t in [9.0, 10.0, 15.0, 20.0] {
            c.on_event(&Event::BucketPickedUp { robot, bucket, t });
        }
        c.on_event(&Event::BucketSetDown {
            robot,
            bucket,
            t: 19.5,
        });
        assert_eq!(metric(&c, "bucket_pickups"), Some(Value::I64(2)));
        assert_eq!(metric(&c, "bucket_setdowns"), Some(Value::I64(1)));
    }

    /// The arena keeps the evading share (with its own penalty) and leaves
    /// out the warehouse's bucket and station measures, as it does its
    /// letters and tasks.
    #[test]
    fn the_arena_has_the_evading_share_only() {
        let s = crate::scenario::load_str(
            "duration = 20.0\nwarmup = 10.0\n[foraging]\ncollision_penalty = 0.25\n",
            "<test>",
            &[],
        )
        .unwrap_or_else(|e| panic!("{e}"));
        let mut c = Collector::new(&s, 1, 1);
        c.on_event(&collision(0, 12.0, true));
        assert_eq!(c.evading_penalty, 0.25);
        assert_eq!(float(&c, "time_evading_share"), 0.025);
        for key in [
            "bucket_pickups",
            "bucket_setdowns",
            "letter_station_idle",
            "word_station_idle",
        ] {
            assert_eq!(metric(&c, key), None, "{key}");
        }
    }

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
