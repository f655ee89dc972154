//! The compact layout of the original simulator, generated from the world
//! parameters: the waypoint graph, storage spots and station queues.
//!
//! The pattern (see `docs/model.md`, "World and layout"; measured from the
//! original's own generated graph for the default world):
//!
//! * Waypoints sit on a grid of spacing `s = 2·bucket_radius + 2·tolerance`
//!   (13 u by default). The first column lies [`STATION_LINK`] (22.5 u)
//!   inside the letter-station line `x = station_radius`, and as many
//!   columns follow as leave at least that gap to the word-station line
//!   `x = width − station_radius`; the first row lies `robot_radius + s/2`
//!   (10.5 u) from the bottom wall. Default: 12 columns at x = 27.5 … 170.5
//!   and 22 rows at y = 10.5 … 283.5.
//! * **Rows** follow `TT (SS T SS T SS TT)…`: one-way **travel rows** (T),
//!   their directions alternating −x, +x, −x, … from the bottom, and
//!   two-way **storage rows** (S) in pairs between them, with pairs of
//!   travel rows at both ends and between blocks. As many whole blocks of
//!   ten rows as fit: 22 rows (10 travel, 12 storage) by default.
//! * **Columns**: the two outer columns on each side are one-way (+y then
//!   −y on the left, +y then −y on the right: x = 27.5 ↑, 40.5 ↓, 157.5 ↑,
//!   170.5 ↓ by default); between them, blocks of at most four two-way
//!   **storage columns** separated by one-way +y **aisles** (default: 3
//!   storage columns, the aisle at x = 92.5, 4 storage columns).
//! * A storage row's node on a storage column is a **storage spot** (84 by
//!   default, for 68 buckets). Loaded robots may enter no spot but their
//!   destination, so they move along y only on the one-way columns; empty
//!   robots drive under buckets.
//! * **Stations** sit off the grid: letter stations on `x = station_radius`,
//!   word stations on `x = width − station_radius`, each kind spread evenly
//!   along y at `length·k/(n+1)` (letter 75, 150, 225; word 37.5·k by
//!   default). Each has a queue of three waypoints [`QUEUE_GAP`] (12.5 u)
//!   apart, approach → service → exit, flowing +y at letter stations and −y
//!   at word stations (the direction of the outer column beside them); the
//!   approach is entered from, and the exit leads to, the nearest node of
//!   that outer column, by diagonal links 22.5–25 u long.
//!
//! `scale` tiles this world in both directions (see [`tiling`]): `n =
//! round(scale)` copies of it, `tiles_x × tiles_y` with the floor as square
//! as the factors of `n` allow. Every tile keeps its own grid, storage spots
//! and stations, so the travel distances inside a tile are the original's.
//! Between two tiles side by side lies a **station strip**: the word stations
//! of the left tile and the letter stations of the right one. The grid columns
//! run on through the tiles above and below (the tile gap is one longer
//! edge), and each tile's bottom row (−x) and top row (+x) run on across the
//! strips into the neighbouring tiles, clear of the station queues; so
//! circulation stays one-way and strongly connected across tile boundaries.

use super::WorldParams;
use crate::world::ids::{NodeId, StationId};
use glam::DVec2;
use petgraph::graph::{DiGraph, NodeIndex};
use std::cell::Cell;

/// Distance from a station line to the nearest grid column, u (the
/// original's world: letter stations at x = 5, first column at x = 27.5).
pub const STATION_LINK: f64 = 22.5;
/// Distance between the three waypoints of a station queue, u.
pub const QUEUE_GAP: f64 = 12.5;
/// Rows in one repeating block of the row pattern `SS T SS T SS TT`.
const BLOCK_ROWS: usize = 10;

/// What a waypoint is for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NodeKind {
    /// Part of a travel row or column.
    Travel,
    /// A bucket storage spot (loaded robots may only enter their destination).
    Storage,
    /// A station queue waypoint.
    Queue(StationId, QueueRole),
}

/// The three waypoints of a station queue.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum QueueRole {
    Approach,
    Service,
    Exit,
}

/// Word or letter station.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StationKind {
    Word,
    Letter,
}

impl StationKind {
    /// `word` or `letter`, as messages name the kind.
    pub fn name(self) -> &'static str {
        match self {
            StationKind::Word => "word",
            StationKind::Letter => "letter",
        }
    }
}

/// Where a station is and its queue waypoints.
#[derive(Debug, Clone)]
pub struct StationSite {
    pub kind: StationKind,
    /// The tile it belongs to (row-major from the bottom left).
    pub tile: usize,
    /// Centre of the station disc (its service waypoint), u.
    pub pos: DVec2,
    pub approach: NodeId,
    pub service: NodeId,
    pub exit: NodeId,
}

/// Counts after applying `scale`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WorldSize {
    /// Map width, u (`tiles_x` tile widths).
    pub width: f64,
    /// Map length, u (`tiles_y` tile lengths).
    pub length: f64,
    pub buckets: usize,
    pub word_stations: usize,
    pub letter_stations: usize,
    /// Tiles across (x) and along (y); 1 × 1 at scale 1.
    pub tiles_x: usize,
    pub tiles_y: usize,
    /// Size of one tile (the unscaled map), u.
    pub tile: DVec2,
}

