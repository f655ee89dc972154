//! A uniform grid over the map, rebuilt by counting sort from a snapshot of
//! positions: the broad phase for sensing and collision checks.
//!
//! Robots and buckets are equal discs, so a uniform grid with cells about one
//! query radius wide answers every query from 3 × 3 cells, and its rebuild is
//! linear; a BVH (parry2d's `Bvh`) would add a tree for no gain here.

use glam::DVec2;

/// Items (by index) bucketed into square cells.
#[derive(Debug, Clone)]
pub struct Grid {
    cell: f64,
    inv_cell: f64,
    nx: usize,
    ny: usize,
    /// The last cell's column and row, as floats (for `coords`).
    max_x: f64,
    max_y: f64,
    /// `start[c]..start[c+1]` are the items of cell `c` in `items`.
    start: Vec<u32>,
    items: Vec<u32>,
    cell_of: Vec<u32>,
    /// Scratch: the next free slot of each cell during a rebuild.
    next: Vec<u32>,
}

impl Grid {
    /// Cells plus items below which a rebuild sorts everything again when
    /// any item changed cell: moving items one by one pays only in big
    /// grids.
    const MOVE_MIN: usize = 1024;

    /// A grid over `[0, width] × [0, length]` with square cells of side `cell`.
    pub fn new(width: f64, length: f64, cell: f64) -> Self {
        let nx = (width / cell).ceil().max(1.0) as usize;
        let ny = (length / cell).ceil().max(1.0) as usize;
        Grid {
            cell,
            inv_cell: 1.0 / cell,
            nx,
            ny,
            max_x: (nx - 1) as f64,
            max_y: (ny - 1) as f64,
            start: vec![0; nx * ny + 1],
            items: Vec::new(),
            cell_of: Vec::new(),
            next: Vec::new(),
        }
    }

    /// Side of a cell, u.
    pub fn cell(&self) -> f64 {
        self.cell
    }

    #[inline]
    fn coords(&self, p: DVec2) -> (usize, usize) {
        cell_coords(p, self.inv_cell, self.max_x, self.max_y)
    }

    /// Rebuilds from `points`; item `i` is `points[i]`. When the items are
    /// the same and none changed cell, nothing else changes; in a big grid
    /// ([`Self::MOVE_MIN`]) with few that changed, those few are moved in
    /// the lists (each to its place among its new cell's items by id)
    /// instead of sorting every item again. Either way the grid ends as a
    /// rebuild from scratch would leave it.
    pub fn rebuild(&mut self, points: impl ExactSizeIterator<Item = DVec2>) {
        let n = points.len();
        let (inv, max_x, max_y, nx) = (self.inv_cell, self.max_x, self.max_y, self.nx);
        let cell_id = |p: DVec2| {
            let (cx, cy) = cell_coords(p, inv, max_x, max_y);
            (cy * nx + cx) as u32
        };
        let cells = self.nx * self.ny;
        if n == self.cell_of.len() && cells + n < Self::MOVE_MIN {
            let mut changed = false;
            for (p, old) in points.zip(&mut self.cell_of) {
                let c = cell_id(p);
                changed |= c != *old;
                *old = c;
            }
            if !changed {
                return;
            }
        } else if n == self.cell_of.len() {
            // `next` doubles as the list of moves: item, old cell, new cell.
            let mut moves = std::mem::take(&mut self.next);
            moves.clear();
            for (i, (p, old)) in points.zip(&mut self.cell_of).enumerate() {
                let c = cell_id(p);
                if c != *old {
                    moves.extend([i as u32, *old, c]);
                    *old = c;
                }
            }
            // A move shifts the entries of the cells between its two cells
            // (about a row of cells for a move up or down); past a share of
            // the whole, sorting all again is cheaper.
            let incremental = moves.len() / 3 * (self.nx + 8) <= cells + n;
            if incremental {
                for m in moves.chunks_exact(3) {
                    self.move_item(m[0], m[1] as usize, m[2] as usize);
                }
            }
            let done = moves.is_empty() || incremental;
            self.next = moves;
            if done {
                return;
            }
        } else {
            self.cell_of.clear();
            for p in points {
                self.cell_of.push(cell_id(p));
            }
        }
        self.start.fill(0);
        for &c in &self.cell_of {
            self.start[c as usize + 1] += 1;
        }
        for c in 0..self.nx * self.ny {
            self.start[c + 1] += self.start[c];
        }
        self.items.clear();
        self.items.resize(n, 0);
        // Fill in index order, so each cell lists its items by increasing id.
        self.next.clear();
        self.next
            .extend_from_slice(&self.start[..self.nx * self.ny]);
        for (i, &c) in self.cell_of.iter().enumerate() {
            let slot = &mut self.next[c as usize];
            self.items[*slot as usize] = i as u32;
            *slot += 1;
        }
    }

