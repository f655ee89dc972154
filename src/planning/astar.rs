//! A* over the waypoint graph on distance: one-way edges, the loaded-robot
//! rule and a crowding cost.
//!
//! The graph is built with petgraph (`Layout::graph`); the search runs on the
//! planner's own CSR copy of it, one generation-stamped record per waypoint,
//! because a robot replans at every waypoint and petgraph's `astar` allocates
//! hash maps on each call. Ties in the open list are broken by node id, so the
//! path found is deterministic.

use crate::world::{Layout, NodeId, NodeKind};
use glam::DVec2;
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// What a search reads of one waypoint and its state in the current search,
/// kept together so that a search touches about one cache line per waypoint
/// (the worlds of thousands of robots hold hundreds of thousands of them,
/// far more than fit in cache).
#[derive(Debug, Clone, Copy)]
struct Slot {
    pos: DVec2,
    /// First out-edge in `Planner::edges`; they end at the next slot's.
    out_start: u32,
    /// [`TRAVEL`], [`STORAGE`], or the station whose queue this is.
    rule: u32,
    /// Cost of the best path found so far, valid when `seen` is this search's generation.
    g: f64,
    parent: u32,
    seen: u32,
    /// This search's generation once expanded.
    closed: u32,
}

const TRAVEL: u32 = u32::MAX;
const STORAGE: u32 = u32::MAX - 1;

/// Reusable A* state for one layout.
#[derive(Debug, Clone)]
pub struct Planner {
    /// One per waypoint, and a last one that only ends the edge list.
    slots: Vec<Slot>,
    /// Out-edges: head waypoint and cost (its length, u), in CSR order.
    edges: Vec<(u32, f64)>,
    generation: u32,
    /// Open list keyed by f's bits (f ≥ 0, so they order as f does) above
    /// the node id: the least f first, ties to the lower id.
    heap: BinaryHeap<Reverse<u128>>,
    /// Crowding cost per other robot on a waypoint, u.
    crowding: f64,
    /// Nodes expanded over the planner's life (for benches).
    pub expanded: u64,
}

impl Planner {
    /// A planner for `layout` with crowding cost `crowding` (u per robot).
    pub fn new(layout: &Layout, crowding: f64) -> Self {
        let n = layout.n_nodes();
        // Paths cost distance, as in the original; the straight-line
        // distance is an admissible estimate.
        let slot = |i: usize| Slot {
            pos: layout.pos.get(i).copied().unwrap_or_default(),
            out_start: layout.out_start[i],
            rule: match layout.kind.get(i) {
                Some(NodeKind::Queue(s, _)) => s.0,
                Some(NodeKind::Storage) => STORAGE,
                _ => TRAVEL,
            },
            g: 0.0,
            parent: 0,
            seen: 0,
            closed: 0,
        };
        let edges = layout
            .out_to
            .iter()
            .zip(&layout.out_len)
            .map(|(v, &len)| (v.0, len))
            .collect();
        Planner {
            slots: (0..=n).map(slot).collect(),
            edges,
            generation: 0,
            heap: BinaryHeap::new(),
            crowding,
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
        self.generation = self.generation.wrapping_add(1);
        debug_assert_eq!(
            self.slots.len(),
            layout.n_nodes() + 1,
            "a planner of another layout"
        );
        if self.generation == 0 {
            for s in &mut self.slots {
                (s.seen, s.closed) = (0, 0);
            }
            self.generation = 1;
        }
        let generation = self.generation;
        let goal = self.slots[to.idx()].pos;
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
        self.heap.clear();
        let start = &mut self.slots[from.idx()];
        (start.g, start.parent, start.seen) = (0.0, from.0, generation);
        self.heap
            .push(Reverse(key(start.pos.distance(goal), from.0)));
        while let Some(Reverse(k)) = self.heap.pop() {
            let u = k as u32;
            let ui = u as usize;
            if self.slots[ui].closed == generation {
                continue;
            }
            self.slots[ui].closed = generation;
            self.expanded += 1;
            if u == to.0 {
                // Walk back to the first hop.
                let mut n = u;
                while self.slots[n as usize].parent != from.0 {
                    n = self.slots[n as usize].parent;
                }
                return Some((NodeId(n), self.slots[ui].g));
            }
            let gu = self.slots[ui].g;
            let (a, b) = (
                self.slots[ui].out_start as usize,
                self.slots[ui + 1].out_start as usize,
            );
            for &(v, cost) in &self.edges[a..b] {
                let vi = v as usize;
                let slot = &mut self.slots[vi];
                if slot.closed == generation {
                    continue;
                }
                match slot.rule {
                    TRAVEL => {}
                    STORAGE if loaded && v != to.0 => continue,
                    STORAGE => {}
                    s if Some(s) != goal_station && Some(s) != start_station => continue,
                    _ => {}
                }
                let others = load[vi] as i32 - own.iter().filter(|&&o| o.0 == v).count() as i32;
                let gv = gu + cost + self.crowding * others.max(0) as f64;
                if slot.seen != generation || gv < slot.g {
                    (slot.g, slot.parent, slot.seen) = (gv, u, generation);
                    let f = gv + slot.pos.distance(goal);
                    self.heap.push(Reverse(key(f, v)));
                }
            }
        }
        None
    }
}

/// The open list's key of a waypoint at estimated total cost `f`.
#[inline]
fn key(f: f64, node: u32) -> u128 {
    ((f.to_bits() as u128) << 32) | node as u128
}
