//! The stock: open words and their letter requests, bundles at letter
//! stations, and the allocator's indexes over buckets and spots.

use super::tiles::TileSet;
use super::types::TypeRows;
use crate::world::WorldParams;
use crate::world::{
    BucketId, LetterType, NodeId, Place, ReqState, Request, RequestId, RobotId, StationId,
    StationKind, Word, World,
};
use rand::Rng;
use std::collections::{BTreeMap, BTreeSet, VecDeque};

/// What placing a letter did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Placed {
    /// The letter completed its word.
    pub word_completed: bool,
}

/// The index key of a position: its layout tile. Sets ordered by it
/// answer "what lies in these tiles" by range (see `tiles`).
pub fn tile_key(world: &World, p: glam::DVec2) -> u32 {
    world.layout.tile_of(p) as u32
}

/// Stock bookkeeping and indexes.
#[derive(Debug, Clone)]
pub struct Stock {
    /// Available (stored, unreserved) buckets, by tile.
    pub avail: TileSet<BucketId>,
    /// The letter types each bucket held when it last became available (so
    /// exact for available buckets: letters change only while carried).
    pub bucket_types: TypeRows,
    /// Per letter type, the available buckets holding it.
    pub avail_count: Vec<u32>,
    /// Available buckets with room for a bundle, by tile.
    pub avail_room: TileSet<BucketId>,
    /// Open, unclaimed requests of each station, by (letter type, id).
    pub open_at: Vec<BTreeSet<(u16, RequestId)>>,
    /// The letter types of each station's open, unclaimed requests.
    pub station_types: TypeRows,
    /// Open, unclaimed requests per letter type.
    pub open_count: Vec<u32>,
    /// Per letter type, the buckets reserved for a robot and not yet picked
    /// up that hold it.
    pub reserved_holding: Vec<u32>,
    /// Letter types with at least one open, unclaimed request, as a set
    /// and as a bit row (row 0).
    pub demand_types: BTreeSet<u16>,
    pub demand_row: TypeRows,
    /// Unplaced letters of each type that exist (buckets, stations, backlog).
    pub supply: Vec<i64>,
    /// Unplaced requests of each type.
    pub demand: Vec<i64>,
    /// Storage spots with no bucket that no robot has reserved, by tile.
    pub free_spots: TileSet<NodeId>,
    /// Storage spots held by parked robots, and by tile.
    pub parked: BTreeMap<NodeId, RobotId>,
    pub parked_spots: TileSet<NodeId>,
    /// Letter stations with unclaimed bundles.
    pub bundle_stations: BTreeSet<StationId>,
    /// Every letter station by (bundles held, id): the first one below
    /// capacity is the next to take a bundle from the backlog.
    pub station_fill: BTreeSet<(usize, StationId)>,
    /// Ordered bundles waiting for room at a letter station, oldest first.
    pub backlog: VecDeque<LetterType>,
    /// Spare letters per type: ordered for earlier words but not claimed by
    /// one. Ordering looks only at these, never at the stock in buckets.
    pub spare: Vec<i64>,
    /// Bundles ordered since the start.
    pub bundles_ordered: u64,
    pub capacity: u32,
    pub bundle_size: u32,
    pub station_capacity: u32,
    pub word_capacity: u32,
    pub letter_time: f64,
    pub word_time: f64,
}

impl Stock {
    /// Indexes the initial world (no words yet; see `open_initial_words`).
    pub fn new(world: &World, w: &WorldParams) -> Self {
        let n = world.alphabet.n_types();
        let n_stations = world.stations.len();
        let mut s = Stock {
            avail: TileSet::new(world.buckets.len()),
            bucket_types: TypeRows::new(world.buckets.len(), n),
            avail_count: vec![0; n],
            avail_room: TileSet::new(world.buckets.len()),
            open_at: vec![BTreeSet::new(); n_stations],
            station_types: TypeRows::new(n_stations, n),
            open_count: vec![0; n],
            reserved_holding: vec![0; n],
            demand_types: BTreeSet::new(),
            demand_row: TypeRows::new(1, n),
            supply: vec![0; n],
            demand: vec![0; n],
            free_spots: TileSet::new(world.layout.n_nodes()),
            parked: BTreeMap::new(),
            parked_spots: TileSet::new(world.layout.n_nodes()),
            bundle_stations: BTreeSet::new(),
            station_fill: world
                .stations
                .iter()
                .enumerate()
                .filter(|(_, st)| st.kind == StationKind::Letter)
                .map(|(i, st)| (st.bundles.len(), StationId(i as u32)))
                .collect(),
            backlog: VecDeque::new(),
            spare: vec![0; n],
            bundles_ordered: 0,
            capacity: w.bucket_capacity,
            bundle_size: w.bundle_size,
            station_capacity: w.letter_station_capacity,
            word_capacity: w.word_station_capacity,
            letter_time: w.letter_time,
            word_time: w.word_completion_time,
        };
        for (i, b) in world.buckets.iter().enumerate() {
            for &(t, c) in &b.letters {
                s.supply[t.0 as usize] += c as i64;
            }
            s.make_available(world, BucketId(i as u32));
        }
        for &n in &world.layout.storage {
            if world.stored_at[n.idx()].is_none() {
                s.free_spots
                    .insert(n, world.layout.tile_of(world.layout.pos[n.idx()]));
            }
        }
        s
    }

