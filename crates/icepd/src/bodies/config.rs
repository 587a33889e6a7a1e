//! Input structs for the shapes (serde, unit-suffixed keys, unknown keys refused) and their
//! validation. A validated config is turned into a [`Shape`] with [`ShapeConfig::build`] or the
//! shape's own `new`.

use super::mesh::{read_stl, MeshBody, TriMesh};
use super::{Cone, Shape, ShipBow, Sphere, VerticalCylinder};
use glam::DVec3;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// A rejected body parameter: which shape and key, the value given and the allowed range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{shape}.{key} = {value} is out of range; allowed: {allowed}")]
pub struct BodyConfigError {
    /// Shape kind as written in the input (`ship_bow`, `cone`, …) or `body`.
    pub shape: &'static str,
    /// The offending key, exactly as spelled in the input.
    pub key: &'static str,
    /// The value given, as written (a number, or a mesh's file name in quotes).
    pub value: String,
    /// The allowed range, with any bound that depends on other keys evaluated.
    pub allowed: String,
}

fn err(
    shape: &'static str,
    key: &'static str,
    value: impl std::fmt::Display,
    allowed: String,
) -> BodyConfigError {
    BodyConfigError {
        shape,
        key,
        value: value.to_string(),
        allowed,
    }
}

fn positive(shape: &'static str, key: &'static str, v: f64) -> Result<(), BodyConfigError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(err(shape, key, v, format!("0 < {key} < ∞")))
    }
}

/// Open interval check `lo < v < hi` (NaN fails).
fn within(
    shape: &'static str,
    key: &'static str,
    v: f64,
    lo: f64,
    hi: f64,
    allowed: impl FnOnce() -> String,
) -> Result<(), BodyConfigError> {
    if v > lo && v < hi {
        Ok(())
    } else {
        Err(err(shape, key, v, allowed()))
    }
}

/// Parametric icebreaker bow; see [`ShipBow`] and `docs/bodies.md` for the surface it defines.
///
/// Body frame: origin at the stem on the waterline, x forward, z up, symmetric in y; the hull
/// runs aft to x = −`length_m`, from the keel plane z = −`draught_m` up to the deck plane
/// z = `depth_m` − `draught_m` (the freeboard).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShipBowConfig {
    /// Waterline length of the bow model, stem to the aft cut (m).
    pub length_m: f64,
    /// Full breadth B reached at the aft cut (m).
    pub breadth_m: f64,
    /// Model height from keel plane to deck plane (m).
    pub depth_m: f64,
    /// Keel plane below the waterline (m); freeboard = depth − draught.
    pub draught_m: f64,
    /// β: inclination of the stem line to the horizontal waterplane (deg).
    pub stem_angle_deg: f64,
    /// α: angle of the waterline to the centreline at the stem (deg).
    pub waterline_angle_deg: f64,
}

impl ShipBowConfig {
    /// The paper's bow model (Section 5.1): 16 m × 20.4 m × 7.0 m, β = α = 20° (Table 4).
    /// The split of the 7.0 m into 5.0 m below and 2.0 m above the waterline is this crate's
    /// choice (the paper gives none; see `docs/bodies.md`).
    pub fn paper() -> Self {
        Self {
            length_m: 16.0,
            breadth_m: 20.4,
            depth_m: 7.0,
            draught_m: 5.0,
            stem_angle_deg: 20.0,
            waterline_angle_deg: 20.0,
        }
    }

    /// Checks every key; the first failure is returned.
    pub fn validate(&self) -> Result<(), BodyConfigError> {
        const S: &str = "ship_bow";
        positive(S, "length_m", self.length_m)?;
        positive(S, "breadth_m", self.breadth_m)?;
        positive(S, "depth_m", self.depth_m)?;
        within(S, "stem_angle_deg", self.stem_angle_deg, 0.0, 90.0, || {
            "0 < stem_angle_deg < 90".into()
        })?;
        let alpha_max = (self.breadth_m / self.length_m).atan().to_degrees();
        within(
            S,
            "waterline_angle_deg",
            self.waterline_angle_deg,
            0.0,
            alpha_max,
            || {
                format!(
                    "0 < waterline_angle_deg < atan(breadth_m / length_m) = {alpha_max:.3} \
                     (beyond it the cubic waterline overshoots the half-breadth)"
                )
            },
        )?;
        let forefoot = self.length_m * self.stem_angle_deg.to_radians().tan();
        let t_max = self.depth_m.min(forefoot);
        within(S, "draught_m", self.draught_m, 0.0, t_max, || {
            format!(
                "0 < draught_m < min(depth_m, length_m·tan(stem_angle_deg)) = {t_max:.3} \
                 (positive freeboard; the stem meets the keel inside the model)"
            )
        })?;
        Ok(())
    }
}

