//! The arena's invariants, checked after every step when enabled (always
//! in debug builds).

use super::Arena;

impl Arena {
    /// The invariants: robots inside the table, apart from each other and
    /// from the statics, finite state, and items conserved (taken =
    /// delivered + carried).
    pub fn check(&self) -> Result<(), String> {
        let f = &self.params;
        let r = f.robot_radius;
        let eps = 1e-6;
        for (i, b) in self.bots.iter().enumerate() {
            if !(b.pos.is_finite() && b.theta.is_finite() && b.speed.is_finite()) {
                return Err(format!("robot {i} has a non-finite state {b:?}"));
            }
            if b.pos.x < r - eps
                || b.pos.y < r - eps
                || b.pos.x > f.width - r + eps
                || b.pos.y > f.height - r + eps
            {
                return Err(format!("robot {i} at {:?} is off the table", b.pos));
            }
            if self.statics.distance(b.pos) < r - eps {
                return Err(format!(
                    "robot {i} at {:?} overlaps a wall or station",
                    b.pos
                ));
            }
            for (j, c) in self.bots.iter().enumerate().skip(i + 1) {
                if b.pos.distance(c.pos) < 2.0 * r - eps {
                    return Err(format!(
                        "robots {i} and {j} overlap at {:?} and {:?}",
                        b.pos, c.pos
                    ));
                }
            }
            if self.cur_pos[i] != b.pos {
                return Err(format!("robot {i}'s position copy is stale"));
            }
        }
        let carried = self.bots.iter().filter(|b| b.carrying()).count() as u64;
        if self.items_taken != self.items_delivered + carried {
            return Err(format!(
                "items not conserved: {} taken, {} delivered, {carried} carried",
                self.items_taken, self.items_delivered
            ));
        }
        Ok(())
    }
}
