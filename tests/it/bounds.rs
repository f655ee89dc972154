//! Bounded inputs: every size that drives memory has an upper bound that
//! `validate` enforces with a clear message (exit 2), the largest allowed
//! scale builds, `duration` is at least one step, method strings are
//! canonical, sweep values are distinct, the plan is streamed, and
//! series bins, threads, dt and conflict distances bounded, special files
//! refused as `--out`, the two environments' keys kept apart, messages.

use super::{broth, scenario};
use broth::scenario::{load_str, run_id};
use broth::sweep::{Shard, SweepPlan};

fn refused(sets: &[&str], wanted: &[&str]) {
    let mut args = vec!["validate", "scenarios/default.toml"];
    for s in sets {
        args.push("--set");
        args.push(s);
    }
    let out = broth(&args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{sets:?}: {err}");
    assert!(err.starts_with("error: "), "{err}");
    assert!(
        !err.contains("panicked") && !err.contains("memory allocation"),
        "{err}"
    );
    for w in wanted {
        assert!(err.contains(w), "{sets:?}: `{w}` not in: {err}");
    }
}

#[test]
fn huge_maps_are_refused_by_validate() {
    // Each of these used to abort (8.6 TB allocation), grow to gigabytes, or loop forever.
    refused(&["world.length=1e12"], &["world.length", "100000"]);
    refused(&["world.width=1e308"], &["world.width", "100000"]);
    refused(&["world.length=1e8"], &["world.length"]);
    refused(
        &["world.length=100000", "world.scale=1000"],
        &["waypoints", "at most 4000000"],
    );
    refused(
        &["world.bucket_radius=0.001", "world.tolerance=0.001"],
        &["waypoints"],
    );
    refused(&["world.robot_radius=1e9"], &["world.robot_radius"]);
    refused(
        &[
            "world.buckets=100000",
            "world.bucket_capacity=10000",
            "world.scale=100",
            "world.length=30000",
        ],
        &["world"],
    );
    refused(&["duration=1e12"], &["duration"]);
}

#[test]
fn duration_is_at_least_one_step() {
    refused(&["duration=0.001"], &["duration", "at least one time step"]);
    refused(&["duration=0.05", "dt=0.1"], &["duration"]);
    assert!(load_str("duration = 0.01\n", "d.toml", &[]).is_ok());
}

#[test]
fn the_largest_scale_builds() {
    let s = scenario(&["world.scale=1000", "world.robots=20000", "duration=0.01"]);
    let sim = broth::sim::Simulation::new(&s);
    assert_eq!(sim.world().buckets.len(), 68_000);
    let letters: u64 = sim.world().buckets.iter().map(|b| u64::from(b.count)).sum();
    assert_eq!(letters, (0.8f64 * 68_000.0 * 52.0 / 4.0).round() as u64 * 4);
    assert!(
        sim.world()
            .buckets
            .iter()
            .all(|b| b.count <= 52 && b.count % 4 == 0)
    );
}

#[test]
fn stocking_draws_are_those_of_a_scan_over_the_buckets_with_room() {
    // The reference: for every bundle, list the buckets with room in id order
    // and take the r-th, r drawn uniformly (the original quadratic loop).
    use rand::Rng;
    for (seed, sets) in [
        (
            1u64,
            vec!["world.initial_inventory=1.0", "world.bundle_size=13"],
        ),
        (2, vec!["world.bucket_capacity=8", "world.bundle_size=3"]),
        (3, vec![]),
    ] {
        let s = scenario(&sets).with_seed(seed);
        let sim = broth::sim::Simulation::new(&s);
        let w = sim.table();
        let mut stock = broth::engine::rng::stream(seed, broth::engine::rng::Stream::Stock, 0);
        let alphabet = broth::world::Alphabet::new(w.colors);
        let mut counts = vec![0u32; sim.world().buckets.len()];
        let mut letters: Vec<Vec<(broth::world::LetterType, u32)>> = vec![Vec::new(); counts.len()];
        let n = (w.initial_inventory * counts.len() as f64 * f64::from(w.bucket_capacity)
            / f64::from(w.bundle_size))
        .round() as usize;
        for _ in 0..n {
            let room: Vec<usize> = (0..counts.len())
                .filter(|&b| counts[b] + w.bundle_size <= w.bucket_capacity)
                .collect();
            if room.is_empty() {
                break;
            }
            let b = room[stock.random_range(0..room.len())];
            let t = alphabet.draw_letter(&mut stock);
            counts[b] += w.bundle_size;
            match letters[b].binary_search_by_key(&t, |&(k, _)| k) {
                Ok(i) => letters[b][i].1 += w.bundle_size,
                Err(i) => letters[b].insert(i, (t, w.bundle_size)),
            }
        }
        for (b, bucket) in sim.world().buckets.iter().enumerate() {
            assert_eq!(bucket.count, counts[b], "seed {seed} bucket {b}");
            assert_eq!(bucket.letters, letters[b], "seed {seed} bucket {b}");
        }
    }
}

#[test]
fn method_strings_are_canonical() {
    let ids: Vec<String> = [
        "[\"best_evade:2\"]",
        "[\"best_evade:2.0\"]",
        "[\" best_evade:2.0\"]",
        "[\"best_evade:2e0\"]",
    ]
    .iter()
    .map(|a| {
        let s = scenario(&[&format!("avoidance.actions={a}")]);
        assert_eq!(canonical(&s.avoidance().actions), ["best_evade:2.0"]);
        run_id(&s)
    })
    .collect();
    assert!(ids.iter().all(|i| *i == ids[0]), "{ids:?}");
    // A bare name is its default parameter, written out.
    assert_eq!(
        canonical(
            &scenario(&["avoidance.actions=[\"best_evade\", \"original\"]"])
                .avoidance()
                .actions
        ),
        ["best_evade:0.02", "original"]
    );
    assert_eq!(
        scenario(&["avoidance.selector= fixed:0 "])
            .avoidance()
            .selector
            .text(),
        "fixed:0"
    );
}

#[test]
fn duplicate_sweep_values_are_refused() {
    for axis in [
        "\"world.robots\" = [8, 12, 8]",
        "\"duration\" = [20, 20.0]",
        "\"avoidance.selector\" = [\"fixed:0\", \" fixed:0\"]",
    ] {
        let text = format!("seeds = 2\n[sweep]\n{axis}\n");
        let err = load_str(&text, "dup.toml", &[])
            .expect_err(axis)
            .to_string();
        assert!(
            err.contains("listed twice") && err.contains("dup.toml:3:"),
            "{err}"
        );
    }
}

#[test]
fn plan_size_is_bounded() {
    let text = "seeds = 1000000\n[sweep]\n\"world.robots\" = [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11]\n";
    let err = load_str(text, "big.toml", &[])
        .expect_err("11 M runs")
        .to_string();
    assert!(
        err.contains("11000000 runs") && err.contains("at most 10000000"),
        "{err}"
    );
    assert!(err.starts_with("big.toml:1:1: seeds"), "{err}");
}

#[test]
fn the_plan_is_streamed() {
    // A million seeds: the plan is a handful of values, and one shard of a
    // million resolves its one run without building the others.
    let s = load_str("seeds = 1000000\nduration = 1.0\n", "m.toml", &[]).unwrap();
    let plan = SweepPlan::new(&s).unwrap();
    assert_eq!(plan.len(), 1_000_000);
    let shard = Shard {
        k: 999_999,
        n: 1_000_000,
    };
    assert_eq!(plan.shard_len(shard), 1);
    let runs: Vec<_> = plan.shard_runs(shard).map(|r| r.unwrap()).collect();
    assert_eq!(runs.len(), 1);
    assert_eq!((runs[0].index, runs[0].seed), (999_999, 999_999));
    assert_eq!(runs[0].run_id, plan.run(999_999).unwrap().run_id);
}

#[test]
fn replay_and_snapshot_sizes_are_bounded() {
    let out = broth(&[
        "replay",
        "--set",
        "world.robots=200",
        "--set",
        "world.scale=10",
        "--set",
        "duration=3600",
        "--every",
        "0.01",
        "--out",
        "/nonexistent/never.html",
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("--every 0.01") && err.contains("MB are allowed"),
        "{err}"
    );
    let out = broth(&[
        "snapshot",
        "--set",
        "world.width=90000",
        "--at",
        "0",
        "--scale",
        "50",
        "--out",
        "/nonexistent/never.png",
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("million pixels") && err.contains("--scale"),
        "{err}"
    );
}

/// The canonical scenario text of each method of an action set.
fn canonical(actions: &[broth::avoidance::Method]) -> Vec<String> {
    actions.iter().map(|m| m.canonical()).collect()
}

/// Runs `broth args…` and expects a quick refusal (exit 2) naming every
/// `wanted`; a command still running after 30 s is killed and fails the test.
fn cli_refused(args: &[&str], wanted: &[&str]) {
    use std::time::{Duration, Instant};
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_broth"))
        .args(args)
        .current_dir(super::root())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let clock = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if clock.elapsed() > Duration::from_secs(30) {
            let _ = child.kill();
            let _ = child.wait();
            panic!("{args:?}: still running after 30 s, not refused");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
    assert!(out.stdout.is_empty(), "{args:?}: simulated first");
    for w in wanted {
        assert!(err.contains(w), "{args:?}: `{w}` not in: {err}");
    }
}

#[test]
fn series_bins_and_threads_are_bounded() {
    let tmp = super::TempDir::new("bounds-26");
    let d = tmp.path().join("out");
    let d = d.to_str().unwrap();
    // 100 million bins took 3.2 GB up front.
    cli_refused(
        &[
            "run",
            "--set",
            "duration=1000000",
            "--series",
            "0.01",
            "--out",
            d,
        ],
        &["--series 0.01", "at most 1000000", "at least 1 s"],
    );
    cli_refused(
        &[
            "sweep",
            "scenarios/default.toml",
            "--set",
            "duration=1000000",
            "--series",
            "0.5",
            "--out",
            d,
        ],
        &["--series 0.5", "bins"],
    );
    // 65,536 threads took over a minute to start for a 5 s run.
    cli_refused(
        &["run", "--set", "duration=5", "--threads", "65536"],
        &["--threads 65536", "per core"],
    );
    cli_refused(
        &[
            "sweep",
            "scenarios/default.toml",
            "--threads-per-run",
            "4096",
            "--out",
            d,
        ],
        &["--threads-per-run 4096"],
    );
    cli_refused(
        &[
            "sweep",
            "scenarios/default.toml",
            "--jobs",
            "100000",
            "--out",
            d,
        ],
        &["--jobs 100000"],
    );
}

#[test]
fn dt_and_conflict_distances_are_bounded() {
    // dt = 1e-300 made a 5 s run endless; 1e6 radii made each step look at every robot.
    refused(&["dt=1e-300"], &["dt", "0.0001"]);
    refused(
        &["avoidance.evade_distance=1e6"],
        &["avoidance.evade_distance", "100"],
    );
    refused(&["avoidance.vicinity=1e6"], &["avoidance.vicinity", "10"]);
    assert!(load_str("dt = 0.0001\nduration = 1.0\n", "d.toml", &[]).is_ok());
}

#[cfg(unix)]
#[test]
fn special_files_are_not_replaced() {
    use std::os::unix::fs::FileTypeExt;
    let tmp = super::TempDir::new("special-out");
    let fifo = tmp.path().join("pipe.html");
    assert!(
        std::process::Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap()
            .success()
    );
    let real = tmp.path().join("real.svg");
    std::fs::write(&real, b"keep").unwrap();
    let link = tmp.path().join("link.svg");
    std::os::unix::fs::symlink(&real, &link).unwrap();
    cli_refused(
        &[
            "replay",
            "--set",
            "duration=600",
            "--out",
            fifo.to_str().unwrap(),
        ],
        &["is a FIFO", "not a regular file"],
    );
    cli_refused(
        &[
            "snapshot",
            "--set",
            "duration=600",
            "--at",
            "600",
            "--out",
            link.to_str().unwrap(),
        ],
        &["is a symbolic link"],
    );
    // A folder as replay's --out is refused before simulating too.
    cli_refused(
        &[
            "replay",
            "--set",
            "duration=600",
            "--out",
            tmp.path().to_str().unwrap(),
        ],
        &["is a folder"],
    );
    assert!(
        std::fs::symlink_metadata(&fifo)
            .unwrap()
            .file_type()
            .is_fifo()
    );
    assert!(
        std::fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink()
    );
    assert_eq!(std::fs::read(&real).unwrap(), b"keep");
    // A device node (made here, as root can): never replaced by a plain file.
    let dev = tmp.path().join("null.svg");
    let made = std::process::Command::new("mknod")
        .arg(&dev)
        .args(["c", "1", "3"])
        .status()
        .is_ok_and(|s| s.success());
    if made {
        cli_refused(
            &[
                "snapshot",
                "--set",
                "duration=5",
                "--at",
                "1",
                "--out",
                dev.to_str().unwrap(),
            ],
            &["is a character device"],
        );
        assert!(
            std::fs::symlink_metadata(&dev)
                .unwrap()
                .file_type()
                .is_char_device()
        );
    } else {
        eprintln!("note: mknod needs root; the device case was not checked");
    }
}

/// Runs `validate FILE --set …` and returns (exit code, stderr).
fn validate(file: &str, sets: &[&str]) -> (Option<i32>, String) {
    let mut args = vec!["validate", file];
    for s in sets {
        args.extend(["--set", s]);
    }
    let o = broth(&args);
    (
        o.status.code(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

#[test]
fn keys_of_the_other_environment_are_refused() {
    let arena = "scenarios/foraging/krembot.toml";
    let (code, err) = validate(arena, &["world.robots=8"]);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("world.robots") && err.contains("`foraging.robots`"),
        "{err}"
    );
    // Checked as an arena scenario, not against the warehouse's layout.
    let (code, err) = validate(arena, &["world.width=5"]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("`foraging.width`"), "{err}");
    assert!(
        !err.contains("waypoint") && !err.contains("layout"),
        "{err}"
    );
    let (code, err) = validate(arena, &["world.length=500"]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("`foraging.height`"), "{err}");
    let (code, err) = validate(arena, &["sweep.\"world.robots\"=[5, 10]"]);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("same runs") && err.contains("`foraging.robots`"),
        "{err}"
    );
    // The warehouse: a foraging axis would turn its runs into arena runs.
    let (code, err) = validate(
        "scenarios/default.toml",
        &["sweep.\"foraging.robots\"=[5, 10]"],
    );
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("arena runs") && err.contains("`world.robots`"),
        "{err}"
    );
    // The arena's own keys, and a warehouse key at its default, still load.
    assert_eq!(validate(arena, &["foraging.robots=8"]).0, Some(0));
    let manifest_like = broth::scenario::load(std::path::Path::new(arena), &[]).unwrap();
    let text = toml::to_string(&manifest_like).unwrap();
    assert!(
        !text.contains("[world]") && !text.contains("[planning]"),
        "an arena scenario has no warehouse tables: {text}"
    );
    assert_eq!(
        load_str(&text, "manifest.json", &[]).unwrap(),
        manifest_like
    );
    // A text that also holds the warehouse's tables at their defaults (as an
    // arena sweep's manifest may) loads as the same scenario.
    let with_defaults =
        format!("{text}\n[world]\nrobots = 20\n\n[planning]\ncrowding_cost = 40.0\n");
    assert_eq!(
        load_str(&with_defaults, "manifest.json", &[]).unwrap(),
        manifest_like
    );
}

#[test]
fn messages_name_what_is_wrong() {
    let (code, err) = validate("scenarios/default.toml", &["world.robots.x=5"]);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("`world.robots` is a value") && !err.contains("top level"),
        "{err}"
    );
    // An axis with thousands of bad values: the first few and a count.
    let values: Vec<String> = (0..5000).map(|i| format!("-{}", i + 1)).collect();
    let axis = format!("sweep.\"world.robots\"=[{}]", values.join(", "));
    let (code, err) = validate("scenarios/default.toml", &[&axis]);
    assert_eq!(code, Some(2));
    assert!(err.lines().count() <= 25, "{} lines", err.lines().count());
    assert!(err.contains("more errors (5000 in all)"), "{err}");
}