/// The tile grid for `scale`: `n = max(1, round(scale))` tiles of `tile_w ×
/// tile_l` u, arranged as the factor pair `tiles_x × tiles_y = n` whose floor
/// is nearest to square (smallest |ln(width / length)|; ties: more tiles
/// across). A prime `n` therefore gives one row of tiles.
pub fn tiling(scale: f64, tile_w: f64, tile_l: f64) -> (usize, usize) {
    let n = (scale.round().max(1.0)) as usize;
    let mut best = (n, 1);
    let mut best_score = f64::INFINITY;
    let mut a = 1;
    while a * a <= n {
        if n.is_multiple_of(a) {
            for (nx, ny) in [(n / a, a), (a, n / a)] {
                let score = ((nx as f64 * tile_w) / (ny as f64 * tile_l)).ln().abs();
                if score < best_score - 1e-12 || (score <= best_score + 1e-12 && nx > best.0) {
                    best = (nx, ny);
                    best_score = score;
                }
            }
        }
        a += 1;
    }
    best
}

impl WorldSize {
    /// Applies the layout scale to the world parameters: the tile grid of
    /// [`tiling`], and the buckets and stations of one tile times the tiles.
    pub fn of(w: &WorldParams) -> Self {
        let (nx, ny) = tiling(w.scale, w.width, w.length);
        Self::tiled(w, nx, ny)
    }

    /// The world of `nx × ny` tiles of `w`'s map.
    fn tiled(w: &WorldParams, nx: usize, ny: usize) -> Self {
        let n = nx * ny;
        WorldSize {
            width: nx as f64 * w.width,
            length: ny as f64 * w.length,
            buckets: w.buckets as usize * n,
            word_stations: w.word_stations as usize * n,
            letter_stations: w.letter_stations as usize * n,
            tiles_x: nx,
            tiles_y: ny,
            tile: DVec2::new(w.width, w.length),
        }
    }

    /// Number of tiles.
    pub fn tiles(&self) -> usize {
        self.tiles_x * self.tiles_y
    }
}

/// The generated layout: plain data, fixed during a run.
#[derive(Debug, Clone)]
pub struct Layout {
    pub size: WorldSize,
    /// Waypoint spacing inside a tile, u.
    pub spacing: f64,
    /// Grid columns and rows over all tiles (station queues lie outside the grid).
    pub cols: usize,
    pub rows: usize,
    /// Grid columns and rows of one tile.
    pub tile_cols: usize,
    pub tile_rows: usize,
    /// x of each grid column and y of each grid row, u (increasing).
    pub col_x: Vec<f64>,
    pub row_y: Vec<f64>,
    /// Waypoint positions, indexed by `NodeId`.
    pub pos: Vec<DVec2>,
    pub kind: Vec<NodeKind>,
    /// The waypoint graph as petgraph; node index `i` is `NodeId(i)`; edge
    /// weight is length, u. The layout's connectivity check reads it; the
    /// planner and the pictures use the CSR arrays below, which hold the
    /// same edges.
    pub graph: DiGraph<(), f64>,
    /// Outgoing neighbours per node (CSR form of `graph`, sorted by target id).
    pub out_start: Vec<u32>,
    pub out_to: Vec<NodeId>,
    pub out_len: Vec<f64>,
    /// Storage spots, in row-major order.
    pub storage: Vec<NodeId>,
    /// Waypoints robots may start on (travel and storage), in id order.
    pub start_nodes: Vec<NodeId>,
    /// Word stations first, then letter stations; each kind tile by tile.
    pub stations: Vec<StationSite>,
    /// Position of grid column 0, row 0 inside a tile, u.
    pub origin: DVec2,
    /// Grid cell (row-major) → node.
    grid: Vec<Option<NodeId>>,
    /// The world table that generated the layout.
    params: WorldParams,
}

/// How a grid column carries traffic.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum ColKind {
    /// One-way, +y.
    Up,
    /// One-way, −y.
    Down,
    /// Two-way; its storage-row nodes are storage spots.
    Storage,
}

struct Dims {
    size: WorldSize,
    s: f64,
    x0: f64,
    y0: f64,
    cols: Vec<ColKind>,
    /// Per row: is it a travel row?
    rows: Vec<bool>,
}

/// The column pattern for `n` columns: `↑ ↓`, storage blocks of at most four
/// separated by `↑` aisles, `↑ ↓`.
fn column_pattern(n: usize) -> Vec<ColKind> {
    let inner = n - 4;
    let blocks = (inner + 1).div_ceil(5);
    let storage = inner - (blocks - 1);
    let mut cols = vec![ColKind::Up, ColKind::Down];
    for b in 0..blocks {
        // Smaller blocks first: block b gets its share of the storage columns.
        let size = storage * (b + 1) / blocks - storage * b / blocks;
        if b > 0 {
            cols.push(ColKind::Up);
        }
        cols.extend(std::iter::repeat_n(ColKind::Storage, size));
    }
    cols.extend([ColKind::Up, ColKind::Down]);
    cols
}

/// The row pattern for `blocks` blocks: `TT (SS T SS T SS TT)…`.
fn row_pattern(blocks: usize) -> Vec<bool> {
    let mut rows = vec![true, true];
    for _ in 0..blocks {
        rows.extend([
            false, false, true, false, false, true, false, false, true, true,
        ]);
    }
    rows
}

