//! The greedy central task allocator and the stock it manages:
//! open words, letter requests, bundles and the indexes that keep allocation
//! cheap.
//!
//! Indexes: letter type → available buckets holding it, letter type → open
//! (unclaimed) requests, the set of types with open requests, available
//! buckets with room for a bundle, free storage spots, letter stations with
//! bundles. An allocation looks only at types that are both requested and in
//! stock, so its cost does not grow with buckets × requests × bucket
//! contents; and the buckets, requests, spots and stations are filed by
//! layout tile (`tiles`). A search looks at the tiles near the robot first
//! and widens only when nothing there fits (at scale 1 the first window is
//! the whole world), and skips candidates whose straight-line travel alone
//! is dearer than the best so far; its cost does not grow with the
//! warehouse. Free and parked spots are found by an exact nearest search
//! over rings of tiles. All sets are ordered (`BTreeSet`), and ties go to the
//! first candidate in id order.

mod stock;
pub mod tiles;

pub use stock::{Stock, tile_key};
pub use tiles::TileSet;

use crate::world::WorldParams;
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

/// The cheapest candidate so far; ties go to the least key.
struct Best<K> {
    cand: Option<(Candidate, K)>,
}

impl<K: Ord> Best<K> {
    fn new() -> Self {
        Best { cand: None }
    }

    /// The cost to beat (infinite before the first candidate).
    fn bound(&self) -> f64 {
        self.cand.as_ref().map_or(f64::INFINITY, |(c, _)| c.cost)
    }

    /// Can a candidate whose travel is at least `dist` u beat the best?
    fn reachable(&self, dist: f64, v_max: f64) -> bool {
        (dist - tiles::BOUND_SLACK) / v_max <= self.bound()
    }

    fn offer(&mut self, c: Candidate, key: K) {
        if self
            .cand
            .as_ref()
            .is_none_or(|(b, bk)| c.cost < b.cost || (c.cost == b.cost && key < *bk))
        {
            self.cand = Some((c, key));
        }
    }

