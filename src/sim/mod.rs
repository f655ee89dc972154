//! The warehouse engine: the step pipeline over the world, on the engine
//! core (`engine`).
//!
//! A step ([`Engine::advance`] until it returns [`Progress::Stepped`]) runs
//! these phases, in order, each over the parts of the state it needs:
//!
//! 1. **stations** ([`stations`]), in robot-id order — the timed parts of
//!    tasks: pickup and set-down ending, service of letters and bundles;
//! 2. **sense** ([`sense`]) — snapshot robot positions into the spatial grid
//!    (and stored buckets when they changed, so including the pickups and
//!    set-downs of phase 1);
//! 3. **decide** ([`decide`]), per robot, in parallel when the run has
//!    threads — reading only the state as it stands after phase 2 (the
//!    snapshot, node loads, stored buckets): waypoint driving or the running
//!    avoidance method, conflict detection (which closes the open cycle and
//!    declares the conflict); each writes its own robot's velocity, mode
//!    and waypoints and an [`decide::Intent`];
//!
//!    — **decision point 1**: the robots that declared a conflict get their
//!    actions (their learners', or from outside), and their decisions go
//!    on: the cycle opens and the method begins;
//! 4. **apply** — the intents in robot-id order: node loads, service points
//!    taken, events;
//! 5. **move** ([`moves`]) — in robot-id order against the positions already
//!    updated: refused moves are physical collisions;
//!
//!    — **decision point 2** (under `avoidance.collision_rule =
//!    "redeclare"` only): a collision during a method declared a new
//!    conflict; its action is chosen here;
//! 6. **allocate** ([`allocate`]) — idle robots get tasks from the greedy
//!    allocator, in id order;
//! 7. **record** — time accounting and events into the metrics collector;
//!    invariants checked when enabled (always in debug builds).
//!
//! With threads, phases 6 and 7 run beside the building of the next step's
//! robot grid (phase 2's), which reads only the positions they leave alone.
//!
//! Because no decision reads what another wrote in the same step, the
//! result is the same bits for any number of threads.

mod allocate;
mod decide;
mod invariants;
mod loads;
mod moves;
mod sense;
mod stations;

use crate::engine::{Engine, Progress};
pub use crate::events::{Cycle, Event};

use crate::allocation::Allocator;
use crate::avoidance::conflict::ConflictParams;
use crate::avoidance::{CollisionRule, Method, SenseFrame};
use crate::engine::ThreadsError;
use crate::engine::rng::{self, Stream};
use crate::engine::{Core, Observation, Occasion, Request, close_cycle, drain_events, open_cycle};
use crate::learning::Learner;
use crate::metrics::Collector;
use crate::motion::{Kinematics, MoveCheck};
use crate::planning::Planner;
use crate::scenario::{Clock, Scenario, Setting};
use crate::world::{RobotId, World, WorldParams};
use decide::{Agent, Ctx, Horizon, Intent, StepParams, Workspace, decide_one, prepare_move};
use glam::DVec2;
use loads::NodeLoads;
use moves::Moves;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use sense::Spatial;
use stations::{ServiceTimes, Timers};
use std::sync::{Arc, Mutex};

/// The step's [`Ctx`] at time `t` with move-check reach `reach`, borrowing
/// the simulation's fields one by one (so that the robots stay free to be
/// borrowed mutably beside it).
macro_rules! step_ctx {
    ($s:ident, $t:expr, $reach:expr) => {
        ctx(
            $t,
            &$s.params,
            &$s.world.layout,
            &$s.world.stored_at,
            &$s.spatial,
            &$s.table,
            &$s.core.methods,
            $reach,
        )
    };
}

/// Robots per parallel task of the decide phase.
const CHUNK: usize = 64;

/// The longest conflict-scan horizon, in nominal steps.
const MAX_HORIZON_STEPS: f64 = 16.0;

