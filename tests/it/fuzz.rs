//! A fuzzed parser: arbitrary bytes, TOML-shaped text and arbitrary
//! `--set KEY=VALUE` overrides fed to scenario loading and validation never
//! panic or hang; every rejection is a message naming where the problem is,
//! and the binary exits with status 2 for it. Bounded: a few seconds.

use super::{TempDir, root};
use broth::scenario::{PARAMS, load_str};
use broth::sweep::SweepPlan;
use proptest::prelude::*;
use proptest::test_runner::{Config, TestRunner};
use std::process::Command;

const LABEL: &str = "fuzz.toml";

/// Loads `text` with `sets` and checks what validation promises.
fn check(text: &str, sets: &[String]) -> Result<(), TestCaseError> {
    match load_str(text, LABEL, sets) {
        Err(e) => {
            let msg = e.to_string();
            prop_assert!(
                !msg.trim().is_empty(),
                "an empty error for {text:?} {sets:?}"
            );
            for line in msg.lines() {
                prop_assert!(
                    line.starts_with(LABEL)
                        || line.starts_with("--set")
                        || line.starts_with("<sweep>"),
                    "error line does not say where: {line:?} (text {text:?}, sets {sets:?})"
                );
            }
        }
        Ok(s) => {
            // What loads must build: the plan, and (when it is small) the layout.
            let plan = SweepPlan::new(&s).map_err(|e| TestCaseError::fail(e.to_string()))?;
            prop_assert!(!plan.is_empty());
            let w = s.world().unwrap();
            if w.scale * w.length * w.width <= 4.0e6 {
                broth::world::Layout::generate(w)
                    .map_err(|e| TestCaseError::fail(format!("loaded but does not build: {e}")))?;
            }
        }
    }
    Ok(())
}

/// A value as written after `=`: numbers at the edges, strings, lists, junk.
fn value() -> impl Strategy<Value = String> {
    let floats = prop::sample::select(vec![
        "0", "-0.0", "1e308", "-1e308", "1e-308", "nan", "inf", "-inf", "1e12", "1e8", "0.001",
        "0.0001", "1000", "1001", "2.5", "3.0", "600", "1e6", "100000", "100001",
    ]);
    prop_oneof![
        floats.prop_map(str::to_string),
        any::<i64>().prop_map(|i| i.to_string()),
        any::<f64>().prop_map(|x| format!("{x:e}")),
        "[a-z_:.0-9 ]{0,12}".prop_map(|s| s),
        "\"[a-z_:.0-9 ,]{0,16}\"".prop_map(|s| s),
        prop::sample::select(vec![
            "best_evade:2",
            "best_evade:2.0",
            " best_evade:1e-9",
            "repel:0",
            "noise:3601",
            "original:1",
            "population_mix:0.5",
            "fixed:9",
            "q_learning",
            "[]",
            "[1, 2, 2]",
            "[\"original\", \"best_evade:0.02\"]",
            "[{robots=1, selector=\"fixed:0\"}]",
            "{}",
            "[[1]]",
            "true",
            "1979-05-27T07:32:00Z",
        ])
        .prop_map(str::to_string),
        any::<String>().prop_map(|s| s.chars().take(20).collect()),
    ]
}

/// A key: every scenario key, sweep axes, tables and typos.
fn key() -> impl Strategy<Value = String> {
    let mut keys: Vec<String> = PARAMS.iter().map(|p| p.key.to_string()).collect();
    keys.extend(
        [
            "sweep.world.robots",
            "sweep.\"world.scale\"",
            "sweep.seed",
            "sweep.avoidance.groups",
            "world",
            "sweep",
            "world.robtos",
            "",
            "a.b.c",
            "seeds",
        ]
        .map(str::to_string),
    );
    prop::sample::select(keys)
}

