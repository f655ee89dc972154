//! The CPU check the `broth` binary makes first thing (`src/bin/broth/main.rs`),
//! made when the module is imported: a build for x86-64-v3 on an older CPU
//! raises `ImportError` saying how to build for it, instead of stopping the
//! interpreter with an illegal instruction later.

use pyo3::exceptions::PyImportError;
use pyo3::prelude::*;

/// Does this CPU have the extensions the build assumes? Err names the first missing.
#[cfg(all(target_arch = "x86_64", target_feature = "avx2"))]
fn supported() -> Result<(), &'static str> {
    macro_rules! need {
        ($($f:tt),*) => {$(
            if !std::arch::is_x86_feature_detected!($f) {
                return Err($f);
            }
        )*};
    }
    need!("avx", "avx2", "fma", "bmi1", "bmi2", "lzcnt", "movbe");
    Ok(())
}

/// Builds for other targets assume nothing beyond their baseline.
#[cfg(not(all(target_arch = "x86_64", target_feature = "avx2")))]
fn supported() -> Result<(), &'static str> {
    Ok(())
}

/// `ImportError` when this CPU cannot run the build.
pub fn check() -> PyResult<()> {
    supported().map_err(|missing| {
        PyImportError::new_err(format!(
            "this broth was built for x86-64-v3 CPUs (the project's .cargo/config.toml), and this CPU \
             lacks {missing}. Build it for any x86-64 CPU instead (the same results, a little slower):\n  \
             RUSTFLAGS=\"-C target-cpu=x86-64\" pip install ./python"
        ))
    })
}
