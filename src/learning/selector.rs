//! The selector strings of `avoidance.selector` and `[[avoidance.groups]]`.

use std::fmt;

/// A selector, as written in a scenario.
#[derive(Debug, Clone, PartialEq)]
pub enum Selector {
    /// Always action K.
    Fixed(u16),
    /// Uniform over the actions at every conflict.
    Random,
    /// At every conflict, action k with probability `weights[k]`
    /// (`individual_mix:p` is weights [p, 1 − p]).
    IndividualMix(Vec<f64>),
    /// round(p · N) robots, chosen by seed, always take action 0; the rest action 1.
    PopulationMix(f64),
    /// Stateless ε-greedy Q-learning with the `[learning]` α and ε.
    QLearning { alpha: f64, epsilon: f64 },
    /// Continuous-time Q-learning (Algorithm 1) with the `[learning]` τ, ε, γ.
    Ctql { tau: f64, epsilon: f64, gamma: f64 },
}

/// The allowed selector strings, for error messages.
pub const ALLOWED: &str = "fixed:K (0 <= K < number of actions), random, individual_mix:p or individual_mix:w0,w1,... \
     (weights >= 0 summing to 1, one per action), population_mix:p (two actions, 0 <= p <= 1), q_learning, ctql, \
     ei_adaptation (q_learning with alpha 0.5, epsilon 0.1), ei_learning (q_learning with alpha 0.05, epsilon 0.02)";

/// Learning parameters a selector string may refer to.
#[derive(Debug, Clone, Copy)]
pub struct LearningDefaults {
    pub alpha: f64,
    pub epsilon: f64,
    pub tau: f64,
    pub gamma: f64,
}

impl Selector {
    /// Parses a selector string for an action set of `n_actions` actions;
    /// `q_learning` and `ctql` take their parameters from `l`.
    pub fn parse_with(s: &str, n_actions: usize, l: LearningDefaults) -> Result<Selector, String> {
        let (name, arg) = match s.split_once(':') {
            Some((n, a)) => (n.trim(), Some(a.trim())),
            None => (s.trim(), None),
        };
        let prob = |a: &str| -> Result<f64, String> {
            let p: f64 = a
                .parse()
                .map_err(|_| format!("`{s}`: `{a}` is not a number; allowed: {ALLOWED}"))?;
            if !(0.0..=1.0).contains(&p) {
                return Err(format!(
                    "`{s}`: p = {p} is out of range; allowed 0 <= p <= 1"
                ));
            }
            Ok(p)
        };
        let need_two = |what: &str| -> Result<(), String> {
            if n_actions != 2 {
                return Err(format!(
                    "`{s}`: {what} needs exactly 2 actions, but the action set has {n_actions}"
                ));
            }
            Ok(())
        };
        match (name, arg) {
            ("fixed", Some(a)) => {
                let k: usize = a.parse().map_err(|_| {
                    format!("`{s}`: `{a}` is not an action index; allowed: {ALLOWED}")
                })?;
                if k >= n_actions {
                    return Err(format!(
                        "`{s}`: action {k} does not exist; the action set has {n_actions} action(s), so K must be in 0..{n_actions}"
                    ));
                }
                Ok(Selector::Fixed(k as u16))
            }
            ("random", None) => Ok(Selector::Random),
            ("individual_mix", Some(a)) if !a.contains(',') => {
                need_two("individual_mix:p")?;
                let p = prob(a)?;
                Ok(Selector::IndividualMix(vec![p, 1.0 - p]))
            }
            ("individual_mix", Some(a)) => {
                let w: Vec<f64> = a
                    .split(',')
                    .map(|x| prob(x.trim()))
                    .collect::<Result<_, _>>()?;
                if w.len() != n_actions {
                    return Err(format!(
                        "`{s}`: {} weights for {n_actions} actions; give one weight per action",
                        w.len()
                    ));
                }
                let sum: f64 = w.iter().sum();
                if (sum - 1.0).abs() > 1e-6 {
                    return Err(format!(
                        "`{s}`: the weights sum to {sum}; they must sum to 1"
                    ));
                }
                Ok(Selector::IndividualMix(w))
            }
            ("population_mix", Some(a)) => {
                need_two("population_mix")?;
                Ok(Selector::PopulationMix(prob(a)?))
            }
            ("q_learning", None) => Ok(Selector::QLearning {
                alpha: l.alpha,
                epsilon: l.epsilon,
            }),
            ("ei_adaptation", None) => Ok(Selector::QLearning {
                alpha: 0.5,
                epsilon: 0.1,
            }),
            ("ei_learning", None) => Ok(Selector::QLearning {
                alpha: 0.05,
                epsilon: 0.02,
            }),
            ("ctql", None) => Ok(Selector::Ctql {
                tau: l.tau,
                epsilon: l.epsilon,
                gamma: l.gamma,
            }),
            _ => Err(format!("unknown selector `{s}`; allowed: {ALLOWED}")),
        }
    }

    /// Parses with the default learning parameters.
    pub fn parse(s: &str, n_actions: usize) -> Result<Selector, String> {
        let d = crate::scenario::LearningParams::default();
        Selector::parse_with(
            s,
            n_actions,
            LearningDefaults {
                alpha: d.alpha,
                epsilon: d.epsilon,
                tau: d.tau,
                gamma: d.gamma,
            },
        )
    }

    /// Does this selector learn (keep Q-values)?
    pub fn learns(&self) -> bool {
        matches!(self, Selector::QLearning { .. } | Selector::Ctql { .. })
    }
}

impl fmt::Display for Selector {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Selector::Fixed(k) => write!(f, "fixed:{k}"),
            Selector::Random => write!(f, "random"),
            Selector::IndividualMix(w) if w.len() == 2 => write!(f, "individual_mix:{}", w[0]),
            Selector::IndividualMix(w) => {
                let s: Vec<String> = w.iter().map(|x| x.to_string()).collect();
                write!(f, "individual_mix:{}", s.join(","))
            }
            Selector::PopulationMix(p) => write!(f, "population_mix:{p}"),
            Selector::QLearning { alpha, epsilon } => {
                write!(f, "q_learning(alpha={alpha}, epsilon={epsilon})")
            }
            Selector::Ctql {
                tau,
                epsilon,
                gamma,
            } => write!(f, "ctql(tau={tau}, epsilon={epsilon}, gamma={gamma})"),
        }
    }
}

/// Parses a selector string; the message says what is allowed.
pub fn parse_selector(s: &str, n_actions: usize) -> Result<Selector, String> {
    Selector::parse(s, n_actions)
}
