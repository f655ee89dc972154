//! The build's CPU check: a build for x86-64-v3 (`.cargo/config.toml`)
//! on a CPU without those extensions would stop with an illegal
//! instruction somewhere; the binary and the Python module ask first and
//! say how to build for the CPU instead.

/// Does this CPU have the instruction-set extensions the build assumes
/// (x86-64-v3 on x86-64)? Err names the first one missing.
#[cfg(all(target_arch = "x86_64", target_feature = "avx2"))]
pub fn supported() -> Result<(), &'static str> {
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
pub fn supported() -> Result<(), &'static str> {
    Ok(())
}
