//! Scaled layouts: `world.scale` tiles the default world in both directions.
//! At scales 1, 10, 100 and 500 every storage spot and every station is
//! reachable from everywhere and back (empty and loaded), circulation is
//! one-way and strongly connected across tile boundaries, every tile is a
//! copy of the default world, and the counts grow with the scale.

use broth::planning::Planner;
use broth::scenario::WorldParams;
use broth::world::layout::tiling;
use broth::world::{Layout, NodeId, NodeKind, StationKind};
use glam::DVec2;

fn params(scale: f64) -> WorldParams {
    WorldParams {
        scale,
        ..WorldParams::default()
    }
}

fn layout(scale: f64) -> Layout {
    Layout::generate(&params(scale)).unwrap_or_else(|e| panic!("scale {scale}: {e}"))
}

/// Nodes reachable from `start` over edges whose both ends pass `keep`,
/// following edges forward, or backward when `backward`.
fn reach(
    layout: &Layout,
    start: NodeId,
    keep: &dyn Fn(NodeId) -> bool,
    backward: bool,
) -> Vec<bool> {
    let n = layout.n_nodes();
    let mut into: Vec<Vec<NodeId>> = Vec::new();
    if backward {
        into = vec![Vec::new(); n];
        for a in 0..n {
            let a = NodeId(a as u32);
            for (b, _) in layout.out_edges(a) {
                into[b.idx()].push(a);
            }
        }
    }
    let mut seen = vec![false; n];
    let mut stack = vec![start];
    seen[start.idx()] = true;
    while let Some(u) = stack.pop() {
        let next: Vec<NodeId> = if backward {
            into[u.idx()].clone()
        } else {
            layout.out_edges(u).map(|(v, _)| v).collect()
        };
        for v in next {
            if keep(v) && !seen[v.idx()] {
                seen[v.idx()] = true;
                stack.push(v);
            }
        }
    }
    seen
}

/// Is the subgraph of nodes passing `keep` strongly connected?
fn strongly_connected(layout: &Layout, keep: &dyn Fn(NodeId) -> bool) -> Result<(), String> {
    let nodes: Vec<NodeId> = (0..layout.n_nodes())
        .map(|i| NodeId(i as u32))
        .filter(|&n| keep(n))
        .collect();
    let start = nodes[0];
    for backward in [false, true] {
        let seen = reach(layout, start, keep, backward);
        if let Some(&n) = nodes.iter().find(|n| !seen[n.idx()]) {
            return Err(format!(
                "{n:?} at {:?} cannot be {} {start:?}",
                layout.pos[n.idx()],
                if backward { "left for" } else { "reached from" }
            ));
        }
    }
    Ok(())
}

fn is_grid(layout: &Layout, n: NodeId) -> bool {
    !matches!(layout.kind[n.idx()], NodeKind::Queue(..))
}

fn is_travel(layout: &Layout, n: NodeId) -> bool {
    layout.kind[n.idx()] == NodeKind::Travel
}

#[test]
fn tiles_are_arranged_as_square_as_their_count_allows() {
    let (w, l) = (200.0, 300.0);
    for (scale, tiles) in [
        (1.0, (1, 1)),
        (1.4, (1, 1)),
        (2.0, (2, 1)),
        (4.0, (2, 2)),
        (7.0, (7, 1)),
        (9.0, (3, 3)),
        (10.0, (5, 2)),
        (10.4, (5, 2)),
        (100.0, (10, 10)),
        (500.0, (25, 20)),
        (5000.0, (100, 50)),
    ] {
        assert_eq!(tiling(scale, w, l), tiles, "scale {scale}");
    }
}