/// Vertical circular cylinder, axis on the body z axis, closed at both ends.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VerticalCylinderConfig {
    pub radius_m: f64,
    pub height_m: f64,
    /// Height of the body origin (the nominal waterline) above the cylinder's bottom face (m);
    /// default `height_m / 2`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub waterline_z_m: Option<f64>,
}

impl VerticalCylinderConfig {
    pub fn validate(&self) -> Result<(), BodyConfigError> {
        const S: &str = "vertical_cylinder";
        positive(S, "radius_m", self.radius_m)?;
        positive(S, "height_m", self.height_m)?;
        if let Some(w) = self.waterline_z_m {
            waterline_in_height(S, w, self.height_m)?;
        }
        Ok(())
    }
}

fn waterline_in_height(shape: &'static str, w: f64, h: f64) -> Result<(), BodyConfigError> {
    if (0.0..=h).contains(&w) {
        Ok(())
    } else {
        Err(err(
            shape,
            "waterline_z_m",
            w,
            format!("0 ≤ waterline_z_m ≤ height_m = {h}"),
        ))
    }
}

/// Ice-breaking cone (a frustum on the body z axis, closed at both ends).
///
/// `base_radius_m` is the radius at the bottom face, `top_radius_m` at the top face. A cone
/// narrowing upwards (base > top) is upward-breaking: the ice rides up and fails in bending
/// upwards; one widening upwards (top > base) is downward-breaking.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConeConfig {
    pub base_radius_m: f64,
    pub top_radius_m: f64,
    pub height_m: f64,
    /// Height of the body origin (the nominal waterline) above the bottom face (m).
    pub waterline_z_m: f64,
}

impl ConeConfig {
    pub fn validate(&self) -> Result<(), BodyConfigError> {
        const S: &str = "cone";
        let nonneg = |key: &'static str, v: f64| {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(err(S, key, v, format!("0 ≤ {key} < ∞")))
            }
        };
        nonneg("base_radius_m", self.base_radius_m)?;
        nonneg("top_radius_m", self.top_radius_m)?;
        if self.base_radius_m == 0.0 && self.top_radius_m == 0.0 {
            return Err(err(
                S,
                "base_radius_m",
                0.0,
                "> 0 when top_radius_m = 0 (one of the two radii must be positive)".into(),
            ));
        }
        positive(S, "height_m", self.height_m)?;
        waterline_in_height(S, self.waterline_z_m, self.height_m)
    }
}

/// Sphere centred on the body origin.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SphereConfig {
    pub radius_m: f64,
}

impl SphereConfig {
    pub fn validate(&self) -> Result<(), BodyConfigError> {
        positive("sphere", "radius_m", self.radius_m)
    }
}

/// A closed triangle mesh read from an STL file (binary or ASCII): a hull from its lines, a
/// platform leg. Its coordinates, times `scale` plus `offset_m`, are the body frame (x forward,
/// z up, the origin on the nominal waterline), as for the other shapes; see [`TriMesh`] for
/// what the mesh must be (closed, consistently oriented).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeshConfig {
    /// The STL file. A relative path is taken from the scenario file's folder
    /// (`scenario::with_paths_from`; the resolved scenario records it absolute).
    pub file: PathBuf,
    /// Multiplies the file's coordinates into metres (0.001 for a file in millimetres).
    #[serde(default = "unit_scale")]
    pub scale: f64,
    /// Added to the scaled coordinates (m): moves the body origin onto the waterline.
    #[serde(default)]
    pub offset_m: [f64; 3],
    /// Length from the foremost point aft over which the structure's waterline reaches its full
    /// breadth (m), for the engaged window; default: the mesh's length along x.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub waterline_entrance_m: Option<f64>,
}

fn unit_scale() -> f64 {
    1.0
}

impl MeshConfig {
    /// Checks the numbers (the file is read by [`MeshConfig::build`]).
    pub fn validate(&self) -> Result<(), BodyConfigError> {
        const S: &str = "mesh";
        positive(S, "scale", self.scale)?;
        if let Some(&bad) = self.offset_m.iter().find(|c| !c.is_finite()) {
            return Err(err(S, "offset_m", bad, "finite components (m)".into()));
        }
        if let Some(w) = self.waterline_entrance_m {
            positive(S, "waterline_entrance_m", w)?;
        }
        Ok(())
    }

