//! broth: a warehouse order-picking simulator after Alphabet Soup, built to
//! study heterogeneous robot swarms.
//!
//! Layering, bottom to top: `scenario` (validated parameters) → `world`
//! (plain data: layout, robots, buckets, stations, letters) → mechanics
//! (`motion`, `planning`, `allocation`, `avoidance`, `learning`) → `events`
//! (what the step emits) → `metrics` (collectors fed by events) → `sim` (the
//! step pipeline and RNG streams, which feeds its events to the metrics) →
//! `output` (polars tables, Parquet files, manifest; the only layer that
//! writes files) → `sweep` (plans, runs, summaries). The command line lives in
//! the `broth` binary (`src/bin/broth/`), not in the library.
//!
//! Glossary: a *conflict* is an imminent collision that starts avoidance; a
//! *cycle* is one (A, P) pair — avoidance time then program time — closed at
//! the next conflict; a *physical collision* is a refused move.

pub mod allocation;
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
