//! A still of the world at one time (`broth snapshot`): the same drawing and
//! colours as the replay viewer, as a [`Picture`] for SVG or PNG.
//!
//! Layout of the picture: a 2-line header (scenario, seed, clock, letters
//! placed), the map at `scale` px per u with a [`MARGIN`] on each side (map
//! y grows upwards, as in the world), then the legend rows. Its width is
//! `2·MARGIN + scale·width` px; [`size`] gives both numbers.
//!
//! With a [`Heat`] layer the congestion map ([`Congestion`]) is painted on
//! the floor under the lanes, one square per cell with a count, coloured
//! on the [`style::HEAT`] ramp by the square root of its share of the
//! largest count; a last legend row gives the ramp, the cell size and the
//! largest count in robot-seconds.

use super::canvas::{Anchor, Picture, Shape};
use super::congestion::{Congestion, HeatLayer};
use super::frame::{BucketView, Frame, Look, Scene, Waypoint};
use super::style::{self, Rgb};
use crate::world::{Place, RobotId, StationKind};
use glam::DVec2;

/// Margin round the map, px.
pub const MARGIN: f64 = 10.0;
/// Height of the header, px.
pub const HEADER: f64 = 40.0;
/// Height of one legend row, px.
pub const LEGEND_ROW: f64 = 18.0;
/// Default scale, px per u.
pub const DEFAULT_SCALE: f64 = 3.0;

const FONT: f64 = 11.0;

/// Mapping from map units to picture pixels.
#[derive(Debug, Clone, Copy)]
struct View {
    s: f64,
    x0: f64,
    y0: f64,
    length: f64,
}

impl View {
    fn p(&self, v: DVec2) -> (f64, f64) {
        (
            self.x0 + v.x * self.s,
            self.y0 + (self.length - v.y) * self.s,
        )
    }
}

/// Legend entries: label and how to draw its swatch.
enum Swatch {
    Robot(Rgb),
    Carrying,
    Action(Rgb),
    Bucket,
    Station(Rgb, bool),
}

/// Width a legend entry takes, px.
fn item_width(label: &str) -> f64 {
    15.0 + text_width(label, FONT) + 10.0
}

/// The legend entries in rows that fit `width` px: the picture's items,
/// then the actions on rows of their own.
fn legend_items(scene: &Scene, width: f64) -> Vec<Vec<(String, Swatch)>> {
    let things = vec![
        ("program".to_string(), Swatch::Robot(style::PROGRAM)),
        ("avoidance".into(), Swatch::Robot(style::AVOIDANCE)),
        ("blocked".into(), Swatch::Robot(style::BLOCKED)),
        ("carrying".into(), Swatch::Carrying),
        ("bucket (fill)".into(), Swatch::Bucket),
        (
            "word st.".into(),
            Swatch::Station(style::WORD_STATION, true),
        ),
        (
            "letter st.".into(),
            Swatch::Station(style::LETTER_STATION, true),
        ),
    ];
    let actions = scene
        .actions
        .iter()
        .enumerate()
        .map(|(k, a)| {
            (
                format!("action {k}: {a}"),
                Swatch::Action(style::action_color(k)),
            )
        })
        .collect();
    let mut rows = Vec::new();
    for group in [things, actions] {
        let mut row = Vec::new();
        let mut x = MARGIN;
        for item in group {
            let w = item_width(&item.0);
            if !row.is_empty() && x + w > width - MARGIN {
                rows.push(std::mem::take(&mut row));
                x = MARGIN;
            }
            x += w;
            row.push(item);
        }
        if !row.is_empty() {
            rows.push(row);
        }
    }
    rows
}

fn text_width(s: &str, size: f64) -> f64 {
    s.chars().count() as f64 * size * 0.6
}

/// The congestion layer of a still: the counts and which of them to show.
#[derive(Debug, Clone, Copy)]
pub struct Heat<'a> {
    pub map: &'a Congestion,
    pub layer: HeatLayer,
}

/// Width and height of a still of `scene` at `scale` px per u, with or
/// without a congestion layer (which adds two legend rows).
pub fn size(scene: &Scene, scale: f64, heat: bool) -> (u32, u32) {
    let w = 2.0 * MARGIN + scale * scene.width;
    let rows = (legend_items(scene, w.round()).len() + 2 * heat as usize) as f64;
    let h = HEADER + scale * scene.length + 2.0 * MARGIN + rows * LEGEND_ROW;
    (w.round() as u32, h.round() as u32)
}

