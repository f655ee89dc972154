//! The greedy central task allocator and the stock it manages:
//! open words, letter requests, bundles and the indexes that keep allocation
//! cheap.
//!
//! Indexes: available (stored, unreserved) buckets and those with room for
//! a bundle, free and parked storage spots, all filed by layout tile
//! (`tiles`); the letter types of each available bucket and of each
//! station's open requests as bit rows (`types`), and each station's open
//! requests by (type, id); per type, counts of open requests and of
//! available and reserved buckets holding it; letter stations with bundles.
//!
//! A delivery pairs a bucket with a station rather than with each request:
//! the requests of one type at one station differ only in id, so the pair
//! stands for the lowest type both sets share and that type's oldest
//! request. A search takes the buckets and stations in a window of tiles
//! around the robot (at scale 1 the first window is the whole world; it
//! widens only when nothing there fits), the buckets nearest the robot first
//! and the stations by the least cost a task there can have, and ends each
//! loop where no candidate left can match the best so far. Its cost depends
//! on what lies near the robot, not on the size of the warehouse or the
//! number of letter types. Free and parked spots are found by an exact
//! nearest search over rings of tiles. All sets are ordered, and ties go to
//! the least (type, bucket, request) or (station, bucket), whatever order
//! the candidates are seen in (`tests` checks both searches against brute
//! force).

mod stock;
pub mod tiles;
pub mod types;

pub use stock::{Stock, tile_key};
pub use tiles::TileSet;
pub use types::TypeRows;

use crate::world::WorldParams;
use crate::world::{
    BucketId, Duty, NodeId, ReqState, RequestId, RobotId, ServiceStage, StationId, StationKind,
    Task, World,
};
use glam::DVec2;
use std::cmp::Ordering;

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
    /// The searches' lists, kept between assignments so that a search
    /// does not grow them again.
    scratch: Scratch,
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

impl<K: Ord> Best<K> {
    /// Could a candidate of this cost whose key begins with `head` be
    /// taken? (Saves looking up the rest of a key that cannot win.)
    fn could_take<H: Ord>(&self, cost: f64, head: H) -> bool
    where
        K: KeyHead<H>,
    {
        self.cand
            .as_ref()
            .is_none_or(|(b, bk)| cost < b.cost || (cost == b.cost && head <= bk.head()))
    }
}

/// The leading part of a ranking key.
trait KeyHead<H> {
    fn head(&self) -> H;
}

impl KeyHead<(u16, BucketId)> for (u16, BucketId, RequestId) {
    fn head(&self) -> (u16, BucketId) {
        (self.0, self.1)
    }
}

fn cost_candidate(
    cost: f64,
    bucket: BucketId,
    station: StationId,
    request: Option<RequestId>,
) -> Candidate {
    Candidate {
        cost,
        bucket,
        station,
        request,
    }
}

/// A station a search may send the robot to.
#[derive(Debug, Clone, Copy)]
struct Site {
    /// The least cost any task there can have, s: its wait, or the
    /// straight line robot → station (less the rounding margin).
    bound: f64,
    s: StationId,
    pos: DVec2,
    tile: (usize, usize),
    /// Expected wait there, s.
    wait: f64,
}

impl Site {
    fn new(layout: &crate::world::Layout, from: DVec2, s: StationId, wait: f64, v: f64) -> Self {
        let pos = layout.stations[s.idx()].pos;
        Site {
            bound: ((from.distance(pos) - tiles::BOUND_SLACK) / v).max(wait),
            s,
            pos,
            tile: layout.tile_xy(pos),
            wait,
        }
    }
}

/// An available bucket a search may use.
#[derive(Debug, Clone, Copy)]
struct Near {
    /// Straight-line distance from the robot, u.
    dist: f64,
    b: BucketId,
    pos: DVec2,
    tile: (usize, usize),
}

impl Near {
    fn new(layout: &crate::world::Layout, from: DVec2, b: BucketId, pos: DVec2) -> Self {
        Near {
            dist: from.distance(pos),
            b,
            pos,
            tile: layout.tile_xy(pos),
        }
    }
}

