//! Rigid bodies: signed distances, normals, surface particles, the bow's Lindqvist angles,
//! configs and the start-clear check.
//!
//! The measured figures quoted in docs/bodies.md are printed by
//! `cargo test -p icepd --test bodies -- --nocapture`.

use glam::DVec3;
use icepd::bodies::{
    BodyConfigError, Cone, ConeBreaking, ConeConfig, Geometry, RigidBody, RigidBodyConfig, Shape,
    ShapeConfig, ShipBow, ShipBowConfig, Sphere, SphereConfig, VerticalCylinder,
    VerticalCylinderConfig,
};
use std::collections::HashMap;

// ---------------------------------------------------------------- helpers

fn paper_bow() -> ShipBow {
    ShipBow::new(&ShipBowConfig::paper()).unwrap()
}

fn cylinder() -> VerticalCylinder {
    VerticalCylinder::new(&VerticalCylinderConfig {
        radius_m: 1.5,
        height_m: 4.0,
        waterline_z_m: Some(3.0),
    })
    .unwrap()
}

fn upward_cone() -> Cone {
    Cone::new(&ConeConfig {
        base_radius_m: 4.0,
        top_radius_m: 1.0,
        height_m: 3.0,
        waterline_z_m: 2.0,
    })
    .unwrap()
}

fn downward_cone() -> Cone {
    Cone::new(&ConeConfig {
        base_radius_m: 1.0,
        top_radius_m: 3.0,
        height_m: 2.0,
        waterline_z_m: 1.5,
    })
    .unwrap()
}

fn sphere() -> Sphere {
    Sphere::new(&SphereConfig { radius_m: 2.0 }).unwrap()
}

/// Deterministic pseudo-random numbers in [0, 1) (xorshift), so the tests need no RNG crate.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    fn in_box(&mut self, lo: DVec3, hi: DVec3) -> DVec3 {
        lo + (hi - lo) * DVec3::new(self.next(), self.next(), self.next())
    }
}

/// Uniform grid over points for nearest-neighbour queries up to a radius `reach`.
struct Grid<'a> {
    pts: &'a [DVec3],
    cell: f64,
    map: HashMap<(i64, i64, i64), Vec<usize>>,
}

impl<'a> Grid<'a> {
    fn new(pts: &'a [DVec3], reach: f64) -> Self {
        let mut map: HashMap<_, Vec<usize>> = HashMap::new();
        for (i, p) in pts.iter().enumerate() {
            map.entry(Self::key(*p, reach)).or_default().push(i);
        }
        Self {
            pts,
            cell: reach,
            map,
        }
    }
    fn key(p: DVec3, cell: f64) -> (i64, i64, i64) {
        let c = (p / cell).floor();
        (c.x as i64, c.y as i64, c.z as i64)
    }
    /// Distance to the nearest point other than index `skip` (∞ beyond `reach`).
    fn nearest(&self, p: DVec3, skip: Option<usize>) -> f64 {
        let (cx, cy, cz) = Self::key(p, self.cell);
        let mut best = f64::INFINITY;
        for dz in -1..=1 {
            for dy in -1..=1 {
                for dx in -1..=1 {
                    if let Some(ids) = self.map.get(&(cx + dx, cy + dy, cz + dz)) {
                        for &i in ids {
                            if Some(i) != skip {
                                best = best.min((self.pts[i] - p).length());
                            }
                        }
                    }
                }
            }
        }
        if best <= self.cell {
            best
        } else {
            f64::INFINITY
        }
    }
}

struct Spacing {
    min: f64,
    median: f64,
    mean: f64,
    max: f64,
    /// Largest distance from a point of a 4× finer sampling of the surface to its nearest
    /// particle: the biggest hole in the shell.
    hole: f64,
}

fn spacing_stats(g: &dyn Geometry, h: f64) -> Spacing {
    let pts = g.surface_points(h);
    let grid = Grid::new(&pts, 2.0 * h);
    let mut nn: Vec<f64> = (0..pts.len())
        .map(|i| grid.nearest(pts[i], Some(i)))
        .collect();
    nn.sort_by(f64::total_cmp);
    let fine = g.surface_points(h / 4.0);
    let hole = fine
        .iter()
        .map(|&p| grid.nearest(p, None))
        .fold(0.0, f64::max);
    Spacing {
        min: nn[0],
        median: nn[nn.len() / 2],
        mean: nn.iter().sum::<f64>() / nn.len() as f64,
        max: nn[nn.len() - 1],
        hole,
    }
}