    /// Fills every word station with its capacity of open words.
    pub fn open_initial_words<R: Rng>(&mut self, world: &mut World, rng: &mut R) {
        for st in &mut world.stations {
            st.bundle_size = self.bundle_size;
        }
        for i in 0..world.stations.len() {
            if world.stations[i].kind == StationKind::Word {
                for slot in 0..self.word_capacity {
                    world.stations[i].words.push(Word {
                        letters: Vec::new(),
                        remaining: 0,
                    });
                    self.open_word(world, StationId(i as u32), slot, rng);
                }
            }
        }
    }

    /// Draws a new word into `slot` of station `s` and files its requests.
    ///
    /// Ordering is blind to the stock, as in the original: each letter uses
    /// a spare of its type if one exists, otherwise one bundle of the type is
    /// ordered (into the backlog) and its other letters become spares.
    /// Letters already in buckets are never counted, so the first words
    /// order many bundles that wait in the backlog, and the stock of letters
    /// that open words need runs down over a run.
    fn open_word<R: Rng>(&mut self, world: &mut World, s: StationId, slot: u32, rng: &mut R) {
        let letters = world.alphabet.draw_word(rng);
        let mut ids = Vec::with_capacity(letters.len());
        for t in letters {
            let q = RequestId(world.requests.len() as u32);
            world.requests.push(Request {
                station: s,
                word: slot,
                ty: t,
                state: ReqState::Open,
            });
            ids.push(q);
            let ti = t.0 as usize;
            self.demand[ti] += 1;
            if self.spare[ti] > 0 {
                self.spare[ti] -= 1;
            } else {
                self.order_bundle(world, t);
                self.spare[ti] += self.bundle_size as i64 - 1;
            }
            self.open_at[s.idx()].insert((t.0, q));
            self.station_types.insert(s.idx(), t.0);
            self.open_count[ti] += 1;
            self.demand_types.insert(t.0);
            self.demand_row.insert(0, t.0);
        }
        let word = &mut world.stations[s.idx()].words[slot as usize];
        word.remaining = ids.len() as u32;
        word.letters = ids;
    }

    /// Orders a bundle of `t` at the back of the backlog, then lets letter
    /// stations with room take bundles from its front.
    fn order_bundle(&mut self, world: &mut World, t: LetterType) {
        self.supply[t.0 as usize] += self.bundle_size as i64;
        self.bundles_ordered += 1;
        world.letters_created += self.bundle_size as u64;
        self.backlog.push_back(t);
        self.feed_stations(world);
    }

    /// Letter stations below their capacity take the oldest bundles of the
    /// backlog, the station with the fewest bundles first (ties: lowest id).
    fn feed_stations(&mut self, world: &mut World) {
        let cap = self.station_capacity as usize;
        while !self.backlog.is_empty() {
            let Some(&(held, s)) = self.station_fill.first() else {
                return;
            };
            if held >= cap {
                return;
            }
            self.station_fill.remove(&(held, s));
            let st = &mut world.stations[s.idx()];
            st.bundles
                .push_back(self.backlog.pop_front().expect("non-empty"));
            self.station_fill.insert((st.bundles.len(), s));
            self.note_bundles(world, s);
        }
    }

    /// Keeps `bundle_stations` up to date after letter station `s` changed.
    pub fn note_bundles(&mut self, world: &World, s: StationId) {
        if world.stations[s.idx()].unclaimed_bundles() > 0 {
            self.bundle_stations.insert(s);
        } else {
            self.bundle_stations.remove(&s);
        }
    }

    /// Is request `q` open and unclaimed in the index?
    pub fn is_open(&self, world: &World, q: RequestId) -> bool {
        let req = &world.requests[q.idx()];
        self.open_at[req.station.idx()].contains(&(req.ty.0, q))
    }

    /// Is bucket `b` listed as available, holding letter type `t`?
    pub fn is_available(&self, world: &World, t: LetterType, b: BucketId) -> bool {
        self.avail.contains(&b) && world.buckets[b.idx()].holds(t) > 0
    }

    /// The oldest open, unclaimed request of type `t` at station `s`.
    pub fn first_open(&self, s: StationId, t: u16) -> Option<RequestId> {
        self.open_at[s.idx()]
            .range((t, RequestId(0))..=(t, RequestId(u32::MAX)))
            .next()
            .map(|&(_, q)| q)
    }

    /// Puts bucket `b` (stored, unreserved) into the availability indexes.
    pub fn make_available(&mut self, world: &World, b: BucketId) {
        let bucket = &world.buckets[b.idx()];
        let key = tile_key(world, bucket.pos) as usize;
        self.avail.insert(b, key);
        self.bucket_types
            .set_row(b.idx(), bucket.letters.iter().map(|&(t, _)| t.0));
        for &(t, _) in &bucket.letters {
            self.avail_count[t.0 as usize] += 1;
        }
        if bucket.room(self.capacity) >= self.bundle_size {
            self.avail_room.insert(b, key);
        }
    }

