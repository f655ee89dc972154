//! The timed parts of tasks, in robot-id order: picking up and setting down
//! buckets, and service at stations, one letter or bundle at a time.

use super::sense::StoredBuckets;
use crate::allocation::Stock;
use crate::events::Event;
use crate::world::{Robot, RobotId, ServiceStage, StationId, StoreStage, Task, TaskKind, World};
use glam::DVec2;
use rand_chacha::ChaCha8Rng;

/// Item times of service, s.
#[derive(Debug, Clone, Copy)]
pub(super) struct ServiceTimes {
    /// Time to place one letter at a word station, s.
    pub letter: f64,
    /// Time to load one bundle at a letter station, s.
    pub bundle: f64,
}

/// What the timers of one robot change besides the world and the stock.
pub(super) struct Timers<'a> {
    pub world: &'a mut World,
    pub stock: &'a mut Stock,
    pub rng_words: &'a mut ChaCha8Rng,
    pub events: &'a mut Vec<Event>,
    /// The stored buckets' index, told of pickups and set-downs.
    pub stored: &'a mut StoredBuckets,
    /// Where buckets were set down.
    pub set_downs: &'a mut Vec<DVec2>,
    pub times: ServiceTimes,
}

/// Has robot `r` something for [`Timers::run`] to do at time `t` (a pickup
/// or set-down ending, or service)? A cheap test, so that the stations
/// phase passes over the others without a call.
#[inline]
pub(super) fn due(r: &Robot, t: f64) -> bool {
    match r.task {
        Task::Deliver {
            stage: ServiceStage::PickingUp { until, .. },
            ..
        }
        | Task::Refill {
            stage: ServiceStage::PickingUp { until, .. },
            ..
        }
        | Task::Store {
            stage: StoreStage::SettingDown { until },
            ..
        } => t >= until,
        Task::Deliver {
            stage: ServiceStage::Serving { .. },
            ..
        }
        | Task::Refill {
            stage: ServiceStage::Serving { .. },
            ..
        } => true,
        _ => false,
    }
}

impl Timers<'_> {
    /// Pickup and set-down ending, and service, for robot `i` at time `t`.
    pub fn run(&mut self, i: usize, t: f64) {
        let id = RobotId(i as u32);
        let robot = &self.world.robots[i];
        match robot.task {
            Task::Deliver {
                bucket,
                stage: ServiceStage::PickingUp { spot, until },
                ..
            }
            | Task::Refill {
                bucket,
                stage: ServiceStage::PickingUp { spot, until },
                ..
            } if t >= until => {
                self.stock.on_pickup(self.world, bucket, spot, id);
                self.stored.pick_up(bucket);
                let r = &mut self.world.robots[i];
                r.carrying = Some(bucket);
                set_service_stage(&mut r.task, ServiceStage::ToStation);
                self.events.push(Event::BucketPickedUp {
                    robot: id,
                    bucket,
                    t,
                });
            }
            Task::Store {
                bucket,
                spot,
                stage: StoreStage::SettingDown { until },
            } if t >= until => {
                self.stock.on_setdown(self.world, bucket, spot);
                let p = self.world.buckets[bucket.idx()].pos;
                self.stored.set_down(bucket, p);
                self.set_downs.push(p);
                self.world.robots[i].carrying = None;
                self.events.push(Event::BucketSetDown {
                    robot: id,
                    bucket,
                    t,
                });
                self.task_done(i, TaskKind::Store, t);
            }
            Task::Deliver {
                stage: ServiceStage::Serving { .. },
                ..
            }
            | Task::Refill {
                stage: ServiceStage::Serving { .. },
                ..
            } => self.serve(i, t),
            _ => {}
        }
    }

    /// Service at a station, one letter or bundle at a time.
    fn serve(&mut self, i: usize, t: f64) {
        let id = RobotId(i as u32);
        let (kind, bucket, station, items, item_time, mut served, item_until) =
            match &self.world.robots[i].task {
                Task::Deliver {
                    bucket,
                    station,
                    requests,
                    stage: ServiceStage::Serving { served, item_until },
                } => (
                    TaskKind::Deliver,
                    *bucket,
                    *station,
                    requests.len() as u32,
                    self.times.letter,
                    *served,
                    *item_until,
                ),
                Task::Refill {
                    bucket,
                    station,
                    bundles,
                    stage: ServiceStage::Serving { served, item_until },
                } => (
                    TaskKind::Refill,
                    *bucket,
                    *station,
                    *bundles,
                    self.times.bundle,
                    *served,
                    *item_until,
                ),
                _ => return,
            };
        if let Some(end) = item_until {
            if t < end {
                return;
            }
            // The current item is done.
            match &self.world.robots[i].task {
                Task::Deliver { requests, .. } => {
                    let q = requests[served as usize];
                    let placed = self
                        .stock
                        .place_letter(self.world, q, bucket, t, self.rng_words);
                    self.events.push(Event::LetterPlaced {
                        robot: id,
                        station,
                        t,
                    });
                    if placed.word_completed {
                        self.events.push(Event::WordCompleted { station, t });
                    }
                }
                _ => self.stock.load_bundle(self.world, station, bucket),
            }
            served += 1;
        }
        let s = station.idx();
        let start = t.max(self.world.stations[s].busy_until);
        if served < items {
            let item_until = (start <= t).then_some(t + item_time);
            let r = &mut self.world.robots[i];
            set_service_stage(&mut r.task, ServiceStage::Serving { served, item_until });
            return;
        }
        release(self.world, station);
        self.task_done(i, kind, t);
    }

    fn task_done(&mut self, i: usize, kind: TaskKind, t: f64) {
        let r = &mut self.world.robots[i];
        r.task = Task::Idle;
        r.retry_at = t;
        self.events.push(Event::TaskDone {
            robot: r.id,
            kind,
            t,
        });
    }
}

/// The robot leaves the station's service point and its task there ends.
fn release(world: &mut World, station: StationId) {
    let st = &mut world.stations[station.idx()];
    st.service_holder = None;
    st.assigned -= 1;
}

/// Sets the stage of a deliver or refill task.
pub(super) fn set_service_stage(task: &mut Task, to: ServiceStage) {
    if let Task::Deliver { stage, .. } | Task::Refill { stage, .. } = task {
        *stage = to;
    }
}
