//! Path planning and the spatial grid, in isolation.
//!
//! - `next_hop/*`: one `Planner::next_hop` A* search over the default layout
//!   (14 × 22 waypoints) between seeded random node pairs, unloaded and
//!   loaded (loaded robots may not pass storage spots), with no crowding
//!   and with a seeded random crowding load. Each iteration plans one pair,
//!   cycling through 1,024 pairs; `expanded` nodes per search are printed.
//! - `grid/rebuild/N`: `Grid::rebuild` from the robot positions of a
//!   warmed-up simulation with N robots (scaled layout, as in `step`), with
//!   the step's cell size.
//! - `grid/query_*/N`: one neighbour query per robot at the radii the step
//!   uses: collision check (2·r + slack = 9 u), conflict sensing
//!   (evade distance 9.2 u) and the vicinity count (27.6 u).
//!
//! Run: `cargo bench --bench planning -- --warm-up-time 1 --measurement-time 3`

use broth::engine::Engine;
use broth::motion::Grid;
use broth::planning::Planner;
use broth::scenario::{Scenario, builtin};
use broth::sim::Simulation;
use broth::world::{Layout, NodeId};
use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use glam::DVec2;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;

const PAIRS: usize = 1024;

fn pairs(layout: &Layout, rng: &mut ChaCha8Rng) -> Vec<(NodeId, NodeId)> {
    let n = layout.n_nodes() as u32;
    (0..PAIRS)
        .map(|_| {
            loop {
                let (a, b) = (rng.random_range(0..n), rng.random_range(0..n));
                if a != b {
                    break (NodeId(a), NodeId(b));
                }
            }
        })
        .collect()
}

fn next_hop(c: &mut Criterion) {
    let s = Scenario::default();
    let w = s.world().expect("a warehouse scenario");
    let layout = Layout::generate(w).expect("default layout");
    let mut rng = ChaCha8Rng::seed_from_u64(0x5eed);
    let pairs = pairs(&layout, &mut rng);
    let idle = vec![0u16; layout.n_nodes()];
    // About 20 robots' worth of load (each robot counts on two waypoints).
    let mut crowded = vec![0u16; layout.n_nodes()];
    for _ in 0..2 * w.robots {
        crowded[rng.random_range(0..layout.n_nodes())] += 1;
    }
    let mut planner = Planner::new(
        &layout,
        s.planning().expect("a warehouse scenario").crowding_cost,
    );
    let mut g = c.benchmark_group("next_hop");
    for (name, loaded, load) in [
        ("unloaded", false, &idle),
        ("loaded", true, &idle),
        ("unloaded_crowded", false, &crowded),
    ] {
        let before = planner.expanded;
        let mut found = 0usize;
        for &(a, b) in &pairs {
            found += planner
                .next_hop(&layout, a, b, loaded, load, [a, a])
                .is_some() as usize;
        }
        eprintln!(
            "next_hop/{name}: {:.1} nodes expanded per search, {found}/{PAIRS} pairs have a path",
            (planner.expanded - before) as f64 / PAIRS as f64
        );
        let mut k = 0usize;
        g.bench_function(name, |b| {
            b.iter(|| {
                let (a, t) = pairs[k % PAIRS];
                k += 1;
                black_box(planner.next_hop(&layout, a, t, loaded, load, [a, a]))
            })
        });
    }
    g.finish();
}

/// Robot positions after 5 simulated seconds in a world scaled to `robots`,
/// with the map size and the step's grid cell.
fn positions(robots: u32) -> (Vec<DVec2>, f64, f64, f64, Scenario) {
    let s = builtin(&[
        format!("world.robots={robots}"),
        format!("world.scale={}", robots as f64 / 20.0),
    ])
    .expect("scaled built-in scenario");
    let mut sim = Simulation::new(&s);
    sim.core_mut().check_invariants(false);
    for _ in 0..500 {
        sim.step();
    }
    let size = sim.world().layout.size;
    let w = s.world().expect("a warehouse scenario");
    let evade = s.avoidance().evade_distance * w.robot_radius;
    // As in `Simulation::new`: at least one conflict distance, and about
    // two cells per robot.
    let per_robot = (size.width * size.length / (2.0 * w.robots.max(1) as f64)).sqrt();
    let cell = evade
        .max(2.0 * w.robot_radius + 2.0 * w.max_velocity * s.dt())
        .max(per_robot)
        .max(1.0);
    let pos = sim.world().robots.iter().map(|r| r.pos).collect();
    (pos, size.width, size.length, cell, s)
}

/// The neighbour queries the step makes: collision check (2·r + slack),
/// conflict sensing (evade distance) and the vicinity count.
const QUERIES: [&str; 3] = ["query_collision", "query_evade", "query_vicinity"];

/// What the grid benches of one size need, built on first use so that a
/// filter skips the minutes-long warm-up of the 2,000-robot world.
struct GridCase {
    pos: Vec<DVec2>,
    grid: Grid,
    /// Query radii, u, parallel to `QUERIES`.
    radii: [f64; 3],
}

fn grid_case(robots: u32) -> GridCase {
    let (pos, width, length, cell, s) = positions(robots);
    let w = s.world().expect("a warehouse scenario");
    let evade = s.avoidance().evade_distance * w.robot_radius;
    let mut grid = Grid::new(width, length, cell);
    grid.rebuild(pos.iter().copied());
    let radii = [
        2.0 * w.robot_radius + 2.0 * w.max_velocity * s.dt(),
        evade,
        s.avoidance().vicinity * evade,
    ];
    GridCase { pos, grid, radii }
}

fn grid(c: &mut Criterion) {
    let mut g = c.benchmark_group("grid");
    for robots in [20u32, 2_000] {
        let mut case: Option<GridCase> = None;
        g.throughput(Throughput::Elements(robots as u64));
        g.bench_with_input(BenchmarkId::new("rebuild", robots), &robots, |b, &n| {
            let GridCase { pos, grid, .. } = case.get_or_insert_with(|| grid_case(n));
            b.iter(|| grid.rebuild(black_box(&*pos).iter().copied()))
        });
        for (k, name) in QUERIES.into_iter().enumerate() {
            // One query per robot per iteration: the throughput is queries/s.
            g.bench_with_input(BenchmarkId::new(name, robots), &robots, |b, &n| {
                let GridCase { pos, grid, radii } = case.get_or_insert_with(|| grid_case(n));
                let r = radii[k];
                let r2 = r * r;
                b.iter(|| {
                    let mut hits = 0u32;
                    for &p in pos.iter() {
                        grid.for_each_near(p, r, |j| {
                            hits += (pos[j as usize].distance_squared(p) <= r2) as u32
                        });
                    }
                    black_box(hits)
                })
            });
        }
    }
    g.finish();
}

criterion_group!(benches, next_hop, grid);
criterion_main!(benches);
