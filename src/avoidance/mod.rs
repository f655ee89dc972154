//! Conflict detection and the closed set of avoidance methods.
//!
//! Every method is a variant of [`Method`], parsed from its scenario string
//! (`"best_evade:0.02"`), and implemented in its own file as a `start`
//! function (at the conflict) and a `step` function (each decision until it
//! reports [`Command::Done`]). A method reads only [`Sense`] — its own
//! kinematic state, nearby robots, stored buckets when loaded, the walls, its
//! next waypoint — and its robot's own RNG stream.

pub mod aggression;
pub mod best_evade;
pub mod conflict;
pub mod dynamic_window;
pub mod noise;
pub mod original;
pub mod repel;

pub use crate::world::robot::{Active, Phase};

use glam::DVec2;
use rand_chacha::ChaCha8Rng;
use std::fmt;

/// An avoidance method with its parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Method {
    /// Move straight away from the conflicting robot at full speed for `duration` s.
    Repel { duration: f64 },
    /// Move toward a uniformly random direction for `duration` s.
    Noise { duration: f64 },
    /// Back off as `repel` (p = ½) or stay put until the blocker leaves the cone (at most `wait` s).
    Aggression { wait: f64 },
    /// Head for the most vacant direction at full speed for `duration` s.
    BestEvade { duration: f64 },
    /// The original simulator's default (see `original.rs`).
    Original,
    /// Best admissible velocity for progress and clearance, for `duration` s.
    DynamicWindow { duration: f64 },
}

/// What a physical collision does to a running method.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CollisionRule {
    /// The original simulator's: the robot's velocity and the method's
    /// drive drop to zero and the method's timer runs on, so the robot
    /// stands still until the method's current phase is over.
    Freeze,
    /// The paper's (§4.2, "colliding again"): the cycle closes with A = the
    /// whole cycle and a new conflict is declared at once; the selector
    /// chooses again and the new method starts when the penalty ends.
    Redeclare,
}

impl CollisionRule {
    /// Every rule, in the order of `NAMES`.
    pub const ALL: [CollisionRule; 2] = [CollisionRule::Freeze, CollisionRule::Redeclare];
    /// The names `avoidance.collision_rule` accepts, in the order of `ALL`.
    pub const NAMES: [&'static str; 2] = ["freeze", "redeclare"];

    /// The rule's scenario name.
    pub fn name(self) -> &'static str {
        Self::NAMES[self as usize]
    }

    /// The rule with this scenario name, if there is one.
    pub fn from_name(s: &str) -> Option<CollisionRule> {
        Self::NAMES
            .iter()
            .position(|n| *n == s)
            .map(|i| Self::ALL[i])
    }
}

/// A rule serialises as its scenario name.
impl serde::Serialize for CollisionRule {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.serialize_str(self.name())
    }
}

/// Longest duration a method string may give, s.
pub const MAX_DURATION: f64 = 3600.0;

/// The closed set of method names, in variant order: each name with the
/// name of its parameter in the allowed list ("" when it takes none) and
/// the parameter's default, s. The parser, `Display`, the canonical text and
/// the allowed list all read this table.
const NAMES: [(&str, &str, f64); 6] = [
    ("repel", "D", 0.02),
    ("noise", "D", 0.02),
    ("aggression", "WAIT", 5.0),
    ("best_evade", "D", 0.02),
    ("original", "", 0.0),
    ("dynamic_window", "D", 0.5),
];

/// The allowed method strings, for error messages, e.g.
/// `repel[:D], ..., original, ... (D, WAIT in seconds, 0 < D <= 3600)`.
pub fn allowed() -> String {
    let forms: Vec<String> = NAMES
        .iter()
        .map(|(name, param, _)| match *param {
            "" => name.to_string(),
            p => format!("{name}[:{p}]"),
        })
        .collect();
    let mut params: Vec<&str> = Vec::new();
    for (_, p, _) in NAMES {
        if !p.is_empty() && !params.contains(&p) {
            params.push(p);
        }
    }
    format!(
        "{} ({} in seconds, 0 < D <= {MAX_DURATION})",
        forms.join(", "),
        params.join(", ")
    )
}