/// A run in progress.
pub struct Simulation {
    /// What is not the warehouse: scenario, actions, agents, clock,
    /// metrics, events, the decision point.
    core: Core,
    /// The scenario's `[world]` table.
    table: WorldParams,
    world: World,
    alloc: Allocator,
    /// Length of the last step taken, s (0 before the first).
    last_dt: f64,
    /// Where the step in progress stands.
    stage: Stage,
    params: StepParams,
    /// The events clock's shortest and longest step, s.
    floor: f64,
    cap: f64,
    times: ServiceTimes,
    spatial: Spatial,
    /// Robot positions as moves are applied.
    cur_pos: Vec<DVec2>,
    /// The robot grid already holds `cur_pos` (built at the end of the
    /// last step, beside the allocate and record phases).
    grid_fresh: bool,
    loads: NodeLoads,
    /// The decisions' scratch space (planner arrays, sensed lists), one per
    /// thread.
    workspaces: Vec<Mutex<Workspace>>,
    /// One intent per robot, reused from step to step.
    intents: Vec<Intent>,
    /// The threads of the decide phase (None: the calling thread only).
    /// Shared so that [`Simulation::run`] can run the whole loop on one of
    /// them while the simulation is borrowed.
    pool: Option<Arc<rayon::ThreadPool>>,
    rng_words: ChaCha8Rng,
}

/// Where a step stands: its phases run in three parts, split at its two
/// decision points (the conflicts of the decide phase; the collisions of
/// the move phase under the redeclare rule).
#[derive(Debug, Clone, Copy, PartialEq)]
enum Stage {
    /// Before phase 1.
    Start,
    /// After phase 3: the conflicts the decisions declared wait for actions.
    Conflicts,
    /// After phase 5: the collisions that declared a conflict wait for
    /// actions; the step ends at `next`.
    Collisions { next: f64 },
}

impl Simulation {
    /// Builds the initial state of a run from a validated scenario of the
    /// warehouse. It cannot fail: validation (`scenario::load`) checked
    /// everything that could.
    ///
    /// # Panics
    /// If the scenario runs in the foraging arena (`Setting::Arena`):
    /// [`crate::env::Environment::new`] builds whichever engine a scenario
    /// names.
    pub fn new(scenario: &Scenario) -> Simulation {
        let seed = scenario.seed();
        let Setting::Warehouse { world: w, planning } = scenario.setting() else {
            panic!(
                "Simulation::new: scenario `{}` runs in the foraging arena; build it with Environment::new or Arena::new",
                scenario.name()
            );
        };
        // Building the world fails only when the layout does not fit, which
        // validation checks with `world::layout::check_fits`.
        let mut world = World::new(
            w,
            &mut rng::stream(seed, Stream::Layout, 0),
            &mut rng::stream(seed, Stream::Stock, 0),
        )
        .unwrap_or_else(|e| panic!("a validated world builds (layout::check_fits): {e}"));
        let mut alloc = Allocator::new(&world, w);
        let mut rng_words = rng::stream(seed, Stream::Words, 0);
        alloc.stock.open_initial_words(&mut world, &mut rng_words);
        let n = world.robots.len();
        let planner = Planner::new(&world.layout, planning.crowding_cost);
        let evade = scenario.avoidance().evade_distance * w.robot_radius;
        let conflict = ConflictParams {
            evade_distance: evade,
            cone_cos: scenario.avoidance().cone_half_angle.cos(),
            vicinity_radius: scenario.avoidance().vicinity * evade,
            stuck_decisions: scenario.avoidance().stuck_decisions,
        };
        // The events clock's floor: the time to cover the arrival distance
        // (a third of the tolerance) at top speed; its cap: 1.8 robot radii
        // at top speed (so that no move can pass through another robot).
        let floor = w.tolerance / 3.0 / w.max_velocity;
        let cap = 1.8 * w.robot_radius / w.max_velocity;
        let (nominal, longest) = match scenario.clock() {
            Clock::Fixed => (scenario.dt(), scenario.dt()),
            Clock::Events => (floor, cap),
        };
        let kin = Kinematics {
            v_max: w.max_velocity,
            a_max: w.max_acceleration,
            dt: nominal,
        };
        let size = world.layout.size;
        // Cells at least one conflict distance wide, and about two cells per
        // robot: few cells to clear and sum per rebuild, few items per query.
        let per_robot = (size.width * size.length / (2.0 * w.robots.max(1) as f64)).sqrt();
        let cell = evade
            .max(2.0 * w.robot_radius + 2.0 * w.max_velocity * longest)
            .max(per_robot)
            .max(1.0);
        // A conflict scan out to half a cell costs about what one out to
        // the evade distance does (at most two cells across either way).
        let horizon = Horizon::new(
            cell / 2.0,
            evade,
            w.max_velocity,
            MAX_HORIZON_STEPS * nominal,
            w.bucket_radius,
        );
        let params = StepParams {
            kin,
            conflict,
            tol: w.tolerance / 3.0,
            robot_radius: w.robot_radius,
            width: size.width,
            length: size.length,
            pickup_time: w.pickup_time,
            horizon,
            rule: scenario.avoidance().collision_rule,
            frame: SenseFrame::new(
                nominal,
                size.width,
                size.length,
                &conflict,
                w.robot_radius,
                w.bucket_radius,
                w.max_velocity,
                w.max_acceleration,
            ),
        };
        let times = ServiceTimes {
            letter: w.letter_time,
            bundle: w.bundle_time,
        };
        let loads = NodeLoads::count(world.layout.n_nodes(), &world.robots);
        let cur_pos: Vec<DVec2> = world.robots.iter().map(|r| r.pos).collect();
        let spatial = Spatial::new(
            size.width,
            size.length,
            cell,
            cur_pos.clone(),
            &world.buckets,
        );
        let mut metrics = Collector::new(scenario, n, scenario.avoidance().actions.len());
        metrics.watch_stations(&world.stations);
        let sim = Simulation {
            core: Core::new(scenario, n, metrics),
            table: w.clone(),
            world,
            alloc,
            last_dt: 0.0,
            stage: Stage::Start,
            params,
            floor,
            cap,
            times,
            spatial,
            cur_pos,
            grid_fresh: false,
            loads,
            workspaces: vec![Mutex::new(Workspace {
                planner,
                robots: Vec::new(),
                buckets: Vec::new(),
            })],
            intents: vec![Intent::default(); n],
            pool: None,
            rng_words,
        };
        if sim.core.check_invariants
            && let Err(e) = sim.check()
        {
            panic!("invariant broken in the initial state: {e}");
        }
        sim
    }

