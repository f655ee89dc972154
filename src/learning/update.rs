//! The two update rules: stateless Q-learning and continuous-time Q-learning.

/// Stateless Q-learning: Q ← (1 − α)·Q + α·r.
pub fn q_update(q: f64, alpha: f64, reward: f64) -> f64 {
    (1.0 - alpha) * q + alpha * reward
}

/// Continuous-time Q-learning for one cycle (A, P) (the paper's Algorithm 1,
/// §4.3, in our reading; the printed algorithm is garbled in places).
///
/// With Δ = A + P:
/// a = 1 − e^(−Δ/τ); A′ = (1 − e^(−A/τ))·A; P′ = e^(−A/τ)·(1 − e^(−P/τ))·P;
/// Aφ′ = (1 − e^(−A/τ))·n_a·A0;
/// Q ← (1 − a)·Q + a·(−(A′ + Aφ′)/(A′ + P′) + γ·max Q).
///
/// When A′ + P′ = 0 (an empty cycle) the cycle carries no information and Q
/// is returned unchanged.
#[allow(clippy::too_many_arguments)] // The formula's own inputs.
pub fn ctql_update(
    q: f64,
    max_q: f64,
    a: f64,
    p: f64,
    n_a: u32,
    a0: f64,
    tau: f64,
    gamma: f64,
) -> f64 {
    let rate = 1.0 - (-(a + p) / tau).exp();
    let ka = 1.0 - (-a / tau).exp();
    let a_w = ka * a;
    let p_w = (-a / tau).exp() * (1.0 - (-p / tau).exp()) * p;
    let phi_w = ka * n_a as f64 * a0;
    let denom = a_w + p_w;
    if denom <= 0.0 || !denom.is_finite() {
        return q;
    }
    (1.0 - rate) * q + rate * (-(a_w + phi_w) / denom + gamma * max_q)
}