    /// Moves item `i` from cell `a`'s list to its place by id in cell `b`'s
    /// (`a != b`): the entries between shift by one, and so do the starts
    /// of the cells between.
    fn move_item(&mut self, i: u32, a: usize, b: usize) {
        let (sa, ea) = (self.start[a] as usize, self.start[a + 1] as usize);
        let from = sa
            + (self.items[sa..ea].iter())
                .position(|&j| j == i)
                .expect("an item is listed in the cell it was in");
        let (sb, eb) = (self.start[b] as usize, self.start[b + 1] as usize);
        let to = sb + self.items[sb..eb].partition_point(|&j| j < i);
        if a < b {
            self.items[from..to].rotate_left(1);
            for s in &mut self.start[a + 1..=b] {
                *s -= 1;
            }
        } else {
            self.items[to..=from].rotate_right(1);
            for s in &mut self.start[b + 1..=a] {
                *s += 1;
            }
        }
    }

    /// Calls `f` with every item whose cell touches the square of half-side
    /// `r` around `p` (a superset of the items within `r`), cell by cell.
    #[inline]
    pub fn for_each_near(&self, p: DVec2, r: f64, mut f: impl FnMut(u32)) {
        let (x0, y0) = self.coords(p - DVec2::splat(r));
        let (x1, y1) = self.coords(p + DVec2::splat(r));
        for cy in y0..=y1 {
            let row = cy * self.nx;
            let (a, b) = (
                self.start[row + x0] as usize,
                self.start[row + x1 + 1] as usize,
            );
            for &i in &self.items[a..b] {
                f(i);
            }
        }
    }
}

/// Items (by id) in square cells, each cell's list sorted by id and changed
/// one item at a time: for items that seldom move (stored buckets), where
/// rebuilding a [`Grid`] for every change would cost the whole set. A query
/// visits the items in the order a `Grid` over the same cells, with items
/// numbered by id, would.
#[derive(Debug, Clone)]
pub struct CellLists {
    inv_cell: f64,
    nx: usize,
    max_x: f64,
    max_y: f64,
    lists: Vec<Vec<u32>>,
    len: usize,
}

impl CellLists {
    /// No items, over `[0, width] × [0, length]` in cells of side `cell`
    /// (the cells of `Grid::new` with the same arguments).
    pub fn new(width: f64, length: f64, cell: f64) -> Self {
        let g = Grid::new(width, length, cell);
        CellLists {
            inv_cell: g.inv_cell,
            nx: g.nx,
            max_x: g.max_x,
            max_y: g.max_y,
            lists: vec![Vec::new(); g.nx * g.ny],
            len: 0,
        }
    }

    fn cell_of(&self, p: DVec2) -> usize {
        let (cx, cy) = cell_coords(p, self.inv_cell, self.max_x, self.max_y);
        cy * self.nx + cx
    }

    /// Adds item `id` at `p` (it must not be in already).
    pub fn insert(&mut self, id: u32, p: DVec2) {
        let c = self.cell_of(p);
        let list = &mut self.lists[c];
        let at = list.binary_search(&id).expect_err("an item is added twice");
        list.insert(at, id);
        self.len += 1;
    }

    /// Removes item `id`, added at `p`. Returns whether it was there.
    pub fn remove(&mut self, id: u32, p: DVec2) -> bool {
        let c = self.cell_of(p);
        let list = &mut self.lists[c];
        match list.binary_search(&id) {
            Ok(at) => {
                list.remove(at);
                self.len -= 1;
                true
            }
            Err(_) => false,
        }
    }

    /// Is item `id` in the cell holding `p`?
    pub fn contains(&self, id: u32, p: DVec2) -> bool {
        self.lists[self.cell_of(p)].binary_search(&id).is_ok()
    }

    /// Number of items.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether there are no items.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// As [`Grid::for_each_near`]: every item whose cell touches the square
    /// of half-side `r` around `p`, cell by cell, each cell's by id.
    #[inline]
    pub fn for_each_near(&self, p: DVec2, r: f64, mut f: impl FnMut(u32)) {
        let (x0, y0) = cell_coords(p - DVec2::splat(r), self.inv_cell, self.max_x, self.max_y);
        let (x1, y1) = cell_coords(p + DVec2::splat(r), self.inv_cell, self.max_x, self.max_y);
        for cy in y0..=y1 {
            let row = cy * self.nx;
            for list in &self.lists[row + x0..=row + x1] {
                for &i in list {
                    f(i);
                }
            }
        }
    }
}

