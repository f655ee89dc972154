//! The compact layout generated from the world parameters: the waypoint
//! graph, storage spots and station queues.
//!
//! The pattern (stated in the scenario docs and drawn by the renderer):
//!
//! * Waypoints sit on a grid of spacing `s = 2·bucket_radius + 2·tolerance`
//!   (13 u by default), `m = max(robot_radius, station_radius)` from the walls.
//! * Rows follow the pattern `T S S T S S … T`: one-way **travel rows**
//!   (every third row) with pairs of **storage rows** between them. The
//!   number of travel rows is even, so their directions alternate with the
//!   bottom row running +x and the top row −x.
//! * Column 0 holds the letter-station queues, the last column the
//!   word-station queues. Columns 1 and `nc−2` are one-way **edge columns**
//!   (left runs −y, right runs +y). Between them, interior columns follow
//!   `t S S t S S … t`: one-way **travel columns** (alternating from +y next
//!   to the left edge, so that by default each edge column has a
//!   counter-flowing neighbour and robots reach a station without going
//!   round the whole warehouse) with pairs of storage columns between.
//! * A storage-row cell of a storage column is a **storage spot**. Storage
//!   rows are two-way lanes (empty robots drive under buckets); each spot is
//!   joined two-way to its neighbouring travel row and to the spot across
//!   its pair of storage rows.
//! * Each station has a one-way queue approach → service → exit in its
//!   column, entered from and left to the nearest edge-column waypoints in
//!   the edge column's direction of travel.
//!
//! The grid is centred on the map. The default world (200 × 300 u) gives
//! 14 × 22 waypoints and 84 storage spots for its 68 buckets, as the original. `scale` stretches the length (and multiplies
//! buckets and stations), so station spacing and density stay the same.

use crate::scenario::WorldParams;
use crate::world::ids::{NodeId, StationId};
use glam::DVec2;
use petgraph::graph::{DiGraph, NodeIndex};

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

/// Where a station is and its queue waypoints.
#[derive(Debug, Clone)]
pub struct StationSite {
    pub kind: StationKind,
    /// Centre of the station disc (its service waypoint), u.
    pub pos: DVec2,
    pub approach: NodeId,
    pub service: NodeId,
    pub exit: NodeId,
}

/// Counts after applying `scale`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WorldSize {
    /// Map width, u.
    pub width: f64,
    /// Map length, u.
    pub length: f64,
    pub buckets: usize,
    pub word_stations: usize,
    pub letter_stations: usize,
}

impl WorldSize {
    /// Applies the layout scale to the world parameters.
    pub fn of(w: &WorldParams) -> Self {
        let scaled =
            |n: u32| ((n as f64 * w.scale).round() as usize).max(if n > 0 { 1 } else { 0 });
        WorldSize {
            width: w.width,
            length: w.length * w.scale,
            buckets: scaled(w.buckets),
            word_stations: scaled(w.word_stations),
            letter_stations: scaled(w.letter_stations),
        }
    }
}

/// The generated layout: plain data, fixed during a run.
#[derive(Debug, Clone)]
pub struct Layout {
    pub size: WorldSize,
    /// Waypoint spacing, u.
    pub spacing: f64,
    /// Grid columns and rows (including the queue columns).
    pub cols: usize,
    pub rows: usize,
    /// Waypoint positions, indexed by `NodeId`.
    pub pos: Vec<DVec2>,
    pub kind: Vec<NodeKind>,
    /// The waypoint graph; node index `i` is `NodeId(i)`; edge weight is length, u.
    pub graph: DiGraph<(), f64>,
    /// Outgoing neighbours per node (CSR form of `graph`, sorted by target id).
    pub out_start: Vec<u32>,
    pub out_to: Vec<NodeId>,
    pub out_len: Vec<f64>,
    /// Storage spots, in row-major order.
    pub storage: Vec<NodeId>,
    /// Waypoints robots may start on (travel and storage), in id order.
    pub start_nodes: Vec<NodeId>,
    /// Word stations first, then letter stations.
    pub stations: Vec<StationSite>,
    /// Position of grid column 0, row 0, u.
    pub origin: DVec2,
    /// Grid cell → node (None for empty queue-column cells).
    grid: Vec<Option<NodeId>>,
}

struct Dims {
    size: WorldSize,
    s: f64,
    x0: f64,
    cols: usize,
    rows: usize,
    y0: f64,
}