/// Why a method string is refused; each message quotes the string.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MethodError {
    /// No method has this name.
    #[error("unknown avoidance method `{text}`; allowed: {allowed}", allowed = allowed())]
    Unknown { text: String },
    /// A parameter given to a method that takes none.
    #[error("`{text}`: `{name}` takes no parameter; allowed: {allowed}", allowed = allowed())]
    TakesNoParameter { text: String, name: &'static str },
    /// A duration that is no number.
    #[error("`{text}`: the duration `{arg}` is not a number; allowed: {allowed}", allowed = allowed())]
    NotANumber { text: String, arg: String },
    /// A duration outside (0, [`MAX_DURATION`]].
    #[error("`{text}`: duration {duration} s is out of range; allowed 0 < D <= {MAX_DURATION} s")]
    OutOfRange { text: String, duration: f64 },
}

impl Method {
    /// Parses a method string such as `"original"` or `"best_evade:0.02"`.
    pub fn parse(s: &str) -> Result<Method, MethodError> {
        let text = || s.to_string();
        let (name, arg) = match s.split_once(':') {
            Some((n, a)) => (n.trim(), Some(a.trim())),
            None => (s.trim(), None),
        };
        let Some(index) = NAMES.iter().position(|e| e.0 == name) else {
            return Err(MethodError::Unknown { text: text() });
        };
        let (name, param, default) = NAMES[index];
        let value = match arg {
            None => default,
            Some(_) if param.is_empty() => {
                return Err(MethodError::TakesNoParameter { text: text(), name });
            }
            Some(a) => {
                let d: f64 = a.parse().map_err(|_| MethodError::NotANumber {
                    text: text(),
                    arg: a.to_string(),
                })?;
                if !(d > 0.0 && d <= MAX_DURATION) {
                    return Err(MethodError::OutOfRange {
                        text: text(),
                        duration: d,
                    });
                }
                d
            }
        };
        Ok(Method::of_index(index, value))
    }

    /// The method at `index` of `NAMES` with parameter `x` (ignored when it takes none).
    fn of_index(index: usize, x: f64) -> Method {
        match index {
            0 => Method::Repel { duration: x },
            1 => Method::Noise { duration: x },
            2 => Method::Aggression { wait: x },
            3 => Method::BestEvade { duration: x },
            4 => Method::Original,
            _ => Method::DynamicWindow { duration: x },
        }
    }

    /// The method's row in `NAMES` and its parameter (None when it takes none).
    fn index_and_param(&self) -> (usize, Option<f64>) {
        match *self {
            Method::Repel { duration } => (0, Some(duration)),
            Method::Noise { duration } => (1, Some(duration)),
            Method::Aggression { wait } => (2, Some(wait)),
            Method::BestEvade { duration } => (3, Some(duration)),
            Method::Original => (4, None),
            Method::DynamicWindow { duration } => (5, Some(duration)),
        }
    }

