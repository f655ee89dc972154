//! Phase 6 (allocate), in robot-id order: idle and parked robots get tasks
//! from the greedy allocator; a robot left without one stores its bucket or
//! parks.

use super::loads::NodeLoads;
use super::stations::set_service_stage;
use crate::allocation::Allocator;
use crate::world::{ParkStage, Robot, RobotId, ServiceStage, StoreStage, Task, World};

/// Gives robot `i` a task at time `t` when it is idle or parked and due.
/// Does [`robot`] try to assign robot `r` at time `t` (idle or parked, and
/// its retry time reached)? A cheap test, so that the allocate phase passes
/// over the others without a call.
#[inline]
pub(super) fn wants(r: &Robot, t: f64) -> bool {
    matches!(
        r.task,
        Task::Idle
            | Task::Park {
                stage: ParkStage::Parked,
                ..
            }
    ) && t >= r.retry_at
}

pub(super) fn robot(world: &mut World, alloc: &mut Allocator, loads: &NodeLoads, i: usize, t: f64) {
    let r = &world.robots[i];
    let parked_on = match &r.task {
        Task::Idle => None,
        Task::Park {
            spot,
            stage: ParkStage::Parked,
        } => Some(*spot),
        _ => return,
    };
    if t < r.retry_at {
        return;
    }
    let id = RobotId(i as u32);
    let task = alloc.assign(world, &loads.0, id);
    match task {
        Task::Idle if parked_on.is_some() => world.robots[i].retry_at = t + 1.0,
        Task::Idle => match world.robots[i].carrying {
            Some(bucket) => match alloc.store_spot(world, id) {
                Some((spot, bumped)) => {
                    world.robots[i].task = Task::Store {
                        bucket,
                        spot,
                        stage: StoreStage::ToSpot,
                    };
                    if let Some(p) = bumped {
                        let pr = &mut world.robots[p.idx()];
                        pr.task = Task::Idle;
                        pr.retry_at = t;
                    }
                }
                None => world.robots[i].retry_at = t + 1.0,
            },
            None => match alloc.park_spot(world, id) {
                Some(spot) => {
                    world.robots[i].task = Task::Park {
                        spot,
                        stage: ParkStage::ToSpot,
                    }
                }
                None => world.robots[i].retry_at = t + 1.0,
            },
        },
        mut task => {
            if let Some(spot) = parked_on {
                alloc.unpark(spot, id);
            }
            // A robot given another letter for the station at whose service
            // point it stands is served in place.
            let r = &world.robots[i];
            let in_place = task.station().filter(|s| {
                r.carrying.is_some()
                    && r.next.is_none()
                    && r.last == world.layout.stations[s.idx()].service
                    && world.stations[s.idx()].service_holder.is_none()
            });
            if let Some(s) = in_place {
                world.stations[s.idx()].service_holder = Some(id);
                set_service_stage(
                    &mut task,
                    ServiceStage::Serving {
                        served: 0,
                        item_until: None,
                    },
                );
            }
            world.robots[i].task = task;
        }
    }
}
