//! Shapes of revolution about the body z axis: vertical cylinder, cone (frustum), sphere.

use super::config::{BodyConfigError, ConeConfig, SphereConfig, VerticalCylinderConfig};
use super::sampling::{even_steps, Thinner, MIN_SPACING_FRACTION};
use super::Geometry;
use glam::{DVec2, DVec3};
use std::f64::consts::PI;

/// Closed frustum: radius `r0` at z = `z0` (bottom face), `r1` at z = `z1` (top face).
/// Distances are exact: the meridian half-plane problem is a 2-D polygon distance.
#[derive(Debug, Clone, PartialEq)]
struct Frustum {
    r0: f64,
    r1: f64,
    z0: f64,
    z1: f64,
}

impl Frustum {
    /// The closed frustum as outward triangles: `n_theta` corners a ring on the circles (an
    /// inscribed polygon), rings at most `spacing` apart along the slant, fans on the discs.
    fn triangles(&self, spacing: f64) -> Vec<[DVec3; 3]> {
        let r_max = self.r0.max(self.r1);
        let n_theta = ((2.0 * std::f64::consts::PI * r_max / spacing).ceil() as usize).max(12);
        let slant = (self.r1 - self.r0).hypot(self.z1 - self.z0);
        let n_z = ((slant / spacing).ceil() as usize).max(1);
        let at = |k: usize, j: usize| {
            let f = k as f64 / n_z as f64;
            let (r, z) = (
                self.r0 + (self.r1 - self.r0) * f,
                self.z0 + (self.z1 - self.z0) * f,
            );
            let a = 2.0 * std::f64::consts::PI * (j % n_theta) as f64 / n_theta as f64;
            DVec3::new(r * a.cos(), r * a.sin(), z)
        };
        let mut out = Vec::with_capacity(2 * n_theta * (n_z + 1));
        for j in 0..n_theta {
            for k in 0..n_z {
                let (a, b, c, d) = (at(k, j), at(k, j + 1), at(k + 1, j + 1), at(k + 1, j));
                out.push([a, b, c]);
                out.push([a, c, d]);
            }
            out.push([DVec3::new(0.0, 0.0, self.z0), at(0, j + 1), at(0, j)]);
            out.push([DVec3::new(0.0, 0.0, self.z1), at(n_z, j), at(n_z, j + 1)]);
        }
        out
    }

    /// Meridian profile of the boundary (the axis is not part of it): bottom, slant, top.
    fn profile(&self) -> [(DVec2, DVec2, DVec2); 3] {
        let (a, b) = (DVec2::new(0.0, self.z0), DVec2::new(self.r0, self.z0));
        let (c, d) = (DVec2::new(self.r1, self.z1), DVec2::new(0.0, self.z1));
        let slant = DVec2::new(self.z1 - self.z0, self.r0 - self.r1).normalize();
        [(a, b, DVec2::NEG_Y), (b, c, slant), (c, d, DVec2::Y)]
    }

    fn radius_at(&self, z: f64) -> f64 {
        self.r0 + (self.r1 - self.r0) * (z - self.z0) / (self.z1 - self.z0)
    }

    fn contains(&self, rz: DVec2) -> bool {
        rz.y >= self.z0 && rz.y <= self.z1 && rz.x <= self.radius_at(rz.y)
    }

    /// (distance, closest profile point, profile normal there) for a meridian point (r ≥ 0, z).
    fn closest(&self, rz: DVec2) -> (f64, DVec2, DVec2) {
        let mut best = (f64::INFINITY, rz, DVec2::Y);
        for (a, b, n) in self.profile() {
            let ab = b - a;
            let l2 = ab.length_squared();
            let q = if l2 == 0.0 {
                a
            } else {
                a + ab * ((rz - a).dot(ab) / l2).clamp(0.0, 1.0)
            };
            let d = (rz - q).length();
            if d < best.0 {
                best = (d, q, n);
            }
        }
        best
    }

    fn signed_distance(&self, p: DVec3) -> f64 {
        let rz = DVec2::new(p.truncate().length(), p.z);
        let (d, _, _) = self.closest(rz);
        if self.contains(rz) {
            -d
        } else {
            d
        }
    }