/// Why a world cannot be laid out; each message says what is needed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LayoutError {
    /// Waypoints closer than a robot's diameter.
    #[error(
        "waypoint spacing 2·bucket_radius + 2·tolerance = {spacing} u is less than a robot's diameter {diameter} u; robots on neighbouring waypoints would overlap"
    )]
    Spacing {
        /// Waypoint spacing, u.
        spacing: f64,
        /// A robot's diameter, u.
        diameter: f64,
    },
    /// Fewer than five waypoint columns between the station lines.
    #[error(
        "the map is too narrow: width {width} u holds {columns} waypoint columns of spacing {spacing} u between the station lines, and the layout needs at least 5 (two one-way columns each side and one storage column)"
    )]
    TooNarrow {
        /// Map width, u.
        width: f64,
        /// Waypoint columns that fit.
        columns: i64,
        /// Waypoint spacing, u.
        spacing: f64,
    },
    /// No whole block of waypoint rows.
    #[error(
        "the map is too short: length {length} u holds no block of {BLOCK_ROWS} waypoint rows of spacing {spacing} u (at least {needed} u are needed)"
    )]
    TooShort {
        /// Map length, u.
        length: f64,
        /// Waypoint spacing, u.
        spacing: f64,
        /// The shortest length that holds a block, u.
        needed: f64,
    },
    /// More buckets than storage spots.
    #[error(
        "{buckets} buckets do not fit: the layout has only {spots} storage spots (scale {scale}); at most {spots} buckets are allowed"
    )]
    TooManyBuckets {
        buckets: usize,
        spots: usize,
        scale: f64,
    },
    /// More robots than waypoints.
    #[error(
        "{robots} robots do not fit: the layout has {waypoints} waypoints; use at most {waypoints} robots or a larger `scale`"
    )]
    TooManyRobots { robots: u32, waypoints: usize },
    /// No station of a kind.
    #[error("the world has no {} stations; at least 1 is needed", kind.name())]
    NoStations { kind: StationKind },
    /// Stations of a kind too close together along the edge for their queues.
    #[error(
        "{n} {} stations do not fit along the {edge:.0} u edge: stations {gap:.1} u apart, and each station queue needs {need:.1} u",
        kind.name()
    )]
    StationsTooClose {
        n: usize,
        kind: StationKind,
        /// The edge's length, u.
        edge: f64,
        /// The stations' spacing along it, u.
        gap: f64,
        /// The spacing a station queue needs, u.
        need: f64,
    },
    /// Waypoints that cannot reach the rest of the graph or cannot be
    /// reached from it: the waypoint graph is not one strongly connected
    /// component.
    #[error(
        "the waypoint graph is not strongly connected: {outside} of {total} waypoints cannot both reach and be reached from the largest strongly connected part ({parts} parts); among them {which}"
    )]
    NotStronglyConnected {
        /// Waypoints in all.
        total: usize,
        /// Waypoints outside the largest strongly connected component.
        outside: usize,
        /// Strongly connected components.
        parts: usize,
        /// The first few of those waypoints: id, what it is and where.
        which: String,
    },
}

fn dims(w: &WorldParams) -> Result<Dims, LayoutError> {
    dims_of(w, WorldSize::of(w))
}

/// [`dims`] for a world of `size` (its tiles need not be `w.scale`'s).
fn dims_of(w: &WorldParams, size: WorldSize) -> Result<Dims, LayoutError> {
    let s = 2.0 * w.bucket_radius + 2.0 * w.tolerance;
    if s < 2.0 * w.robot_radius {
        return Err(LayoutError::Spacing {
            spacing: s,
            diameter: 2.0 * w.robot_radius,
        });
    }
    // One tile is laid out; `scale` repeats it.
    let x0 = w.station_radius + STATION_LINK;
    let span_x = w.width - 2.0 * (w.station_radius + STATION_LINK);
    let n_cols = if span_x >= 0.0 {
        (span_x / s + 1e-9).floor() as i64 + 1
    } else {
        0
    };
    if n_cols < 5 {
        return Err(LayoutError::TooNarrow {
            width: w.width,
            columns: n_cols,
            spacing: s,
        });
    }
    let y0 = w.robot_radius + s / 2.0;
    let span_y = w.length - 2.0 * y0 - s;
    let blocks = if span_y > 0.0 {
        (span_y / (BLOCK_ROWS as f64 * s) + 1e-9).floor() as usize
    } else {
        0
    };
    if blocks < 1 {
        return Err(LayoutError::TooShort {
            length: w.length,
            spacing: s,
            needed: 2.0 * y0 + s * (BLOCK_ROWS as f64 + 1.0),
        });
    }
    Ok(Dims {
        size,
        s,
        x0,
        y0,
        cols: column_pattern(n_cols as usize),
        rows: row_pattern(blocks),
    })
}

