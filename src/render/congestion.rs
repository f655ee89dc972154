//! The congestion map: per floor cell, the robot time spent blocked or
//! avoiding, in robot-milliseconds, accumulated by an observer of the run
//! (the simulation keeps no such counts). Each step adds its length to the
//! cell of every robot it counts, so steps of any length weigh by time.
//!
//! A robot-step counts as **blocked** when the robot stands still while it
//! has somewhere to go: under a collision penalty after a refused move
//! (`t < blocked_until`), or in a driving stage (to a bucket, a station or
//! a storage spot) in program mode with zero velocity (waiting at a queue
//! or for an occupied waypoint). It counts as **avoiding** when the robot
//! is in avoidance mode and not blocked. Each robot-step falls in at most
//! one of the two, at the cell holding the robot's centre after the step.
//!
//! Cells are squares of side `max(2·robot radius, √(area / max cells))`
//! covering the map from its lower-left corner, so the map of any world
//! holds at most about [`MAX_CELLS`] cells (a still's; the replay uses
//! fewer).

use crate::engine::Engine;
use crate::sim::Simulation;
use crate::world::{Robot, Stage};
use glam::DVec2;

/// The most cells a congestion map holds (about; the last row and column
/// may be partial).
pub const MAX_CELLS: f64 = 65_536.0;

/// Robot-seconds per unit of a cell's count (counts are robot-milliseconds).
pub const SECONDS_PER_COUNT: f64 = 0.001;

/// Which counts a picture shows; parsed from its name (`all`, `blocked`,
/// `avoiding`) by `FromStr`, which the binary's `--congestion` uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HeatLayer {
    /// Blocked and avoiding robot-steps together.
    All,
    /// Robots standing still with somewhere to go.
    Blocked,
    /// Robots in avoidance mode.
    Avoiding,
}

impl HeatLayer {
    /// Every layer, in the order of its names.
    pub const ALL: [HeatLayer; 3] = [HeatLayer::All, HeatLayer::Blocked, HeatLayer::Avoiding];

    /// The layer's name, as on the command line.
    pub fn name(self) -> &'static str {
        match self {
            HeatLayer::All => "all",
            HeatLayer::Blocked => "blocked",
            HeatLayer::Avoiding => "avoiding",
        }
    }
    /// The layers' names, for messages: `all, blocked, avoiding`.
    pub fn names() -> String {
        HeatLayer::ALL.map(HeatLayer::name).join(", ")
    }

    /// What the layer counts, for legends.
    pub fn describe(self) -> &'static str {
        match self {
            HeatLayer::All => "blocked or avoiding",
            HeatLayer::Blocked => "blocked (refused move or waiting)",
            HeatLayer::Avoiding => "avoiding",
        }
    }
}

/// A name that is no [`HeatLayer`].
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown congestion layer `{0}`; allowed: {names}", names = HeatLayer::names())]
pub struct UnknownLayer(pub String);

impl std::str::FromStr for HeatLayer {
    type Err = UnknownLayer;

    fn from_str(s: &str) -> Result<HeatLayer, UnknownLayer> {
        HeatLayer::ALL
            .into_iter()
            .find(|l| l.name() == s)
            .ok_or_else(|| UnknownLayer(s.to_string()))
    }
}

/// What one robot is doing, for the map.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Congested {
    Blocked,
    Avoiding,
}

/// Classifies a robot after a step ending at time `t` (see the module docs).
pub fn classify(r: &Robot, t: f64) -> Option<Congested> {
    if t < r.blocked_until {
        return Some(Congested::Blocked);
    }
    if r.avoiding() {
        return Some(Congested::Avoiding);
    }
    let driving = matches!(
        r.stage(),
        Stage::ToBucket | Stage::ToStation | Stage::ToSpot
    );
    (driving && r.vel == DVec2::ZERO).then_some(Congested::Blocked)
}

/// Per-cell blocked and avoiding robot time, in robot-milliseconds.
#[derive(Debug, Clone, PartialEq)]
pub struct Congestion {
    /// Cell side, u.
    pub cell: f64,
    /// Cells across (x) and along (y).
    pub nx: usize,
    pub ny: usize,
    /// Blocked robot-milliseconds per cell, row by row from y = 0 upwards.
    pub blocked: Vec<u32>,
    /// Avoiding robot-milliseconds per cell, same order.
    pub avoiding: Vec<u32>,
    /// Steps observed.
    pub steps: u64,
    /// Simulated time at the start of the first and the end of the last
    /// observed step, s: the window the counts cover.
    pub from: f64,
    pub to: f64,
}

impl Congestion {
    /// An empty map of the run's floor with at most about [`MAX_CELLS`] cells.
    pub fn new(sim: &Simulation) -> Congestion {
        Congestion::with_cells(sim, MAX_CELLS)
    }