    /// The method's name, e.g. `best_evade`.
    pub fn name(&self) -> &'static str {
        NAMES[self.index_and_param().0].0
    }

    /// The canonical scenario text: the name and the parameter written as the
    /// shortest float that reads back the same, with a decimal point
    /// (`best_evade:2.0`, `best_evade:0.02`), so that every spelling of one
    /// model (`best_evade:2`, ` best_evade:2.0`, `best_evade:2e0`) gives the
    /// same tables, scenario hashes and run ids.
    pub fn canonical(&self) -> String {
        match self.index_and_param() {
            (_, Some(x)) => format!("{}:{x:?}", self.name()),
            (_, None) => self.name().to_string(),
        }
    }

    /// Starts the method at a conflict.
    pub fn start(&self, action: u16, s: &Sense<'_>, rng: &mut ChaCha8Rng) -> Active {
        match *self {
            Method::Repel { duration } => repel::start(action, duration, s),
            Method::Noise { duration } => noise::start(action, duration, s, rng),
            Method::Aggression { wait } => aggression::start(action, wait, s, rng),
            Method::BestEvade { duration } => best_evade::start(action, duration, s),
            Method::Original => original::start(action, s),
            Method::DynamicWindow { duration } => dynamic_window::start(action, duration, s),
        }
    }

    /// Do [`Method::start`] and the first [`Method::step`] read what the
    /// robot senses around it (`Sense::robots`, `buckets` and
    /// `target_occupied`)? `best_evade` and `dynamic_window` weigh their
    /// neighbours from the start and `original` aims at the most vacant
    /// direction; `repel`, `noise` and `aggression` start from the conflict's
    /// point, their heading and a draw alone. When they do not, a start
    /// need only count the neighbours (n_a), not gather them.
    pub fn start_senses(&self) -> bool {
        match *self {
            Method::BestEvade { .. } | Method::Original | Method::DynamicWindow { .. } => true,
            Method::Repel { .. } | Method::Noise { .. } | Method::Aggression { .. } => false,
        }
    }

    /// Does the next [`Method::step`] of `a`, at time `t`, read what the
    /// robot senses around it (`Sense::robots`, `buckets` and
    /// `target_occupied`)? When it does not, a decision need not gather it.
    /// `original` reads it only when a cruise ends (to wait or pick a new
    /// direction), `dynamic_window` at every step, the others never after
    /// they start.
    pub fn step_senses(&self, a: &Active, t: f64) -> bool {
        match *self {
            Method::DynamicWindow { .. } => true,
            Method::Original => t + 1e-9 >= a.until,
            Method::Repel { .. }
            | Method::Noise { .. }
            | Method::BestEvade { .. }
            | Method::Aggression { .. } => false,
        }
    }

    /// One decision of a running method. A method whose drive a collision
    /// zeroed (`Active::frozen`, the original's rule) stands still until
    /// its current phase ends: its commands to move become `Stop` (a new
    /// cruise of `original` drives again).
    pub fn step(&self, a: &mut Active, s: &Sense<'_>, rng: &mut ChaCha8Rng) -> Command {
        let cmd = self.step_unfrozen(a, s, rng);
        match cmd {
            Command::Move(_) | Command::Steer(_) if a.frozen => Command::Stop,
            cmd => cmd,
        }
    }

    fn step_unfrozen(&self, a: &mut Active, s: &Sense<'_>, rng: &mut ChaCha8Rng) -> Command {
        match *self {
            Method::Repel { .. } | Method::Noise { .. } | Method::BestEvade { .. } => {
                timed_cruise(a, s)
            }
            Method::Aggression { .. } => aggression::step(a, s),
            Method::Original => original::step(a, s, rng),
            Method::DynamicWindow { .. } => dynamic_window::step(a, s, s.speed, s.frame.dt),
        }
    }
}

impl fmt::Display for Method {
    /// The method's name and parameter as the shortest decimal, e.g. `best_evade:2`
    /// (the action label of pictures and replays; see `canonical` for the scenario text).
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.index_and_param() {
            (_, Some(x)) => write!(f, "{}:{x}", self.name()),
            (_, None) => f.write_str(self.name()),
        }
    }
}

/// A method serialises as its canonical scenario text.
impl serde::Serialize for Method {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.serialize_str(&self.canonical())
    }
}

/// What a method knows of its world that does not change during a run:
/// the world's size, the conflict geometry, the robot's size and caps.
/// Each environment builds it once.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SenseFrame {
    /// Time step, s (the nominal one under the events clock).
    pub dt: f64,
    /// Map size, u.
    pub width: f64,
    pub length: f64,
    /// Radius of the sensed neighbourhood, u.
    pub sense_radius: f64,
    /// Conflict geometry: distance, u, and cosine of the cone half-angle.
    pub evade_distance: f64,
    pub cone_cos: f64,
    /// Robot radius, u; caps, u/s and u/s².
    pub robot_radius: f64,
    /// Radius of the discs in `Sense::buckets` (stored buckets; the arena's
    /// stations), u.
    pub obstacle_radius: f64,
    pub v_max: f64,
    pub a_max: f64,
}

