//! CLI: the `broth` binary end to end — `run --json` (and the measures it
//! shares with the runs table), `run --out` files and the refusal to
//! overwrite, `validate`, `defaults`, and the exit status and message of bad
//! `--set` values (0 ok, 2 bad input).

use super::{TempDir, broth, root};
use broth::output::read_parquet;
use std::path::Path;
use std::process::Output;

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

fn run_out(dir: &Path, extra: &[&str]) -> Output {
    let mut args = vec![
        "run",
        "--set",
        "duration=10",
        "--out",
        dir.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    broth(&args)
}

#[test]
fn run_json_prints_one_object() {
    let out = broth(&["run", "--json", "--set", "duration=30"]);
    assert!(out.status.success(), "stderr: {}", text(&out.stderr));
    let stdout = text(&out.stdout);
    assert_eq!(
        stdout.trim().lines().count(),
        1,
        "stdout is not one line: {stdout}"
    );
    let v: serde_json::Value =
        serde_json::from_str(stdout.trim()).unwrap_or_else(|e| panic!("not JSON ({e}): {stdout}"));
    let obj = v.as_object().expect("a JSON object");
    for k in [
        "letters_placed",
        "words_completed",
        "collisions",
        "conflicts",
        "coordination_overhead",
        "sim_seconds_per_wall_second",
    ] {
        let x = obj
            .get(k)
            .unwrap_or_else(|| panic!("key {k} missing from {stdout}"));
        assert!(x.is_number(), "{k} = {x} is not a number");
        assert!(x.as_f64().unwrap() >= 0.0, "{k} = {x} is negative");
    }
    assert!(
        obj["letters_placed"].as_u64().is_some(),
        "letters_placed is not an integer"
    );
    assert_eq!(obj["duration"].as_f64(), Some(30.0));
}

/// The evasion, bucket and station measures of a short default run, in
/// `--json` and in the runs table: shares in [0, 1], and the bucket counts
/// and times agreeing with the other counts of the run.
#[test]
fn run_json_and_runs_table_have_the_evasion_bucket_and_station_measures() {
    let tmp = TempDir::new("cli-measures");
    let dir = tmp.path().join("run");
    let out = broth(&[
        "run",
        "--json",
        "--set",
        "duration=60",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "stderr: {}", text(&out.stderr));
    let stdout = text(&out.stdout);
    let v: serde_json::Value =
        serde_json::from_str(stdout.trim()).unwrap_or_else(|e| panic!("not JSON ({e}): {stdout}"));
    let num = |k: &str| {
        v[k].as_f64()
            .unwrap_or_else(|| panic!("{k} is not a number in {stdout}"))
    };
    let count = |k: &str| {
        v[k].as_i64()
            .unwrap_or_else(|| panic!("{k} is not an integer in {stdout}"))
    };
    assert_eq!(num("warmup"), 0.0);
    for k in [
        "time_evading_share",
        "letter_station_idle",
        "word_station_idle",
    ] {
        let x = num(k);
        assert!((0.0..=1.0).contains(&x), "{k} = {x}");
    }
    let runs = read_parquet(&dir.join("runs.parquet")).expect("runs.parquet");
    let robots = match broth::output::frame::value(&runs, "world.robots", 0) {
        Some(broth::output::Value::I64(n)) => n,
        other => panic!("world.robots = {other:?}"),
    };
    // No robot starts loaded and each carries one bucket at most, so over
    // the whole run the pickups exceed the set-downs by the buckets still
    // carried; every set-down ends a store task, and letters come only
    // from buckets lifted.
    let (up, down) = (count("bucket_pickups"), count("bucket_setdowns"));
    assert!(
        down <= up && up <= down + robots,
        "{up} pickups, {down} set-downs"
    );
    assert_eq!(down, count("tasks_store"));
    assert!(count("letters_placed") == 0 || up > 0, "{stdout}");
    // Evasion is the avoidance time plus some of the blocked time.
    let robot_time = robots as f64 * num("duration");
    let evading = num("time_evading_share") * robot_time;
    assert!(
        evading >= num("time_avoidance") - 1e-9
            && evading <= num("time_avoidance") + num("time_blocked") + 1e-6,
        "{evading} s evading: {stdout}"
    );
    // The runs table has the columns, with the values printed.
    for k in [
        "time_evading_share",
        "bucket_pickups",
        "bucket_setdowns",
        "letter_station_idle",
        "word_station_idle",
    ] {
        let cell = broth::output::frame::value(&runs, k, 0)
            .unwrap_or_else(|| panic!("the runs table lacks {k}"));
        // serde_json reads a printed float to within one unit in the last
        // place (its exact parser is a feature this crate does not use).
        match (cell.to_json().as_f64(), v[k].as_f64()) {
            (Some(a), Some(b)) if !cell.to_json().is_i64() => {
                assert!((a - b).abs() <= 1e-15 * a.abs().max(1.0), "{k}: {a} vs {b}")
            }
            _ => assert_eq!(cell.to_json(), v[k], "{k}"),
        }
    }
}

#[test]
fn run_out_writes_tables_and_refuses_to_overwrite() {
    let tmp = TempDir::new("cli-out");
    let dir = tmp.path().join("run");
    let out = run_out(&dir, &[]);
    assert!(out.status.success(), "stderr: {}", text(&out.stderr));
    let runs = read_parquet(&dir.join("runs.parquet")).expect("runs.parquet");
    let robots = read_parquet(&dir.join("robots.parquet")).expect("robots.parquet");
    assert_eq!(runs.height(), 1);
    assert_eq!(robots.height(), 20);
    let manifest: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.join("manifest.json")).expect("manifest.json"),
    )
    .expect("manifest is JSON");
    assert!(manifest.is_object());
    let files = ["runs.parquet", "robots.parquet", "manifest.json"];
    let snapshot = |d: &Path| {
        files
            .iter()
            .map(|f| {
                let p = d.join(f);
                (
                    std::fs::read(&p).unwrap(),
                    std::fs::metadata(&p).unwrap().modified().unwrap(),
                )
            })
            .collect::<Vec<_>>()
    };
    let before = snapshot(&dir);
    std::thread::sleep(std::time::Duration::from_millis(20));
    // Again, with another seed so that an overwrite would change the bytes.
    let again = run_out(&dir, &["--seed", "9"]);
    assert_eq!(
        again.status.code(),
        Some(2),
        "second run without --force: stderr {}",
        text(&again.stderr)
    );
    assert!(
        text(&again.stderr).contains("--force"),
        "the refusal does not mention --force: {}",
        text(&again.stderr)
    );
    assert!(
        before == snapshot(&dir),
        "a refused run touched the existing files"
    );
    let forced = run_out(&dir, &["--seed", "9", "--force"]);
    assert!(
        forced.status.success(),
        "--force failed: {}",
        text(&forced.stderr)
    );
    let after = snapshot(&dir);
    assert!(
        before[0].0 != after[0].0,
        "--force did not replace runs.parquet"
    );
    let runs = read_parquet(&dir.join("runs.parquet")).unwrap();
    assert_eq!(
        broth::output::frame::values(&runs, "seed").unwrap(),
        [broth::output::Value::U64(9)]
    );
    // No temp files left behind by the atomic writes (the folder's two lock files stay).
    let names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    let locks = [broth::output::LOCK_FILE, broth::output::GATE_FILE];
    assert!(
        names
            .iter()
            .all(|n| files.contains(&n.as_str()) || locks.contains(&n.as_str())),
        "unexpected files: {names:?}"
    );
}

