//! The simulation: the step pipeline over the world, with events and RNG streams.
//!
//! [`Simulation::step`] runs these phases, in order:
//!
//! 1. **sense** — snapshot robot positions into the spatial grid (and stored
//!    buckets when they changed);
//! 2. **decide** — per robot, in id order, reading the snapshot: task stage
//!    timers (pickup, service, queue), avoidance method or waypoint driving,
//!    conflict detection (which opens and closes cycles and asks the
//!    selector for an action); writes each robot's velocity;
//! 3. **move** — in robot-id order against the positions already updated:
//!    refused moves are physical collisions;
//! 4. **allocate** — idle robots get tasks from the greedy allocator;
//! 5. **record** — time accounting and events into the metrics collector;
//!    invariants checked when enabled (always in debug builds).

pub mod events;
mod invariants;
pub mod rng;
mod robot_step;

pub use events::{Cycle, Event};

use crate::allocation::Allocator;
use crate::avoidance::Method;
use crate::avoidance::conflict::ConflictParams;
use crate::learning::{Learner, RewardSpec, Selector};
use crate::metrics::Collector;
use crate::motion::{Grid, Kinematics, MoveCheck, MoveOutcome, try_move};
use crate::planning::Planner;
use crate::scenario::Scenario;
use crate::world::{NodeId, RobotId, World};
use glam::DVec2;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;

/// A run in progress.
pub struct Simulation {
    pub scenario: Scenario,
    pub world: World,
    pub alloc: Allocator,
    pub planner: Planner,
    /// The action set.
    pub methods: Vec<Method>,
    /// One learner per robot.
    pub learners: Vec<Learner>,
    /// Each robot's selector group: index into `avoidance.groups`, or
    /// `groups.len()` for robots on the default selector.
    pub groups: Vec<u32>,
    /// Simulated time at the start of the next step, s.
    pub t: f64,
    /// Steps taken.
    pub steps: u64,
    /// Steps in the whole run.
    pub total_steps: u64,
    pub metrics: Collector,
    /// Events of the current step (drained into the metrics each step).
    pub events: Vec<Event>,
    /// Closed cycles, kept when `keep_cycles` is set.
    pub cycle_log: Vec<Cycle>,
    pub keep_cycles: bool,
    /// Check invariants after every step (default: on in debug builds).
    pub check_invariants: bool,
    kin: Kinematics,
    conflict: ConflictParams,
    robot_grid: Grid,
    bucket_grid: Grid,
    /// Positions of stored buckets, the items of `bucket_grid`.
    stored_pos: Vec<DVec2>,
    buckets_dirty: bool,
    /// Robot positions at the start of the step.
    snapshot: Vec<DVec2>,
    /// Robot positions as moves are applied.
    cur_pos: Vec<DVec2>,
    /// Robots whose last or next waypoint is each node.
    node_load: Vec<u16>,
    rng_words: ChaCha8Rng,
    rng_methods: Vec<ChaCha8Rng>,
    rng_learners: Vec<ChaCha8Rng>,
    scratch_robots: Vec<DVec2>,
    scratch_buckets: Vec<DVec2>,
}