    /// Reserves bucket `b` for robot `r`: it leaves the availability indexes.
    pub fn reserve_bucket(&mut self, world: &mut World, b: BucketId, r: RobotId) {
        let bucket = &mut world.buckets[b.idx()];
        bucket.reserved_by = Some(r);
        for &(t, _) in &bucket.letters {
            self.avail_count[t.0 as usize] -= 1;
            self.reserved_holding[t.0 as usize] += 1;
        }
        self.avail.remove(&b);
        self.avail_room.remove(&b);
    }

    /// Bucket `b` was picked up from `spot`: the spot is free again.
    pub fn on_pickup(&mut self, world: &mut World, b: BucketId, spot: NodeId, r: RobotId) {
        world.stored_at[spot.idx()] = None;
        let bucket = &mut world.buckets[b.idx()];
        bucket.place = Place::Carried(r);
        for &(t, _) in &bucket.letters {
            self.reserved_holding[t.0 as usize] -= 1;
        }
        let tile = world.layout.tile_of(world.layout.pos[spot.idx()]);
        self.free_spots.insert(spot, tile);
    }

    /// Bucket `b` was set down on `spot` (reserved for it) and is available again.
    pub fn on_setdown(&mut self, world: &mut World, b: BucketId, spot: NodeId) {
        world.stored_at[spot.idx()] = Some(b);
        let bucket = &mut world.buckets[b.idx()];
        bucket.place = Place::Stored(spot);
        bucket.reserved_by = None;
        bucket.pos = world.layout.pos[spot.idx()];
        self.make_available(world, b);
    }

    /// Claims for robot `r` request `first`, then further open requests at
    /// station `s` that bucket `b` can serve, in request order, up to `limit`
    /// in all (0 = no limit).
    pub fn claim_requests(
        &mut self,
        world: &mut World,
        b: BucketId,
        s: StationId,
        r: RobotId,
        first: RequestId,
        limit: usize,
    ) -> Vec<RequestId> {
        let mut left: Vec<(LetterType, u32)> = world.buckets[b.idx()].letters.clone();
        let mut claimed = Vec::new();
        let st = &world.stations[s.idx()];
        let others = st
            .words
            .iter()
            .flat_map(|w| w.letters.iter().copied())
            .filter(|&q| q != first);
        let candidates: Vec<RequestId> = std::iter::once(first).chain(others).collect();
        for q in candidates {
            if limit > 0 && claimed.len() >= limit {
                break;
            }
            let req = &mut world.requests[q.idx()];
            if req.state != ReqState::Open {
                continue;
            }
            if let Some(e) = left.iter_mut().find(|e| e.0 == req.ty && e.1 > 0) {
                e.1 -= 1;
                req.state = ReqState::Claimed(r);
                let t = req.ty.0;
                self.open_at[s.idx()].remove(&(t, q));
                if self.first_open(s, t).is_none() {
                    self.station_types.remove(s.idx(), t);
                }
                self.open_count[t as usize] -= 1;
                if self.open_count[t as usize] == 0 {
                    self.demand_types.remove(&t);
                    self.demand_row.remove(0, t);
                }
                claimed.push(q);
            }
        }
        claimed
    }

    /// Places the letter of request `q` from bucket `b`; opens a new word
    /// when it completes one (the station is then busy for the completion time).
    pub fn place_letter<R: Rng>(
        &mut self,
        world: &mut World,
        q: RequestId,
        b: BucketId,
        t: f64,
        rng: &mut R,
    ) -> Placed {
        let req = &mut world.requests[q.idx()];
        req.state = ReqState::Placed;
        let (ty, s, slot) = (req.ty, req.station, req.word);
        let took = world.buckets[b.idx()].take(ty);
        debug_assert!(took, "bucket {b:?} lacks a claimed letter");
        self.supply[ty.0 as usize] -= 1;
        self.demand[ty.0 as usize] -= 1;
        world.letters_placed += 1;
        let word = &mut world.stations[s.idx()].words[slot as usize];
        word.remaining -= 1;
        if word.remaining == 0 {
            let st = &mut world.stations[s.idx()];
            st.busy_until = st.busy_until.max(t + self.word_time);
            self.open_word(world, s, slot, rng);
            Placed {
                word_completed: true,
            }
        } else {
            Placed {
                word_completed: false,
            }
        }
    }

    /// Moves the front bundle of letter station `s` into bucket `b`, and
    /// refills the station from the backlog.
    pub fn load_bundle(&mut self, world: &mut World, s: StationId, b: BucketId) {
        let st = &mut world.stations[s.idx()];
        let held = st.bundles.len();
        let Some(t) = st.bundles.pop_front() else {
            return;
        };
        st.bundles_claimed = st.bundles_claimed.saturating_sub(1);
        self.station_fill.remove(&(held, s));
        self.station_fill.insert((held - 1, s));
        world.buckets[b.idx()].add(t, self.bundle_size);
        self.note_bundles(world, s);
        self.feed_stations(world);
    }
}
