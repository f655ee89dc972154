//! The `[foraging]` table: the parameters of the Krembot foraging arena, their
//! key specs (unit, doc, allowed values) and the checks between them.
//!
//! A scenario whose file has a `[foraging]` table (even an empty one) runs in
//! the arena instead of the warehouse; it then reads `[avoidance]` and
//! `[learning]` as the warehouse does and ignores `[world]` and
//! `[planning]`. Lengths are in cm.

use super::error::{Location, ScenarioError};
use super::params::Scenario;
use super::spec::{Bound, Kind, ParamSpec};
use serde::{Deserialize, Serialize};

/// The foraging arena (see `crate::foraging` and docs/model.md).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ForagingParams {
    /// Number of robots (default 4).
    pub robots: u32,
    /// Table width (x), cm (default 150).
    pub width: f64,
    /// Table depth (y), cm (default 80).
    pub height: f64,
    /// Item stations (default 11).
    pub stations: u32,
    /// Station radius, cm (default 4).
    pub station_radius: f64,
    /// Robot radius, cm (default 3.25).
    pub robot_radius: f64,
    /// Top linear speed, cm/s (default 25).
    pub max_velocity: f64,
    /// Linear acceleration, cm/s² (default 100).
    pub max_acceleration: f64,
    /// Time of a 180° turn in place at full angular speed, s (default 0.48).
    pub turn_time: f64,
    /// Radius of the lit home area round the bottom-left corner, cm (default 20).
    pub home_radius: f64,
    /// Height of the lamp above the home corner, cm (default 60).
    pub lamp_height: f64,
    /// Range of the proximity ring beyond the body, cm (default 6).
    pub sensor_range: f64,
    /// Mean time between random heading changes while wandering, s (default 2).
    pub wander_interval: f64,
    /// Largest random heading change while wandering, rad (default 1.2).
    pub wander_angle: f64,
    /// Time driven straight after turning away from a wall or station, s (default 0.6).
    pub escape_time: f64,
    /// Time a robot stands still after bumping into another robot, s (default 0.2).
    pub collision_penalty: f64,
}

impl Default for ForagingParams {
    fn default() -> Self {
        ForagingParams {
            robots: 4,
            width: 150.0,
            height: 80.0,
            stations: 11,
            station_radius: 4.0,
            robot_radius: 3.25,
            max_velocity: 25.0,
            max_acceleration: 100.0,
            turn_time: 0.48,
            home_radius: 20.0,
            lamp_height: 60.0,
            sensor_range: 6.0,
            wander_interval: 2.0,
            wander_angle: 1.2,
            escape_time: 0.6,
            collision_penalty: 0.2,
        }
    }
}

/// The largest swarm the arena accepts.
pub const MAX_ROBOTS: i64 = 200;

const fn within(lo: f64, hi: f64) -> Kind {
    Kind::Float {
        lo: Bound::Excl(lo),
        hi: Bound::Incl(hi),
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

/// Every key of the `[foraging]` table.
pub const FORAGING_PARAMS: &[ParamSpec] = &[
    p(
        "foraging.robots",
        "count",
        "Number of robots.",
        Kind::Int {
            min: 1,
            max: MAX_ROBOTS,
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
];

/// The commented `[foraging]` section of `broth defaults`: commented out, as
/// the table's presence is what selects the arena.
pub fn defaults_section() -> String {
    use std::fmt::Write as _;
    let d = super::flat_all(&Scenario {
        foraging: Some(ForagingParams::default()),
        ..Scenario::default()
    });
    let mut out = String::from(
        "\n# The Krembot foraging arena: a [foraging] table (even an empty one) runs the\n\
         # scenario there instead of the warehouse, with the [avoidance] and [learning]\n\
         # keys above; [world] and [planning] are ignored. Lengths in cm.\n# [foraging]\n",
    );
    for spec in FORAGING_PARAMS {
        let value = d
            .iter()
            .find(|(k, _)| k == spec.key)
            .map_or_else(String::new, |(_, v)| v.to_string());
        let _ = writeln!(
            out,
            "# {} Unit: {}. Default: {value}. Allowed: {}.\n# {} = {value}",
            spec.doc,
            spec.unit,
            spec.allowed(),
            spec.leaf()
        );
    }
    out
}

/// The checks between keys of a foraging scenario: the groups within the
/// swarm, and an arena the stations and robots fit in. `[world]` and
/// `[planning]` keys are accepted and ignored (a manifest's scenario text
/// holds them all).
/// `at(key)` locates a key (or its table) in the file.
pub(crate) fn check(
    s: &Scenario,
    written: &[&str],
    header: Option<&Location>,
    at: &dyn Fn(&str) -> Location,
) -> Vec<ScenarioError> {
    let Some(f) = &s.foraging else {
        return Vec::new();
    };
    let mut errors = Vec::new();
    let grouped: u64 = s.avoidance.groups.iter().map(|g| u64::from(g.robots)).sum();
    if grouped > u64::from(f.robots) {
        errors.push(ScenarioError::Invalid {
            at: at("avoidance.groups"),
            key: "avoidance.groups".into(),
            message: format!(
                "the groups hold {grouped} robots, more than foraging.robots = {}; \
                 the group sizes must sum to at most the number of robots",
                f.robots
            ),
        });
    }
    if let Err(message) = crate::foraging::layout::check_fits(f) {
        errors.push(ScenarioError::Invalid {
            at: header
                .cloned()
                .or_else(|| {
                    written
                        .iter()
                        .find(|k| k.starts_with("foraging."))
                        .map(|k| at(k))
                })
                .unwrap_or_else(|| at("foraging")),
            key: "foraging".into(),
            message,
        });
    }
    errors
}