impl Simulation {
    /// Builds the initial state of a run from a validated scenario. It cannot
    /// fail: validation (`scenario::load`) checked everything that could.
    pub fn new(scenario: &Scenario) -> Simulation {
        let seed = scenario.seed;
        let w = &scenario.world;
        // Building the world fails only when the layout does not fit, which
        // validation checks with `world::layout::check_fits`.
        let mut world = World::new(
            w,
            &mut rng::stream(seed, "layout", 0),
            &mut rng::stream(seed, "stock", 0),
        )
        .unwrap_or_else(|e| panic!("a validated world builds (layout::check_fits): {e}"));
        let mut alloc = Allocator::new(&world, w);
        let mut rng_words = rng::stream(seed, "words", 0);
        alloc.stock.open_initial_words(&mut world, &mut rng_words);
        let methods = scenario.avoidance.actions.clone();
        let n = world.robots.len();
        let (learners, groups) = build_learners(scenario, n);
        let planner = Planner::new(&world.layout, scenario.planning.crowding_cost);
        let evade = scenario.avoidance.evade_distance * w.robot_radius;
        let conflict = ConflictParams {
            evade_distance: evade,
            cone_cos: scenario.avoidance.cone_half_angle.cos(),
            vicinity_radius: scenario.avoidance.vicinity * evade,
            stuck_decisions: scenario.avoidance.stuck_decisions,
        };
        let kin = Kinematics {
            v_max: w.max_velocity,
            a_max: w.max_acceleration,
            dt: scenario.dt,
        };
        let size = world.layout.size;
        // Cells at least one conflict distance wide, and about two cells per
        // robot: few cells to clear and sum per rebuild, few items per query.
        let per_robot = (size.width * size.length / (2.0 * w.robots.max(1) as f64)).sqrt();
        let cell = evade
            .max(2.0 * w.robot_radius + 2.0 * w.max_velocity * scenario.dt)
            .max(per_robot)
            .max(1.0);
        let robot_grid = Grid::new(size.width, size.length, cell);
        let bucket_grid = Grid::new(size.width, size.length, cell);
        let total_steps = (scenario.duration / scenario.dt).round() as u64;
        let mut node_load = vec![0u16; world.layout.n_nodes()];
        for r in &world.robots {
            node_load[r.last.idx()] += 1;
        }
        let cur_pos: Vec<DVec2> = world.robots.iter().map(|r| r.pos).collect();
        let metrics = Collector::new(scenario, n, methods.len());
        let sim = Simulation {
            scenario: scenario.clone(),
            world,
            alloc,
            planner,
            methods,
            learners,
            groups,
            t: 0.0,
            steps: 0,
            total_steps,
            metrics,
            events: Vec::new(),
            cycle_log: Vec::new(),
            keep_cycles: false,
            check_invariants: cfg!(debug_assertions),
            kin,
            conflict,
            robot_grid,
            bucket_grid,
            stored_pos: Vec::new(),
            buckets_dirty: true,
            snapshot: cur_pos.clone(),
            cur_pos,
            node_load,
            rng_words,
            rng_methods: (0..n as u64)
                .map(|i| rng::stream(seed, "robot.methods", i))
                .collect(),
            rng_learners: (0..n as u64)
                .map(|i| rng::stream(seed, "robot.learner", i))
                .collect(),
            scratch_robots: Vec::new(),
            scratch_buckets: Vec::new(),
        };
        if sim.check_invariants
            && let Err(e) = sim.check()
        {
            panic!("invariant broken in the initial state: {e}");
        }
        sim
    }

    /// Robots on or heading to each waypoint (what the allocator and the
    /// planner read of the crowd).
    pub fn node_load(&self) -> &[u16] {
        &self.node_load
    }

    /// Has the run reached its duration?
    pub fn finished(&self) -> bool {
        self.steps >= self.total_steps
    }

    /// Runs to the end, calling `progress(steps_done)` now and then.
    pub fn run(&mut self, mut progress: impl FnMut(u64)) {
        while !self.finished() {
            self.step();
            if self.steps.is_multiple_of(1000) {
                progress(self.steps);
            }
        }
        progress(self.steps);
    }

    /// One fixed time step; see the module docs for its phases.
    pub fn step(&mut self) {
        let t = self.t;
        // 1. Sense.
        self.snapshot.copy_from_slice(&self.cur_pos);
        self.robot_grid.rebuild(self.snapshot.iter().copied());
        if self.buckets_dirty {
            self.stored_pos.clear();
            self.stored_pos.extend(
                self.world
                    .buckets
                    .iter()
                    .filter(|b| b.spot.is_some())
                    .map(|b| b.pos),
            );
            self.bucket_grid.rebuild(self.stored_pos.iter().copied());
            self.buckets_dirty = false;
        }
        // 2. Decide.
        for i in 0..self.world.robots.len() {
            self.decide(i, t);
        }
        // 3. Move.
        self.apply_moves(t);
        // 4. Allocate.
        for i in 0..self.world.robots.len() {
            self.maybe_allocate(i, t);
        }
        // 5. Record.
        self.metrics.on_step(&self.world, t, self.kin.dt);
        for e in self.events.drain(..) {
            self.metrics.on_event(&e);
            if let (true, Event::CycleEnd(c)) = (self.keep_cycles, &e) {
                self.cycle_log.push(*c);
            }
        }
        self.steps += 1;
        self.t = self.steps as f64 * self.kin.dt;
        if self.check_invariants
            && let Err(e) = self.check()
        {
            panic!(
                "invariant broken after step {} (t = {:.2} s): {e}",
                self.steps, self.t
            );
        }
    }

