//! Kinematics, the spatial index and physical collisions.
pub mod collision;
pub mod drive;
pub mod spatial;

pub use collision::{MoveCheck, clear_of_walls, clear_of_walls_and_buckets, hits_robot};
pub use drive::{Kinematics, steer};
pub use spatial::{CellLists, Grid};
