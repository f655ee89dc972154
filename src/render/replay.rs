//! The replay viewer (`broth replay`): frames sampled during a run, packed
//! into typed arrays and written with the player into ONE self-contained
//! HTML file (script, styles and data inline; a Content-Security-Policy
//! forbids the page every network fetch).
//!
//! Encoding (all arrays little-endian, stored column by column, base64
//! inside the page; the player interpolates robot positions between frames):
//! * the **scene**: waypoints as positions quantised to 16 bits over the map
//!   and a kind; lanes as the step from the previous lane's first waypoint
//!   (lanes are listed by first waypoint), the index difference to the
//!   second, and a one-way flag;
//! * per frame and robot: position (16 bits a coordinate over the map),
//!   heading, flags (avoiding, blocked, carrying, task kind), action and
//!   stage (8 bits each) — 8 bytes; with **full detail** also its window
//!   counts (letters, conflicts, collisions; 16 bits) and, per action, its
//!   all-time avoidance time and Q-value (32-bit floats);
//! * buckets (waypoint or carrying robot, letter count) and stations (busy,
//!   queue, assigned robots, waiting items) as **tracks**: their values at
//!   the first frame, then per frame only the entries that changed;
//! * the congestion map ([`Congestion`]) over the recorded window.
//!
//! Size bound: a page never passes [`MAX_PAGE_BYTES`]. [`plan`] picks the
//! sampling and the detail from the world's size: full detail every 0.1 s,
//! or the smallest multiple of 0.1 s that keeps the estimate under
//! [`PLAN_BYTES`] as long as that is at most [`FULL_DETAIL_EVERY`];
//! otherwise the lean encoding (no per-robot counts, times, Q-values) at the
//! smallest interval that fits. The bucket and station tracks are known only
//! after the run: if the page still passes the bound, every other frame is
//! dropped ([`Recorder::thin`]) until it fits. Every reduction is listed in
//! the page (`meta.notes`, shown in the panel) and by the CLI on stderr.

use super::congestion::Congestion;
use super::error::RenderError;
use super::frame::{Frame, Look, STAGES, Scene, stage_code, stage_name};
use super::style;
use crate::engine::Engine;
use crate::sim::Simulation;
use crate::world::{Place, StationKind, TaskKind};
use serde_json::json;
use std::collections::BTreeMap;

/// The player (HTML, CSS and script) with placeholders for the data.
const TEMPLATE: &str = include_str!("viewer.html");
/// What both worlds' players share (script), put in place of
/// `__BROTH_PLAYER__` by [`page`].
pub(super) const PLAYER: &str = include_str!("player.js");

/// Default sampling interval, s.
pub const DEFAULT_EVERY: f64 = 0.1;
/// The most a replay page takes, bytes.
pub const MAX_PAGE_BYTES: usize = 10_000_000;
/// What the sampling plan aims at, bytes of page; the margin to
/// [`MAX_PAGE_BYTES`] is for bucket and station changes beyond the estimate.
pub const PLAN_BYTES: f64 = 9.0e6;
/// The most cells of the replay's congestion map (fewer than a still's).
pub const HEAT_CELLS: f64 = 16_384.0;
/// The coarsest sampling interval at which full detail is kept, s; a world
/// that needs coarser frames is recorded in the lean encoding instead.
pub const FULL_DETAIL_EVERY: f64 = 1.0;

/// What a frame holds per robot.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Detail {
    /// Position, heading, flags, action, stage, window counts, and per
    /// action avoidance time and Q-value.
    Full,
    /// Position, heading, flags, action and stage only.
    Lean,
}

/// The sizes of a run that set the size of its page.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sizes {
    pub robots: usize,
    pub actions: usize,
    pub buckets: usize,
    pub nodes: usize,
    /// Raw bytes of everything but the frames, at most: the scene as
    /// encoded, the first bucket and station states, the congestion map.
    pub fixed: usize,
    /// Map size and robot radius, u (for the position quantum).
    pub width: f64,
    pub length: f64,
    pub robot_radius: f64,
}

