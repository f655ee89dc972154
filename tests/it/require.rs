//! What a test needs from the machine beyond Rust (a browser, a Slurm
//! cluster, GNU parallel, `/proc`, a tmpfs mount): without it the test
//! skips and says so where a plain `cargo test` shows it; with
//! `BROTH_REQUIRE_<NAME>=1` (`.ci/run` sets them) it fails instead.
//!
//! The notice is written to the process's standard error through
//! `std::io::stderr()` itself: libtest captures only the `print!` and
//! `eprint!` macros of a test's thread, so a notice sent with `eprintln!`
//! inside a passing test is never seen, while this one shows between the
//! `test … ok` lines.

use std::io::Write;

/// The test cannot run here for `why`: a panic when `BROTH_REQUIRE_{name}=1`,
/// else a `SKIPPED` line on the terminal. The caller then returns.
pub fn missing(name: &str, why: &str) {
    let var = format!("BROTH_REQUIRE_{name}");
    if required(&var) {
        panic!("{why} ({var}=1 requires it)");
    }
    let thread = std::thread::current();
    let test = thread.name().unwrap_or("a test");
    let _ = writeln!(
        std::io::stderr(),
        "SKIPPED {test}: {why}; set {var}=1 to make this a failure"
    );
}

/// Whether the switch `var` is on (`1`).
fn required(var: &str) -> bool {
    std::env::var(var).is_ok_and(|v| v == "1")
}
