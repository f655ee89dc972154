//! Kinematic limits with the original's frustration scaling, and the
//! momentum cap on the velocity vector (the driver's decisions are in
//! `sim::decide`).

use glam::DVec2;

/// Kinematic limits and the time step.
#[derive(Debug, Clone, Copy)]
pub struct Kinematics {
    /// Speed cap, u/s.
    pub v_max: f64,
    /// Acceleration cap, u/s².
    pub a_max: f64,
    /// The nominal time step, s (the fixed clock's step, or the events
    /// clock's floor).
    pub dt: f64,
}

impl Kinematics {
    /// Speed and acceleration caps scaled by frustration: max(1 − f, 1/128).
    #[inline]
    pub fn caps(&self, frustration: f64) -> (f64, f64) {
        let k = (1.0 - frustration).max(1.0 / 128.0);
        (self.v_max * k, self.a_max * k)
    }
}

/// The velocity after one step of steering `vel` toward `desired`: the
/// velocity *vector* changes by at most `max_dv` (a_max·dt), so a robot at
/// full speed cannot reverse in one step; it slows, turns and speeds up.
#[inline]
pub fn steer(vel: DVec2, desired: DVec2, max_dv: f64) -> DVec2 {
    let d = desired - vel;
    let l = d.length();
    if l <= max_dv {
        desired
    } else {
        vel + d * (max_dv / l)
    }
}
