//! Phase 4 of the arena's step: a wandering robot touching a station takes
//! an item; a robot carrying one inside the home area delivers it.

use super::State;
use super::{Arena, TOUCH, wrap};
use crate::arena::layout;
use crate::events::Event;
use crate::world::RobotId;
use rand::Rng;
use std::f64::consts::FRAC_PI_3;

impl Arena {
    /// Phase 4 for robot `i`: taking and delivering items.
    pub(super) fn items(&mut self, i: usize, t: f64) {
        let f = self.params;
        let pos = self.cur_pos[i];
        let b = &mut self.bots[i];
        match b.state {
            State::Wander => {
                if self
                    .statics
                    .touched_station(pos, f.robot_radius, TOUCH)
                    .is_some()
                {
                    b.state = State::GoHome;
                    self.items_taken += 1;
                    self.core.events.push(Event::ItemTaken {
                        robot: RobotId(i as u32),
                        t,
                    });
                }
            }
            State::GoHome => {
                if pos.distance(layout::home()) <= f.home_radius {
                    b.state = State::Wander;
                    let away = (pos - layout::home()).to_angle();
                    b.wander_heading =
                        wrap(away + self.rng_behaviour[i].random_range(-FRAC_PI_3..FRAC_PI_3));
                    self.items_delivered += 1;
                    self.core.events.push(Event::ItemDelivered {
                        robot: RobotId(i as u32),
                        t,
                    });
                }
            }
        }
    }
}
