//! The palette and sizes shared by the snapshot (SVG, PNG) and the replay
//! viewer, so that a still and the player look the same.

/// An RGB colour.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Rgb(pub u8, pub u8, pub u8);

impl Rgb {
    /// `#rrggbb`.
    pub fn hex(self) -> String {
        format!("#{:02x}{:02x}{:02x}", self.0, self.1, self.2)
    }
}

/// Floor of the warehouse.
pub const FLOOR: Rgb = Rgb(247, 246, 241);
/// Outside the map (the margin and the legend strip).
pub const PAPER: Rgb = Rgb(255, 255, 255);
/// Map border.
pub const WALL: Rgb = Rgb(120, 120, 120);
/// Lanes between waypoints.
pub const LANE: Rgb = Rgb(200, 200, 196);
/// One-way arrows on lanes.
pub const ARROW: Rgb = Rgb(150, 150, 146);
/// Storage spot outline.
pub const SPOT: Rgb = Rgb(214, 203, 180);
/// Bucket body (empty part), fill (letters held) and outline.
pub const BUCKET: Rgb = Rgb(238, 228, 205);
pub const BUCKET_FILL: Rgb = Rgb(176, 124, 52);
pub const BUCKET_EDGE: Rgb = Rgb(112, 82, 40);
/// Word and letter stations.
pub const WORD_STATION: Rgb = Rgb(44, 160, 44);
pub const LETTER_STATION: Rgb = Rgb(148, 103, 189);
/// Robots by mode.
pub const PROGRAM: Rgb = Rgb(31, 119, 180);
pub const AVOIDANCE: Rgb = Rgb(255, 127, 14);
pub const BLOCKED: Rgb = Rgb(214, 39, 40);
/// Robot outline, and the thicker outline of a robot carrying a bucket.
pub const ROBOT_EDGE: Rgb = Rgb(30, 30, 30);
/// The heading tick drawn from a robot's centre to its rim.
pub const HEADING: Rgb = Rgb(255, 255, 255);
/// Text.
pub const INK: Rgb = Rgb(34, 34, 34);

/// Colour of the dot marking action k (the action set's index) on a robot
/// in avoidance; cycles after the last entry.
pub const ACTIONS: [Rgb; 6] = [
    Rgb(20, 20, 20),
    Rgb(255, 221, 0),
    Rgb(23, 190, 207),
    Rgb(227, 119, 194),
    Rgb(140, 86, 75),
    Rgb(127, 127, 127),
];

/// The colour of action `k`'s mark.
pub fn action_color(k: usize) -> Rgb {
    ACTIONS[k % ACTIONS.len()]
}

/// Series colours of plots.
pub const SERIES: [Rgb; 10] = [
    Rgb(31, 119, 180),
    Rgb(255, 127, 14),
    Rgb(44, 160, 44),
    Rgb(214, 39, 40),
    Rgb(148, 103, 189),
    Rgb(140, 86, 75),
    Rgb(227, 119, 194),
    Rgb(127, 127, 127),
    Rgb(188, 189, 34),
    Rgb(23, 190, 207),
];

/// The colour of series `k`.
pub fn series_color(k: usize) -> Rgb {
    SERIES[k % SERIES.len()]
}

/// Stops of the congestion map's colour ramp, from the least to the most
/// congested cell (purples, apart from every colour a robot can have).
pub const HEAT: [Rgb; 5] = [
    Rgb(233, 224, 242),
    Rgb(197, 167, 222),
    Rgb(155, 103, 196),
    Rgb(112, 45, 160),
    Rgb(70, 0, 110),
];

/// The congestion colour at `v` in [0, 1] (0: least, 1: most), linear
/// between the [`HEAT`] stops.
pub fn heat_color(v: f64) -> Rgb {
    let v = if v.is_finite() {
        v.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let x = v * (HEAT.len() - 1) as f64;
    let i = (x.floor() as usize).min(HEAT.len() - 2);
    let f = x - i as f64;
    let (a, b) = (HEAT[i], HEAT[i + 1]);
    let mix = |p: u8, q: u8| (p as f64 + (q as f64 - p as f64) * f).round() as u8;
    Rgb(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// Where a cell's count falls on the ramp: the square root of its share of
/// the largest count (so a few hot cells do not wash out the rest).
pub fn heat_level(count: u32, max: u32) -> f64 {
    if max == 0 {
        0.0
    } else {
        (count as f64 / max as f64).sqrt()
    }
}

/// The palette as a JSON object for the viewer's script.
pub fn palette_json() -> serde_json::Value {
    let h = |c: Rgb| serde_json::Value::String(c.hex());
    serde_json::json!({
        "floor": h(FLOOR),
        "paper": h(PAPER),
        "wall": h(WALL),
        "lane": h(LANE),
        "arrow": h(ARROW),
        "spot": h(SPOT),
        "bucket": h(BUCKET),
        "bucketFill": h(BUCKET_FILL),
        "bucketEdge": h(BUCKET_EDGE),
        "wordStation": h(WORD_STATION),
        "letterStation": h(LETTER_STATION),
        "program": h(PROGRAM),
        "avoidance": h(AVOIDANCE),
        "blocked": h(BLOCKED),
        "robotEdge": h(ROBOT_EDGE),
        "heading": h(HEADING),
        "ink": h(INK),
        "actions": ACTIONS.iter().map(|&c| h(c)).collect::<Vec<_>>(),
        "heat": HEAT.iter().map(|&c| h(c)).collect::<Vec<_>>(),
    })
}
