//! Parametric icebreaker bow: a cubic-Hermite waterline swept along the raked stem direction.
//!
//! Half-breadth of the waterline at distance `s` aft of the stem (u = s/L, a = tan α,
//! m = B/(2L)):
//!
//! ```text
//! W(s) = L·[a·u + (3m − 2a)·u² + (a − 2m)·u³]   for 0 ≤ s ≤ L,   W(s) = B/2 for s ≥ L,
//! ```
//!
//! the lowest-degree curve with W(0) = 0, W'(0) = tan α, W(L) = B/2, W'(L) = 0. The hull is
//! the solid
//!
//! ```text
//! { (x, y, z) : −T ≤ z ≤ F,  x ≥ −L,  s = z·cot β − x ≥ 0,  |y| ≤ W(s) },   F = D − T,
//! ```
//!
//! i.e. every waterplane section is the waterline translated along the stem direction
//! d = (cos β, 0, sin β): a generalised cylinder over the waterline whose generators are
//! parallel to the stem line. Its tangent plane at the stem contains the stem line and the
//! waterline tangent, which is exactly the geometry behind Lindqvist's flare angle
//! tan φ = tan β / sin α. See `docs/bodies.md`.

use super::config::{BodyConfigError, ShipBowConfig};
use super::sampling::{
    arclength_params, closest_on_segment, even_steps, golden_min, Thinner, MIN_SPACING_FRACTION,
};
use super::Geometry;
use glam::DVec3;

/// Number of samples along the waterline parameter before the golden-section refinement.
const SIDE_SAMPLES: usize = 64;
/// How many sampled local minima are refined.
const SIDE_REFINE: usize = 3;

/// Parametric icebreaker bow (see the module docs for the surface, and [`ShipBowConfig`] for the
/// body frame).
#[derive(Debug, Clone, PartialEq)]
pub struct ShipBow {
    cfg: ShipBowConfig,
    l: f64,
    half_b: f64,
    t: f64,
    f: f64,
    /// Cubic waterline coefficients: W(s) = s·(a + b·u + c·u²), u = s/L.
    a: f64,
    b: f64,
    c: f64,
    sin_b: f64,
    cos_b: f64,
    cot_b: f64,
    /// Unit generator direction (cos β, 0, sin β), parallel to the stem line.
    d: DVec3,
}

/// Which face of the bow a closest point lies on.
#[derive(Clone, Copy, Debug)]
enum Face {
    /// Starboard side shell at waterline parameter `s`.
    Side(f64),
    Bottom,
    Deck,
    Aft,
}

impl ShipBow {
    pub fn new(cfg: &ShipBowConfig) -> Result<Self, BodyConfigError> {
        cfg.validate()?;
        let l = cfg.length_m;
        let half_b = 0.5 * cfg.breadth_m;
        let a = cfg.waterline_angle_deg.to_radians().tan();
        let m = half_b / l;
        let beta = cfg.stem_angle_deg.to_radians();
        Ok(Self {
            cfg: cfg.clone(),
            l,
            half_b,
            t: cfg.draught_m,
            f: cfg.depth_m - cfg.draught_m,
            a,
            b: 3.0 * m - 2.0 * a,
            c: a - 2.0 * m,
            sin_b: beta.sin(),
            cos_b: beta.cos(),
            cot_b: 1.0 / beta.tan(),
            d: DVec3::new(beta.cos(), 0.0, beta.sin()),
        })
    }

    pub fn config(&self) -> &ShipBowConfig {
        &self.cfg
    }

    /// Freeboard F = depth − draught: the deck plane's height above the waterline (m).
    pub fn freeboard_m(&self) -> f64 {
        self.f
    }

    /// Waterline half-breadth W(s) at distance `s` aft of the stem (0 ahead of the stem,
    /// B/2 from s = L on).
    pub fn waterline_half_breadth(&self, s: f64) -> f64 {
        if s <= 0.0 {
            0.0
        } else if s >= self.l {
            self.half_b
        } else {
            let u = s / self.l;
            s * (self.a + u * (self.b + u * self.c))
        }
    }

    /// dW/ds, the tangent of the local waterline angle to the centreline.
    pub fn waterline_slope(&self, s: f64) -> f64 {
        if s >= self.l {
            0.0
        } else {
            let u = s.max(0.0) / self.l;
            self.a + u * (2.0 * self.b + 3.0 * u * self.c)
        }
    }