impl Sizes {
    /// The sizes of `sim`'s world (its scene encoded to measure it).
    pub fn of(sim: &Simulation) -> Sizes {
        let scene = Scene::of(sim);
        let heat = Congestion::with_cells(sim, HEAT_CELLS);
        let scene_bytes: usize = scene_columns(&scene)
            .iter()
            .map(|(_, c)| c.bytes() + 3)
            .sum();
        Sizes {
            robots: scene.n_robots,
            actions: scene.actions.len(),
            buckets: scene.n_buckets,
            nodes: scene.nodes.len(),
            fixed: scene_bytes
                + scene.n_buckets * 5
                + scene.sites.len() * 5
                + heat.nx * heat.ny * 8
                + 64 * 4,
            width: scene.width,
            length: scene.length,
            robot_radius: scene.robot_radius,
        }
    }

    /// Raw bytes of one frame's robot columns, time and letter count.
    pub fn frame_bytes(&self, detail: Detail) -> usize {
        let per = match detail {
            Detail::Full => 8 + 6 + 8 * self.actions,
            Detail::Lean => 8,
        };
        self.robots * per + 8
    }

    /// Raw bytes of the bucket and station changes expected per frame (an
    /// estimate: about one robot in twenty changes a bucket or a station
    /// between frames; [`Recorder::thin`] catches a run that changes more).
    pub fn change_bytes(&self) -> usize {
        (self.robots / 20 + 1) * 12
    }

    /// The largest position error of the 16-bit encoding, u.
    pub fn quantum(&self) -> f64 {
        self.width.max(self.length) / 65535.0 / 2.0
    }

    /// Estimated page bytes for `frames` frames.
    pub fn page_estimate(&self, frames: f64, detail: Detail) -> f64 {
        let raw =
            self.fixed as f64 + frames * (self.frame_bytes(detail) + self.change_bytes()) as f64;
        raw * 4.0 / 3.0 + (TEMPLATE.len() + PLAYER.len()) as f64 + 16_384.0
    }
}

/// How a replay is sampled and encoded.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// Sampling interval, s (a whole number of steps).
    pub every: f64,
    pub detail: Detail,
    /// What was reduced to fit the bound, in words (empty when nothing was).
    pub notes: Vec<String>,
}

fn frames_over(span: f64, every: f64) -> f64 {
    (span / every + 1e-9).floor() + 1.0
}

fn whole_steps(every: f64, dt: f64) -> f64 {
    ((every / dt).round()).max(1.0) * dt
}

/// The sampling and detail of a replay of `span` seconds: see the module
/// docs. With `asked` (an explicit `--every`) the interval is kept and only
/// the detail may drop; an interval whose page cannot fit is refused with
/// the finest one that would.
pub fn plan(sizes: &Sizes, span: f64, dt: f64, asked: Option<f64>) -> Result<Plan, RenderError> {
    let fits =
        |every: f64, d: Detail| sizes.page_estimate(frames_over(span, every), d) <= PLAN_BYTES;
    let mb = |b: f64| b / 1e6;
    let lean_note = || {
        format!(
            "per-robot counts, avoidance times and Q-values left out (lean encoding: {} instead of {} bytes a robot a frame)",
            sizes.frame_bytes(Detail::Lean) / sizes.robots.max(1),
            sizes.frame_bytes(Detail::Full) / sizes.robots.max(1)
        )
    };
    let mut notes = Vec::new();
    let (every, detail) = if let Some(e) = asked {
        let e = whole_steps(e, dt);
        if fits(e, Detail::Full) {
            (e, Detail::Full)
        } else if fits(e, Detail::Lean) {
            notes.push(lean_note());
            (e, Detail::Lean)
        } else {
            let per = (sizes.frame_bytes(Detail::Lean) + sizes.change_bytes()) as f64;
            let room = (PLAN_BYTES - sizes.page_estimate(0.0, Detail::Lean)) / (4.0 / 3.0);
            let frames = frames_over(span, e);
            return Err(RenderError::PageTooBig(if room < 2.0 * per {
                too_big(sizes)
            } else {
                let least = span / (room / per - 1.0).max(1.0);
                format!(
                    "--every {e}: {frames:.0} frames over {span} s would make a page of about {:.0} MB; at most {:.0} MB are allowed: sample every {:.2} s or more, shorten --from/--to, or leave --every out to get the finest that fits",
                    mb(sizes.page_estimate(frames, Detail::Lean)),
                    mb(MAX_PAGE_BYTES as f64),
                    (least * 100.0).ceil() / 100.0
                )
            }));
        }
    } else {
        let first = whole_steps(DEFAULT_EVERY, dt);
        let search = |d: Detail, cap: f64| {
            let mut k = 1.0;
            loop {
                let e = whole_steps(DEFAULT_EVERY * k, dt).max(first);
                if fits(e, d) {
                    return Some(e);
                }
                if e > cap || e >= span {
                    return None;
                }
                k += 1.0;
            }
        };
        let chosen = match search(Detail::Full, FULL_DETAIL_EVERY) {
            Some(e) => (e, Detail::Full),
            None => match search(Detail::Lean, f64::INFINITY) {
                Some(e) => {
                    notes.push(lean_note());
                    (e, Detail::Lean)
                }
                None => return Err(RenderError::PageTooBig(too_big(sizes))),
            },
        };
        if chosen.0 > first + 1e-9 {
            notes.push(format!(
                "sampled every {:.1} s instead of {DEFAULT_EVERY} s to keep the page under {:.0} MB",
                chosen.0,
                mb(MAX_PAGE_BYTES as f64)
            ));
        }
        chosen
    };
    if sizes.quantum() > 0.05 * sizes.robot_radius {
        notes.push(format!(
            "positions quantised to 16 bits over the map: within {:.2} u",
            sizes.quantum()
        ));
    }
    Ok(Plan {
        every,
        detail,
        notes,
    })
}

