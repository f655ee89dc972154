//! The still of the arena (`broth snapshot` on a foraging scenario): the
//! table and its walls, the home light, the stations and the robots
//! coloured by state as the Krembots' LEDs are — magenta wandering, blue
//! going home, red resolving a conflict — with a white heading tick and a
//! yellow dot while carrying an item. Drawn on the shared canvas
//! (`render::canvas`), so it comes out as SVG or PNG like the warehouse's.

use super::canvas::{Anchor, Picture, Shape};
use super::style::{self, Rgb};
use crate::engine::Engine;
use crate::foraging::{Arena, State};
use glam::DVec2;

/// Margin round the table, px.
pub const MARGIN: f64 = 10.0;
/// Height of the header, px.
pub const HEADER: f64 = 40.0;
/// Height of the legend row, px.
pub const LEGEND: f64 = 22.0;
/// Default scale, px per cm.
pub const DEFAULT_SCALE: f64 = 6.0;

/// LED colours of the three states, and the other colours of the arena.
pub const WANDER: Rgb = Rgb(214, 39, 214);
pub const GO_HOME: Rgb = Rgb(31, 90, 220);
pub const RESOLVE: Rgb = Rgb(220, 30, 30);
pub const TABLE: Rgb = Rgb(236, 232, 222);
pub const STATION: Rgb = Rgb(160, 112, 62);
pub const STATION_EDGE: Rgb = Rgb(100, 66, 30);
pub const LIGHT: Rgb = Rgb(255, 214, 64);
pub const ITEM: Rgb = Rgb(255, 230, 0);

/// The LED colour of a robot.
pub fn led(state: State, resolving: bool) -> Rgb {
    match (resolving, state) {
        (true, _) => RESOLVE,
        (false, State::Wander) => WANDER,
        (false, State::GoHome) => GO_HOME,
    }
}

/// The colour `k`/`n` of the way from the table colour to the full light.
fn glow(k: usize, n: usize) -> Rgb {
    let w = (k + 1) as f64 / n as f64;
    let mix = |a: u8, b: u8| (f64::from(a) + (f64::from(b) - f64::from(a)) * w).round() as u8;
    Rgb(
        mix(TABLE.0, LIGHT.0),
        mix(TABLE.1, LIGHT.1),
        mix(TABLE.2, LIGHT.2),
    )
}

/// Size of the still of a `width × height` cm table at `scale` px per cm.
pub fn size(width: f64, height: f64, scale: f64) -> (u32, u32) {
    (
        (2.0 * MARGIN + width * scale).ceil() as u32,
        (HEADER + 2.0 * MARGIN + height * scale + LEGEND).ceil() as u32,
    )
}

/// Mapping from table centimetres to picture pixels (y grows upwards on
/// the table, downwards in the picture).
#[derive(Debug, Clone, Copy)]
struct View {
    scale: f64,
    height: f64,
}

impl View {
    fn p(&self, v: DVec2) -> (f64, f64) {
        (
            MARGIN + v.x * self.scale,
            HEADER + MARGIN + (self.height - v.y) * self.scale,
        )
    }
}

/// The still of the arena now, at `scale` px per cm. Drawn bottom layer
/// first: header, table, home light, walls, stations, robots, legend.
pub fn picture(a: &Arena, scale: f64) -> Picture {
    let f = a.params();
    let (width, height) = size(f.width, f.height, scale);
    let v = View {
        scale,
        height: f.height,
    };
    let mut sh = Vec::new();
    header_shapes(&mut sh, a);
    table_shapes(&mut sh, &v, a);
    for s in a.stations() {
        let (cx, cy) = v.p(*s);
        sh.push(Shape::Circle {
            cx,
            cy,
            r: f.station_radius * scale,
            fill: Some(STATION),
            stroke: Some((STATION_EDGE, 1.0)),
        });
    }
    robot_shapes(&mut sh, &v, a);
    legend_shapes(&mut sh, f64::from(height) - LEGEND / 2.0);
    Picture {
        width,
        height,
        background: style::PAPER,
        shapes: sh,
    }
}

