//! A* over the waypoint graph on distance: one-way edges, the loaded-robot
//! rule and a crowding cost.
//!
//! The search reads the layout's CSR arrays (`Layout::out_start`, `out_to`,
//! `out_len`), not its petgraph `Layout::graph`: [`Planner::new`] copies them
//! into one generation-stamped record per waypoint holding its out-edges,
//! because a robot replans at every waypoint and petgraph's `astar` allocates
//! hash maps on each call. Ties in the open list are broken by node id, so
//! the path found is deterministic.
//!
//! The open list holds one `u128` per entry (f's bits above the node id),
//! kept as a sorted list while short and as a binary heap beyond 128 entries.

use super::estimate::{Estimates, NO_TABLE, Place};
use crate::world::{Layout, NodeId, NodeKind};
use glam::DVec2;
use std::cmp::Reverse;
use std::collections::BinaryHeap;
use std::sync::Arc;

/// Out-edges held in a waypoint's own record. A grid waypoint has at most
/// four (two along a two-way storage row, two along a two-way storage
/// column), an outer-column one beside a station three or four; only in
/// worlds of stations closer together than the grid spacing does one
/// waypoint lead into several queues, and its further edges go to
/// `Planner::extra`.
const MAX_OUT: usize = 4;
/// Marks the end of a slot's own out-edges when it has fewer than [`MAX_OUT`].
const NO_EDGE: u32 = u32::MAX;

/// One waypoint as a search sees it: its position, rule, out-edges and
/// state in the current search, in one 64-byte record, one cache line.
///
/// In a world of thousands of robots the waypoints number hundreds of
/// thousands, far more than fit in cache, and a search's time goes to
/// cache misses: the expanded waypoint's out-edges and its neighbours'
/// records. Here the edges sit in the record itself, which the search
/// read when it reached the waypoint, so they are in cache when it is
/// expanded. An edge's cost is not stored: it is the distance between the
/// two records' positions, computed as the layout computes its edge
/// lengths (`Layout::out_len`), so the same bits; keeping the four costs
/// made a record 96 bytes, two or three cache lines.
#[derive(Debug, Clone, Copy)]
#[repr(C, align(64))]
struct Slot {
    pos: DVec2,
    /// Cost of the best path found so far, valid once `mark` is this
    /// search's.
    g: f64,
    /// `2·generation` once this search reached the waypoint, `2·generation
    /// + 1` once it expanded it (older values: not yet in this search).
    mark: u32,
    /// [`TRAVEL`], [`STORAGE`], or the station whose queue this is.
    rule: u32,
    parent: u32,
    /// Heads of the first out-edges, ascending, then [`NO_EDGE`].
    to: [u32; MAX_OUT],
    /// The waypoint's tile and index in it, for the estimate.
    place: Place,
    /// The rest of the out-edges: `Planner::extra[more..more + n_more]`,
    /// as `more << 4 | n_more`.
    more: u32,
}

// A record is one cache line.
const _: () = assert!(std::mem::size_of::<Slot>() == 64);

const TRAVEL: u32 = u32::MAX;
const STORAGE: u32 = u32::MAX - 1;

/// Reusable A* state for one layout.
#[derive(Debug, Clone)]
pub struct Planner {
    /// One per waypoint.
    slots: Vec<Slot>,
    /// Out-edges beyond a waypoint's first [`MAX_OUT`]: head and cost.
    extra: Vec<(u32, f64)>,
    /// Counts searches; below 2³¹, so that `2·generation + 1` fits a `u32`.
    generation: u32,
    /// Open list keyed by f's bits (f ≥ 0, so they order as f does) above
    /// the node id: the least f first, ties to the lower id.
    open: Open,
    /// Crowding cost per other robot on a waypoint, u.
    crowding: f64,
    /// The estimate's tables, shared by the planners of one world.
    est: Arc<Estimates>,
    /// Nodes expanded over the planner's life (for benches).
    pub expanded: u64,
}