fn too_big(sizes: &Sizes) -> String {
    format!(
        "a replay page of this world ({} robots, {} buckets, {} waypoints) would take about {:.1} MB before its first frame; at most {:.0} MB are allowed: use `broth snapshot` for a still of it",
        sizes.robots,
        sizes.buckets,
        sizes.nodes,
        sizes.page_estimate(0.0, Detail::Lean) / 1e6,
        MAX_PAGE_BYTES as f64 / 1e6
    )
}

/// Typed column of the data block.
enum Col {
    U8(Vec<u8>),
    U16(Vec<u16>),
    U32(Vec<u32>),
    I16(Vec<i16>),
    I32(Vec<i32>),
    F32(Vec<f32>),
}

impl Col {
    fn kind(&self) -> &'static str {
        match self {
            Col::U8(_) => "u8",
            Col::U16(_) => "u16",
            Col::U32(_) => "u32",
            Col::I16(_) => "i16",
            Col::I32(_) => "i32",
            Col::F32(_) => "f32",
        }
    }
    fn len(&self) -> usize {
        match self {
            Col::U8(v) => v.len(),
            Col::U16(v) => v.len(),
            Col::U32(v) => v.len(),
            Col::I16(v) => v.len(),
            Col::I32(v) => v.len(),
            Col::F32(v) => v.len(),
        }
    }
    fn write(&self, out: &mut Vec<u8>) {
        match self {
            Col::U8(v) => out.extend_from_slice(v),
            Col::U16(v) => v
                .iter()
                .for_each(|x| out.extend_from_slice(&x.to_le_bytes())),
            Col::U32(v) => v
                .iter()
                .for_each(|x| out.extend_from_slice(&x.to_le_bytes())),
            Col::I16(v) => v
                .iter()
                .for_each(|x| out.extend_from_slice(&x.to_le_bytes())),
            Col::I32(v) => v
                .iter()
                .for_each(|x| out.extend_from_slice(&x.to_le_bytes())),
            Col::F32(v) => v
                .iter()
                .for_each(|x| out.extend_from_slice(&x.to_le_bytes())),
        }
    }
    /// Bytes the column takes.
    fn bytes(&self) -> usize {
        let w = match self {
            Col::U8(_) => 1,
            Col::U16(_) | Col::I16(_) => 2,
            Col::U32(_) | Col::I32(_) | Col::F32(_) => 4,
        };
        w * self.len()
    }
    /// Unsigned values in the narrowest of 8, 16 or 32 bits that holds them.
    fn unsigned(v: &[u32]) -> Col {
        let max = v.iter().copied().max().unwrap_or(0);
        if max <= u8::MAX as u32 {
            Col::U8(v.iter().map(|&x| x as u8).collect())
        } else if max <= u16::MAX as u32 {
            Col::U16(v.iter().map(|&x| x as u16).collect())
        } else {
            Col::U32(v.to_vec())
        }
    }
    /// Signed values in 16 bits when they fit, else 32.
    fn signed(v: &[i64]) -> Col {
        if v.iter()
            .all(|&x| (i16::MIN as i64..=i16::MAX as i64).contains(&x))
        {
            Col::I16(v.iter().map(|&x| x as i16).collect())
        } else {
            Col::I32(v.iter().map(|&x| x as i32).collect())
        }
    }
}

