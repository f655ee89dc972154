//! The integration test binary: one binary so that the crate is linked once.
//! The modules live in `tests/it/`; see `tests/it/mod.rs` for what goes where.

mod it;