impl Planner {
    /// A planner for `layout` with crowding cost `crowding` (u per robot).
    pub fn new(layout: &Layout, crowding: f64) -> Self {
        // Paths cost distance, as in the original; the straight-line
        // distance is an admissible estimate, and in a tiled world, for a
        // loaded robot going to a station, so is the distance along the
        // lanes (`estimate`).
        let est = Estimates::new(layout);
        let mut extra = Vec::new();
        let mut slot = |i: usize| {
            let (a, b) = (
                layout.out_start[i] as usize,
                layout.out_start[i + 1] as usize,
            );
            let edge = |e: usize| (layout.out_to[e].0, layout.out_len[e]);
            let mut to = [NO_EDGE; MAX_OUT];
            for (k, e) in (a..b.min(a + MAX_OUT)).enumerate() {
                to[k] = layout.out_to[e].0;
                debug_assert_eq!(
                    layout.out_len[e].to_bits(),
                    layout.pos[i].distance(layout.pos[to[k] as usize]).to_bits(),
                    "an edge's length is the distance it spans"
                );
            }
            let more = extra.len();
            extra.extend((a + MAX_OUT..b).map(edge));
            let n_more = extra.len() - more;
            assert!(
                n_more < 16 && more < 1 << 28,
                "a waypoint's out-edges fit its record"
            );
            Slot {
                pos: layout.pos[i],
                g: 0.0,
                mark: 0,
                rule: match layout.kind[i] {
                    NodeKind::Queue(s, _) => s.0,
                    NodeKind::Storage => STORAGE,
                    NodeKind::Travel => TRAVEL,
                },
                parent: 0,
                to,
                place: est.place.get(i).copied().unwrap_or(Place {
                    tx: 0,
                    ty: 0,
                    local: 0,
                }),
                more: (more << 4 | n_more) as u32,
            }
        };
        let slots = (0..layout.n_nodes()).map(&mut slot).collect();
        Planner {
            slots,
            extra,
            generation: 0,
            open: Open::default(),
            crowding,
            est: Arc::new(est),
            expanded: 0,
        }
    }

    /// The first waypoint of a cheapest path from `from` to `to`, and the
    /// path's cost in u; None when `from == to` or no path exists.
    ///
    /// A `loaded` robot may not pass storage spots other than `from` and `to`;
    /// no robot passes through the queue of a station other than the one it
    /// is going to or leaving.
    /// `load[n]` counts robots on or heading to waypoint `n`; `own` are the
    /// planning robot's own entries in it, which are not counted.
    pub fn next_hop(
        &mut self,
        layout: &Layout,
        from: NodeId,
        to: NodeId,
        loaded: bool,
        load: &[u16],
        own: [NodeId; 2],
    ) -> Option<(NodeId, f64)> {
        if from == to {
            return None;
        }
        debug_assert_eq!(
            self.slots.len(),
            layout.n_nodes(),
            "a planner of another layout"
        );
        // Most layouts have no waypoint with more than MAX_OUT out-edges:
        // their searches are compiled without the side list's loop.
        // A loaded robot going to a station reads that station's table.
        let table = if loaded {
            self.est.table_of(self.slots[to.idx()].place.local)
        } else {
            NO_TABLE
        };
        match (self.extra.is_empty(), table == NO_TABLE) {
            (true, true) => self.search::<false, false>(from, to, loaded, load, own, table),
            (true, false) => self.search::<false, true>(from, to, loaded, load, own, table),
            (false, true) => self.search::<true, false>(from, to, loaded, load, own, table),
            (false, false) => self.search::<true, true>(from, to, loaded, load, own, table),
        }
    }

