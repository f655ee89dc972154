//! The CPU check the `broth` binary makes first thing (`src/bin/broth/main.rs`),
//! made when the module is imported: a build for x86-64-v3 on an older CPU
//! raises `ImportError` saying how to build for it, instead of stopping the
//! interpreter with an illegal instruction later.

use pyo3::exceptions::PyImportError;
use pyo3::prelude::*;

/// `ImportError` when this CPU cannot run the build.
pub fn check() -> PyResult<()> {
    broth::cpu::supported().map_err(|missing| {
        PyImportError::new_err(format!(
            "this broth was built for x86-64-v3 CPUs (the project's .cargo/config.toml), and this CPU \
             lacks {missing}. Build it for any x86-64 CPU instead (the same results, a little slower):\n  \
             RUSTFLAGS=\"-C target-cpu=x86-64\" pip install ./python"
        ))
    })
}
