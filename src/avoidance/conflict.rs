//! Conflict detection (docs/model.md): another robot — or, for a loaded robot,
//! a stored bucket — within the evade distance inside the heading cone, or a
//! robot stuck for more than `stuck_decisions` decisions.

use crate::motion::{CellLists, Grid};
use glam::DVec2;

/// Conflict geometry, derived from the scenario.
#[derive(Debug, Clone, Copy)]
pub struct ConflictParams {
    /// Centre distance below which a robot ahead is a conflict, u.
    pub evade_distance: f64,
    /// Cosine of the cone half-angle.
    pub cone_cos: f64,
    /// Radius counting n_a, u.
    pub vicinity_radius: f64,
    /// Refused decisions in a row that make a robot stuck.
    pub stuck_decisions: u32,
}

/// What set off a conflict.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Cause {
    /// Robot (by index) ahead.
    Robot(u32),
    /// Stored bucket ahead at this position.
    Bucket(DVec2),
    /// Unable to move.
    Stuck,
}

/// What a conflict scan saw around a robot: the distance to the nearest
/// other robot, and to the nearest stored bucket when it looked at buckets,
/// each capped at the scan radius (anything farther was not looked at).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Clearance {
    pub robot: f64,
    pub bucket: Option<f64>,
}

/// Is `other` within the evade distance inside the cone around `heading`?
#[inline]
pub fn in_cone(pos: DVec2, heading: DVec2, other: DVec2, p: &ConflictParams) -> bool {
    let d = other - pos;
    let l2 = d.length_squared();
    l2 <= p.evade_distance * p.evade_distance && d.dot(heading) >= p.cone_cos * l2.sqrt()
}

/// What a robot can see of the other robots alone: their positions at the
/// start of the step, in a grid. Both environments query it; the
/// warehouse's [`Neighbourhood`] adds the stored buckets.
#[derive(Debug, Clone, Copy)]
pub struct Crowd<'a> {
    pub grid: &'a Grid,
    /// Robot positions at the start of the step, by robot index.
    pub pos: &'a [DVec2],
}

impl Crowd<'_> {
    /// The nearest other robot within the evade distance in the cone of
    /// robot `i` heading along `heading`; ties broken by the lower index.
    pub fn nearest_in_cone(&self, i: usize, heading: DVec2, p: &ConflictParams) -> Option<u32> {
        let pos = self.pos[i];
        let mut best: Option<(f64, u32)> = None;
        self.grid.for_each_near(pos, p.evade_distance, |j| {
            if j as usize != i {
                let q = self.pos[j as usize];
                if in_cone(pos, heading, q, p) {
                    let d2 = q.distance_squared(pos);
                    if best.is_none_or(|(bd, bj)| d2 < bd || (d2 == bd && j < bj)) {
                        best = Some((d2, j));
                    }
                }
            }
        });
        best.map(|(_, j)| j)
    }

    /// Robots other than `i` within `radius` of robot `i` (n_a).
    pub fn count_within(&self, i: usize, radius: f64) -> u32 {
        let pos = self.pos[i];
        let mut n = 0;
        let r2 = radius * radius;
        self.grid.for_each_near(pos, radius, |j| {
            if j as usize != i && self.pos[j as usize].distance_squared(pos) <= r2 {
                n += 1;
            }
        });
        n
    }

    /// The positions of robots other than `i` within `radius` of robot `i`,
    /// in grid order, into `out` (cleared first).
    pub fn collect_within(&self, i: usize, radius: f64, out: &mut Vec<DVec2>) {
        let pos = self.pos[i];
        let r2 = radius * radius;
        out.clear();
        self.grid.for_each_near(pos, radius, |j| {
            let q = self.pos[j as usize];
            if j as usize != i && q.distance_squared(pos) <= r2 {
                out.push(q);
            }
        });
    }

    /// Is some robot other than `i` closer than `d` to `p`?
    pub fn occupied(&self, i: usize, p: DVec2, d: f64) -> bool {
        let mut hit = false;
        let d2 = d * d;
        self.grid.for_each_near(p, d, |j| {
            hit |= j as usize != i && self.pos[j as usize].distance_squared(p) < d2;
        });
        hit
    }
}

/// What a robot can see of the others: robot positions at the start of the
/// step and stored buckets, each with its grid (built in the sense phase).
#[derive(Debug, Clone, Copy)]
pub struct Neighbourhood<'a> {
    pub robots: &'a Grid,
    /// Robot positions at the start of the step, by robot index.
    pub robot_pos: &'a [DVec2],
    /// The stored buckets, by bucket id.
    pub buckets: &'a CellLists,
    /// Positions of buckets by id (those of `buckets` are stored).
    pub bucket_pos: &'a [DVec2],
}

