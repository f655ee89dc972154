//! The warehouse as plain data: layout, robots, buckets, stations, letters
//! and words. Mechanics live in `motion`, `planning`, `allocation`,
//! `avoidance` and `sim`; this module only builds the initial state.

pub mod bucket;
pub mod ids;
pub mod layout;
pub mod letters;
pub mod params;
pub mod robot;
pub mod station;

pub use bucket::{Bucket, Place};
pub use ids::{BucketId, NodeId, RequestId, RobotId, StationId};
pub use layout::{Layout, LayoutError, NodeKind, QueueRole, StationKind};
pub use letters::{Alphabet, LetterType};
pub use params::WorldParams;
pub use robot::{
    Active, Duty, Mode, ParkStage, Phase, Plan, Robot, Seen, ServiceStage, Stage, StoreStage, Task,
    TaskKind,
};
pub use station::{ReqState, Request, Station, Word};

use rand::Rng;
use rand::seq::SliceRandom;

/// The whole mutable state of the warehouse.
#[derive(Debug, Clone)]
pub struct World {
    pub layout: Layout,
    pub alphabet: Alphabet,
    pub robots: Vec<Robot>,
    pub buckets: Vec<Bucket>,
    /// Word stations first, then letter stations (as in the layout).
    pub stations: Vec<Station>,
    /// Every letter request ever made, indexed by `RequestId`.
    pub requests: Vec<Request>,
    /// Bucket stored on each storage node, indexed by `NodeId` (None elsewhere).
    pub stored_at: Vec<Option<BucketId>>,
    /// Letters placed into words so far (all time).
    pub letters_placed: u64,
    /// Letters created so far: initial stock plus ordered bundles.
    pub letters_created: u64,
}

/// Random, non-overlapping robot positions inside the map (rejection
/// sampling; after many failed draws a robot takes the free grid waypoint
/// the draw is nearest to, so crowded worlds still build).
fn start_positions<R: Rng>(layout: &Layout, w: &WorldParams, rng: &mut R) -> Vec<glam::DVec2> {
    let r = w.robot_radius;
    let (width, length) = (layout.size.width, layout.size.length);
    let cell = 2.0 * r;
    let gx = (width / cell).ceil() as usize + 1;
    let gy = (length / cell).ceil() as usize + 1;
    // Robots placed so far, by cell: the first in each cell, then a chain
    // through `next` (u32::MAX ends it); a flat grid stays small at any scale.
    let mut head: Vec<u32> = vec![u32::MAX; gx * gy];
    let mut next: Vec<u32> = Vec::with_capacity(w.robots as usize);
    let mut out: Vec<glam::DVec2> = Vec::with_capacity(w.robots as usize);
    let mut taken = vec![false; layout.n_nodes()];
    let cell_of = |p: glam::DVec2| ((p.x / cell) as usize, (p.y / cell) as usize);
    let free = |p: glam::DVec2, out: &[glam::DVec2], head: &[u32], next: &[u32]| {
        let (cx, cy) = cell_of(p);
        for y in cy.saturating_sub(1)..=(cy + 1).min(gy - 1) {
            for x in cx.saturating_sub(1)..=(cx + 1).min(gx - 1) {
                let mut j = head[y * gx + x];
                while j != u32::MAX {
                    if out[j as usize].distance_squared(p) < (2.0 * r) * (2.0 * r) {
                        return false;
                    }
                    j = next[j as usize];
                }
            }
        }
        true
    };
    for _ in 0..w.robots {
        let mut chosen = None;
        let mut last = glam::DVec2::ZERO;
        for _ in 0..64 {
            let p = glam::DVec2::new(
                rng.random_range(r..width - r),
                rng.random_range(r..length - r),
            );
            last = p;
            if free(p, &out, &head, &next) {
                chosen = Some(p);
                break;
            }
        }
        let p = chosen.unwrap_or_else(|| {
            // A crowded floor: the nearest grid waypoint no robot holds.
            let n = layout
                .start_nodes
                .iter()
                .copied()
                .filter(|n| !taken[n.idx()] && free(layout.pos[n.idx()], &out, &head, &next))
                .min_by(|a, b| {
                    layout.pos[a.idx()]
                        .distance_squared(last)
                        .total_cmp(&layout.pos[b.idx()].distance_squared(last))
                        .then(a.cmp(b))
                })
                .expect("check_fits guarantees a free waypoint per robot");
            layout.pos[n.idx()]
        });
        taken[layout.nearest_grid_node(p).idx()] = true;
        let (cx, cy) = cell_of(p);
        next.push(head[cy * gx + cx]);
        head[cy * gx + cx] = out.len() as u32;
        out.push(p);
    }
    out
}