/// `K` values per entity over the frames: the first frame's values, then
/// per later frame the entries (by index, ascending) that changed.
#[derive(Debug, Clone, PartialEq)]
struct Track<const K: usize> {
    frames: usize,
    first: Vec<[u32; K]>,
    last: Vec<[u32; K]>,
    /// `changes[f - 1]`: the entries that changed from frame f − 1 to f.
    changes: Vec<Vec<(u32, [u32; K])>>,
}

impl<const K: usize> Track<K> {
    fn new() -> Self {
        Track {
            frames: 0,
            first: Vec::new(),
            last: Vec::new(),
            changes: Vec::new(),
        }
    }

    fn push(&mut self, values: Vec<[u32; K]>) {
        if self.frames == 0 {
            self.first = values.clone();
        } else {
            let ch = values
                .iter()
                .enumerate()
                .filter(|(i, v)| self.last.get(*i) != Some(v))
                .map(|(i, v)| (i as u32, *v))
                .collect();
            self.changes.push(ch);
        }
        self.frames += 1;
        self.last = values;
    }

    /// Keeps frames 0, 2, 4, …: the changes of each dropped frame are
    /// folded into the next kept one (the later value wins).
    fn thin(&mut self) {
        let old = std::mem::take(&mut self.changes);
        let mut it = old.into_iter();
        while let Some(a) = it.next() {
            let b = it.next();
            let mut m: BTreeMap<u32, [u32; K]> = a.into_iter().collect();
            match b {
                Some(b) => m.extend(b),
                // A dropped last frame: nothing follows to fold it into.
                None => break,
            }
            self.changes.push(m.into_iter().collect());
        }
        self.frames = self.changes.len() + 1;
    }

    /// Sections `P.at` (offsets into the change lists, one per frame plus
    /// one), `P.idx`, and per value name `P.key.NAME` (first frame) and
    /// `P.NAME` (changed values).
    fn columns(&self, prefix: &str, names: [&str; K]) -> Vec<(String, Col)> {
        let mut at = vec![0u32, 0];
        let mut idx = Vec::new();
        let mut vals: Vec<Vec<u32>> = vec![Vec::new(); K];
        for ch in &self.changes {
            for (i, v) in ch {
                idx.push(*i);
                for k in 0..K {
                    vals[k].push(v[k]);
                }
            }
            at.push(idx.len() as u32);
        }
        let mut cols = vec![
            (format!("{prefix}.at"), Col::U32(at)),
            (format!("{prefix}.idx"), Col::unsigned(&idx)),
        ];
        for (k, name) in names.iter().enumerate() {
            let first: Vec<u32> = self.first.iter().map(|v| v[k]).collect();
            cols.push((format!("{prefix}.key.{name}"), Col::unsigned(&first)));
            cols.push((format!("{prefix}.{name}"), Col::unsigned(&vals[k])));
        }
        cols
    }
}

/// Keeps the even-numbered chunks of `per` items.
fn thin_col<T: Copy>(v: &mut Vec<T>, per: usize) {
    if per == 0 {
        return;
    }
    let mut out = Vec::with_capacity(v.len() / 2 + per);
    for (f, chunk) in v.chunks(per).enumerate() {
        if f % 2 == 0 {
            out.extend_from_slice(chunk);
        }
    }
    *v = out;
}

/// The scene's columns: waypoints and lanes (see the module docs).
fn scene_columns(sc: &Scene) -> Vec<(String, Col)> {
    let mut cols = vec![
        (
            "nodes.x".to_string(),
            Col::U16(sc.nodes.iter().map(|(p, _)| quant(p.x, sc.width)).collect()),
        ),
        (
            "nodes.y".to_string(),
            Col::U16(
                sc.nodes
                    .iter()
                    .map(|(p, _)| quant(p.y, sc.length))
                    .collect(),
            ),
        ),
        (
            "nodes.kind".to_string(),
            Col::U8(sc.nodes.iter().map(|&(_, k)| k.code()).collect()),
        ),
    ];
    debug_assert!(sc.lanes.windows(2).all(|w| w[0].a <= w[1].a));
    let mut prev = 0u32;
    let step: Vec<u32> = sc
        .lanes
        .iter()
        .map(|l| {
            let d = l.a - prev;
            prev = l.a;
            d
        })
        .collect();
    let to: Vec<i64> = sc.lanes.iter().map(|l| l.b as i64 - l.a as i64).collect();
    cols.push(("lanes.step".into(), Col::unsigned(&step)));
    cols.push(("lanes.to".into(), Col::signed(&to)));
    cols.push((
        "lanes.oneWay".into(),
        Col::U8(sc.lanes.iter().map(|l| l.one_way as u8).collect()),
    ));
    cols
}

