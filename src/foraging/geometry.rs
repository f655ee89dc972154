//! The static obstacles — four walls round the table and the station
//! cylinders — as one parry2d compound shape, and the queries the robots'
//! sensors and the move check make against it.
//!
//! parry keeps the compound's parts in a bounding-volume tree, so a ray or a
//! point query visits only the parts near it. Robots are equal discs that move
//! every step; they stay on the uniform grid of `motion::Grid` (rebuilt by a
//! counting sort each step), which for discs is cheaper than updating a tree.

use glam::DVec2;
use parry2d_f64::math::Pose;
use parry2d_f64::query::{PointQuery, Ray, RayCast};
use parry2d_f64::shape::{Compound, SharedShape};

/// Wall thickness, cm (walls lie outside the table).
const WALL: f64 = 5.0;

/// What a sensor ray hit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hit {
    /// Distance from the ray's origin, cm.
    pub distance: f64,
    /// Unit direction of the ray.
    pub dir: DVec2,
}

/// Walls and stations, as two compounds: a wandering robot seeks the
/// stations its colour sensors see but turns away from walls.
pub struct Statics {
    walls: Compound,
    posts: Compound,
    stations: Vec<DVec2>,
    station_radius: f64,
}

impl Statics {
    /// The walls of a `width × height` table and the station cylinders.
    pub fn new(width: f64, height: f64, stations: &[DVec2], station_radius: f64) -> Statics {
        let at = |x: f64, y: f64| Pose::from_translation(DVec2::new(x, y));
        let (hw, hh) = (0.5 * width + WALL, 0.5 * height + WALL);
        let walls = vec![
            (at(-0.5 * WALL, 0.5 * height), SharedShape::cuboid(0.5 * WALL, hh)),
            (
                at(width + 0.5 * WALL, 0.5 * height),
                SharedShape::cuboid(0.5 * WALL, hh),
            ),
            (at(0.5 * width, -0.5 * WALL), SharedShape::cuboid(hw, 0.5 * WALL)),
            (
                at(0.5 * width, height + 0.5 * WALL),
                SharedShape::cuboid(hw, 0.5 * WALL),
            ),
        ];
        let posts = stations
            .iter()
            .map(|s| (at(s.x, s.y), SharedShape::ball(station_radius)))
            .collect();
        Statics {
            walls: Compound::new(walls),
            posts: Compound::new(posts),
            stations: stations.to_vec(),
            station_radius,
        }
    }

    /// Distance from `p` to the nearest wall or station surface (0 inside one), cm.
    pub fn distance(&self, p: DVec2) -> f64 {
        let id = Pose::identity();
        let walls = self.walls.distance_to_point(&id, p, true);
        walls.min(self.posts.distance_to_point(&id, p, true))
    }

    /// The first wall (or station, with `posts`) along `dir` from `origin` within `range`, if any.
    pub fn cast(&self, origin: DVec2, dir: DVec2, range: f64, posts: bool) -> Option<Hit> {
        let ray = Ray::new(origin, dir);
        let id = Pose::identity();
        let wall = self.walls.cast_ray(&id, &ray, range, true);
        let post = if posts {
            self.posts.cast_ray(&id, &ray, range, true)
        } else {
            None
        };
        let distance = match (wall, post) {
            (Some(a), Some(b)) => a.min(b),
            (a, b) => a.or(b)?,
        };
        Some(Hit { distance, dir })
    }

    /// The nearest reading of a ring of `n` rays from `centre`, starting at
    /// `heading` and spaced evenly, each reaching `range` beyond `radius`.
    pub fn ring(
        &self,
        centre: DVec2,
        heading: f64,
        n: usize,
        radius: f64,
        range: f64,
        posts: bool,
    ) -> Option<Hit> {
        (0..n)
            .filter_map(|k| {
                let dir = DVec2::from_angle(heading + k as f64 * std::f64::consts::TAU / n as f64);
                self.cast(centre, dir, radius + range, posts)
            })
            .min_by(|a, b| a.distance.total_cmp(&b.distance))
    }

    /// The nearest station whose surface is within `range` of a robot of
    /// radius `r` at `p` (what its colour sensors see), lowest id on ties.
    pub fn station_in_sight(&self, p: DVec2, r: f64, range: f64) -> Option<DVec2> {
        let reach = r + self.station_radius + range;
        let mut best: Option<(f64, DVec2)> = None;
        for s in &self.stations {
            let d2 = s.distance_squared(p);
            if d2 <= reach * reach && best.is_none_or(|(b, _)| d2 < b) {
                best = Some((d2, *s));
            }
        }
        best.map(|(_, s)| s)
    }

    /// The station a robot of radius `r` at `p` touches (within `slack` cm), lowest id first.
    pub fn touched_station(&self, p: DVec2, r: f64, slack: f64) -> Option<usize> {
        let reach = r + self.station_radius + slack;
        self.stations
            .iter()
            .position(|s| s.distance_squared(p) <= reach * reach)
    }

    /// Station centres within `radius` of `p`.
    pub fn stations_near(&self, p: DVec2, radius: f64, out: &mut Vec<DVec2>) {
        out.extend(
            self.stations
                .iter()
                .copied()
                .filter(|s| s.distance_squared(p) <= radius * radius),
        );
    }
}