#[test]
fn validate_reports_file_line_and_key() {
    let out = broth(&["validate", "scenarios/invalid/unknown_key.toml"]);
    assert_eq!(out.status.code(), Some(2));
    let err = text(&out.stderr);
    assert!(err.contains("unknown_key.toml"), "file not named: {err}");
    assert!(
        err.contains(":5:") || err.contains("line 5"),
        "line not given: {err}"
    );
    assert!(err.contains("robtos"), "key not named: {err}");
    assert!(
        out.stdout.is_empty(),
        "stdout on error: {}",
        text(&out.stdout)
    );
}

#[test]
fn validate_accepts_the_default_scenario() {
    let out = broth(&["validate", "scenarios/default.toml"]);
    assert_eq!(out.status.code(), Some(0), "stderr: {}", text(&out.stderr));
    assert!(text(&out.stdout).contains("ok"));
}

#[test]
fn validate_rejects_every_invalid_scenario() {
    for e in std::fs::read_dir(root().join("scenarios/invalid")).unwrap() {
        let p = e.unwrap().path();
        let out = broth(&["validate", p.to_str().unwrap()]);
        assert_eq!(
            out.status.code(),
            Some(2),
            "{}: stderr {}",
            p.display(),
            text(&out.stderr)
        );
        assert!(!out.stderr.is_empty(), "{}: no message", p.display());
    }
}