    /// The widest local waterline angle (deg), reached at the inflection-free shoulder, and the
    /// distance aft of the stem where it occurs (m).
    pub fn max_waterline_angle(&self) -> (f64, f64) {
        // W'(u) = a + 2b·u + 3c·u², c < 0 by validation: maximum at u = −b/(3c), clamped.
        let u = (-self.b / (3.0 * self.c)).clamp(0.0, 1.0);
        let s = u * self.l;
        (self.waterline_slope(s).atan().to_degrees(), s)
    }

    /// Lindqvist's flare angle at the stem, φ = atan(tan β / sin α) (deg): the inclination of
    /// the hull's tangent plane at the stem waterline to the horizontal.
    pub fn flare_angle_deg(&self) -> f64 {
        let beta = self.cfg.stem_angle_deg.to_radians();
        let alpha = self.cfg.waterline_angle_deg.to_radians();
        (beta.tan() / alpha.sin()).atan().to_degrees()
    }

    /// The closed bow model as outward triangles, for export (`icepd export-stl`): each
    /// waterplane section is the waterline moved forward by z·cot β, cut by the aft plane
    /// x = −L, so a section at height z spans s ∈ [0, z·cot β + L]. Corners at fractions of that
    /// span (at most `spacing` apart in s) on levels at most `spacing` apart in z; the keel,
    /// deck and aft cut close it. Both sides meet on the stem line.
    pub fn triangles(&self, spacing: f64) -> Vec<[DVec3; 3]> {
        let height = self.t + self.f;
        let n_z = ((height / spacing).ceil() as usize).max(1);
        let n_s = ((self.s_end() / spacing).ceil() as usize).max(1);
        let at = |i: usize, k: usize, side: f64| {
            let z = -self.t + height * k as f64 / n_z as f64;
            let s = (z * self.cot_b + self.l) * i as f64 / n_s as f64;
            DVec3::new(z * self.cot_b - s, side * self.waterline_half_breadth(s), z)
        };
        let mut out = Vec::with_capacity(4 * n_s * n_z + 4 * n_s + 4 * n_z);
        for k in 0..n_z {
            for i in 0..n_s {
                let q = [
                    at(i, k, 1.0),
                    at(i + 1, k, 1.0),
                    at(i + 1, k + 1, 1.0),
                    at(i, k + 1, 1.0),
                ];
                out.push([q[0], q[1], q[2]]);
                out.push([q[0], q[2], q[3]]);
                let q = q.map(reflect_y);
                out.push([q[0], q[2], q[1]]);
                out.push([q[0], q[3], q[2]]);
            }
            // The aft cut, x = −L.
            let (a0, a1) = (at(n_s, k, 1.0), at(n_s, k + 1, 1.0));
            let (b0, b1) = (reflect_y(a0), reflect_y(a1));
            out.push([a0, b0, b1]);
            out.push([a0, b1, a1]);
        }
        for i in 0..n_s {
            // Keel (outward −z) and deck (+z) between the two sides.
            let (s0, s1) = (at(i, 0, 1.0), at(i + 1, 0, 1.0));
            let (p0, p1) = (reflect_y(s0), reflect_y(s1));
            out.push([s0, p0, p1]);
            out.push([s0, p1, s1]);
            let (s0, s1) = (at(i, n_z, 1.0), at(i + 1, n_z, 1.0));
            let (p0, p1) = (reflect_y(s0), reflect_y(s1));
            out.push([s0, p1, p0]);
            out.push([s0, s1, p1]);
        }
        out
    }

    /// Distance aft of the stem at which the stem line reaches the keel plane: T·cot β (m).
    pub fn forefoot_m(&self) -> f64 {
        self.t * self.cot_b
    }

    /// Point on the waterline curve C(s) = (−s, W(s), 0).
    fn waterline_point(&self, s: f64) -> DVec3 {
        DVec3::new(-s, self.waterline_half_breadth(s), 0.0)
    }

    /// Largest waterline parameter on the side shell: the deck-aft corner, L + F·cot β.
    fn s_end(&self) -> f64 {
        self.l + self.f * self.cot_b
    }

    /// Waterline parameter where the keel plane meets the aft cut: L − T·cot β.
    fn s_keel_aft(&self) -> f64 {
        self.l - self.t * self.cot_b
    }

    /// Range of the generator coordinate t (arclength along d from the waterline) on the side.
    fn t_range(&self, s: f64) -> (f64, f64) {
        let lo = (-self.t / self.sin_b).max((s - self.l) / self.cos_b);
        (lo, self.f / self.sin_b)
    }