    /// The scenario's `[world]` table, which built this world.
    pub fn table(&self) -> &WorldParams {
        &self.table
    }

    /// The warehouse as it stands between steps.
    pub fn world(&self) -> &World {
        &self.world
    }

    /// The warehouse, to change: for tests and set-ups that place robots
    /// or plant a state (the invariants are checked after the next step).
    pub fn world_mut(&mut self) -> &mut World {
        &mut self.world
    }

    /// The allocator and the stock it indexes.
    pub fn alloc(&self) -> &Allocator {
        &self.alloc
    }

    /// The allocator, to change (for tests of its bookkeeping).
    pub fn alloc_mut(&mut self) -> &mut Allocator {
        &mut self.alloc
    }

    /// The warehouse and the allocator, to change together (for tests that
    /// ask the allocator for a task by hand).
    pub fn parts_mut(&mut self) -> (&mut World, &mut Allocator) {
        (&mut self.world, &mut self.alloc)
    }

    /// Length of the last step taken, s (0 before the first).
    pub fn last_dt(&self) -> f64 {
        self.last_dt
    }

    /// What robot `req.robot`, waiting at a decision point, senses
    /// ([`Observation`]); n_a counts the robots at the start of the step.
    pub fn observe(&self, req: &Request) -> Observation {
        let i = req.robot.idx();
        let r = &self.world.robots[i];
        let radius = self.params.conflict.vicinity_radius;
        let n_a = self.spatial.view().count_within(i, radius);
        let pos = self.spatial.snapshot[i];
        Observation::new(
            req,
            pos,
            r.heading,
            r.conflict_point,
            r.speed,
            r.carrying.is_some(),
            n_a,
        )
    }