/// Root of `f` on `[a, b]` by bisection (f(a), f(b) of opposite signs).
fn bisect(f: impl Fn(f64) -> f64, mut a: f64, mut b: f64) -> f64 {
    let fa = f(a);
    assert!(fa * f(b) < 0.0, "no sign change on [{a}, {b}]");
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        if (f(m) < 0.0) == (fa < 0.0) {
            a = m;
        } else {
            b = m;
        }
    }
    0.5 * (a + b)
}

fn shapes() -> Vec<(&'static str, Shape)> {
    vec![
        ("ship_bow", Shape::ShipBow(paper_bow())),
        ("vertical_cylinder", Shape::VerticalCylinder(cylinder())),
        ("cone_up", Shape::Cone(upward_cone())),
        ("cone_down", Shape::Cone(downward_cone())),
        ("sphere", Shape::Sphere(sphere())),
    ]
}

// ---------------------------------------------------------------- signed distance

#[test]
fn sdf_sign_inside_and_outside() {
    let cases: Vec<(Shape, Vec<DVec3>, Vec<DVec3>)> = vec![
        (
            Shape::ShipBow(paper_bow()),
            vec![
                DVec3::new(-8.0, 0.0, -1.0),
                DVec3::new(-15.9, 9.0, 0.5),
                DVec3::new(-15.0, 0.5, -4.9),
                DVec3::new(-0.1, 0.0, 0.0),
            ],
            vec![
                DVec3::new(0.1, 0.0, 0.0),    // ahead of the stem
                DVec3::new(-8.0, 6.5, 0.0),   // outside the waterline, W(8) ≈ 5.83
                DVec3::new(-8.0, -6.5, 0.0),  // same to port
                DVec3::new(-15.0, 0.0, -5.1), // below the keel
                DVec3::new(-16.1, 0.0, 0.0),  // aft of the cut
                DVec3::new(-8.0, 0.0, 2.1),   // above the deck
                DVec3::new(-2.0, 0.0, -1.0),  // under the raked stem
            ],
        ),
        (
            Shape::VerticalCylinder(cylinder()),
            vec![
                DVec3::ZERO,
                DVec3::new(1.4, 0.0, -2.9),
                DVec3::new(0.0, 0.0, 0.9),
            ],
            vec![
                DVec3::new(1.6, 0.0, 0.0),
                DVec3::new(0.0, 0.0, 1.1),
                DVec3::new(0.0, 0.0, -3.1),
            ],
        ),
        (
            Shape::Cone(upward_cone()),
            vec![DVec3::new(3.5, 0.0, -1.9), DVec3::new(0.0, 0.9, 0.9)],
            vec![DVec3::new(3.0, 0.0, 0.5), DVec3::new(0.0, 0.0, 1.1)],
        ),
        (
            Shape::Cone(downward_cone()),
            vec![DVec3::new(2.5, 0.0, 0.4), DVec3::new(0.0, 0.0, -1.4)],
            vec![DVec3::new(1.5, 0.0, -1.4), DVec3::new(0.0, 0.0, 0.6)],
        ),
        (
            Shape::Sphere(sphere()),
            vec![DVec3::new(1.9, 0.0, 0.0)],
            vec![DVec3::new(1.2, 1.2, 1.2)],
        ),
    ];
    for (shape, inside, outside) in cases {
        for p in inside {
            assert!(
                shape.signed_distance(p) < 0.0,
                "{shape:?}: {p} should be inside"
            );
        }
        for p in outside {
            assert!(
                shape.signed_distance(p) > 0.0,
                "{shape:?}: {p} should be outside"
            );
        }
    }
}