impl SenseFrame {
    /// The frame of a run: its step `dt`, map `width` × `length`, conflict
    /// geometry (the sensed radius is its vicinity radius), robot radius,
    /// obstacle radius and caps.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        dt: f64,
        width: f64,
        length: f64,
        conflict: &conflict::ConflictParams,
        robot_radius: f64,
        obstacle_radius: f64,
        v_max: f64,
        a_max: f64,
    ) -> SenseFrame {
        SenseFrame {
            dt,
            width,
            length,
            sense_radius: conflict.vicinity_radius,
            evade_distance: conflict.evade_distance,
            cone_cos: conflict.cone_cos,
            robot_radius,
            obstacle_radius,
            v_max,
            a_max,
        }
    }
}

/// What a method sees at one decision.
#[derive(Debug, Clone, Copy)]
pub struct Sense<'a> {
    /// The run's fixed part.
    pub frame: &'a SenseFrame,
    /// Simulated time, s.
    pub t: f64,
    pub pos: DVec2,
    /// Unit heading.
    pub heading: DVec2,
    /// Speed along the heading, u/s.
    pub speed: f64,
    pub loaded: bool,
    /// Where the conflicting robot or bucket was at the conflict.
    pub conflict: DVec2,
    /// Where the conflicting robot is now (None for a bucket or a stuck conflict).
    pub blocker: Option<DVec2>,
    /// The robots and stored buckets within `frame.sense_radius`
    /// ([`Sense::robots`], [`Sense::buckets`]).
    pub around: Around<'a>,
    /// Next waypoint of the robot's task, and whether another robot occupies it.
    pub target: Option<DVec2>,
    pub target_occupied: bool,
}

impl Sense<'_> {
    /// Robots within `frame.sense_radius` (not this one).
    pub fn robots(&self) -> &[DVec2] {
        match self.around {
            Around::Listed { robots, .. } => robots,
            Around::Gathered(g) => &g.lists().0,
        }
    }

    /// Stored buckets within `frame.sense_radius`, when loaded (the arena:
    /// its stations).
    pub fn buckets(&self) -> &[DVec2] {
        match self.around {
            Around::Listed { buckets, .. } => buckets,
            Around::Gathered(g) => &g.lists().1,
        }
    }
}

/// What a method senses around its robot: lists at hand, or lists gathered
/// when the method first reads them ([`Gather`]).
#[derive(Debug, Clone, Copy)]
pub enum Around<'a> {
    Listed {
        robots: &'a [DVec2],
        buckets: &'a [DVec2],
    },
    Gathered(&'a Gather<'a>),
}

impl Around<'_> {
    /// Nothing around.
    pub const NONE: Around<'static> = Around::Listed {
        robots: &[],
        buckets: &[],
    };
}

/// The robots and buckets around a robot, gathered by `fill` the first time
/// a method reads them, into the buffers it was given. A step that reads
/// neither (`original` waiting for its waypoint or leaving, which it knows
/// only after its draws) costs no gathering; the lists are the same either
/// way, as `fill` reads only the step's snapshot.
pub struct Gather<'a> {
    fill: &'a dyn Fn(&mut Vec<DVec2>, &mut Vec<DVec2>),
    buffers: std::cell::Cell<Option<(Vec<DVec2>, Vec<DVec2>)>>,
    lists: std::cell::OnceCell<(Vec<DVec2>, Vec<DVec2>)>,
}

impl<'a> Gather<'a> {
    /// Gathers with `fill` (robots, buckets; it clears both first) into
    /// `buffers` when asked.
    pub fn new(
        fill: &'a dyn Fn(&mut Vec<DVec2>, &mut Vec<DVec2>),
        buffers: (Vec<DVec2>, Vec<DVec2>),
    ) -> Self {
        Gather {
            fill,
            buffers: std::cell::Cell::new(Some(buffers)),
            lists: std::cell::OnceCell::new(),
        }
    }

    fn lists(&self) -> &(Vec<DVec2>, Vec<DVec2>) {
        self.lists.get_or_init(|| {
            let (mut robots, mut buckets) = self.buffers.take().unwrap_or_default();
            (self.fill)(&mut robots, &mut buckets);
            (robots, buckets)
        })
    }

