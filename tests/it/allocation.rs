//! Allocation: the greedy central allocator on a fresh default world — what a
//! Deliver or Refill task claims, that claims never overlap, and that no
//! Deliver is made when no bucket holds a requested letter.

use super::scenario;
use broth::allocation::Allocator;
use broth::engine::rng;
use broth::scenario::WorldParams;
use broth::sim::Simulation;
use broth::world::{ReqState, RobotId, StationKind, Task, World};
use std::collections::{BTreeMap, BTreeSet};

fn fresh() -> Simulation {
    Simulation::new(&scenario(&[]))
}

/// Checks a Deliver task of robot `r` against the world after the claim.
fn check_deliver(world: &World, alloc: &Allocator, r: RobotId, task: &Task) {
    let Task::Deliver {
        bucket,
        station,
        requests,
        ..
    } = task
    else {
        panic!("robot {r:?}: expected Deliver, got {task:?}")
    };
    assert_eq!(
        world.stations[station.idx()].kind,
        StationKind::Word,
        "deliver to a letter station"
    );
    assert!(!requests.is_empty(), "Deliver with no claimed requests");
    let b = &world.buckets[bucket.idx()];
    assert_eq!(b.reserved_by, Some(r), "bucket not reserved for its robot");
    assert!(b.is_stored(), "bucket to fetch is not stored");
    let mut want: BTreeMap<_, u32> = BTreeMap::new();
    for q in requests {
        let req = &world.requests[q.idx()];
        assert_eq!(
            req.station, *station,
            "request {q:?} belongs to another station"
        );
        assert_eq!(
            req.state,
            ReqState::Claimed(r),
            "request {q:?} not claimed by {r:?}"
        );
        *want.entry(req.ty).or_default() += 1;
        assert!(
            !alloc.stock.is_open(world, *q),
            "claimed request still open in the index"
        );
    }
    for (ty, n) in &want {
        assert!(
            b.holds(*ty) >= *n,
            "bucket holds {} of {ty:?} but {n} were claimed",
            b.holds(*ty)
        );
        assert!(
            !alloc.stock.is_available(world, *ty, *bucket),
            "reserved bucket still available"
        );
    }
    // A delivery claims `letters_per_delivery` letters (1 by default); with
    // 0 it claims every open request at that station the bucket can serve.
    let limit = alloc.est.letters_per_delivery as usize;
    if limit > 0 {
        assert_eq!(requests.len(), limit, "a delivery claims {limit} letter(s)");
        return;
    }
    for w in &world.stations[station.idx()].words {
        for q in &w.letters {
            let req = &world.requests[q.idx()];
            if req.state == ReqState::Open {
                let left = b
                    .holds(req.ty)
                    .saturating_sub(want.get(&req.ty).copied().unwrap_or(0));
                assert_eq!(
                    left, 0,
                    "open request {q:?} of {:?} left unclaimed though the bucket has {left} more",
                    req.ty
                );
            }
        }
    }
}

#[test]
fn idle_robot_gets_a_deliver_task_with_consistent_claims() {
    let mut sim = fresh();
    let r = RobotId(0);
    let before = sim
        .world()
        .stations
        .iter()
        .map(|s| s.assigned)
        .collect::<Vec<_>>();
    let load = sim.node_load().to_vec();
    let (world, alloc) = sim.parts_mut();
    let task = alloc.assign(world, &load, r);
    check_deliver(sim.world(), sim.alloc(), r, &task);
    let Task::Deliver { station, .. } = task else {
        unreachable!()
    };
    assert_eq!(
        sim.world().stations[station.idx()].assigned,
        before[station.idx()] + 1
    );
}

#[test]
fn claims_of_many_robots_never_overlap() {
    let mut sim = fresh();
    let mut buckets = BTreeSet::new();
    let mut requests = BTreeSet::new();
    let mut delivers = 0;
    for i in 0..sim.world().robots.len() {
        let r = RobotId(i as u32);
        let load = sim.node_load().to_vec();
        let (world, alloc) = sim.parts_mut();
        let task = alloc.assign(world, &load, r);
        match &task {
            Task::Deliver {
                bucket,
                requests: qs,
                ..
            } => {
                check_deliver(sim.world(), sim.alloc(), r, &task);
                delivers += 1;
                assert!(
                    buckets.insert(*bucket),
                    "bucket {bucket:?} given to two robots"
                );
                for q in qs {
                    assert!(requests.insert(*q), "request {q:?} claimed twice");
                }
            }
            Task::Refill {
                bucket,
                station,
                bundles,
                ..
            } => {
                assert!(
                    buckets.insert(*bucket),
                    "bucket {bucket:?} given to two robots"
                );
                assert_eq!(
                    sim.world().stations[station.idx()].kind,
                    StationKind::Letter
                );
                assert!(*bundles >= 1);
            }
            Task::Idle => {}
            other => panic!("assign gave {other:?}"),
        }
    }
    assert!(
        delivers >= 10,
        "only {delivers} of 20 robots got a Deliver on a fresh world"
    );
    // Claimed requests in the world are exactly those handed out.
    let claimed: BTreeSet<_> = sim
        .world()
        .requests
        .iter()
        .enumerate()
        .filter(|(_, q)| matches!(q.state, ReqState::Claimed(_)))
        .map(|(i, _)| broth::world::RequestId(i as u32))
        .collect();
    assert_eq!(claimed, requests);
}

