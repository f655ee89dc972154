//! Phase 3 of the arena's step: moves in robot-id order against the
//! positions already updated. A move into a wall or a station stops at
//! contact; a move into another robot is refused (a bumper hit), which
//! stops the robot for the collision penalty and cuts a running method
//! short.

use super::Arena;
use crate::engine::close_cycle;
use crate::events::Event;
use crate::world::RobotId;

impl Arena {
    /// Phase 3 for robot `i`: the move, or a refused one. A move into a
    /// wall or station stops at contact (found by bisection, so that a
    /// robot seeking a station touches it); a move into another robot is
    /// refused: a bumper hit.
    pub(super) fn move_bot(&mut self, i: usize, t: f64) {
        let f = self.params;
        let dt = self.core.scenario.dt();
        let b = &self.bots[i];
        if b.speed <= 0.0 {
            return;
        }
        let r = f.robot_radius;
        let from = b.pos;
        let step = b.heading() * b.speed * dt;
        let mut to = from + step;
        let mut contact = false;
        if self.statics.distance(to) < r {
            contact = true;
            let (mut lo, mut hi) = (0.0, 1.0);
            for _ in 0..8 {
                let mid = 0.5 * (lo + hi);
                if self.statics.distance(from + step * mid) >= r {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            to = from + step * lo;
        }
        let mut hits_robot = false;
        let (cur, grid) = (&self.cur_pos, &self.grid);
        grid.for_each_near(to, 2.0 * r + 2.0 * f.max_velocity * dt, |j| {
            hits_robot |= j as usize != i && cur[j as usize].distance_squared(to) < 4.0 * r * r;
        });
        if hits_robot {
            let b = &mut self.bots[i];
            b.speed = 0.0;
            b.stuck += 1;
            b.blocked_until = t + f.collision_penalty;
            // Read before the preemption below ends the method.
            let avoiding = b.avoiding.is_some();
            self.core.events.push(Event::Collision {
                robot: RobotId(i as u32),
                t,
                avoiding,
            });
            if avoiding {
                self.preempt(i, t);
            }
            return;
        }
        let moved = from.distance(to);
        self.core.metrics.add_distance(i, moved, t);
        let b = &mut self.bots[i];
        b.pos = to;
        self.cur_pos[i] = to;
        if contact {
            b.speed = 0.0;
        }
        if moved > 1e-9 {
            b.stuck = 0;
        }
    }

    /// A bumper hit while a method runs: the method and its cycle end (A =
    /// the whole cycle, P = 0), as in the warehouse.
    fn preempt(&mut self, i: usize, t: f64) {
        let core = &mut self.core;
        let b = &mut self.bots[i];
        let learner = &mut core.agents.learners[i];
        close_cycle(
            &mut b.cycle,
            RobotId(i as u32),
            learner,
            t,
            &mut core.events,
        );
        b.avoiding = None;
        b.wander_heading = b.theta;
    }
}
