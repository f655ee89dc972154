//! Selectors and learners: which avoidance action a robot takes at each
//! conflict (DESIGN.md §7).

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use std::fmt;

/// A selector, as given by `avoidance.selector`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Selector {
    /// Always action K.
    Fixed(u16),
    /// Uniform over the actions at every conflict.
    Random,
}

/// The allowed selector strings, for error messages.
pub const ALLOWED: &str = "fixed:K (0 <= K < number of actions), random";

impl Selector {
    /// Parses a selector string for an action set of `n_actions` actions.
    pub fn parse(s: &str, n_actions: usize) -> Result<Selector, String> {
        let (name, arg) = match s.split_once(':') {
            Some((n, a)) => (n.trim(), Some(a.trim())),
            None => (s.trim(), None),
        };
        match (name, arg) {
            ("fixed", Some(a)) => {
                let k: usize = a.parse().map_err(|_| format!("`{s}`: `{a}` is not an action index; allowed: {ALLOWED}"))?;
                if k >= n_actions {
                    return Err(format!(
                        "`{s}`: action {k} does not exist; the action set has {n_actions} action(s), so K must be in 0..{n_actions}"
                    ));
                }
                Ok(Selector::Fixed(k as u16))
            }
            ("random", None) => Ok(Selector::Random),
            _ => Err(format!("unknown selector `{s}`; allowed: {ALLOWED}")),
        }
    }
}

impl fmt::Display for Selector {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Selector::Fixed(k) => write!(f, "fixed:{k}"),
            Selector::Random => write!(f, "random"),
        }
    }
}

/// Parses a selector string; the message says what is allowed.
pub fn parse_selector(s: &str, n_actions: usize) -> Result<Selector, String> {
    Selector::parse(s, n_actions)
}

/// One robot's decision maker: its selector and what it has learned.
#[derive(Debug, Clone)]
pub struct Learner {
    pub selector: Selector,
    pub n_actions: u16,
}

impl Learner {
    pub fn new(selector: Selector, n_actions: usize) -> Self {
        Learner { selector, n_actions: n_actions as u16 }
    }

    /// Learns from a closed cycle (fixed and random selectors learn nothing).
    pub fn observe(&mut self, cycle: &crate::sim::Cycle) {
        let _ = cycle;
    }

    /// The action for a new conflict.
    pub fn choose(&mut self, rng: &mut ChaCha8Rng) -> u16 {
        match self.selector {
            Selector::Fixed(k) => k,
            Selector::Random => rng.random_range(0..self.n_actions),
        }
    }
}