fn bucket_shapes(out: &mut Vec<Shape>, c: (f64, f64), half: f64, fill: f64) {
    let (x, y, side) = (c.0 - half, c.1 - half, 2.0 * half);
    out.push(Shape::Rect {
        x,
        y,
        w: side,
        h: side,
        fill: Some(style::BUCKET),
        stroke: None,
    });
    let fh = side * fill.clamp(0.0, 1.0);
    if fh > 0.0 {
        out.push(Shape::Rect {
            x,
            y: y + side - fh,
            w: side,
            h: fh,
            fill: Some(style::BUCKET_FILL),
            stroke: None,
        });
    }
    out.push(Shape::Rect {
        x,
        y,
        w: side,
        h: side,
        fill: None,
        stroke: Some((style::BUCKET_EDGE, 1.0)),
    });
}

/// Draws a robot disc with its marks.
fn robot_shapes(
    out: &mut Vec<Shape>,
    c: (f64, f64),
    r: f64,
    look: Look,
    heading: DVec2,
    action: Option<u16>,
    carrying: bool,
) {
    let fill = match look {
        Look::Program => style::PROGRAM,
        Look::Avoidance => style::AVOIDANCE,
        Look::Blocked => style::BLOCKED,
    };
    let edge = if carrying { 2.5 } else { 1.0 };
    out.push(Shape::Circle {
        cx: c.0,
        cy: c.1,
        r,
        fill: Some(fill),
        stroke: Some((style::ROBOT_EDGE, edge)),
    });
    let tip = (c.0 + heading.x * r * 0.95, c.1 - heading.y * r * 0.95);
    out.push(Shape::Line {
        pts: vec![c, tip],
        color: style::HEADING,
        width: (r * 0.25).max(1.0),
    });
    if let Some(a) = action {
        out.push(Shape::Circle {
            cx: c.0,
            cy: c.1,
            r: (r * 0.42).max(1.5),
            fill: Some(style::action_color(a as usize)),
            stroke: None,
        });
    }
}

/// Paints the congestion cells on the floor; returns the largest count.
fn heat_shapes(out: &mut Vec<Shape>, v: &View, scene: &Scene, heat: &Heat) -> u32 {
    let m = heat.map;
    let counts = m.layer(heat.layer);
    let max = counts.iter().copied().max().unwrap_or(0);
    for (k, &n) in counts.iter().enumerate() {
        if n == 0 {
            continue;
        }
        let (cx, cy) = ((k % m.nx) as f64, (k / m.nx) as f64);
        let (x0, y0) = (cx * m.cell, cy * m.cell);
        let (x1, y1) = (
            (x0 + m.cell).min(scene.width),
            (y0 + m.cell).min(scene.length),
        );
        let (px, py) = v.p(DVec2::new(x0, y1));
        out.push(Shape::Rect {
            x: px,
            y: py,
            w: (x1 - x0) * v.s,
            h: (y1 - y0) * v.s,
            fill: Some(style::heat_color(style::heat_level(n, max))),
            stroke: None,
        });
    }
    max
}

/// The still of `frame` at `scale` px per u, with the congestion layer
/// when `heat` is given. Drawn bottom layer first: header, floor, the
/// congestion cells, lanes, storage spots, stations, buckets and robots,
/// then the legend.
pub fn picture(scene: &Scene, frame: &Frame, scale: f64, heat: Option<Heat>) -> Picture {
    let (width, height) = size(scene, scale, heat.is_some());
    let v = View {
        s: scale,
        x0: MARGIN,
        y0: HEADER + MARGIN,
        length: scene.length,
    };
    let mut sh = Vec::new();
    header_shapes(&mut sh, scene, frame);
    // Floor and walls.
    let (mx, my) = v.p(DVec2::new(0.0, scene.length));
    sh.push(Shape::Rect {
        x: mx,
        y: my,
        w: scene.width * scale,
        h: scene.length * scale,
        fill: Some(style::FLOOR),
        stroke: Some((style::WALL, 1.0)),
    });
    let heat_max = heat.as_ref().map(|h| heat_shapes(&mut sh, &v, scene, h));
    lane_shapes(&mut sh, &v, scene);
    spot_shapes(&mut sh, &v, scene);
    station_shapes(&mut sh, &v, scene, frame);
    moving_shapes(&mut sh, &v, scene, frame);
    let y = legend_shapes(&mut sh, scene, scale, width as f64);
    if let (Some(h), Some(max)) = (heat, heat_max) {
        heat_legend(&mut sh, y, &h, max);
    }
    Picture {
        width,
        height,
        background: style::PAPER,
        shapes: sh,
    }
}

/// The two header lines: scenario, seed and robots; clock and letters placed.
fn header_shapes(out: &mut Vec<Shape>, scene: &Scene, frame: &Frame) {
    let lines = [
        format!(
            "broth · \"{}\" · seed {} · {} robots",
            scene.name, scene.seed, scene.n_robots
        ),
        format!(
            "t = {:.1} s · letters placed {}",
            frame.t, frame.letters_placed
        ),
    ];
    header_lines(out, lines);
}