#[test]
fn sdf_known_values() {
    let bow = paper_bow();
    // Straight below the flat keel (forefoot at x = −5·cot 20° = −13.74 m).
    assert!((bow.signed_distance(DVec3::new(-15.0, 0.0, -6.0)) - 1.0).abs() < 1e-9);
    // Inside, nearest face the deck plane z = 2.
    assert!((bow.signed_distance(DVec3::new(-15.0, 0.0, 1.5)) + 0.5).abs() < 1e-9);
    // Beside the parallel part of the side above the waterline (y = B/2 there).
    assert!((bow.signed_distance(DVec3::new(-15.0, 11.2, 1.0)) - 1.0).abs() < 1e-9);
    // Ahead of the stem at the waterline: distance to the stem line, |(1,0,0) × d| = sin β.
    let d = bow.signed_distance(DVec3::new(1.0, 0.0, 0.0));
    assert!((d - 20f64.to_radians().sin()).abs() < 1e-9, "{d}");

    let cyl = cylinder(); // r = 1.5, z from −3 to 1
    assert!((cyl.signed_distance(DVec3::new(2.5, 0.0, 0.0)) - 1.0).abs() < 1e-12);
    assert!((cyl.signed_distance(DVec3::new(0.0, 0.0, -0.5)) + 1.5).abs() < 1e-12);
    let corner = cyl.signed_distance(DVec3::new(0.0, 2.5, 2.0));
    assert!((corner - 2f64.sqrt()).abs() < 1e-12);
    let cone = upward_cone(); // r 4 → 1 over z −2 → 1: slant at 45°
    let p = DVec3::new(0.0, 3.0, -1.0); // slant radius at z = −1 is 3: on the surface
    assert!(cone.signed_distance(p).abs() < 1e-12);
    let q = p + DVec3::new(0.0, 1.0, 1.0).normalize() * 0.3;
    assert!((cone.signed_distance(q) - 0.3).abs() < 1e-12);
    assert!((sphere().signed_distance(DVec3::new(0.0, 3.0, 0.0)) - 1.0).abs() < 1e-15);
}

/// The bow's distance is exact: compared with brute force over a dense sampling of its
/// shell (which can only be farther, by at most the sampling's hole size).
#[test]
fn bow_sdf_matches_brute_force() {
    let bow = paper_bow();
    let dense = bow.surface_points(0.05);
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    let mut checked = 0;
    while checked < 60 {
        // Region where the nearest surface is the side shell or the bottom (not the deck or
        // the aft cut, which carry no particles).
        let p = rng.in_box(DVec3::new(-11.0, -12.0, -6.0), DVec3::new(3.0, 12.0, 1.0));
        let exact = bow.signed_distance(p);
        let brute = dense
            .iter()
            .map(|q| (*q - p).length())
            .fold(f64::INFINITY, f64::min);
        if exact < 0.0 && 2.0 - p.z < 0.05 - exact {
            continue; // the deck plane z = 2 (no particles) may be nearer
        }
        assert!(
            brute >= exact.abs() - 1e-9,
            "{p}: exact {exact} brute {brute}"
        );
        assert!(
            brute - exact.abs() < 0.04,
            "{p}: exact {exact} brute {brute}"
        );
        checked += 1;
    }
}

/// The outward normal is the gradient of the signed distance, for every shape.
#[test]
fn normals_are_sdf_gradients() {
    let mut rng = Rng(12345);
    for (name, shape) in shapes() {
        let (lo, hi) = shape.bounding_box();
        let pad = DVec3::splat(1.0);
        let mut n_checked = 0;
        for _ in 0..400 {
            let p = rng.in_box(lo - pad, hi + pad);
            let e = 1e-6;
            let grad = DVec3::new(
                shape.signed_distance(p + DVec3::X * e) - shape.signed_distance(p - DVec3::X * e),
                shape.signed_distance(p + DVec3::Y * e) - shape.signed_distance(p - DVec3::Y * e),
                shape.signed_distance(p + DVec3::Z * e) - shape.signed_distance(p - DVec3::Z * e),
            ) / (2.0 * e);
            // Skip the medial set, where the gradient jumps.
            if (grad.length() - 1.0).abs() > 1e-4 {
                continue;
            }
            let n = shape.outward_normal(p);
            assert!((n.length() - 1.0).abs() < 1e-12, "{name}: |n| at {p}");
            assert!(
                (n - grad).length() < 1e-4,
                "{name}: n {n} vs grad {grad} at {p}"
            );
            n_checked += 1;
        }
        assert!(n_checked > 300, "{name}: only {n_checked} points checked");
    }
}

// ---------------------------------------------------------------- surface particles

