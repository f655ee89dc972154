//! `broth replay`, `broth snapshot` and `broth plot`: pictures of runs and sweeps.

use super::Failure;
use super::RunScenario;
use super::run::progress_bar;
use anyhow::{Context, anyhow};
use broth::engine::Engine;
use broth::env::Environment;
use broth::foraging::Arena;
use broth::output::atomic_write;
use broth::render::congestion::{Congestion, HeatLayer};
use broth::render::{Frame, PlotSpec, Recorder, Scene, plot, replay, still};
use std::path::{Path, PathBuf};

/// The largest still `broth snapshot` draws, pixels (a PNG's raster takes
/// 3 bytes a pixel in memory): at the default scale a bigger world is drawn
/// at the largest scale that fits; an explicit `--scale` that passes it is
/// refused.
pub const MAX_PIXELS: f64 = 100.0e6;

/// Arguments of `broth replay`.
#[derive(Debug, clap::Args)]
pub struct ReplayArgs {
    #[command(flatten)]
    pub run: RunScenario,
    /// The HTML file to write.
    #[arg(long)]
    pub out: PathBuf,
    /// First simulated time to show, s.
    #[arg(long, default_value_t = 0.0)]
    pub from: f64,
    /// Last simulated time to show, s (default: the scenario's duration); the run stops there.
    #[arg(long)]
    pub to: Option<f64>,
    /// Sampling interval, s (default 0.1 s, coarser, and without per-robot
    /// statistics, when needed to keep the page under 10 MB; an interval
    /// whose page cannot fit is refused).
    #[arg(long)]
    pub every: Option<f64>,
}

/// Arguments of `broth snapshot`.
#[derive(Debug, clap::Args)]
pub struct SnapshotArgs {
    #[command(flatten)]
    pub run: RunScenario,
    /// Simulated time of the still, s.
    #[arg(long)]
    pub at: f64,
    /// The picture to write: FILE.svg or FILE.png.
    #[arg(long)]
    pub out: PathBuf,
    /// Pixels per map unit (default 3, or less for a world whose picture
    /// would pass 100 million pixels).
    #[arg(long)]
    pub scale: Option<f64>,
    /// Paint the congestion map: per floor cell, robot-seconds spent blocked
    /// or avoiding from the start of the run to --at (`all`, the default
    /// when the flag is given bare), or only `blocked` or `avoiding`.
    #[arg(long, num_args = 0..=1, default_missing_value = "all")]
    pub congestion: Option<HeatLayer>,
}

/// Arguments of `broth plot`.
#[derive(Debug, clap::Args)]
pub struct PlotArgs {
    /// The sweep folder (its runs/ dataset), or a folder with a runs.parquet.
    pub dir: PathBuf,
    /// Column on the x axis: a parameter (`world.robots`) or a metric (`action0_fraction_time`).
    #[arg(long)]
    pub x: String,
    /// Metric on the y axis, e.g. `letters_placed`.
    #[arg(long)]
    pub y: String,
    /// Column whose values make the series, e.g. `avoidance.selector`.
    #[arg(long)]
    pub by: Option<String>,
    /// The picture to write: FILE.svg or FILE.png.
    #[arg(long)]
    pub out: PathBuf,
    /// Title (default: says what is plotted and how).
    #[arg(long)]
    pub title: Option<String>,
    /// Draw each run as a point with a trend line even when x is a parameter.
    #[arg(long)]
    pub points: bool,
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Format {
    Svg,
    Png,
}

fn format_of(path: &Path) -> Result<Format, Failure> {
    match path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .as_deref()
    {
        Some("svg") => Ok(Format::Svg),
        Some("png") => Ok(Format::Png),
        _ => Err(Failure::input(anyhow!(
            "--out {}: the file name must end in .svg or .png",
            path.display()
        ))),
    }
}

/// Checks that `path` can be written, before anything is simulated: a
/// probe file is written next to it and removed.
fn check_writable(path: &Path) -> Result<(), Failure> {
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned());
    let Some(name) = name else {
        return Err(Failure::input(anyhow!(
            "--out {}: not a file name",
            path.display()
        )));
    };
    broth::output::check_out_file(path).map_err(Failure::input)?;
    let probe = path.with_file_name(format!(".{name}.probe-{}", std::process::id()));
    atomic_write(&probe, b"").map_err(|e| {
        Failure::input(anyhow!("--out {}: cannot write there: {e}", path.display()))
    })?;
    let _ = std::fs::remove_file(&probe);
    Ok(())
}