fn dims(w: &WorldParams) -> Result<Dims, String> {
    let size = WorldSize::of(w);
    let s = 2.0 * w.bucket_radius + 2.0 * w.tolerance;
    let m = w.robot_radius.max(w.station_radius);
    if s < 2.0 * w.robot_radius {
        return Err(format!(
            "waypoint spacing 2·bucket_radius + 2·tolerance = {s} u is less than a robot's diameter {} u; robots on neighbouring waypoints would overlap",
            2.0 * w.robot_radius
        ));
    }
    let max_cols = ((size.width - 2.0 * m) / s).floor() as i64 + 1;
    // Interior columns: `t S S t … S S t`, so their number is 1 more than a multiple of 3.
    let interior = max_cols - 4;
    let interior = interior - (interior - 1).rem_euclid(3);
    if interior < 4 {
        return Err(format!(
            "the map is too narrow: width {} u holds {max_cols} waypoint columns of spacing {s} u, and the layout needs at least 8 (two queue columns, two edge columns, travel, storage, storage, travel)",
            size.width
        ));
    }
    let mut rows = ((size.length - 2.0 * m) / s).floor() as i64 + 1;
    // Rows `T S S T … S S T`, with an even number of travel rows.
    while rows >= 4 && !(rows % 3 == 1 && ((rows - 1) / 3 + 1) % 2 == 0) {
        rows -= 1;
    }
    if rows < 4 {
        return Err(format!(
            "the map is too short: length {} u holds fewer than the 4 waypoint rows the layout needs",
            size.length
        ));
    }
    let (cols, rows) = (interior as usize + 4, rows as usize);
    let x0 = (size.width - (cols - 1) as f64 * s) / 2.0;
    let y0 = (size.length - (rows - 1) as f64 * s) / 2.0;
    Ok(Dims {
        size,
        s,
        cols,
        rows,
        x0,
        y0,
    })
}

/// Is interior column `c` (1 < c < cols−2) a travel column?
fn is_travel_col(c: usize) -> bool {
    (c - 2).is_multiple_of(3)
}

/// Is row `r` a travel row?
fn is_travel_row(r: usize) -> bool {
    r.is_multiple_of(3)
}

/// Checks that a world can be built: stations fit, storage spots outnumber
/// buckets, robots fit on the free waypoints. Returns what is wrong.
pub fn check_fits(w: &WorldParams) -> Result<(), String> {
    let d = dims(w)?;
    let storage_cols = (2..d.cols - 2).filter(|&c| !is_travel_col(c)).count();
    let spots = storage_cols * (d.rows - d.rows.div_ceil(3));
    if d.size.buckets > spots {
        return Err(format!(
            "{} buckets do not fit: the layout has only {spots} storage spots (scale {}); at most {spots} buckets are allowed",
            d.size.buckets, w.scale
        ));
    }
    let waypoints = (d.cols - 2) * d.rows;
    if w.robots as usize > waypoints {
        return Err(format!(
            "{} robots do not fit: the layout has {waypoints} waypoints to start on; use at most {waypoints} robots or a larger `scale`",
            w.robots
        ));
    }
    let span = (d.rows - 1) as f64 * d.s;
    for (n, what) in [
        (d.size.word_stations, "word"),
        (d.size.letter_stations, "letter"),
    ] {
        if n == 0 {
            return Err(format!(
                "the world has no {what} stations; at least 1 is needed"
            ));
        }
        let need = 3.0 * d.s;
        if span / (n as f64) < need - 1e-9 {
            return Err(format!(
                "{n} {what} stations do not fit along one edge of {span:.0} u: each station queue needs {need:.0} u"
            ));
        }
    }
    Ok(())
}