#[test]
fn surface_points_lie_on_the_surface_with_the_requested_spacing() {
    for (name, shape) in shapes() {
        let h = match name {
            "ship_bow" => 0.25,
            _ => 0.1,
        };
        let pts = shape.surface_points(h);
        let worst = pts
            .iter()
            .map(|&p| shape.signed_distance(p).abs())
            .fold(0.0, f64::max);
        assert!(worst < 1e-9, "{name}: a point is {worst} m off the surface");
        let s = spacing_stats(&shape, h);
        println!(
            "{name:18} h = {h}: {} points, nearest neighbour min {:.3}h median {:.3}h \
             mean {:.3}h max {:.3}h, largest hole {:.3}h",
            pts.len(),
            s.min / h,
            s.median / h,
            s.mean / h,
            s.max / h,
            s.hole / h
        );
        assert!(s.min >= 0.5 * h - 1e-9, "{name}: min nn {}", s.min / h);
        assert!(
            (0.9 * h..=1.05 * h).contains(&s.median),
            "{name}: median nn {}",
            s.median / h
        );
        assert!(s.max <= 1.3 * h, "{name}: max nn {}", s.max / h);
        assert!(s.hole <= 0.75 * h, "{name}: hole {}", s.hole / h);
    }
}

#[test]
fn surface_points_are_deterministic_and_the_bow_is_symmetric() {
    let bow = paper_bow();
    let a = bow.surface_points(0.3);
    assert_eq!(a, bow.surface_points(0.3));
    let key = |p: &DVec3| {
        (
            (p.x * 1e6).round() as i64,
            (p.y * 1e6).round() as i64,
            (p.z * 1e6).round() as i64,
        )
    };
    let mut set: Vec<_> = a.iter().map(key).collect();
    let mut mirrored: Vec<_> = a.iter().map(|p| key(&DVec3::new(p.x, -p.y, p.z))).collect();
    set.sort();
    mirrored.sort();
    assert_eq!(set, mirrored);
    let (lo, hi) = bow.bounding_box();
    assert!(a
        .iter()
        .all(|p| p.cmpge(lo - 1e-9).all() && p.cmple(hi + 1e-9).all()));
    let ymax = a.iter().map(|p| p.y).fold(f64::MIN, f64::max);
    assert!((ymax - 10.2).abs() < 1e-9);
}

/// The paper's bow at dx = 0.125 m (Section 5.1) with the default spacing dx/2.
#[test]
fn paper_bow_particle_count() {
    let bow = paper_bow();
    let dx = 0.125;
    let n_half = bow.surface_points(dx / 2.0).len();
    let n_full = bow.surface_points(dx).len();
    let n_demo = bow.surface_points(0.4 / 2.0).len();
    println!(
        "paper bow: {n_half} particles at spacing dx/2 = {} m, {n_full} at dx = {dx} m \
         (paper: 51,200; the Section 4.2 dx = 0.25 m at dx/2 is the same {n_full}); \
         {n_demo} at 0.2 m = dx/2 for a demo dx = 0.4 m",
        dx / 2.0
    );
    // The shell's area is about n·h²; a 20 % band catches a broken sampler, not a retune.
    let area_half = n_half as f64 * (dx / 2.0) * (dx / 2.0);
    let area_full = n_full as f64 * dx * dx;
    assert!(
        (area_half / area_full - 1.0).abs() < 0.05,
        "{area_half} vs {area_full}"
    );
    assert!(
        (300.0..420.0).contains(&area_half),
        "shell area {area_half} m²"
    );
}

// ---------------------------------------------------------------- bow angles

#[test]
fn bow_reaches_half_breadth_at_the_aft_end() {
    let bow = paper_bow();
    let x = -16.0 + 1e-9;
    let y = bisect(|y| bow.signed_distance(DVec3::new(x, y, 0.0)), 0.0, 12.0);
    assert!((y - 10.2).abs() < 1e-6, "half-breadth at the aft cut {y}");
    let n = bow.outward_normal(DVec3::new(x, y, 0.0));
    assert!(
        (n - DVec3::Y).length() < 1e-6,
        "waterline meets the aft end parallel: {n}"
    );
    assert!((bow.waterline_half_breadth(16.0) - 10.2).abs() < 1e-12);
    assert!(bow.waterline_slope(16.0 - 1e-12).abs() < 1e-9);
}

