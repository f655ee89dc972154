//! The greedy central task allocator and the stock it manages:
//! open words, letter requests, bundles and the indexes that keep allocation
//! cheap.
//!
//! Indexes: letter type → available buckets holding it, letter type → open
//! (unclaimed) requests, the set of types with open requests, available
//! buckets with room for a bundle, and free storage spots. An allocation
//! looks only at types that are both requested and in stock, so its cost does
//! not grow with buckets × requests × bucket contents. All sets are ordered
//! (`BTreeSet`), and ties go to the first candidate in id order.

mod stock;

pub use stock::{Stock, ykey};

use crate::scenario::WorldParams;
use crate::world::{
    BucketId, Duty, NodeId, ReqState, RequestId, RobotId, ServiceStage, StationId, StationKind,
    Task, World,
};
use glam::DVec2;

/// Estimates of travel and waiting used to rank candidate tasks.
#[derive(Debug, Clone, Copy)]
pub struct Estimates {
    /// Speed cap, u/s: trips are estimated as straight-line distance / v_max.
    pub v_max: f64,
    /// Robot radius, u (the wait estimate adds 10 radii of driving).
    pub robot_radius: f64,
    pub letter: f64,
    pub bundle: f64,
    /// Robots a station takes at a time (0 = no limit, as in the original).
    pub station_robots: u32,
    /// Letters one delivery places (0 = all the bucket can serve there).
    pub letters_per_delivery: u32,
}

impl Estimates {
    pub fn new(w: &WorldParams) -> Self {
        Estimates {
            v_max: w.max_velocity,
            robot_radius: w.robot_radius,
            letter: w.letter_time,
            bundle: w.bundle_time,
            station_robots: w.station_robots,
            letters_per_delivery: w.letters_per_delivery,
        }
    }

    /// Straight-line travel time along the points, s.
    #[inline]
    fn travel(&self, pts: &[DVec2]) -> f64 {
        pts.windows(2).map(|w| w[0].distance(w[1])).sum::<f64>() / self.v_max
    }
}

/// The allocator: stock indexes plus the estimates.
#[derive(Debug, Clone)]
pub struct Allocator {
    pub stock: Stock,
    pub est: Estimates,
}

/// A ranked candidate: estimated time and the task it would be.
struct Candidate {
    cost: f64,
    bucket: BucketId,
    station: StationId,
    /// The request a delivery is for.
    request: Option<RequestId>,
}

/// What the allocator reads of the robots besides the world: for each
/// waypoint, the robots on it or heading to it.
pub type NodeLoad<'a> = &'a [u16];

impl Allocator {
    pub fn new(world: &World, w: &WorldParams) -> Self {
        Allocator {
            stock: Stock::new(world, w),
            est: Estimates::new(w),
        }
    }

    /// Expected wait at station `s` for robot `r`, as the original
    /// estimates it: (item time + 10 robot radii of driving) / v_max · n²,
    /// n counting the robots at or heading to the service point, the asker
    /// included. None when the station already has its limit of robots.
    fn wait(&self, world: &World, load: NodeLoad<'_>, s: StationId, r: RobotId) -> Option<f64> {
        let st = &world.stations[s.idx()];
        if self.est.station_robots > 0 && st.assigned >= self.est.station_robots {
            return None;
        }
        let per = if st.kind == StationKind::Word {
            self.est.letter
        } else {
            self.est.bundle
        };
        let service = world.layout.stations[s.idx()].service;
        let robot = &world.robots[r.idx()];
        let own = robot.last == service || robot.next == Some(service);
        let n = load[service.idx()] as f64 + if own { 0.0 } else { 1.0 };
        Some((per + 10.0 * self.est.robot_radius) / self.est.v_max * n * n)
    }

