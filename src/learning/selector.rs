//! The selector strings of `avoidance.selector` and `[[avoidance.groups]]`: their
//! closed set of names, the parser, and the scenario's typed form `SelectorSpec`.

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
    /// Chosen outside the engine: at every conflict the run stops and a
    /// caller (the Python environment) gives the action.
    External,
}

/// The closed set of selector names.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Name {
    Fixed,
    Random,
    IndividualMix,
    PopulationMix,
    QLearning,
    Ctql,
    EiAdaptation,
    EiLearning,
    External,
}

/// Each selector name with its text and what follows it in the allowed
/// list; the parser and the allowed list read this table.
const NAMES: [(Name, &str, &str); 9] = [
    (Name::Fixed, "fixed", ":K (0 <= K < number of actions)"),
    (Name::Random, "random", ""),
    (
        Name::IndividualMix,
        "individual_mix",
        ":p or :w0,w1,... (weights >= 0 summing to 1, one per action)",
    ),
    (
        Name::PopulationMix,
        "population_mix",
        ":p (two actions, 0 <= p <= 1)",
    ),
    (Name::QLearning, "q_learning", ""),
    (Name::Ctql, "ctql", ""),
    (
        Name::EiAdaptation,
        "ei_adaptation",
        " (q_learning with alpha 0.5, epsilon 0.1)",
    ),
    (
        Name::EiLearning,
        "ei_learning",
        " (q_learning with alpha 0.05, epsilon 0.02)",
    ),
    (
        Name::External,
        "external",
        " (the run stops at each conflict for an action from the program driving it)",
    ),
];

/// The allowed selector strings, for error messages.
pub fn allowed() -> String {
    let forms: Vec<String> = NAMES
        .iter()
        .map(|(_, name, rest)| format!("{name}{rest}"))
        .collect();
    forms.join(", ")
}