    /// Is (x, y) inside the waterplane section at height z (no check on z)?
    fn in_section(&self, x: f64, y: f64, z: f64) -> bool {
        let s = z * self.cot_b - x;
        x >= -self.l && s >= 0.0 && y.abs() <= self.waterline_half_breadth(s)
    }

    fn contains(&self, p: DVec3) -> bool {
        p.z >= -self.t && p.z <= self.f && self.in_section(p.x, p.y, p.z)
    }

    /// Closest point of the starboard side shell's generator at `s` to `p`, and its squared
    /// distance.
    fn side_generator_closest(&self, p: DVec3, s: f64) -> (f64, DVec3) {
        let c = self.waterline_point(s);
        let (lo, hi) = self.t_range(s);
        // Rounding can leave hi a hair below lo where the generator degenerates to a point.
        let hi = hi.max(lo);
        let t = (p - c).dot(self.d).clamp(lo, hi);
        let q = c + self.d * t;
        ((q - p).length_squared(), q)
    }

    /// Closest point on the starboard side shell: (squared distance, point, s).
    fn side_closest(&self, p: DVec3) -> (f64, DVec3, f64) {
        let s_end = self.s_end();
        let g = |s: f64| self.side_generator_closest(p, s).0;
        let h = s_end / SIDE_SAMPLES as f64;
        let samples: Vec<f64> = (0..=SIDE_SAMPLES).map(|k| g(k as f64 * h)).collect();
        let mut minima: Vec<usize> = (0..=SIDE_SAMPLES)
            .filter(|&k| {
                (k == 0 || samples[k] <= samples[k - 1])
                    && (k == SIDE_SAMPLES || samples[k] <= samples[k + 1])
            })
            .collect();
        minima.sort_by(|&i, &j| samples[i].total_cmp(&samples[j]));
        let mut best = (f64::INFINITY, 0.0);
        for &k in minima.iter().take(SIDE_REFINE) {
            let lo = (k as f64 - 1.0).max(0.0) * h;
            let hi = (k as f64 + 1.0).min(SIDE_SAMPLES as f64) * h;
            let (s, d2) = golden_min(g, lo, hi, 1e-10 * (1.0 + s_end));
            if d2 < best.0 {
                best = (d2, s);
            }
        }
        let (d2, q) = self.side_generator_closest(p, best.1);
        (d2, q, best.1)
    }

    /// Exact closest boundary point for p with p.y ≥ 0: (distance, point, face).
    fn closest_boundary(&self, p: DVec3) -> (f64, DVec3, Face) {
        let (mut d2, q, s) = self.side_closest(p);
        let mut best = (q, Face::Side(s));
        let mut consider = |q: DVec3, face: Face, best: &mut (DVec3, Face)| {
            let e2 = (q - p).length_squared();
            if e2 < d2 {
                d2 = e2;
                *best = (q, face);
            }
        };
        // Planar caps: the projection counts only if it falls inside the cap; otherwise the
        // nearest cap point is on its rim, which belongs to the side shell or an aft edge.
        if self.in_section(p.x, p.y, -self.t) {
            consider(DVec3::new(p.x, p.y, -self.t), Face::Bottom, &mut best);
        }
        if self.in_section(p.x, p.y, self.f) {
            consider(DVec3::new(p.x, p.y, self.f), Face::Deck, &mut best);
        }
        if p.z >= -self.t && p.z <= self.f && self.in_section(-self.l, p.y, p.z) {
            consider(DVec3::new(-self.l, p.y, p.z), Face::Aft, &mut best);
        }
        let keel_aft = self.waterline_half_breadth(self.s_keel_aft());
        let edges = [
            (-self.t, keel_aft, Face::Bottom),
            (self.f, self.half_b, Face::Deck),
        ];
        for (z, w, face) in edges {
            let a = DVec3::new(-self.l, 0.0, z);
            let b = DVec3::new(-self.l, w, z);
            consider(closest_on_segment(p, a, b), face, &mut best);
        }
        (d2.sqrt(), best.0, best.1)
    }

    fn face_normal(&self, face: Face) -> DVec3 {
        match face {
            Face::Side(s) => {
                let w1 = self.waterline_slope(s);
                DVec3::new(w1 * self.sin_b, self.sin_b, -w1 * self.cos_b).normalize()
            }
            Face::Bottom => DVec3::NEG_Z,
            Face::Deck => DVec3::Z,
            Face::Aft => DVec3::NEG_X,
        }
    }
}

