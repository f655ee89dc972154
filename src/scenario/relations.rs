//! Rules between keys, checked after every key is valid on its own: each
//! rule runs only when none of its keys is already wrong, so one mistake
//! gives one error. The selectors are resolved here, against the action set.

use super::error::{Location, ScenarioError, group_key};
use super::params::{GroupParams, Scenario, WorldParams};
use super::raw::Leaf;
use super::spec;
use crate::learning::SelectorSpec;
use std::collections::{BTreeMap, BTreeSet};
use toml::Value;

/// Selector texts waiting for the action set: `relations` resolves them.
pub(super) struct Pending {
    /// The text of `avoidance.selector`, trimmed.
    pub selector: String,
    /// Each group's robots and selector text, as written.
    pub groups: Vec<(u32, String)>,
}

/// What the rules need to know of the file.
pub(super) struct Context<'a> {
    /// The leaves as written, for positions.
    pub leaves: &'a BTreeMap<&'static str, Leaf>,
    /// Keys that already failed their own check.
    pub bad: &'a BTreeSet<&'static str>,
    /// Where the `[world]` header is, for errors about the whole world.
    pub world_header: Option<&'a Location>,
    /// Where problems without a position of their own are reported.
    pub fallback: &'a Location,
}

impl Context<'_> {
    /// Where `key` was written, or the fallback.
    fn at(&self, key: &str) -> Location {
        self.leaves
            .get(key)
            .map_or_else(|| self.fallback.clone(), |l| l.at.clone())
    }

    /// Whether none of `keys` failed its own check.
    fn ok(&self, keys: &[&str]) -> bool {
        keys.iter().all(|k| !self.bad.contains(k))
    }

    /// A rule between two keys, when neither is already wrong: the error
    /// names `key` and points at it, or at `other` when only that one is
    /// written in the file.
    fn relation(
        &self,
        key: &str,
        other: &str,
        broken: bool,
        expected: String,
        got: String,
    ) -> Option<ScenarioError> {
        (broken && self.ok(&[key, other])).then(|| {
            let place = if self.leaves.contains_key(key) {
                key
            } else {
                other
            };
            ScenarioError::OutOfRange {
                at: self.at(place),
                key: key.into(),
                expected,
                got,
            }
        })
    }
}

/// Checks the rules between keys, resolves the selectors of `pending` into
/// `s`, and appends what is wrong to `errors`.
pub(super) fn check(
    s: &mut Scenario,
    pending: Pending,
    cx: &Context<'_>,
    errors: &mut Vec<ScenarioError>,
) {
    errors.extend(cx.relation(
        "warmup",
        "duration",
        s.warmup >= s.duration,
        format!("a number in [0, duration) = [0, {})", s.duration),
        Value::Float(s.warmup).to_string(),
    ));
    if let Some(w) = s.world() {
        errors.extend(cx.relation(
            "world.bundle_size",
            "world.bucket_capacity",
            w.bundle_size > w.bucket_capacity,
            format!(
                "an integer in 1..=bucket_capacity = 1..={}",
                w.bucket_capacity
            ),
            w.bundle_size.to_string(),
        ));
    }
    selectors(s, pending, cx, errors);
    errors.extend(cx.relation(
        "duration",
        "dt",
        s.duration < s.dt,
        format!("at least one time step, dt = {} s", s.dt),
        Value::Float(s.duration).to_string(),
    ));
    if let Some(w) = s.world() {
        world_fit(w, cx, errors);
    }
}