fn write(path: &Path, bytes: &[u8]) -> Result<(), Failure> {
    atomic_write(path, bytes).with_context(|| format!("writing {}", path.display()))?;
    Ok(())
}

/// The environment the scenario names.
fn environment(s: &broth::scenario::Scenario) -> Result<Environment, Failure> {
    Environment::unattended(s).map_err(|e| Failure::input(anyhow!("{e}")))
}

/// Steps the run until time `until` (or its end), calling `each` after every step.
fn run_until<E: Engine>(sim: &mut E, until: f64, mut each: impl FnMut(&E)) {
    let until = until.min(sim.core().scenario().duration());
    let bar = progress_bar((until * 1000.0).round() as u64);
    while !sim.finished() && sim.core().t() < until - 1e-9 {
        sim.step();
        each(sim);
        if sim.core().steps().is_multiple_of(1000)
            && let Some(b) = &bar
        {
            b.set_position((sim.core().t() * 1000.0) as u64);
        }
    }
    if let Some(b) = bar {
        b.finish_and_clear();
    }
}

/// The span and sampling of a replay over a run of `duration` s, checked.
fn replay_span(args: &ReplayArgs, duration: f64) -> Result<f64, Failure> {
    let to = args.to.unwrap_or(duration);
    if !(args.from >= 0.0 && args.from <= to && to <= duration) {
        return Err(Failure::input(anyhow!(
            "--from {} --to {to}: need 0 <= from <= to <= duration ({duration} s)",
            args.from
        )));
    }
    if let Some(e) = args.every
        && !(e > 0.0 && e.is_finite())
    {
        return Err(Failure::input(anyhow!(
            "--every {e}: the sampling interval must be a positive number of seconds"
        )));
    }
    Ok(to)
}

/// `broth replay` of a foraging run.
fn replay_arena(args: &ReplayArgs, a: &mut Arena) -> Result<(), Failure> {
    use broth::render::arena_replay;
    let s = &a.core().scenario().clone();
    let to = replay_span(args, s.duration())?;
    let every = arena_replay::plan_every(to - args.from, s.dt(), a.bots().len(), args.every)
        .map_err(|e| Failure::input(anyhow!(e)))?;
    check_writable(&args.out)?;
    let mut rec = arena_replay::Recorder::new(a, every, args.from, to);
    rec.observe(a);
    let target = ((to / s.dt()).round() as u64).min(a.total_steps());
    while a.core().steps() < target {
        a.step();
        rec.observe(a);
    }
    let html = rec.html();
    write(&args.out, html.as_bytes())?;
    eprintln!(
        "wrote {} ({:.1} MB, {} frames every {:.2} s over [{:.1}, {:.1}] s)",
        args.out.display(),
        html.len() as f64 / 1e6,
        rec.frames(),
        rec.every(),
        args.from,
        to
    );
    Ok(())
}

/// `broth snapshot` of a foraging run.
fn snapshot_arena(args: &SnapshotArgs, a: &mut Arena, format: Format) -> Result<(), Failure> {
    use broth::render::arena as picture;
    let s = &a.core().scenario().clone();
    if !(args.at >= 0.0 && args.at <= s.duration()) {
        return Err(Failure::input(anyhow!(
            "--at {}: allowed 0 <= at <= duration ({} s)",
            args.at,
            s.duration()
        )));
    }
    if args.congestion.is_some() {
        return Err(Failure::input(anyhow!(
            "--congestion: the congestion map is drawn on the warehouse's floor; a foraging arena has none"
        )));
    }
    let asked = args.scale.unwrap_or(still::DEFAULT_SCALE);
    let scale = asked * picture::DEFAULT_SCALE / still::DEFAULT_SCALE;
    let (w, h) = picture::size(a.params().width, a.params().height, scale);
    if f64::from(w) * f64::from(h) > MAX_PIXELS {
        return Err(Failure::input(anyhow!(
            "--scale {asked}: the picture of this arena would be {w} × {h} px; at most {:.0} million pixels are allowed",
            MAX_PIXELS / 1e6
        )));
    }
    check_writable(&args.out)?;
    let target = ((args.at / s.dt()).round() as u64).min(a.total_steps());
    while a.core().steps() < target {
        a.step();
    }
    let pic = picture::picture(a, scale);
    let bytes = match format {
        Format::Svg => pic.to_svg().into_bytes(),
        Format::Png => pic.to_png().map_err(|e| anyhow!(e))?,
    };
    write(&args.out, &bytes)?;
    eprintln!(
        "wrote {} ({} × {} px, t = {:.2} s)",
        args.out.display(),
        pic.width,
        pic.height,
        a.core().t()
    );
    Ok(())
}