/// The column and row of the cell holding `p` (clamped to the grid). The
/// clamp comes before the cast (NaN goes to 0, as `max` drops it), which
/// picks the same cell as truncating first and clamping the integer.
#[inline]
fn cell_coords(p: DVec2, inv_cell: f64, max_x: f64, max_y: f64) -> (usize, usize) {
    let cx = (p.x * inv_cell).max(0.0).min(max_x) as u32;
    let cy = (p.y * inv_cell).max(0.0).min(max_y) as u32;
    (cx as usize, cy as usize)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// The grid query is a superset of the brute-force answer.
    #[test]
    fn near_query_matches_brute_force() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let pts: Vec<DVec2> = (0..500)
            .map(|_| DVec2::new(rng.random_range(0.0..200.0), rng.random_range(0.0..300.0)))
            .collect();
        let mut g = Grid::new(200.0, 300.0, 10.0);
        g.rebuild(pts.iter().copied());
        for _ in 0..200 {
            let p = DVec2::new(rng.random_range(-5.0..205.0), rng.random_range(-5.0..305.0));
            let r = rng.random_range(0.0..30.0);
            let mut got = Vec::new();
            g.for_each_near(p, r, |i| {
                if pts[i as usize].distance(p) <= r {
                    got.push(i)
                }
            });
            got.sort();
            let want: Vec<u32> = (0..pts.len() as u32)
                .filter(|&i| pts[i as usize].distance(p) <= r)
                .collect();
            assert_eq!(got, want);
        }
    }

    /// A grid kept up to date through many rebuilds, with items moving a
    /// little (moved one by one in a big grid) or far (sorted again), lists
    /// what one built from scratch lists, in the same order; in a big grid
    /// (cells of 9 u) and a small one (cells of 20 u, below
    /// `Grid::MOVE_MIN`).
    #[test]
    fn rebuilds_match_a_fresh_grid() {
        for cell in [9.0, 20.0] {
            rebuilds_match_a_fresh_grid_of(cell);
        }
    }

    fn rebuilds_match_a_fresh_grid_of(cell: f64) {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let mut pts: Vec<DVec2> = (0..300)
            .map(|_| DVec2::new(rng.random_range(0.0..200.0), rng.random_range(0.0..300.0)))
            .collect();
        let mut g = Grid::new(200.0, 300.0, cell);
        g.rebuild(pts.iter().copied());
        for round in 0..400 {
            // Most rounds nudge every item (a few change cell, moved in
            // place); some throw a few far (moved in place too) or all
            // (sorted again).
            let far = match round % 10 {
                0 => pts.len(),
                1 => 3,
                _ => 0,
            };
            for (k, p) in pts.iter_mut().enumerate() {
                *p = if k < far {
                    DVec2::new(rng.random_range(-5.0..205.0), rng.random_range(-5.0..305.0))
                } else {
                    *p + DVec2::new(rng.random_range(-0.3..0.3), rng.random_range(-0.3..0.3))
                };
            }
            g.rebuild(pts.iter().copied());
            let mut fresh = Grid::new(200.0, 300.0, cell);
            fresh.rebuild(pts.iter().copied());
            assert_eq!(
                g.start, fresh.start,
                "cell {cell}, round {round}: cell starts"
            );
            assert_eq!(g.items, fresh.items, "cell {cell}, round {round}: items");
            assert_eq!(
                g.cell_of, fresh.cell_of,
                "cell {cell}, round {round}: cells"
            );
        }
    }

    /// Cell lists changed item by item visit the same items in the same
    /// order as a grid rebuilt from the items left, numbered by id.
    #[test]
    fn cell_lists_follow_the_grid_order() {
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let pts: Vec<DVec2> = (0..400)
            .map(|_| DVec2::new(rng.random_range(0.0..200.0), rng.random_range(0.0..300.0)))
            .collect();
        let mut lists = CellLists::new(200.0, 300.0, 12.0);
        let mut present = vec![false; pts.len()];
        for _ in 0..3000 {
            let i = rng.random_range(0..pts.len());
            if present[i] {
                assert!(lists.remove(i as u32, pts[i]));
            } else {
                lists.insert(i as u32, pts[i]);
            }
            present[i] = !present[i];
        }
        let ids: Vec<u32> = (0..pts.len() as u32)
            .filter(|&i| present[i as usize])
            .collect();
        assert_eq!(lists.len(), ids.len());
        let mut g = Grid::new(200.0, 300.0, 12.0);
        g.rebuild(ids.iter().map(|&i| pts[i as usize]));
        for _ in 0..300 {
            let p = DVec2::new(rng.random_range(-5.0..205.0), rng.random_range(-5.0..305.0));
            let r = rng.random_range(0.0..30.0);
            let (mut a, mut b) = (Vec::new(), Vec::new());
            lists.for_each_near(p, r, |i| a.push(i));
            g.for_each_near(p, r, |k| b.push(ids[k as usize]));
            assert_eq!(a, b);
        }
    }
}
