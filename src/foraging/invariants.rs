//! The arena's invariants, checked after every step when enabled (always
//! in debug builds).

use super::Arena;
use crate::engine::Broken;

impl Arena {
    /// The invariants: robots inside the table, apart from each other and
    /// from the statics, finite state, and items conserved (taken =
    /// delivered + carried).
    pub fn check(&self) -> Result<(), Broken> {
        let f = &self.params;
        let r = f.robot_radius;
        let eps = 1e-6;
        for (i, b) in self.bots.iter().enumerate() {
            if !(b.pos.is_finite() && b.theta.is_finite() && b.speed.is_finite()) {
                return Err(Broken::NonFinite {
                    robot: i,
                    state: format!("{b:?}"),
                });
            }
            if b.pos.x < r - eps
                || b.pos.y < r - eps
                || b.pos.x > f.width - r + eps
                || b.pos.y > f.height - r + eps
            {
                return Err(Broken::Outside {
                    robot: i,
                    pos: b.pos,
                });
            }
            if self.statics.distance(b.pos) < r - eps {
                return Err(Broken::OnStatic {
                    robot: i,
                    pos: b.pos,
                });
            }
            for (j, c) in self.bots.iter().enumerate().skip(i + 1) {
                if b.pos.distance(c.pos) < 2.0 * r - eps {
                    return Err(Broken::Overlap {
                        a: i,
                        b: j,
                        distance: b.pos.distance(c.pos),
                        radius: r,
                    });
                }
            }
            if self.cur_pos[i] != b.pos {
                return Err(Broken::StaleCopy {
                    robot: i,
                    pos: b.pos,
                    copy: self.cur_pos[i],
                });
            }
        }
        let carried = self.bots.iter().filter(|b| b.carrying()).count() as u64;
        if self.items_taken != self.items_delivered + carried {
            return Err(Broken::Items {
                taken: self.items_taken,
                delivered: self.items_delivered,
                carried,
            });
        }
        Ok(())
    }
}