impl Layout {
    /// Generates the compact layout. Fails with the message of `check_fits`.
    pub fn generate(w: &WorldParams) -> Result<Layout, String> {
        check_fits(w)?;
        let d = dims(w)?;
        let (cols, rows, s) = (d.cols, d.rows, d.s);
        let x_of = |c: usize| d.x0 + c as f64 * s;
        let y_of = |r: usize| d.y0 + r as f64 * s;
        let mut pos = Vec::new();
        let mut kind = Vec::new();
        let mut grid = vec![None; cols * rows];
        // Grid nodes, row-major (queue columns are filled by the stations below).
        for r in 0..rows {
            for c in 1..cols - 1 {
                let k = if !is_travel_row(r) && c > 1 && c < cols - 2 && !is_travel_col(c) {
                    NodeKind::Storage
                } else {
                    NodeKind::Travel
                };
                grid[r * cols + c] = Some(NodeId(pos.len() as u32));
                pos.push(DVec2::new(x_of(c), y_of(r)));
                kind.push(k);
            }
        }
        let at = |c: usize, r: usize| grid[r * cols + c].expect("grid node");
        let mut edges: Vec<(NodeId, NodeId)> = Vec::new();
        let two_way = |e: &mut Vec<(NodeId, NodeId)>, a: NodeId, b: NodeId| {
            e.push((a, b));
            e.push((b, a));
        };
        let travel_rows = rows.div_ceil(3);
        for r in 0..rows {
            if is_travel_row(r) {
                // Travel row k: the top row runs −x, directions alternate downwards.
                let k = r / 3;
                let plus_x = (travel_rows - 1 - k) % 2 == 1;
                for c in 1..cols - 2 {
                    let (a, b) = (at(c, r), at(c + 1, r));
                    edges.push(if plus_x { (a, b) } else { (b, a) });
                }
            } else {
                // Storage row: a two-way lane.
                for c in 1..cols - 2 {
                    two_way(&mut edges, at(c, r), at(c + 1, r));
                }
                // Each spot joins its travel row, and the spot across the pair of storage rows.
                let travel = if r % 3 == 1 { r - 1 } else { r + 1 };
                for c in 2..cols - 2 {
                    if !is_travel_col(c) {
                        two_way(&mut edges, at(c, r), at(c, travel));
                        if r % 3 == 1 {
                            two_way(&mut edges, at(c, r), at(c, r + 1));
                        }
                    }
                }
            }
        }
        // Columns: left edge −y, right edge +y; interior travel columns
        // alternate from +y next to the left edge, so that (with an even
        // number of them) each edge column has a counter-flowing neighbour.
        let travel_cols: Vec<usize> = (2..cols - 2).filter(|&c| is_travel_col(c)).collect();
        for c in 1..cols - 1 {
            let up = if c == 1 {
                false
            } else if c == cols - 2 {
                true
            } else if let Some(j) = travel_cols.iter().position(|&t| t == c) {
                j % 2 == 0
            } else {
                continue;
            };
            for r in 0..rows - 1 {
                let (a, b) = (at(c, r), at(c, r + 1));
                edges.push(if up { (a, b) } else { (b, a) });
            }
        }
        // Stations: word stations on the right, letter stations on the left.
        let mut stations = Vec::new();
        for (kind_s, n, c, edge_c, dir) in [
            (
                StationKind::Word,
                d.size.word_stations,
                cols - 1,
                cols - 2,
                1.0,
            ),
            (StationKind::Letter, d.size.letter_stations, 0, 1, -1.0),
        ] {
            for i in 0..n {
                let id = StationId(stations.len() as u32);
                // Stations sit on rows, evenly spaced, at least 3 rows apart.
                let per = (rows - 1) as f64 / n as f64;
                let row = ((i as f64 + 0.5) * per)
                    .round()
                    .clamp(1.0, (rows - 2) as f64) as usize;
                let y = y_of(row);
                let x = x_of(c);
                let mut node = |p: DVec2, role: QueueRole| {
                    pos.push(p);
                    kind.push(NodeKind::Queue(id, role));
                    NodeId(pos.len() as u32 - 1)
                };
                // The queue runs in the edge column's direction (`dir` in y).
                let approach = node(DVec2::new(x, y - dir * s), QueueRole::Approach);
                let service = node(DVec2::new(x, y), QueueRole::Service);
                let exit = node(DVec2::new(x, y + dir * s), QueueRole::Exit);
                let entry = at(edge_c, (row as f64 - dir) as usize);
                let leave = at(edge_c, (row as f64 + dir) as usize);
                edges.extend([
                    (entry, approach),
                    (approach, service),
                    (service, exit),
                    (exit, leave),
                ]);
                stations.push(StationSite {
                    kind: kind_s,
                    pos: DVec2::new(x, y),
                    approach,
                    service,
                    exit,
                });
            }
        }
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
            spacing: s,
            cols,
            rows,
            pos,
            kind,
            graph,
            out_start,
            out_to,
            out_len,
            storage,
            start_nodes,
            stations,
            origin: DVec2::new(x_of(0), y_of(0)),
            grid,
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

    /// The grid waypoint nearest to a point (queue waypoints excluded).
    pub fn nearest_grid_node(&self, p: DVec2) -> NodeId {
        let s = self.spacing;
        let c =
            (((p.x - self.origin.x) / s).round() as i64).clamp(1, self.cols as i64 - 2) as usize;
        let r =
            (((p.y - self.origin.y) / s).round() as i64).clamp(0, self.rows as i64 - 1) as usize;
        self.grid[r * self.cols + c].expect("grid node")
    }
}
