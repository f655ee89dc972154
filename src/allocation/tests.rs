//! The allocator's searches against brute force: every (bucket, station,
//! request) the rule of `docs/model.md` §4 allows is ranked from the world
//! alone, without the indexes, and the two must agree on the task and on the
//! bits of its cost, in tiled worlds (where the windows are local and widen)
//! and at scale 1. The indexes themselves are rebuilt from the world and
//! compared at the same times.

use super::*;
use crate::engine::Engine;
use crate::scenario::builtin;
use crate::sim::Simulation;
use crate::world::{LetterType, ReqState};

/// The task a search picked: cost bits, bucket, station, request.
type Pick = Option<(u64, BucketId, StationId, Option<RequestId>)>;

fn pick(c: Option<Candidate>) -> Pick {
    c.map(|c| (c.cost.to_bits(), c.bucket, c.station, c.request))
}

/// Keeps the least (cost, key).
fn consider<K: Ord>(best: &mut Option<(f64, K, Candidate)>, cost: f64, key: K, c: Candidate) {
    if best
        .as_ref()
        .is_none_or(|(bc, bk, _)| cost < *bc || (cost == *bc && key < *bk))
    {
        *best = Some((cost, key, c));
    }
}

/// Does the window of `k` tiles around `home` hold every tile?
fn covers_all(world: &World, home: (usize, usize), k: usize) -> bool {
    let (nx, ny) = (world.layout.size.tiles_x, world.layout.size.tiles_y);
    home.0 <= k && nx - 1 - home.0 <= k && home.1 <= k && ny - 1 - home.1 <= k
}

fn available(world: &World, b: usize) -> bool {
    world.buckets[b].is_stored() && world.buckets[b].reserved_by.is_none()
}

/// `best_deliver` by brute force over every bucket and request.
fn deliver_oracle(
    a: &Allocator,
    world: &World,
    load: &[u16],
    r: RobotId,
    carried: Option<BucketId>,
) -> Pick {
    let layout = &world.layout;
    let pos = world.robots[r.idx()].pos;
    let home = layout.tile_xy(pos);
    let open: Vec<RequestId> = (0..world.requests.len())
        .map(|q| RequestId(q as u32))
        .filter(|q| world.requests[q.idx()].state == ReqState::Open)
        .collect();
    let of_type = |t: LetterType| open.iter().filter(move |q| world.requests[q.idx()].ty == t);
    let mut k = 1;
    loop {
        let all = covers_all(world, home, k);
        let mut best: Option<(f64, (u16, BucketId, RequestId), Candidate)> = None;
        let buckets: Vec<BucketId> = match carried {
            Some(b) => vec![b],
            None => (0..world.buckets.len())
                .filter(|&b| available(world, b))
                .filter(|&b| tiles::tile_distance(layout.tile_xy(world.buckets[b].pos), home) <= k)
                .map(|b| BucketId(b as u32))
                .collect(),
        };
        for b in buckets {
            let bpos = world.buckets[b.idx()].pos;
            for &(t, _) in &world.buckets[b.idx()].letters {
                for &q in of_type(t) {
                    let s = world.requests[q.idx()].station;
                    let spos = layout.stations[s.idx()].pos;
                    let st = layout.tile_xy(spos);
                    let allowed = match carried {
                        Some(_) => tiles::tile_distance(st, home) <= k,
                        None => all || tiles::tile_distance(st, layout.tile_xy(bpos)) <= k,
                    };
                    let Some(wait) = a.wait(world, load, s).filter(|_| allowed) else {
                        continue;
                    };
                    let travel = match carried {
                        Some(_) => a.est.travel(&[pos, spos]),
                        None => a.est.travel(&[pos, bpos, spos]),
                    };
                    let cost = travel.max(wait);
                    consider(
                        &mut best,
                        cost,
                        (t.0, b, q),
                        cost_candidate(cost, b, s, Some(q)),
                    );
                }
            }
        }
        if best.is_some() || all {
            return pick(best.map(|(_, _, c)| c));
        }
        k *= 2;
    }
}

/// `best_refill` by brute force over every bucket and letter station.
fn refill_oracle(
    a: &Allocator,
    world: &World,
    load: &[u16],
    r: RobotId,
    carried: Option<BucketId>,
) -> Pick {
    let layout = &world.layout;
    let pos = world.robots[r.idx()].pos;
    let home = layout.tile_xy(pos);
    let room = |b: BucketId| world.buckets[b.idx()].room(a.stock.capacity) >= a.stock.bundle_size;
    let with_bundles: Vec<StationId> = (0..world.stations.len())
        .filter(|&s| {
            world.stations[s].kind == StationKind::Letter
                && world.stations[s].unclaimed_bundles() > 0
        })
        .map(|s| StationId(s as u32))
        .collect();
    if with_bundles.is_empty() || carried.is_some_and(|b| !room(b)) {
        return None;
    }
    let mut k = 1;
    loop {
        let all = covers_all(world, home, k);
        let reach = if carried.is_some() { k } else { 2 * k };
        let mut best: Option<(f64, (StationId, BucketId), Candidate)> = None;
        let buckets: Vec<BucketId> = match carried {
            Some(b) => vec![b],
            None => (0..world.buckets.len())
                .map(|b| BucketId(b as u32))
                .filter(|&b| available(world, b.idx()) && room(b))
                .filter(|b| {
                    tiles::tile_distance(layout.tile_xy(world.buckets[b.idx()].pos), home) <= k
                })
                .collect(),
        };
        for b in buckets {
            let bpos = world.buckets[b.idx()].pos;
            for &s in &with_bundles {
                let spos = layout.stations[s.idx()].pos;
                let st = layout.tile_xy(spos);
                let allowed = tiles::tile_distance(st, home) <= reach
                    && (carried.is_some()
                        || all
                        || tiles::tile_distance(st, layout.tile_xy(bpos)) <= k);
                let Some(wait) = a.wait(world, load, s).filter(|_| allowed) else {
                    continue;
                };
                let travel = match carried {
                    Some(_) => a.est.travel(&[pos, spos]),
                    None => a.est.travel(&[pos, bpos, spos]),
                };
                let cost = travel.max(wait);
                consider(&mut best, cost, (s, b), cost_candidate(cost, b, s, None));
            }
        }
        if best.is_some() || all {
            return pick(best.map(|(_, _, c)| c));
        }
        k *= 2;
    }
}