    /// Reads, checks and places the mesh; a file that cannot be read or is not a closed mesh
    /// is an error naming `file`, its path and what is wrong.
    pub fn build(&self) -> Result<MeshBody, BodyConfigError> {
        self.validate()?;
        let shown = format!("\"{}\"", self.file.display());
        let fail = |e: super::mesh::MeshError| {
            err(
                "mesh",
                "file",
                &shown,
                format!("a closed STL mesh; this one: {e}"),
            )
        };
        let bytes = std::fs::read(&self.file)
            .map_err(|e| fail(super::mesh::MeshError::Read(e.to_string())))?;
        // Loading a scenario builds its mesh to validate it, to estimate the run and to run
        // it: the last one built is kept, keyed by the file's bytes and this config, so that a
        // mesh of 10⁶ triangles is welded and its tree built once.
        static LAST: std::sync::Mutex<Option<(Vec<u8>, MeshConfig, MeshBody)>> =
            std::sync::Mutex::new(None);
        let mut last = LAST.lock().unwrap_or_else(|e| e.into_inner());
        if let Some((b, c, body)) = last.as_ref() {
            if *b == bytes && c == self {
                return Ok(body.clone());
            }
        }
        let corners: Vec<[DVec3; 3]> = read_stl(&bytes)
            .map_err(fail)?
            .into_iter()
            .map(|t| t.map(|v| v * self.scale + DVec3::from_array(self.offset_m)))
            .collect();
        let mesh = TriMesh::new(&corners).map_err(fail)?;
        let body = MeshBody::new(mesh, self.waterline_entrance_m);
        *last = Some((bytes, self.clone(), body.clone()));
        Ok(body)
    }
}

/// Any shape, tagged by `kind` in the input, e.g. `kind = "ship_bow"`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum ShapeConfig {
    ShipBow(ShipBowConfig),
    VerticalCylinder(VerticalCylinderConfig),
    Cone(ConeConfig),
    Sphere(SphereConfig),
    Mesh(MeshConfig),
}

impl ShapeConfig {
    /// Checks every key; a mesh is read and checked too (closed, oriented).
    pub fn validate(&self) -> Result<(), BodyConfigError> {
        match self {
            Self::ShipBow(c) => c.validate(),
            Self::VerticalCylinder(c) => c.validate(),
            Self::Cone(c) => c.validate(),
            Self::Sphere(c) => c.validate(),
            Self::Mesh(c) => c.build().map(|_| ()),
        }
    }

    /// Validates and builds the shape.
    pub fn build(&self) -> Result<Shape, BodyConfigError> {
        Ok(match self {
            Self::ShipBow(c) => Shape::ShipBow(ShipBow::new(c)?),
            Self::VerticalCylinder(c) => Shape::VerticalCylinder(VerticalCylinder::new(c)?),
            Self::Cone(c) => Shape::Cone(Cone::new(c)?),
            Self::Sphere(c) => Shape::Sphere(Sphere::new(c)?),
            Self::Mesh(c) => Shape::Mesh(c.build()?),
        })
    }
}

/// A rigid structure with prescribed constant velocity: `[body] position_m = [..]`,
/// `velocity_m_per_s = [..]`, and a `[body.shape]` table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RigidBodyConfig {
    pub shape: ShapeConfig,
    /// World position of the body origin at t = 0 (m).
    pub position_m: [f64; 3],
    /// Constant velocity (m/s); a ship sailing ahead has +x.
    pub velocity_m_per_s: [f64; 3],
}

impl RigidBodyConfig {
    pub fn validate(&self) -> Result<(), BodyConfigError> {
        self.shape.validate()?;
        let vectors = [
            ("position_m", self.position_m),
            ("velocity_m_per_s", self.velocity_m_per_s),
        ];
        for (key, v) in vectors {
            if let Some(&bad) = v.iter().find(|c| !c.is_finite()) {
                return Err(err("body", key, bad, "finite components".into()));
            }
        }
        Ok(())
    }

    /// Validates and builds the body.
    pub fn build(&self) -> Result<super::RigidBody, BodyConfigError> {
        self.validate()?;
        Ok(super::RigidBody::new(
            self.shape.build()?,
            DVec3::from_array(self.position_m),
            DVec3::from_array(self.velocity_m_per_s),
        ))
    }
}
