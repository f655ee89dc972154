//! Kinematics, the spatial index and physical collisions (DESIGN.md §2, §4).
pub mod collision;
pub mod drive;
pub mod spatial;

pub use collision::{MoveCheck, MoveOutcome, try_move};
pub use drive::{Kinematics, cruise_speed, drive_speed};
pub use spatial::Grid;