    /// [`Self::next_hop`]'s search; `MORE`: some waypoint has out-edges in
    /// the side list; `TABLE`: the estimate reads `table` (else it is the
    /// straight line).
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn search<const MORE: bool, const TABLE: bool>(
        &mut self,
        from: NodeId,
        to: NodeId,
        loaded: bool,
        load: &[u16],
        own: [NodeId; 2],
        table: u32,
    ) -> Option<(NodeId, f64)> {
        self.generation += 1;
        if self.generation >= 1 << 31 {
            for s in &mut self.slots {
                s.mark = 0;
            }
            self.generation = 1;
        }
        let (seen, closed) = (2 * self.generation, 2 * self.generation + 1);
        let (goal, goal_place) = (self.slots[to.idx()].pos, self.slots[to.idx()].place);
        let est = &*self.est;
        let estimate = |s: &Slot| {
            let straight = s.pos.distance(goal);
            if TABLE {
                est.at(table, s.place, goal_place, straight)
            } else {
                straight
            }
        };
        // Station queues are only for robots going to (or leaving) that
        // station: these two rules (no station's is TRAVEL or STORAGE).
        let station_rule = |r: u32| {
            if r == TRAVEL || r == STORAGE {
                None
            } else {
                Some(r)
            }
        };
        let goal_station = station_rule(self.slots[to.idx()].rule);
        let start_station = station_rule(self.slots[from.idx()].rule);
        self.open.clear();
        let start = &mut self.slots[from.idx()];
        (start.g, start.parent, start.mark) = (0.0, from.0, seen);
        self.open.push(key(estimate(start), from.0));
        while let Some(k) = self.open.pop() {
            let u = k as u32;
            let ui = u as usize;
            if self.slots[ui].mark == closed {
                continue;
            }
            self.slots[ui].mark = closed;
            self.expanded += 1;
            if u == to.0 {
                // Walk back to the first hop.
                let mut n = u;
                while self.slots[n as usize].parent != from.0 {
                    n = self.slots[n as usize].parent;
                }
                return Some((NodeId(n), self.slots[ui].g));
            }
            let Slot {
                pos: pu,
                g: gu,
                to: heads,
                more,
                ..
            } = self.slots[ui];
            let (more, n_more) = (more >> 4, more & 15);
            // Relaxes the edge u → v; its cost is `$cost` of v's record
            // (the distance between u and v, for the record's own edges).
            macro_rules! relax {
                ($v:expr, $cost:expr) => {{
                    let v: u32 = $v;
                    let vi = v as usize;
                    let slot = &mut self.slots[vi];
                    if slot.mark == closed {
                        continue;
                    }
                    match slot.rule {
                        TRAVEL => {}
                        STORAGE if loaded && v != to.0 => continue,
                        STORAGE => {}
                        s if Some(s) != goal_station && Some(s) != start_station => continue,
                        _ => {}
                    }
                    let cost: f64 = $cost(&*slot);
                    let others = load[vi] as i32 - (own[0].0 == v) as i32 - (own[1].0 == v) as i32;
                    let gv = gu + cost + self.crowding * others.max(0) as f64;
                    if slot.mark != seen || gv < slot.g {
                        (slot.g, slot.parent, slot.mark) = (gv, u, seen);
                        let f = gv + estimate(slot);
                        self.open.push(key(f, v));
                    }
                }};
            }
            for v in heads {
                if v == NO_EDGE {
                    break;
                }
                relax!(v, |s: &Slot| pu.distance(s.pos));
            }
            // A record with fewer than MAX_OUT edges has none beyond them.
            if MORE {
                for k in more..more + n_more {
                    let (v, cost) = self.extra[k as usize];
                    relax!(v, |_: &Slot| cost);
                }
            }
        }
        None
    }
}

/// A priority queue of keys, the least first: a sorted list while it is
/// short, a binary heap beyond [`Open::SORTED_MAX`] entries.
///
/// A* pops the least key and pushes keys a little above it, so in a list
/// sorted from the greatest down to the least, a push lands near the end
/// and moves few entries, and a pop takes the last one; a binary heap pays
/// about log₂ n comparisons and moves for every pop. Keys are distinct
/// except for one node's repeated entries (equal keys, either first), so
/// either structure pops the same sequence.
#[derive(Debug, Clone, Default)]
struct Open {
    /// Descending: the least key last. Unused once `heap` holds the keys.
    sorted: Vec<u128>,
    heap: BinaryHeap<Reverse<u128>>,
    big: bool,
}

impl Open {
    /// Longest sorted list; a search with more open entries uses the heap.
    const SORTED_MAX: usize = 128;

    fn clear(&mut self) {
        self.sorted.clear();
        self.heap.clear();
        self.big = false;
    }

    #[inline]
    fn push(&mut self, k: u128) {
        if !self.big && self.sorted.len() == Self::SORTED_MAX {
            self.heap.extend(self.sorted.drain(..).map(Reverse));
            self.big = true;
        }
        if self.big {
            self.heap.push(Reverse(k));
        } else {
            let at = self.sorted.partition_point(|&e| e >= k);
            self.sorted.insert(at, k);
        }
    }

    #[inline]
    fn pop(&mut self) -> Option<u128> {
        if self.big {
            self.heap.pop().map(|Reverse(k)| k)
        } else {
            self.sorted.pop()
        }
    }
}

#[inline]
fn key(f: f64, node: u32) -> u128 {
    ((f.to_bits() as u128) << 32) | node as u128
}
