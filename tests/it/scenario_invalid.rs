//! Every file in `scenarios/invalid/` must fail to load with the message and line its header promises.
//!
//! Each file starts with `# expect: SUBSTRING` (matched against `KEY: MESSAGE`,
//! the error without its file and position) and usually `# line: N`. There is
//! one test per file so that a failure names the file; `every_file_has_a_test`
//! keeps the list below in step with the directory.

use broth::scenario::{ScenarioError, load};
use std::path::{Path, PathBuf};

fn invalid_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/invalid")
}

/// The `# expect:` substring and the optional `# line:` of a file's header.
fn header(text: &str) -> (Option<String>, Option<usize>) {
    let mut expect = None;
    let mut line = None;
    for l in text.lines().take_while(|l| l.starts_with('#')) {
        if let Some(e) = l.strip_prefix("# expect:") {
            expect = Some(e.trim().to_string());
        } else if let Some(n) = l.strip_prefix("# line:") {
            line = n.trim().parse().ok();
        }
    }
    (expect, line)
}

fn check(name: &str) {
    let path = invalid_dir().join(name);
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{name}: {e}"));
    let (expect, line) = header(&text);
    let expect = expect.unwrap_or_else(|| panic!("{name}: no `# expect:` line"));
    let errors = match load(&path, &[]) {
        Ok(_) => panic!("{name}: loaded without error, expected `{expect}`"),
        Err(e) => e,
    };
    let describe = |e: &ScenarioError| {
        if e.key().is_empty() {
            e.message()
        } else {
            format!("{}: {}", e.key(), e.message())
        }
    };
    let found = errors.0.iter().find(|e| describe(e).contains(&expect));
    let Some(found) = found else {
        panic!("{name}: no error contains `{expect}`; got:\n{errors}");
    };
    assert_eq!(
        found.file(),
        path.display().to_string(),
        "{name}: file label"
    );
    if let Some(line) = line {
        assert_eq!(found.line(), Some(line), "{name}: line of `{found}`");
    }
}

macro_rules! invalid_files {
    ($($test:ident => $file:literal,)*) => {
        $(#[test] fn $test() { check($file); })*
        const FILES: &[&str] = &[$($file),*];
    };
}

invalid_files! {
    unknown_key => "unknown_key.toml",
    unknown_table => "unknown_table.toml",
    wrong_type => "wrong_type.toml",
    out_of_range => "out_of_range.toml",
    warmup_after_duration => "warmup_after_duration.toml",
    malformed => "malformed.toml",
    bad_method => "bad_method.toml",
    bad_selector => "bad_selector.toml",
    // The next two depend on `world::layout::check_fits`, which must say
    // "storage spots" for too many buckets and name "robots" for too many robots.
    too_many_buckets => "too_many_buckets.toml",
    too_many_robots => "too_many_robots.toml",
    no_stations => "no_stations.toml",
    group_unknown_key => "group_unknown_key.toml",
    groups_too_many_robots => "groups_too_many_robots.toml",
    bad_group_selector => "bad_group_selector.toml",
    bad_method_clock => "bad_method_clock.toml",
}

#[test]
fn every_file_has_a_test() {
    let mut on_disk: Vec<String> = std::fs::read_dir(invalid_dir())
        .expect("scenarios/invalid exists")
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".toml"))
        .collect();
    on_disk.sort();
    let mut listed: Vec<String> = FILES.iter().map(|s| s.to_string()).collect();
    listed.sort();
    assert_eq!(
        on_disk, listed,
        "scenarios/invalid/ and the list in tests/it/scenario_invalid.rs differ"
    );
}