/// A still's two header lines, in the [`HEADER`] band (the arena's still
/// uses them too).
pub(super) fn header_lines(out: &mut Vec<Shape>, lines: [String; 2]) {
    for (text, y) in lines.into_iter().zip([12.0, 30.0]) {
        out.push(Shape::Text {
            x: MARGIN,
            y,
            text,
            size: 12.0,
            color: style::INK,
            anchor: Anchor::Start,
        });
    }
}

/// Lanes, with an arrow (1.3 u from its centre to its tip) at the middle of
/// each one-way lane.
fn lane_shapes(out: &mut Vec<Shape>, v: &View, scene: &Scene) {
    let lane_w = (0.25 * v.s).max(1.0);
    for l in &scene.lanes {
        out.push(Shape::Line {
            pts: vec![v.p(l.from), v.p(l.to)],
            color: style::LANE,
            width: lane_w,
        });
    }
    let a = 1.3;
    for l in scene.lanes.iter().filter(|l| l.one_way) {
        let d = (l.to - l.from).normalize_or_zero();
        let m = (l.from + l.to) * 0.5;
        let n = DVec2::new(-d.y, d.x);
        let pts = [
            m + d * a,
            m - d * a * 0.8 + n * a * 0.8,
            m - d * a * 0.8 - n * a * 0.8,
        ];
        out.push(Shape::Polygon {
            pts: pts.iter().map(|&q| v.p(q)).collect(),
            fill: style::ARROW,
        });
    }
}

/// Storage spots, as square outlines a bucket wide.
fn spot_shapes(out: &mut Vec<Shape>, v: &View, scene: &Scene) {
    let half = scene.bucket_radius * v.s;
    for &(p, k) in &scene.nodes {
        if k == Waypoint::Storage {
            let (x, y) = v.p(p);
            out.push(Shape::Rect {
                x: x - half,
                y: y - half,
                w: 2.0 * half,
                h: 2.0 * half,
                fill: None,
                stroke: Some((style::SPOT, 1.0)),
            });
        }
    }
}

/// Stations: filled when busy, the number of queued robots inside.
fn station_shapes(out: &mut Vec<Shape>, v: &View, scene: &Scene, frame: &Frame) {
    for (site, st) in scene.sites.iter().zip(&frame.stations) {
        let c = v.p(site.pos);
        let col = match site.kind {
            StationKind::Word => style::WORD_STATION,
            StationKind::Letter => style::LETTER_STATION,
        };
        let r = scene.station_radius * v.s;
        let fill = if st.busy { col } else { style::PAPER };
        out.push(Shape::Circle {
            cx: c.0,
            cy: c.1,
            r,
            fill: Some(fill),
            stroke: Some((col, 2.0)),
        });
        if st.queue > 0 {
            let tc = if st.busy { style::PAPER } else { col };
            out.push(Shape::Text {
                x: c.0,
                y: c.1,
                text: st.queue.to_string(),
                size: (r * 1.1).clamp(7.0, 16.0),
                color: tc,
                anchor: Anchor::Middle,
            });
        }
    }
}

/// Stored buckets, then the robots, each carried bucket under its robot.
fn moving_shapes(out: &mut Vec<Shape>, v: &View, scene: &Scene, frame: &Frame) {
    let half = scene.bucket_radius * v.s;
    let cap = scene.bucket_capacity.max(1) as f64;
    for b in frame.buckets.iter().filter(|b| b.place.carrier().is_none()) {
        bucket_shapes(out, v.p(b.pos), half, b.count as f64 / cap);
    }
    let carried: Vec<Option<&BucketView>> = (0..frame.robots.len())
        .map(|i| {
            frame
                .buckets
                .iter()
                .find(|b| b.place == Place::Carried(RobotId(i as u32)))
        })
        .collect();
    let r = scene.robot_radius * v.s;
    for (i, rv) in frame.robots.iter().enumerate() {
        let c = v.p(rv.pos);
        if let Some(b) = carried[i] {
            bucket_shapes(out, c, half, b.count as f64 / cap);
        }
        robot_shapes(out, c, r, rv.look, rv.heading, rv.action, rv.carrying);
    }
}

/// The legend rows under the map drawn at `scale` px per u, in a picture
/// `width` px wide; returns the height of the row after them.
fn legend_shapes(out: &mut Vec<Shape>, scene: &Scene, scale: f64, width: f64) -> f64 {
    let mut y = HEADER + scene.length * scale + 2.0 * MARGIN + LEGEND_ROW / 2.0 - 2.0;
    for row in legend_items(scene, width) {
        let mut x = MARGIN;
        for (label, sw) in row {
            swatch_shapes(out, (x + 6.0, y), sw);
            out.push(Shape::Text {
                x: x + 15.0,
                y,
                text: label.clone(),
                size: FONT,
                color: style::INK,
                anchor: Anchor::Start,
            });
            x += item_width(&label);
        }
        y += LEGEND_ROW;
    }
    y
}

