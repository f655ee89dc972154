//! broth: a warehouse order-picking simulator after Alphabet Soup, built to
//! study heterogeneous robot swarms.
//!
//! Layering, bottom to top: `scenario` (validated parameters) → `world`
//! (plain data: layout, robots, buckets, stations, letters) → mechanics
//! (`motion`, `planning`, `allocation`, `avoidance`, `learning`) → `sim` (the
//! step pipeline, events, RNG streams) → `metrics` (collectors fed by events)
//! → `output` (Parquet tables, manifest; the only layer that writes files) →
//! `cli` (the `broth` binary).
//!
//! Glossary: a *conflict* is an imminent collision that starts avoidance; a
//! *cycle* is one (A, P) pair — avoidance time then program time — closed at
//! the next conflict; a *physical collision* is a refused move.

pub mod allocation;
pub mod avoidance;
pub mod cli;
pub mod env;
pub mod foraging;
pub mod learning;
pub mod metrics;
pub mod motion;
pub mod output;
pub mod planning;
pub mod render;
pub mod scenario;
pub mod sim;
pub mod sweep;
pub mod world;
