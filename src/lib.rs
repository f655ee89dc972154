//! broth: a warehouse order-picking simulator after Alphabet Soup, built to
//! study heterogeneous robot swarms.
//!
//! The modules form layers, from plain data (`world`, `arena`) through the
//! mechanics, `scenario`, `events`, `metrics` and the engines (`sim`,
//! `foraging`) up to `env`, `output`, `sweep` and `render`. The order is
//! declared once, in `ARCHITECTURE.md` ("Layers"), and `tests/it/layers.rs`
//! checks every import against it. The command line lives in the `broth`
//! binary (`src/bin/broth/`), not in the library.
//!
//! Glossary: a *conflict* is an imminent collision that starts avoidance; a
//! *cycle* is one (A, P) pair — avoidance time then program time — closed at
//! the next conflict; a *physical collision* is a refused move.

pub mod allocation;
pub mod arena;
pub mod avoidance;
pub mod cpu;
pub mod engine;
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
