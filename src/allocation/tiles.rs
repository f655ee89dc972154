//! Spatial keys for the allocator's indexes: everything it searches is filed
//! by the layout tile it lies in, so "what is near this point" is a few range
//! scans over ordered sets instead of a scan of the whole warehouse.
//!
//! Tiles are numbered row-major from the bottom left (`Layout::tile_of`).
//! Searches go outward in **rings**: ring `j` around a tile is the tiles at
//! Chebyshev distance exactly `j` from it. A point inside the centre tile is
//! at least `(j − 1) · side` away from anything in ring `j` (`side` = the
//! shorter tile side), which is the lower bound that lets a search stop as
//! soon as no further ring can hold a better candidate. The tiles of a ring
//! in one tile row are consecutive numbers, so a ring is a few id ranges.

use crate::world::{BucketId, Layout, NodeId};
use glam::DVec2;
use std::collections::BTreeSet;
use std::ops::RangeInclusive;

/// A margin for the ring bounds, u: positions computed in floating point
/// may lie this much inside the exact bound.
pub const BOUND_SLACK: f64 = 1e-6;

/// Rings around tile `c` that hold at least one tile (ring 0 is `c`).
pub fn rings(layout: &Layout, c: (usize, usize)) -> usize {
    let (nx, ny) = (layout.size.tiles_x, layout.size.tiles_y);
    c.0.max(nx - 1 - c.0).max(c.1).max(ny - 1 - c.1) + 1
}

/// The least distance, u, from a point in a tile to anything in ring `j` of it.
pub fn ring_gap(layout: &Layout, j: usize) -> f64 {
    j.saturating_sub(1) as f64 * layout.size.tile.x.min(layout.size.tile.y)
}

/// Ring `j` around tile `c` as inclusive ranges of tile numbers, into `out`.
pub fn ring(layout: &Layout, c: (usize, usize), j: usize, out: &mut Vec<RangeInclusive<u32>>) {
    out.clear();
    let (nx, ny) = (layout.size.tiles_x as i64, layout.size.tiles_y as i64);
    let (cx, cy, j) = (c.0 as i64, c.1 as i64, j as i64);
    let at = |x: i64, y: i64| (y * nx + x) as u32;
    for y in (cy - j).max(0)..=(cy + j).min(ny - 1) {
        if (y - cy).abs() == j {
            out.push(at((cx - j).max(0), y)..=at((cx + j).min(nx - 1), y));
        } else {
            if cx - j >= 0 {
                out.push(at(cx - j, y)..=at(cx - j, y));
            }
            if cx + j < nx {
                out.push(at(cx + j, y)..=at(cx + j, y));
            }
        }
    }
}

/// The tiles within `k` of tile `c` (rings 0 to `k`) as inclusive ranges of
/// tile numbers, into `out`; returns whether they are all the layout's tiles.
pub fn window(
    layout: &Layout,
    c: (usize, usize),
    k: usize,
    out: &mut Vec<RangeInclusive<u32>>,
) -> bool {
    out.clear();
    let (nx, ny) = (layout.size.tiles_x, layout.size.tiles_y);
    let (x0, x1) = (c.0.saturating_sub(k), (c.0 + k).min(nx - 1));
    let (y0, y1) = (c.1.saturating_sub(k), (c.1 + k).min(ny - 1));
    if (x0, x1) == (0, nx - 1) {
        // Whole rows: one range.
        out.push((y0 * nx) as u32..=(y1 * nx + nx - 1) as u32);
    } else {
        for y in y0..=y1 {
            out.push((y * nx + x0) as u32..=(y * nx + x1) as u32);
        }
    }
    (x0, x1, y0, y1) == (0, nx - 1, 0, ny - 1)
}

/// A lower bound, u, on the distance from `p` to any point filed under
/// tile number `t` (`Layout::tile_of`): the distance to the tile's
/// rectangle, whose sides on the layout's edge reach out to infinity (a
/// point beyond the edge is filed under the edge tile), less the rounding
/// margin.
pub fn tile_gap(layout: &Layout, p: DVec2, t: u32) -> f64 {
    let (nx, ny) = (layout.size.tiles_x, layout.size.tiles_y);
    let (tx, ty) = (t as usize % nx, t as usize / nx);
    let side = |v: f64, i: usize, n: usize, len: f64| {
        let lo = if i == 0 {
            f64::NEG_INFINITY
        } else {
            i as f64 * len
        };
        let hi = if i + 1 == n {
            f64::INFINITY
        } else {
            (i + 1) as f64 * len
        };
        (lo - v).max(v - hi).max(0.0)
    };
    let dx = side(p.x, tx, nx, layout.size.tile.x);
    let dy = side(p.y, ty, ny, layout.size.tile.y);
    (dx.hypot(dy) - BOUND_SLACK).max(0.0)
}

