//! The parameter table: one spec per leaf key (unit, doc, allowed values) and the commented defaults file.

use crate::arena::MethodClock;
use crate::avoidance::CollisionRule;
use crate::learning::{A0Estimator, RewardKind};
use crate::scenario::params::Clock;

/// One end of an allowed float interval.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Bound {
    /// No limit on this side (the value must still be finite).
    Open,
    /// The end value itself is allowed.
    Incl(f64),
    /// The end value itself is not allowed.
    Excl(f64),
}

/// What a key accepts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Kind {
    /// An integer in `min..=max`.
    Int { min: i64, max: i64 },
    /// A finite number between two bounds; integers are accepted too.
    Float { lo: Bound, hi: Bound },
    /// Any string.
    Text,
    /// One string from a fixed list.
    Choice(&'static [&'static str]),
    /// A non-empty list of avoidance method strings (parsed by `avoidance::Method::parse`).
    Methods,
    /// A selector string (parsed by `learning::SelectorSpec::parse` against the action set).
    Selector,
    /// A seed count in `1..=MAX_SEED_COUNT` or a non-empty list of seeds.
    Seeds,
    /// A list of robot groups: tables with exactly the keys in `GROUP_KEYS`,
    /// `robots` in `1..=MAX_GROUP_ROBOTS` and `selector` a selector string.
    Groups,
}

/// The largest seed: TOML integers are signed 64-bit.
pub const MAX_SEED: i64 = i64::MAX;
/// The largest seed count `seeds = N` accepts.
pub const MAX_SEED_COUNT: i64 = 1_000_000;
/// The keys of one `[[avoidance.groups]]` table, all required.
pub const GROUP_KEYS: &[&str] = &["robots", "selector"];
/// The largest `robots` of one group (the largest `world.robots`).
pub const MAX_GROUP_ROBOTS: i64 = 100_000;
/// The longest run, s.
pub const MAX_DURATION: f64 = 1_000_000.0;
/// The largest map width or (unscaled) length, u.
pub const MAX_MAP_SIDE: f64 = 100_000.0;
/// The largest radius or tolerance, u.
pub const MAX_RADIUS: f64 = 10_000.0;
/// The most waypoints a layout may have (columns × rows after scaling).
pub const MAX_WAYPOINTS: f64 = 4_000_000.0;
/// The most letters the initial stock may hold (scaled buckets × bucket_capacity).
pub const MAX_STOCK_LETTERS: f64 = 50_000_000.0;
/// The most values one sweep axis may list.
pub const MAX_AXIS_VALUES: usize = 10_000;
/// The most runs a sweep plan (axis values crossed with the seeds) may hold.
pub const MAX_PLAN_RUNS: u128 = 10_000_000;
/// The shortest time step, s: a run of `duration` s takes `duration / dt` steps.
pub const MIN_DT: f64 = 1.0e-4;
/// The largest `avoidance.evade_distance`, robot radii: every robot looks
/// for conflicts this far, so the work of a step grows with its square.
pub const MAX_EVADE_RADII: f64 = 100.0;
/// The largest `avoidance.vicinity`, evade distances.
pub const MAX_VICINITY: f64 = 10.0;

/// The specification of one leaf key.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParamSpec {
    /// Dotted key, e.g. `world.robots`.
    pub key: &'static str,
    /// Unit, e.g. "s", "u", "u/s", "rad", "count"; empty when dimensionless.
    pub unit: &'static str,
    /// One-sentence description.
    pub doc: &'static str,
    /// Allowed values.
    pub kind: Kind,
}

impl ParamSpec {
    /// The table the key lives in ("" for the top level).
    pub fn table(&self) -> &'static str {
        match self.key.split_once('.') {
            Some((t, _)) => t,
            None => "",
        }
    }

    /// The key's last component, as written inside its table.
    pub fn leaf(&self) -> &'static str {
        match self.key.split_once('.') {
            Some((_, l)) => l,
            None => self.key,
        }
    }

    /// Whether the key takes a single value, so that a sweep may cross it.
    pub fn is_scalar(&self) -> bool {
        !matches!(self.kind, Kind::Methods | Kind::Seeds | Kind::Groups)
    }

    /// What the key accepts, phrased to follow "expected", e.g. "an integer in 1..=100000".
    pub fn allowed(&self) -> String {
        self.kind.allowed()
    }
}