/// Checks that a world can be built: stations fit, storage spots outnumber
/// buckets, robots fit on the map. Returns what is wrong.
pub fn check_fits(w: &WorldParams) -> Result<(), LayoutError> {
    let d = dims(w)?;
    let tiles = d.size.tiles();
    let storage_cols = d.cols.iter().filter(|&&c| c == ColKind::Storage).count();
    let storage_rows = d.rows.iter().filter(|&&t| !t).count();
    let spots = storage_cols * storage_rows * tiles;
    if d.size.buckets > spots {
        return Err(LayoutError::TooManyBuckets {
            buckets: d.size.buckets,
            spots,
            scale: w.scale,
        });
    }
    let waypoints = d.cols.len() * d.rows.len() * tiles;
    if w.robots as usize > waypoints {
        return Err(LayoutError::TooManyRobots {
            robots: w.robots,
            waypoints,
        });
    }
    // Stations repeat with the tiles, so one tile's edge must hold them.
    for (n, kind) in [
        (w.word_stations as usize, StationKind::Word),
        (w.letter_stations as usize, StationKind::Letter),
    ] {
        if n == 0 {
            return Err(LayoutError::NoStations { kind });
        }
        let gap = w.length / (n as f64 + 1.0);
        let need = 3.0 * QUEUE_GAP;
        if gap < need - 1e-9 {
            return Err(LayoutError::StationsTooClose {
                n,
                kind,
                edge: w.length,
                gap,
                need,
            });
        }
    }
    Ok(())
}

/// Checks that every waypoint can reach every other one: that `graph` is a
/// single strongly connected component (petgraph's `kosaraju_scc`, whose
/// depth-first searches keep their own stacks, so a world of millions of
/// waypoints does not overflow the thread's). Otherwise the error names the
/// first four waypoints, by id, outside the largest component (ties: the
/// one found first), with their kind (`kind`) and position (`pos`).
pub fn check_strongly_connected(
    graph: &DiGraph<(), f64>,
    pos: &[DVec2],
    kind: &[NodeKind],
) -> Result<(), LayoutError> {
    let parts = petgraph::algo::kosaraju_scc(graph);
    if parts.len() <= 1 {
        return Ok(());
    }
    let largest = (0..parts.len())
        .max_by_key(|&i| (parts[i].len(), std::cmp::Reverse(i)))
        .expect("two or more parts");
    let mut outside: Vec<usize> = (0..parts.len())
        .filter(|&i| i != largest)
        .flat_map(|i| parts[i].iter().map(|n| n.index()))
        .collect();
    outside.sort_unstable();
    let mut which: Vec<String> = outside
        .iter()
        .take(4)
        .map(|&i| {
            let what = match kind[i] {
                NodeKind::Travel => "travel waypoint".to_string(),
                NodeKind::Storage => "storage spot".to_string(),
                NodeKind::Queue(s, role) => format!(
                    "{} waypoint of station {}",
                    match role {
                        QueueRole::Approach => "approach",
                        QueueRole::Service => "service",
                        QueueRole::Exit => "exit",
                    },
                    s.0
                ),
            };
            format!(
                "waypoint {i} ({what} at ({:.1}, {:.1}))",
                pos[i].x, pos[i].y
            )
        })
        .collect();
    if outside.len() > 4 {
        which.push(format!("{} more", outside.len() - 4));
    }
    Err(LayoutError::NotStronglyConnected {
        total: pos.len(),
        outside: outside.len(),
        parts: parts.len(),
        which: which.join(", "),
    })
}

/// The tiled grid's geometry: the tile's pattern of `Dims` repeated over the
/// floor's tiles, with every column's x and every row's y.
struct Tiled<'a> {
    d: &'a Dims,
    /// Columns and rows of one tile.
    tc: usize,
    tr: usize,
    /// Columns and rows of the whole floor.
    cols: usize,
    rows: usize,
    col_x: Vec<f64>,
    row_y: Vec<f64>,
    /// Per row of a tile: a travel row running +x.
    plus_x_in_tile: Vec<bool>,
}