/// Why a selector string is refused; each message quotes the string.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SelectorError {
    /// No selector has this name.
    #[error("unknown selector `{text}`; allowed: {allowed}", allowed = allowed())]
    Unknown { text: String },
    /// The name is known but what follows it is not its form.
    #[error("`{text}`: expected `{form}`; allowed: {allowed}", allowed = allowed())]
    Form { text: String, form: String },
    /// A probability or weight that is no number.
    #[error("`{text}`: `{arg}` is not a number; allowed: {allowed}", allowed = allowed())]
    NotANumber { text: String, arg: String },
    /// A probability or weight outside [0, 1].
    #[error("`{text}`: p = {p} is out of range; allowed 0 <= p <= 1")]
    OutOfRange { text: String, p: f64 },
    /// A two-action selector for an action set of another size.
    #[error("`{text}`: {what} needs exactly 2 actions, but the action set has {n_actions}")]
    NeedsTwo {
        text: String,
        what: &'static str,
        n_actions: usize,
    },
    /// `fixed:K` with a K that is no index.
    #[error("`{text}`: `{arg}` is not an action index; allowed: {allowed}", allowed = allowed())]
    NotAnIndex { text: String, arg: String },
    /// `fixed:K` beyond the action set.
    #[error(
        "`{text}`: action {k} does not exist; the action set has {n_actions} action(s), so K must be in 0..{n_actions}"
    )]
    NoSuchAction {
        text: String,
        k: usize,
        n_actions: usize,
    },
    /// Weights not one per action.
    #[error("`{text}`: {given} weights for {n_actions} actions; give one weight per action")]
    WeightCount {
        text: String,
        given: usize,
        n_actions: usize,
    },
    /// Weights that do not sum to 1.
    #[error("`{text}`: the weights sum to {sum}; they must sum to 1")]
    WeightSum { text: String, sum: f64 },
}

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
    pub fn parse_with(
        s: &str,
        n_actions: usize,
        l: LearningDefaults,
    ) -> Result<Selector, SelectorError> {
        let text = || s.to_string();
        let (name, arg) = match s.split_once(':') {
            Some((n, a)) => (n.trim(), Some(a.trim())),
            None => (s.trim(), None),
        };
        let prob = |a: &str| -> Result<f64, SelectorError> {
            let p: f64 = a.parse().map_err(|_| SelectorError::NotANumber {
                text: text(),
                arg: a.to_string(),
            })?;
            if !(0.0..=1.0).contains(&p) {
                return Err(SelectorError::OutOfRange { text: text(), p });
            }
            Ok(p)
        };
        let need_two = |what: &'static str| -> Result<(), SelectorError> {
            if n_actions != 2 {
                return Err(SelectorError::NeedsTwo {
                    text: text(),
                    what,
                    n_actions,
                });
            }
            Ok(())
        };
        let Some(&(which, _, rest)) = NAMES.iter().find(|e| e.1 == name) else {
            return Err(SelectorError::Unknown { text: text() });
        };
        let unexpected = || {
            let form = if rest.starts_with(':') {
                format!("{name}{}", rest.split(' ').next().unwrap_or(rest))
            } else {
                name.to_string()
            };
            SelectorError::Form { text: text(), form }
        };
        match (which, arg) {
            (Name::Fixed, Some(a)) => {
                let k: usize = a.parse().map_err(|_| SelectorError::NotAnIndex {
                    text: text(),
                    arg: a.to_string(),
                })?;
                if k >= n_actions {
                    return Err(SelectorError::NoSuchAction {
                        text: text(),
                        k,
                        n_actions,
                    });
                }
                Ok(Selector::Fixed(k as u16))
            }
            (Name::Random, None) => Ok(Selector::Random),
            (Name::IndividualMix, Some(a)) if !a.contains(',') => {
                need_two("individual_mix:p")?;
                let p = prob(a)?;
                Ok(Selector::IndividualMix(vec![p, 1.0 - p]))
            }
            (Name::IndividualMix, Some(a)) => {
                let w: Vec<f64> = a
                    .split(',')
                    .map(|x| prob(x.trim()))
                    .collect::<Result<_, _>>()?;
                if w.len() != n_actions {
                    return Err(SelectorError::WeightCount {
                        text: text(),
                        given: w.len(),
                        n_actions,
                    });
                }
                let sum: f64 = w.iter().sum();
                if (sum - 1.0).abs() > 1e-6 {
                    return Err(SelectorError::WeightSum { text: text(), sum });
                }
                Ok(Selector::IndividualMix(w))
            }
            (Name::PopulationMix, Some(a)) => {
                need_two("population_mix")?;
                Ok(Selector::PopulationMix(prob(a)?))
            }
            (Name::QLearning, None) => Ok(Selector::QLearning {
                alpha: l.alpha,
                epsilon: l.epsilon,
            }),
            (Name::Ctql, None) => Ok(Selector::Ctql {
                tau: l.tau,
                epsilon: l.epsilon,
                gamma: l.gamma,
            }),
            (Name::EiAdaptation, None) => Ok(Selector::QLearning {
                alpha: 0.5,
                epsilon: 0.1,
            }),
            (Name::EiLearning, None) => Ok(Selector::QLearning {
                alpha: 0.05,
                epsilon: 0.02,
            }),
            (Name::External, None) => Ok(Selector::External),
            _ => Err(unexpected()),
        }
    }

    /// Parses with the default learning parameters.
    pub fn parse(s: &str, n_actions: usize) -> Result<Selector, SelectorError> {
        let l = super::LearningParams::default().selector_params();
        Selector::parse_with(s, n_actions, l)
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
            Selector::External => write!(f, "external"),
        }
    }
}

/// A selector as a scenario gives it: its text (trimmed, as written: the
/// scenario's value, its table column and its sweep folder name) and what it
/// resolves to for the scenario's action set and `[learning]` parameters.
/// Scenario validation builds it, so it is always consistent with them.
#[derive(Debug, Clone, PartialEq)]
pub struct SelectorSpec {
    text: String,
    selector: Selector,
}

impl SelectorSpec {
    /// Parses a selector string for `n_actions` actions and the learning
    /// parameters `l`; scenario validation files the error under the key.
    pub fn parse(
        text: &str,
        n_actions: usize,
        l: LearningDefaults,
    ) -> Result<SelectorSpec, SelectorError> {
        let text = text.trim();
        Ok(SelectorSpec {
            text: text.to_string(),
            selector: Selector::parse_with(text, n_actions, l)?,
        })
    }

    /// The text as written, trimmed, e.g. `population_mix:0.5`.
    pub fn text(&self) -> &str {
        &self.text
    }

    /// What the selector resolves to.
    pub fn selector(&self) -> &Selector {
        &self.selector
    }
}

impl Default for SelectorSpec {
    /// `fixed:0`: every robot on the first action.
    fn default() -> Self {
        SelectorSpec {
            text: "fixed:0".to_string(),
            selector: Selector::Fixed(0),
        }
    }
}

impl fmt::Display for SelectorSpec {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.text)
    }
}

/// A selector serialises as its text.
impl serde::Serialize for SelectorSpec {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.serialize_str(&self.text)
    }
}