fn quant(x: f64, span: f64) -> u16 {
    ((x / span).clamp(0.0, 1.0) * 65535.0).round() as u16
}

/// Records frames of a run for the viewer.
pub struct Recorder {
    scene: Scene,
    detail: Detail,
    notes: Vec<String>,
    sampler: Sampler,
    n_actions: usize,
    n_nodes: usize,
    /// Avoidance time per robot and action since the start, s.
    avoid_time: Vec<f64>,
    heat: Congestion,
    times: Vec<f32>,
    letters: Vec<u32>,
    rx: Vec<u16>,
    ry: Vec<u16>,
    heading: Vec<u8>,
    flags: Vec<u8>,
    action: Vec<u8>,
    stage: Vec<u8>,
    rstats: Vec<u16>,
    atime: Vec<f32>,
    q: Vec<f32>,
    buckets: Track<2>,
    stations: Track<4>,
}

impl Recorder {
    /// A recorder of frames as `plan` says over [`from`, `to`].
    pub fn new(sim: &Simulation, plan: &Plan, from: f64, to: f64) -> Recorder {
        let n_actions = sim.core().methods().len();
        Recorder {
            scene: Scene::of(sim),
            detail: plan.detail,
            notes: plan.notes.clone(),
            sampler: Sampler::new(plan.every, from, to),
            n_actions,
            n_nodes: sim.world().layout.n_nodes(),
            avoid_time: vec![0.0; sim.world().robots.len() * n_actions],
            heat: Congestion::with_cells(sim, HEAT_CELLS),
            times: Vec::new(),
            letters: Vec::new(),
            rx: Vec::new(),
            ry: Vec::new(),
            heading: Vec::new(),
            flags: Vec::new(),
            action: Vec::new(),
            stage: Vec::new(),
            rstats: Vec::new(),
            atime: Vec::new(),
            q: Vec::new(),
            buckets: Track::new(),
            stations: Track::new(),
        }
    }

    /// The sampling interval actually used, s.
    pub fn every(&self) -> f64 {
        self.sampler.every()
    }

    /// Frames recorded so far.
    pub fn frames(&self) -> usize {
        self.sampler.frames()
    }

    /// The detail recorded.
    pub fn detail(&self) -> Detail {
        self.detail
    }

    /// What was reduced to fit the size bound.
    pub fn notes(&self) -> &[String] {
        &self.notes
    }

    /// The congestion map over the recorded window so far.
    pub fn congestion(&self) -> &Congestion {
        &self.heat
    }

    /// Call once before the first step and after every step: accumulates
    /// avoidance time and the congestion map, and records a frame when one
    /// is due.
    pub fn observe(&mut self, sim: &Simulation) {
        let t = sim.core().t();
        let dt = sim.last_dt();
        if sim.core().steps() > 0 {
            for (i, r) in sim.world().robots.iter().enumerate() {
                if let crate::world::Mode::Avoidance(a) = &r.mode {
                    self.avoid_time[i * self.n_actions + a.action as usize] += dt;
                }
            }
            if self.sampler.covers(t, dt) {
                self.heat.observe(sim);
            }
        }
        if self.sampler.take(t) {
            self.record(sim);
        }
    }