impl<'a> Tiled<'a> {
    fn new(d: &'a Dims, w: &WorldParams) -> Tiled<'a> {
        let (tc, tr, s) = (d.cols.len(), d.rows.len(), d.s);
        let (cols, rows) = (tc * d.size.tiles_x, tr * d.size.tiles_y);
        // Tile offset plus the position inside the tile (exactly the
        // unscaled coordinates in tile 0).
        let col_x = (0..cols)
            .map(|c| (c / tc) as f64 * w.width + (d.x0 + (c % tc) as f64 * s))
            .collect();
        let row_y = (0..rows)
            .map(|r| (r / tr) as f64 * w.length + (d.y0 + (r % tr) as f64 * s))
            .collect();
        // Travel rows alternate −x, +x, … from the bottom of each tile.
        let mut travel_index = 0;
        let plus_x_in_tile = d
            .rows
            .iter()
            .map(|&travel| {
                let plus = travel && travel_index % 2 == 1;
                if travel {
                    travel_index += 1;
                }
                plus
            })
            .collect();
        Tiled {
            d,
            tc,
            tr,
            cols,
            rows,
            col_x,
            row_y,
            plus_x_in_tile,
        }
    }

    fn col_kind(&self, c: usize) -> ColKind {
        self.d.cols[c % self.tc]
    }

    fn row_travel(&self, r: usize) -> bool {
        self.d.rows[r % self.tr]
    }

    /// The grid node at column `c`, row `r` (grid nodes come first, row-major).
    fn at(&self, c: usize, r: usize) -> NodeId {
        NodeId((r * self.cols + c) as u32)
    }

    /// The grid's waypoints, row-major: storage spots where a storage row
    /// meets a storage column, travel waypoints elsewhere.
    fn grid_nodes(&self, pos: &mut Vec<DVec2>, kind: &mut Vec<NodeKind>) -> Vec<Option<NodeId>> {
        let mut grid = vec![None; self.cols * self.rows];
        for r in 0..self.rows {
            let travel = self.row_travel(r);
            for c in 0..self.cols {
                let k = if !travel && self.col_kind(c) == ColKind::Storage {
                    NodeKind::Storage
                } else {
                    NodeKind::Travel
                };
                grid[r * self.cols + c] = Some(NodeId(pos.len() as u32));
                pos.push(DVec2::new(self.col_x[c], self.row_y[r]));
                kind.push(k);
            }
        }
        grid
    }

    /// Rows: travel rows one-way, storage rows two-way across the tile.
    /// Between tiles side by side only each tile's bottom row (−x) and top
    /// row (+x) cross the station strip.
    fn row_edges(&self, edges: &mut Vec<(NodeId, NodeId)>) {
        let tr = self.tr;
        for r in 0..self.rows {
            let (travel, plus_x) = (self.row_travel(r), self.plus_x_in_tile[r % tr]);
            let crosses = r % tr == 0 || r % tr == tr - 1;
            for c in 0..self.cols - 1 {
                if (c + 1) % self.tc == 0 && !crosses {
                    continue;
                }
                let (a, b) = (self.at(c, r), self.at(c + 1, r));
                match (travel, plus_x) {
                    (true, true) => edges.push((a, b)),
                    (true, false) => edges.push((b, a)),
                    (false, _) => edges.extend([(a, b), (b, a)]),
                }
            }
        }
    }

    /// Columns: one-way columns over the full height, storage columns
    /// two-way; both run on into the tile above.
    fn column_edges(&self, edges: &mut Vec<(NodeId, NodeId)>) {
        for c in 0..self.cols {
            let ck = self.col_kind(c);
            for r in 0..self.rows - 1 {
                let (a, b) = (self.at(c, r), self.at(c, r + 1));
                match ck {
                    ColKind::Up => edges.push((a, b)),
                    ColKind::Down => edges.push((b, a)),
                    ColKind::Storage => edges.extend([(a, b), (b, a)]),
                }
            }
        }
    }

    /// Stations: in each tile, word stations on its right (queues flowing
    /// −y beside the right outer column, which runs −y), letter stations on
    /// its left (flowing +y beside the left outer column, which runs +y).
    /// All word stations come first, then all letter stations; each adds
    /// its three queue waypoints and their links to the outer column.
    fn stations(
        &self,
        w: &WorldParams,
        pos: &mut Vec<DVec2>,
        kind: &mut Vec<NodeKind>,
        edges: &mut Vec<(NodeId, NodeId)>,
    ) -> Vec<StationSite> {
        let size = &self.d.size;
        let (nx, ny) = (size.tiles_x, size.tiles_y);
        let (tc, tr) = (self.tc, self.tr);
        let (tile_w, tile_l) = (w.width, w.length);
        let mut stations = Vec::with_capacity(size.word_stations + size.letter_stations);
        for (kind_s, n, side_x, local_col, dir) in [
            (
                StationKind::Word,
                w.word_stations as usize,
                tile_w - w.station_radius,
                tc - 1,
                -1.0,
            ),
            (
                StationKind::Letter,
                w.letter_stations as usize,
                w.station_radius,
                0,
                1.0,
            ),
        ] {
            for tile in 0..nx * ny {
                let (tx, ty) = (tile % nx, tile / nx);
                let col = tx * tc + local_col;
                let x = tx as f64 * tile_w + side_x;
                let rows_of_tile = ty * tr..(ty + 1) * tr;
                // The tile's outer-column node nearest to a point (ties: lower row).
                let nearest_in_col = |p: DVec2| {
                    rows_of_tile
                        .clone()
                        .min_by(|&a, &b| {
                            (self.row_y[a] - p.y)
                                .abs()
                                .total_cmp(&(self.row_y[b] - p.y).abs())
                                .then(a.cmp(&b))
                        })
                        .map(|r| self.at(col, r))
                        .expect("rows")
                };
                for k in 1..=n {
                    let id = StationId(stations.len() as u32);
                    let y = ty as f64 * tile_l + tile_l * k as f64 / (n as f64 + 1.0);
                    let mut node = |p: DVec2, role: QueueRole| {
                        pos.push(p);
                        kind.push(NodeKind::Queue(id, role));
                        NodeId(pos.len() as u32 - 1)
                    };
                    let (pa, ps, pe) = (
                        DVec2::new(x, y - dir * QUEUE_GAP),
                        DVec2::new(x, y),
                        DVec2::new(x, y + dir * QUEUE_GAP),
                    );
                    let approach = node(pa, QueueRole::Approach);
                    let service = node(ps, QueueRole::Service);
                    let exit = node(pe, QueueRole::Exit);
                    edges.extend([
                        (nearest_in_col(pa), approach),
                        (approach, service),
                        (service, exit),
                        (exit, nearest_in_col(pe)),
                    ]);
                    stations.push(StationSite {
                        kind: kind_s,
                        tile,
                        pos: ps,
                        approach,
                        service,
                        exit,
                    });
                }
            }
        }
        stations
    }
}

/// The waypoint graph as petgraph and as CSR arrays (`out_start`, `out_to`, `out_len`).
type Graphs = (DiGraph<(), f64>, Vec<u32>, Vec<NodeId>, Vec<f64>);

/// The graph of `edges` (sorted and deduplicated here) over the waypoints at
/// `pos`, each edge as long as the distance it spans, in both forms; the CSR
/// edges of a node sorted by target id.
fn graphs(pos: &[DVec2], mut edges: Vec<(NodeId, NodeId)>) -> Graphs {
    let mut graph = DiGraph::<(), f64>::with_capacity(pos.len(), edges.len());
    for _ in 0..pos.len() {
        graph.add_node(());
    }
    edges.sort_unstable();
    edges.dedup();
    let mut out_start = vec![0u32; pos.len() + 1];
    let mut out_to = Vec::with_capacity(edges.len());
    let mut out_len = Vec::with_capacity(edges.len());
    for &(a, b) in &edges {
        let len = pos[a.idx()].distance(pos[b.idx()]);
        graph.add_edge(NodeIndex::new(a.idx()), NodeIndex::new(b.idx()), len);
        out_start[a.idx() + 1] += 1;
        out_to.push(b);
        out_len.push(len);
    }
    for i in 0..pos.len() {
        out_start[i + 1] += out_start[i];
    }
    (graph, out_start, out_to, out_len)
}

impl Layout {
    /// Generates the layout. Fails with the message of `check_fits`, or of
    /// [`check_strongly_connected`] when some waypoint could not be reached
    /// or left (no world the pattern generates is such; the check guards it).
    ///
    /// In five parts: the tiled grid's lines ([`Tiled::new`]), its waypoints,
    /// the row and column edges, the station queues, and the graph in both
    /// forms ([`graphs`]).
    pub fn generate(w: &WorldParams) -> Result<Layout, LayoutError> {
        check_fits(w)?;
        Layout::generate_sized(w, WorldSize::of(w))
    }