/// A legend entry's swatch centred at `c`.
fn swatch_shapes(out: &mut Vec<Shape>, c: (f64, f64), sw: Swatch) {
    match sw {
        Swatch::Robot(col) => robot_shapes(out, c, 6.0, look_of(col), DVec2::X, None, false),
        Swatch::Carrying => {
            bucket_shapes(out, c, 6.0, 0.5);
            robot_shapes(out, c, 6.0, Look::Program, DVec2::X, None, true);
        }
        Swatch::Action(col) => {
            out.push(Shape::Circle {
                cx: c.0,
                cy: c.1,
                r: 6.0,
                fill: Some(style::AVOIDANCE),
                stroke: Some((style::ROBOT_EDGE, 1.0)),
            });
            out.push(Shape::Circle {
                cx: c.0,
                cy: c.1,
                r: 2.6,
                fill: Some(col),
                stroke: None,
            });
        }
        Swatch::Bucket => bucket_shapes(out, c, 6.0, 0.5),
        Swatch::Station(col, busy) => out.push(Shape::Circle {
            cx: c.0,
            cy: c.1,
            r: 6.0,
            fill: Some(if busy { col } else { style::PAPER }),
            stroke: Some((col, 2.0)),
        }),
    }
}

/// The congestion legend row at height `y`: the ramp from 0 to the largest
/// count, what is counted, the cell size and the window.
fn heat_legend(out: &mut Vec<Shape>, y: f64, h: &Heat, max: u32) {
    let m = h.map;
    let mut x = MARGIN;
    let steps = 10;
    for i in 0..steps {
        let v = (i as f64 + 0.5) / steps as f64;
        out.push(Shape::Rect {
            x,
            y: y - 6.0,
            w: 6.0,
            h: 12.0,
            fill: Some(style::heat_color(v)),
            stroke: None,
        });
        x += 6.0;
    }
    let lines = [
        format!("congestion: robot-seconds {}", h.layer.describe()),
        format!(
            "per {:.1} u cell, 0 – {:.1} (√ scale), t = {:.1}–{:.1} s, total {:.0}",
            m.cell,
            max as f64 * super::congestion::SECONDS_PER_COUNT,
            m.from,
            m.to,
            m.total_seconds(h.layer)
        ),
    ];
    for (i, text) in lines.into_iter().enumerate() {
        out.push(Shape::Text {
            x: if i == 0 { x + 5.0 } else { MARGIN },
            y: y + i as f64 * LEGEND_ROW,
            text,
            size: FONT,
            color: style::INK,
            anchor: Anchor::Start,
        });
    }
}

fn look_of(c: Rgb) -> Look {
    if c == style::AVOIDANCE {
        Look::Avoidance
    } else if c == style::BLOCKED {
        Look::Blocked
    } else {
        Look::Program
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::Engine;
    use crate::scenario::builtin;
    use crate::sim::Simulation;

    #[test]
    fn the_heat_layer_adds_one_square_per_counted_cell() {
        let s = builtin(&["duration=20".to_string()]).unwrap();
        let mut sim = Simulation::new(&s);
        let mut map = Congestion::new(&sim);
        while !sim.finished() {
            sim.step();
            map.observe(&sim);
        }
        let scene = Scene::of(&sim);
        let frame = Frame::capture(&sim);
        let plain = picture(&scene, &frame, 3.0, None);
        for layer in [HeatLayer::All, HeatLayer::Blocked, HeatLayer::Avoiding] {
            let with = picture(&scene, &frame, 3.0, Some(Heat { map: &map, layer }));
            let cells = map.layer(layer).iter().filter(|&&n| n > 0).count();
            assert!(cells > 0, "no {} cells in 20 s", layer.name());
            // One square per counted cell, ten ramp swatches, two legend lines.
            assert_eq!(with.shapes.len(), plain.shapes.len() + cells + 10 + 2);
            assert_eq!(with.height, plain.height + 2 * LEGEND_ROW as u32);
            assert_eq!(size(&scene, 3.0, true), (with.width, with.height));
            let hottest = with.shapes.iter().any(|s| {
                matches!(s, Shape::Rect { fill: Some(c), w, .. } if *c == style::HEAT[4] && *w > 10.0)
            });
            assert!(
                hottest,
                "the most congested cell is not in the darkest colour"
            );
        }
    }
}
