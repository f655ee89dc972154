//! The static obstacles — four walls round the table and the station
//! cylinders — and the queries the robots' sensors and the move check make
//! against them: ray casts for the proximity ring, distances for moves.
//!
//! The walls are the table's four edges and the stations are circles, so
//! every query is closed-form: a ray meets an edge at one division and a
//! circle at the root of one quadratic. With 11 stations a scan of them all
//! is cheaper than a tree. Robots are equal discs that move every step; they
//! stay on the uniform grid of `motion::Grid`.

use glam::DVec2;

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
    width: f64,
    height: f64,
    stations: Vec<DVec2>,
    station_radius: f64,
}

/// Where a ray from `o` along unit `d` first meets the circle (`c`, `r`),
/// within `range`; 0 when `o` is inside it.
pub fn ray_circle(o: DVec2, d: DVec2, c: DVec2, r: f64, range: f64) -> Option<f64> {
    let m = o - c;
    let cc = m.length_squared() - r * r;
    if cc <= 0.0 {
        return Some(0.0);
    }
    let b = m.dot(d);
    if b > 0.0 {
        return None; // pointing away from a circle it is outside
    }
    let disc = b * b - cc;
    if disc < 0.0 {
        return None;
    }
    let t = -b - disc.sqrt();
    (t <= range).then_some(t.max(0.0))
}

impl Statics {
    /// The walls of a `width × height` table and the station cylinders.
    pub fn new(width: f64, height: f64, stations: &[DVec2], station_radius: f64) -> Statics {
        Statics {
            width,
            height,
            stations: stations.to_vec(),
            station_radius,
        }
    }

    /// Distance from `p` to the nearest wall, cm (0 outside the table).
    fn wall_distance(&self, p: DVec2) -> f64 {
        p.x.min(p.y)
            .min(self.width - p.x)
            .min(self.height - p.y)
            .max(0.0)
    }

    /// Distance from `p` to the nearest wall or station surface (0 inside one), cm.
    pub fn distance(&self, p: DVec2) -> f64 {
        let post = self
            .stations
            .iter()
            .map(|s| (s.distance(p) - self.station_radius).max(0.0))
            .fold(f64::INFINITY, f64::min);
        self.wall_distance(p).min(post)
    }

    /// The first wall (or station, with `posts`) along unit `dir` from
    /// `origin` (inside the table) within `range`, if any.
    pub fn cast(&self, origin: DVec2, dir: DVec2, range: f64, posts: bool) -> Option<Hit> {
        let mut best = f64::INFINITY;
        let mut edge = |pos: f64, d: f64, lo: f64, hi: f64| {
            // The ray's coordinate `pos` moving at `d` reaches the edges `lo` and `hi`.
            if d < 0.0 {
                best = best.min((lo - pos) / d);
            } else if d > 0.0 {
                best = best.min((hi - pos) / d);
            }
        };
        edge(origin.x, dir.x, 0.0, self.width);
        edge(origin.y, dir.y, 0.0, self.height);
        if posts {
            for s in &self.stations {
                if let Some(t) = ray_circle(origin, dir, *s, self.station_radius, range) {
                    best = best.min(t);
                }
            }
        }
        let distance = best.max(0.0);
        (distance <= range).then_some(Hit { distance, dir })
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