    fn record(&mut self, sim: &Simulation) {
        let f = Frame::capture(sim);
        let sc = &self.scene;
        self.times.push(f.t as f32);
        self.letters
            .push(f.letters_placed.min(u32::MAX as u64) as u32);
        for (i, r) in f.robots.iter().enumerate() {
            self.rx.push(quant(r.pos.x, sc.width));
            self.ry.push(quant(r.pos.y, sc.length));
            let ang = r.heading.y.atan2(r.heading.x);
            self.heading
                .push(((ang / std::f64::consts::TAU * 256.0).round() as i64).rem_euclid(256) as u8);
            let task = r.task.map_or(0, |k| {
                1 + TaskKind::ALL.iter().position(|&x| x == k).unwrap_or(0) as u8
            });
            let fl = (r.action.is_some() as u8)
                | ((r.look == Look::Blocked) as u8) << 1
                | (r.carrying as u8) << 2
                | task << 3;
            self.flags.push(fl);
            self.action.push(r.action.map_or(255, |a| a.min(254) as u8));
            self.stage.push(stage_code(r.stage));
            if self.detail == Detail::Full {
                let m = &sim.core().metrics().robots[i];
                for x in [m.letters_placed, m.conflicts, m.collisions] {
                    self.rstats.push(x.min(u16::MAX as u64) as u16);
                }
                for k in 0..self.n_actions {
                    self.atime
                        .push(self.avoid_time[i * self.n_actions + k] as f32);
                    self.q.push(
                        sim.core().learners()[i]
                            .q
                            .get(k)
                            .copied()
                            .unwrap_or(f64::NAN) as f32,
                    );
                }
            }
        }
        let n_nodes = self.n_nodes as u32;
        self.buckets.push(
            f.buckets
                .iter()
                .map(|b| {
                    let loc = match b.place {
                        Place::Stored(n) => n.0,
                        Place::Carried(r) => n_nodes + r.0,
                    };
                    [loc, b.count]
                })
                .collect(),
        );
        self.stations.push(
            f.stations
                .iter()
                .map(|s| {
                    [
                        s.busy as u32,
                        s.queue.min(255),
                        s.assigned.min(255),
                        s.items.min(u16::MAX as u32),
                    ]
                })
                .collect(),
        );
    }

    /// Drops every other frame (keeping the first), doubling the interval.
    pub fn thin(&mut self) {
        if self.frames() < 2 {
            return;
        }
        let r = self.scene.n_robots;
        let a = self.n_actions;
        thin_col(&mut self.times, 1);
        thin_col(&mut self.letters, 1);
        thin_col(&mut self.rx, r);
        thin_col(&mut self.ry, r);
        thin_col(&mut self.heading, r);
        thin_col(&mut self.flags, r);
        thin_col(&mut self.action, r);
        thin_col(&mut self.stage, r);
        thin_col(&mut self.rstats, 3 * r);
        thin_col(&mut self.atime, a * r);
        thin_col(&mut self.q, a * r);
        self.buckets.thin();
        self.stations.thin();
        self.sampler.halve(self.times.len());
    }

    /// The page, thinned (with a note) until it is under [`MAX_PAGE_BYTES`].
    pub fn html_bounded(&mut self) -> String {
        let asked = self.every();
        let mut html = self.html();
        let mut thinned = false;
        while html.len() > MAX_PAGE_BYTES && self.frames() >= 2 {
            self.thin();
            thinned = true;
            html = self.html();
        }
        if thinned {
            self.notes.push(format!(
                "every other frame dropped after the run until the page fit: now every {:.2} s instead of {asked:.2} s",
                self.every()
            ));
            html = self.html();
        }
        html
    }

