//! The static obstacles — four walls round the table and the station
//! cylinders — and the queries the robots' sensors and the move check make
//! against them: ray casts for the proximity ring, distances for moves.
//!
//! The shapes are parry2d's: the walls are a closed `Polyline` along the
//! table's edges and the stations a `Compound` of `Ball`s (parry keeps a
//! bounding-volume tree over its parts). The robots are equal discs that all
//! move every step, so they stay on the uniform grid of `motion::Grid`: a
//! grid rebuilt each step is cheaper for them than a tree kept up to date.

use glam::DVec2;
use parry2d_f64::math::Pose;
use parry2d_f64::query::{PointQuery, Ray, RayCast};
use parry2d_f64::shape::{Ball, Compound, Polyline, SharedShape};

/// What a sensor ray hit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hit {
    /// Distance from the ray's origin, cm.
    pub distance: f64,
    /// Unit direction of the ray.
    pub dir: DVec2,
}

/// Walls and stations: a wandering robot seeks the stations its colour
/// sensors see but turns away from walls.
pub struct Statics {
    /// The table's edges, corner to corner and closed.
    walls: Polyline,
    /// The station cylinders; `None` on a table without stations.
    posts: Option<Compound>,
    stations: Vec<DVec2>,
    station_radius: f64,
}

/// Where a ray from `o` along unit `d` first meets the circle (`c`, `r`),
/// within `range`; 0 when `o` is inside it.
pub fn ray_circle(o: DVec2, d: DVec2, c: DVec2, r: f64, range: f64) -> Option<f64> {
    Ball::new(r).cast_ray(&Pose::from_translation(c), &Ray::new(o, d), range, true)
}

impl Statics {
    /// The walls of a `width × height` table and the station cylinders.
    pub fn new(width: f64, height: f64, stations: &[DVec2], station_radius: f64) -> Statics {
        let corners = vec![
            DVec2::ZERO,
            DVec2::new(width, 0.0),
            DVec2::new(width, height),
            DVec2::new(0.0, height),
        ];
        let walls = Polyline::new(corners, Some(vec![[0, 1], [1, 2], [2, 3], [3, 0]]));
        let posts = (!stations.is_empty()).then(|| {
            let ball = SharedShape::ball(station_radius);
            Compound::new(
                stations
                    .iter()
                    .map(|&c| (Pose::from_translation(c), ball.clone()))
                    .collect(),
            )
        });
        Statics {
            walls,
            posts,
            stations: stations.to_vec(),
            station_radius,
        }
    }

    /// Distance from `p` (on the table) to the nearest wall or station
    /// surface (0 inside a station), cm.
    pub fn distance(&self, p: DVec2) -> f64 {
        let wall = self.walls.distance_to_local_point(p, false);
        match &self.posts {
            Some(posts) => wall.min(posts.distance_to_local_point(p, true)),
            None => wall,
        }
    }

    /// The first wall (or station, with `posts`) along unit `dir` from
    /// `origin` (inside the table) within `range`, if any.
    pub fn cast(&self, origin: DVec2, dir: DVec2, range: f64, posts: bool) -> Option<Hit> {
        let ray = Ray::new(origin, dir);
        let wall = self.walls.cast_local_ray(&ray, range, false);
        let post = match (&self.posts, posts) {
            (Some(p), true) => p.cast_local_ray(&ray, range, true),
            _ => None,
        };
        let distance = match (wall, post) {
            (Some(a), Some(b)) => a.min(b),
            (a, b) => a.or(b)?,
        };
        Some(Hit {
            distance: distance.max(0.0),
            dir,
        })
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rays_meet_walls_and_stations_where_they_are() {
        let s = Statics::new(150.0, 80.0, &[DVec2::new(50.0, 40.0)], 4.0);
        let h = s
            .cast(DVec2::new(10.0, 40.0), DVec2::X, 200.0, false)
            .unwrap();
        assert!((h.distance - 140.0).abs() < 1e-9);
        let h = s
            .cast(DVec2::new(10.0, 40.0), DVec2::X, 100.0, true)
            .unwrap();
        assert!((h.distance - 36.0).abs() < 1e-9);
        assert!(
            s.cast(DVec2::new(10.0, 40.0), DVec2::X, 30.0, true)
                .is_none()
        );
        let h = s
            .cast(DVec2::new(10.0, 40.0), -DVec2::Y, 100.0, true)
            .unwrap();
        assert!((h.distance - 40.0).abs() < 1e-9);
        assert!((s.distance(DVec2::new(50.0, 50.0)) - 6.0).abs() < 1e-9);
        assert_eq!(s.distance(DVec2::new(51.0, 40.0)), 0.0);
        assert!((s.distance(DVec2::new(2.0, 30.0)) - 2.0).abs() < 1e-9);
        // A ray passing beside the station misses it.
        assert!(
            ray_circle(
                DVec2::new(10.0, 45.0),
                DVec2::X,
                DVec2::new(50.0, 40.0),
                4.0,
                100.0
            )
            .is_none()
        );
        let ring = s
            .ring(DVec2::new(3.0, 40.0), 0.0, 8, 3.0, 6.0, false)
            .unwrap();
        assert!((ring.distance - 3.0).abs() < 1e-9 && ring.dir.x < -0.99);
    }
}
