//! The uniform cell grid behind every contact search (CSR, deterministic order).

use rayon::prelude::*;

/// A uniform grid of cells over a set of points, stored as CSR (cell → point indices), points
/// sorted by cell with ties in index order so iteration is deterministic.
#[derive(Clone, Debug, Default)]
pub struct CellGrid {
    pub origin: [f64; 3],
    pub cell: f64,
    pub dims: [usize; 3],
    pub start: Vec<u32>,
    pub ids: Vec<u32>,
}

/// Bounding box of the finite coordinates of `n` points (per axis; ±∞ where none is finite).
fn finite_bounds(n: usize, point: &impl Fn(usize) -> [f64; 3]) -> ([f64; 3], [f64; 3]) {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for i in 0..n {
        let p = point(i);
        for k in 0..3 {
            if p[k].is_finite() {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
    }
    (lo, hi)
}

impl CellGrid {
    /// Bins `points` (given by an accessor) into cells of size `cell`; the grid covers their
    /// bounding box, capped at `max_cells` cells per axis (points outside clamp to the border).
    pub fn build(n: usize, point: impl Fn(usize) -> [f64; 3], cell: f64, max_cells: usize) -> Self {
        let (lo, hi) = finite_bounds(n, &point);
        if n == 0 || !lo[0].is_finite() {
            return CellGrid {
                origin: [0.0; 3],
                cell,
                dims: [1, 1, 1],
                start: vec![0, 0],
                ids: vec![],
            };
        }
        let mut dims = [1usize; 3];
        for k in 0..3 {
            dims[k] = (((hi[k] - lo[k]) / cell).floor() as usize + 1).clamp(1, max_cells);
        }
        Self::fill(n, point, cell, lo, dims)
    }

    /// Bins the points into the grid of `dims` cells of size `cell` from `origin` (points
    /// outside clamp to the border cells).
    fn fill(
        n: usize,
        point: impl Fn(usize) -> [f64; 3],
        cell: f64,
        origin: [f64; 3],
        dims: [usize; 3],
    ) -> Self {
        let mut g = CellGrid {
            origin,
            cell,
            dims,
            start: vec![0; dims[0] * dims[1] * dims[2] + 1],
            ids: vec![0; n],
        };
        let keys: Vec<u32> = (0..n).map(|i| g.cell_of(point(i)) as u32).collect();
        for &k in &keys {
            g.start[k as usize + 1] += 1;
        }
        for c in 0..g.start.len() - 1 {
            g.start[c + 1] += g.start[c];
        }
        let mut fill = g.start.clone();
        for (i, &k) in keys.iter().enumerate() {
            g.ids[fill[k as usize] as usize] = i as u32;
            fill[k as usize] += 1;
        }
        g
    }

    /// Like `build`, with cells enlarged (from `cell` up) until the grid has at most
    /// `max_total` cells, so its memory is bounded whatever the points' spread.
    pub fn build_bounded(
        n: usize,
        point: impl Fn(usize) -> [f64; 3] + Copy,
        cell: f64,
        max_total: usize,
    ) -> Self {
        let (lo, hi) = finite_bounds(n, &point);
        Self::build_in_box(n, point, cell, max_total, lo, hi)
    }

    /// Like `build_bounded`, over the box that holds all but the outermost `trim` fraction of
    /// the points on each side of each axis: a few particles flung far (crushed ice sinking
    /// metres below the sheet) no longer stretch the grid and inflate every cell; they fall
    /// into the border cells, which stays correct (a clamped point's cell is never further
    /// from a neighbour's than its own would be).
    pub fn build_trimmed(
        n: usize,
        point: impl Fn(usize) -> [f64; 3] + Copy + Sync,
        cell: f64,
        max_total: usize,
        trim: f64,
    ) -> Self {
        let (mut lo, mut hi) = finite_bounds(n, &point);
        let k = ((n as f64 * trim) as usize).min(n.saturating_sub(1) / 2);
        if k > 0 {
            for a in 0..3 {
                let mut c: Vec<f64> = (0..n)
                    .into_par_iter()
                    .map(|i| point(i)[a])
                    .filter(|x| x.is_finite())
                    .collect();
                if c.len() > 2 * k {
                    let m = c.len();
                    lo[a] = *c.select_nth_unstable_by(k, f64::total_cmp).1;
                    hi[a] = *c.select_nth_unstable_by(m - 1 - k, f64::total_cmp).1;
                }
            }
        }
        Self::build_in_box(n, point, cell, max_total, lo, hi)
    }

    fn build_in_box(
        n: usize,
        point: impl Fn(usize) -> [f64; 3] + Copy,
        cell: f64,
        max_total: usize,
        lo: [f64; 3],
        hi: [f64; 3],
    ) -> Self {
        if n == 0 || !lo[0].is_finite() {
            return Self::build(n, point, cell, usize::MAX);
        }
        let mut c = cell;
        let cells = |c: f64| -> f64 {
            (0..3)
                .map(|k| ((hi[k] - lo[k]) / c).floor() + 1.0)
                .product::<f64>()
        };
        while cells(c) > max_total as f64 {
            c *= 1.25;
        }
        let mut dims = [1usize; 3];
        for k in 0..3 {
            dims[k] = (((hi[k] - lo[k]) / c).floor() as usize + 1).max(1);
        }
        Self::fill(n, point, c, lo, dims)
    }

    #[inline]
    fn axis(&self, k: usize, x: f64) -> usize {
        let c = ((x - self.origin[k]) / self.cell).floor();
        if c.is_nan() || c < 0.0 {
            0
        } else {
            (c as usize).min(self.dims[k] - 1)
        }
    }

    #[inline]
    pub fn cell_of(&self, p: [f64; 3]) -> usize {
        self.axis(0, p[0]) + self.dims[0] * (self.axis(1, p[1]) + self.dims[1] * self.axis(2, p[2]))
    }

    /// Whether p lies within `margin` of the grid's box.
    #[inline]
    pub fn near(&self, p: [f64; 3], margin: f64) -> bool {
        (0..3).all(|k| {
            p[k] >= self.origin[k] - margin
                && p[k] <= self.origin[k] + self.dims[k] as f64 * self.cell + margin
        })
    }

    /// For each cell, whether any of the 27 cells around it holds a point: one lookup tells
    /// that a query point has no neighbours (most ice particles under a hull's bounding box).
    pub fn occupied_neighbourhood(&self) -> Vec<bool> {
        let [nx, ny, nz] = self.dims;
        let mut occ = vec![false; nx * ny * nz];
        for z in 0..nz {
            for y in 0..ny {
                for x in 0..nx {
                    let c = x + nx * (y + ny * z);
                    if self.start[c + 1] == self.start[c] {
                        continue;
                    }
                    for zz in z.saturating_sub(1)..=(z + 1).min(nz - 1) {
                        for yy in y.saturating_sub(1)..=(y + 1).min(ny - 1) {
                            for xx in x.saturating_sub(1)..=(x + 1).min(nx - 1) {
                                occ[xx + nx * (yy + ny * zz)] = true;
                            }
                        }
                    }
                }
            }
        }
        occ
    }

    /// Calls f(j) for every point in the 27 cells around p.
    #[inline]
    pub fn for_neighbours(&self, p: [f64; 3], mut f: impl FnMut(usize)) {
        self.for_neighbour_slots(p, |slots| {
            for &j in &self.ids[slots] {
                f(j as usize);
            }
        });
    }

    /// Calls f with the ranges of `ids` (one per row of three cells) that hold the points in
    /// the 27 cells around p.
    #[inline]
    pub fn for_neighbour_slots(&self, p: [f64; 3], mut f: impl FnMut(std::ops::Range<usize>)) {
        let c = [self.axis(0, p[0]), self.axis(1, p[1]), self.axis(2, p[2])];
        let r = |k: usize| c[k].saturating_sub(1)..=(c[k] + 1).min(self.dims[k] - 1);
        for z in r(2) {
            for y in r(1) {
                let row = self.dims[0] * (y + self.dims[1] * z);
                let xr = r(0);
                let a = self.start[row + xr.start()] as usize;
                let b = self.start[row + xr.end() + 1] as usize;
                f(a..b);
            }
        }
    }
}
