//! Rigid structures (ship bow, cylinder, cone, sphere, and any closed triangle mesh).
//!
//! Each shape is given twice, in its own body frame (z up, the origin on the nominal waterline):
//! as an exact signed distance function (negative inside) with outward normals, for geometric
//! checks and exact-surface contact, and as a shell of surface particles at a requested spacing,
//! for the particle–particle short-range contact of the paper's Eq. 10. A [`RigidBody`] places a
//! shape in the world and moves it with a prescribed constant velocity (translation only).
//!
//! The bow's surface, its angles and their mapping to Lindqvist's formula are derived in
//! `docs/bodies.md`.

mod axisym;
mod bow;
mod config;
pub mod mesh;
mod mount;
mod sampling;

pub use axisym::{Cone, ConeBreaking, Sphere, VerticalCylinder};
pub use bow::ShipBow;
pub use config::{
    BodyConfigError, ConeConfig, MeshConfig, RigidBodyConfig, ShapeConfig, ShipBowConfig,
    SphereConfig, VerticalCylinderConfig,
};
pub use mount::{Mount, MountAxis, MountConfig, MountConfigError};

use glam::DVec3;
use sampling::distance_to_aabb;

/// Default surface-particle spacing as a fraction of the ice particle spacing dx. Eq. 10 acts
/// within 2·r_sh = dx; at dx/2 the shells' largest hole is 0.37·dx and the summed repulsion on
/// an ice particle sliding along the hull varies by 6–10 % (35 % at spacing dx), for 4× the
/// particles of spacing dx (measured in `tests/bodies.rs`, see `docs/bodies.md`).
pub const DEFAULT_SPACING_OVER_DX: f64 = 0.5;

/// Geometry of a shape in its body frame.
pub trait Geometry {
    /// Exact Euclidean distance to the surface, negative inside.
    fn signed_distance(&self, p: DVec3) -> f64;
    /// Unit outward normal: the gradient of the signed distance (on the surface, the face's
    /// normal; off it, the direction away from the nearest surface point).
    fn outward_normal(&self, p: DVec3) -> DVec3;
    /// `(signed_distance(p), outward_normal(p))`, from one closest-point search where the
    /// shape can share it (the same numbers as the two calls).
    fn distance_and_normal(&self, p: DVec3) -> (f64, DVec3) {
        (self.signed_distance(p), self.outward_normal(p))
    }
    /// Points on the surface at roughly uniform spacing (nearest neighbour ≈ `spacing`, never
    /// below 0.5·`spacing`), in a deterministic order.
    /// Panics unless `spacing` is positive and finite.
    fn surface_points(&self, spacing: f64) -> Vec<DVec3>;
    /// Axis-aligned bounding box `(min, max)` of the solid.
    fn bounding_box(&self) -> (DVec3, DVec3);
}

/// Any of the supported shapes.
#[derive(Debug, Clone, PartialEq)]
pub enum Shape {
    ShipBow(ShipBow),
    VerticalCylinder(VerticalCylinder),
    Cone(Cone),
    Sphere(Sphere),
    Mesh(mesh::MeshBody),
}

impl Shape {
    /// Distance from the foremost point of the waterline to where the waterline reaches its
    /// full breadth (m): how far the structure travels after first touching a straight ice
    /// edge until its whole waterline breadth is in the ice. The bow model's length (its
    /// waterline reaches B at the aft cut); a cylinder's, a cone's or a sphere's radius at
    /// the waterline (the body origin's plane).
    pub fn waterline_entrance_m(&self) -> f64 {
        match self {
            Shape::ShipBow(s) => s.config().length_m,
            Shape::VerticalCylinder(s) => s.config().radius_m,
            Shape::Cone(s) => {
                let c = s.config();
                c.base_radius_m + (c.top_radius_m - c.base_radius_m) * c.waterline_z_m / c.height_m
            }
            Shape::Sphere(s) => s.radius_m(),
            Shape::Mesh(m) => m.waterline_entrance_m,
        }
    }

    /// The shape as a closed, outward triangle mesh with corners at most about `spacing`
    /// apart (a mesh as it is), for export as STL.
    pub fn triangles(&self, spacing: f64) -> Vec<[DVec3; 3]> {
        match self {
            Shape::ShipBow(s) => s.triangles(spacing),
            Shape::VerticalCylinder(s) => s.triangles(spacing),
            Shape::Cone(s) => s.triangles(spacing),
            Shape::Sphere(s) => s.triangles(spacing),
            Shape::Mesh(m) => m.mesh.triangles(),
        }
    }

    fn geometry(&self) -> &dyn Geometry {
        match self {
            Shape::ShipBow(s) => s,
            Shape::VerticalCylinder(s) => s,
            Shape::Cone(s) => s,
            Shape::Sphere(s) => s,
            Shape::Mesh(m) => &m.mesh,
        }
    }
}