    /// The self-contained HTML page.
    pub fn html(&self) -> String {
        let sc = &self.scene;
        let mut cols: Vec<(String, Col)> = vec![
            ("times".into(), Col::F32(self.times.clone())),
            ("letters".into(), Col::U32(self.letters.clone())),
            ("rx".into(), Col::U16(self.rx.clone())),
            ("ry".into(), Col::U16(self.ry.clone())),
            ("heading".into(), Col::U8(self.heading.clone())),
            ("flags".into(), Col::U8(self.flags.clone())),
            ("action".into(), Col::U8(self.action.clone())),
            ("stage".into(), Col::U8(self.stage.clone())),
        ];
        if self.detail == Detail::Full {
            cols.push(("rstats".into(), Col::U16(self.rstats.clone())));
            cols.push(("atime".into(), Col::F32(self.atime.clone())));
            cols.push(("q".into(), Col::F32(self.q.clone())));
        }
        cols.extend(self.buckets.columns("b", ["loc", "count"]));
        cols.extend(
            self.stations
                .columns("s", ["flags", "queue", "assigned", "items"]),
        );
        cols.extend(scene_columns(sc));
        // The congestion map.
        let h = &self.heat;
        cols.push(("heat.blocked".into(), Col::unsigned(&h.blocked)));
        cols.push(("heat.avoiding".into(), Col::unsigned(&h.avoiding)));

        let mut data = Vec::new();
        let mut sections = serde_json::Map::new();
        for (name, col) in &cols {
            while data.len() % 4 != 0 {
                data.push(0);
            }
            sections.insert(name.clone(), json!([col.kind(), data.len(), col.len()]));
            col.write(&mut data);
        }
        let r1 = |x: f64| (x * 100.0).round() / 100.0;
        let sites: Vec<serde_json::Value> = sc
            .sites
            .iter()
            .map(|s| {
                json!([
                    if s.kind == StationKind::Word { 0 } else { 1 },
                    r1(s.pos.x),
                    r1(s.pos.y)
                ])
            })
            .collect();
        let tasks: Vec<&str> = std::iter::once("idle")
            .chain(TaskKind::ALL.iter().map(|k| k.name()))
            .collect();
        let meta = json!({
            "version": crate::output::VERSION,
            "name": sc.name,
            "seed": sc.seed,
            "duration": sc.duration,
            "from": self.times.first().copied().unwrap_or(self.sampler.window().0 as f32),
            "to": self.times.last().copied().unwrap_or(self.sampler.window().1 as f32),
            "every": self.every(),
            "frames": self.frames(),
            "detail": match self.detail { Detail::Full => "full", Detail::Lean => "lean" },
            "notes": self.notes,
            "scene": {
                "width": sc.width,
                "length": sc.length,
                "robotRadius": sc.robot_radius,
                "bucketRadius": sc.bucket_radius,
                "stationRadius": sc.station_radius,
                "capacity": sc.bucket_capacity,
                "sites": sites,
                "actions": sc.actions,
                "robots": sc.n_robots,
                "buckets": sc.n_buckets,
                "nNodes": self.n_nodes,
            },
            "heat": {
                "cell": h.cell,
                "nx": h.nx,
                "ny": h.ny,
                // Robot-seconds per unit of a count.
                "dt": super::congestion::SECONDS_PER_COUNT,
                "from": h.from,
                "to": h.to,
                "steps": h.steps,
            },
            "tasks": tasks,
            "stages": STAGES.iter().map(|&s| stage_name(s)).collect::<Vec<_>>(),
            "palette": style::palette_json(),
            "sections": sections,
        });
        let title = format!("broth replay · {} · seed {}", sc.name, sc.seed);
        page(TEMPLATE, &title, &meta, &data)
    }
}

/// When a replay takes its frames: at the first step at or after each
/// multiple of `every` s (a step of the events clock seldom ends on one)
/// that falls within [`from`, `to`]. Both worlds' recorders sample so.
#[derive(Debug, Clone)]
pub struct Sampler {
    every: f64,
    from: f64,
    to: f64,
    /// The next frame is the first at or after `next · every`.
    next: u64,
    frames: usize,
}

impl Sampler {
    /// Frames every `every` s over [`from`, `to`].
    pub fn new(every: f64, from: f64, to: f64) -> Sampler {
        Sampler {
            every,
            from,
            to,
            next: 0,
            frames: 0,
        }
    }

    /// Whether the step that ended at `t` takes a frame (counted if so).
    pub fn take(&mut self, t: f64) -> bool {
        if t + 1e-9 < self.next as f64 * self.every {
            return false;
        }
        self.next = ((t + 1e-9) / self.every).floor() as u64 + 1;
        let inside = t >= self.from - 1e-9 && t <= self.to + 1e-9;
        self.frames += usize::from(inside);
        inside
    }

    /// Whether a step from `t - dt` to `t` lies within the window.
    pub fn covers(&self, t: f64, dt: f64) -> bool {
        t - dt >= self.from - 1e-9 && t <= self.to + 1e-9
    }

    /// The sampling interval, s.
    pub fn every(&self) -> f64 {
        self.every
    }

    /// Frames taken.
    pub fn frames(&self) -> usize {
        self.frames
    }

    /// The window, s.
    pub fn window(&self) -> (f64, f64) {
        (self.from, self.to)
    }

    /// Every other frame was dropped, `frames` are left: the interval
    /// doubles.
    fn halve(&mut self, frames: usize) {
        self.frames = frames;
        self.every *= 2.0;
        self.next = self.next.div_ceil(2);
    }
}

/// A replay page: `template` (an HTML player with the placeholders
/// `__BROTH_PLAYER__` for the shared script `player.js`, `__BROTH_TITLE__`,
/// `__BROTH_META__` in a JSON script element and `__BROTH_DATA__` in an
/// octet-stream one) with the script, title, metadata and data (base64) in
/// place. The template's Content-Security-Policy forbids every fetch, so
/// the page is self-contained.
pub fn page(template: &str, title: &str, meta: &serde_json::Value, data: &[u8]) -> String {
    let meta = meta.to_string().replace("</", "<\\/");
    template
        .replace("__BROTH_PLAYER__", PLAYER)
        .replace("__BROTH_TITLE__", &html_escape(title))
        .replace("__BROTH_META__", &meta)
        .replace("__BROTH_DATA__", &base64(data))
}

