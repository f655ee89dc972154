//! The foraging arena as plain data: its parameters, where the stations,
//! the home corner and the robots' starts are, and the static geometry
//! (walls and station cylinders) that sensors and moves query.
//!
//! It sits below `scenario`, which validates a `[foraging]` table into
//! `ForagingParams` and checks that the layout fits, and below `foraging`,
//! the engine that steps robots through it.

pub mod geometry;
pub mod layout;
pub mod params;

pub use geometry::{Hit, Statics};
pub use params::{ForagingParams, MethodClock};