/// Lindqvist's three angles, measured on the surface through the signed distance only.
#[test]
fn bow_angles_match_lindqvist() {
    let bow = paper_bow();
    let (alpha, beta) = (20f64.to_radians(), 20f64.to_radians());
    let phi = (beta.tan() / alpha.sin()).atan();

    // Waterline angle α: the waterline's half-breadth just aft of the stem.
    let s = 1e-4;
    let y = bisect(|y| bow.signed_distance(DVec3::new(-s, y, 0.0)), 0.0, 1.0);
    let alpha_chord = (y / s).atan();
    assert!(
        (alpha_chord - alpha).abs().to_degrees() < 0.01,
        "{}",
        alpha_chord.to_degrees()
    );

    // Stem angle β: the stem line (the foremost point on the centreplane) at two depths.
    let stem_x = |z: f64| bisect(|x| bow.signed_distance(DVec3::new(x, 0.0, z)), -15.0, 5.0);
    let (z1, z2) = (-1.0, -3.0);
    let beta_m = ((z1 - z2) / (stem_x(z1) - stem_x(z2))).atan();
    assert!(
        (beta_m - beta).abs().to_degrees() < 1e-6,
        "{}",
        beta_m.to_degrees()
    );
    assert!(
        stem_x(0.0).abs() < 1e-9,
        "the stem is at the origin on the waterline"
    );

    // Flare angle φ, two ways at the stem waterline (starboard, just off the stem).
    let p0 = DVec3::new(-s, y, 0.0);
    let n = bow.outward_normal(p0);
    // (a) The tangent plane's inclination to the horizontal = the normal's angle to the
    //     downward vertical.
    let phi_n = n.truncate().length().atan2(-n.z);
    println!(
        "bow angles: α {:.4}°, β {:.4}°, φ from the normal {:.4}° (Lindqvist {:.4}°)",
        alpha_chord.to_degrees(),
        beta_m.to_degrees(),
        phi_n.to_degrees(),
        phi.to_degrees()
    );
    assert!((phi_n - phi).abs().to_degrees() < 0.5);
    // (b) The slope of the hull in the vertical plane normal to the waterline: step 5 cm down
    //     and find where that plane meets the hull.
    //     Close to the stem so that the plane stays on the starboard side and the waterline's
    //     curvature does not matter.
    let s2 = 0.01;
    let y2 = bisect(|y| bow.signed_distance(DVec3::new(-s2, y, 0.0)), 0.0, 1.0);
    let p2 = DVec3::new(-s2, y2, 0.0);
    let m = bow.outward_normal(p2).truncate().extend(0.0).normalize();
    let dz = -0.002;
    let lam = bisect(
        |l| bow.signed_distance(p2 + m * l + DVec3::Z * dz),
        -0.003,
        0.0,
    );
    let phi_section = (-dz / -lam).atan();
    assert!(
        (phi_section - phi).abs().to_degrees() < 0.5,
        "{}",
        phi_section.to_degrees()
    );
    // The normal is horizontal-perpendicular to the waterline (α) and to the stem line (β).
    assert!((n.x.atan2(n.y) - alpha).abs().to_degrees() < 0.01);
    let stem_dir = DVec3::new(beta.cos(), 0.0, beta.sin());
    assert!(n.dot(stem_dir).abs() < 1e-4);
    assert!((bow.flare_angle_deg() - phi.to_degrees()).abs() < 1e-12);
}

#[test]
fn bow_waterline_is_monotone_with_a_single_shoulder() {
    let bow = paper_bow();
    let (amax, s_at) = bow.max_waterline_angle();
    println!("widest waterline angle {amax:.2}° at {s_at:.2} m aft of the stem");
    for s in [0.0, 2.0, 4.0, 6.93, 8.0, 10.0, 12.0, 14.0, 16.0] {
        let a = bow.waterline_slope(s).atan();
        let flare = if a > 0.0 {
            (20f64.to_radians().tan() / a.sin()).atan().to_degrees()
        } else {
            90.0
        };
        println!(
            "  s = {s:5.2} m: W = {:6.3} m, waterline angle {:5.2}°, local flare {flare:5.2}°",
            bow.waterline_half_breadth(s),
            a.to_degrees()
        );
    }
    let mut prev = 0.0;
    for k in 1..=1600 {
        let s = k as f64 * 0.01;
        let w = bow.waterline_half_breadth(s);
        assert!(w > prev, "W must increase: W({s}) = {w}");
        assert!(bow.waterline_slope(s).atan().to_degrees() <= amax + 1e-9);
        prev = w;
    }
    // The mean slope B/(2L) exceeds tan α, so the waterline must widen past α.
    assert!(amax > (10.2f64 / 16.0).atan().to_degrees());
}