/// The two header lines: scenario, seed, robots and table; clock and items.
fn header_shapes(out: &mut Vec<Shape>, a: &Arena) {
    let f = a.params();
    let lines = [
        format!(
            "broth · \"{}\" · seed {} · {} robots · foraging arena {} × {} cm",
            a.core().scenario().name(),
            a.core().scenario().seed(),
            a.bots().len(),
            f.width,
            f.height
        ),
        format!(
            "t = {:.1} s · items collected {} · carried {}",
            a.core().t(),
            a.items_moved().1,
            a.bots().iter().filter(|b| b.carrying()).count()
        ),
    ];
    super::still::header_lines(out, lines);
}

/// The table, the home light round its corner (quarter discs, brighter
/// inwards, and the arc of the home radius) and the walls over them.
fn table_shapes(out: &mut Vec<Shape>, v: &View, a: &Arena) {
    let f = a.params();
    let (x0, y0) = v.p(DVec2::new(0.0, f.height));
    let (w, h) = (f.width * v.scale, f.height * v.scale);
    out.push(Shape::Rect {
        x: x0,
        y: y0,
        w,
        h,
        fill: Some(TABLE),
        stroke: None,
    });
    let quarter = |r: f64| {
        (0..=24).map(move |s| DVec2::from_angle(std::f64::consts::FRAC_PI_2 * s as f64 / 24.0) * r)
    };
    let rings = 5;
    for k in 0..rings {
        let r = f.home_radius * (1.0 + 0.6 * (rings - 1 - k) as f64 / rings as f64);
        let r = r.min(f.width).min(f.height);
        let mut pts = vec![v.p(DVec2::ZERO)];
        pts.extend(quarter(r).map(|q| v.p(q)));
        out.push(Shape::Polygon {
            pts,
            fill: glow(k, rings),
        });
    }
    let mut arc: Vec<(f64, f64)> = quarter(f.home_radius).map(|q| v.p(q)).collect();
    arc.dedup();
    out.push(Shape::Line {
        pts: arc,
        color: Rgb(200, 150, 0),
        width: 1.0,
    });
    out.push(Shape::Rect {
        x: x0,
        y: y0,
        w,
        h,
        fill: None,
        stroke: Some((style::WALL, (0.8 * v.scale).max(2.0))),
    });
}

/// The robots in their LED colours, with a heading tick and, while
/// carrying, the item.
fn robot_shapes(out: &mut Vec<Shape>, v: &View, a: &Arena) {
    let f = a.params();
    let r = f.robot_radius * v.scale;
    for b in a.bots() {
        let (cx, cy) = v.p(b.pos);
        out.push(Shape::Circle {
            cx,
            cy,
            r,
            fill: Some(led(b.state, b.avoiding.is_some())),
            stroke: Some((style::ROBOT_EDGE, 1.0)),
        });
        out.push(Shape::Line {
            pts: vec![(cx, cy), v.p(b.pos + b.heading() * f.robot_radius)],
            color: style::HEADING,
            width: (0.3 * v.scale).max(1.0),
        });
        if b.carrying() {
            out.push(Shape::Circle {
                cx,
                cy,
                r: 0.35 * r,
                fill: Some(ITEM),
                stroke: Some((style::ROBOT_EDGE, 0.5)),
            });
        }
    }
}

/// The legend row centred at height `y`.
fn legend_shapes(out: &mut Vec<Shape>, y: f64) {
    let mut x = MARGIN;
    for (label, c) in [
        ("wander", WANDER),
        ("going home", GO_HOME),
        ("resolving a conflict", RESOLVE),
        ("item carried", ITEM),
        ("station", STATION),
        ("home light", LIGHT),
    ] {
        out.push(Shape::Circle {
            cx: x + 5.0,
            cy: y,
            r: 5.0,
            fill: Some(c),
            stroke: Some((style::ROBOT_EDGE, 0.5)),
        });
        out.push(Shape::Text {
            x: x + 14.0,
            y,
            text: label.to_string(),
            size: 11.0,
            color: style::INK,
            anchor: Anchor::Start,
        });
        x += 24.0 + 6.5 * label.len() as f64;
    }
}
