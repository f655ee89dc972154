//! Unit tests: rewards on hand-computed cycles, the update rules, and a
//! synthetic two-armed bandit.

use super::reward::{aei_hat, ei};
use super::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn spec(kind: RewardKind, a0: A0Estimator, window: usize) -> RewardSpec {
    RewardSpec { kind, a0, window }
}

const EPS: f64 = 1e-12;

/// Three cycles: action 0 (A=1, P=3, n_a=2), action 1 (A=3, P=1, n_a=1),
/// then action 0 (A=2, P=2, n_a=4). Per-action mean A after the third:
/// action 0 = 1.5, action 1 = 3; all-cycles mean A = 2.
#[test]
fn a0_estimators_on_hand_computed_cycles() {
    let expect = [
        (A0Estimator::Zero, 0.0),
        (A0Estimator::Same, 2.0),
        (A0Estimator::AvgTime, 2.0),
        (A0Estimator::AvgActions, 2.25),
        (A0Estimator::MinActions, 1.5),
        (A0Estimator::MaxActions, 3.0),
    ];
    for (est, a0) in expect {
        let s = spec(RewardKind::Aei, est, 0);
        let mut h = CycleHistory::new(2);
        h.record(&s, 0, 1.0, 3.0, 2);
        h.record(&s, 1, 3.0, 1.0, 1);
        let c = h.record(&s, 0, 2.0, 2.0, 4);
        assert!((c.a0 - a0).abs() < EPS, "{est}: A0 = {}, want {a0}", c.a0);
        let want = (2.0 + 4.0 * a0) / 4.0;
        assert!(
            (c.aei - want).abs() < EPS,
            "{est}: AEI-hat = {}, want {want}",
            c.aei
        );
        assert!(
            (c.cost - want).abs() < EPS,
            "{est}: cost = {}, want {want}",
            c.cost
        );
        assert_eq!(c.ei, 0.5);
    }
}

/// The first cycle's estimators are defined (they include the cycle itself).
#[test]
fn estimators_defined_on_first_cycle() {
    for est in A0Estimator::ALL {
        let mut h = CycleHistory::new(2);
        let c = h.record(&spec(RewardKind::Aei, est, 0), 1, 0.5, 1.5, 3);
        let want = if est == A0Estimator::Zero { 0.0 } else { 0.5 };
        assert_eq!(c.a0, want, "{est}");
        assert!(c.cost.is_finite());
    }
}

#[test]
fn aei_with_zero_equals_ei_exactly() {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let s_ei = spec(RewardKind::Ei, A0Estimator::Zero, 0);
    let s_aei = spec(RewardKind::Aei, A0Estimator::Zero, 0);
    let (mut h1, mut h2) = (CycleHistory::new(2), CycleHistory::new(2));
    for _ in 0..1000 {
        let (k, a, p, n) = (
            rng.random_range(0..2),
            rng.random_range(0.0..5.0),
            rng.random_range(0.0..50.0),
            rng.random_range(0..10),
        );
        let (x, y) = (h1.record(&s_ei, k, a, p, n), h2.record(&s_aei, k, a, p, n));
        assert_eq!(x.cost.to_bits(), y.cost.to_bits());
        assert_eq!(y.aei.to_bits(), ei(a, p).to_bits());
    }
}

/// Averaging over the last W cycles: cost = (mean A + mean Aφ) / (mean A + mean P).
#[test]
fn windowed_cost() {
    let s = spec(RewardKind::Aei, A0Estimator::Same, 2);
    let mut h = CycleHistory::new(1);
    h.record(&s, 0, 1.0, 1.0, 0); // (A, Aφ, P) = (1, 0, 1)
    h.record(&s, 0, 2.0, 2.0, 1); // (2, 2, 2)
    let c = h.record(&s, 0, 3.0, 1.0, 2); // (3, 6, 1); window keeps the last two
    let want = ((2.0 + 3.0) / 2.0 + (2.0 + 6.0) / 2.0) / ((2.0 + 3.0) / 2.0 + (2.0 + 1.0) / 2.0);
    assert!((c.cost - want).abs() < EPS, "{} vs {want}", c.cost);
}

#[test]
fn empty_cycles_cost_nothing() {
    assert_eq!(ei(0.0, 0.0), 0.0);
    assert_eq!(aei_hat(0.0, 0.0, 3, 1.0), 0.0);
}

#[test]
fn q_update_by_hand() {
    assert!((q_update(-0.4, 0.05, -0.2) - (0.95 * -0.4 + 0.05 * -0.2)).abs() < EPS);
}

/// One CTQL update against a hand calculation of the formula in docs/model.md:
/// A = 2, P = 8, τ = 10, n_a = 3, A0 = 1, γ = 0.5, Q = −0.3, max Q = −0.1.
#[test]
fn ctql_update_by_hand() {
    let (a, p, tau, n_a, a0, gamma, q, max_q) =
        (2.0f64, 8.0f64, 10.0f64, 3u32, 1.0f64, 0.5, -0.3, -0.1);
    let rate = 1.0 - (-1.0f64).exp(); // Δ/τ = 1
    let a_w = (1.0 - (-0.2f64).exp()) * 2.0;
    let p_w = (-0.2f64).exp() * (1.0 - (-0.8f64).exp()) * 8.0;
    let phi_w = (1.0 - (-0.2f64).exp()) * 3.0;
    let want = (1.0 - rate) * q + rate * (-(a_w + phi_w) / (a_w + p_w) + gamma * max_q);
    let got = ctql_update(q, max_q, a, p, n_a, a0, tau, gamma);
    assert!((got - want).abs() < EPS, "{got} vs {want}");
    // Spot values of the hand calculation (to 1e-6).
    assert!((rate - 0.632_120_6).abs() < 1e-6);
    assert!((a_w - 0.362_538_5).abs() < 1e-6);
}

