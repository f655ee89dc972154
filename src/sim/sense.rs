//! Phase 2 (sense): the step-start snapshot of robot positions and the
//! stored buckets, each in a uniform grid, lent to decisions as a
//! [`Neighbourhood`].

use crate::avoidance::conflict::Neighbourhood;
use crate::motion::Grid;
use crate::world::Bucket;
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
}

impl Spatial {
    pub fn new(width: f64, length: f64, cell: f64, positions: Vec<DVec2>) -> Self {
        Spatial {
            robot_grid: Grid::new(width, length, cell),
            bucket_grid: Grid::new(width, length, cell),
            snapshot: positions,
            stored_pos: Vec::new(),
            buckets_dirty: true,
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
