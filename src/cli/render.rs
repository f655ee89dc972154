//! `broth replay`, `broth snapshot` and `broth plot`: pictures of runs and sweeps.

use super::Failure;
use super::RunScenario;
use super::run::progress_bar;
use crate::output::atomic_write;
use crate::render::{Frame, PlotSpec, Recorder, Scene, plot, replay, still};
use crate::sim::Simulation;
use anyhow::{Context, anyhow};
use std::path::{Path, PathBuf};

/// The largest replay data `broth replay` records, bytes (before encoding).
pub const MAX_REPLAY_BYTES: f64 = 100.0e6;
/// The largest still `broth snapshot` draws, pixels.
pub const MAX_PIXELS: f64 = 64.0e6;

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
    /// Sampling interval, s (default 0.1 s, coarser when needed to keep the file under about 10 MB).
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
    /// Pixels per map unit.
    #[arg(long, default_value_t = still::DEFAULT_SCALE)]
    pub scale: f64,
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

/// Steps the run until time `until` (or its end), calling `each` after every step.
fn run_until(sim: &mut Simulation, until: f64, mut each: impl FnMut(&Simulation)) {
    let target = ((until / sim.scenario.dt).round() as u64).min(sim.total_steps);
    let bar = progress_bar(target);
    while sim.steps < target {
        sim.step();
        each(sim);
        if sim.steps.is_multiple_of(1000)
            && let Some(b) = &bar
        {
            b.set_position(sim.steps);
        }
    }
    if let Some(b) = bar {
        b.finish_and_clear();
    }
}

fn new_sim(run: &RunScenario) -> Result<Simulation, Failure> {
    Ok(Simulation::new(&run.load()?))
}

/// `broth replay`.
pub fn replay(args: &ReplayArgs) -> Result<(), Failure> {
    let mut sim = new_sim(&args.run)?;
    let duration = sim.scenario.duration;
    let to = args.to.unwrap_or(duration);
    if !(args.from >= 0.0 && args.from <= to && to <= duration) {
        return Err(Failure::input(anyhow!(
            "--from {} --to {to}: need 0 <= from <= to <= duration ({duration} s)",
            args.from
        )));
    }
    let every = match args.every {
        Some(e) if !(e > 0.0 && e.is_finite()) => {
            return Err(Failure::input(anyhow!(
                "--every {e}: the sampling interval must be a positive number of seconds"
            )));
        }
        Some(e) => e,
        None => {
            let per = replay::frame_bytes(
                sim.world.robots.len(),
                sim.methods.len(),
                sim.world.buckets.len(),
                sim.world.stations.len(),
            );
            replay::auto_every(to - args.from, sim.scenario.dt, per)
        }
    };
    let per = replay::frame_bytes(
        sim.world.robots.len(),
        sim.methods.len(),
        sim.world.buckets.len(),
        sim.world.stations.len(),
    ) as f64;
    let frames = ((to - args.from) / every).floor() + 1.0;
    if frames * per > MAX_REPLAY_BYTES {
        let least = (to - args.from) / (MAX_REPLAY_BYTES / per - 1.0).max(1.0);
        return Err(Failure::input(anyhow!(
            "--every {every}: {frames:.0} frames of {per:.0} bytes over [{}, {to}] s would take {:.0} MB; \
             at most {:.0} MB are allowed: sample every {least:.3} s or more, or shorten --from/--to",
            args.from,
            frames * per / 1e6,
            MAX_REPLAY_BYTES / 1e6
        )));
    }
    check_writable(&args.out)?;
    let mut rec = Recorder::new(&sim, every, args.from, to);
    rec.observe(&sim);
    run_until(&mut sim, to, |s| rec.observe(s));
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

/// `broth snapshot`.
pub fn snapshot(args: &SnapshotArgs) -> Result<(), Failure> {
    let format = format_of(&args.out)?;
    if !(args.scale > 0.0 && args.scale <= 50.0) {
        return Err(Failure::input(anyhow!(
            "--scale {}: allowed 0 < scale <= 50 px per u",
            args.scale
        )));
    }
    let mut sim = new_sim(&args.run)?;
    let duration = sim.scenario.duration;
    if !(args.at >= 0.0 && args.at <= duration) {
        return Err(Failure::input(anyhow!(
            "--at {}: allowed 0 <= at <= duration ({duration} s)",
            args.at
        )));
    }
    let (w, h) = still::size(&Scene::of(&sim), args.scale);
    let pixels = f64::from(w) * f64::from(h);
    if pixels > MAX_PIXELS {
        let fit = args.scale * (MAX_PIXELS / pixels).sqrt();
        return Err(Failure::input(anyhow!(
            "--scale {}: the picture of this world would be {w} × {h} px; at most {:.0} million pixels are allowed: use --scale {:.3} or less",
            args.scale,
            MAX_PIXELS / 1e6,
            fit * 0.99
        )));
    }
    check_writable(&args.out)?;
    run_until(&mut sim, args.at, |_| {});
    let pic = still::picture(&Scene::of(&sim), &Frame::capture(&sim), args.scale);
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
        sim.t
    );
    Ok(())
}

/// `broth plot`.
pub fn plot(args: &PlotArgs) -> Result<(), Failure> {
    let format = format_of(&args.out)?;
    let mut cols = vec![args.x.as_str(), args.y.as_str()];
    if let Some(b) = &args.by {
        cols.push(b);
    }
    let rows = plot::read_sweep(&args.dir, &cols).map_err(|e| Failure::input(anyhow!(e)))?;
    let spec = PlotSpec {
        x: args.x.clone(),
        y: args.y.clone(),
        by: args.by.clone(),
        title: args.title.clone(),
        points: args.points,
    };
    let p = plot::build(&rows, &spec).map_err(|e| Failure::input(anyhow!(e)))?;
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