    /// The number of robots gathered, if a method asked for them.
    pub fn robots_gathered(&self) -> Option<usize> {
        self.lists.get().map(|(r, _)| r.len())
    }

    /// The buffers back, for the next gathering.
    pub fn into_buffers(self) -> (Vec<DVec2>, Vec<DVec2>) {
        match self.lists.into_inner() {
            Some(lists) => lists,
            None => self.buffers.take().unwrap_or_default(),
        }
    }
}

impl fmt::Debug for Gather<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Gather")
            .field("lists", &self.lists.get())
            .finish_non_exhaustive()
    }
}

/// What a method asks of the robot for one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Command {
    /// Face the unit direction and accelerate toward full speed.
    Move(DVec2),
    /// Drive at this velocity (within the caps), u/s.
    Steer(DVec2),
    /// Brake and stay put.
    Stop,
    /// Avoidance is over; back to the program.
    Done,
}

impl Active {
    fn cruise(action: u16, t: f64, duration: f64, dir: DVec2) -> Self {
        Active {
            action,
            started: t,
            phase: Phase::Cruise,
            until: t + duration,
            dir,
            frozen: false,
        }
    }
}

/// Shared step of the timed methods: cruise in `dir` until `until`.
fn timed_cruise(a: &mut Active, s: &Sense<'_>) -> Command {
    if s.t + 1e-9 >= a.until {
        Command::Done
    } else {
        Command::Move(a.dir)
    }
}

/// Length below which a vector has no direction ([`unit_or`]), u.
pub(crate) const UNIT_MIN: f64 = 1e-12;

