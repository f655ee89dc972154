//! Buckets: shelves holding letters, stored on a spot or carried by a robot.

use crate::world::ids::{NodeId, RobotId};
use crate::world::letters::LetterType;
use glam::DVec2;

/// Where a bucket is. A pickup and a set-down each change it in one step
/// (`allocation::Stock::on_pickup` and `on_setdown`, at the end of the
/// robot's pickup or set-down time), so there is no state in between.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Place {
    /// Standing on this storage spot.
    Stored(NodeId),
    /// On this robot.
    Carried(RobotId),
}

impl Place {
    /// The storage spot, when stored.
    pub fn spot(self) -> Option<NodeId> {
        match self {
            Place::Stored(n) => Some(n),
            Place::Carried(_) => None,
        }
    }

    /// The robot carrying it, when carried.
    pub fn carrier(self) -> Option<RobotId> {
        match self {
            Place::Stored(_) => None,
            Place::Carried(r) => Some(r),
        }
    }
}

/// One bucket.
#[derive(Debug, Clone)]
pub struct Bucket {
    /// Centre, u (follows its carrier).
    pub pos: DVec2,
    /// Stored on a spot or carried by a robot.
    pub place: Place,
    /// The robot whose task uses it (it is then not available to others).
    pub reserved_by: Option<RobotId>,
    /// Letters held: (type, count), sorted by type, no zero counts.
    pub letters: Vec<(LetterType, u32)>,
    /// Total letters held.
    pub count: u32,
}

impl Bucket {
    /// An empty bucket stored at `spot`.
    pub fn stored(pos: DVec2, spot: NodeId) -> Self {
        Bucket {
            pos,
            place: Place::Stored(spot),
            reserved_by: None,
            letters: Vec::new(),
            count: 0,
        }
    }

    /// Is it stored on a spot (not carried)?
    pub fn is_stored(&self) -> bool {
        matches!(self.place, Place::Stored(_))
    }

    /// Adds `n` letters of type `t`.
    pub fn add(&mut self, t: LetterType, n: u32) {
        match self.letters.binary_search_by_key(&t, |&(k, _)| k) {
            Ok(i) => self.letters[i].1 += n,
            Err(i) => self.letters.insert(i, (t, n)),
        }
        self.count += n;
    }

    /// Removes one letter of type `t`; false if there is none.
    pub fn take(&mut self, t: LetterType) -> bool {
        match self.letters.binary_search_by_key(&t, |&(k, _)| k) {
            Ok(i) => {
                self.letters[i].1 -= 1;
                if self.letters[i].1 == 0 {
                    self.letters.remove(i);
                }
                self.count -= 1;
                true
            }
            Err(_) => false,
        }
    }

    /// How many letters of type `t` it holds.
    pub fn holds(&self, t: LetterType) -> u32 {
        self.letters
            .binary_search_by_key(&t, |&(k, _)| k)
            .map_or(0, |i| self.letters[i].1)
    }
}

impl Bucket {
    /// Free room for letters, given the bucket capacity.
    pub fn room(&self, capacity: u32) -> u32 {
        capacity.saturating_sub(self.count)
    }
}