/// A′ + P′ = 0 (an empty cycle) leaves Q unchanged instead of dividing by zero.
#[test]
fn ctql_guards_empty_cycle() {
    assert_eq!(ctql_update(-0.7, 0.0, 0.0, 0.0, 5, 2.0, 10.0, 0.0), -0.7);
    assert!(ctql_update(-0.7, 0.0, 0.0, 3.0, 5, 2.0, 10.0, 0.0).is_finite());
}

/// Plays a synthetic two-armed bandit for 2000 pulls: arm 0 has EI ≈ 0.25
/// (A = 1, P ~ U(2, 4)), arm 1 has EI ≈ 0.5 (A = 1, P ~ U(0.5, 1.5)).
/// Returns in how many of 100 seeds the learner ends preferring arm 0.
fn bandit_wins(selector: Selector) -> usize {
    (0..100)
        .filter(|&seed| {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let mut l = Learner::new(
                Policy::for_robot(&selector, false),
                2,
                spec(RewardKind::Ei, A0Estimator::Zero, 0),
            );
            for _ in 0..2000 {
                let k = l.choose(&mut rng).expect("a built-in policy chooses");
                let p = if k == 0 {
                    rng.random_range(2.0..4.0)
                } else {
                    rng.random_range(0.5..1.5)
                };
                l.observe(k, 1.0, p, 0);
            }
            l.q[0] > l.q[1]
        })
        .count()
}

/// Stateless Q-learning with α = 0.05, ε = 0.02 ends preferring the better
/// arm in at least 95 of 100 seeds.
#[test]
fn q_learning_prefers_the_better_arm() {
    let wins = bandit_wins(Selector::QLearning {
        alpha: 0.05,
        epsilon: 0.02,
    });
    assert!(wins >= 95, "the better arm won in only {wins} of 100 seeds");
}

/// CTQL on the same bandit also learns the better arm.
#[test]
fn ctql_prefers_the_better_arm() {
    let wins = bandit_wins(Selector::Ctql {
        tau: 10.0,
        epsilon: 0.02,
        gamma: 0.0,
    });
    assert!(wins >= 95, "the better arm won in only {wins} of 100 seeds");
}

#[test]
fn selector_strings() {
    assert_eq!(Selector::parse("fixed:1", 2), Ok(Selector::Fixed(1)));
    assert!(
        Selector::parse("fixed:2", 2)
            .unwrap_err()
            .to_string()
            .contains("0..2")
    );
    assert_eq!(
        Selector::parse("individual_mix:0.3", 2),
        Ok(Selector::IndividualMix(vec![0.3, 0.7]))
    );
    assert_eq!(
        Selector::parse("individual_mix:0.2,0.3,0.5", 3),
        Ok(Selector::IndividualMix(vec![0.2, 0.3, 0.5]))
    );
    assert!(Selector::parse("individual_mix:0.2,0.3", 3).is_err());
    assert!(
        Selector::parse("individual_mix:0.5,0.6", 2)
            .unwrap_err()
            .to_string()
            .contains("sum")
    );
    assert!(
        Selector::parse("population_mix:1.5", 2)
            .unwrap_err()
            .to_string()
            .contains("0 <= p <= 1")
    );
    assert!(
        Selector::parse("population_mix:0.5", 3)
            .unwrap_err()
            .to_string()
            .contains("exactly 2 actions")
    );
    assert_eq!(
        Selector::parse("ei_adaptation", 2),
        Ok(Selector::QLearning {
            alpha: 0.5,
            epsilon: 0.1
        })
    );
    assert_eq!(
        Selector::parse("ei_learning", 2),
        Ok(Selector::QLearning {
            alpha: 0.05,
            epsilon: 0.02
        })
    );
    assert!(
        Selector::parse("roulette", 2)
            .unwrap_err()
            .to_string()
            .contains("allowed")
    );
}

/// individual_mix:p picks action 0 at a binomial rate.
#[test]
fn individual_mix_rate() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let mut l = Learner::new(
        Policy::IndividualMix(vec![0.3, 0.7]),
        2,
        spec(RewardKind::Ei, A0Estimator::Zero, 0),
    );
    let n = 10_000;
    let zeros = (0..n).filter(|_| l.choose(&mut rng) == Some(0)).count() as f64;
    let sd = (n as f64 * 0.3 * 0.7).sqrt();
    assert!(
        (zeros - 0.3 * n as f64).abs() < 4.0 * sd,
        "{zeros} zeros of {n}"
    );
}

/// An external policy leaves the choice to the caller, and still scores
/// the cycles it is told about (its rewards are the built-in ones).
#[test]
fn an_external_policy_does_not_choose_but_scores_cycles() {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let mut l = Learner::new(
        Policy::for_robot(&Selector::parse("external", 2).unwrap(), false),
        2,
        spec(RewardKind::Ei, A0Estimator::Zero, 0),
    );
    let before = rng.clone().random::<u64>();
    assert_eq!(l.choose(&mut rng), None);
    assert_eq!(rng.random::<u64>(), before, "no number drawn");
    let costs = l.observe(1, 1.0, 3.0, 2);
    assert_eq!(costs.ei, 0.25);
    assert_eq!(l.policy.to_string(), "external");
    assert!(!l.policy.learns());
}

/// A population mix becomes a fixed action per robot, written as `fixed:K`.
#[test]
fn a_population_mix_is_fixed_per_robot() {
    let mix = Selector::PopulationMix(0.5);
    assert_eq!(Policy::for_robot(&mix, true), Policy::Fixed(0));
    assert_eq!(Policy::for_robot(&mix, false).to_string(), "fixed:1");
}
