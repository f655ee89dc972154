//! Buckets: shelves holding letters, stored on a spot or carried by a robot.

use crate::world::ids::{NodeId, RobotId};
use crate::world::letters::LetterType;
use glam::DVec2;

/// One bucket.
#[derive(Debug, Clone)]
pub struct Bucket {
    /// Centre, u (follows its carrier).
    pub pos: DVec2,
    /// The storage spot it stands on, when stored.
    pub spot: Option<NodeId>,
    /// The robot carrying it.
    pub carrier: Option<RobotId>,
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
            spot: Some(spot),
            carrier: None,
            reserved_by: None,
            letters: Vec::new(),
            count: 0,
        }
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
