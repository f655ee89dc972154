//! Path planning over the waypoint graph (docs/model.md).
pub mod astar;
mod estimate;
pub use astar::Planner;