    /// An empty map with at most about `max_cells` cells.
    pub fn with_cells(sim: &Simulation, max_cells: f64) -> Congestion {
        let size = sim.world().layout.size;
        let (w, l) = (size.width, size.length);
        let mut cell = (2.0 * sim.table().robot_radius).max((w * l / max_cells).sqrt());
        let cells = |c: f64| (((w / c).ceil()).max(1.0), ((l / c).ceil()).max(1.0));
        // Rounding up each side can pass the bound on a long, thin floor:
        // widen the cells until the whole grid fits.
        while cells(cell).0 * cells(cell).1 > max_cells {
            cell *= 1.01;
        }
        let (nx, ny) = (cells(cell).0 as usize, cells(cell).1 as usize);
        Congestion {
            cell,
            nx,
            ny,
            blocked: vec![0; nx * ny],
            avoiding: vec![0; nx * ny],
            steps: 0,
            from: sim.core().t(),
            to: sim.core().t(),
        }
    }

    /// The cell holding point `p` (clamped onto the map).
    pub fn cell_of(&self, p: DVec2) -> usize {
        let cx = ((p.x / self.cell).floor().max(0.0) as usize).min(self.nx - 1);
        let cy = ((p.y / self.cell).floor().max(0.0) as usize).min(self.ny - 1);
        cy * self.nx + cx
    }

    /// Counts every robot's state after the step just taken.
    pub fn observe(&mut self, sim: &Simulation) {
        if self.steps == 0 {
            self.from = sim.core().t() - sim.last_dt();
        }
        let ms = (sim.last_dt() / SECONDS_PER_COUNT).round() as u32;
        self.steps += 1;
        self.to = sim.core().t();
        for r in &sim.world().robots {
            let Some(c) = classify(r, sim.core().t()) else {
                continue;
            };
            let k = self.cell_of(r.pos);
            let v = match c {
                Congested::Blocked => &mut self.blocked[k],
                Congested::Avoiding => &mut self.avoiding[k],
            };
            *v = v.saturating_add(ms);
        }
    }

    /// The counts of one layer, robot-milliseconds per cell.
    pub fn layer(&self, layer: HeatLayer) -> Vec<u32> {
        match layer {
            HeatLayer::All => self
                .blocked
                .iter()
                .zip(&self.avoiding)
                .map(|(a, b)| a.saturating_add(*b))
                .collect(),
            HeatLayer::Blocked => self.blocked.clone(),
            HeatLayer::Avoiding => self.avoiding.clone(),
        }
    }

    /// Robot-seconds of one layer over the whole map.
    pub fn total_seconds(&self, layer: HeatLayer) -> f64 {
        self.layer(layer).iter().map(|&x| x as f64).sum::<f64>() * SECONDS_PER_COUNT
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn layers_parse_from_their_names() {
        for l in HeatLayer::ALL {
            assert_eq!(l.name().parse(), Ok(l));
        }
        let e = "heat".parse::<HeatLayer>().unwrap_err().to_string();
        assert_eq!(
            e,
            "unknown congestion layer `heat`; allowed: all, blocked, avoiding"
        );
    }
    use crate::scenario::builtin;

    #[test]
    fn cells_stay_under_the_bound_and_cover_the_map() {
        for set in [vec![], vec!["world.scale=500".to_string()]] {
            let s = builtin(&set).unwrap();
            let sim = Simulation::new(&s);
            let c = Congestion::new(&sim);
            let size = sim.world().layout.size;
            assert!(
                (c.nx * c.ny) as f64 <= MAX_CELLS * 1.05,
                "{} × {}",
                c.nx,
                c.ny
            );
            assert!(c.nx as f64 * c.cell >= size.width && c.ny as f64 * c.cell >= size.length);
            assert!(c.cell >= 2.0 * s.world().unwrap().robot_radius);
            assert_eq!(
                c.cell_of(DVec2::new(size.width, size.length)),
                c.nx * c.ny - 1
            );
            assert_eq!(c.cell_of(DVec2::new(-1.0, -1.0)), 0);
        }
    }

    #[test]
    fn counts_match_the_robots_classified_each_step() {
        let s = builtin(&["duration=20".to_string()]).unwrap();
        let mut sim = Simulation::new(&s);
        let mut c = Congestion::new(&sim);
        let (mut blocked, mut avoiding) = (0u64, 0u64);
        while !sim.finished() {
            sim.step();
            c.observe(&sim);
            let ms = (sim.last_dt() * 1000.0).round() as u64;
            for r in &sim.world().robots {
                match classify(r, sim.core().t()) {
                    Some(Congested::Blocked) => blocked += ms,
                    Some(Congested::Avoiding) => avoiding += ms,
                    None => {}
                }
            }
        }
        let sum = |v: &[u32]| v.iter().map(|&x| x as u64).sum::<u64>();
        assert_eq!(sum(&c.blocked), blocked);
        assert_eq!(sum(&c.avoiding), avoiding);
        assert!(blocked > 0 && avoiding > 0, "{blocked} {avoiding}");
        assert_eq!(c.steps, sim.core().steps());
        let all = c.total_seconds(HeatLayer::All);
        assert!((all - (blocked + avoiding) as f64 / 1000.0).abs() < 1e-6);
    }
}