impl Geometry for Shape {
    fn signed_distance(&self, p: DVec3) -> f64 {
        self.geometry().signed_distance(p)
    }
    fn outward_normal(&self, p: DVec3) -> DVec3 {
        self.geometry().outward_normal(p)
    }
    fn distance_and_normal(&self, p: DVec3) -> (f64, DVec3) {
        self.geometry().distance_and_normal(p)
    }
    fn surface_points(&self, spacing: f64) -> Vec<DVec3> {
        self.geometry().surface_points(spacing)
    }
    fn bounding_box(&self) -> (DVec3, DVec3) {
        self.geometry().bounding_box()
    }
}

/// A shape placed in the world, moving with a prescribed constant velocity (no rotation):
/// the body origin is at `position + velocity·t`.
#[derive(Debug, Clone, PartialEq)]
pub struct RigidBody {
    pub shape: Shape,
    /// World position of the body origin at t = 0 (m).
    pub position: DVec3,
    /// Constant velocity (m/s).
    pub velocity: DVec3,
}

/// Cells of the clearance search smaller than this (m) are decided by their centre alone.
const CLEARANCE_TOL_M: f64 = 1e-6;

impl RigidBody {
    pub fn new(shape: Shape, position: DVec3, velocity: DVec3) -> Self {
        Self {
            shape,
            position,
            velocity,
        }
    }

    /// World position of the body origin at time `t`.
    pub fn origin_at(&self, t: f64) -> DVec3 {
        self.position + self.velocity * t
    }

    /// Signed distance of the world point `p` to the body at time `t`.
    pub fn signed_distance_at(&self, p: DVec3, t: f64) -> f64 {
        self.shape.signed_distance(p - self.origin_at(t))
    }

    /// Outward normal at the world point `p` at time `t` (a translation leaves it unchanged).
    pub fn outward_normal_at(&self, p: DVec3, t: f64) -> DVec3 {
        self.shape.outward_normal(p - self.origin_at(t))
    }

    /// World bounding box at time `t`.
    pub fn bounding_box_at(&self, t: f64) -> (DVec3, DVec3) {
        let (lo, hi) = self.shape.bounding_box();
        let o = self.origin_at(t);
        (lo + o, hi + o)
    }

    /// World surface points at time `t` (generates them; in a time loop generate the body-frame
    /// points once and use [`RigidBody::place_points`]).
    pub fn surface_points_at(&self, spacing: f64, t: f64) -> Vec<DVec3> {
        let mut out = self.shape.surface_points(spacing);
        let o = self.origin_at(t);
        out.iter_mut().for_each(|p| *p += o);
        out
    }

    /// Writes the world positions at time `t` of body-frame points into `out` (same order).
    pub fn place_points(&self, body_points: &[DVec3], t: f64, out: &mut [DVec3]) {
        assert_eq!(
            body_points.len(),
            out.len(),
            "place_points: length mismatch"
        );
        let o = self.origin_at(t);
        for (w, b) in out.iter_mut().zip(body_points) {
            *w = *b + o;
        }
    }

    /// True if at t = 0 every point of the world box `[box_min, box_max]` (e.g. the ice sheet's
    /// particle box) is farther than `margin` from the solid body, i.e. the box does not
    /// intersect the body grown by `margin`. Exact up to 1 µm: a branch-and-bound over the box
    /// using the 1-Lipschitz signed distance.
    pub fn starts_clear_of(&self, box_min: DVec3, box_max: DVec3, margin: f64) -> bool {
        self.clear_of_box_at(box_min, box_max, margin, 0.0)
    }

    /// [`RigidBody::starts_clear_of`] at time `t`.
    pub fn clear_of_box_at(&self, box_min: DVec3, box_max: DVec3, margin: f64, t: f64) -> bool {
        let o = self.origin_at(t);
        let (lo, hi) = (box_min.min(box_max) - o, box_min.max(box_max) - o);
        let (bb_lo, bb_hi) = self.shape.bounding_box();
        let mut stack = vec![(lo, hi)];
        while let Some((lo, hi)) = stack.pop() {
            let c = 0.5 * (lo + hi);
            let r = 0.5 * (hi - lo).length();
            // The body's bounding box is a cheap lower bound on the distance to the body.
            if distance_to_aabb(c, bb_lo, bb_hi) - r > margin {
                continue;
            }
            let d = self.shape.signed_distance(c);
            if d <= margin {
                return false;
            }
            if d - r > margin || r < CLEARANCE_TOL_M {
                continue;
            }
            // Halve the longest side.
            let ext = hi - lo;
            let axis = if ext.x >= ext.y && ext.x >= ext.z {
                0
            } else if ext.y >= ext.z {
                1
            } else {
                2
            };
            let (mut hi_a, mut lo_b) = (hi, lo);
            hi_a[axis] = c[axis];
            lo_b[axis] = c[axis];
            stack.push((lo, hi_a));
            stack.push((lo_b, hi));
        }
        true
    }
}
