//! Phase 5 (move): moves in robot-id order against the positions already
//! updated; a refused move is a physical collision, which blocks the robot
//! for the collision penalty and cuts a running avoidance method short.

use super::decide::{Intent, close_cycle, rejoin_node};
use super::loads::NodeLoads;
use crate::events::Event;
use crate::learning::Learner;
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
    pub loads: &'a mut NodeLoads,
    pub learners: &'a mut [Learner],
    pub metrics: &'a mut Collector,
    pub events: &'a mut Vec<Event>,
}

impl Moves<'_> {
    /// Applies every robot's decided move (`Intent::step`) at time `t`: the
    /// walls and stored buckets were checked in the decide phase, the
    /// robots it could touch are checked here at their current positions.
    pub fn run(&mut self, intents: &[Intent], w: &WorldParams, t: f64) {
        let mut preempted = Vec::new();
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
                r.blocked_until = t + w.collision_penalty;
                r.stuck += 1;
                // Read before the preemption below puts it in program mode.
                let avoiding = r.avoiding();
                if avoiding {
                    preempted.push(i);
                }
                self.events.push(Event::Collision {
                    robot: RobotId(i as u32),
                    t,
                    avoiding,
                });
            }
        }
        for i in preempted {
            self.preempt(i, t);
        }
    }

    /// A physical collision while a method runs (the paper's "colliding
    /// again"): the method ends and so does the cycle, with A = the whole
    /// cycle and P = 0; a new action is chosen at the next conflict.
    pub fn preempt(&mut self, i: usize, t: f64) {
        let World {
            layout,
            robots,
            stored_at,
            ..
        } = &mut *self.world;
        let r = &mut robots[i];
        close_cycle(r, &mut self.learners[i], t, self.events);
        r.mode = Mode::Program;
        let n = rejoin_node(layout, stored_at, r);
        self.loads.set_next(r, None);
        self.loads.set_last(r, n);
    }
}