/// Chebyshev distance between two tiles, in tiles.
pub fn tile_distance(a: (usize, usize), b: (usize, usize)) -> usize {
    a.0.abs_diff(b.0).max(a.1.abs_diff(b.1))
}

/// Members of a tile-filed set `(tile, id)` in the given tile ranges.
pub fn in_ranges<'a, T: Copy + Ord + Bounded>(
    set: &'a BTreeSet<(u32, T)>,
    ranges: &'a [RangeInclusive<u32>],
) -> impl Iterator<Item = T> + 'a {
    ranges.iter().flat_map(move |r| in_range(set, r.clone()))
}

/// Members of a tile-filed set `(tile, id)` in one range of tiles.
fn in_range<'a, T: Copy + Ord + Bounded>(
    set: &'a BTreeSet<(u32, T)>,
    r: RangeInclusive<u32>,
) -> impl Iterator<Item = T> + 'a {
    set.range((*r.start(), T::MIN)..=(*r.end(), T::MAX))
        .map(|&(_, id)| id)
}

/// Ids with a least and a greatest value, for range bounds.
pub trait Bounded {
    const MIN: Self;
    const MAX: Self;
}

impl Bounded for BucketId {
    const MIN: Self = BucketId(0);
    const MAX: Self = BucketId(u32::MAX);
}

impl Bounded for NodeId {
    const MIN: Self = NodeId(0);
    const MAX: Self = NodeId(u32::MAX);
}

/// A set of dense ids (buckets or waypoints), each filed under a tile.
#[derive(Debug, Clone)]
pub struct TileSet<T> {
    by_tile: BTreeSet<(u32, T)>,
    /// The tile each member is filed under (`u32::MAX` = not a member), by id.
    tile_of: Vec<u32>,
    len: usize,
}

/// Ids usable as dense indexes.
pub trait Dense: Copy + Ord + Bounded {
    fn index(self) -> usize;
}

impl Dense for BucketId {
    fn index(self) -> usize {
        self.idx()
    }
}

impl Dense for NodeId {
    fn index(self) -> usize {
        self.idx()
    }
}

impl<T: Dense> TileSet<T> {
    /// An empty set for ids below `n`.
    pub fn new(n: usize) -> Self {
        TileSet {
            by_tile: BTreeSet::new(),
            tile_of: vec![u32::MAX; n],
            len: 0,
        }
    }

    /// Adds `id` under `tile`; false if it was a member already.
    pub fn insert(&mut self, id: T, tile: usize) -> bool {
        if self.contains(&id) {
            return false;
        }
        self.tile_of[id.index()] = tile as u32;
        self.by_tile.insert((tile as u32, id));
        self.len += 1;
        true
    }

    /// Removes `id`; false if it was not a member.
    pub fn remove(&mut self, id: &T) -> bool {
        let t = self.tile_of[id.index()];
        if t == u32::MAX {
            return false;
        }
        self.tile_of[id.index()] = u32::MAX;
        self.by_tile.remove(&(t, *id));
        self.len -= 1;
        true
    }

    /// The tile `id` is filed under, if it is a member.
    pub fn tile(&self, id: &T) -> Option<usize> {
        let t = self.tile_of[id.index()];
        (t != u32::MAX).then_some(t as usize)
    }

    pub fn contains(&self, id: &T) -> bool {
        self.tile_of[id.index()] != u32::MAX
    }

    pub fn len(&self) -> usize {
        self.len
    }

    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Members filed under tile `t`.
    pub fn in_tile(&self, t: u32) -> impl Iterator<Item = T> + '_ {
        in_range(&self.by_tile, t..=t)
    }

    /// Members in the given tile ranges.
    pub fn in_ranges<'a>(
        &'a self,
        ranges: &'a [RangeInclusive<u32>],
    ) -> impl Iterator<Item = T> + 'a {
        in_ranges(&self.by_tile, ranges)
    }
}

impl TileSet<NodeId> {
    /// The member nearest to `p` (ties: lower id). Searches rings of tiles
    /// outward from `p`'s tile and stops once no ring further out can hold
    /// a nearer member, so the answer is the exact nearest.
    pub fn nearest(&self, layout: &Layout, p: DVec2) -> Option<NodeId> {
        if self.is_empty() {
            return None;
        }
        let home = layout.tile_xy(p);
        let mut best: Option<(f64, NodeId)> = None;
        let mut ranges = Vec::new();
        for j in 0..rings(layout, home) {
            let gap = (ring_gap(layout, j) - BOUND_SLACK).max(0.0);
            if best.is_some_and(|(bd, _)| gap * gap > bd) {
                break;
            }
            ring(layout, home, j, &mut ranges);
            for n in self.in_ranges(&ranges) {
                let d = layout.pos[n.idx()].distance_squared(p);
                if best.is_none_or(|(bd, bn)| d.total_cmp(&bd).then(n.cmp(&bn)).is_lt()) {
                    best = Some((d, n));
                }
            }
        }
        best.map(|(_, n)| n)
    }
}