fn html_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// Standard base64 with padding.
pub fn base64(bytes: &[u8]) -> String {
    use base64::Engine as _;
    base64::engine::general_purpose::STANDARD.encode(bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_matches_the_standard() {
        assert_eq!(base64(b""), "");
        assert_eq!(base64(b"f"), "Zg==");
        assert_eq!(base64(b"fo"), "Zm8=");
        assert_eq!(base64(b"foo"), "Zm9v");
        assert_eq!(base64(b"foobar"), "Zm9vYmFy");
    }

    /// Sizes like those of the default world scaled by `scale`: 308
    /// waypoints and about 500 lanes, 68 buckets and 10 stations per scale.
    fn sizes(robots: usize, scale: usize) -> Sizes {
        Sizes {
            robots,
            actions: 2,
            buckets: 68 * scale,
            nodes: 308 * scale,
            fixed: scale * (308 * 5 + 500 * 4 + 68 * 5 + 10 * 5) + 16_384 * 8,
            width: 200.0,
            length: 300.0 * scale as f64,
            robot_radius: 4.0,
        }
    }

    #[test]
    fn the_default_world_gets_full_detail_every_tenth_of_a_second() {
        let p = plan(&sizes(20, 1), 600.0, 0.01, None).unwrap();
        assert_eq!((p.every, p.detail), (0.1, Detail::Full));
        assert!(p.notes.is_empty(), "{:?}", p.notes);
    }

    #[test]
    fn big_worlds_go_lean_and_coarse_within_the_budget() {
        let s = sizes(10_000, 500);
        let p = plan(&s, 600.0, 0.01, None).unwrap();
        assert_eq!(p.detail, Detail::Lean);
        assert!(p.every > 0.1);
        assert!(s.page_estimate(frames_over(600.0, p.every), p.detail) <= PLAN_BYTES);
        // The next finer interval would not fit.
        let finer = p.every - 0.1;
        assert!(s.page_estimate(frames_over(600.0, finer), p.detail) > PLAN_BYTES);
        assert_eq!(p.notes.len(), 3, "{:?}", p.notes);
        assert!(p.notes[0].contains("lean encoding"));
        assert!(p.notes[1].contains("sampled every"));
        assert!(p.notes[2].contains("quantised"));
    }

    #[test]
    fn an_explicit_interval_is_kept_or_refused_with_the_least_that_fits() {
        let s = sizes(10_000, 500);
        let e = plan(&s, 600.0, 0.01, Some(0.1)).unwrap_err().to_string();
        assert!(
            e.starts_with("--every 0.1:") && e.contains("or more"),
            "{e}"
        );
        let least: f64 = e
            .split("sample every ")
            .nth(1)
            .and_then(|r| r.split(' ').next())
            .and_then(|x| x.parse().ok())
            .expect("a suggested interval");
        let p = plan(&s, 600.0, 0.01, Some(least)).unwrap();
        assert!(
            (p.every - least).abs() < 1e-9 && p.detail == Detail::Lean,
            "{p:?}"
        );
        // A world too big for any page.
        let huge = Sizes {
            fixed: 8_000_000,
            ..s
        };
        let e = plan(&huge, 600.0, 0.01, None).unwrap_err().to_string();
        assert!(e.contains("broth snapshot"), "{e}");
    }

    #[test]
    fn thinning_a_track_folds_the_dropped_changes_forward() {
        let mut t: Track<1> = Track::new();
        for f in 0..5u32 {
            // Entity 0 changes every frame, entity 1 only at frame 1.
            t.push(vec![[f], [if f >= 1 { 9 } else { 0 }], [7]]);
        }
        assert_eq!(t.changes.len(), 4);
        t.thin();
        // Kept frames 0, 2, 4: frame 2 holds the changes of 1 and 2.
        assert_eq!(t.changes, vec![vec![(0, [2]), (1, [9])], vec![(0, [4])]]);
        let mut v = vec![0, 1, 2, 3, 4, 5, 6, 7, 8, 9];
        thin_col(&mut v, 2);
        assert_eq!(v, vec![0, 1, 4, 5, 8, 9]);
    }
}