    fn outward_normal(&self, p: DVec3) -> DVec3 {
        let r = p.truncate().length();
        let e = if r > 0.0 { p.truncate() / r } else { DVec2::X };
        let rz = DVec2::new(r, p.z);
        let (d, q, n) = self.closest(rz);
        let scale = 1.0 + self.r0.max(self.r1) + (self.z1 - self.z0);
        let n2 = if d > 1e-9 * scale {
            let sign = if self.contains(rz) { -1.0 } else { 1.0 };
            (rz - q) * (sign / d)
        } else {
            n
        };
        DVec3::new(n2.x * e.x, n2.x * e.y, n2.y)
    }

    /// Rings: the discs' inner rings, then the slant's rings from bottom to top (its end rings
    /// are the rims). Each ring starts at azimuth 0, odd rings shifted by half a step.
    fn surface_points(&self, spacing: f64) -> Vec<DVec3> {
        assert!(
            spacing.is_finite() && spacing > 0.0,
            "surface spacing must be positive, got {spacing}"
        );
        let h = spacing;
        let mut th = Thinner::new(MIN_SPACING_FRACTION * h, false);
        let ring = |th: &mut Thinner, r: f64, z: f64, odd: bool| {
            let n = ((2.0 * PI * r / h).round() as usize).max(1);
            let shift = if odd { 0.5 } else { 0.0 };
            for k in 0..n {
                let phi = 2.0 * PI * (k as f64 + shift) / n as f64;
                th.offer(DVec3::new(r * phi.cos(), r * phi.sin(), z));
            }
        };
        let slant_len = (self.r1 - self.r0).hypot(self.z1 - self.z0);
        for (j, f) in even_steps(0.0, 1.0, h / slant_len).enumerate() {
            ring(
                &mut th,
                self.r0 + (self.r1 - self.r0) * f,
                self.z0 + (self.z1 - self.z0) * f,
                j % 2 == 1,
            );
        }
        for (r_rim, z) in [(self.r0, self.z0), (self.r1, self.z1)] {
            if r_rim > 0.0 {
                let rings: Vec<f64> = even_steps(0.0, r_rim, h).collect();
                for (k, &r) in rings[..rings.len() - 1].iter().enumerate() {
                    ring(&mut th, r, z, k % 2 == 1);
                }
            }
        }
        th.finish()
    }

    fn bounding_box(&self) -> (DVec3, DVec3) {
        let r = self.r0.max(self.r1);
        (DVec3::new(-r, -r, self.z0), DVec3::new(r, r, self.z1))
    }
}

/// Vertical circular cylinder on the body z axis, closed at both ends; the body origin is on the
/// axis at `waterline_z_m` above the bottom face.
#[derive(Debug, Clone, PartialEq)]
pub struct VerticalCylinder {
    cfg: VerticalCylinderConfig,
    frustum: Frustum,
}

impl VerticalCylinder {
    pub fn new(cfg: &VerticalCylinderConfig) -> Result<Self, BodyConfigError> {
        cfg.validate()?;
        let z0 = -cfg.waterline_z_m.unwrap_or(0.5 * cfg.height_m);
        Ok(Self {
            cfg: cfg.clone(),
            frustum: Frustum {
                r0: cfg.radius_m,
                r1: cfg.radius_m,
                z0,
                z1: z0 + cfg.height_m,
            },
        })
    }

    pub fn config(&self) -> &VerticalCylinderConfig {
        &self.cfg
    }

    /// The cylinder as a closed triangle mesh (an inscribed polygon of corners at most
    /// `spacing` apart; zero-area triangles at a point-like end are left to the mesh to drop).
    pub fn triangles(&self, spacing: f64) -> Vec<[DVec3; 3]> {
        self.frustum.triangles(spacing)
    }
}

/// How a cone fails the ice it meets.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ConeBreaking {
    /// Narrowing upwards: the ice rides up and bends upwards.
    Upward,
    /// Widening upwards: the ice is pushed down and bends downwards.
    Downward,
    /// Equal radii: a vertical wall (crushing).
    Vertical,
}

/// Ice-breaking cone: a closed frustum on the body z axis, the body origin on the axis at
/// `waterline_z_m` above the bottom face.
#[derive(Debug, Clone, PartialEq)]
pub struct Cone {
    cfg: ConeConfig,
    frustum: Frustum,
}