/// A search's buckets, nearest the robot first, gathered tile by tile and
/// put in order only as far as the search reads them.
///
/// A search nearly always stops within the first few buckets, but a
/// window holds hundreds or thousands: gathering and sorting them all was
/// most of the allocator's time in big worlds. The window's tiles are
/// opened in order of their least distance from the robot
/// ([`tiles::tile_gap`]), and only while one of them could still hold a
/// bucket nearer than those read so far. The buckets come out in order of
/// distance (equal distances in any order: the searches' results do not
/// depend on it, as ties between candidates go by key).
struct Nearest<'s, F> {
    /// Gathered buckets; `pool[..sorted]` is in order, and none of the rest
    /// nor of the unopened tiles is nearer than its last.
    pool: &'s mut Vec<Near>,
    sorted: usize,
    /// The window's tiles by their least distance, ascending; those from
    /// `opened` on are still to be gathered.
    tiles: &'s [(f64, u32)],
    opened: usize,
    /// Gathers the buckets of a tile into the pool.
    gather: F,
}

impl<'s, F: FnMut(u32, &mut Vec<Near>)> Nearest<'s, F> {
    /// Fewest buckets put in order at a time.
    const FIRST: usize = 16;

    fn new(pool: &'s mut Vec<Near>, tiles: &'s [(f64, u32)], gather: F) -> Self {
        pool.clear();
        Nearest {
            pool,
            sorted: 0,
            tiles,
            opened: 0,
            gather,
        }
    }

    /// The `i`-th nearest bucket, if there are more than `i`.
    #[inline]
    fn get(&mut self, i: usize) -> Option<Near> {
        if i >= self.sorted {
            self.extend(i);
        }
        self.pool.get(i).copied()
    }

    /// Puts at least the buckets up to `i` in order (if there are that
    /// many), doubling the ordered part each time.
    #[cold]
    fn extend(&mut self, i: usize) {
        let want = (i + 1 - self.sorted).max(self.sorted).max(Self::FIRST);
        loop {
            let next_gap = self.tiles.get(self.opened).map_or(f64::INFINITY, |t| t.0);
            // The buckets no farther than any of an unopened tile can be go
            // to the front; the least of them are the next in order.
            let rest = &mut self.pool[self.sorted..];
            let mut sure = 0;
            for j in 0..rest.len() {
                if rest[j].dist <= next_gap {
                    rest.swap(sure, j);
                    sure += 1;
                }
            }
            if sure >= want || self.opened == self.tiles.len() {
                let take = want.min(sure);
                self.sorted += put_first(&mut rest[..sure], take, |a: &Near, b: &Near| {
                    a.dist.total_cmp(&b.dist).then(a.b.cmp(&b.b))
                });
                return;
            }
            (self.gather)(self.tiles[self.opened].1, self.pool);
            self.opened += 1;
        }
    }
}

/// Puts the least `take` of `items` (all of them, if fewer) first, in
/// order; returns how many that is.
fn put_first<T>(items: &mut [T], take: usize, order: impl Fn(&T, &T) -> Ordering) -> usize {
    let take = take.min(items.len());
    if take > 0 && take < items.len() {
        items.select_nth_unstable_by(take - 1, &order);
    }
    items[..take].sort_unstable_by(&order);
    take
}

/// A search's stations, by the least cost a task there can have (ties by
/// id), put in order only as far as the search reads them: it nearly
/// always stops within the first few of the hundreds in a window.
struct Sites<'s> {
    sites: &'s mut [Site],
    sorted: usize,
}

impl<'s> Sites<'s> {
    fn new(sites: &'s mut [Site]) -> Self {
        Sites { sites, sorted: 0 }
    }