#[test]
fn counts_grow_with_the_scale() {
    let one = layout(1.0);
    for scale in [1.0, 10.0, 100.0, 500.0] {
        let l = layout(scale);
        let n = (scale as usize).max(1);
        let (nx, ny) = tiling(scale, 200.0, 300.0);
        assert_eq!(l.size.tiles(), n);
        assert_eq!(
            (l.size.width, l.size.length),
            (200.0 * nx as f64, 300.0 * ny as f64)
        );
        assert_eq!(l.storage.len(), 84 * n, "scale {scale}");
        assert_eq!(l.size.buckets, 68 * n);
        assert_eq!(
            (l.size.word_stations, l.size.letter_stations),
            (7 * n, 3 * n)
        );
        assert_eq!(l.stations.len(), 10 * n);
        assert_eq!((l.cols, l.rows), (12 * nx, 22 * ny));
        assert_eq!(l.n_nodes(), one.n_nodes() * n);
        // Word stations first, then letter stations, each kind tile by tile.
        for (i, s) in l.stations.iter().enumerate() {
            let (kind, tile) = if i < 7 * n {
                (StationKind::Word, i / 7)
            } else {
                (StationKind::Letter, (i - 7 * n) / 3)
            };
            assert_eq!(
                (s.kind, s.tile),
                (kind, tile),
                "station {i} at scale {scale}"
            );
            assert_eq!(l.tile_of(s.pos), tile);
        }
    }
}

/// Every tile is the default world moved by its offset: the same waypoints,
/// kinds and edges inside it.
#[test]
fn every_tile_is_the_default_world() {
    let one = layout(1.0);
    let l = layout(10.0);
    let (nx, _) = (l.size.tiles_x, l.size.tiles_y);
    for tile in 0..l.size.tiles() {
        let off = DVec2::new((tile % nx) as f64 * 200.0, (tile / nx) as f64 * 300.0);
        for r in 0..one.rows {
            for c in 0..one.cols {
                let a = NodeId((r * one.cols + c) as u32);
                let (gr, gc) = ((tile / nx) * l.tile_rows + r, (tile % nx) * l.tile_cols + c);
                let b = NodeId((gr * l.cols + gc) as u32);
                assert_eq!(l.pos[b.idx()], one.pos[a.idx()] + off);
                assert_eq!(l.kind[b.idx()], one.kind[a.idx()]);
                let inside = |layout: &Layout, n: NodeId, o: DVec2| -> Vec<(DVec2, f64)> {
                    let mut v: Vec<(DVec2, f64)> = layout
                        .out_edges(n)
                        .map(|(t, len)| (layout.pos[t.idx()] - o, len))
                        .filter(|(p, _)| p.x > 0.0 && p.x < 200.0 && p.y > 0.0 && p.y < 300.0)
                        .collect();
                    v.sort_by(|x, y| x.0.x.total_cmp(&y.0.x).then(x.0.y.total_cmp(&y.0.y)));
                    v
                };
                assert_eq!(
                    inside(&l, b, off),
                    inside(&one, a, DVec2::ZERO),
                    "tile {tile} node {a:?}"
                );
            }
        }
    }
    for (i, s) in l.stations.iter().enumerate() {
        let (nw, nl) = (7 * l.size.tiles(), 3 * l.size.tiles());
        let base = if i < nw {
            &one.stations[i % 7]
        } else {
            &one.stations[7 + (i - nw) % 3]
        };
        let off = DVec2::new((s.tile % nx) as f64 * 200.0, (s.tile / nx) as f64 * 300.0);
        assert_eq!(s.pos, base.pos + off, "station {i} of {}", nw + nl);
    }
}

