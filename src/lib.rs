//! broth: a warehouse order-picking simulator after Alphabet Soup, built to
//! study heterogeneous robot swarms.
//!
//! Layering, bottom to top: plain data — `world` (the warehouse: layout,
//! robots, buckets, stations, letters, and its `WorldParams`) and `arena`
//! (the foraging table: its parameters, layout and static geometry) →
//! mechanics (`motion`, `planning`, `allocation`, `avoidance`, `learning`)
//! → `scenario` (files validated into a typed `Scenario`, built from the
//! types below) → `events` (what a step emits) → `metrics` (collectors fed
//! by events) → the engines, `sim` (the warehouse step pipeline and the RNG
//! streams) and `foraging` (the arena's step) → `env` (the closed set of
//! environments behind one interface) → `output` (polars tables, Parquet
//! files, manifest; the only layer that writes files) → `sweep` (plans,
//! runs, summaries) and `render` (pictures and replays). A module imports
//! only modules below it, and no two files import each other
//! (`tests/it/layers.rs` checks both). The command line lives in the `broth`
//! binary (`src/bin/broth/`), not in the library.
//!
//! Glossary: a *conflict* is an imminent collision that starts avoidance; a
//! *cycle* is one (A, P) pair — avoidance time then program time — closed at
//! the next conflict; a *physical collision* is a refused move.

pub mod allocation;
pub mod arena;
pub mod avoidance;
pub mod env;
pub mod events;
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