    /// The `i`-th in order, if there are more than `i`.
    #[inline]
    fn get(&mut self, i: usize) -> Option<Site> {
        if i >= self.sorted && i < self.sites.len() {
            let want = (i + 1 - self.sorted).max(self.sorted).max(8);
            self.sorted += put_first(
                &mut self.sites[self.sorted..],
                want,
                |a: &Site, b: &Site| a.bound.total_cmp(&b.bound).then(a.s.cmp(&b.s)),
            );
        }
        self.sites.get(i).copied()
    }
}

/// The tiles of `ranges` by their least distance from `pos`, into `out`.
fn tiles_by_gap(
    layout: &crate::world::Layout,
    pos: DVec2,
    ranges: &[std::ops::RangeInclusive<u32>],
    out: &mut Vec<(f64, u32)>,
) {
    out.clear();
    for r in ranges {
        out.extend(r.clone().map(|t| (tiles::tile_gap(layout, pos, t), t)));
    }
    out.sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
}

/// Reused lists of one search.
#[derive(Debug, Clone, Default)]
struct Scratch {
    near_robot: Vec<std::ops::RangeInclusive<u32>>,
    reach: Vec<std::ops::RangeInclusive<u32>>,
    sites: Vec<Site>,
    near: Vec<Near>,
    /// The tiles the buckets are gathered from, by their least distance.
    tiles: Vec<(f64, u32)>,
}

/// The word stations of the given tile ranges: those of a tile have
/// consecutive ids, the tiles in order.
fn word_stations<'a>(
    layout: &'a crate::world::Layout,
    ranges: &'a [std::ops::RangeInclusive<u32>],
) -> impl Iterator<Item = StationId> + 'a {
    let per = (layout.size.word_stations / layout.size.tiles()) as u32;
    ranges
        .iter()
        .flat_map(move |t| *t.start() * per..(*t.end() + 1) * per)
        .map(StationId)
}

/// What the allocator reads of the robots besides the world: for each
/// waypoint, the robots on it or heading to it.
pub type NodeLoad<'a> = &'a [u16];

impl Allocator {
    pub fn new(world: &World, w: &WorldParams) -> Self {
        Allocator {
            stock: Stock::new(world, w),
            est: Estimates::new(w),
            scratch: Scratch::default(),
        }
    }

