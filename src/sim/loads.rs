//! Node loads: how many robots are on or heading to each waypoint (what the
//! allocator and the planner read of the crowd), kept in step with the
//! robots' `last` and `next` waypoints.

use crate::world::{NodeId, Robot};

/// Robots whose last or next waypoint is each node, by node index.
#[derive(Debug, Clone)]
pub(super) struct NodeLoads(pub Vec<u16>);

impl NodeLoads {
    /// The loads of `robots` on a layout of `n_nodes` waypoints.
    pub fn count(n_nodes: usize, robots: &[Robot]) -> Self {
        let mut load = vec![0u16; n_nodes];
        for r in robots {
            load[r.last.idx()] += 1;
            if let Some(n) = r.next {
                load[n.idx()] += 1;
            }
        }
        NodeLoads(load)
    }

    /// Moves a robot's entries from its waypoints `before` to `after`
    /// (each a last and an optional next waypoint).
    pub fn moved(&mut self, before: (NodeId, Option<NodeId>), after: (NodeId, Option<NodeId>)) {
        if before == after {
            return;
        }
        for n in [Some(before.0), before.1].into_iter().flatten() {
            self.0[n.idx()] -= 1;
        }
        for n in [Some(after.0), after.1].into_iter().flatten() {
            self.0[n.idx()] += 1;
        }
    }
}