    /// The layout of `tiles_x × tiles_y` tiles of this layout's map, built
    /// by the same rules (the planner's estimate reads distances in it).
    pub fn tiled(&self, tiles_x: usize, tiles_y: usize) -> Layout {
        let w = &self.params;
        Layout::generate_sized(w, WorldSize::tiled(w, tiles_x, tiles_y))
            .unwrap_or_else(|e| panic!("a world's own tile builds in any tiling: {e}"))
    }

    fn generate_sized(w: &WorldParams, size: WorldSize) -> Result<Layout, LayoutError> {
        let d = dims_of(w, size)?;
        let t = Tiled::new(&d, w);
        let n_grid = t.cols * t.rows;
        let n_queue = 3 * (d.size.word_stations + d.size.letter_stations);
        let mut pos = Vec::with_capacity(n_grid + n_queue);
        let mut kind = Vec::with_capacity(n_grid + n_queue);
        let grid = t.grid_nodes(&mut pos, &mut kind);
        let mut edges: Vec<(NodeId, NodeId)> = Vec::with_capacity(5 * n_grid);
        t.row_edges(&mut edges);
        t.column_edges(&mut edges);
        let stations = t.stations(w, &mut pos, &mut kind, &mut edges);
        let (graph, out_start, out_to, out_len) = graphs(&pos, edges);
        check_strongly_connected(&graph, &pos, &kind)?;
        let storage = (0..pos.len())
            .filter(|&i| kind[i] == NodeKind::Storage)
            .map(|i| NodeId(i as u32))
            .collect();
        let start_nodes = (0..pos.len())
            .filter(|&i| matches!(kind[i], NodeKind::Travel | NodeKind::Storage))
            .map(|i| NodeId(i as u32))
            .collect();
        Ok(Layout {
            size: d.size,
            spacing: d.s,
            cols: t.cols,
            rows: t.rows,
            tile_cols: t.tc,
            tile_rows: t.tr,
            origin: DVec2::new(t.col_x[0], t.row_y[0]),
            col_x: t.col_x,
            row_y: t.row_y,
            pos,
            kind,
            graph,
            out_start,
            out_to,
            out_len,
            storage,
            start_nodes,
            stations,
            grid,
            params: w.clone(),
        })
    }

    /// Number of waypoints.
    pub fn n_nodes(&self) -> usize {
        self.pos.len()
    }

    /// Outgoing edges of `n`: (target, length).
    #[inline]
    pub fn out_edges(&self, n: NodeId) -> impl Iterator<Item = (NodeId, f64)> + '_ {
        let (a, b) = (
            self.out_start[n.idx()] as usize,
            self.out_start[n.idx() + 1] as usize,
        );
        self.out_to[a..b]
            .iter()
            .copied()
            .zip(self.out_len[a..b].iter().copied())
    }

    /// The tile a point lies in, as (column, row) of the tile grid (points
    /// off the floor count to the nearest tile).
    #[inline]
    pub fn tile_xy(&self, p: DVec2) -> (usize, usize) {
        let t = self.size.tile;
        (
            floor_index(p.x / t.x, self.size.tiles_x),
            floor_index(p.y / t.y, self.size.tiles_y),
        )
    }

    /// The tile a point lies in, row-major from the bottom left.
    #[inline]
    pub fn tile_of(&self, p: DVec2) -> usize {
        let (tx, ty) = self.tile_xy(p);
        ty * self.size.tiles_x + tx
    }