impl Cone {
    pub fn new(cfg: &ConeConfig) -> Result<Self, BodyConfigError> {
        cfg.validate()?;
        let z0 = -cfg.waterline_z_m;
        Ok(Self {
            cfg: cfg.clone(),
            frustum: Frustum {
                r0: cfg.base_radius_m,
                r1: cfg.top_radius_m,
                z0,
                z1: z0 + cfg.height_m,
            },
        })
    }

    pub fn config(&self) -> &ConeConfig {
        &self.cfg
    }

    /// The cone as a closed triangle mesh, as [`VerticalCylinder::triangles`].
    pub fn triangles(&self, spacing: f64) -> Vec<[DVec3; 3]> {
        self.frustum.triangles(spacing)
    }

    /// Inclination of the slant surface to the horizontal (deg), 90° for equal radii.
    pub fn angle_from_horizontal_deg(&self) -> f64 {
        let dr = (self.cfg.base_radius_m - self.cfg.top_radius_m).abs();
        self.cfg.height_m.atan2(dr).to_degrees()
    }

    pub fn breaking(&self) -> ConeBreaking {
        use std::cmp::Ordering::*;
        match self.cfg.base_radius_m.total_cmp(&self.cfg.top_radius_m) {
            Greater => ConeBreaking::Upward,
            Less => ConeBreaking::Downward,
            Equal => ConeBreaking::Vertical,
        }
    }
}

/// Sphere centred on the body origin.
#[derive(Debug, Clone, PartialEq)]
pub struct Sphere {
    radius: f64,
}

impl Sphere {
    pub fn new(cfg: &SphereConfig) -> Result<Self, BodyConfigError> {
        cfg.validate()?;
        Ok(Self {
            radius: cfg.radius_m,
        })
    }

    /// The sphere as an icosphere whose edges are at most about `spacing` (at most 8
    /// subdivisions, 1,310,720 triangles).
    pub fn triangles(&self, spacing: f64) -> Vec<[DVec3; 3]> {
        let mut levels = 0;
        while levels < 8 && 1.05 * self.radius / f64::from(1u32 << levels) > spacing {
            levels += 1;
        }
        super::mesh::icosphere(self.radius, levels)
    }

    pub fn radius_m(&self) -> f64 {
        self.radius
    }
}

macro_rules! delegate_to_frustum {
    ($t:ty) => {
        impl Geometry for $t {
            fn signed_distance(&self, p: DVec3) -> f64 {
                self.frustum.signed_distance(p)
            }
            fn outward_normal(&self, p: DVec3) -> DVec3 {
                self.frustum.outward_normal(p)
            }
            /// Closed shell: side wall and both end discs.
            fn surface_points(&self, spacing: f64) -> Vec<DVec3> {
                self.frustum.surface_points(spacing)
            }
            fn bounding_box(&self) -> (DVec3, DVec3) {
                self.frustum.bounding_box()
            }
        }
    };
}
delegate_to_frustum!(VerticalCylinder);
delegate_to_frustum!(Cone);

impl Geometry for Sphere {
    fn signed_distance(&self, p: DVec3) -> f64 {
        p.length() - self.radius
    }

    fn outward_normal(&self, p: DVec3) -> DVec3 {
        p.try_normalize().unwrap_or(DVec3::Z)
    }

    /// Fibonacci lattice with one point per spacing² of area, the density of the other shapes'
    /// square lattices (its nearest-neighbour distance is then ≈ 0.95·spacing), from the north
    /// pole to the south pole.
    fn surface_points(&self, spacing: f64) -> Vec<DVec3> {
        assert!(
            spacing.is_finite() && spacing > 0.0,
            "surface spacing must be positive, got {spacing}"
        );
        let area = 4.0 * PI * self.radius * self.radius;
        let n = ((area / (spacing * spacing)).round() as usize).max(1);
        let golden_angle = PI * (3.0 - 5f64.sqrt());
        (0..n)
            .map(|i| {
                let z = 1.0 - (2 * i + 1) as f64 / n as f64;
                let rho = (1.0 - z * z).max(0.0).sqrt();
                let phi = golden_angle * i as f64;
                DVec3::new(rho * phi.cos(), rho * phi.sin(), z) * self.radius
            })
            .collect()
    }

    fn bounding_box(&self) -> (DVec3, DVec3) {
        (DVec3::splat(-self.radius), DVec3::splat(self.radius))
    }
}