impl Neighbourhood<'_> {
    /// The nearest robot (then stored bucket, if `loaded`) in the cone of
    /// robot `i` heading along `heading`; ties broken by the lower index.
    ///
    /// The scan looks at everything within `scan` of the robot (at least
    /// the evade distance), and also returns how near the nearest other
    /// robot and, when `loaded` and no robot set off a conflict, the nearest
    /// stored bucket were, each capped at `scan` (see [`Clearance`]).
    ///
    /// With `near = Some((list, radius))`, `radius` at most the evade
    /// distance, the same scan also lists the robots other than `i` within
    /// `radius` of robot `i` (cleared first).
    pub fn find_conflict(
        &self,
        i: usize,
        heading: DVec2,
        loaded: bool,
        p: &ConflictParams,
        scan: f64,
        mut near: Option<(&mut Vec<u32>, f64)>,
    ) -> (Option<Cause>, Clearance) {
        let pos = self.robot_pos[i];
        let mut best: Option<(f64, u32)> = None;
        debug_assert!(near.as_ref().is_none_or(|(_, r)| *r <= p.evade_distance));
        debug_assert!(scan >= p.evade_distance);
        let near_r2 = near.as_ref().map_or(f64::NEG_INFINITY, |(_, r)| r * r);
        if let Some((list, _)) = &mut near {
            list.clear();
        }
        let mut robot_d2 = scan * scan;
        self.robots.for_each_near(pos, scan, |j| {
            if j as usize != i {
                let q = self.robot_pos[j as usize];
                let d2 = q.distance_squared(pos);
                robot_d2 = robot_d2.min(d2);
                if let Some((list, _)) = &mut near
                    && d2 <= near_r2
                {
                    list.push(j);
                }
                if in_cone(pos, heading, q, p)
                    && best.is_none_or(|(bd, bj)| d2 < bd || (d2 == bd && j < bj))
                {
                    best = Some((d2, j));
                }
            }
        });
        let mut seen = Clearance {
            robot: robot_d2.sqrt(),
            bucket: None,
        };
        if let Some((_, j)) = best {
            return (Some(Cause::Robot(j)), seen);
        }
        if loaded {
            let mut hit: Option<(f64, DVec2)> = None;
            let mut bucket_d2 = scan * scan;
            self.buckets.for_each_near(pos, scan, |b| {
                let q = self.bucket_pos[b as usize];
                let d2 = q.distance_squared(pos);
                bucket_d2 = bucket_d2.min(d2);
                if in_cone(pos, heading, q, p) {
                    // Equally near buckets: the one with the lower x, then y
                    // (so the grid's order does not decide).
                    let key = (d2, q.x, q.y);
                    if hit.is_none_or(|(bd, bq)| key < (bd, bq.x, bq.y)) {
                        hit = Some((d2, q));
                    }
                }
            });
            seen.bucket = Some(bucket_d2.sqrt());
            if let Some((_, q)) = hit {
                return (Some(Cause::Bucket(q)), seen);
            }
        }
        (None, seen)
    }

    /// The robots alone.
    pub fn crowd(&self) -> Crowd<'_> {
        Crowd {
            grid: self.robots,
            pos: self.robot_pos,
        }
    }

    /// Robots other than `i` within `radius` of robot `i` (n_a).
    pub fn count_within(&self, i: usize, radius: f64) -> u32 {
        self.crowd().count_within(i, radius)
    }

    /// The positions of robots other than `i` within `radius` of robot `i`
    /// (in grid order), and of stored buckets within it when `loaded`.
    pub fn collect_near(
        &self,
        i: usize,
        radius: f64,
        loaded: bool,
        robots: &mut Vec<DVec2>,
        buckets: &mut Vec<DVec2>,
    ) {
        let pos = self.robot_pos[i];
        let r2 = radius * radius;
        self.crowd().collect_within(i, radius, robots);
        buckets.clear();
        if loaded {
            self.buckets.for_each_near(pos, radius, |b| {
                let q = self.bucket_pos[b as usize];
                if q.distance_squared(pos) <= r2 {
                    buckets.push(q);
                }
            });
        }
    }

    /// Is some robot other than `i` closer than `d` to `p`?
    pub fn occupied(&self, i: usize, p: DVec2, d: f64) -> bool {
        self.crowd().occupied(i, p, d)
    }
}