#[test]
fn scaled_layouts_are_strongly_connected_empty_and_loaded() {
    for scale in [1.0, 10.0, 100.0, 500.0] {
        let l = layout(scale);
        // Empty robots on the grid (no station queue in between).
        strongly_connected(&l, &|n| is_grid(&l, n))
            .unwrap_or_else(|e| panic!("scale {scale}, empty: {e}"));
        // Loaded robots pass no storage spot: the travel nodes alone.
        strongly_connected(&l, &|n| is_travel(&l, n))
            .unwrap_or_else(|e| panic!("scale {scale}, loaded: {e}"));
        // Every spot is entered from and left to a travel node (its own
        // destination is the one spot a loaded robot may enter).
        let mut into_spot_from_travel = vec![false; l.n_nodes()];
        for a in 0..l.n_nodes() {
            let a = NodeId(a as u32);
            for (b, _) in l.out_edges(a) {
                if is_travel(&l, a) {
                    into_spot_from_travel[b.idx()] = true;
                }
            }
        }
        for &spot in &l.storage {
            assert!(
                into_spot_from_travel[spot.idx()],
                "scale {scale}: spot {spot:?} not entered from a travel node"
            );
            assert!(
                l.out_edges(spot).any(|(b, _)| is_travel(&l, b)),
                "scale {scale}: spot {spot:?} not left to a travel node"
            );
        }
        // Every station: a travel node → approach → service → exit → a travel node.
        for (i, s) in l.stations.iter().enumerate() {
            assert!(
                into_spot_from_travel[s.approach.idx()],
                "scale {scale}: station {i} approach"
            );
            assert!(l.out_edges(s.approach).any(|(b, _)| b == s.service));
            assert!(l.out_edges(s.service).any(|(b, _)| b == s.exit));
            assert!(
                l.out_edges(s.exit).any(|(b, _)| is_travel(&l, b)),
                "scale {scale}: station {i} exit"
            );
        }
    }
}

/// Between tiles only the columns (upward) and the bottom and top rows of a
/// tile (across the station strips) run on; they keep their direction, and
/// the row links pass the station queues without touching a robot waiting
/// there.
#[test]
fn tile_boundaries_keep_one_way_circulation_clear_of_the_queues() {
    let w = WorldParams::default();
    let l = layout(100.0);
    let queues: Vec<DVec2> = l
        .stations
        .iter()
        .flat_map(|s| [s.approach, s.service, s.exit])
        .map(|n| l.pos[n.idx()])
        .collect();
    let mut crossings = 0;
    for a in 0..l.n_nodes() {
        let a = NodeId(a as u32);
        if !is_grid(&l, a) {
            continue;
        }
        for (b, len) in l.out_edges(a) {
            if !is_grid(&l, b) || l.tile_of(l.pos[a.idx()]) == l.tile_of(l.pos[b.idx()]) {
                continue;
            }
            crossings += 1;
            let (pa, pb) = (l.pos[a.idx()], l.pos[b.idx()]);
            let two_way = l.out_edges(b).any(|(c, _)| c == a);
            if pa.y == pb.y {
                // A row link across a station strip: one-way, bottom row −x, top row +x.
                assert!(!two_way, "row link {pa:?} -> {pb:?} is two-way");
                let local = (pa.y % 300.0 - 10.5) / 13.0;
                assert!(
                    (local == 0.0 && pb.x < pa.x) || (local == 21.0 && pb.x > pa.x),
                    "row link {pa:?} -> {pb:?}"
                );
                assert!((len - 57.0).abs() < 1e-9, "row link length {len}");
                for &q in &queues {
                    let t = ((q - pa).dot(pb - pa) / (pb - pa).length_squared()).clamp(0.0, 1.0);
                    let d = q.distance(pa + (pb - pa) * t);
                    assert!(
                        d >= 2.0 * w.robot_radius,
                        "row link {pa:?} -> {pb:?} passes {d} u from queue waypoint {q:?}"
                    );
                }
            } else {
                assert_eq!(pa.x, pb.x, "a diagonal link between tiles");
                assert!((len - 27.0).abs() < 1e-9, "column link length {len}");
            }
        }
    }
    // 9 × 10 boundaries across (2 row links each), 10 × 9 along (12 columns,
    // storage columns counted both ways).
    assert_eq!(crossings, 9 * 10 * 2 + 10 * 9 * (5 + 2 * 7));
}