// ---------------------------------------------------------------- cone specifics

#[test]
fn cone_angle_and_breaking_direction() {
    let up = upward_cone();
    assert_eq!(up.breaking(), ConeBreaking::Upward);
    assert!((up.angle_from_horizontal_deg() - 45.0).abs() < 1e-12);
    let n = up.outward_normal(DVec3::new(3.0, 0.0, -1.0));
    assert!((n - DVec3::new(1.0, 0.0, 1.0).normalize()).length() < 1e-12);
    let down = downward_cone();
    assert_eq!(down.breaking(), ConeBreaking::Downward);
    assert!((down.angle_from_horizontal_deg() - 45.0).abs() < 1e-12);
    let n = down.outward_normal(DVec3::new(0.0, 2.0, -0.5));
    assert!((n - DVec3::new(0.0, 1.0, -1.0).normalize()).length() < 1e-12);
}

// ---------------------------------------------------------------- rigid body

#[test]
fn rigid_body_moves_its_points() {
    let body = RigidBody::new(
        Shape::Sphere(sphere()),
        DVec3::new(-5.0, 0.0, 0.0),
        DVec3::new(1.5, 0.0, 0.0),
    );
    let local = body.shape.surface_points(0.5);
    let world = body.surface_points_at(0.5, 2.0);
    let mut placed = vec![DVec3::ZERO; local.len()];
    body.place_points(&local, 2.0, &mut placed);
    assert_eq!(world, placed);
    assert_eq!(world[0], local[0] + DVec3::new(-2.0, 0.0, 0.0));
    assert!(body.signed_distance_at(DVec3::new(-2.0, 0.0, 0.0), 2.0) < -1.99);
    let (lo, hi) = body.bounding_box_at(2.0);
    assert_eq!(
        (lo, hi),
        (DVec3::new(-4.0, -2.0, -2.0), DVec3::new(0.0, 2.0, 2.0))
    );
}

/// A bow 1 m behind the ice edge: its raked stem overhangs, so above the ice's top
/// (z = 0.05 m) it comes to sin β − 0.05·cos β = 0.295 m of the sheet's front top edge.
#[test]
fn bow_starts_clear_of_the_ice_box() {
    let knots3 = 3.0 * 1852.0 / 3600.0;
    let body = RigidBody::new(
        Shape::ShipBow(paper_bow()),
        DVec3::new(-1.0, 0.0, 0.0),
        DVec3::new(knots3, 0.0, 0.0),
    );
    let (ice_lo, ice_hi) = (DVec3::new(0.0, -15.0, -0.45), DVec3::new(25.0, 15.0, 0.05));
    let beta = 20f64.to_radians();
    let gap = beta.sin() - 0.05 * beta.cos();
    assert!(body.starts_clear_of(ice_lo, ice_hi, gap - 1e-4));
    assert!(!body.starts_clear_of(ice_lo, ice_hi, gap + 1e-4));
    // After 1 s at 3 kn the stem has moved 1.54 m and is in the ice.
    assert!(!body.clear_of_box_at(ice_lo, ice_hi, 0.0, 1.0));
    // A far box, and a box swallowed by the body.
    assert!(body.starts_clear_of(DVec3::splat(100.0), DVec3::splat(101.0), 1.0));
    assert!(!body.starts_clear_of(
        DVec3::new(-9.0, -0.1, -1.0),
        DVec3::new(-8.0, 0.1, 0.0),
        0.0
    ));
}

#[test]
fn cylinder_indenter_starts_clear_above_the_plate() {
    // Plate top at z = 0.05; cylinder bottom 0.5 m above it.
    let cyl = cylinder(); // bottom face 3 m below the body origin
    let body = RigidBody::new(
        Shape::VerticalCylinder(cyl),
        DVec3::new(12.5, 15.0, 0.05 + 0.5 + 3.0),
        DVec3::new(0.0, 0.0, -0.1),
    );
    let (lo, hi) = (DVec3::new(0.0, 0.0, -0.45), DVec3::new(25.0, 30.0, 0.05));
    assert!(body.starts_clear_of(lo, hi, 0.499));
    assert!(!body.starts_clear_of(lo, hi, 0.501));
}

// ---------------------------------------------------------------- configs