    /// Expected wait at station `s` for robot `r`, as the original
    /// estimates it: (item time + 10 robot radii of driving) / v_max · n²,
    /// n counting the robots at or heading to the service point; the asker
    /// counts only where it already stands or is heading (it is not added).
    /// None when the station already has its limit of robots.
    fn wait(&self, world: &World, load: NodeLoad<'_>, s: StationId) -> Option<f64> {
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
        let n = load[service.idx()] as f64;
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
        let mut scratch = std::mem::take(&mut self.scratch);
        let pick = match (duty, carried) {
            (Duty::Deliver, Some(_)) => self
                .best_deliver(world, load, pos, carried, &mut scratch)
                .map(|c| (c, true)),
            (Duty::Deliver, None) => {
                match self.best_deliver(world, load, pos, None, &mut scratch) {
                    Some(c) => Some((c, true)),
                    // Refill only when no stored bucket, reserved or not, holds a
                    // requested letter; while some robot is bringing such a
                    // bucket, the others wait for the next delivery instead.
                    None if self.stored_holds_requested() => None,
                    None => self
                        .best_refill(world, load, pos, None, &mut scratch)
                        .map(|c| {
                            world.robots[r.idx()].duty = Duty::Refill;
                            (c, false)
                        }),
                }
            }
            (Duty::Refill, Some(_)) => {
                if !self.stock.bundle_stations.is_empty() {
                    self.best_refill(world, load, pos, carried, &mut scratch)
                        .map(|c| (c, false))
                } else {
                    world.robots[r.idx()].duty = Duty::Deliver;
                    self.best_deliver(world, load, pos, carried, &mut scratch)
                        .map(|c| (c, true))
                }
            }
            (Duty::Refill, None) => match self.best_refill(world, load, pos, None, &mut scratch) {
                Some(c) => Some((c, false)),
                None => self
                    .best_deliver(world, load, pos, None, &mut scratch)
                    .map(|c| {
                        world.robots[r.idx()].duty = Duty::Deliver;
                        (c, true)
                    }),
            },
        };
        self.scratch = scratch;
        let Some((c, is_deliver)) = pick else {
            return Task::Idle;
        };
        if carried.is_none() {
            self.stock.reserve_bucket(world, c.bucket, r);
        }
        world.stations[c.station.idx()].assigned += 1;
        // A robot carrying the bucket drives to the station; otherwise to
        // the bucket, which is stored (available buckets are).
        let stage = match (carried, world.buckets[c.bucket.idx()].place.spot()) {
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
            self.stock.avail_count[t as usize] > 0 || self.stock.reserved_holding[t as usize] > 0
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
    ///
    /// The requests of one type at one station differ only in id, so a
    /// station offers its oldest request of the lowest type a bucket can
    /// serve there (`first_common` of their type sets); the pairs (bucket,
    /// station) are then ranked with the stations in order of their least
    /// possible cost and the buckets nearest the robot first, each loop
    /// ending where no candidate left can match the best.
    fn best_deliver(
        &self,
        world: &World,
        load: NodeLoad<'_>,
        pos: DVec2,
        carried: Option<BucketId>,
        scratch: &mut Scratch,
    ) -> Option<Candidate> {
        let layout = &world.layout;
        let home = layout.tile_xy(pos);
        let mut k = 1;
        loop {
            let covers_all = tiles::window(layout, home, k, &mut scratch.near_robot);
            let best = match carried {
                Some(b) => self.deliver_carried(world, load, pos, b, scratch),
                None => {
                    tiles::window(layout, home, 2 * k, &mut scratch.reach);
                    self.deliver_stored(world, load, pos, k, covers_all, scratch)
                }
            };
            if best.cand.is_some() || covers_all {
                return best.take();
            }
            k *= 2;
        }
    }

    /// A delivery from carried bucket `b` to a station in `scratch.near_robot`.
    fn deliver_carried(
        &self,
        world: &World,
        load: NodeLoad<'_>,
        pos: DVec2,
        b: BucketId,
        scratch: &mut Scratch,
    ) -> Best<(u16, BucketId, RequestId)> {
        let layout = &world.layout;
        let v = self.est.v_max;
        let mut held = TypeRows::new(1, self.stock.avail_count.len());
        held.set_row(0, world.buckets[b.idx()].letters.iter().map(|&(t, _)| t.0));
        let mut best = Best::new();
        for s in word_stations(layout, &scratch.near_robot) {
            let Some(t) = types::first_common(held.row(0), self.stock.station_types.row(s.idx()))
            else {
                continue;
            };
            let spos = layout.stations[s.idx()].pos;
            if !best.reachable(pos.distance(spos), v) {
                continue;
            }
            if let Some(wait) = self.wait(world, load, s) {
                let cost = self.est.travel(&[pos, spos]).max(wait);
                if best.could_take(cost, (t, b)) {
                    let q = self.stock.first_open(s, t).expect("a type of the station");
                    best.offer(cost_candidate(cost, b, s, Some(q)), (t, b, q));
                }
            }
        }
        best
    }

    /// A delivery from an available bucket within `k` tiles of the robot to
    /// a station within `k` tiles of the bucket (anything, if `covers_all`).
    #[allow(clippy::too_many_arguments)]
    fn deliver_stored(
        &self,
        world: &World,
        load: NodeLoad<'_>,
        pos: DVec2,
        k: usize,
        covers_all: bool,
        scratch: &mut Scratch,
    ) -> Best<(u16, BucketId, RequestId)> {
        let layout = &world.layout;
        let v = self.est.v_max;
        let stock = &self.stock;
        let mut best = Best::new();
        let demand = stock.demand_row.row(0);
        scratch.sites.clear();
        for s in word_stations(layout, &scratch.reach) {
            if stock.station_types.is_empty(s.idx()) {
                continue;
            }
            if let Some(wait) = self.wait(world, load, s) {
                scratch.sites.push(Site::new(layout, pos, s, wait, v));
            }
        }
        if scratch.sites.is_empty() {
            return best;
        }
        let mut sites = Sites::new(&mut scratch.sites);
        tiles_by_gap(layout, pos, &scratch.near_robot, &mut scratch.tiles);
        let mut near = Nearest::new(&mut scratch.near, &scratch.tiles, |t, pool| {
            for b in stock.avail.in_tile(t) {
                if types::meet(stock.bucket_types.row(b.idx()), demand) {
                    pool.push(Near::new(layout, pos, b, world.buckets[b.idx()].pos));
                }
            }
        });
        for j in 0.. {
            let Some(site) = sites.get(j) else { break };
            if site.bound > best.bound() {
                break;
            }
            let wanted = stock.station_types.row(site.s.idx());
            for i in 0.. {
                let Some(c) = near.get(i) else { break };
                if !best.reachable(c.dist, v) {
                    break;
                }
                if !covers_all && tiles::tile_distance(c.tile, site.tile) > k {
                    continue;
                }
                let Some(t) = types::first_common(stock.bucket_types.row(c.b.idx()), wanted) else {
                    continue;
                };
                if !best.reachable(c.dist + c.pos.distance(site.pos), v) {
                    continue;
                }
                let cost = self.est.travel(&[pos, c.pos, site.pos]).max(site.wait);
                if best.could_take(cost, (t, c.b)) {
                    let q = stock.first_open(site.s, t).expect("a type of the station");
                    best.offer(cost_candidate(cost, c.b, site.s, Some(q)), (t, c.b, q));
                }
            }
        }
        best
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
        pos: DVec2,
        carried: Option<BucketId>,
        scratch: &mut Scratch,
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
        let mut k = 1;
        loop {
            let mut best: Best<(StationId, BucketId)> = Best::new();
            let covers_all = tiles::window(layout, home, k, &mut scratch.near_robot);
            let station_window = if carried.is_some() { k } else { 2 * k };
            tiles::window(layout, home, station_window, &mut scratch.reach);
            scratch.sites.clear();
            for tiles in &scratch.reach {
                let ids = StationId(first_letter + *tiles.start() * per)
                    ..StationId(first_letter + (*tiles.end() + 1) * per);
                for &s in self.stock.bundle_stations.range(ids) {
                    if let Some(wait) = self.wait(world, load, s) {
                        scratch.sites.push(Site::new(layout, pos, s, wait, v));
                    }
                }
            }
            match carried {
                Some(b) => {
                    for site in &scratch.sites {
                        let cost = self.est.travel(&[pos, site.pos]).max(site.wait);
                        best.offer(cost_candidate(cost, b, site.s, None), (site.s, b));
                    }
                }
                None if !scratch.sites.is_empty() => {
                    let mut sites = Sites::new(&mut scratch.sites);
                    tiles_by_gap(layout, pos, &scratch.near_robot, &mut scratch.tiles);
                    let room = &self.stock.avail_room;
                    let mut near = Nearest::new(&mut scratch.near, &scratch.tiles, |t, pool| {
                        for b in room.in_tile(t) {
                            pool.push(Near::new(layout, pos, b, world.buckets[b.idx()].pos));
                        }
                    });
                    for j in 0.. {
                        let Some(site) = sites.get(j) else { break };
                        if site.bound > best.bound() {
                            break;
                        }
                        for i in 0.. {
                            let Some(c) = near.get(i) else { break };
                            if !best.reachable(c.dist, v) {
                                break;
                            }
                            if (!covers_all && tiles::tile_distance(c.tile, site.tile) > k)
                                || !best.reachable(c.dist + c.pos.distance(site.pos), v)
                            {
                                continue;
                            }
                            let cost = self.est.travel(&[pos, c.pos, site.pos]).max(site.wait);
                            best.offer(cost_candidate(cost, c.b, site.s, None), (site.s, c.b));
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

#[cfg(test)]
mod tests;
