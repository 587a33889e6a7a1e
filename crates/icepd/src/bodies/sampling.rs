//! Helpers shared by the shapes: arclength parametrisation, deterministic thinning of candidate
//! surface points, point-to-segment and point-to-box distances, a 1-D minimiser.

use glam::DVec3;
use std::collections::HashMap;

/// Fraction of the requested spacing below which two surface points are merged (the later one is
/// dropped). Seams between patches (stem, keel edge, disc rims) produce near-duplicates; the
/// interior lattices are untouched because their spacing is ≈ 1.
pub(crate) const MIN_SPACING_FRACTION: f64 = 0.5;

/// Parameters `u` in `[a, b]` whose images under `curve` are equally spaced in arclength, with
/// the step `len / round(len / spacing)` (so within ±50 % of `spacing` for short curves and
/// within `spacing² / (2·len)` for long ones). Both ends are included; a curve shorter than half
/// a spacing yields its two ends (or one parameter if it has zero length).
pub(crate) fn arclength_params(
    curve: impl Fn(f64) -> DVec3,
    a: f64,
    b: f64,
    spacing: f64,
) -> Vec<f64> {
    let table = |m: usize| -> Vec<f64> {
        let mut cum = Vec::with_capacity(m + 1);
        cum.push(0.0);
        let mut prev = curve(a);
        for k in 1..=m {
            let q = curve(a + (b - a) * k as f64 / m as f64);
            cum.push(cum[k - 1] + (q - prev).length());
            prev = q;
        }
        cum
    };
    let mut m = 4096;
    let mut cum = table(m);
    let len = cum[m];
    if len <= 0.0 || b <= a {
        return vec![a];
    }
    let n = ((len / spacing).round() as usize).max(1);
    if 8 * n > m {
        m = 8 * n;
        cum = table(m);
    }
    let len = cum[m];
    let mut out = Vec::with_capacity(n + 1);
    let mut seg = 0;
    for k in 0..=n {
        let target = len * k as f64 / n as f64;
        while seg + 1 < m && cum[seg + 1] < target {
            seg += 1;
        }
        let span = cum[seg + 1] - cum[seg];
        let frac = if span > 0.0 {
            ((target - cum[seg]) / span).clamp(0.0, 1.0)
        } else {
            0.0
        };
        out.push(a + (b - a) * (seg as f64 + frac) / m as f64);
    }
    out[0] = a;
    out[n] = b;
    out
}

/// `n + 1` equally spaced values from `a` to `b` with `n = max(1, round(|b − a| / spacing))`;
/// a single value when `a == b`.
pub(crate) fn even_steps(a: f64, b: f64, spacing: f64) -> impl Iterator<Item = f64> {
    let n = if a == b {
        0
    } else {
        (((b - a).abs() / spacing).round() as usize).max(1)
    };
    (0..=n).map(move |k| {
        if n == 0 {
            a
        } else {
            a + (b - a) * k as f64 / n as f64
        }
    })
}

/// Deterministic greedy thinning: points are offered in a fixed order and accepted unless an
/// accepted point lies closer than `r`. With `mirror_y` the accepted set is the starboard half
/// (y ≥ 0) of a body symmetric in y: a point is also refused if its mirror image would come
/// closer than `r` to an accepted point (or to itself), and [`Thinner::finish`] appends the
/// mirror images of all points off the centreplane.
pub(crate) struct Thinner {
    r: f64,
    mirror_y: bool,
    cells: HashMap<(i64, i64, i64), Vec<u32>>,
    pts: Vec<DVec3>,
}

impl Thinner {
    pub(crate) fn new(r: f64, mirror_y: bool) -> Self {
        Self {
            r,
            mirror_y,
            cells: HashMap::new(),
            pts: Vec::new(),
        }
    }

    fn cell(&self, p: DVec3) -> (i64, i64, i64) {
        let c = (p / self.r).floor();
        (c.x as i64, c.y as i64, c.z as i64)
    }

    fn on_centreplane(&self, p: DVec3) -> bool {
        p.y.abs() <= 1e-9 * self.r
    }

    fn crowded(&self, p: DVec3) -> bool {
        let (cx, cy, cz) = self.cell(p);
        let r2 = self.r * self.r;
        for dz in -1..=1 {
            for dy in -1..=1 {
                for dx in -1..=1 {
                    if let Some(ids) = self.cells.get(&(cx + dx, cy + dy, cz + dz)) {
                        if ids
                            .iter()
                            .any(|&i| (self.pts[i as usize] - p).length_squared() < r2)
                        {
                            return true;
                        }
                    }
                }
            }
        }
        false
    }

    pub(crate) fn offer(&mut self, p: DVec3) {
        if self.mirror_y && !self.on_centreplane(p) {
            let mirror = DVec3::new(p.x, -p.y, p.z);
            if 2.0 * p.y.abs() < self.r || (p.y.abs() < self.r && self.crowded(mirror)) {
                return;
            }
        }
        if self.crowded(p) {
            return;
        }
        let key = self.cell(p);
        self.cells
            .entry(key)
            .or_default()
            .push(self.pts.len() as u32);
        self.pts.push(p);
    }

    pub(crate) fn finish(self) -> Vec<DVec3> {
        let mut out = self.pts;
        if self.mirror_y {
            let eps = 1e-9 * self.r;
            let mirrored: Vec<DVec3> = out
                .iter()
                .filter(|p| p.y.abs() > eps)
                .map(|p| DVec3::new(p.x, -p.y, p.z))
                .collect();
            out.extend(mirrored);
        }
        out
    }
}

/// Closest point to `p` on the segment `a`–`b` (which may have zero length).
pub(crate) fn closest_on_segment(p: DVec3, a: DVec3, b: DVec3) -> DVec3 {
    let ab = b - a;
    let l2 = ab.length_squared();
    if l2 == 0.0 {
        return a;
    }
    a + ab * ((p - a).dot(ab) / l2).clamp(0.0, 1.0)
}

/// Euclidean distance from `p` to the axis-aligned box `[lo, hi]` (0 inside).
pub(crate) fn distance_to_aabb(p: DVec3, lo: DVec3, hi: DVec3) -> f64 {
    (lo - p).max(p - hi).max(DVec3::ZERO).length()
}

/// Golden-section search for a minimum of `f` on `[a, b]`; returns `(x, f(x))` with the bracket
/// narrowed below `tol`. Both ends are checked too, so a minimum on the boundary is found exactly.
pub(crate) fn golden_min(f: impl Fn(f64) -> f64, a: f64, b: f64, tol: f64) -> (f64, f64) {
    const INV_PHI: f64 = 0.618_033_988_749_894_8;
    let (mut lo, mut hi) = (a, b);
    let mut x1 = hi - INV_PHI * (hi - lo);
    let mut x2 = lo + INV_PHI * (hi - lo);
    let (mut f1, mut f2) = (f(x1), f(x2));
    while hi - lo > tol {
        if f1 <= f2 {
            hi = x2;
            x2 = x1;
            f2 = f1;
            x1 = hi - INV_PHI * (hi - lo);
            f1 = f(x1);
        } else {
            lo = x1;
            x1 = x2;
            f1 = f2;
            x2 = lo + INV_PHI * (hi - lo);
            f2 = f(x2);
        }
    }
    let xm = 0.5 * (lo + hi);
    let mut best = (xm, f(xm));
    for x in [a, b] {
        let fx = f(x);
        if fx < best.1 {
            best = (x, fx);
        }
    }
    best
}