#[test]
fn configs_parse_from_toml_with_unit_keys() {
    let text = r#"
        position_m = [-1.0, 0.0, 0.0]
        velocity_m_per_s = [1.543, 0.0, 0.0]
        [shape]
        kind = "ship_bow"
        length_m = 16.0
        breadth_m = 20.4
        depth_m = 7.0
        draught_m = 5.0
        stem_angle_deg = 20.0
        waterline_angle_deg = 20.0
    "#;
    let cfg: RigidBodyConfig = toml::from_str(text).unwrap();
    assert_eq!(cfg.shape, ShapeConfig::ShipBow(ShipBowConfig::paper()));
    let body = cfg.build().unwrap();
    assert_eq!(body.position, DVec3::new(-1.0, 0.0, 0.0));

    for (text, shape) in [
        ("kind = \"vertical_cylinder\"\nradius_m = 1.5\nheight_m = 4.0\nwaterline_z_m = 3.0", Shape::VerticalCylinder(cylinder())),
        ("kind = \"cone\"\nbase_radius_m = 4.0\ntop_radius_m = 1.0\nheight_m = 3.0\nwaterline_z_m = 2.0", Shape::Cone(upward_cone())),
        ("kind = \"sphere\"\nradius_m = 2.0", Shape::Sphere(sphere())),
    ] {
        let cfg: ShapeConfig = toml::from_str(text).unwrap();
        assert_eq!(cfg.build().unwrap(), shape);
    }
    // An unknown key (a missing unit suffix) is refused, inside the tagged shape too.
    let err = toml::from_str::<ShapeConfig>("kind = \"sphere\"\nradius = 2.0").unwrap_err();
    assert!(err.to_string().contains("radius"), "{err}");
    let err =
        toml::from_str::<ShapeConfig>("kind = \"sphere\"\nradius_m = 2.0\ncolour = 1").unwrap_err();
    assert!(err.to_string().contains("colour"), "{err}");
    let err =
        toml::from_str::<RigidBodyConfig>(&text.replace("position_m", "position")).unwrap_err();
    assert!(err.to_string().contains("position"), "{err}");
}

#[test]
fn validation_names_key_value_and_range() {
    let mut c = ShipBowConfig::paper();
    c.draught_m = 7.5; // the ship's draught does not fit the 7.0 m model
    let e: BodyConfigError = c.validate().unwrap_err();
    assert_eq!(
        (e.shape, e.key, e.value.clone()),
        ("ship_bow", "draught_m", "7.5".to_string())
    );
    let msg = e.to_string();
    println!("{msg}");
    assert!(
        msg.contains("draught_m = 7.5") && msg.contains("5.824"),
        "{msg}"
    );

    let mut c = ShipBowConfig::paper();
    c.waterline_angle_deg = 60.0;
    let e = c.validate().unwrap_err();
    assert_eq!(e.key, "waterline_angle_deg");
    assert!(e.allowed.contains("51.89"), "{}", e.allowed);

    let mut c = ShipBowConfig::paper();
    c.stem_angle_deg = f64::NAN;
    assert_eq!(c.validate().unwrap_err().key, "stem_angle_deg");
    let mut c = ShipBowConfig::paper();
    c.length_m = -1.0;
    assert_eq!(c.validate().unwrap_err().key, "length_m");

    let e = ConeConfig {
        base_radius_m: 2.0,
        top_radius_m: 1.0,
        height_m: 2.0,
        waterline_z_m: 2.5,
    }
    .validate()
    .unwrap_err();
    assert_eq!(
        (e.shape, e.key, e.value.clone()),
        ("cone", "waterline_z_m", "2.5".to_string())
    );
    assert!(e.to_string().contains("height_m = 2"), "{e}");
    let e = SphereConfig { radius_m: 0.0 }.validate().unwrap_err();
    assert_eq!(
        e.to_string(),
        "sphere.radius_m = 0 is out of range; allowed: 0 < radius_m < ∞"
    );
    let e = VerticalCylinderConfig {
        radius_m: 1.0,
        height_m: 0.0,
        waterline_z_m: None,
    }
    .validate()
    .unwrap_err();
    assert_eq!(e.key, "height_m");
}

