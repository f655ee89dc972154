//! Phase 2 (sense): the step-start snapshot of robot positions in a uniform
//! grid, and the stored buckets by cell (kept up to date by the stations
//! phase), lent to decisions as a [`Neighbourhood`].

use crate::avoidance::conflict::Neighbourhood;
use crate::motion::{CellLists, Grid};
use crate::world::{Bucket, BucketId, Robot};
use glam::DVec2;

/// The spatial index of one step.
#[derive(Debug, Clone)]
pub(super) struct Spatial {
    pub robot_grid: Grid,
    /// Robot positions at the start of the step, by robot index.
    pub snapshot: Vec<DVec2>,
    /// The stored buckets, kept up to date as they are picked up and set
    /// down (in the stations phase).
    pub stored: StoredBuckets,
    /// Where buckets were set down since the last snapshot.
    pub set_downs: Vec<DVec2>,
}

/// The stored buckets by cell, changed one pickup or set-down at a time.
#[derive(Debug, Clone)]
pub(super) struct StoredBuckets {
    /// Stored buckets by id.
    pub index: CellLists,
    /// Positions by bucket id (meaningful for the stored ones).
    pub pos: Vec<DVec2>,
}

impl StoredBuckets {
    fn new(width: f64, length: f64, cell: f64, buckets: &[Bucket]) -> Self {
        let mut index = CellLists::new(width, length, cell);
        for (b, bucket) in buckets.iter().enumerate() {
            if bucket.is_stored() {
                index.insert(b as u32, bucket.pos);
            }
        }
        StoredBuckets {
            index,
            pos: buckets.iter().map(|b| b.pos).collect(),
        }
    }

    /// Bucket `b` was picked up.
    pub fn pick_up(&mut self, b: BucketId) {
        let found = self.index.remove(b.0, self.pos[b.idx()]);
        debug_assert!(found, "bucket {} picked up but not stored", b.0);
    }

    /// Bucket `b` was set down at `p`.
    pub fn set_down(&mut self, b: BucketId, p: DVec2) {
        self.pos[b.idx()] = p;
        self.index.insert(b.0, p);
    }

    /// Agrees with the buckets: exactly the stored ones, each where it is.
    pub fn check(&self, buckets: &[Bucket]) -> Result<(), crate::engine::Broken> {
        let mut stored = 0;
        for (b, bucket) in buckets.iter().enumerate() {
            if bucket.is_stored() {
                stored += 1;
                if self.pos[b] != bucket.pos || !self.index.contains(b as u32, bucket.pos) {
                    return Err(crate::engine::Broken::NotIndexed {
                        bucket: b,
                        pos: bucket.pos,
                    });
                }
            }
        }
        if stored != self.index.len() {
            return Err(crate::engine::Broken::IndexCount {
                indexed: self.index.len(),
                stored,
            });
        }
        Ok(())
    }
}

impl Spatial {
    pub fn new(
        width: f64,
        length: f64,
        cell: f64,
        positions: Vec<DVec2>,
        buckets: &[Bucket],
    ) -> Self {
        Spatial {
            robot_grid: Grid::new(width, length, cell),
            snapshot: positions,
            stored: StoredBuckets::new(width, length, cell, buckets),
            set_downs: Vec::new(),
        }
    }

    /// Takes the snapshot of robot positions `cur`, and builds the robot
    /// grid of them unless `grid` is false (it was built already).
    pub fn rebuild(&mut self, cur: &[DVec2], grid: bool) {
        self.snapshot.copy_from_slice(cur);
        if grid {
            self.build_grid(cur);
        }
    }

    /// Builds the robot grid of positions `cur` (those the next
    /// [`Self::rebuild`] takes, which then need not build it).
    pub fn build_grid(&mut self, cur: &[DVec2]) {
        self.robot_grid.rebuild(cur.iter().copied());
    }

    /// After [`Self::rebuild`]: the robots within `radius` of a bucket set
    /// down since the last snapshot lose what their last conflict scan saw
    /// of stored buckets (`Robot::seen`), which did not know of it. (The
    /// robot that set it down stood within the arrival tolerance of it, so
    /// the other robots' records nearly always kept clear of it anyway;
    /// this covers the rest.)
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
                    robots[j as usize].seen.bucket = 0.0;
                }
            });
        }
    }

    /// The view decisions read.
    pub fn view(&self) -> Neighbourhood<'_> {
        Neighbourhood {
            robots: &self.robot_grid,
            robot_pos: &self.snapshot,
            buckets: &self.stored.index,
            bucket_pos: &self.stored.pos,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::{NodeId, RobotId};

    /// A bucket set down clears the bucket records of the robots within the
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
            r.seen.bucket = 100.0;
        }
        let mut sp = Spatial::new(200.0, 300.0, 20.0, pos.to_vec(), &[]);
        sp.rebuild(&pos, true);
        sp.set_downs.push(DVec2::new(24.0, 20.0));
        sp.reset_horizons(&mut robots, 10.0);
        let left: Vec<f64> = robots.iter().map(|r| r.seen.bucket).collect();
        assert_eq!(left, [0.0, 0.0, 100.0]);
        assert!(sp.set_downs.is_empty());
    }
}