/// A unit vector, or `fallback` when `v` is (nearly) zero.
pub(crate) fn unit_or(v: DVec2, fallback: DVec2) -> DVec2 {
    let l = v.length();
    if l > UNIT_MIN { v / l } else { fallback }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// A robot at (50, 50) heading +y among `robots`, with its next waypoint
    /// just ahead; `occupied` says whether another robot stands on it.
    static FRAME: std::sync::LazyLock<SenseFrame> = std::sync::LazyLock::new(|| SenseFrame {
        dt: 0.01,
        width: 200.0,
        length: 300.0,
        sense_radius: 27.6,
        evade_distance: 9.2,
        cone_cos: 1.2853981633974483_f64.cos(),
        robot_radius: 4.0,
        obstacle_radius: 4.0,
        v_max: 50.0,
        a_max: 100.0,
    });

    fn sense_at<'a>(t: f64, robots: &'a [DVec2], occupied: bool) -> Sense<'a> {
        Sense {
            frame: &FRAME,
            t,
            pos: DVec2::new(50.0, 50.0),
            heading: DVec2::Y,
            speed: 20.0,
            loaded: false,
            conflict: DVec2::new(50.0, 58.0),
            blocker: Some(DVec2::new(50.0, 58.0)),
            around: Around::Listed {
                robots,
                buckets: &[],
            },
            target: Some(DVec2::new(50.0, 63.0)),
            target_occupied: occupied,
        }
    }

    /// One of each method.
    const EVERY_METHOD: [&str; 6] = [
        "repel:0.5",
        "noise:0.5",
        "aggression:0.5",
        "best_evade:0.5",
        "original",
        "dynamic_window:0.5",
    ];

    /// Robots around the one of `sense_at`.
    const AROUND: [DVec2; 4] = [
        DVec2::new(50.0, 58.0),
        DVec2::new(42.0, 52.0),
        DVec2::new(61.0, 47.0),
        DVec2::new(57.0, 44.0),
    ];

    /// Whenever `step_senses` says a step does not read the neighbourhood,
    /// the step does the same (command, state, random draws) with the
    /// neighbourhood sensed and with nothing sensed, so a decision may skip
    /// gathering it.
    #[test]
    fn steps_that_do_not_sense_ignore_the_neighbourhood() {
        let robots = &AROUND[..3];
        let mut pick = ChaCha8Rng::seed_from_u64(11);
        for name in EVERY_METHOD {
            let m = Method::parse(name).unwrap();
            let mut rng = ChaCha8Rng::seed_from_u64(5);
            let mut a = m.start(0, &sense_at(0.0, robots, true), &mut rng);
            let (mut skipped, mut sensed) = (0, 0);
            for k in 1..300 {
                let t = k as f64 * 0.01;
                let occupied = pick.random_bool(0.5);
                let full = sense_at(t, robots, occupied);
                if m.step_senses(&a, t) {
                    sensed += 1;
                } else {
                    skipped += 1;
                    let (mut a2, mut rng2) = (a, rng.clone());
                    let lean = m.step(&mut a2, &sense_at(t, &[], false), &mut rng2);
                    let (mut a1, mut rng1) = (a, rng.clone());
                    let cmd = m.step(&mut a1, &full, &mut rng1);
                    assert_eq!(cmd, lean, "{name} at t = {t}");
                    assert_eq!(a1, a2, "{name} at t = {t}");
                    assert_eq!(rng1.random::<u64>(), rng2.random::<u64>(), "{name}");
                }
                if m.step(&mut a, &full, &mut rng) == Command::Done {
                    a = m.start(0, &full, &mut rng);
                }
            }
            let always = matches!(m, Method::DynamicWindow { .. });
            assert!(always || skipped > 0, "{name}: no step skipped sensing");
            assert!(!always || skipped == 0, "{name} always senses");
            assert!(
                !matches!(m, Method::Original) || sensed > 0,
                "original senses when a cruise ends"
            );
        }
    }

    /// A `Gather` fills its lists once, on the first read, into the buffers
    /// it was given, and hands them back read or not.
    #[test]
    fn gather_fills_once_and_only_when_read() {
        let calls = std::cell::Cell::new(0);
        let fill = |r: &mut Vec<DVec2>, b: &mut Vec<DVec2>| {
            calls.set(calls.get() + 1);
            r.clear();
            b.clear();
            r.extend([DVec2::X, DVec2::NEG_X]);
            b.push(DVec2::Y);
        };
        let unread = Gather::new(&fill, (Vec::with_capacity(16), Vec::new()));
        assert_eq!(unread.robots_gathered(), None);
        let (robots, buckets) = unread.into_buffers();
        assert_eq!((calls.get(), robots.capacity() >= 16), (0, true));
        let g = Gather::new(&fill, (robots, buckets));
        let s = Sense {
            around: Around::Gathered(&g),
            ..sense_at(0.0, &[], false)
        };
        assert_eq!(s.robots(), [DVec2::X, DVec2::NEG_X]);
        assert_eq!(s.buckets(), [DVec2::Y]);
        assert_eq!(s.robots().len(), 2);
        assert_eq!((calls.get(), g.robots_gathered()), (1, Some(2)));
        let (robots, buckets) = g.into_buffers();
        assert_eq!((robots.len(), buckets.len()), (2, 1));
        assert!(robots.capacity() >= 16);
    }

    /// A method that `start_senses` says reads nothing of its neighbourhood
    /// at its start starts and takes its first step the same (state,
    /// command, random draws) with the neighbourhood sensed and with nothing
    /// sensed; one that does reads it (its start differs for some draw).
    #[test]
    fn starts_that_do_not_sense_ignore_the_neighbourhood() {
        let robots = AROUND;
        for name in EVERY_METHOD {
            let m = Method::parse(name).unwrap();
            let mut differs = false;
            for seed in 0..20 {
                let run = |s: &Sense<'_>| {
                    let mut rng = ChaCha8Rng::seed_from_u64(seed);
                    let mut a = m.start(0, s, &mut rng);
                    let cmd = m.step(&mut a, s, &mut rng);
                    (a, cmd, rng.random::<u64>())
                };
                let full = run(&sense_at(0.0, &robots, true));
                let lean = run(&sense_at(0.0, &[], false));
                if m.start_senses() {
                    differs |= full != lean;
                } else {
                    assert_eq!(full, lean, "{name}, seed {seed}");
                }
            }
            assert!(
                !m.start_senses() || differs,
                "{name}: its start reads nothing sensed"
            );
        }
    }
}