/// A fresh world whose buckets are empty, with the allocator built on it.
fn empty_buckets_world() -> (World, Allocator) {
    let w = WorldParams::default();
    let mut world = World::new(
        &w,
        &mut rng::stream(0, rng::Stream::Layout, 0),
        &mut rng::stream(0, rng::Stream::Stock, 0),
    )
    .expect("world");
    for b in &mut world.buckets {
        b.letters.clear();
        b.count = 0;
    }
    // The allocator indexes the (now empty) buckets; then words open and order bundles.
    let mut alloc = Allocator::new(&world, &w);
    alloc
        .stock
        .open_initial_words(&mut world, &mut rng::stream(0, rng::Stream::Words, 0));
    (world, alloc)
}

#[test]
fn no_deliver_when_no_bucket_holds_a_requested_letter() {
    let (mut world, mut alloc) = empty_buckets_world();
    assert!(
        !alloc.stock.demand_types.is_empty(),
        "words opened but nothing is requested"
    );
    assert!(alloc.stock.avail_count.iter().all(|&n| n == 0));
    for i in 0..world.robots.len() {
        let load = vec![0; world.layout.n_nodes()];
        let task = alloc.assign(&mut world, &load, RobotId(i as u32));
        assert!(
            !matches!(task, Task::Deliver { .. }),
            "robot {i} got {task:?} though every bucket is empty"
        );
    }
    assert!(
        world.requests.iter().all(|q| q.state == ReqState::Open),
        "a request was claimed"
    );
}

#[test]
fn empty_buckets_get_refill_tasks_for_the_ordered_bundles() {
    let (mut world, mut alloc) = empty_buckets_world();
    let bundles: u32 = world.stations.iter().map(|s| s.bundles.len() as u32).sum();
    assert!(
        bundles > 0,
        "no bundles ordered though no letter is in stock"
    );
    let load = vec![0; world.layout.n_nodes()];
    let task = alloc.assign(&mut world, &load, RobotId(0));
    let Task::Refill {
        bucket,
        station,
        bundles: n,
        ..
    } = task
    else {
        panic!("expected Refill, got {task:?}")
    };
    let st = &world.stations[station.idx()];
    assert_eq!(st.kind, StationKind::Letter);
    assert!(
        n >= 1 && n <= st.bundles.len() as u32,
        "claimed {n} of {} bundles",
        st.bundles.len()
    );
    assert_eq!(st.bundles_claimed, n);
    assert_eq!(world.buckets[bucket.idx()].reserved_by, Some(RobotId(0)));
    assert!(!alloc.stock.avail_room.contains(&bucket));
    // Letter stations never hold more than their capacity; the rest waits in the backlog.
    let cap = WorldParams::default().letter_station_capacity as usize;
    assert!(world.stations.iter().all(|s| s.bundles.len() <= cap));
}

#[test]
fn store_and_park_spots_are_free_and_distinct() {
    let mut sim = fresh();
    let mut taken = BTreeSet::new();
    for i in 0..5 {
        let (world, alloc) = sim.parts_mut();
        let n = alloc.park_spot(world, RobotId(i)).expect("a free spot");
        assert!(sim.world().is_storage(n));
        assert!(
            sim.world().stored_at[n.idx()].is_none(),
            "parking on a stored bucket"
        );
        assert!(taken.insert(n), "spot {n:?} given twice");
    }
    for i in 5..10 {
        let (world, alloc) = sim.parts_mut();
        let (n, bumped) = alloc.store_spot(world, RobotId(i)).expect("a store spot");
        assert!(
            bumped.is_none(),
            "a parked robot was bumped while free spots remain"
        );
        assert!(sim.world().stored_at[n.idx()].is_none());
        assert!(taken.insert(n), "spot {n:?} given twice");
    }
    assert_eq!(sim.alloc().stock.free_spots.len(), 84 - 68 - 10);
}

/// With `letters_per_delivery = 0` a delivery claims every open request at
/// its station that the bucket can serve.
#[test]
fn unlimited_delivery_claims_everything_the_bucket_serves() {
    let mut sim = Simulation::new(&scenario(&["world.letters_per_delivery=0"]));
    let r = RobotId(0);
    let load = sim.node_load().to_vec();
    let (world, alloc) = sim.parts_mut();
    let task = alloc.assign(world, &load, r);
    check_deliver(sim.world(), sim.alloc(), r, &task);
}
