//! Physical collisions: a move that would overlap another robot, leave the
//! map, or push a carried bucket into a stored one is refused (docs/model.md).
//!
//! The check comes in two halves. The first runs on the step's snapshot, in
//! the (parallel) decide phase: the walls and the stored buckets do not move
//! during the move phase, so [`clear_of_walls_and_buckets`] checks them in
//! full, and [`MoveCheck::list_near`] (or the conflict scan) lists the robots
//! the move could reach. [`hits_robot`] runs in the move phase, in robot-id
//! order, against the listed robots' current positions.
//! Together they give the same answer as one check against the current
//! positions of every robot.

use crate::motion::spatial::{CellLists, Grid};
use glam::DVec2;

/// Geometry needed to check a move.
pub struct MoveCheck<'a> {
    pub robot_grid: &'a Grid,
    /// Positions of all robots at the start of the step (the items of
    /// `robot_grid`).
    pub robot_pos: &'a [DVec2],
    /// The stored buckets, by bucket id.
    pub bucket_grid: &'a CellLists,
    /// Positions of buckets by id (those of `bucket_grid` are stored).
    pub stored_pos: &'a [DVec2],
    pub robot_radius: f64,
    pub bucket_radius: f64,
    pub width: f64,
    pub length: f64,
    /// How far a robot may move in one step, u (v_max·dt).
    pub reach: f64,
}

impl MoveCheck<'_> {
    /// Robots other than `i` that could overlap robot `i` ending its move
    /// at `to`, into `near` (cleared first): those whose step-start
    /// position lies within 2·r + reach of `to` (a robot touching `to` at
    /// the end of its own move of at most `reach` started there). The list
    /// is a superset of what [`hits_robot`] can find, so the answer is that
    /// of a check against every robot.
    pub fn list_near(&self, i: usize, to: DVec2, near: &mut Vec<u32>) {
        let r = self.near_reach();
        let r2 = r * r;
        near.clear();
        self.robot_grid.for_each_near(to, r, |j| {
            if j as usize != i && self.robot_pos[j as usize].distance_squared(to) <= r2 {
                near.push(j);
            }
        });
    }

    /// The radius of [`Self::list_near`] around a move's end, u: 2·r +
    /// reach, with a margin for rounding in the speed caps.
    #[inline]
    pub fn near_reach(&self) -> f64 {
        (2.0 * self.robot_radius + self.reach) * (1.0 + 1e-6)
    }
}

/// The part of the check that holds for the whole move phase: may a robot
/// (carrying a bucket or not) end its move at `to`, given the walls and the
/// stored buckets? False: refused.
pub fn clear_of_walls_and_buckets(to: DVec2, loaded: bool, c: &MoveCheck<'_>) -> bool {
    if !clear_of_walls(to, loaded, c) {
        return false;
    }
    if loaded {
        let min_b = (2.0 * c.bucket_radius) * (2.0 * c.bucket_radius);
        let mut hit = false;
        c.bucket_grid.for_each_near(to, 2.0 * c.bucket_radius, |b| {
            hit |= to.distance_squared(c.stored_pos[b as usize]) < min_b;
        });
        return !hit;
    }
    true
}

/// The walls' half of [`clear_of_walls_and_buckets`]: is a robot (carrying
/// a bucket or not) at `to` inside the map?
#[inline]
pub fn clear_of_walls(to: DVec2, loaded: bool, c: &MoveCheck<'_>) -> bool {
    let r = c.robot_radius;
    let rr = if loaded { r.max(c.bucket_radius) } else { r };
    !(to.x < rr || to.y < rr || to.x > c.width - rr || to.y > c.length - rr || !to.is_finite())
}

/// Would a robot at `to` overlap one of the robots `near` (by index), at
/// their current positions `cur_pos`?
#[inline]
pub fn hits_robot(to: DVec2, near: &[u32], cur_pos: &[DVec2], robot_radius: f64) -> bool {
    let min_d2 = (2.0 * robot_radius) * (2.0 * robot_radius);
    near.iter()
        .any(|&j| to.distance_squared(cur_pos[j as usize]) < min_d2)
}