    /// Gives robot `r` its next task by the original's greedy rules,
    /// claims what it needs and returns it; `Task::Idle` when nothing fits
    /// (the caller then stores a carried bucket, or parks).
    ///
    /// Each robot has a duty, deliver or refill, that sticks:
    /// * deliver, carrying: deliver from the carried bucket, else store it;
    /// * deliver, empty: deliver from the best stored bucket holding a
    ///   requested letter; only if there is none, refill (duty → refill);
    /// * refill, carrying: if no letter station has a bundle, duty → deliver
    ///   (and the deliver rule applies); else refill if the bucket has room
    ///   for a bundle, else store it;
    /// * refill, empty: refill from the best bucket with room; if none,
    ///   deliver, and duty → deliver only if a delivery was found.
    pub fn assign(&mut self, world: &mut World, load: NodeLoad<'_>, r: RobotId) -> Task {
        let robot = &world.robots[r.idx()];
        let (pos, carried, duty) = (robot.pos, robot.carrying, robot.duty);
        let pick = match (duty, carried) {
            (Duty::Deliver, Some(_)) => self
                .best_deliver(world, load, r, pos, carried)
                .map(|c| (c, true)),
            (Duty::Deliver, None) => match self.best_deliver(world, load, r, pos, None) {
                Some(c) => Some((c, true)),
                // Refill only when no stored bucket, reserved or not, holds a
                // requested letter; while some robot is bringing such a
                // bucket, the others wait for the next delivery instead.
                None if self.stored_holds_requested(world) => None,
                None => self.best_refill(world, load, r, pos, None).map(|c| {
                    world.robots[r.idx()].duty = Duty::Refill;
                    (c, false)
                }),
            },
            (Duty::Refill, Some(_)) => {
                let any_bundle = world
                    .stations
                    .iter()
                    .any(|st| st.kind == StationKind::Letter && st.unclaimed_bundles() > 0);
                if any_bundle {
                    self.best_refill(world, load, r, pos, carried)
                        .map(|c| (c, false))
                } else {
                    world.robots[r.idx()].duty = Duty::Deliver;
                    self.best_deliver(world, load, r, pos, carried)
                        .map(|c| (c, true))
                }
            }
            (Duty::Refill, None) => match self.best_refill(world, load, r, pos, None) {
                Some(c) => Some((c, false)),
                None => self.best_deliver(world, load, r, pos, None).map(|c| {
                    world.robots[r.idx()].duty = Duty::Deliver;
                    (c, true)
                }),
            },
        };
        let Some((c, is_deliver)) = pick else {
            return Task::Idle;
        };
        if carried.is_none() {
            self.stock.reserve_bucket(world, c.bucket, r);
        }
        world.stations[c.station.idx()].assigned += 1;
        // A robot carrying the bucket drives to the station; otherwise to
        // the bucket, which is stored (available buckets are).
        let stage = match (carried, world.buckets[c.bucket.idx()].spot) {
            (None, Some(spot)) => ServiceStage::ToBucket { spot },
            _ => ServiceStage::ToStation,
        };
        if is_deliver {
            let first = c.request.expect("a delivery has a request");
            let limit = self.est.letters_per_delivery as usize;
            let requests = self
                .stock
                .claim_requests(world, c.bucket, c.station, r, first, limit);
            Task::Deliver {
                bucket: c.bucket,
                station: c.station,
                requests,
                stage,
            }
        } else {
            // A refill task carries one bundle.
            world.stations[c.station.idx()].bundles_claimed += 1;
            Task::Refill {
                bucket: c.bucket,
                station: c.station,
                bundles: 1,
                stage,
            }
        }
    }

    /// Does some stored bucket (reserved or not) hold a letter that an open,
    /// unclaimed request needs?
    fn stored_holds_requested(&self, world: &World) -> bool {
        self.stock.demand_types.iter().any(|&t| {
            !self.stock.avail_by_type[t as usize].is_empty()
                || world.robots.iter().any(|rb| {
                    rb.carrying.is_none()
                        && matches!(rb.task, Task::Deliver { bucket, .. } | Task::Refill { bucket, .. }
                            if world.buckets[bucket.idx()].letters.iter().any(|&(lt, c)| lt.0 == t && c > 0))
                })
        })
    }

    /// The cheapest delivery: from the carried bucket, or from any available
    /// bucket holding a requested letter.
    fn best_deliver(
        &self,
        world: &World,
        load: NodeLoad<'_>,
        r: RobotId,
        pos: DVec2,
        carried: Option<BucketId>,
    ) -> Option<Candidate> {
        // Search near the robot first (in y: a scaled layout is long), then
        // everywhere if nothing is near; the window covers the whole default
        // world, so there it changes nothing.
        self.deliver_within(world, load, r, pos, carried, Some(self.stock.window))
            .or_else(|| self.deliver_within(world, load, r, pos, carried, None))
    }

    /// The cheapest delivery among buckets and stations within `window` u in
    /// y of the robot (everything with `None`). Ties go to the lowest
    /// (letter type, bucket, request), whatever the iteration order.
    fn deliver_within(
        &self,
        world: &World,
        load: NodeLoad<'_>,
        r: RobotId,
        pos: DVec2,
        carried: Option<BucketId>,
        window: Option<f64>,
    ) -> Option<Candidate> {
        let mut best: Option<(Candidate, (u16, BucketId, RequestId))> = None;
        let mut consider =
            |cost: f64, bucket: BucketId, station: StationId, request: RequestId, t: u16| {
                let tie = (t, bucket, request);
                if best
                    .as_ref()
                    .is_none_or(|(b, bt)| cost < b.cost || (cost == b.cost && tie < *bt))
                {
                    best = Some((
                        Candidate {
                            cost,
                            bucket,
                            station,
                            request: Some(request),
                        },
                        tie,
                    ));
                }
            };
        let station_pos = |s: StationId| world.layout.stations[s.idx()].pos;
        let near = |y: f64| match window {
            Some(w) => (ykey(y - w), ykey(y + w)),
            None => (i64::MIN, i64::MAX),
        };
        if let Some(b) = carried {
            let (lo, hi) = near(pos.y);
            for &(t, _) in &world.buckets[b.idx()].letters {
                for &(_, q) in self.stock.open_by_type[t.0 as usize]
                    .range((lo, RequestId(0))..=(hi, RequestId(u32::MAX)))
                {
                    let s = world.requests[q.idx()].station;
                    if let Some(wait) = self.wait(world, load, s, r) {
                        let travel = self.est.travel(&[pos, station_pos(s)]);
                        consider(travel.max(wait), b, s, q, t.0);
                    }
                }
            }
            return best.map(|(c, _)| c);
        }
        let (lo, hi) = near(pos.y);
        for &t in &self.stock.demand_types {
            let buckets = &self.stock.avail_by_type[t as usize];
            for &(_, b) in buckets.range((lo, BucketId(0))..=(hi, BucketId(u32::MAX))) {
                let bpos = world.buckets[b.idx()].pos;
                let (qlo, qhi) = near(bpos.y);
                for &(_, q) in self.stock.open_by_type[t as usize]
                    .range((qlo, RequestId(0))..=(qhi, RequestId(u32::MAX)))
                {
                    let s = world.requests[q.idx()].station;
                    if let Some(wait) = self.wait(world, load, s, r) {
                        let travel = self.est.travel(&[pos, bpos, station_pos(s)]);
                        consider(travel.max(wait), b, s, q, t);
                    }
                }
            }
        }
        best.map(|(c, _)| c)
    }

