//! Where things are on the table: the stations on a lattice with the home
//! corner's cell left free, and the robots' start spots.
//!
//! The lattice has `rows × cols` cells of the table's aspect with at least
//! `stations + 1` cells; stations take the cell centres row by row from the
//! bottom, skipping the bottom-left cell (the home corner). With the paper's
//! 11 stations on a 150 × 80 cm table that is a 4 × 3 lattice: 11 stations
//! spread evenly and the lit home in the twelfth cell.

use super::ForagingParams;
use glam::DVec2;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;

/// Clearance robots need to pass between two obstacles: one robot diameter.
fn passage(f: &ForagingParams) -> f64 {
    2.0 * f.robot_radius
}

/// Station centres, in station-id order.
pub fn stations(f: &ForagingParams) -> Vec<DVec2> {
    let n = f.stations as usize;
    let cells = n + 1;
    let rows = ((cells as f64 * f.height / f.width).sqrt().round() as usize).clamp(1, cells);
    let cols = cells.div_ceil(rows);
    let (cw, ch) = (f.width / cols as f64, f.height / rows as f64);
    (0..rows)
        .flat_map(|r| (0..cols).map(move |c| (r, c)))
        .filter(|&rc| rc != (0, 0))
        .take(n)
        .map(|(r, c)| DVec2::new((c as f64 + 0.5) * cw, (r as f64 + 0.5) * ch))
        .collect()
}

/// The home corner (the lamp stands above it).
pub fn home() -> DVec2 {
    DVec2::ZERO
}

/// Whether a robot centred at `p` is clear of the walls, the stations and
/// the home area by `margin` beyond its body.
fn clear(f: &ForagingParams, stations: &[DVec2], p: DVec2, margin: f64) -> bool {
    let r = f.robot_radius + margin;
    p.x >= r
        && p.y >= r
        && p.x <= f.width - r
        && p.y <= f.height - r
        && p.length() > f.home_radius + r
        && stations
            .iter()
            .all(|s| s.distance(p) >= f.station_radius + r)
}

/// Candidate start spots: a square lattice one diameter plus a passage apart,
/// clear of walls, stations and home, in row order.
fn start_spots(f: &ForagingParams, stations: &[DVec2]) -> Vec<DVec2> {
    let step = 2.0 * f.robot_radius + passage(f);
    let nx = (f.width / step).floor() as usize;
    let ny = (f.height / step).floor() as usize;
    let mut out = Vec::new();
    for j in 0..ny {
        for i in 0..nx {
            let p = DVec2::new((i as f64 + 0.5) * step, (j as f64 + 0.5) * step);
            if clear(f, stations, p, 0.5 * passage(f)) {
                out.push(p);
            }
        }
    }
    out
}

/// Start positions and headings of the robots, drawn from the `layout` stream.
pub fn starts(f: &ForagingParams, stations: &[DVec2], rng: &mut ChaCha8Rng) -> Vec<(DVec2, f64)> {
    use rand::Rng;
    let mut spots = start_spots(f, stations);
    spots.shuffle(rng);
    spots
        .into_iter()
        .take(f.robots as usize)
        .map(|p| {
            (
                p,
                rng.random_range(-std::f64::consts::PI..std::f64::consts::PI),
            )
        })
        .collect()
}

/// Why an arena cannot be built from its parameters.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FitError {
    #[error(
        "station {station} at ({x:.1}, {y:.1}) cm leaves {room:.1} cm to a wall; robots need {gap:.1} cm \
         (one diameter) to pass: use fewer or smaller stations, or a larger table"
    )]
    StationNearWall {
        station: usize,
        x: f64,
        y: f64,
        room: f64,
        gap: f64,
    },
    #[error(
        "station {station} at ({x:.1}, {y:.1}) cm is {room:.1} cm from the home area; robots need {gap:.1} cm: \
         use a smaller foraging.home_radius or fewer stations"
    )]
    StationNearHome {
        station: usize,
        x: f64,
        y: f64,
        room: f64,
        gap: f64,
    },
    #[error(
        "stations {a} and {b} are {room:.1} cm apart; robots need {gap:.1} cm to pass: \
         use fewer or smaller stations, or a larger table"
    )]
    StationsClose {
        a: usize,
        b: usize,
        room: f64,
        gap: f64,
    },
    #[error(
        "the home area (radius {home_radius} cm) leaves no room to turn on a {width} × {height} cm table"
    )]
    HomeTooLarge {
        home_radius: f64,
        width: f64,
        height: f64,
    },
    #[error(
        "{robots} robots do not fit: the table has {spots} start spots clear of walls, stations and home \
         (one diameter apart); use fewer robots or a larger table"
    )]
    TooManyRobots { robots: u32, spots: usize },
}

/// Whether the arena can be built: stations apart from each other, the walls
/// and the home by at least a passage, and room to start every robot.
pub fn check_fits(f: &ForagingParams) -> Result<(), FitError> {
    let st = stations(f);
    let gap = passage(f);
    for (i, a) in st.iter().enumerate() {
        let wall = a.x.min(a.y).min(f.width - a.x).min(f.height - a.y) - f.station_radius;
        if wall < gap {
            return Err(FitError::StationNearWall {
                station: i,
                x: a.x,
                y: a.y,
                room: wall,
                gap,
            });
        }
        let home = a.length() - f.station_radius - f.home_radius;
        if home < gap {
            return Err(FitError::StationNearHome {
                station: i,
                x: a.x,
                y: a.y,
                room: home,
                gap,
            });
        }
        for (j, b) in st.iter().enumerate().skip(i + 1) {
            let d = a.distance(*b) - 2.0 * f.station_radius;
            if d < gap {
                return Err(FitError::StationsClose {
                    a: i,
                    b: j,
                    room: d,
                    gap,
                });
            }
        }
    }
    if f.home_radius + 2.0 * f.robot_radius > f.width.min(f.height) {
        return Err(FitError::HomeTooLarge {
            home_radius: f.home_radius,
            width: f.width,
            height: f.height,
        });
    }
    let spots = start_spots(f, &st).len();
    if spots < f.robots as usize {
        return Err(FitError::TooManyRobots {
            robots: f.robots,
            spots,
        });
    }
    Ok(())
}