/// A* across a scale-100 warehouse: a loaded robot from a spot in the first
/// tile reaches a station in the far corner and comes back, passing no other
/// spot and no other station's queue.
#[test]
fn loaded_paths_cross_the_warehouse_and_back() {
    let l = layout(100.0);
    let mut p = Planner::new(&l, 40.0);
    let load = vec![0u16; l.n_nodes()];
    let spot = l.storage[0];
    let far = l
        .stations
        .iter()
        .rposition(|s| s.kind == StationKind::Word)
        .expect("a word station");
    let s = &l.stations[far];
    for (from, to) in [(spot, s.service), (s.service, spot)] {
        let mut cur = from;
        let mut hops = 0;
        while cur != to {
            let (next, _) = p
                .next_hop(&l, cur, to, true, &load, [cur, cur])
                .unwrap_or_else(|| panic!("{cur:?} -> {to:?} unreachable loaded"));
            assert!(l.out_edges(cur).any(|(b, _)| b == next));
            match l.kind[next.idx()] {
                NodeKind::Storage => assert_eq!(next, to, "passes spot {next:?}"),
                NodeKind::Queue(st, _) => {
                    assert_eq!(st.idx(), far, "passes station {st:?}'s queue")
                }
                NodeKind::Travel => {}
            }
            cur = next;
            hops += 1;
            assert!(hops < l.n_nodes(), "no end");
        }
        // The straight line is 2,000 × 3,000 u across; the path is not much longer.
        assert!(hops > 100, "{hops} hops");
    }
    assert!(p.expanded > 0);
}

/// Nearest waypoint lookups find the true nearest at scale 10, station
/// queues included (brute force over all waypoints).
#[test]
fn nearest_node_is_the_nearest_at_scale() {
    use rand::{Rng, SeedableRng};
    let l = layout(10.0);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    for _ in 0..2000 {
        let p = DVec2::new(
            rng.random_range(0.0..l.size.width),
            rng.random_range(0.0..l.size.length),
        );
        let best = (0..l.n_nodes())
            .map(|i| NodeId(i as u32))
            .min_by(|a, b| {
                l.pos[a.idx()]
                    .distance_squared(p)
                    .total_cmp(&l.pos[b.idx()].distance_squared(p))
                    .then(a.cmp(b))
            })
            .expect("nodes");
        assert_eq!(l.nearest_node(p), best, "at {p:?}");
    }
}

/// The nearest waypoint a predicate accepts is the first such waypoint of
/// the sorted candidate list, or its first one when none is accepted: at
/// random points of the floor, and (every other point) near a station,
/// where the search also passes over station queues.
#[test]
fn nearest_node_where_is_the_first_accepted_of_the_sorted_list() {
    use rand::{Rng, SeedableRng};
    let l = layout(10.0);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
    let mut fell_back = 0;
    for k in 0..4000u32 {
        let p = if k % 2 == 0 {
            DVec2::new(
                rng.random_range(0.0..l.size.width),
                rng.random_range(0.0..l.size.length),
            )
        } else {
            let st = &l.stations[rng.random_range(0..l.stations.len())];
            let off = DVec2::new(rng.random_range(-30.0..30.0), rng.random_range(-50.0..50.0));
            (st.pos + off).clamp(DVec2::ZERO, DVec2::new(l.size.width, l.size.length))
        };
        // Accept ids in one residue class, and none at all now and then.
        let m = 2 + k % 5;
        let accept = |n: NodeId| k % 25 != 0 && n.0 % m == k % m;
        let sorted = l.nodes_by_distance(p);
        let want = sorted
            .iter()
            .copied()
            .find(|&n| accept(n))
            .unwrap_or_else(|| {
                fell_back += 1;
                sorted[0]
            });
        assert_eq!(l.nearest_node_where(p, accept), Some(want), "at {p:?}");
    }
    assert!(fell_back >= 150, "the fallback ran {fell_back} times");
}
