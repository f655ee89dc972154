//! A* over the waypoint graph on distance: one-way edges, the loaded-robot
//! rule and a crowding cost.
//!
//! The graph is built with petgraph (`Layout::graph`); the search runs on the
//! layout's CSR copy of it with dense, generation-stamped scratch arrays,
//! because a robot replans at every waypoint and petgraph's `astar` allocates
//! hash maps on each call. Ties in the open list are broken by node id, so the
//! path found is deterministic.

use crate::world::{Layout, NodeId, NodeKind};
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// One waypoint's search state, together so that a search touches one
/// cache line per waypoint (the worlds of thousands of robots hold
/// hundreds of thousands of waypoints).
#[derive(Debug, Clone, Copy, Default)]
struct Slot {
    /// Cost of the best path found so far, valid when `seen` is this search's generation.
    g: f64,
    parent: u32,
    seen: u32,
    /// This search's generation once expanded.
    closed: u32,
}

/// Reusable A* state for one layout.
#[derive(Debug, Clone)]
pub struct Planner {
    slots: Vec<Slot>,
    generation: u32,
    heap: BinaryHeap<Reverse<(u64, u32)>>,
    /// Per-edge cost: its length, u (parallel to `Layout::out_to`).
    edge_cost: Vec<f64>,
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
        let edge_cost: Vec<f64> = layout.out_len.clone();
        Planner {
            slots: vec![Slot::default(); n],
            generation: 0,
            heap: BinaryHeap::new(),
            edge_cost,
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
        if self.generation == 0 {
            self.slots.fill(Slot::default());
            self.generation = 1;
        }
        let generation = self.generation;
        let goal = layout.pos[to.idx()];
        // Station queues are only for robots going to (or leaving) that station.
        let station_of = |n: NodeId| match layout.kind[n.idx()] {
            NodeKind::Queue(s, _) => Some(s),
            _ => None,
        };
        let (goal_station, start_station) = (station_of(to), station_of(from));
        let h = |n: usize| layout.pos[n].distance(goal);
        self.heap.clear();
        self.slots[from.idx()] = Slot {
            g: 0.0,
            parent: from.0,
            seen: generation,
            closed: 0,
        };
        self.heap.push(Reverse((h(from.idx()).to_bits(), from.0)));
        while let Some(Reverse((_, u))) = self.heap.pop() {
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
                layout.out_start[ui] as usize,
                layout.out_start[ui + 1] as usize,
            );
            for e in a..b {
                let v = layout.out_to[e];
                let vi = v.idx();
                let slot = self.slots[vi];
                if slot.closed == generation {
                    continue;
                }
                match layout.kind[vi] {
                    NodeKind::Storage if loaded && v != to => continue,
                    NodeKind::Queue(s, _)
                        if Some(s) != goal_station && Some(s) != start_station =>
                    {
                        continue;
                    }
                    _ => {}
                }
                let others = load[vi] as i32 - own.iter().filter(|&&o| o == v).count() as i32;
                let gv = gu + self.edge_cost[e] + self.crowding * others.max(0) as f64;
                if slot.seen != generation || gv < slot.g {
                    self.slots[vi] = Slot {
                        g: gv,
                        parent: u,
                        seen: generation,
                        closed: slot.closed,
                    };
                    self.heap.push(Reverse(((gv + h(vi)).to_bits(), v.0)));
                }
            }
        }
        None
    }
}