impl Kind {
    /// What the kind accepts, phrased to follow "expected".
    pub fn allowed(&self) -> String {
        match *self {
            Kind::Int { min, max } => format!("an integer in {min}..={max}"),
            Kind::Float { lo, hi } => format!("a number {}", interval(lo, hi)),
            Kind::Text => "a string".to_string(),
            Kind::Choice(list) => format!("one of {}", quoted_list(list)),
            Kind::Methods => format!(
                "a non-empty list of avoidance method strings, each one of {}",
                crate::avoidance::allowed()
            ),
            Kind::Selector => format!("a selector string, one of {}", crate::learning::allowed()),
            Kind::Seeds => format!(
                "a seed count in 1..={MAX_SEED_COUNT} or a non-empty list of seeds in 0..={MAX_SEED}"
            ),
            Kind::Groups => format!(
                "an array of tables, each with exactly the keys robots (an integer in 1..={MAX_GROUP_ROBOTS}) and selector (a selector string)"
            ),
        }
    }
}

/// Formats a list of strings as `"a", "b", "c"`.
pub(crate) fn quoted_list(list: &[&str]) -> String {
    list.iter()
        .map(|s| format!("\"{s}\""))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Formats a float interval, e.g. "> 0", ">= 0", "in (0, 0.1]".
fn interval(lo: Bound, hi: Bound) -> String {
    match (lo, hi) {
        (Bound::Open, Bound::Open) => "(any finite value)".to_string(),
        (Bound::Incl(a), Bound::Open) => format!(">= {a}"),
        (Bound::Excl(a), Bound::Open) => format!("> {a}"),
        (Bound::Open, Bound::Incl(b)) => format!("<= {b}"),
        (Bound::Open, Bound::Excl(b)) => format!("< {b}"),
        (lo, hi) => {
            let (l, a) = match lo {
                Bound::Incl(a) => ('[', a),
                Bound::Excl(a) => ('(', a),
                Bound::Open => ('(', f64::NEG_INFINITY),
            };
            let (r, b) = match hi {
                Bound::Incl(b) => (']', b),
                Bound::Excl(b) => (')', b),
                Bound::Open => (')', f64::INFINITY),
            };
            format!("in {l}{a}, {b}{r}")
        }
    }
}

/// Whether `x` lies within the bounds (and is finite).
pub(crate) fn in_bounds(x: f64, lo: Bound, hi: Bound) -> bool {
    let above = match lo {
        Bound::Open => true,
        Bound::Incl(a) => x >= a,
        Bound::Excl(a) => x > a,
    };
    let below = match hi {
        Bound::Open => true,
        Bound::Incl(b) => x <= b,
        Bound::Excl(b) => x < b,
    };
    x.is_finite() && above && below
}

const fn int(min: i64, max: i64) -> Kind {
    Kind::Int { min, max }
}
const fn positive() -> Kind {
    Kind::Float {
        lo: Bound::Excl(0.0),
        hi: Bound::Open,
    }
}
const fn non_negative() -> Kind {
    Kind::Float {
        lo: Bound::Incl(0.0),
        hi: Bound::Open,
    }
}
const fn up_to(max: f64) -> Kind {
    Kind::Float {
        lo: Bound::Excl(0.0),
        hi: Bound::Incl(max),
    }
}
const fn unit_interval() -> Kind {
    Kind::Float {
        lo: Bound::Incl(0.0),
        hi: Bound::Incl(1.0),
    }
}
const fn p(key: &'static str, unit: &'static str, doc: &'static str, kind: Kind) -> ParamSpec {
    ParamSpec {
        key,
        unit,
        doc,
        kind,
    }
}

/// The tables of a scenario file, in file order ("" is the top level).
pub const TABLES: &[&str] = &["", "world", "planning", "avoidance", "learning", "foraging"];

/// Every leaf key of a scenario, grouped by table in file order.
pub const PARAMS: &[ParamSpec] = &[
    p("name", "", "Free-form name of the scenario.", Kind::Text),
    p(
        "duration",
        "s",
        "Simulated length of a run; at least one time step dt.",
        up_to(MAX_DURATION),
    ),
    p(
        "warmup",
        "s",
        "Start of the measurement window [warmup, duration]; must be less than duration.",
        non_negative(),
    ),
    p(
        "dt",
        "s",
        "Time step of the fixed clock (clock = \"fixed\"); also the time step of the foraging arena.",
        Kind::Float {
            lo: Bound::Incl(MIN_DT),
            hi: Bound::Incl(0.1),
        },
    ),
    p(
        "clock",
        "",
        "How the warehouse's time advances: \"events\" (the original's variable step, from one pending event to the next, within (tolerance/3)/max_velocity and 1.8 robot radii at max_velocity) or \"fixed\" (steps of dt).",
        Kind::Choice(&Clock::NAMES),
    ),
    p(
        "seed",
        "",
        "Seed of the run's random number tree.",
        int(0, MAX_SEED),
    ),
    p(
        "seeds",
        "",
        "Seeds a sweep crosses with its axes: a count N (seeds 0..N-1) or a list.",
        Kind::Seeds,
    ),
    p(
        "world.width",
        "u",
        "Map width (x, across).",
        up_to(MAX_MAP_SIDE),
    ),
    p(
        "world.length",
        "u",
        "Map length (y, along) of one tile (see scale); the layout may hold at most 4000000 waypoints.",
        up_to(MAX_MAP_SIDE),
    ),
    p(
        "world.scale",
        "",
        "Layout scale: the world is round(scale) copies (tiles) of the width × length map, each with its buckets and stations, tiled in both directions; scale = robots / 20 keeps the default density.",
        Kind::Float {
            lo: Bound::Incl(1.0),
            hi: Bound::Incl(10000.0),
        },
    ),
    p(
        "world.robots",
        "count",
        "Number of robots.",
        int(1, 100_000),
    ),
    p(
        "world.robot_radius",
        "u",
        "Robot radius.",
        up_to(MAX_RADIUS),
    ),
    p(
        "world.bucket_radius",
        "u",
        "Bucket radius.",
        up_to(MAX_RADIUS),
    ),
    p(
        "world.station_radius",
        "u",
        "Station radius.",
        up_to(MAX_RADIUS),
    ),
    p(
        "world.tolerance",
        "u",
        "Reach tolerance for pickup, arrival and set-down.",
        up_to(MAX_RADIUS),
    ),
    p(
        "world.max_velocity",
        "u/s",
        "Maximum robot speed.",
        positive(),
    ),
    p(
        "world.max_acceleration",
        "u/s^2",
        "Maximum robot acceleration.",
        positive(),
    ),
    p(
        "world.buckets",
        "count",
        "Number of buckets before scaling.",
        int(1, 100_000),
    ),
    p(
        "world.bucket_capacity",
        "count",
        "Letters a bucket holds.",
        int(1, 10_000),
    ),
    p(
        "world.word_stations",
        "count",
        "Word stations before scaling.",
        int(1, 1000),
    ),
    p(
        "world.word_station_capacity",
        "count",
        "Open words per word station.",
        int(1, 1000),
    ),
    p(
        "world.letter_stations",
        "count",
        "Letter stations before scaling.",
        int(1, 1000),
    ),
    p(
        "world.letter_station_capacity",
        "count",
        "Bundles a letter station holds.",
        int(1, 1000),
    ),
    p(
        "world.station_robots",
        "count",
        "Robots the allocator sends to one station at a time; 0 = no limit, as in the original (robots crowd the station queue and wait).",
        int(0, 1000),
    ),
    p(
        "world.letters_per_delivery",
        "count",
        "Letters one delivery task places at its word station (1, as in the original: a bucket brings one letter); 0 = every letter the bucket can serve there.",
        int(0, 10_000),
    ),
    p(
        "world.bundle_size",
        "count",
        "Identical letters per bundle; at most bucket_capacity.",
        int(1, 10_000),
    ),
    p(
        "world.pickup_time",
        "s",
        "Bucket pickup or set-down time.",
        non_negative(),
    ),
    p(
        "world.letter_time",
        "s",
        "Time to put one letter from a bucket into a word.",
        non_negative(),
    ),
    p(
        "world.word_completion_time",
        "s",
        "Time a word station is busy after a word completes.",
        non_negative(),
    ),
    p(
        "world.bundle_time",
        "s",
        "Time to move one bundle from a letter station into a bucket.",
        non_negative(),
    ),
    p(
        "world.collision_penalty",
        "s",
        "Time a robot is blocked after a physical collision.",
        non_negative(),
    ),
    p(
        "world.initial_inventory",
        "",
        "Fraction of the total bucket capacity filled at the start.",
        unit_interval(),
    ),
    p(
        "world.colors",
        "count",
        "Number of letter colours, drawn with weights proportional to 1/k.",
        int(1, 64),
    ),
    p(
        "planning.crowding_cost",
        "u",
        "Extra A* distance for entering a waypoint another robot stands on or heads to (40 u, as in the original).",
        non_negative(),
    ),
    p(
        "avoidance.evade_distance",
        "robot radii",
        "Distance at which an approaching robot is a conflict.",
        up_to(MAX_EVADE_RADII),
    ),
    p(
        "avoidance.cone_half_angle",
        "rad",
        "Half-angle of the heading cone in which another robot is a conflict.",
        Kind::Float {
            lo: Bound::Excl(0.0),
            hi: Bound::Incl(std::f64::consts::PI),
        },
    ),
    p(
        "avoidance.vicinity",
        "evade distances",
        "Radius within which robots are counted as n_a at a conflict.",
        up_to(MAX_VICINITY),
    ),
    p(
        "avoidance.stuck_decisions",
        "count",
        "Consecutive refused decisions after which a robot is stuck.",
        int(1, 1000),
    ),
    p(
        "avoidance.collision_rule",
        "",
        "What a physical collision does to a running method: \"freeze\" (the original's: the robot stands still until the method's time is up) or \"redeclare\" (the paper's: the cycle closes and a new conflict is declared at once).",
        Kind::Choice(&CollisionRule::NAMES),
    ),
    p(
        "avoidance.actions",
        "",
        "The action set: avoidance method strings such as \"original\" or \"best_evade:0.02\".",
        Kind::Methods,
    ),
    p(
        "avoidance.selector",
        "",
        "How a robot picks its action, e.g. \"fixed:0\" or \"population_mix:0.3\".",
        Kind::Selector,
    ),
    p(
        "avoidance.groups",
        "",
        "Robot groups with their own selector: the first group's robots (lowest ids) use its \
         selector, the next group the following robots, and robots in no group use selector; \
         the group sizes sum to at most world.robots. Result tables hold the list as one \
         column of inline TOML text, \"[]\" when there are no groups.",
        Kind::Groups,
    ),
    p(
        "learning.reward",
        "",
        "Reward signal of the learners.",
        Kind::Choice(&RewardKind::NAMES),
    ),
    p(
        "learning.a0",
        "",
        "A0 estimator for the AEI reward.",
        Kind::Choice(&A0Estimator::NAMES),
    ),
    p("learning.alpha", "", "Q-learning rate.", unit_interval()),
    p(
        "learning.epsilon",
        "",
        "Exploration probability.",
        unit_interval(),
    ),
    p("learning.tau", "s", "CTQL time constant.", positive()),
    p(
        "learning.gamma",
        "",
        "CTQL discount.",
        Kind::Float {
            lo: Bound::Incl(0.0),
            hi: Bound::Excl(1.0),
        },
    ),
    p(
        "learning.window",
        "count",
        "Cycles averaged into the reward; 0 means no averaging.",
        int(0, 10_000),
    ),
];

/// The largest swarm the foraging arena accepts.
pub const MAX_ARENA_ROBOTS: i64 = 200;

const fn within(lo: f64, hi: f64) -> Kind {
    Kind::Float {
        lo: Bound::Excl(lo),
        hi: Bound::Incl(hi),
    }
}

/// Every key of the `[foraging]` table.
pub const FORAGING_PARAMS: &[ParamSpec] = &[
    p(
        "foraging.robots",
        "count",
        "Number of robots.",
        Kind::Int {
            min: 1,
            max: MAX_ARENA_ROBOTS,
        },
    ),
    p(
        "foraging.width",
        "cm",
        "Table width (x); walls run round the table.",
        within(0.0, 10_000.0),
    ),
    p(
        "foraging.height",
        "cm",
        "Table depth (y).",
        within(0.0, 10_000.0),
    ),
    p(
        "foraging.stations",
        "count",
        "Item stations, fixed cylinders on a lattice over the table with the home corner's cell left free.",
        Kind::Int { min: 1, max: 200 },
    ),
    p(
        "foraging.station_radius",
        "cm",
        "Station radius.",
        within(0.0, 100.0),
    ),
    p(
        "foraging.robot_radius",
        "cm",
        "Robot radius (a Krembot is 6.5 cm across).",
        within(0.0, 100.0),
    ),
    p(
        "foraging.max_velocity",
        "cm/s",
        "Top linear speed.",
        within(0.0, 1000.0),
    ),
    p(
        "foraging.max_acceleration",
        "cm/s^2",
        "Linear acceleration and braking.",
        within(0.0, 100_000.0),
    ),
    p(
        "foraging.turn_time",
        "s",
        "Time of a 180 degree turn in place at full angular speed.",
        within(0.0, 60.0),
    ),
    p(
        "foraging.home_radius",
        "cm",
        "Radius of the lit home area round the bottom-left corner; a robot carrying an item delivers it when its centre is inside.",
        within(0.0, 10_000.0),
    ),
    p(
        "foraging.lamp_height",
        "cm",
        "Height of the lamp over the home corner; light falls off as 1 / (distance^2 + height^2).",
        within(0.0, 10_000.0),
    ),
    p(
        "foraging.sensor_range",
        "cm",
        "Range of the proximity ring beyond the body: a wall or station closer than this straight ahead sets off the fixed turn-away behaviour.",
        within(0.0, 1000.0),
    ),
    p(
        "foraging.wander_interval",
        "s",
        "Mean time between random heading changes while wandering (drawn uniformly in [0.5, 1.5] times this).",
        within(0.0, 3600.0),
    ),
    p(
        "foraging.wander_angle",
        "rad",
        "Largest random heading change while wandering.",
        Kind::Float {
            lo: Bound::Incl(0.0),
            hi: Bound::Incl(std::f64::consts::PI),
        },
    ),
    p(
        "foraging.escape_time",
        "s",
        "Time driven straight after turning away from a wall or station.",
        Kind::Float {
            lo: Bound::Incl(0.0),
            hi: Bound::Incl(60.0),
        },
    ),
    p(
        "foraging.collision_penalty",
        "s",
        "Time a robot stands still after its bumper hits another robot.",
        Kind::Float {
            lo: Bound::Incl(0.0),
            hi: Bound::Incl(60.0),
        },
    ),
    p(
        "foraging.method_clock",
        "",
        "When a running method's duration starts counting: \"start\" (at the conflict, so the turn in place toward the method's direction is part of it) or \"facing\" (once the robot faces that direction: decisions spent only turning in place toward it are not counted).",
        Kind::Choice(&MethodClock::NAMES),
    ),
];

/// The spec of a dotted key, if it is one.
pub fn find(key: &str) -> Option<&'static ParamSpec> {
    all().find(|s| s.key == key)
}

/// The warehouse's keys, then the foraging arena's.
pub fn all() -> impl Iterator<Item = &'static ParamSpec> {
    PARAMS.iter().chain(FORAGING_PARAMS)
}

/// The keys allowed directly in a table ("" for the top level, which also holds the tables).
pub fn keys_in(table: &str) -> Vec<&'static str> {
    let mut keys: Vec<&'static str> = all()
        .filter(|s| s.table() == table)
        .map(|s| s.leaf())
        .collect();
    if table.is_empty() {
        keys.extend(TABLES.iter().filter(|t| !t.is_empty()).copied());
        keys.push("sweep");
    }
    keys
}
