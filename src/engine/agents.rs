//! The robots as decision makers: one learner per robot (its policy, its
//! Q-values, its cycle history), its selector group, and the two RNG
//! streams its choices and its methods draw from.

use super::rng::{self, Stream};
use crate::events::{Cycle, Event};
use crate::learning::{Learner, Policy, RewardSpec};
use crate::scenario::Scenario;
use crate::world::RobotId;
use crate::world::robot::OpenCycle;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;

/// Every robot's learner, group and streams, by robot index.
#[derive(Debug, Clone)]
pub struct Agents {
    /// One learner per robot.
    pub learners: Vec<Learner>,
    /// Each robot's selector group: index into `avoidance.groups`, or
    /// `groups.len()` for robots on the default selector.
    pub groups: Vec<u32>,
    /// The stream each robot's avoidance methods draw from.
    pub rng_methods: Vec<ChaCha8Rng>,
    /// The stream each robot's learner chooses with.
    pub rng_learners: Vec<ChaCha8Rng>,
}

impl Agents {
    /// The `n` robots' learners: groups first (lowest ids), then the
    /// default selector; a population mix is resolved within its group by
    /// the population-mix stream (round(p · group size) robots on action
    /// 0). Validation resolved the selectors against the action set and
    /// checked that the groups hold at most the `n` robots.
    pub fn new(s: &Scenario, n: usize) -> Agents {
        let l = s.learning();
        let n_actions = s.avoidance().actions.len();
        let spec = RewardSpec {
            kind: l.reward,
            a0: l.a0,
            window: l.window as usize,
        };
        let mut plan: Vec<_> = (s.avoidance().groups.iter())
            .map(|g| (g.selector.selector(), g.robots as usize))
            .collect();
        let in_groups: usize = plan.iter().map(|g| g.1).sum();
        let rest = n
            .checked_sub(in_groups)
            .expect("validation: the group sizes sum to at most world.robots");
        plan.push((s.avoidance().selector.selector(), rest));
        let mut learners = Vec::with_capacity(n);
        let mut groups = Vec::with_capacity(n);
        for (g, (selector, size)) in plan.into_iter().enumerate() {
            let mut on_zero = vec![false; size];
            if let crate::learning::Selector::PopulationMix(p) = *selector {
                let mut ids: Vec<usize> = (0..size).collect();
                ids.shuffle(&mut rng::stream(s.seed(), Stream::PopulationMix, g as u64));
                for &k in &ids[..(p * size as f64).round() as usize] {
                    on_zero[k] = true;
                }
            }
            for &zero in &on_zero {
                learners.push(Learner::new(
                    Policy::for_robot(selector, zero),
                    n_actions,
                    spec,
                ));
                groups.push(g as u32);
            }
        }
        Agents {
            learners,
            groups,
            rng_methods: rng::per_robot(s.seed(), Stream::RobotMethods, n),
            rng_learners: rng::per_robot(s.seed(), Stream::RobotLearner, n),
        }
    }

    /// Does any robot take its actions from outside the engine?
    pub fn any_external(&self) -> bool {
        self.learners.iter().any(|l| l.policy == Policy::External)
    }

    /// Robot `i`'s built-in choice for a new conflict (None: it comes
    /// from outside).
    pub fn choose(&mut self, i: usize) -> Option<u16> {
        self.learners[i].choose(&mut self.rng_learners[i])
    }
}

/// Closes a robot's open cycle at time `t` (a new conflict, or a collision
/// during a method): its learner observes it and a `CycleEnd` event
/// carries it to the metrics. Returns the closed cycle; nothing happens
/// without an open cycle.
pub fn close_cycle(
    cycle: &mut Option<OpenCycle>,
    robot: RobotId,
    learner: &mut Learner,
    t: f64,
    events: &mut Vec<Event>,
) -> Option<Cycle> {
    let closed = Cycle::close(cycle.take()?, robot, t, learner);
    events.push(Event::CycleEnd(closed));
    Some(closed)
}

/// The cycle a conflict at `t` opens once its action is chosen; its n_a is
/// the number of other robots within the vicinity radius at the conflict.
pub fn open_cycle(t: f64, action: u16, n_a: u32) -> OpenCycle {
    OpenCycle {
        start: t,
        action,
        n_a,
        avoid_end: None,
    }
}