    /// Robots on or heading to each waypoint (what the allocator and the
    /// planner read of the crowd).
    pub fn node_load(&self) -> &[u16] {
        &self.loads.0
    }

    /// Runs the decide phase on `threads` threads (1: on the calling thread,
    /// the default). The run's results do not depend on it.
    pub fn set_threads(&mut self, threads: usize) -> Result<(), ThreadsError> {
        if threads == 0 {
            return Err(ThreadsError::None);
        }
        self.pool = if threads == 1 {
            None
        } else {
            Some(Arc::new(
                rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .build()
                    .map_err(|e| ThreadsError::Pool {
                        threads,
                        reason: e.to_string(),
                    })?,
            ))
        };
        let first = self.workspaces[0]
            .get_mut()
            .unwrap_or_else(|e| e.into_inner())
            .clone();
        self.workspaces
            .resize_with(threads, || Mutex::new(first.clone()));
        Ok(())
    }

    /// Threads of the decide phase.
    pub fn threads(&self) -> usize {
        self.pool.as_ref().map_or(1, |p| p.current_num_threads())
    }

    /// Phases 1 to 3; the conflicts declared are filed at the decision
    /// point.
    fn through_decide(&mut self) {
        let t = self.core.t;
        // 1. Stations.
        for i in 0..self.world.robots.len() {
            let r = &self.world.robots[i];
            // The task first: for most robots nothing is due, and then
            // `blocked_until`, elsewhere in the robot's record, is not read.
            if !stations::due(r, t) || t < r.blocked_until {
                continue;
            }
            Timers {
                world: &mut self.world,
                stock: &mut self.alloc.stock,
                rng_words: &mut self.rng_words,
                events: &mut self.core.events,
                stored: &mut self.spatial.stored,
                set_downs: &mut self.spatial.set_downs,
                times: self.times,
            }
            .run(i, t);
        }
        // 2. Sense: after the stations, so that a bucket picked up or set
        // down in phase 1 is where the decisions see it.
        self.spatial.rebuild(&self.cur_pos, !self.grid_fresh);
        self.grid_fresh = false;
        let reset = self.params.horizon.reset_radius();
        (self.spatial).reset_horizons(&mut self.world.robots, reset);
        // 3. Decide.
        self.decide(t);
        for (i, it) in self.intents.iter_mut().enumerate() {
            if it.declared.is_none() {
                continue;
            }
            if let Some((occasion, closed)) = it.declared.take() {
                self.core.decisions.file(Request {
                    robot: RobotId(i as u32),
                    t,
                    occasion,
                    closed,
                });
            }
        }
    }

    /// The chosen methods of the step's conflicts begin (each robot's
    /// decision goes on where it stopped), then phases 4 and 5; the
    /// collisions that declared a conflict are filed at the second
    /// decision point. Returns the time the step ends at.
    fn through_move(&mut self, chosen: &[(Request, u16)]) -> f64 {
        let t = self.core.t;
        if !chosen.is_empty() {
            self.begin_chosen(t, chosen);
        }
        // 4. Apply.
        let World {
            robots, stations, ..
        } = &mut self.world;
        for (r, it) in robots.iter().zip(&mut self.intents) {
            if let Some(before) = it.before.take() {
                self.loads.moved(before, (r.last, r.next));
            }
            if let Some(s) = it.holds.take() {
                stations[s.idx()].service_holder = Some(r.id);
            }
            if !it.events.is_empty() {
                self.core.events.append(&mut it.events);
            }
        }
        // The step's length: the clock's next update, now that every robot
        // has decided; then each velocity follows its target over it.
        let next = self.next_time(t);
        let dt = next - t;
        self.prepare_moves(t, dt);
        // 5. Move.
        let collided = Moves {
            world: &mut self.world,
            cur_pos: &mut self.cur_pos,
            metrics: &mut self.core.metrics,
            events: &mut self.core.events,
        }
        .run(&self.intents, &self.table, t);
        if self.params.rule == CollisionRule::Redeclare {
            for i in collided {
                self.redeclare(i, t);
            }
        }
        next
    }