/// The search indexes rebuilt from the world must equal the stock's.
fn check_indexes(a: &Allocator, world: &World) {
    let st = &a.stock;
    let n = st.avail_count.len();
    let mut avail_count = vec![0; n];
    for (b, bucket) in world.buckets.iter().enumerate() {
        let id = BucketId(b as u32);
        assert_eq!(
            st.avail.contains(&id),
            available(world, b),
            "bucket {b} availability"
        );
        if available(world, b) {
            let mut want = TypeRows::new(1, n);
            want.set_row(0, bucket.letters.iter().map(|&(t, _)| t.0));
            assert_eq!(st.bucket_types.row(b), want.row(0), "bucket {b} types");
            for &(t, _) in &bucket.letters {
                avail_count[t.0 as usize] += 1;
            }
        }
    }
    assert_eq!(st.avail_count, avail_count, "available buckets per type");
    let mut open_at = vec![BTreeSet::new(); world.stations.len()];
    let mut open_count = vec![0; n];
    for (q, req) in world.requests.iter().enumerate() {
        if req.state == ReqState::Open {
            open_at[req.station.idx()].insert((req.ty.0, RequestId(q as u32)));
            open_count[req.ty.0 as usize] += 1;
        }
    }
    assert_eq!(st.open_at, open_at, "open requests per station");
    assert_eq!(st.open_count, open_count, "open requests per type");
    for (s, open) in open_at.iter().enumerate() {
        let mut want = TypeRows::new(1, n);
        want.set_row(0, open.iter().map(|&(t, _)| t));
        assert_eq!(st.station_types.row(s), want.row(0), "station {s} types");
    }
    let demand: BTreeSet<u16> = (0..n as u16)
        .filter(|&t| open_count[t as usize] > 0)
        .collect();
    assert_eq!(st.demand_types, demand, "requested types");
    let mut want = TypeRows::new(1, n);
    want.set_row(0, demand.iter().copied());
    assert_eq!(st.demand_row.row(0), want.row(0), "requested types as bits");
}

/// Runs `steps` steps of the scenario and, every `every` steps, compares
/// both searches with brute force for every robot, empty and (when it
/// carries one) with its bucket. Returns how many searches found a task and
/// how many came back empty.
fn agree(overrides: &[&str], steps: u64, every: u64) -> (usize, usize) {
    let overrides: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    let mut sim = Simulation::new(&builtin(&overrides).expect("scenario"));
    sim.core_mut().check_invariants(false);
    let (mut found, mut empty) = (0, 0);
    // One set of lists for every search, as the allocator keeps its own.
    let mut scratch = Scratch::default();
    for step in 0..=steps {
        if step % every == 0 {
            let (a, world, load) = (sim.alloc(), sim.world(), sim.node_load());
            check_indexes(a, world);
            for i in 0..world.robots.len() {
                let r = RobotId(i as u32);
                let pos = world.robots[i].pos;
                let carrying = world.robots[i].carrying;
                for carried in [None, carrying].into_iter().collect::<BTreeSet<_>>() {
                    let got = pick(a.best_deliver(world, load, pos, carried, &mut scratch));
                    let want = deliver_oracle(a, world, load, r, carried);
                    assert_eq!(
                        got, want,
                        "deliver, step {step}, robot {i}, carried {carried:?}"
                    );
                    let got_r = pick(a.best_refill(world, load, pos, carried, &mut scratch));
                    let want_r = refill_oracle(a, world, load, r, carried);
                    assert_eq!(
                        got_r, want_r,
                        "refill, step {step}, robot {i}, carried {carried:?}"
                    );
                    for g in [got, got_r] {
                        if g.is_some() {
                            found += 1;
                        } else {
                            empty += 1;
                        }
                    }
                }
            }
        }
        sim.step();
    }
    (found, empty)
}

use std::collections::BTreeSet;

#[test]
fn searches_match_brute_force_at_scale_1() {
    let (found, _) = agree(&["duration=100"], 6000, 500);
    assert!(found > 100, "only {found} searches found a task");
}

#[test]
fn searches_match_brute_force_in_a_tiled_world() {
    // 3 × 3 tiles: windows of 1 tile are local for every robot but those in
    // the centre tile, and widen to everything at k = 2.
    let (found, empty) = agree(
        &["world.scale=9", "world.robots=90", "duration=100"],
        3000,
        300,
    );
    assert!(found > 500, "only {found} searches found a task");
    assert!(empty > 0, "no search came back empty");
}

#[test]
fn searches_match_brute_force_with_scarce_stock_and_station_limits() {
    // Little stock, so windows widen often; at most 2 robots per station, so
    // full stations drop out; 0 letters per delivery claims several.
    let (found, empty) = agree(
        &[
            "world.scale=10",
            "world.robots=60",
            "world.initial_inventory=0.05",
            "world.station_robots=2",
            "world.letters_per_delivery=0",
            "world.colors=2",
            "duration=100",
        ],
        3000,
        300,
    );
    assert!(found > 100, "only {found} searches found a task");
    assert!(empty > 0, "no search came back empty");
}