/// Resolves the selector and the group selectors against the action set
/// (only when it is valid) and checks the group sizes against the robots.
fn selectors(
    s: &mut Scenario,
    pending: Pending,
    cx: &Context<'_>,
    errors: &mut Vec<ScenarioError>,
) {
    let n_actions = s.avoidance.actions.len();
    let defaults = s.learning.selector_params();
    if cx.ok(&["avoidance.selector", "avoidance.actions"]) {
        match SelectorSpec::parse(&pending.selector, n_actions, defaults) {
            Ok(selector) => s.avoidance.selector = selector,
            Err(e) => errors.push(ScenarioError::Invalid {
                at: cx.at("avoidance.selector"),
                key: "avoidance.selector".into(),
                message: e.to_string(),
            }),
        }
    }
    if !cx.ok(&["avoidance.groups"]) {
        return;
    }
    if cx.ok(&["avoidance.actions"]) {
        s.avoidance.groups.clear();
        for (i, (robots, text)) in pending.groups.iter().enumerate() {
            match SelectorSpec::parse(text, n_actions, defaults) {
                Ok(selector) => s.avoidance.groups.push(GroupParams {
                    robots: *robots,
                    selector,
                }),
                Err(e) => errors.push(ScenarioError::Invalid {
                    at: cx
                        .leaves
                        .get("avoidance.groups")
                        .map_or_else(|| cx.fallback.clone(), |l| l.field(i, "selector").clone()),
                    key: format!("{}.selector", group_key("avoidance.groups", i)),
                    message: e.to_string(),
                }),
            }
        }
    }
    let grouped: u64 = pending.groups.iter().map(|g| u64::from(g.0)).sum();
    if let Some(w) = s.world()
        && cx.ok(&["world.robots"])
        && grouped > u64::from(w.robots)
    {
        let sizes: Vec<String> = pending.groups.iter().map(|g| g.0.to_string()).collect();
        errors.push(ScenarioError::Invalid {
            at: cx.at("avoidance.groups"),
            key: "avoidance.groups".into(),
            message: format!(
                "the groups hold {grouped} robots ({}), more than world.robots = {}; \
                 the group sizes must sum to at most the number of robots",
                sizes.join(" + "),
                w.robots
            ),
        });
    }
}

/// Checks that the world can be built: small enough (`world_size_error`) and
/// fitting its layout (`world::layout::check_fits`), the only ways building
/// the world can fail. Errors point at the `[world]` header.
fn world_fit(w: &WorldParams, cx: &Context<'_>, errors: &mut Vec<ScenarioError>) {
    if cx.bad.iter().any(|k| k.starts_with("world.")) {
        return;
    }
    let message = world_size_error(w).or_else(|| {
        crate::world::layout::check_fits(w)
            .err()
            .map(|e| e.to_string())
    });
    if let Some(message) = message {
        errors.push(ScenarioError::Invalid {
            at: cx
                .world_header
                .cloned()
                .unwrap_or_else(|| cx.fallback.clone()),
            key: "world".into(),
            message,
        });
    }
}

/// Whether the world is small enough to build: the waypoint grid (which the
/// layout, the planner and the pictures allocate) and the initial stock are
/// bounded, so that no accepted scenario exhausts memory or time before the
/// first step. Each key is bounded on its own; this bounds their products.
fn world_size_error(w: &WorldParams) -> Option<String> {
    let s = 2.0 * w.bucket_radius + 2.0 * w.tolerance;
    let m = w.robot_radius.max(w.station_radius);
    let along = |side: f64| ((side - 2.0 * m) / s).floor().max(0.0) + 1.0;
    let (cols, rows) = (along(w.width), along(w.length * w.scale));
    let waypoints = cols * rows;
    if waypoints > spec::MAX_WAYPOINTS {
        return Some(format!(
            "the map would hold about {waypoints:.0} waypoints ({cols:.0} columns × {rows:.0} rows of spacing \
             2·bucket_radius + 2·tolerance = {s} u over width {} u × length·scale {} u); at most {} are \
             allowed: reduce width, length or scale, or increase bucket_radius or tolerance",
            w.width,
            w.length * w.scale,
            spec::MAX_WAYPOINTS
        ));
    }
    let buckets = (f64::from(w.buckets) * w.scale).round().max(1.0);
    let letters = buckets * f64::from(w.bucket_capacity);
    if letters > spec::MAX_STOCK_LETTERS {
        return Some(format!(
            "the buckets would hold {letters:.0} letters (buckets·scale = {buckets:.0} × bucket_capacity {}); \
             at most {} are allowed: reduce buckets, scale or bucket_capacity",
            w.bucket_capacity,
            spec::MAX_STOCK_LETTERS
        ));
    }
    None
}
