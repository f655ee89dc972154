//! Planning: A* (`Planner::next_hop`) on the default layout — paths follow
//! one-way edges, loaded robots skip storage spots, nobody cuts through another
//! station's queue, the loaded graph connects every spot with every station,
//! and the layout itself has the documented shape.

use broth::planning::{Planner, edge_time};
use broth::scenario::WorldParams;
use broth::world::{Layout, NodeId, NodeKind, QueueRole, StationKind};

fn setup() -> (Layout, Planner, WorldParams) {
    let w = WorldParams::default();
    let layout = Layout::generate(&w).expect("default layout");
    let planner = Planner::new(&layout, w.max_velocity, w.max_acceleration, 1.0);
    (layout, planner, w)
}

fn edge_len(layout: &Layout, a: NodeId, b: NodeId) -> Option<f64> {
    layout.out_edges(a).find(|&(t, _)| t == b).map(|(_, l)| l)
}

/// Follows `next_hop` from `from` to `to`, checking each hop is an out-edge
/// and that the costs are consistent (cost(u) = edge(u, v) + cost(v)).
/// Returns the nodes visited, `from` and `to` included; None if unreachable.
fn walk(
    layout: &Layout,
    p: &mut Planner,
    w: &WorldParams,
    from: NodeId,
    to: NodeId,
    loaded: bool,
) -> Option<Vec<NodeId>> {
    let load = vec![0u16; layout.n_nodes()];
    let mut path = vec![from];
    let mut cur = from;
    let (mut hop, mut cost) = p.next_hop(layout, from, to, loaded, &load, [from, from])?;
    loop {
        let len = edge_len(layout, cur, hop).unwrap_or_else(|| {
            panic!(
                "hop {cur:?} -> {hop:?} (going {from:?} -> {to:?}, loaded {loaded}) is not an edge"
            )
        });
        let e = edge_time(len, w.max_velocity, w.max_acceleration);
        path.push(hop);
        assert!(
            path.len() <= layout.n_nodes(),
            "path {from:?} -> {to:?} does not end: {path:?}"
        );
        if hop == to {
            assert!(
                (cost - e).abs() < 1e-6,
                "{from:?} -> {to:?}: last hop costs {e} but {cost} was left"
            );
            return Some(path);
        }
        let (h2, c2) = p
            .next_hop(layout, hop, to, loaded, &load, [hop, hop])
            .unwrap_or_else(|| panic!("{to:?} reachable from {cur:?} but not from its next hop {hop:?} (loaded {loaded})"));
        assert!(
            (cost - (e + c2)).abs() < 1e-6,
            "{from:?} -> {to:?}: cost {cost} at {cur:?} != edge {e} + cost {c2} at {hop:?}"
        );
        cur = hop;
        hop = h2;
        cost = c2;
    }
}

fn station_of(layout: &Layout, n: NodeId) -> Option<u32> {
    match layout.kind[n.idx()] {
        NodeKind::Queue(s, _) => Some(s.0),
        _ => None,
    }
}

/// A deterministic sample of goals: every station waypoint and every 5th other node.
fn goals(layout: &Layout) -> Vec<NodeId> {
    (0..layout.n_nodes())
        .map(|i| NodeId(i as u32))
        .filter(|&n| station_of(layout, n).is_some() || n.idx() % 5 == 0)
        .collect()
}