    /// The chosen methods of the redeclared conflicts are set to begin,
    /// then phases 6 and 7; the clock moves on to `next`.
    fn finish_step(&mut self, chosen: &[(Request, u16)], next: f64) {
        let t = self.core.t;
        let dt = next - t;
        for &(req, action) in chosen {
            self.begin_after_penalty(req.robot.idx(), action, t);
        }
        // 6. Allocate and 7. record. They read no robot position, so with
        // threads the robot grid of the next step's sense phase is built
        // from the positions they leave alone, on another thread meanwhile.
        let core = &mut self.core;
        let closing = Closing {
            world: &mut self.world,
            alloc: &mut self.alloc,
            loads: &self.loads,
            metrics: &mut core.metrics,
            events: &mut core.events,
            cycle_log: &mut core.cycle_log,
            keep_cycles: core.keep_cycles,
        };
        match &self.pool {
            Some(pool) if self.cur_pos.len() > CHUNK => {
                let (spatial, cur_pos) = (&mut self.spatial, &self.cur_pos);
                pool.install(|| rayon::join(|| closing.run(t, dt), || spatial.build_grid(cur_pos)));
                self.grid_fresh = true;
            }
            _ => closing.run(t, dt),
        }
        self.core.steps += 1;
        self.core.t = next;
        self.last_dt = dt;
        if self.core.check_invariants {
            self.core.assert_invariants(self.check());
        }
    }

    /// The time of the next update after `t`: with the fixed clock, the
    /// next multiple of `dt`; with the events clock, the earliest event any
    /// robot has pending ([`decide::next_event`]), but at least the floor
    /// and at most the cap after `t`. Never past the end of the run. (The
    /// warm-up is not an event: the measurement window changes only what
    /// is measured; a step that straddles it is counted from it on.)
    fn next_time(&self, t: f64) -> f64 {
        let end = self.core.scenario.duration();
        let next = match self.core.scenario.clock() {
            Clock::Fixed => (self.core.steps + 1) as f64 * self.core.scenario.dt(),
            Clock::Events => {
                let a_max = self.params.kin.a_max;
                let stations = &self.world.stations;
                let methods = &self.core.methods;
                let e = (self.world.robots.iter())
                    .map(|r| decide::next_event(r, stations, methods, t, a_max))
                    .fold(f64::INFINITY, f64::min);
                (t + self.floor).max(e.min(t + self.cap))
            }
        };
        // A step that would end within rounding of the end ends there.
        if next >= end - 1e-9 { end } else { next }
    }

    /// Once the step's length is known: every velocity follows its target,
    /// and each moving robot's move is checked against the snapshot
    /// (walls, stored buckets, the robots it could touch), on the run's
    /// threads in chunks like the decide phase.
    fn prepare_moves(&mut self, t: f64, dt: f64) {
        let ctx = step_ctx!(self, t, self.params.horizon.reach(dt));
        let (robots, intents) = (&mut self.world.robots, &mut self.intents);
        let chunk = |k: usize, robots: &mut [crate::world::Robot], intents: &mut [Intent]| {
            for (j, (r, it)) in robots.iter_mut().zip(intents).enumerate() {
                prepare_move(&ctx, dt, k * CHUNK + j, r, it);
            }
        };
        match &self.pool {
            Some(pool) if robots.len() > CHUNK => pool.install(|| {
                (robots.par_chunks_mut(CHUNK), intents.par_chunks_mut(CHUNK))
                    .into_par_iter()
                    .enumerate()
                    .for_each(|(k, (r, it))| chunk(k, r, it))
            }),
            _ => {
                for (k, (r, it)) in robots
                    .chunks_mut(CHUNK)
                    .zip(intents.chunks_mut(CHUNK))
                    .enumerate()
                {
                    chunk(k, r, it);
                }
            }
        }
    }