impl World {
    /// Builds the layout, places buckets and robots and fills the initial
    /// stock. `layout_rng` places things; `stock_rng` draws letters. Fails
    /// only when the layout does ([`layout::check_fits`]).
    pub fn new<R: Rng>(
        w: &WorldParams,
        layout_rng: &mut R,
        stock_rng: &mut R,
    ) -> Result<World, LayoutError> {
        let layout = Layout::generate(w)?;
        let alphabet = Alphabet::new(w.colors);
        // Buckets on a random subset of storage spots, ids in spot order.
        let mut spots = layout.storage.clone();
        spots.shuffle(layout_rng);
        let mut chosen: Vec<NodeId> = spots[..layout.size.buckets].to_vec();
        chosen.sort_unstable();
        let mut stored_at = vec![None; layout.n_nodes()];
        let buckets: Vec<Bucket> = chosen
            .iter()
            .enumerate()
            .map(|(i, &n)| {
                stored_at[n.idx()] = Some(BucketId(i as u32));
                Bucket::stored(layout.pos[n.idx()], n)
            })
            .collect();
        // Robots start at random positions on the floor, not overlapping
        // each other, and first drive to the waypoint nearest to them.
        let robots = start_positions(&layout, w, layout_rng)
            .into_iter()
            .enumerate()
            .map(|(i, p)| Robot::new(RobotId(i as u32), p, layout.nearest_node(p)))
            .collect();
        let stations = layout
            .stations
            .iter()
            .map(|site| Station::new(site.kind))
            .collect();
        let mut world = World {
            layout,
            alphabet,
            robots,
            buckets,
            stations,
            requests: Vec::new(),
            stored_at,
            letters_placed: 0,
            letters_created: 0,
        };
        world.fill_stock(w, stock_rng);
        Ok(world)
    }

    /// Initial stock: round(initial_inventory · buckets · capacity / bundle)
    /// bundles, each put into a random bucket that has room for it: the
    /// `r`-th, in id order, of the buckets with room, `r` drawn uniformly.
    ///
    /// The buckets with room are counted in a Fenwick tree, so finding the
    /// `r`-th and removing a full one cost O(log buckets) per bundle, and the
    /// whole stock O(bundles · log buckets) (it used to scan every bucket for
    /// every bundle). The draws, and so the stock, are those of the scan.
    fn fill_stock<R: Rng>(&mut self, w: &WorldParams, rng: &mut R) {
        /// Counts of buckets with room, as a Fenwick (binary indexed) tree.
        struct Room {
            tree: Vec<usize>,
            len: usize,
        }
        impl Room {
            /// A tree with every one of `n` buckets present.
            fn full(n: usize) -> Room {
                let mut tree = vec![0; n + 1];
                for i in 1..=n {
                    tree[i] += 1;
                    let parent = i + (i & i.wrapping_neg());
                    if parent <= n {
                        tree[parent] += tree[i];
                    }
                }
                Room { tree, len: n }
            }
            /// Removes bucket `b` (0-based).
            fn remove(&mut self, b: usize) {
                let mut i = b + 1;
                while i < self.tree.len() {
                    self.tree[i] -= 1;
                    i += i & i.wrapping_neg();
                }
                self.len -= 1;
            }
            /// The `r`-th (0-based) bucket present, in id order; `r < len`.
            fn nth(&self, r: usize) -> usize {
                let n = self.tree.len() - 1;
                let (mut pos, mut left) = (0, r);
                let mut step = if n == 0 { 0 } else { 1 << n.ilog2() };
                while step > 0 {
                    let next = pos + step;
                    if next <= n && self.tree[next] <= left {
                        pos = next;
                        left -= self.tree[next];
                    }
                    step >>= 1;
                }
                pos
            }
        }
        let cap = w.bucket_capacity;
        let bundle = w.bundle_size;
        let total = self.buckets.len() as f64 * cap as f64;
        let n_bundles = (w.initial_inventory * total / bundle as f64).round() as usize;
        let mut room = Room::full(self.buckets.len());
        for b in 0..self.buckets.len() {
            if self.buckets[b].count + bundle > cap {
                room.remove(b);
            }
        }
        for _ in 0..n_bundles {
            if room.len == 0 {
                break;
            }
            let b = room.nth(rng.random_range(0..room.len));
            let t = self.alphabet.draw_letter(rng);
            self.buckets[b].add(t, bundle);
            self.letters_created += bundle as u64;
            if self.buckets[b].count + bundle > cap {
                room.remove(b);
            }
        }
    }

    /// Is waypoint `n` a storage spot?
    #[inline]
    pub fn is_storage(&self, n: NodeId) -> bool {
        self.layout.kind[n.idx()] == NodeKind::Storage
    }

    /// Letters that exist and are not placed: in buckets and at letter stations.
    pub fn letters_in_stock(&self) -> u64 {
        let in_buckets: u64 = self.buckets.iter().map(|b| b.count as u64).sum();
        let at_stations: u64 = self.stations.iter().map(|s| s.bundles.len() as u64).sum();
        in_buckets + at_stations * self.bundle_letters() as u64
    }

    fn bundle_letters(&self) -> u32 {
        self.stations.first().map_or(0, |s| s.bundle_size)
    }
}
