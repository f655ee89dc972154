//! The replay of an arena run (`broth replay` on a foraging scenario): frames
//! taken as the warehouse's are ([`Sampler`]), packed little-endian into one
//! self-contained HTML page ([`page`], `arena_viewer.html`) whose script
//! draws the table, walls, home light, stations and robots in the LED
//! colours of the still (`picture`).
//!
//! A frame is `t: f32, items: u32`, then per robot `x: f32, y: f32,
//! theta: f32, flags: u8` (bit 0 going home, bit 1 resolving a conflict,
//! bit 2 carrying).

use super::arena::{GO_HOME, ITEM, LIGHT, RESOLVE, STATION, TABLE, WANDER};
use super::error::RenderError;
use super::replay::{DEFAULT_EVERY, MAX_PAGE_BYTES, PLAN_BYTES, PLAYER, Sampler, page};
use super::style;
use crate::engine::Engine;
use crate::foraging::{Arena, State};

const VIEWER: &str = include_str!("arena_viewer.html");

/// Bytes of one frame of `robots` robots.
pub fn frame_bytes(robots: usize) -> usize {
    8 + 13 * robots
}

/// The page of `frames` frames of `robots` robots, bytes (an estimate: the
/// scene's few kilobytes are counted with a margin).
fn page_estimate(frames: f64, robots: usize) -> f64 {
    frames * frame_bytes(robots) as f64 * 4.0 / 3.0
        + (VIEWER.len() + PLAYER.len()) as f64
        + 16_384.0
}

/// The sampling interval of a replay of `span` s with `robots` robots: the
/// asked one (rounded to whole steps) when its page stays under
/// [`MAX_PAGE_BYTES`], refused otherwise; by default 0.1 s, or the smallest
/// multiple of it that keeps the page under [`PLAN_BYTES`].
pub fn plan_every(
    span: f64,
    dt: f64,
    robots: usize,
    asked: Option<f64>,
) -> Result<f64, RenderError> {
    let whole = |e: f64| (e / dt).round().max(1.0) * dt;
    let frames = |e: f64| (span / e + 1e-9).floor() + 1.0;
    if let Some(e) = asked {
        let e = whole(e);
        let page = page_estimate(frames(e), robots);
        if page > MAX_PAGE_BYTES as f64 {
            let per = frame_bytes(robots) as f64 * 4.0 / 3.0;
            let room = (MAX_PAGE_BYTES as f64 - page_estimate(0.0, robots)) / per;
            let least = span / (room - 1.0).max(1.0);
            return Err(RenderError::PageTooBig(format!(
                "--every {e}: {:.0} frames over {span} s would make a page of about {:.0} MB; at most {:.0} MB are allowed: sample every {:.2} s or more, or shorten --from/--to",
                frames(e),
                page / 1e6,
                MAX_PAGE_BYTES as f64 / 1e6,
                (least * 100.0).ceil() / 100.0
            )));
        }
        return Ok(e);
    }
    let mut k = 1.0;
    loop {
        let e = whole(DEFAULT_EVERY * k);
        if page_estimate(frames(e), robots) <= PLAN_BYTES || e >= span {
            return Ok(e);
        }
        k += 1.0;
    }
}

/// Frames of an arena run being recorded.
pub struct Recorder {
    sampler: Sampler,
    data: Vec<u8>,
    scene: serde_json::Value,
}

impl Recorder {
    /// Records every `every` s over `[from, to]`.
    pub fn new(a: &Arena, every: f64, from: f64, to: f64) -> Recorder {
        let f = a.params();
        let h = |c: style::Rgb| serde_json::Value::String(c.hex());
        let scene = serde_json::json!({
            "name": a.core().scenario().name(),
            "seed": a.core().scenario().seed(),
            "width": f.width,
            "height": f.height,
            "robotRadius": f.robot_radius,
            "stationRadius": f.station_radius,
            "homeRadius": f.home_radius,
            "stations": a.stations().iter().map(|s| [s.x, s.y]).collect::<Vec<_>>(),
            "robots": a.bots().len(),
            "actions": a.core().scenario().avoidance().actions,
            "colors": {
                "wander": h(WANDER), "goHome": h(GO_HOME), "resolve": h(RESOLVE),
                "table": h(TABLE), "station": h(STATION), "light": h(LIGHT),
                "item": h(ITEM), "wall": h(style::WALL), "ink": h(style::INK),
                "edge": h(style::ROBOT_EDGE),
            },
        });
        Recorder {
            sampler: Sampler::new(every, from, to),
            data: Vec::new(),
            scene,
        }
    }

    /// Sampling interval, s.
    pub fn every(&self) -> f64 {
        self.sampler.every()
    }

    /// Frames recorded.
    pub fn frames(&self) -> usize {
        self.sampler.frames()
    }

    /// Records a frame when the run has reached the next sampling time.
    pub fn observe(&mut self, a: &Arena) {
        if !self.sampler.take(a.core().t()) {
            return;
        }
        self.data.extend((a.core().t() as f32).to_le_bytes());
        self.data.extend((a.items_moved().1 as u32).to_le_bytes());
        for b in a.bots() {
            self.data.extend((b.pos.x as f32).to_le_bytes());
            self.data.extend((b.pos.y as f32).to_le_bytes());
            self.data.extend((b.theta as f32).to_le_bytes());
            let flags = u8::from(b.state == State::GoHome)
                | (u8::from(b.avoiding.is_some()) << 1)
                | (u8::from(b.carrying()) << 2);
            self.data.push(flags);
        }
    }

    /// The page.
    pub fn html(&self) -> String {
        let mut meta = self.scene.clone();
        meta["frames"] = self.frames().into();
        meta["every"] = self.every().into();
        meta["version"] = crate::output::VERSION.into();
        let title = format!(
            "broth foraging replay · {} · seed {}",
            self.scene["name"].as_str().unwrap_or(""),
            self.scene["seed"]
        );
        page(VIEWER, &title, &meta, &self.data)
    }
}
