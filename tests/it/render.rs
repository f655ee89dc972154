//! Pictures: the replay viewer plays in headless Chromium, stays
//! under its size bound and fetches nothing; snapshots decode at the
//! expected size in both formats; the congestion map shows in both; `broth
//! plot` draws one series per `--by` value with axis labels; at 10,000
//! robots every picture stays within its bound and says what it reduced.
//!
//! The Chromium tests need Debian's `chromium` (`apt-get install -y
//! chromium`; `.ci/run` installs it and sets `BROTH_REQUIRE_CHROMIUM=1`, so CI
//! never skips them); without one they skip with a `SKIPPED` line on the
//! terminal (`super::require`). Set
//! `BROTH_CHROMIUM` to use another binary.

use broth::engine::Engine;
use broth::render::frame::Look;
use broth::render::{Frame, Scene, still, style};
use broth::sim::Simulation;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::atomic::{AtomicU32, Ordering};

/// A temporary folder removed on drop.
struct TempDir(PathBuf);

impl TempDir {
    fn new(tag: &str) -> TempDir {
        static N: AtomicU32 = AtomicU32::new(0);
        let p = std::env::temp_dir().join(format!(
            "broth-render-{tag}-{}-{}",
            std::process::id(),
            N.fetch_add(1, Ordering::Relaxed)
        ));
        let _ = std::fs::remove_dir_all(&p);
        std::fs::create_dir_all(&p).expect("create temp dir");
        TempDir(p)
    }
    fn path(&self) -> &Path {
        &self.0
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn broth(args: &[&str]) -> Output {
    let out = broth_status(args);
    assert!(
        out.status.success(),
        "broth {} failed: {}",
        args.join(" "),
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// Runs broth and returns its output, whatever its exit status.
fn broth_status(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_broth"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("run broth")
}

/// The Chromium to drive: `BROTH_CHROMIUM`, else the first of `chromium`,
/// `chromium-browser`, `google-chrome` on PATH. None (with a `SKIPPED` line on
/// the terminal) when there is none, unless `BROTH_REQUIRE_CHROMIUM=1` (CI),
/// which makes a missing browser a failure.
fn chromium() -> Option<PathBuf> {
    let found = std::env::var_os("BROTH_CHROMIUM")
        .map(PathBuf::from)
        .filter(|p| p.is_file())
        .or_else(|| {
            let path = std::env::var_os("PATH")?;
            ["chromium", "chromium-browser", "google-chrome"]
                .iter()
                .flat_map(|name| std::env::split_paths(&path).map(move |d| d.join(name)))
                .find(|p| p.is_file())
        });
    if found.is_none() {
        super::require::missing(
            "CHROMIUM",
            "no Chromium found for a headless-browser test (BROTH_CHROMIUM, or chromium, \
             chromium-browser, google-chrome on PATH): install it with `apt-get install -y chromium`",
        );
    }
    found
}

/// Runs headless Chromium on `url` with its offline flags plus `extra`;
/// None when no Chromium is available (see [`chromium`]).
fn run_chromium(url: &str, extra: &[&str]) -> Option<Output> {
    let profile = TempDir::new("chromium-profile");
    let user_data = format!("--user-data-dir={}", profile.path().display());
    let mut cmd = Command::new(chromium()?);
    cmd.args([
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        // Any name lookup fails: nothing can reach the network.
        "--host-resolver-rules=MAP * ~NOTFOUND",
        &user_data,
    ]);
    cmd.args(extra).arg(url);
    let out = cmd.output().expect("start chromium");
    assert!(
        out.status.success(),
        "chromium failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    Some(out)
}

/// The `data-*` attributes of the page's `#status` element in a dumped DOM.
fn status_attrs(dom: &str) -> std::collections::BTreeMap<String, String> {
    let start = dom
        .find("<div id=\"status\"")
        .unwrap_or_else(|| panic!("no #status element in the DOM:\n{dom:.2000}"));
    let tag = &dom[start..start + dom[start..].find('>').expect("end of tag")];
    let mut m = std::collections::BTreeMap::new();
    let mut rest = tag;
    while let Some(i) = rest.find(" data-") {
        rest = &rest[i + 6..];
        let eq = rest.find("=\"").expect("attribute value");
        let name = rest[..eq].to_string();
        let end = rest[eq + 2..].find('"').expect("end of value");
        m.insert(name, rest[eq + 2..eq + 2 + end].to_string());
        rest = &rest[eq + 2 + end..];
    }
    m
}

fn decode_png(bytes: &[u8]) -> (u32, u32, Vec<[u8; 3]>) {
    let mut dec = png::Decoder::new(std::io::Cursor::new(bytes));
    dec.set_transformations(png::Transformations::EXPAND | png::Transformations::STRIP_16);
    let mut reader = dec.read_info().expect("a PNG header");
    let mut buf = vec![0; reader.output_buffer_size().expect("buffer size")];
    let info = reader.next_frame(&mut buf).expect("PNG pixels");
    let ch = info.color_type.samples();
    assert!(ch >= 3, "expected a colour PNG, got {:?}", info.color_type);
    let px = buf[..info.buffer_size()]
        .chunks(ch)
        .map(|c| [c[0], c[1], c[2]])
        .collect();
    (info.width, info.height, px)
}

/// Pixels within a small distance of colour `c`.
fn count_near(px: &[[u8; 3]], c: style::Rgb) -> usize {
    px.iter()
        .filter(|p| {
            (p[0] as i32 - c.0 as i32).abs() <= 6
                && (p[1] as i32 - c.1 as i32).abs() <= 6
                && (p[2] as i32 - c.2 as i32).abs() <= 6
        })
        .count()
}

/// The first sampled time (every 0.1 s) at which some robot is in avoidance
/// and not blocked, in the default world with `duration` 30 s.
fn first_avoidance_time() -> f64 {
    let s = broth::scenario::builtin(&["duration=30".to_string()]).expect("scenario");
    let mut sim = Simulation::new(&s);
    while !sim.finished() {
        sim.step();
        if sim.core().steps().is_multiple_of(10) {
            let f = Frame::capture(&sim);
            if f.robots.iter().any(|r| r.look == Look::Avoidance) {
                return sim.core().t();
            }
        }
    }
    panic!("no robot went into avoidance in 30 s of the default world");
}

#[test]
fn replay_plays_in_headless_chromium() {
    let dir = TempDir::new("replay");
    let html = dir.path().join("run.html");
    broth(&[
        "replay",
        "--set",
        "duration=30",
        "--every",
        "0.1",
        "--out",
        html.to_str().unwrap(),
    ]);
    let text = std::fs::read_to_string(&html).unwrap();

    // Self-contained: the policy forbids every fetch, and nothing points outside.
    assert!(text.contains("Content-Security-Policy") && text.contains("default-src 'none'"));
    for bad in [
        "http://",
        "https://",
        "src=",
        "href=",
        "url(",
        "fetch(",
        "XMLHttpRequest",
        "<link",
        "import(",
        "WebSocket",
    ] {
        assert!(!text.contains(bad), "the replay page contains `{bad}`");
    }

    // Played for 5 s of (virtual) time: every robot drawn, the clock advanced, no error.
    let url = format!("file://{}", html.display());
    let Some(out) = run_chromium(&url, &["--virtual-time-budget=5000", "--dump-dom"]) else {
        return;
    };
    let st = status_attrs(&String::from_utf8_lossy(&out.stdout));
    assert_played(&st, 20, 10);

    // A screenshot of a paused moment with a robot in avoidance shows the
    // floor, buckets and robots in their mode colours.
    let t = first_avoidance_time();
    let shot = dir.path().join("shot.png");
    let url = format!("file://{}#t={:.3}&paused", html.display(), t + 0.025);
    let shot_taken = run_chromium(
        &url,
        &[
            "--virtual-time-budget=2000",
            "--window-size=1200,900",
            &format!("--screenshot={}", shot.display()),
        ],
    );
    if shot_taken.is_none() {
        return;
    }
    let (w, h, px) = decode_png(&std::fs::read(&shot).expect("screenshot written"));
    assert_eq!((w, h), (1200, 900));
    let mut distinct: Vec<[u8; 3]> = px.clone();
    distinct.sort();
    distinct.dedup();
    assert!(
        distinct.len() > 50,
        "the screenshot looks blank ({} colours)",
        distinct.len()
    );
    for (name, c, min) in [
        ("floor", style::FLOOR, 10_000),
        ("bucket fill", style::BUCKET_FILL, 500),
        ("robot in program", style::PROGRAM, 300),
        ("robot in avoidance", style::AVOIDANCE, 100),
    ] {
        let n = count_near(&px, c);
        assert!(
            n >= min,
            "the screenshot has {n} pixels of the {name} colour {}, expected at least {min}",
            c.hex()
        );
    }
}

/// A replay page that played: no script error, nothing fetched, all
/// `robots` drawn, at least `draws` frames drawn, the clock advanced by
/// more than 1 s (read from `#status`'s data attributes).
fn assert_played(st: &std::collections::BTreeMap<String, String>, robots: u32, draws: u32) {
    let get = |k: &str| {
        st.get(k)
            .unwrap_or_else(|| panic!("status has no data-{k}: {st:?}"))
            .as_str()
    };
    assert_eq!(get("error"), "", "script errors: {st:?}");
    assert_eq!(
        get("csp-violations"),
        "0",
        "the page tried to load something: {st:?}"
    );
    assert_eq!(get("robots"), robots.to_string(), "{st:?}");
    assert_eq!(
        get("robots-drawn"),
        robots.to_string(),
        "not every robot was drawn: {st:?}"
    );
    let drawn: u32 = get("draws").parse().unwrap();
    assert!(drawn >= draws, "only {drawn} frames were drawn: {st:?}");
    let (c0, c1): (f64, f64) = (
        get("clock-start").parse().unwrap(),
        get("clock").parse().unwrap(),
    );
    assert!(c1 > c0 + 1.0, "the clock did not advance: {st:?}");
}

/// The arena's replay page: self-contained like the warehouse's, and it
/// plays: every robot drawn, the clock advancing, no script error, nothing
/// fetched.
#[test]
fn arena_replay_plays_in_headless_chromium() {
    let dir = TempDir::new("arena-replay");
    let html = dir.path().join("arena.html");
    let o = broth(&[
        "replay",
        "scenarios/foraging/krembot.toml",
        "--to",
        "30",
        "--out",
        html.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(&html).unwrap();
    assert!(text.contains("Content-Security-Policy") && text.contains("default-src 'none'"));
    for bad in [
        "http://", "https://", "src=", "href=", "url(", "fetch(", "<link",
    ] {
        assert!(
            !text.contains(bad),
            "the arena replay page contains `{bad}`"
        );
    }
    let url = format!("file://{}", html.display());
    let Some(out) = run_chromium(&url, &["--virtual-time-budget=5000", "--dump-dom"]) else {
        return;
    };
    let st = status_attrs(&String::from_utf8_lossy(&out.stdout));
    assert_played(&st, 4, 5);
}

#[test]
fn viewer_shows_a_selected_robot() {
    let dir = TempDir::new("select");
    let html = dir.path().join("run.html");
    broth(&[
        "replay",
        "--set",
        "duration=20",
        "--out",
        html.to_str().unwrap(),
    ]);
    let url = format!("file://{}#t=10&robot=3&paused", html.display());
    let Some(out) = run_chromium(&url, &["--virtual-time-budget=2000", "--dump-dom"]) else {
        return;
    };
    let dom = String::from_utf8_lossy(&out.stdout);
    assert!(dom.contains("#3"), "the robot panel does not name robot 3");
    for k in ["task", "stage", "time share", "original"] {
        assert!(dom.contains(k), "the robot panel lacks `{k}`");
    }
    let st = status_attrs(&dom);
    assert_eq!(
        st.get("clock").map(String::as_str),
        Some("10.000"),
        "{st:?}"
    );
}

#[test]
fn default_replay_stays_under_ten_megabytes() {
    let dir = TempDir::new("size");
    let html = dir.path().join("run.html");
    broth(&["replay", "--out", html.to_str().unwrap()]);
    let len = std::fs::metadata(&html).unwrap().len();
    assert!(len < 10_000_000, "the default 600 s replay is {len} bytes");
    assert!(
        len > 1_000_000,
        "the default 600 s replay is only {len} bytes: frames missing?"
    );
}

#[test]
fn snapshots_decode_with_the_expected_size() {
    let dir = TempDir::new("snap");
    let svg = dir.path().join("frame.svg");
    let png = dir.path().join("frame.png");
    broth(&["snapshot", "--at", "12.5", "--out", svg.to_str().unwrap()]);
    broth(&["snapshot", "--at", "12.5", "--out", png.to_str().unwrap()]);

    let s = broth::scenario::builtin(&[]).unwrap();
    let scene = Scene::of(&Simulation::new(&s));
    let (w, h) = still::size(&scene, still::DEFAULT_SCALE, false);
    assert_eq!(w, 620, "2·10 px margin + 3 px/u × 200 u");

    let (pw, ph, px) = decode_png(&std::fs::read(&png).unwrap());
    assert_eq!((pw, ph), (w, h));
    assert!(
        count_near(&px, style::PROGRAM) + count_near(&px, style::AVOIDANCE) > 300,
        "no robots in the PNG"
    );
    assert!(
        count_near(&px, style::FLOOR) > 100_000,
        "no floor in the PNG"
    );

    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.starts_with("<svg") && text.trim_end().ends_with("</svg>"));
    assert!(
        text.contains(&format!("width=\"{w}\" height=\"{h}\"")),
        "SVG size is not {w}×{h}"
    );
    assert!(text.contains("t = 12.5 s"), "the SVG lacks the clock");
    let robots = text
        .matches(&format!("fill=\"{}\"", style::PROGRAM.hex()))
        .count()
        + text
            .matches(&format!("fill=\"{}\"", style::AVOIDANCE.hex()))
            .count()
        + text
            .matches(&format!("fill=\"{}\"", style::BLOCKED.hex()))
            .count();
    // 20 robots, plus one swatch each in the legend (and the action swatch).
    assert!(robots >= 20 + 3, "the SVG draws {robots} robot discs");

    // Bad input: exit status 2 and a message.
    let out = Command::new(env!("CARGO_BIN_EXE_broth"))
        .args(["snapshot", "--at", "1", "--out"])
        .arg(dir.path().join("frame.jpg"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains(".svg or .png"));
}

/// A small sweep folder: world.robots × avoidance.selector × 2 seeds, 20 s each.
fn fake_sweep(dir: &Path) {
    let mut n = 0;
    for robots in ["6", "12"] {
        for sel in ["fixed:0", "random"] {
            for seed in ["1", "2"] {
                let run = dir.join(format!("tmp-{n}"));
                broth(&[
                    "run",
                    "--set",
                    "duration=20",
                    "--set",
                    &format!("world.robots={robots}"),
                    "--set",
                    &format!("avoidance.selector={sel}"),
                    "--seed",
                    seed,
                    "--out",
                    run.to_str().unwrap(),
                ]);
                let part = dir
                    .join("runs")
                    .join(format!("world.robots={robots}"))
                    .join(format!("avoidance.selector={}", sel.replace(':', "%3A")));
                std::fs::create_dir_all(&part).unwrap();
                std::fs::rename(
                    run.join("runs.parquet"),
                    part.join(format!("part-{n}.parquet")),
                )
                .unwrap();
                std::fs::remove_dir_all(&run).unwrap();
                n += 1;
            }
        }
    }
}

#[test]
fn plot_draws_one_series_per_by_value() {
    let dir = TempDir::new("plot");
    fake_sweep(dir.path());
    let svg = dir.path().join("fig.svg");
    broth(&[
        "plot",
        dir.path().to_str().unwrap(),
        "--x",
        "world.robots",
        "--y",
        "letters_placed",
        "--by",
        "avoidance.selector",
        "--out",
        svg.to_str().unwrap(),
    ]);
    let text = std::fs::read_to_string(&svg).unwrap();
    for label in [
        "world.robots",
        "letters_placed",
        "avoidance.selector = fixed:0",
        "avoidance.selector = random",
    ] {
        assert!(text.contains(label), "the plot lacks the text `{label}`");
    }
    let stroke = |k: usize| format!("stroke=\"{}\"", style::series_color(k).hex()).to_lowercase();
    let lower = text.to_lowercase();
    let lines: Vec<&str> = lower.lines().filter(|l| l.contains("<polyline")).collect();
    for k in 0..2 {
        assert!(
            lines.iter().any(|l| l.contains(&stroke(k))),
            "no line in series colour {k}"
        );
    }
    assert!(
        !lines.iter().any(|l| l.contains(&stroke(2))),
        "a third series was drawn"
    );

    // A metric on x: each run a point, with trend lines; and PNG output.
    let png = dir.path().join("fig.png");
    broth(&[
        "plot",
        dir.path().to_str().unwrap(),
        "--x",
        "conflicts",
        "--y",
        "letters_placed",
        "--by",
        "world.robots",
        "--out",
        png.to_str().unwrap(),
    ]);
    let (w, h, px) = decode_png(&std::fs::read(&png).unwrap());
    assert_eq!((w, h), broth::render::plot::SIZE);
    assert!(
        count_near(&px, style::series_color(0)) > 50
            && count_near(&px, style::series_color(1)) > 50
    );

    // A column that is not there: exit status 2 naming it.
    let out = Command::new(env!("CARGO_BIN_EXE_broth"))
        .args([
            "plot",
            dir.path().to_str().unwrap(),
            "--x",
            "world.robtos",
            "--y",
            "letters_placed",
            "--out",
        ])
        .arg(dir.path().join("bad.svg"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("world.robtos"));
}

/// Pixels of the congestion ramp's colours (any stop, within a small distance).
fn heat_pixels(px: &[[u8; 3]]) -> usize {
    px.iter()
        .filter(|p| {
            (0..=40).any(|i| {
                let c = style::heat_color(i as f64 / 40.0);
                (p[0] as i32 - c.0 as i32).abs() <= 3
                    && (p[1] as i32 - c.1 as i32).abs() <= 3
                    && (p[2] as i32 - c.2 as i32).abs() <= 3
            })
        })
        .count()
}

#[test]
fn snapshot_paints_the_congestion_map_on_request() {
    let dir = TempDir::new("heat");
    let plain = dir.path().join("plain.png");
    let heat = dir.path().join("heat.png");
    let svg = dir.path().join("heat.svg");
    broth(&["snapshot", "--at", "30", "--out", plain.to_str().unwrap()]);
    let out = broth(&[
        "snapshot",
        "--at",
        "30",
        "--congestion",
        "--out",
        heat.to_str().unwrap(),
    ]);
    assert!(String::from_utf8_lossy(&out.stderr).contains("congestion layer `all`"));
    let (_, ph, p0) = decode_png(&std::fs::read(&plain).unwrap());
    let (_, hh, p1) = decode_png(&std::fs::read(&heat).unwrap());
    assert_eq!(
        hh,
        ph + 2 * still::LEGEND_ROW as u32,
        "two legend rows for the map"
    );
    let (n0, n1) = (heat_pixels(&p0), heat_pixels(&p1));
    // A plain still has a few pixels whose colour falls near the ramp
    // (antialiased edges); the map adds thousands.
    assert!(n1 > 2_000, "the congestion still has only {n1} heat pixels");
    assert!(
        n0 * 20 < n1,
        "the plain still has {n0} pixels of the heat ramp, the map {n1}"
    );

    broth(&[
        "snapshot",
        "--at",
        "30",
        "--congestion",
        "avoiding",
        "--out",
        svg.to_str().unwrap(),
    ]);
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(
        text.contains("congestion: robot-seconds avoiding"),
        "no heat legend"
    );
    assert!(
        text.contains("t = 0.0–30.0 s"),
        "the legend lacks the window"
    );

    let out = broth_status(&[
        "snapshot",
        "--at",
        "3",
        "--congestion",
        "jams",
        "--out",
        svg.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("jams") && err.contains("blocked"), "{err}");
}

#[test]
fn replay_toggles_the_congestion_map() {
    let dir = TempDir::new("replay-heat");
    let html = dir.path().join("run.html");
    broth(&[
        "replay",
        "--set",
        "duration=30",
        "--out",
        html.to_str().unwrap(),
    ]);
    let off = dir.path().join("off.png");
    let on = dir.path().join("on.png");
    let base = format!("file://{}#t=30&paused", html.display());
    for (url, shot) in [(base.clone(), &off), (format!("{base}&heat=all"), &on)] {
        let args = [
            "--virtual-time-budget=2000",
            "--window-size=1200,900",
            &format!("--screenshot={}", shot.display()),
        ];
        if run_chromium(&url, &args).is_none() {
            return;
        }
    }
    let (_, _, p0) = decode_png(&std::fs::read(&off).unwrap());
    let (_, _, p1) = decode_png(&std::fs::read(&on).unwrap());
    let (n0, n1) = (heat_pixels(&p0), heat_pixels(&p1));
    assert!(
        n0 < 100,
        "with the map off the player shows {n0} heat pixels"
    );
    assert!(
        n1 > 2_000,
        "with heat=all the player shows only {n1} heat pixels"
    );

    let Some(out) = run_chromium(
        &format!("{base}&heat=blocked"),
        &["--virtual-time-budget=2000", "--dump-dom"],
    ) else {
        return;
    };
    let st = status_attrs(&String::from_utf8_lossy(&out.stdout));
    assert_eq!(st.get("error").map(String::as_str), Some(""), "{st:?}");
    assert_eq!(
        st.get("heat").map(String::as_str),
        Some("blocked"),
        "{st:?}"
    );
    let cells: u32 = st["heat-cells"].parse().unwrap();
    assert!(
        cells > 10,
        "only {cells} cells in the blocked layer: {st:?}"
    );
}

/// Today's layout scaled to 10,000 robots (`world.scale = robots / 20`).
const BIG: [&str; 4] = ["--set", "world.robots=10000", "--set", "world.scale=500"];

#[test]
#[ignore = "minutes in a debug build; run with `cargo test --release --test tests -- --ignored 10000`"]
fn pictures_of_10000_robots_stay_within_their_bounds() {
    let dir = TempDir::new("big");
    // Replay: lean frames, coarser sampling, a page under 10 MB that plays.
    let html = dir.path().join("big.html");
    let mut args = vec!["replay"];
    args.extend(BIG);
    args.extend([
        "--set",
        "duration=20",
        "--set",
        "dt=0.1",
        "--out",
        html.to_str().unwrap(),
    ]);
    let out = broth(&args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("replay: per-robot counts"),
        "no note on stderr: {err}"
    );
    let len = std::fs::metadata(&html).unwrap().len();
    assert!(len < 10_000_000, "the 10,000-robot page is {len} bytes");
    let text = std::fs::read_to_string(&html).unwrap();
    assert!(
        text.contains("\"detail\":\"lean\""),
        "not the lean encoding"
    );
    // An interval too fine for the bound is refused up front.
    let mut fine = args.clone();
    fine.extend(["--every", "0.01"]);
    let out = broth_status(&fine);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("--every 0.01") && err.contains("or more"),
        "{err}"
    );

    // Snapshot: the default scale shrinks to fit 100 Mpx; an explicit one is refused.
    let png = dir.path().join("big.png");
    let mut snap = vec!["snapshot"];
    snap.extend(BIG);
    snap.extend(["--set", "dt=0.1", "--at", "1", "--congestion"]);
    let mut refused = snap.clone();
    refused.extend(["--scale", "3", "--out", png.to_str().unwrap()]);
    let out = broth_status(&refused);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("--scale 3") && err.contains("100 million pixels") && err.contains("or less"),
        "{err}"
    );
    snap.extend(["--out", png.to_str().unwrap()]);
    let out = broth(&snap);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("drawn at") && err.contains("instead"), "{err}");
    let dec = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&png).unwrap()));
    let info = dec.read_info().expect("a PNG header");
    let (w, h) = (info.info().width, info.info().height);
    assert!(
        f64::from(w) * f64::from(h) <= 100.0e6,
        "the 10,000-robot still is {w} × {h} px"
    );

    // The page plays: every robot drawn, no script error.
    let url = format!("file://{}#heat=all", html.display());
    let Some(out) = run_chromium(&url, &["--virtual-time-budget=3000", "--dump-dom"]) else {
        return;
    };
    let dom = String::from_utf8_lossy(&out.stdout);
    let st = status_attrs(&dom);
    assert_eq!(st.get("error").map(String::as_str), Some(""), "{st:?}");
    assert_eq!(
        st.get("robots-drawn").map(String::as_str),
        Some("10000"),
        "{st:?}"
    );
    assert_eq!(st.get("detail").map(String::as_str), Some("lean"), "{st:?}");
    assert!(
        dom.contains("Reduced to fit the page"),
        "no note on the page"
    );
}

#[test]
#[ignore = "minutes in a debug build; run with `cargo test --release --test tests -- --ignored 10000`"]
fn plot_reads_a_sweep_of_10000_robot_runs() {
    let dir = TempDir::new("big-sweep");
    let scen = dir.path().join("big.toml");
    std::fs::write(
        &scen,
        "name = \"big\"\nduration = 1.0\ndt = 0.1\nseeds = 2\n[world]\nrobots = 10000\nscale = 500.0\n\
         [sweep]\n\"avoidance.selector\" = [\"fixed:0\", \"random\"]\n",
    )
    .unwrap();
    let out_dir = dir.path().join("sweep");
    broth(&[
        "sweep",
        scen.to_str().unwrap(),
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    let svg = dir.path().join("fig.svg");
    let out = broth(&[
        "plot",
        out_dir.to_str().unwrap(),
        "--x",
        "avoidance.selector",
        "--y",
        "conflicts",
        "--out",
        svg.to_str().unwrap(),
    ]);
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("(4 runs, 1 series)"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(&svg).unwrap();
    for label in ["avoidance.selector", "conflicts", "fixed:0", "random"] {
        assert!(text.contains(label), "the plot lacks `{label}`");
    }
}

/// Stored buckets and the letters they hold in `sim`'s current state.
fn stored_buckets(sim: &Simulation) -> (usize, u64) {
    let f = Frame::capture(sim);
    let stored: Vec<_> = f
        .buckets
        .iter()
        .filter(|b| b.place.spot().is_some())
        .collect();
    (stored.len(), stored.iter().map(|b| b.count as u64).sum())
}

#[test]
fn a_lean_thinned_page_shows_the_same_buckets_and_says_what_it_left_out() {
    use broth::render::replay::{Detail, Plan};
    let dir = TempDir::new("lean");
    // The fixed clock, so that a frame falls on t = 10 s exactly (the
    // viewer's state there is compared with the run's).
    let s =
        broth::scenario::builtin(&["duration=20".to_string(), "clock=fixed".to_string()]).unwrap();
    let mut sim = Simulation::new(&s);
    let plan = Plan {
        every: 0.1,
        detail: Detail::Lean,
        notes: vec!["a note from the test".into()],
    };
    let mut full = broth::render::Recorder::new(
        &sim,
        &Plan {
            detail: Detail::Full,
            notes: vec![],
            ..plan.clone()
        },
        0.0,
        20.0,
    );
    let mut lean = broth::render::Recorder::new(&sim, &plan, 0.0, 20.0);
    full.observe(&sim);
    lean.observe(&sim);
    let mut at_10 = None;
    while !sim.finished() {
        sim.step();
        full.observe(&sim);
        lean.observe(&sim);
        if sim.core().steps() == 1000 {
            at_10 = Some(stored_buckets(&sim));
        }
    }
    let (n10, letters10) = at_10.unwrap();
    assert_eq!(lean.frames(), 201);
    lean.thin();
    assert_eq!(lean.frames(), 101);
    assert!((lean.every() - 0.2).abs() < 1e-9);
    let pages = [("full", full.html()), ("lean", lean.html())];
    assert!(pages[1].1.len() < pages[0].1.len());
    for (name, page) in &pages {
        let html = dir.path().join(format!("{name}.html"));
        std::fs::write(&html, page).unwrap();
        let url = format!("file://{}#t=10&robot=3&paused", html.display());
        let Some(out) = run_chromium(&url, &["--virtual-time-budget=2000", "--dump-dom"]) else {
            return;
        };
        let dom = String::from_utf8_lossy(&out.stdout);
        let st = status_attrs(&dom);
        assert_eq!(
            st.get("error").map(String::as_str),
            Some(""),
            "{name}: {st:?}"
        );
        assert_eq!(st["detail"], *name);
        assert_eq!(st["robots-drawn"], "20");
        // The change lists decode to the run's own state at t = 10 s.
        assert_eq!(st["buckets-stored"], n10.to_string(), "{name}: {st:?}");
        assert_eq!(
            st["stored-letters"],
            letters10.to_string(),
            "{name}: {st:?}"
        );
        if *name == "lean" {
            assert!(dom.contains("Reduced to fit the page: a note from the test"));
            assert!(
                dom.contains("left out of this page"),
                "no lean note in the robot panel"
            );
            assert_eq!(st["notes"], "1");
        } else {
            assert!(
                dom.contains("time share"),
                "the full page lacks the robot's stats"
            );
            assert_eq!(st["notes"], "0");
        }
    }
}
