//! Planning: A* (`Planner::next_hop`) on the default layout — paths follow
//! one-way edges, loaded robots skip storage spots, nobody cuts through another
//! station's queue, the loaded graph connects every spot with every station,
//! and the layout itself has the documented shape.

use broth::planning::Planner;
use broth::scenario::WorldParams;
use broth::world::{Layout, NodeId, NodeKind, QueueRole, StationKind};

fn setup() -> (Layout, Planner, WorldParams) {
    let w = WorldParams::default();
    let layout = Layout::generate(&w).expect("default layout");
    let planner = Planner::new(&layout, 40.0);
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
    _w: &WorldParams,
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
        let e = len;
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

/// The default world is the original simulator's compact layout, as
/// measured from its own generated graph (see `docs/model.md`).
#[test]
fn default_layout_is_the_originals_world() {
    let (layout, _, w) = setup();
    assert_eq!(layout.spacing, 2.0 * w.bucket_radius + 2.0 * w.tolerance);
    assert_eq!((layout.cols, layout.rows), (12, 22));
    assert_eq!(
        layout.storage.len(),
        84,
        "storage spots of the default world"
    );
    let grid: Vec<NodeId> = (0..layout.n_nodes())
        .map(|i| NodeId(i as u32))
        .filter(|n| !matches!(layout.kind[n.idx()], NodeKind::Queue(..)))
        .collect();
    assert_eq!(grid.len(), 12 * 22);
    let near = |a: f64, b: f64| (a - b).abs() < 1e-9;
    let at = |x: f64, y: f64| {
        *grid
            .iter()
            .find(|n| near(layout.pos[n.idx()].x, x) && near(layout.pos[n.idx()].y, y))
            .unwrap_or_else(|| panic!("no waypoint at ({x}, {y})"))
    };
    let xs: Vec<f64> = (0..12).map(|j| 27.5 + 13.0 * j as f64).collect();
    let ys: Vec<f64> = (0..22).map(|i| 10.5 + 13.0 * i as f64).collect();
    // Travel rows and their directions (+1 = +x, -1 = -x).
    let travel: [(f64, f64); 10] = [
        (10.5, -1.0),
        (23.5, 1.0),
        (62.5, -1.0),
        (101.5, 1.0),
        (140.5, -1.0),
        (153.5, 1.0),
        (192.5, -1.0),
        (231.5, 1.0),
        (270.5, -1.0),
        (283.5, 1.0),
    ];
    // One-way columns and their directions (+1 = +y).
    let one_way: [(f64, f64); 5] = [
        (27.5, 1.0),
        (40.5, -1.0),
        (92.5, 1.0),
        (157.5, 1.0),
        (170.5, -1.0),
    ];
    for &y in &ys {
        let dir = travel.iter().find(|t| near(t.0, y)).map(|t| t.1);
        for pair in xs.windows(2) {
            let (a, b) = (at(pair[0], y), at(pair[1], y));
            let ab = edge_len(&layout, a, b).is_some();
            let ba = edge_len(&layout, b, a).is_some();
            match dir {
                Some(d) if d > 0.0 => assert!(ab && !ba, "row y = {y} runs +x"),
                Some(_) => assert!(ba && !ab, "row y = {y} runs -x"),
                None => assert!(ab && ba, "storage row y = {y} is two-way"),
            }
        }
    }
    for &x in &xs {
        let dir = one_way.iter().find(|c| near(c.0, x)).map(|c| c.1);
        for pair in ys.windows(2) {
            let (a, b) = (at(x, pair[0]), at(x, pair[1]));
            let ab = edge_len(&layout, a, b).is_some();
            let ba = edge_len(&layout, b, a).is_some();
            match dir {
                Some(d) if d > 0.0 => assert!(ab && !ba, "column x = {x} runs +y"),
                Some(_) => assert!(ba && !ab, "column x = {x} runs -y"),
                None => assert!(ab && ba, "column x = {x} is two-way"),
            }
        }
        for &y in &ys {
            let spot = layout.kind[at(x, y).idx()] == NodeKind::Storage;
            let storage_row = !travel.iter().any(|t| near(t.0, y));
            assert_eq!(spot, storage_row && dir.is_none(), "({x}, {y})");
        }
    }
    // Stations: word stations first, at (195, 37.5 k), queues flowing -y;
    // letter stations at (5, 75 k), flowing +y; diagonal links 22.5-25.5 u.
    assert_eq!(layout.stations.len(), 10);
    for (i, s) in layout.stations.iter().enumerate() {
        let (kind, pos, dir) = if i < 7 {
            (StationKind::Word, (195.0, 37.5 * (i + 1) as f64), -1.0)
        } else {
            (StationKind::Letter, (5.0, 75.0 * (i - 6) as f64), 1.0)
        };
        assert_eq!(s.kind, kind, "station {i}");
        assert!(
            near(s.pos.x, pos.0) && near(s.pos.y, pos.1),
            "station {i} at {:?}",
            s.pos
        );
        for (n, role, dy) in [
            (s.approach, QueueRole::Approach, -12.5 * dir),
            (s.service, QueueRole::Service, 0.0),
            (s.exit, QueueRole::Exit, 12.5 * dir),
        ] {
            assert_eq!(
                layout.kind[n.idx()],
                NodeKind::Queue(broth::world::StationId(i as u32), role)
            );
            assert!(
                near(layout.pos[n.idx()].y, pos.1 + dy),
                "station {i} {role:?}"
            );
        }
        assert!(edge_len(&layout, s.approach, s.service).is_some());
        assert!(edge_len(&layout, s.service, s.exit).is_some());
        let links: Vec<f64> = (0..layout.n_nodes())
            .map(|a| NodeId(a as u32))
            .flat_map(|a| layout.out_edges(a).map(move |(b, l)| (a, b, l)))
            .filter(|&(a, b, _)| {
                ((b == s.approach) || (a == s.exit))
                    && station_of(&layout, a) != station_of(&layout, b)
            })
            .map(|(_, _, l)| l)
            .collect();
        assert_eq!(links.len(), 2, "station {i}: one way in, one way out");
        for l in links {
            assert!(
                (22.5 - 1e-9..=25.5).contains(&l),
                "station {i}: link of {l} u"
            );
        }
    }
}

/// Shortest loaded paths of the default world agree with the original's.
#[test]
fn loaded_path_lengths_match_the_originals() {
    let (layout, mut p, _) = setup();
    let load = vec![0u16; layout.n_nodes()];
    let mut dist = |from: NodeId, to: NodeId| {
        let (_, cost) = p
            .next_hop(&layout, from, to, true, &load, [from, from])
            .expect("reachable");
        cost
    };
    let words: Vec<_> = layout
        .stations
        .iter()
        .filter(|s| s.kind == StationKind::Word)
        .collect();
    for k in 1..words.len() {
        // With the queue flow (-y): from station k's service to station k-1's.
        let with = dist(words[k].service, words[k - 1].service);
        assert!(
            (86.0..=89.0).contains(&with),
            "word {k} -> {}: {with:.1} u",
            k - 1
        );
        let against = dist(words[k - 1].service, words[k].service);
        assert!(
            (150.0..=195.0).contains(&against),
            "word {} -> {k}: {against:.1} u",
            k - 1
        );
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let mut spot_to_word = Vec::new();
    for &spot in &layout.storage {
        for w in &words {
            spot_to_word.push(dist(spot, w.service));
        }
    }
    let mut letter_to_word = Vec::new();
    for l in layout
        .stations
        .iter()
        .filter(|s| s.kind == StationKind::Letter)
    {
        for w in &words {
            letter_to_word.push(dist(l.service, w.service));
        }
    }
    let (sw, lw) = (mean(&spot_to_word), mean(&letter_to_word));
    eprintln!(
        "mean loaded path: storage -> word station {sw:.1} u, letter -> word station {lw:.1} u"
    );
    assert!(
        (206.0..=252.0).contains(&sw),
        "storage -> word station {sw:.1} u (original about 229)"
    );
    assert!(
        (270.0..=330.0).contains(&lw),
        "letter -> word station {lw:.1} u (original about 300)"
    );
}

#[test]
fn layout_is_one_way_where_it_should_be() {
    let (layout, _, _) = setup();
    // Some edges are one-way (travel rows/columns, queues): the graph circulates.
    let mut one_way = 0;
    for a in 0..layout.n_nodes() {
        let a = NodeId(a as u32);
        for (b, len) in layout.out_edges(a) {
            if edge_len(&layout, b, a).is_none() {
                one_way += 1;
            }
            // Edges join grid neighbours, or a station queue with its column.
            let queue = station_of(&layout, a).is_some() || station_of(&layout, b).is_some();
            assert!(
                (len - layout.spacing).abs() < 1e-9 || (queue && (12.5..=25.5).contains(&len)),
                "edge {a:?} -> {b:?} has length {len}"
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

/// Stations closer together than the grid spacing: an outer-column waypoint
/// leads into several queues, so it has more out-edges than a planner record
/// holds, and the rest live in the planner's side list. Every out-edge of such
/// a waypoint must still be searched: the direct edge is the cheapest path to
/// its head (edges join neighbouring waypoints in straight lines).
#[test]
fn waypoints_with_many_out_edges_use_every_edge() {
    let w = WorldParams {
        bucket_radius: 15.0,
        word_stations: 15,
        letter_stations: 15,
        buckets: 20,
        length: 600.0,
        width: 1000.0,
        ..WorldParams::default()
    };
    let layout = Layout::generate(&w).expect("a layout of close stations");
    let mut p = Planner::new(&layout, 40.0);
    let load = vec![0u16; layout.n_nodes()];
    let busy: Vec<NodeId> = (0..layout.n_nodes() as u32)
        .map(NodeId)
        .filter(|&n| layout.out_edges(n).count() > 4)
        .collect();
    assert!(
        !busy.is_empty(),
        "the world has no waypoint of more than four out-edges"
    );
    for &n in &busy {
        for (h, len) in layout.out_edges(n) {
            assert_eq!(
                p.next_hop(&layout, n, h, false, &load, [n, n]),
                Some((h, len)),
                "{n:?} -> {h:?}"
            );
        }
    }
}