    /// Phase 3: moves in robot-id order; a refused move is a collision.
    fn apply_moves(&mut self, t: f64) {
        let w = &self.scenario.world;
        let size = self.world.layout.size;
        let mut preempted = Vec::new();
        for i in 0..self.world.robots.len() {
            let r = &self.world.robots[i];
            if r.vel == DVec2::ZERO {
                continue;
            }
            let to = r.pos + r.vel * self.kin.dt;
            let check = MoveCheck {
                robot_grid: &self.robot_grid,
                robot_pos: &self.cur_pos,
                bucket_grid: &self.bucket_grid,
                stored_pos: &self.stored_pos,
                robot_radius: w.robot_radius,
                bucket_radius: w.bucket_radius,
                width: size.width,
                length: size.length,
                slack: 2.0 * self.kin.v_max * self.kin.dt,
            };
            let outcome = try_move(i, to, r.carrying.is_some(), &check);
            let r = &mut self.world.robots[i];
            match outcome {
                MoveOutcome::Moved => {
                    self.metrics.add_distance(i, r.pos.distance(to), t);
                    r.pos = to;
                    self.cur_pos[i] = to;
                    r.stuck = 0;
                    if let Some(b) = r.carrying {
                        self.world.buckets[b.idx()].pos = to;
                    }
                }
                MoveOutcome::Refused => {
                    r.speed = 0.0;
                    r.vel = DVec2::ZERO;
                    r.blocked_until = t + w.collision_penalty;
                    r.stuck += 1;
                    if r.avoiding() {
                        preempted.push(i);
                    }
                    self.events.push(Event::Collision {
                        robot: RobotId(i as u32),
                        t,
                    });
                }
            }
        }
        for i in preempted {
            self.preempt(i, t);
        }
    }

    /// Sets robot `i`'s next waypoint, keeping the node loads in step.
    fn set_next(&mut self, i: usize, next: Option<NodeId>) {
        let r = &mut self.world.robots[i];
        if let Some(n) = r.next {
            self.node_load[n.idx()] -= 1;
        }
        if let Some(n) = next {
            self.node_load[n.idx()] += 1;
        }
        r.next = next;
    }

    /// Sets robot `i`'s last reached waypoint, keeping the node loads in step.
    fn set_last(&mut self, i: usize, last: NodeId) {
        let r = &mut self.world.robots[i];
        self.node_load[r.last.idx()] -= 1;
        self.node_load[last.idx()] += 1;
        r.last = last;
    }
}

/// One learner per robot: groups first (lowest ids), then the default
/// selector; a population mix is resolved within its group by the
/// `population_mix` stream (round(p · group size) robots on action 0).
/// Validation resolved the selectors against the action set and checked
/// that the groups hold at most the `n` robots.
pub(crate) fn build_learners(s: &Scenario, n: usize) -> (Vec<Learner>, Vec<u32>) {
    let l = &s.learning;
    let n_actions = s.avoidance.actions.len();
    let spec = RewardSpec {
        kind: l.reward,
        a0: l.a0,
        window: l.window as usize,
    };
    let mut plan: Vec<(&Selector, usize)> = s
        .avoidance
        .groups
        .iter()
        .map(|g| (g.selector.selector(), g.robots as usize))
        .collect();
    let in_groups: usize = plan.iter().map(|g| g.1).sum();
    let rest = n
        .checked_sub(in_groups)
        .expect("validation: the group sizes sum to at most world.robots");
    plan.push((s.avoidance.selector.selector(), rest));
    let mut learners = Vec::with_capacity(n);
    let mut groups = Vec::with_capacity(n);
    for (g, (selector, size)) in plan.into_iter().enumerate() {
        let mut chosen = vec![false; size];
        if let Selector::PopulationMix(p) = *selector {
            let mut ids: Vec<usize> = (0..size).collect();
            ids.shuffle(&mut rng::stream(s.seed, "population_mix", g as u64));
            for &k in &ids[..(p * size as f64).round() as usize] {
                chosen[k] = true;
            }
        }
        for &on_zero in &chosen {
            let own = match selector {
                Selector::PopulationMix(_) => Selector::Fixed(if on_zero { 0 } else { 1 }),
                other => other.clone(),
            };
            learners.push(Learner::new(own, n_actions, spec));
            groups.push(g as u32);
        }
    }
    (learners, groups)
}

#[cfg(test)]
mod tests;
