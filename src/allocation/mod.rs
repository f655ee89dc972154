//! The greedy central task allocator (DESIGN.md §3) and the stock it manages:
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

use crate::planning::edge_time;
use crate::scenario::WorldParams;
use crate::world::{
    BucketId, NodeId, ReqState, RequestId, RobotId, StationId, StationKind, Task, World,
};
use glam::DVec2;

/// Estimates of travel and service used to rank candidate tasks.
#[derive(Debug, Clone, Copy)]
pub struct Estimates {
    /// Seconds per unit of Manhattan distance (robots stop at every waypoint).
    pub per_unit: f64,
    pub pickup: f64,
    pub letter: f64,
    pub bundle: f64,
    /// Robots a station takes at a time.
    pub station_robots: u32,
    /// Letters one delivery places (0 = all the bucket can serve there).
    pub letters_per_delivery: u32,
}

impl Estimates {
    pub fn new(w: &WorldParams, spacing: f64) -> Self {
        Estimates {
            per_unit: edge_time(spacing, w.max_velocity, w.max_acceleration) / spacing,
            pickup: w.pickup_time,
            letter: w.letter_time,
            bundle: w.bundle_time,
            station_robots: w.station_robots,
            letters_per_delivery: w.letters_per_delivery,
        }
    }

    #[inline]
    fn travel(&self, a: DVec2, b: DVec2) -> f64 {
        ((a.x - b.x).abs() + (a.y - b.y).abs()) * self.per_unit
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

impl Allocator {
    pub fn new(world: &World, w: &WorldParams) -> Self {
        Allocator {
            stock: Stock::new(world, w),
            est: Estimates::new(w, world.layout.spacing),
        }
    }

    /// Expected wait at a station: grows with the robots already sent
    /// there; None when the station already has its fill of robots.
    fn wait(&self, world: &World, s: StationId) -> Option<f64> {
        let st = &world.stations[s.idx()];
        if st.assigned >= self.est.station_robots {
            return None;
        }
        let per = if st.kind == StationKind::Word {
            self.est.letter
        } else {
            self.est.bundle
        };
        Some(st.assigned as f64 * per)
    }

    /// Gives robot `r` its best task, claims what it needs and returns it;
    /// `Task::Idle` when nothing fits (the caller then parks or stores).
    pub fn assign(&mut self, world: &mut World, r: RobotId) -> Task {
        let robot = &world.robots[r.idx()];
        let pos = robot.pos;
        let carried = robot.carrying;
        let deliver = self.best_deliver(world, pos, carried);
        let refill = self.best_refill(world, pos, carried);
        let pick = match (deliver, refill) {
            (Some(d), Some(f)) => Some(if f.cost < d.cost {
                (f, false)
            } else {
                (d, true)
            }),
            (Some(d), None) => Some((d, true)),
            (None, Some(f)) => Some((f, false)),
            (None, None) => None,
        };
        let Some((c, is_deliver)) = pick else {
            return Task::Idle;
        };
        if carried.is_none() {
            self.stock.reserve_bucket(world, c.bucket, r);
        }
        world.stations[c.station.idx()].assigned += 1;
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
            }
        } else {
            let st = &mut world.stations[c.station.idx()];
            let room = world.buckets[c.bucket.idx()].room(self.stock.capacity) / st.bundle_size;
            let bundles = room.min(st.unclaimed_bundles());
            st.bundles_claimed += bundles;
            Task::Refill {
                bucket: c.bucket,
                station: c.station,
                bundles,
            }
        }
    }

    /// The cheapest delivery: from the carried bucket, or from any available
    /// bucket holding a requested letter.
    fn best_deliver(
        &self,
        world: &World,
        pos: DVec2,
        carried: Option<BucketId>,
    ) -> Option<Candidate> {
        // Search near the robot first (in y: a scaled layout is long), then
        // everywhere if nothing is near; the window covers the whole default
        // world, so there it changes nothing.
        self.deliver_within(world, pos, carried, Some(self.stock.window))
            .or_else(|| self.deliver_within(world, pos, carried, None))
    }

    /// The cheapest delivery among buckets and stations within `window` u in
    /// y of the robot (everything with `None`). Ties go to the lowest
    /// (letter type, bucket, request), whatever the iteration order.
    fn deliver_within(
        &self,
        world: &World,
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
                    if let Some(wait) = self.wait(world, s) {
                        consider(self.est.travel(pos, station_pos(s)) + wait, b, s, q, t.0);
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
                let to_bucket = self.est.travel(pos, bpos) + self.est.pickup;
                let (qlo, qhi) = near(bpos.y);
                for &(_, q) in self.stock.open_by_type[t as usize]
                    .range((qlo, RequestId(0))..=(qhi, RequestId(u32::MAX)))
                {
                    let s = world.requests[q.idx()].station;
                    if let Some(wait) = self.wait(world, s) {
                        consider(
                            to_bucket + self.est.travel(bpos, station_pos(s)) + wait,
                            b,
                            s,
                            q,
                            t,
                        );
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
            let Some(wait) = self.wait(world, s) else {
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
                        consider(self.est.travel(pos, spos) + wait, b);
                    }
                }
                None => {
                    for &b in &self.stock.avail_room {
                        let bpos = world.buckets[b.idx()].pos;
                        let cost = self.est.travel(pos, bpos)
                            + self.est.pickup
                            + self.est.travel(bpos, spos)
                            + wait;
                        consider(cost, b);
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
