//! Phase 2 (sense): the step-start snapshot of robot positions and the
//! stored buckets, each in a uniform grid, lent to decisions as a
//! [`Neighbourhood`].

use crate::avoidance::conflict::Neighbourhood;
use crate::motion::Grid;
use crate::world::{Bucket, Robot};
use glam::DVec2;

/// The spatial index of one step.
#[derive(Debug, Clone)]
pub(super) struct Spatial {
    pub robot_grid: Grid,
    pub bucket_grid: Grid,
    /// Robot positions at the start of the step, by robot index.
    pub snapshot: Vec<DVec2>,
    /// Positions of stored buckets, the items of `bucket_grid`.
    pub stored_pos: Vec<DVec2>,
    /// A bucket was picked up or set down since the bucket grid was built.
    pub buckets_dirty: bool,
    /// Where buckets were set down since the last snapshot.
    pub set_downs: Vec<DVec2>,
}

impl Spatial {
    pub fn new(width: f64, length: f64, cell: f64, positions: Vec<DVec2>) -> Self {
        Spatial {
            robot_grid: Grid::new(width, length, cell),
            bucket_grid: Grid::new(width, length, cell),
            snapshot: positions,
            stored_pos: Vec::new(),
            buckets_dirty: true,
            set_downs: Vec::new(),
        }
    }

    /// Takes the snapshot: robot positions `cur`, and the stored buckets
    /// when they changed.
    pub fn rebuild(&mut self, cur: &[DVec2], buckets: &[Bucket]) {
        self.snapshot.copy_from_slice(cur);
        self.robot_grid.rebuild(self.snapshot.iter().copied());
        if self.buckets_dirty {
            self.stored_pos.clear();
            self.stored_pos
                .extend(buckets.iter().filter(|b| b.spot.is_some()).map(|b| b.pos));
            self.bucket_grid.rebuild(self.stored_pos.iter().copied());
            self.buckets_dirty = false;
        }
    }

    /// After [`Self::rebuild`]: the robots within `radius` of a bucket set
    /// down since the last snapshot lose their conflict-scan horizons
    /// (`Robot::clear_until`), which did not know of it. (The robot that set
    /// it down stood within the arrival tolerance of it, so the other
    /// robots' horizons nearly always kept clear of it anyway; this covers
    /// the rest.)
    pub fn reset_horizons(&mut self, robots: &mut [Robot], radius: f64) {
        let Spatial {
            robot_grid,
            snapshot,
            set_downs,
            ..
        } = self;
        let r2 = radius * radius;
        for q in set_downs.drain(..) {
            robot_grid.for_each_near(q, radius, |j| {
                if snapshot[j as usize].distance_squared(q) <= r2 {
                    robots[j as usize].clear_until = 0;
                }
            });
        }
    }

    /// The view decisions read.
    pub fn view(&self) -> Neighbourhood<'_> {
        Neighbourhood {
            robots: &self.robot_grid,
            robot_pos: &self.snapshot,
            buckets: &self.bucket_grid,
            bucket_pos: &self.stored_pos,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::{NodeId, RobotId};

    /// A bucket set down resets the horizons of the robots within the
    /// radius of it, and only theirs.
    #[test]
    fn a_set_down_resets_nearby_horizons() {
        let pos = [
            DVec2::new(20.0, 20.0),
            DVec2::new(30.0, 20.0),
            DVec2::new(80.0, 20.0),
        ];
        let mut robots: Vec<Robot> = (0..3)
            .map(|i| Robot::new(RobotId(i as u32), pos[i], NodeId(0)))
            .collect();
        for r in &mut robots {
            r.clear_until = 100;
        }
        let mut sp = Spatial::new(200.0, 300.0, 20.0, pos.to_vec());
        sp.rebuild(&pos, &[]);
        sp.set_downs.push(DVec2::new(24.0, 20.0));
        sp.reset_horizons(&mut robots, 10.0);
        let left: Vec<u64> = robots.iter().map(|r| r.clear_until).collect();
        assert_eq!(left, [0, 0, 100]);
        assert!(sp.set_downs.is_empty());
    }
}