/// Groups holding more robots than the world, and worlds that do not fit
/// their layout, fail in validation: `broth validate` (and so `broth run`)
/// exits 2 naming the key and the problem; nothing is built first.
#[test]
fn validate_rejects_bad_group_sizes_and_worlds_that_do_not_fit() {
    let cases: [(&[&str], &str, &str); 4] = [
        (
            &[
                "world.robots=5",
                "avoidance.groups=[{robots=4, selector=\"fixed:0\"}, {robots=2, selector=\"random\"}]",
            ],
            " avoidance.groups: ",
            "the groups hold 6 robots (4 + 2), more than world.robots = 5",
        ),
        (&["world.robots=5000"], " world: ", "5000 robots do not fit"),
        (&["world.buckets=5000"], " world: ", "storage spots"),
        (&["world.width=30"], " world: ", "the map is too narrow"),
    ];
    for (set, key, what) in cases {
        for command in ["validate", "run"] {
            let mut args = vec![command, "scenarios/default.toml"];
            for s in set {
                args.extend(["--set", *s]);
            }
            let out = broth(&args);
            let err = text(&out.stderr);
            assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
            assert!(err.contains(key) && err.contains(what), "{args:?}: {err}");
            assert!(out.stdout.is_empty(), "{args:?}: {}", text(&out.stdout));
        }
    }
}

#[test]
fn defaults_output_validates() {
    let out = broth(&["defaults"]);
    assert!(out.status.success());
    let tmp = TempDir::new("cli-defaults");
    let file = tmp.path().join("defaults.toml");
    std::fs::write(&file, &out.stdout).unwrap();
    let v = broth(&["validate", file.to_str().unwrap()]);
    assert_eq!(
        v.status.code(),
        Some(0),
        "defaults do not validate: {}",
        text(&v.stderr)
    );
    let s = broth::scenario::load(&file, &[]).expect("defaults load");
    assert_eq!(s, broth::scenario::Scenario::default());
}

#[test]
fn bad_set_value_names_the_key() {
    let out = broth(&["run", "--set", "world.robots=abc"]);
    assert_eq!(out.status.code(), Some(2));
    let err = text(&out.stderr);
    assert!(err.contains("world.robots"), "key not named: {err}");
    assert!(
        out.stdout.is_empty(),
        "a run started: {}",
        text(&out.stdout)
    );
}

#[test]
fn unknown_set_key_is_bad_input() {
    let out = broth(&["run", "--set", "nonsense.key=1"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        text(&out.stderr).contains("nonsense.key"),
        "{}",
        text(&out.stderr)
    );
    let out = broth(&[
        "validate",
        "scenarios/default.toml",
        "--set",
        "world.robots=0",
    ]);
    assert_eq!(out.status.code(), Some(2), "out-of-range --set accepted");
    assert!(text(&out.stderr).contains("world.robots"));
}

#[test]
fn missing_scenario_file_is_an_error() {
    let out = broth(&["run", "no/such/file.toml", "--set", "duration=1"]);
    assert_ne!(out.status.code(), Some(0));
    assert!(
        text(&out.stderr).contains("no/such/file.toml"),
        "{}",
        text(&out.stderr)
    );
}