/// `broth replay`.
pub fn replay(args: &ReplayArgs) -> Result<(), Failure> {
    let s = args.run.load()?;
    let sim = match environment(&s)? {
        Environment::Foraging(mut a) => return replay_arena(args, &mut a),
        Environment::Warehouse(sim) => sim,
    };
    let mut sim = *sim;
    let to = replay_span(args, sim.core().scenario().duration())?;
    let sizes = replay::Sizes::of(&sim);
    let plan = replay::plan(
        &sizes,
        to - args.from,
        sim.core().scenario().dt(),
        args.every,
    )
    .map_err(|e| Failure::input(anyhow!(e)))?;
    check_writable(&args.out)?;
    for n in &plan.notes {
        eprintln!("replay: {n}");
    }
    let mut rec = Recorder::new(&sim, &plan, args.from, to);
    rec.observe(&sim);
    run_until(&mut sim, to, |s| rec.observe(s));
    let planned = rec.notes().len();
    let html = rec.html_bounded();
    for n in &rec.notes()[planned..] {
        eprintln!("replay: {n}");
    }
    write(&args.out, html.as_bytes())?;
    eprintln!(
        "wrote {} ({:.1} MB, {} frames every {:.2} s over [{:.1}, {:.1}] s, {} detail)",
        args.out.display(),
        html.len() as f64 / 1e6,
        rec.frames(),
        rec.every(),
        args.from,
        to,
        match rec.detail() {
            replay::Detail::Full => "full",
            replay::Detail::Lean => "lean",
        }
    );
    Ok(())
}

/// The scale of a still: the one asked for, or the default shrunk to fit
/// [`MAX_PIXELS`] (with a note for stderr); an asked-for scale whose picture
/// passes the bound is refused. The scale is already checked to be in range.
fn snapshot_scale(
    scene: &Scene,
    asked: Option<f64>,
    heat: bool,
) -> Result<(f64, Option<String>), Failure> {
    let scale = asked.unwrap_or(still::DEFAULT_SCALE);
    let pixels = |s: f64| {
        let (w, h) = still::size(scene, s, heat);
        (w, h, f64::from(w) * f64::from(h))
    };
    let (w, h, px) = pixels(scale);
    if px <= MAX_PIXELS {
        return Ok((scale, None));
    }
    // The map dominates the picture, so its area scales with scale²; shrink
    // a little more until the whole picture (margins, legend) fits.
    let mut fit = scale * (MAX_PIXELS / px).sqrt();
    while pixels(fit).2 > MAX_PIXELS {
        fit *= 0.99;
    }
    if asked.is_some() {
        return Err(Failure::input(anyhow!(
            "--scale {scale}: the picture of this {:.0} × {:.0} u world would be {w} × {h} px; at most {:.0} million pixels are allowed: use --scale {:.3} or less (or leave --scale out to get the largest that fits)",
            scene.width,
            scene.length,
            MAX_PIXELS / 1e6,
            (fit * 1000.0).floor() / 1000.0
        )));
    }
    let (fw, fh, _) = pixels(fit);
    Ok((
        fit,
        Some(format!(
            "snapshot: at the default {scale} px per u this {:.0} × {:.0} u world would be {w} × {h} px, over the {:.0} million pixel bound; drawn at {fit:.3} px per u instead ({fw} × {fh} px)",
            scene.width,
            scene.length,
            MAX_PIXELS / 1e6
        )),
    ))
}

