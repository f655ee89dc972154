//! One arena robot's record: its pose, its task state, the fixed
//! behaviour at walls and stations, and its conflict cycle. The engine's
//! phases change it; nothing here steps.

use crate::avoidance::Active;
use crate::world::robot::OpenCycle;
use glam::DVec2;

/// A robot's task state (what a conflict returns to).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum State {
    /// Searching for a station by a random walk (LED magenta).
    Wander,
    /// Carrying an item home by the light (LED blue).
    GoHome,
}

/// The fixed behaviour at a wall or a station in the way.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Escape {
    None,
    /// Turning in place toward this heading, rad.
    Turn(f64),
    /// Driving straight on until this time, s.
    Straight(f64),
}

/// One robot.
#[derive(Debug, Clone, PartialEq)]
pub struct Bot {
    pub pos: DVec2,
    /// Heading, rad.
    pub theta: f64,
    /// Linear speed along the heading, cm/s (never negative).
    pub speed: f64,
    pub state: State,
    /// The method running while resolving a conflict (LED red).
    pub avoiding: Option<Active>,
    pub escape: Escape,
    /// Wandering heading, rad, and when it next changes, s.
    pub wander_heading: f64,
    pub next_turn: f64,
    /// Standing still after a bumper hit until this time, s.
    pub blocked_until: f64,
    /// Refused moves in a row.
    pub stuck: u32,
    pub cycle: Option<OpenCycle>,
    /// Where the conflict was, and the robot that caused it.
    pub conflict_point: DVec2,
    pub blocker: Option<usize>,
}

impl Bot {
    /// Unit heading vector.
    pub fn heading(&self) -> DVec2 {
        DVec2::from_angle(self.theta)
    }

    /// Is it carrying an item (on its way home)?
    pub fn carrying(&self) -> bool {
        self.state == State::GoHome
    }
}