#[test]
fn default_layout_has_documented_shape() {
    let (layout, _, w) = setup();
    assert_eq!(
        layout.storage.len(),
        84,
        "storage spots of the default world"
    );
    assert_eq!((layout.cols, layout.rows), (14, 22));
    assert_eq!(layout.spacing, 2.0 * w.bucket_radius + 2.0 * w.tolerance);
    assert_eq!(layout.stations.len(), 10);
    let grid_x: Vec<f64> = (0..layout.n_nodes())
        .filter(|&i| !matches!(layout.kind[i], NodeKind::Queue(..)))
        .map(|i| layout.pos[i].x)
        .collect();
    let (min_x, max_x) = grid_x
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        });
    for (i, s) in layout.stations.iter().enumerate() {
        // Word stations first (7), then letter stations (3).
        let want = if i < 7 {
            StationKind::Word
        } else {
            StationKind::Letter
        };
        assert_eq!(s.kind, want, "station {i}");
        match s.kind {
            StationKind::Letter => assert!(
                s.pos.x < min_x && s.pos.x < w.width / 4.0,
                "letter station {i} at {:?}",
                s.pos
            ),
            StationKind::Word => assert!(
                s.pos.x > max_x && s.pos.x > 0.75 * w.width,
                "word station {i} at {:?}",
                s.pos
            ),
        }
        assert!(s.pos.y > 0.0 && s.pos.y < w.length && s.pos.x > 0.0 && s.pos.x < w.width);
        for (n, role) in [
            (s.approach, QueueRole::Approach),
            (s.service, QueueRole::Service),
            (s.exit, QueueRole::Exit),
        ] {
            assert_eq!(
                layout.kind[n.idx()],
                NodeKind::Queue(broth::world::StationId(i as u32), role)
            );
        }
        assert_eq!(
            layout.pos[s.service.idx()],
            s.pos,
            "station {i}: service waypoint is the station centre"
        );
        // The queue is one-way approach -> service -> exit.
        assert!(edge_len(&layout, s.approach, s.service).is_some());
        assert!(edge_len(&layout, s.service, s.exit).is_some());
        assert!(edge_len(&layout, s.service, s.approach).is_none());
        assert!(edge_len(&layout, s.exit, s.service).is_none());
    }
    // Stations of one kind are spread along y, not stacked.
    for kind in [StationKind::Word, StationKind::Letter] {
        let mut ys: Vec<f64> = layout
            .stations
            .iter()
            .filter(|s| s.kind == kind)
            .map(|s| s.pos.y)
            .collect();
        ys.sort_by(f64::total_cmp);
        for p in ys.windows(2) {
            assert!(
                p[1] - p[0] >= 3.0 * layout.spacing - 1e-9,
                "{kind:?} stations too close: {ys:?}"
            );
        }
    }
    // Graph and CSR copy agree; every node is in the map.
    assert_eq!(layout.graph.node_count(), layout.n_nodes());
    assert_eq!(layout.graph.edge_count(), layout.out_to.len());
    for p in &layout.pos {
        assert!(
            p.x >= w.robot_radius
                && p.x <= w.width - w.robot_radius
                && p.y >= w.robot_radius
                && p.y <= w.length - w.robot_radius
        );
    }
}

#[test]
fn layout_is_one_way_where_it_should_be() {
    let (layout, _, _) = setup();
    // Some edges are one-way (travel rows/columns, queues): the graph circulates.
    let mut one_way = 0;
    for a in 0..layout.n_nodes() {
        let a = NodeId(a as u32);
        for (b, _) in layout.out_edges(a) {
            if edge_len(&layout, b, a).is_none() {
                one_way += 1;
            }
            // Edges join grid neighbours only.
            let d = layout.pos[a.idx()].distance(layout.pos[b.idx()]);
            assert!(
                (d - layout.spacing).abs() < 1e-9,
                "edge {a:?} -> {b:?} has length {d}"
            );
        }
    }
    assert!(one_way > 50, "only {one_way} one-way edges");
}

#[test]
fn paths_follow_edge_directions() {
    let (layout, mut p, w) = setup();
    let goals = goals(&layout);
    let mut walked = 0;
    for from in (0..layout.n_nodes()).step_by(3).map(|i| NodeId(i as u32)) {
        for &to in &goals {
            if from == to {
                continue;
            }
            for loaded in [false, true] {
                if walk(&layout, &mut p, &w, from, to, loaded).is_some() {
                    walked += 1;
                }
            }
        }
    }
    assert!(walked > 1000, "only {walked} paths found");
}

#[test]
fn loaded_paths_skip_storage_spots_but_empty_ones_may_not() {
    let (layout, mut p, w) = setup();
    let mut empty_used_storage = false;
    for (i, &from) in layout.storage.iter().enumerate() {
        for &to in layout.storage.iter().skip(i % 7).step_by(7) {
            if from == to {
                continue;
            }
            let path = walk(&layout, &mut p, &w, from, to, true)
                .expect("storage spots connected for a loaded robot");
            for &n in &path[1..path.len() - 1] {
                assert_ne!(
                    layout.kind[n.idx()],
                    NodeKind::Storage,
                    "loaded path {from:?} -> {to:?} passes spot {n:?}: {path:?}"
                );
            }
            let path = walk(&layout, &mut p, &w, from, to, false)
                .expect("storage spots connected for an empty robot");
            empty_used_storage |= path[1..path.len() - 1]
                .iter()
                .any(|n| layout.kind[n.idx()] == NodeKind::Storage);
        }
    }
    assert!(
        empty_used_storage,
        "no empty robot's path ever drove under a stored bucket"
    );
}