    /// Robot `i` collided while running a method, under the paper's rule:
    /// its cycle closes with A = the whole cycle, and a new conflict is
    /// declared at once, filed at the step's second decision point. The
    /// conflict's point lies ahead of the robot (as for a stuck robot).
    fn redeclare(&mut self, i: usize, t: f64) {
        let r = &mut self.world.robots[i];
        let learner = &mut self.core.agents.learners[i];
        let closed = close_cycle(&mut r.cycle, r.id, learner, t, &mut self.core.events);
        r.conflict_point = r.pos + r.heading * self.params.conflict.evade_distance;
        r.blocker = None;
        self.core.events.push(Event::Conflict { robot: r.id, t });
        self.core.decisions.file(Request {
            robot: r.id,
            t,
            occasion: Occasion::Collision,
            closed,
        });
    }

    /// A redeclared conflict's action is chosen: its cycle opens, with n_a
    /// the robots within the vicinity radius at the start of the step, and
    /// the method starts at the robot's first decision after the penalty
    /// (`Phase::Pending`).
    fn begin_after_penalty(&mut self, i: usize, action: u16, t: f64) {
        let radius = self.params.conflict.vicinity_radius;
        let n_a = self.spatial.view().count_within(i, radius);
        let r = &mut self.world.robots[i];
        r.cycle = Some(open_cycle(t, action, n_a));
        r.mode = crate::world::Mode::Avoidance(crate::world::Active {
            action,
            started: t,
            phase: crate::world::Phase::Pending,
            until: t,
            dir: r.heading,
            frozen: false,
        });
    }

    /// The methods chosen at the first decision point begin: each robot's
    /// decision of phase 3 goes on from where it filed its request, against
    /// the same snapshot (nothing has moved since).
    fn begin_chosen(&mut self, t: f64, chosen: &[(Request, u16)]) {
        let ctx = step_ctx!(self, t, self.params.horizon.reach(self.params.kin.dt));
        let loads = &self.loads.0[..];
        let mut ws = self.workspaces[0].lock().unwrap_or_else(|e| e.into_inner());
        let agents = &mut self.core.agents;
        for &(req, action) in chosen {
            let i = req.robot.idx();
            let agent = Agent {
                i,
                robot: &mut self.world.robots[i],
                learner: &mut agents.learners[i],
                rng_method: &mut agents.rng_methods[i],
            };
            decide::resume(&ctx, loads, agent, &mut ws, &mut self.intents[i], action);
        }
    }

    /// Phase 3: every robot's decision, on the run's threads in chunks of
    /// [`CHUNK`] robots (each chunk with one thread's workspace), or in turn.
    fn decide(&mut self, t: f64) {
        let ctx = step_ctx!(self, t, self.params.horizon.reach(self.params.kin.dt));
        let robots = &mut self.world.robots;
        let loads = &self.loads.0[..];
        let workspaces = &self.workspaces;
        let chunk = |k: usize,
                     robots: &mut [crate::world::Robot],
                     learners: &mut [Learner],
                     rng_m: &mut [ChaCha8Rng],
                     intents: &mut [Intent]| {
            let w = rayon::current_thread_index().unwrap_or(0) % workspaces.len();
            let mut ws = workspaces[w].lock().unwrap_or_else(|e| e.into_inner());
            for (j, robot) in robots.iter_mut().enumerate() {
                let agent = Agent {
                    i: k * CHUNK + j,
                    robot,
                    learner: &mut learners[j],
                    rng_method: &mut rng_m[j],
                };
                decide_one(&ctx, loads, agent, &mut ws, &mut intents[j]);
            }
        };
        let agents = &mut self.core.agents;
        let (learners, rng_m, intents) = (
            &mut agents.learners,
            &mut agents.rng_methods,
            &mut self.intents,
        );
        match &self.pool {
            Some(pool) if robots.len() > CHUNK => pool.install(|| {
                (
                    robots.par_chunks_mut(CHUNK),
                    learners.par_chunks_mut(CHUNK),
                    rng_m.par_chunks_mut(CHUNK),
                    intents.par_chunks_mut(CHUNK),
                )
                    .into_par_iter()
                    .enumerate()
                    .for_each(|(k, (r, l, m, it))| chunk(k, r, l, m, it))
            }),
            _ => {
                for (k, ((r, l), (m, it))) in robots
                    .chunks_mut(CHUNK)
                    .zip(learners.chunks_mut(CHUNK))
                    .zip(rng_m.chunks_mut(CHUNK).zip(intents.chunks_mut(CHUNK)))
                    .enumerate()
                {
                    chunk(k, r, l, m, it);
                }
            }
        }
    }
}