    /// The cheapest refill: a letter station with unclaimed bundles and a
    /// bucket (the carried one, or an available one) with room for a bundle.
    fn best_refill(
        &self,
        world: &World,
        load: NodeLoad<'_>,
        r: RobotId,
        pos: DVec2,
        carried: Option<BucketId>,
    ) -> Option<Candidate> {
        let bundle = self.stock.bundle_size;
        let mut best: Option<Candidate> = None;
        for (i, st) in world.stations.iter().enumerate() {
            if st.kind != StationKind::Letter || st.unclaimed_bundles() == 0 {
                continue;
            }
            let s = StationId(i as u32);
            let spos = world.layout.stations[i].pos;
            let Some(wait) = self.wait(world, load, s, r) else {
                continue;
            };
            let mut consider = |cost: f64, bucket: BucketId| {
                if best.as_ref().is_none_or(|b| cost < b.cost) {
                    best = Some(Candidate {
                        cost,
                        bucket,
                        station: s,
                        request: None,
                    });
                }
            };
            match carried {
                Some(b) => {
                    if world.buckets[b.idx()].room(self.stock.capacity) >= bundle {
                        consider(self.est.travel(&[pos, spos]).max(wait), b);
                    }
                }
                None => {
                    for &b in &self.stock.avail_room {
                        let bpos = world.buckets[b.idx()].pos;
                        consider(self.est.travel(&[pos, bpos, spos]).max(wait), b);
                    }
                }
            }
        }
        best
    }

    /// A storage spot for robot `r` to put its bucket on: the nearest free
    /// spot, else the nearest spot a parked robot holds (that robot is
    /// returned so the caller can send it elsewhere).
    pub fn store_spot(&mut self, world: &World, r: RobotId) -> Option<(NodeId, Option<RobotId>)> {
        let pos = world.robots[r.idx()].pos;
        let nearest = |spots: &mut dyn Iterator<Item = NodeId>| {
            spots.min_by(|&a, &b| {
                let (da, db) = (
                    world.layout.pos[a.idx()].distance_squared(pos),
                    world.layout.pos[b.idx()].distance_squared(pos),
                );
                da.total_cmp(&db).then(a.cmp(&b))
            })
        };
        if let Some(n) = nearest(&mut self.stock.free_spots.iter().copied()) {
            self.stock.free_spots.remove(&n);
            return Some((n, None));
        }
        let n = nearest(&mut self.stock.parked.keys().copied())?;
        let parker = self.stock.parked.remove(&n);
        Some((n, parker))
    }

    /// A free storage spot for robot `r` to park on, reserved for it.
    pub fn park_spot(&mut self, world: &World, r: RobotId) -> Option<NodeId> {
        let pos = world.robots[r.idx()].pos;
        let n = self.stock.free_spots.iter().copied().min_by(|&a, &b| {
            let (da, db) = (
                world.layout.pos[a.idx()].distance_squared(pos),
                world.layout.pos[b.idx()].distance_squared(pos),
            );
            da.total_cmp(&db).then(a.cmp(&b))
        })?;
        self.stock.free_spots.remove(&n);
        self.stock.parked.insert(n, r);
        Some(n)
    }

    /// Robot `r` leaves its parking spot.
    pub fn unpark(&mut self, spot: NodeId, r: RobotId) {
        if self.stock.parked.get(&spot) == Some(&r) {
            self.stock.parked.remove(&spot);
            self.stock.free_spots.insert(spot);
        }
    }

    /// Is request `q` still claimed by `r`?
    pub fn claimed_by(world: &World, q: RequestId, r: RobotId) -> bool {
        world.requests[q.idx()].state == ReqState::Claimed(r)
    }
}
