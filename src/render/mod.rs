//! Pictures of runs and sweeps: the replay viewer (one self-contained HTML
//! file), stills of the world (SVG or PNG) and plots of sweeps.
//!
//! Everything here reads a [`Simulation`](crate::sim::Simulation) or result
//! tables and returns bytes or text; the CLI writes them through `output`.
//! The still and the viewer share one palette ([`style`]) and one way of
//! drawing: robots are discs coloured by mode (program, avoidance, blocked)
//! with a white heading tick, a dot in the colour of the running action, and
//! a thick rim over their bucket when carrying one; buckets are squares
//! filled from the bottom by their letters; stations are rings, filled
//! while busy, with the number of queued robots; lanes are grey lines with
//! arrows on one-way lanes; storage spots are square outlines; the
//! congestion map paints the floor in purples where robots stood blocked or
//! avoided.
//!
//! Layers, each knowing only those below it: `font` → `raster` (plotters'
//! bitmap backend with its text) → `canvas` (display list → SVG or PNG);
//! `style` (palette) and `frame`, `congestion` (read a `Simulation`) beside
//! them; `still`, `replay` and `plot` on top, with `arena` and
//! `arena_replay` drawing the foraging arena the same way.

pub mod arena;
pub mod arena_replay;
pub mod canvas;
pub mod congestion;
pub mod error;
pub mod font;
pub mod frame;
pub mod plot;
pub mod raster;
pub mod replay;
pub mod still;
pub mod style;

pub use canvas::{Picture, Shape};
pub use error::RenderError;
pub use frame::{Frame, Scene};
pub use plot::{Plot, PlotSpec};
pub use replay::Recorder;