fn reflect_y(p: DVec3) -> DVec3 {
    DVec3::new(p.x, -p.y, p.z)
}

impl Geometry for ShipBow {
    fn signed_distance(&self, p: DVec3) -> f64 {
        let q = DVec3::new(p.x, p.y.abs(), p.z);
        let (d, _, _) = self.closest_boundary(q);
        if self.contains(q) {
            -d
        } else {
            d
        }
    }

    fn outward_normal(&self, p: DVec3) -> DVec3 {
        self.distance_and_normal(p).1
    }

    fn distance_and_normal(&self, p: DVec3) -> (f64, DVec3) {
        let port = p.y < 0.0;
        let q = DVec3::new(p.x, p.y.abs(), p.z);
        let (d, foot, face) = self.closest_boundary(q);
        let sign = if self.contains(q) { -1.0 } else { 1.0 };
        let n = if d > 1e-9 * (1.0 + self.l) {
            (q - foot) * (sign / d)
        } else {
            self.face_normal(face)
        };
        (sign * d, if port { reflect_y(n) } else { n })
    }

    /// Particles on the side shell (both sides, the stem line included) and on the flat bottom;
    /// none on the deck plane or the aft cut (the particle hull's aft end is open; the
    /// exact-surface contact closes it, `StructureParticles::occupy_wall_zone`). Order: the starboard half (stem line, edge curves, side columns from the stem aft,
    /// bottom plate), then the mirror images of its off-centreplane points in the same order.
    fn surface_points(&self, spacing: f64) -> Vec<DVec3> {
        assert!(
            spacing.is_finite() && spacing > 0.0,
            "surface spacing must be positive, got {spacing}"
        );
        let h = spacing;
        let mut th = Thinner::new(MIN_SPACING_FRACTION * h, true);
        let (t_lo0, t_hi) = self.t_range(0.0);
        let s_b = self.s_keel_aft();
        let s_end = self.s_end();

        // Edges first, so the seams are on the exact edge curves.
        for t in even_steps(t_lo0, t_hi, h) {
            th.offer(self.d * t); // stem line
        }
        let keel = |s: f64| {
            DVec3::new(
                -s - self.t * self.cot_b,
                self.waterline_half_breadth(s),
                -self.t,
            )
        };
        for s in arclength_params(keel, 0.0, s_b, h) {
            th.offer(keel(s));
        }
        let keel_aft_w = self.waterline_half_breadth(s_b);
        for y in even_steps(0.0, keel_aft_w, h) {
            th.offer(DVec3::new(-self.l, y, -self.t));
        }
        let aft = |s: f64| {
            DVec3::new(
                -self.l,
                self.waterline_half_breadth(s),
                (s - self.l) * self.sin_b / self.cos_b,
            )
        };
        for s in arclength_params(aft, s_b, s_end, h) {
            th.offer(aft(s));
        }
        let deck = |s: f64| {
            DVec3::new(
                self.f * self.cot_b - s,
                self.waterline_half_breadth(s),
                self.f,
            )
        };
        for s in arclength_params(deck, 0.0, s_end, h) {
            th.offer(deck(s));
        }

        // Side shell: columns along the generators, equally spaced in the arclength of the
        // normal section Γ(s) = C(s) − (C(s)·d)d, which is the developed (unrolled) coordinate of
        // this developable surface; each column evenly filled from its lower to its upper end.
        let normal_section = |s: f64| {
            let c = self.waterline_point(s);
            c - self.d * c.dot(self.d)
        };
        for s in arclength_params(normal_section, 0.0, s_end, h) {
            let c = self.waterline_point(s);
            let (lo, hi) = self.t_range(s);
            for t in even_steps(lo, hi.max(lo), h) {
                th.offer(c + self.d * t);
            }
        }

        // Flat bottom: columns across the keel plane from the forefoot aft.
        for s in even_steps(0.0, s_b, h) {
            let x = -s - self.t * self.cot_b;
            for y in even_steps(0.0, self.waterline_half_breadth(s), h) {
                th.offer(DVec3::new(x, y, -self.t));
            }
        }
        th.finish()
    }

    fn bounding_box(&self) -> (DVec3, DVec3) {
        (
            DVec3::new(-self.l, -self.half_b, -self.t),
            DVec3::new(self.f * self.cot_b, self.half_b, self.f),
        )
    }
}