/// A scenario file made of lines `[table]` and `key = value`.
fn toml_like() -> impl Strategy<Value = String> {
    let line = prop_oneof![
        prop::sample::select(vec![
            "[world]",
            "[avoidance]",
            "[learning]",
            "[sweep]",
            "[[avoidance.groups]]",
            "[planning]",
            "[world.x]"
        ])
        .prop_map(str::to_string),
        (key(), value()).prop_map(|(k, v)| {
            let leaf = k.rsplit('.').next().unwrap_or("").to_string();
            format!("{leaf} = {v}")
        }),
        (key(), value()).prop_map(|(k, v)| format!("\"{k}\" = [{v}, {v}]")),
    ];
    prop::collection::vec(line, 0..12).prop_map(|l| l.join("\n"))
}

fn sets() -> impl Strategy<Value = Vec<String>> {
    prop::collection::vec(
        prop_oneof![
            (key(), value()).prop_map(|(k, v)| format!("{k}={v}")),
            any::<String>().prop_map(|s| s.chars().take(24).collect()),
        ],
        0..4,
    )
}

fn runner(cases: u32) -> TestRunner {
    TestRunner::new(Config {
        cases,
        failure_persistence: None,
        ..Config::default()
    })
}

#[test]
fn arbitrary_bytes_are_rejected_with_a_message() {
    runner(300)
        .run(&prop::collection::vec(any::<u8>(), 0..300), |bytes| {
            check(&String::from_utf8_lossy(&bytes), &[])
        })
        .unwrap();
}

#[test]
fn toml_shaped_files_and_overrides_never_panic() {
    runner(400)
        .run(&(toml_like(), sets()), |(text, sets)| check(&text, &sets))
        .unwrap();
}

/// Overrides of real keys with edge values on the valid default world: the
/// sizes that drive memory are where accepted-but-unbuildable values hid.
#[test]
fn edge_values_of_real_keys_are_accepted_or_bounded() {
    let edges = prop::sample::select(vec![
        "0", "1", "2", "0.5", "1e308", "1e12", "1e8", "1e5", "100000", "1000", "1001", "1e-9",
        "0.005", "-1", "10000", "50",
    ]);
    let real = prop::sample::select(PARAMS.iter().map(|p| p.key).collect::<Vec<_>>());
    let mut ok = 0;
    let mut refused = 0;
    runner(300)
        .run(&prop::collection::vec((real, edges), 1..4), |sets| {
            let sets: Vec<String> = sets.iter().map(|(k, v)| format!("{k}={v}")).collect();
            check("", &sets)
        })
        .unwrap();
    // Both outcomes occur among such overrides, so the property is not vacuous.
    for p in PARAMS {
        for v in ["1", "1e308"] {
            match load_str("", LABEL, &[format!("{}={v}", p.key)]) {
                Ok(_) => ok += 1,
                Err(_) => refused += 1,
            }
        }
    }
    assert!(ok > 0 && refused > 0, "ok {ok}, refused {refused}");
}

#[test]
fn the_binary_exits_2_with_a_message() {
    let tmp = TempDir::new("fuzz-bin");
    let file = tmp.path().join("s.toml");
    runner(12)
        .run(&(toml_like(), sets()), |(text, sets)| {
            std::fs::write(&file, &text).unwrap();
            let mut cmd = Command::new(env!("CARGO_BIN_EXE_broth"));
            cmd.current_dir(root()).arg("validate").arg(&file);
            for s in &sets {
                cmd.arg("--set").arg(s);
            }
            let out = cmd.output().unwrap();
            let err = String::from_utf8_lossy(&out.stderr);
            prop_assert!(!err.contains("panicked"), "{err}");
            match out.status.code() {
                Some(0) => prop_assert!(err.is_empty(), "{err}"),
                Some(2) => prop_assert!(err.starts_with("error: "), "{err}"),
                other => prop_assert!(false, "exit {other:?} for {text:?} {sets:?}: {err}"),
            }
            Ok(())
        })
        .unwrap();
}