/// `broth snapshot`.
pub fn snapshot(args: &SnapshotArgs) -> Result<(), Failure> {
    let format = format_of(&args.out)?;
    if let Some(s) = args.scale
        && !(s > 0.0 && s <= 50.0)
    {
        return Err(Failure::input(anyhow!(
            "--scale {s}: allowed 0 < scale <= 50 px per u"
        )));
    }
    let s = args.run.load()?;
    let sim = match environment(&s)? {
        Environment::Foraging(mut a) => return snapshot_arena(args, &mut a, format),
        Environment::Warehouse(sim) => sim,
    };
    let mut sim = *sim;
    let duration = sim.core().scenario().duration();
    if !(args.at >= 0.0 && args.at <= duration) {
        return Err(Failure::input(anyhow!(
            "--at {}: allowed 0 <= at <= duration ({duration} s)",
            args.at
        )));
    }
    let scene = Scene::of(&sim);
    let (scale, note) = snapshot_scale(&scene, args.scale, args.congestion.is_some())?;
    check_writable(&args.out)?;
    if let Some(n) = note {
        eprintln!("{n}");
    }
    let mut heat = args.congestion.map(|_| Congestion::new(&sim));
    run_until(&mut sim, args.at, |s| {
        if let Some(h) = heat.as_mut() {
            h.observe(s);
        }
    });
    let layer = heat
        .as_ref()
        .zip(args.congestion)
        .map(|(map, layer)| still::Heat { map, layer });
    let pic = still::picture(&scene, &Frame::capture(&sim), scale, layer);
    let bytes = match format {
        Format::Svg => pic.to_svg().into_bytes(),
        Format::Png => pic.to_png().map_err(|e| anyhow!(e))?,
    };
    write(&args.out, &bytes)?;
    eprintln!(
        "wrote {} ({} × {} px at {scale:.3} px per u, t = {:.2} s{})",
        args.out.display(),
        pic.width,
        pic.height,
        sim.core().t(),
        match args.congestion {
            Some(l) => format!(", congestion layer `{}`", l.name()),
            None => String::new(),
        }
    );
    Ok(())
}

/// Before a run folder is plotted: a commit cut short is finished, and its
/// files must match the digests its manifest records (a sweep folder's
/// damaged runs are left out by the sweep reader instead).
fn check_run_folder(dir: &Path) -> Result<(), Failure> {
    broth::output::settle(dir).map_err(Failure::input)?;
    let Ok(m) = broth::output::read_manifest(dir) else {
        return Ok(());
    };
    if m.kind() != Some(broth::output::FolderKind::Run) {
        return Ok(());
    }
    let wrong = broth::output::digest::check_set(dir, &m);
    if wrong.is_empty() {
        return Ok(());
    }
    Err(Failure::input(anyhow!(
        "{}: the run's results are damaged, so there is nothing to plot: {}",
        dir.display(),
        wrong.join("; ")
    )))
}

/// `broth plot`.
pub fn plot(args: &PlotArgs) -> Result<(), Failure> {
    let format = format_of(&args.out)?;
    let mut cols = vec![args.x.as_str(), args.y.as_str()];
    if let Some(b) = &args.by {
        cols.push(b);
    }
    check_run_folder(&args.dir)?;
    let runs = plot::read_sweep(&args.dir, &cols).map_err(|e| Failure::input(anyhow!(e)))?;
    if let Some(note) = &runs.note {
        eprintln!("plot: {note}");
    }
    let spec = PlotSpec {
        x: args.x.clone(),
        y: args.y.clone(),
        by: args.by.clone(),
        title: args.title.clone(),
        points: args.points,
    };
    let p = plot::build(&runs, &spec).map_err(|e| Failure::input(anyhow!(e)))?;
    let bytes = match format {
        Format::Svg => plot::to_svg(&p).map_err(|e| anyhow!(e))?.into_bytes(),
        Format::Png => plot::to_png(&p).map_err(|e| anyhow!(e))?,
    };
    write(&args.out, &bytes)?;
    eprintln!(
        "wrote {} ({} runs, {} series)",
        args.out.display(),
        p.runs,
        p.series.len()
    );
    Ok(())
}