    /// The grid cell (global column, row) of a point: the nearest column and
    /// row of the tile it lies in.
    fn cell(&self, p: DVec2) -> (i64, i64) {
        let (tx, ty) = self.tile_xy(p);
        let t = self.size.tile;
        let s = self.spacing;
        let local = |v: f64, o: f64, n: usize| round_index((v - o) / s, n) as i64;
        (
            (tx * self.tile_cols) as i64
                + local(p.x - tx as f64 * t.x, self.origin.x, self.tile_cols),
            (ty * self.tile_rows) as i64
                + local(p.y - ty as f64 * t.y, self.origin.y, self.tile_rows),
        )
    }

    /// The grid waypoint nearest to a point in its tile (queue waypoints excluded).
    pub fn nearest_grid_node(&self, p: DVec2) -> NodeId {
        let (c, r) = self.cell(p);
        self.grid[r as usize * self.cols + c as usize].expect("grid node")
    }

    /// The waypoint nearest to a point, station queues included, ignoring
    /// edge directions (ties: the grid node, then the lower id).
    pub fn nearest_node(&self, p: DVec2) -> NodeId {
        self.nearest_node_where(p, |_| true)
            .expect("every point of the map has waypoints near it")
    }

    /// Waypoints near a point, nearest first (ties: lower id): the grid
    /// nodes within two cells of it, and, when the point lies beyond its
    /// tile's first or last column, the queue waypoints of the station strip
    /// there (in its tile row and the ones above and below).
    pub fn nodes_by_distance(&self, p: DVec2) -> Vec<NodeId> {
        let mut out = Vec::with_capacity(48);
        self.near_nodes(p, |n| out.push(n), || f64::INFINITY);
        out.sort_by(|a, b| self.nearer(p, *a, *b));
        out
    }

    /// The first waypoint of [`Self::nodes_by_distance`] that `accept`
    /// takes, or its first one when `accept` takes none (without listing
    /// and sorting them). None only when there are no waypoints near `p`.
    pub fn nearest_node_where(&self, p: DVec2, accept: impl Fn(NodeId) -> bool) -> Option<NodeId> {
        // (distance², id) of the nearest accepted waypoint and of the nearest.
        let best = Cell::new(None::<(f64, NodeId)>);
        let mut any = None::<(f64, NodeId)>;
        self.near_nodes(
            p,
            |n| {
                let d2 = self.pos[n.idx()].distance_squared(p);
                let better = |b: Option<(f64, NodeId)>| {
                    b.is_none_or(|(bd, bn)| d2.total_cmp(&bd).then(n.cmp(&bn)).is_lt())
                };
                if better(any) {
                    any = Some((d2, n));
                }
                if better(best.get()) && accept(n) {
                    best.set(Some((d2, n)));
                }
            },
            // Nothing farther than the nearest accepted waypoint found so
            // far can change the answer (the nearest of all is nearer still).
            || best.get().map_or(f64::INFINITY, |(d2, _)| d2),
        );
        best.get().or(any).map(|(_, n)| n)
    }

    /// Orders waypoints by distance from `p`, then by id.
    fn nearer(&self, p: DVec2, a: NodeId, b: NodeId) -> std::cmp::Ordering {
        self.pos[a.idx()]
            .distance_squared(p)
            .total_cmp(&self.pos[b.idx()].distance_squared(p))
            .then(a.cmp(&b))
    }

    /// The waypoints [`Self::nodes_by_distance`] orders, unordered, less
    /// some whose distance² from `p` is sure to exceed `bound()` (asked
    /// again as `out` is called): the grid rows and columns go nearest
    /// first, and a row, column or station queue lying wholly beyond the
    /// bound is passed over.
    fn near_nodes(&self, p: DVec2, mut out: impl FnMut(NodeId), bound: impl Fn() -> f64) {
        let (c0, r0) = self.cell(p);
        // The nearest column and row first, then one and two either side
        // (a slice, not an array by value: its iterator compiles to less).
        const AROUND: [i64; 5] = [0, -1, 1, -2, 2];
        // Negative values wrap to huge ones, outside either bound.
        let in_range = |v: i64, n: usize| (v as u64) < n as u64;
        // A grid node lies at its column's x and its row's y exactly, so its
        // distance² (computed as `DVec2::distance_squared` does, x² + y²) is
        // dx² + dy² to the bit, and at least dy², rounding included.
        for &dr in &AROUND {
            let r = r0 + dr;
            if !in_range(r, self.rows) {
                continue;
            }
            let dy = self.row_y[r as usize] - p.y;
            let dy2 = dy * dy;
            if dy2 > bound() {
                continue;
            }
            for &dc in &AROUND {
                let c = c0 + dc;
                if !in_range(c, self.cols) {
                    continue;
                }
                let dx = self.col_x[c as usize] - p.x;
                if dx * dx + dy2 > bound() {
                    continue;
                }
                if let Some(n) = self.grid[r as usize * self.cols + c as usize] {
                    out(n);
                }
            }
        }
        // Queue waypoints lie outside a tile's columns; only a point beyond
        // its tile's first or last column can be nearer to one of them.
        let (tx, ty) = self.tile_xy(p);
        let local_x = p.x - tx as f64 * self.size.tile.x;
        let (lo, hi) = (
            self.origin.x,
            self.origin.x + (self.tile_cols - 1) as f64 * self.spacing,
        );
        let strip = if local_x < lo {
            // Letter stations of this tile, word stations of the one left of it.
            Some((tx.checked_sub(1), Some(tx)))
        } else if local_x > hi {
            Some((Some(tx), (tx + 1 < self.size.tiles_x).then_some(tx + 1)))
        } else {
            None
        };
        if let Some((word_tx, letter_tx)) = strip {
            let nx = self.size.tiles_x;
            let (per_word, per_letter) = (
                self.size.word_stations / self.size.tiles(),
                self.size.letter_stations / self.size.tiles(),
            );
            for tyy in ty.saturating_sub(1)..=(ty + 1).min(self.size.tiles_y - 1) {
                let tiles_kinds = [
                    word_tx.map(|x| (tyy * nx + x) * per_word),
                    letter_tx.map(|x| self.size.word_stations + (tyy * nx + x) * per_letter),
                ];
                for (first, count) in [(tiles_kinds[0], per_word), (tiles_kinds[1], per_letter)] {
                    let Some(first) = first else { continue };
                    for st in &self.stations[first..first + count] {
                        // Its queue lies along y within QUEUE_GAP of the
                        // service point (1e-6 u more for rounding).
                        let dy = ((st.pos.y - p.y).abs() - QUEUE_GAP - 1e-6).max(0.0);
                        if dy * dy > bound() {
                            continue;
                        }
                        [st.approach, st.service, st.exit]
                            .into_iter()
                            .for_each(&mut out);
                    }
                }
            }
        }
    }
}