impl Engine for Simulation {
    fn core(&self) -> &Core {
        &self.core
    }

    fn core_mut(&mut self) -> &mut Core {
        &mut self.core
    }

    /// Runs to the end, calling `progress(ms_done)` (milliseconds of
    /// simulated time) now and then.
    ///
    /// With threads, the whole loop runs on one of the pool's threads, which
    /// takes its share of every decide phase and runs the sequential phases
    /// between them: as many busy threads as the run was given, instead of
    /// the pool's plus a calling thread that sleeps and wakes at every step.
    fn run(&mut self, progress: impl FnMut(u64) + Send) {
        match self.pool.clone() {
            Some(pool) => pool.install(|| self.run_here(progress)),
            None => self.run_here(progress),
        }
    }

    /// The step's phases (see the module docs) up to a decision point at
    /// which a robot waits for an action from outside, or to the step's
    /// end.
    fn advance(&mut self) -> Progress {
        loop {
            match self.stage {
                Stage::Start => {
                    self.through_decide();
                    self.stage = Stage::Conflicts;
                }
                Stage::Conflicts => {
                    let core = &mut self.core;
                    if !core.decisions.ready(&mut core.agents) {
                        return Progress::Decide;
                    }
                    let chosen = core.decisions.take();
                    let next = self.through_move(&chosen);
                    self.stage = Stage::Collisions { next };
                }
                Stage::Collisions { next } => {
                    let core = &mut self.core;
                    if !core.decisions.ready(&mut core.agents) {
                        return Progress::Decide;
                    }
                    let chosen = core.decisions.take();
                    self.finish_step(&chosen, next);
                    self.stage = Stage::Start;
                    return Progress::Stepped;
                }
            }
        }
    }
}

/// What every decision and move check of the step at `t` reads, with the
/// move check's reach `reach` (the most a robot moves in the step).
#[allow(clippy::too_many_arguments)]
fn ctx<'a>(
    t: f64,
    params: &'a StepParams,
    layout: &'a crate::world::Layout,
    stored_at: &'a [Option<crate::world::BucketId>],
    spatial: &'a Spatial,
    w: &crate::scenario::WorldParams,
    methods: &'a [Method],
    reach: f64,
) -> Ctx<'a> {
    Ctx {
        t,
        p: params,
        layout,
        stored_at,
        near: spatial.view(),
        check: MoveCheck {
            robot_grid: &spatial.robot_grid,
            robot_pos: &spatial.snapshot,
            bucket_grid: &spatial.stored.index,
            stored_pos: &spatial.stored.pos,
            robot_radius: w.robot_radius,
            bucket_radius: w.bucket_radius,
            width: params.width,
            length: params.length,
            reach,
        },
        methods,
    }
}

/// Phases 6 (allocate) and 7 (record) of a step: what they change.
struct Closing<'a> {
    world: &'a mut World,
    alloc: &'a mut Allocator,
    loads: &'a NodeLoads,
    metrics: &'a mut Collector,
    events: &'a mut Vec<Event>,
    cycle_log: &'a mut Vec<Cycle>,
    keep_cycles: bool,
}

impl Closing<'_> {
    /// Gives the robots that want one a task, then accounts the step's
    /// time (step length `dt`) and its events.
    #[inline(always)]
    fn run(self, t: f64, dt: f64) {
        let world = self.world;
        for i in 0..world.robots.len() {
            if allocate::wants(&world.robots[i], t) {
                allocate::robot(world, self.alloc, self.loads, i, t);
            }
        }
        self.metrics.on_step(world, t, dt);
        drain_events(self.events, self.metrics, self.cycle_log, self.keep_cycles);
    }
}

#[cfg(test)]
mod tests;
