//! Phase 5 (move): moves in robot-id order against the positions already
//! updated; a refused move is a physical collision, which stops the robot,
//! zeroes its drive and blocks it for the collision penalty.

use super::decide::Intent;
use crate::events::Event;
use crate::metrics::Collector;
use crate::motion::hits_robot;
use crate::scenario::WorldParams;
use crate::world::{Mode, RobotId, World};
use glam::DVec2;

/// What the move phase changes.
pub(super) struct Moves<'a> {
    pub world: &'a mut World,
    /// Robot positions as moves are applied (mirrors `Robot::pos`).
    pub cur_pos: &'a mut [DVec2],
    pub metrics: &'a mut Collector,
    pub events: &'a mut Vec<Event>,
}

impl Moves<'_> {
    /// Applies every robot's prepared move (`Intent::step`) at time `t`:
    /// the walls and stored buckets were checked against the snapshot, the
    /// robots it could touch are checked here at their current positions.
    ///
    /// A refused move stops the robot: its velocity and its target velocity
    /// (the driver's or the running method's drive) drop to zero, and it is
    /// blocked for the collision penalty. A running method's timer runs on
    /// with its drive zeroed (`Active::frozen`: the original's rule), so
    /// the robot stands still until the method's phase is over. Returns the
    /// robots that collided while running a method, in id order (for the
    /// paper's rule, which the caller applies).
    pub fn run(&mut self, intents: &[Intent], w: &WorldParams, t: f64) -> Vec<usize> {
        let mut avoiding = Vec::new();
        for (i, it) in intents.iter().enumerate() {
            let Some((to, clear)) = it.step else {
                continue;
            };
            let allowed = clear && !hits_robot(to, &it.near, self.cur_pos, w.robot_radius);
            let r = &mut self.world.robots[i];
            if allowed {
                self.metrics.add_distance(i, r.pos.distance(to), t);
                r.pos = to;
                self.cur_pos[i] = to;
                r.stuck = 0;
                if let Some(b) = r.carrying {
                    self.world.buckets[b.idx()].pos = to;
                }
            } else {
                r.speed = 0.0;
                r.vel = DVec2::ZERO;
                r.target_vel = DVec2::ZERO;
                r.blocked_until = t + w.collision_penalty;
                r.stuck += 1;
                let in_method = r.avoiding();
                if let Mode::Avoidance(a) = &mut r.mode {
                    a.frozen = true;
                    avoiding.push(i);
                }
                self.events.push(Event::Collision {
                    robot: RobotId(i as u32),
                    t,
                    avoiding: in_method,
                });
            }
        }
        avoiding
    }
}