#[test]
fn paths_avoid_other_stations_queues() {
    let (layout, mut p, w) = setup();
    for from in (0..layout.n_nodes()).map(|i| NodeId(i as u32)) {
        for to in goals(&layout).into_iter().step_by(2) {
            if from == to {
                continue;
            }
            for loaded in [false, true] {
                let Some(path) = walk(&layout, &mut p, &w, from, to, loaded) else {
                    continue;
                };
                let allowed = [station_of(&layout, from), station_of(&layout, to)];
                for &n in &path {
                    if let Some(s) = station_of(&layout, n) {
                        assert!(
                            allowed.contains(&Some(s)),
                            "path {from:?} -> {to:?} passes the queue of station {s}: {path:?}"
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn loaded_graph_connects_every_spot_with_every_station() {
    let (layout, mut p, w) = setup();
    for &spot in &layout.storage {
        for (i, s) in layout.stations.iter().enumerate() {
            let there = walk(&layout, &mut p, &w, spot, s.approach, true).unwrap_or_else(|| {
                panic!("loaded robot cannot go from spot {spot:?} to station {i}")
            });
            assert!(
                there
                    .iter()
                    .all(|&n| n == spot || layout.kind[n.idx()] != NodeKind::Storage)
            );
            // Approach -> service, then from service back to the spot.
            assert_eq!(
                walk(&layout, &mut p, &w, s.approach, s.service, true).map(|v| v.len()),
                Some(2)
            );
            let back = walk(&layout, &mut p, &w, s.service, spot, true).unwrap_or_else(|| {
                panic!("loaded robot cannot go from station {i} back to spot {spot:?}")
            });
            assert_eq!(
                back[1], s.exit,
                "leaving station {i} not through its exit: {back:?}"
            );
            assert!(
                back.iter()
                    .all(|&n| n == spot || layout.kind[n.idx()] != NodeKind::Storage)
            );
        }
    }
}

#[test]
fn every_start_node_reaches_every_station_and_spot() {
    let (layout, mut p, _) = setup();
    let load = vec![0u16; layout.n_nodes()];
    for &from in &layout.start_nodes {
        for s in &layout.stations {
            for to in [s.approach, s.service] {
                assert!(
                    p.next_hop(&layout, from, to, true, &load, [from, from])
                        .is_some(),
                    "{from:?} -> {to:?} loaded"
                );
            }
        }
        for &to in &layout.storage {
            if to != from {
                assert!(
                    p.next_hop(&layout, from, to, false, &load, [from, from])
                        .is_some(),
                    "{from:?} -> {to:?} empty"
                );
            }
        }
    }
}

#[test]
fn next_hop_is_none_at_the_goal() {
    let (layout, mut p, _) = setup();
    let load = vec![0u16; layout.n_nodes()];
    let n = layout.storage[0];
    assert!(p.next_hop(&layout, n, n, false, &load, [n, n]).is_none());
}

#[test]
fn crowding_cost_steers_around_occupied_waypoints() {
    let (layout, mut p, _) = setup();
    let mut load = vec![0u16; layout.n_nodes()];
    let (from, to) = (layout.storage[0], layout.stations[0].approach);
    let (hop, free_cost) = p
        .next_hop(&layout, from, to, true, &load, [from, from])
        .unwrap();
    load[hop.idx()] = 50;
    let (_, cost2) = p
        .next_hop(&layout, from, to, true, &load, [from, from])
        .unwrap();
    assert!(
        cost2 > free_cost,
        "crowded path cost {cost2} not above free cost {free_cost}"
    );
    // The planning robot's own entries in the load are not counted.
    load[hop.idx()] = 1;
    let (hop3, cost3) = p
        .next_hop(&layout, from, to, true, &load, [hop, from])
        .unwrap();
    assert_eq!((hop3, cost3), (hop, free_cost));
}