/// `x.floor()` clamped to `0..n` (NaN: 0), as an index. The float-to-integer
/// cast truncates toward zero and saturates, which for the non-negative
/// values that survive the clamp is the floor; without SSE4.1 (the default
/// x86-64 target) `f64::floor` is a library call.
#[inline]
fn floor_index(x: f64, n: usize) -> usize {
    (x as usize).min(n - 1)
}

/// `x.round()` (half away from zero) clamped to `0..n` (NaN: 0), as an
/// index, without the library call `f64::round` is on the default x86-64
/// target: below 0 (and NaN) it is 0; otherwise the integer part plus one
/// when the fraction, which `x − trunc(x)` gives exactly, is at least ½.
#[inline]
fn round_index(x: f64, n: usize) -> usize {
    if x.is_nan() || x <= 0.0 {
        return 0;
    }
    let x = x.min(n as f64);
    let whole = x as usize;
    (whole + usize::from(x - whole as f64 >= 0.5)).min(n - 1)
}

#[cfg(test)]
mod tests {
    use super::{LayoutError, NodeKind, check_strongly_connected, floor_index, round_index};
    use glam::DVec2;
    use petgraph::graph::{DiGraph, NodeIndex};

    /// A graph with a one-way dead end fails the connectivity check, which
    /// names the waypoint that cannot be left.
    #[test]
    fn a_dead_end_is_not_strongly_connected() {
        let mut g = DiGraph::<(), f64>::new();
        let n: Vec<NodeIndex> = (0..4).map(|_| g.add_node(())).collect();
        for (a, b) in [(0, 1), (1, 2), (2, 0), (1, 3)] {
            g.add_edge(n[a], n[b], 1.0);
        }
        let pos: Vec<DVec2> = (0..4).map(|i| DVec2::new(i as f64, 0.0)).collect();
        let kind = [
            NodeKind::Travel,
            NodeKind::Travel,
            NodeKind::Travel,
            NodeKind::Storage,
        ];
        let e = check_strongly_connected(&g, &pos, &kind).unwrap_err();
        assert_eq!(
            e,
            LayoutError::NotStronglyConnected {
                total: 4,
                outside: 1,
                parts: 2,
                which: "waypoint 3 (storage spot at (3.0, 0.0))".into(),
            }
        );
        assert!(e.to_string().contains("waypoint 3 (storage spot"), "{e}");
        // Closing the loop back from the dead end makes it one component.
        g.add_edge(n[3], n[1], 1.0);
        assert_eq!(check_strongly_connected(&g, &pos, &kind), Ok(()));
    }
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// The cast-based index helpers give what the float functions give.
    #[test]
    fn index_helpers_match_floor_and_round() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let mut xs = vec![
            0.0,
            -0.0,
            0.5,
            -0.5,
            0.49999999999999994,
            1.5,
            2.5,
            -1e-300,
            1e-300,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            1e30,
            -1e30,
        ];
        for k in 0..40 {
            let k = k as f64;
            xs.extend([
                k,
                k + 0.5,
                k - 0.5,
                k + 0.5 - 1e-12,
                k.next_up(),
                k.next_down(),
            ]);
            xs.extend([(k + 0.5).next_up(), (k + 0.5).next_down()]);
        }
        xs.extend((0..20_000).map(|_| rng.random_range(-5.0..45.0)));
        for n in [1, 2, 3, 12, 37] {
            for &x in &xs {
                let floor = (x.floor().max(0.0) as usize).min(n - 1);
                let round = x.round().clamp(0.0, n as f64 - 1.0) as usize;
                assert_eq!(floor_index(x, n), floor, "floor {x:e}, n = {n}");
                assert_eq!(round_index(x, n), round, "round {x:e}, n = {n}");
            }
        }
    }
}