/// Why the default spacing is dx/2: the summed Eq. 10 repulsion, Σ (1 − r/dx) over the
/// structure particles within dx, felt by an ice particle held at a stand-off along the hull
/// near the shoulder (s ≈ 7 m, z ≈ −1 m), for dx = 0.125 m.
#[test]
fn contact_ripple_along_the_shell() {
    let bow = paper_bow();
    let dx = 0.125;
    let centre = DVec3::new(-1.0 / 20f64.to_radians().tan() - 7.0, 0.0, -1.0);
    // Probes on the hull every 2 cm over a 1 m × 1 m window (x, z), found on the surface.
    let probes_on_surface: Vec<DVec3> = (0..2500)
        .map(|k| {
            let x = centre.x - 0.5 + 0.02 * (k % 50) as f64;
            let z = centre.z - 0.5 + 0.02 * (k / 50) as f64;
            let y = bisect(|y| bow.signed_distance(DVec3::new(x, y, z)), 0.0, 10.2);
            DVec3::new(x, y, z)
        })
        .collect();
    let mut stats = Vec::new();
    for (label, h) in [("dx", dx), ("dx/2", dx / 2.0), ("dx/3", dx / 3.0)] {
        let pts = bow.surface_points(h);
        let grid_pts: Vec<DVec3> = pts
            .into_iter()
            .filter(|p| p.y > 0.0 && (p.x - centre.x).abs() < 1.0 && (p.z - centre.z).abs() < 1.0)
            .collect();
        for standoff in [0.25 * dx, 0.5 * dx] {
            let field: Vec<f64> = probes_on_surface
                .iter()
                .map(|&q| {
                    let probe = q + bow.outward_normal(q) * standoff;
                    grid_pts
                        .iter()
                        .map(|p| (1.0 - (*p - probe).length() / dx).max(0.0))
                        .sum::<f64>()
                })
                .collect();
            let (lo, hi) = field
                .iter()
                .fold((f64::MAX, f64::MIN), |a, &f| (a.0.min(f), a.1.max(f)));
            let mean = field.iter().sum::<f64>() / field.len() as f64;
            let ripple = (hi - lo) / mean;
            println!(
                "spacing {label}: stand-off {:.2}dx: summed repulsion mean {mean:.2}, ripple \
                 (max−min)/mean = {:.1} %",
                standoff / dx,
                100.0 * ripple
            );
            stats.push((h, standoff, mean, ripple));
        }
    }
    // One particle per h² of hull: the summed repulsion grows as 1/h² (the contact model has to
    // weight structure particles by their area), and the ripple falls with h.
    let at = |h: f64, off: f64| *stats.iter().find(|s| s.0 == h && s.1 == off).unwrap();
    for off in [0.25 * dx, 0.5 * dx] {
        let (full, half) = (at(dx, off), at(dx / 2.0, off));
        assert!(
            (half.2 / full.2 / 4.0 - 1.0).abs() < 0.05,
            "{} vs {}",
            half.2,
            full.2
        );
        assert!(
            half.3 < 0.12 && half.3 < full.3 / 3.0,
            "{} vs {}",
            half.3,
            full.3
        );
    }
}
/// Cost figures: `cargo test -p icepd --test bodies timing -- --ignored --nocapture`.
#[test]
#[ignore]
fn timing_report() {
    let bow = paper_bow();
    let mut rng = Rng(7);
    let pts: Vec<DVec3> = (0..100_000)
        .map(|_| rng.in_box(DVec3::new(-17.0, -11.0, -6.0), DVec3::new(6.0, 11.0, 3.0)))
        .collect();
    let t0 = std::time::Instant::now();
    let s: f64 = pts.iter().map(|&p| bow.signed_distance(p)).sum();
    let el = t0.elapsed();
    println!(
        "bow sdf: {:.2} us/call ({s})",
        el.as_secs_f64() / pts.len() as f64 * 1e6
    );
    let t0 = std::time::Instant::now();
    let n = bow.surface_points(0.0625).len();
    println!(
        "surface_points(0.0625): {n} in {:.3} s",
        t0.elapsed().as_secs_f64()
    );
    let body = RigidBody::new(Shape::ShipBow(bow), DVec3::new(-1.0, 0.0, 0.0), DVec3::ZERO);
    let t0 = std::time::Instant::now();
    let c = body.starts_clear_of(
        DVec3::new(0.0, -15.0, -0.45),
        DVec3::new(25.0, 15.0, 0.05),
        0.2,
    );
    println!(
        "starts_clear_of: {c} in {:.3} s",
        t0.elapsed().as_secs_f64()
    );
}