    fn take(self) -> Option<Candidate> {
        self.cand.map(|(c, _)| c)
    }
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
                None if self.stored_holds_requested() => None,
                None => self.best_refill(world, load, r, pos, None).map(|c| {
                    world.robots[r.idx()].duty = Duty::Refill;
                    (c, false)
                }),
            },
            (Duty::Refill, Some(_)) => {
                if !self.stock.bundle_stations.is_empty() {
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
            self.stock.note_bundles(world, c.station);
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
    fn stored_holds_requested(&self) -> bool {
        self.stock.demand_types.iter().any(|&t| {
            !self.stock.avail_by_type[t as usize].is_empty()
                || self.stock.reserved_holding[t as usize] > 0
        })
    }

    /// The cheapest delivery: from the carried bucket, or from any available
    /// bucket holding a requested letter. Ties go to the lowest (letter
    /// type, bucket, request).
    ///
    /// The search is local: buckets within `k` tiles of the robot and
    /// requests within `k` tiles of the bucket (of the robot, for a carried
    /// bucket), with `k` = 1, then 2, 4, … while nothing is found and the
    /// window is not yet the whole layout (which is searched whole). At
    /// scale 1 the first window is the whole layout, so this is the
    /// original's scan of everything.
    fn best_deliver(
        &self,
        world: &World,
        load: NodeLoad<'_>,
        r: RobotId,
        pos: DVec2,
        carried: Option<BucketId>,
    ) -> Option<Candidate> {
        let layout = &world.layout;
        let v = self.est.v_max;
        let home = layout.tile_xy(pos);
        let (mut near_robot, mut reach) = (Vec::new(), Vec::new());
        // Open requests of one type in reach: (request, station, its position, its tile).
        let mut requests: Vec<(RequestId, StationId, DVec2, (usize, usize))> = Vec::new();
        let mut k = 1;
        loop {
            let mut best: Best<(u16, BucketId, RequestId)> = Best::new();
            let covers_all = tiles::window(layout, home, k, &mut near_robot);
            if let Some(b) = carried {
                for &(t, _) in &world.buckets[b.idx()].letters {
                    for q in tiles::in_ranges(&self.stock.open_by_type[t.0 as usize], &near_robot) {
                        let s = world.requests[q.idx()].station;
                        let spos = layout.stations[s.idx()].pos;
                        if !best.reachable(pos.distance(spos), v) {
                            continue;
                        }
                        if let Some(wait) = self.wait(world, load, s, r) {
                            let travel = self.est.travel(&[pos, spos]);
                            let c = Candidate {
                                cost: travel.max(wait),
                                bucket: b,
                                station: s,
                                request: Some(q),
                            };
                            best.offer(c, (t.0, b, q));
                        }
                    }
                }
            } else {
                // Requests within k of a bucket within k of the robot.
                tiles::window(layout, home, 2 * k, &mut reach);
                for &t in &self.stock.demand_types {
                    let mut buckets =
                        tiles::in_ranges(&self.stock.avail_by_type[t as usize], &near_robot)
                            .peekable();
                    if buckets.peek().is_none() {
                        continue;
                    }
                    requests.clear();
                    requests.extend(
                        tiles::in_ranges(&self.stock.open_by_type[t as usize], &reach).map(|q| {
                            let s = world.requests[q.idx()].station;
                            let site = &layout.stations[s.idx()];
                            (q, s, site.pos, layout.tile_xy(site.pos))
                        }),
                    );
                    if requests.is_empty() {
                        continue;
                    }
                    for b in buckets {
                        let bpos = world.buckets[b.idx()].pos;
                        let to_bucket = pos.distance(bpos);
                        if !best.reachable(to_bucket, v) {
                            continue;
                        }
                        let at = layout.tile_xy(bpos);
                        for &(q, s, spos, st) in &requests {
                            if (!covers_all && tiles::tile_distance(at, st) > k)
                                || !best.reachable(to_bucket + bpos.distance(spos), v)
                            {
                                continue;
                            }
                            if let Some(wait) = self.wait(world, load, s, r) {
                                let travel = self.est.travel(&[pos, bpos, spos]);
                                let c = Candidate {
                                    cost: travel.max(wait),
                                    bucket: b,
                                    station: s,
                                    request: Some(q),
                                };
                                best.offer(c, (t, b, q));
                            }
                        }
                    }
                }
            }
            if best.cand.is_some() || covers_all {
                return best.take();
            }
            k *= 2;
        }
    }

    /// The cheapest refill: a letter station with unclaimed bundles and a
    /// bucket (the carried one, or an available one) with room for a bundle.
    /// Ties go to the lowest (station, bucket). Local as `best_deliver`:
    /// buckets within `k` tiles of the robot, stations within `k` of the
    /// bucket (of the robot, for a carried bucket), `k` = 1, 2, 4, ….
    fn best_refill(
        &self,
        world: &World,
        load: NodeLoad<'_>,
        r: RobotId,
        pos: DVec2,
        carried: Option<BucketId>,
    ) -> Option<Candidate> {
        let layout = &world.layout;
        let v = self.est.v_max;
        if self.stock.bundle_stations.is_empty() {
            return None;
        }
        if let Some(b) = carried
            && world.buckets[b.idx()].room(self.stock.capacity) < self.stock.bundle_size
        {
            return None;
        }
        // Letter stations of a tile have consecutive ids (after all word
        // stations), so a range of tiles is a range of station ids.
        let per = (layout.size.letter_stations / layout.size.tiles()) as u32;
        let first_letter = layout.size.word_stations as u32;
        let home = layout.tile_xy(pos);
        let (mut near_robot, mut reach) = (Vec::new(), Vec::new());
        let mut stations: Vec<(StationId, DVec2, (usize, usize), f64)> = Vec::new();
        let mut k = 1;
        loop {
            let mut best: Best<(StationId, BucketId)> = Best::new();
            let covers_all = tiles::window(layout, home, k, &mut near_robot);
            let station_window = if carried.is_some() { k } else { 2 * k };
            tiles::window(layout, home, station_window, &mut reach);
            stations.clear();
            for tiles in &reach {
                let ids = StationId(first_letter + *tiles.start() * per)
                    ..StationId(first_letter + (*tiles.end() + 1) * per);
                for &s in self.stock.bundle_stations.range(ids) {
                    if let Some(wait) = self.wait(world, load, s, r) {
                        let spos = layout.stations[s.idx()].pos;
                        stations.push((s, spos, layout.tile_xy(spos), wait));
                    }
                }
            }
            match carried {
                Some(b) => {
                    for &(s, spos, _, wait) in &stations {
                        let c = Candidate {
                            cost: self.est.travel(&[pos, spos]).max(wait),
                            bucket: b,
                            station: s,
                            request: None,
                        };
                        best.offer(c, (s, b));
                    }
                }
                None if !stations.is_empty() => {
                    for b in self.stock.avail_room.in_ranges(&near_robot) {
                        let bpos = world.buckets[b.idx()].pos;
                        let to_bucket = pos.distance(bpos);
                        if !best.reachable(to_bucket, v) {
                            continue;
                        }
                        let at = layout.tile_xy(bpos);
                        for &(s, spos, st, wait) in &stations {
                            if (!covers_all && tiles::tile_distance(at, st) > k)
                                || !best.reachable(to_bucket + bpos.distance(spos), v)
                            {
                                continue;
                            }
                            let c = Candidate {
                                cost: self.est.travel(&[pos, bpos, spos]).max(wait),
                                bucket: b,
                                station: s,
                                request: None,
                            };
                            best.offer(c, (s, b));
                        }
                    }
                }
                None => {}
            }
            if best.cand.is_some() || covers_all {
                return best.take();
            }
            k *= 2;
        }
    }

    /// A storage spot for robot `r` to put its bucket on: the nearest free
    /// spot, else the nearest spot a parked robot holds (that robot is
    /// returned so the caller can send it elsewhere). Ties: lower id.
    pub fn store_spot(&mut self, world: &World, r: RobotId) -> Option<(NodeId, Option<RobotId>)> {
        let pos = world.robots[r.idx()].pos;
        if let Some(n) = self.stock.free_spots.nearest(&world.layout, pos) {
            self.stock.free_spots.remove(&n);
            return Some((n, None));
        }
        let n = self.stock.parked_spots.nearest(&world.layout, pos)?;
        self.stock.parked_spots.remove(&n);
        let parker = self.stock.parked.remove(&n);
        Some((n, parker))
    }

    /// A free storage spot for robot `r` to park on, reserved for it: the
    /// nearest (ties: lower id).
    pub fn park_spot(&mut self, world: &World, r: RobotId) -> Option<NodeId> {
        let pos = world.robots[r.idx()].pos;
        let n = self.stock.free_spots.nearest(&world.layout, pos)?;
        self.stock.free_spots.remove(&n);
        self.stock.parked.insert(n, r);
        self.stock
            .parked_spots
            .insert(n, world.layout.tile_of(world.layout.pos[n.idx()]));
        Some(n)
    }

    /// Robot `r` leaves its parking spot.
    pub fn unpark(&mut self, spot: NodeId, r: RobotId) {
        if self.stock.parked.get(&spot) == Some(&r) {
            self.stock.parked.remove(&spot);
            let tile = self.stock.parked_spots.tile(&spot).expect("parked spot");
            self.stock.parked_spots.remove(&spot);
            self.stock.free_spots.insert(spot, tile);
        }
    }

    /// Is request `q` still claimed by `r`?
    pub fn claimed_by(world: &World, q: RequestId, r: RobotId) -> bool {
        world.requests[q.idx()].state == ReqState::Claimed(r)
    }
}
