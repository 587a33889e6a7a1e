//! Scenario input (TOML): a floating level-ice sheet, a rigid structure with prescribed motion,
//! water, contact and run control. SI units; keys in other units say so (`speed_kn`,
//! `stem_angle_deg`). Unknown keys are rejected.

use crate::bodies::{Geometry, ShapeConfig};
use crate::bonds::SurfaceCorrection;
use crate::contact::ContactParams;
use crate::empirical::KNOT_MS;
use crate::forces::Water;
use crate::lattice::PartialVolume;
use serde::{Deserialize, Serialize};

/// An input error: where (line and/or key), what value, and what is allowed.
///
/// A TOML syntax or type error has the line (and column) and no value; a validation error has
/// the dotted key, the value given and the allowed range, plus the line of the key when
/// [`Scenario::from_toml`] could find it in the text.
#[derive(Debug, Clone, PartialEq)]
pub struct ScenarioError {
    /// Dotted key (`ice.thickness_m`), or empty for a syntax error.
    pub key: String,
    /// The value given (empty for a syntax error).
    pub value: String,
    /// What is allowed, or the parser's message.
    pub allowed: String,
    /// 1-based line in the scenario text, where known.
    pub line: Option<usize>,
    /// 1-based column, for syntax errors.
    pub column: Option<usize>,
}

impl std::fmt::Display for ScenarioError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match (self.line, self.column) {
            (Some(l), Some(c)) => write!(f, "line {l}, column {c}: ")?,
            (Some(l), None) => write!(f, "line {l}: ")?,
            _ => {}
        }
        match (self.key.is_empty(), self.value.is_empty()) {
            (true, _) => f.write_str(&self.allowed),
            (false, true) => write!(f, "{}: {}", self.key, self.allowed),
            (false, false) => write!(f, "{} = {}: {}", self.key, self.value, self.allowed),
        }
    }
}

impl std::error::Error for ScenarioError {}

fn bad(key: &str, value: impl std::fmt::Display, allowed: impl Into<String>) -> ScenarioError {
    let value = value.to_string();
    ScenarioError {
        key: key.into(),
        value: compact_number(&value),
        allowed: allowed.into(),
        line: None,
        column: None,
    }
}

/// A number as a message shows it: as written, unless it is one of Rust's long expansions of a
/// huge or tiny value (1e300 prints with 301 digits), which is shown in exponent form.
pub fn compact_number(text: &str) -> String {
    match text.parse::<f64>() {
        Ok(x) if text.len() > 24 && x.is_finite() => format!("{x:e}"),
        _ => text.to_string(),
    }
}

/// `v` in [lo, hi], else an error naming `key`, the value and the range in `unit_note`.
fn in_range(key: &str, v: f64, (lo, hi): (f64, f64), unit_note: &str) -> Result<(), ScenarioError> {
    if v.is_finite() && (lo..=hi).contains(&v) {
        Ok(())
    } else {
        Err(bad(
            key,
            v,
            format!("must be in [{lo:e}, {hi:e}] {unit_note}"),
        ))
    }
}

/// Most particles a scenario may have: particle indices are stored as `u32` in the contact
/// and broken-bond lists. Memory is checked separately against the machine
/// ([`crate::sim::memory_estimate`]).
pub const MAX_PARTICLES: u64 = u32::MAX as u64 / 2;

/// Most structure particles (estimated from the shape's bounding box before they are made).
pub const MAX_STRUCTURE_PARTICLES: f64 = 5e7;

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Free text shown in logs.
    #[serde(default)]
    pub title: String,
    pub ice: IceConfig,
    #[serde(default)]
    pub water: Water,
    pub structure: StructureConfig,
    #[serde(default)]
    pub contact: ContactParams,
    #[serde(default)]
    pub ship: ShipConfig,
    #[serde(default)]
    pub run: RunConfig,
}

/// Edges of the sheet, named by the outward axis direction.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Edge {
    #[serde(rename = "x-")]
    XMinus,
    #[serde(rename = "x+")]
    XPlus,
    #[serde(rename = "y-")]
    YMinus,
    #[serde(rename = "y+")]
    YPlus,
}

impl Edge {
    /// The name in scenario files (`"x+"`, …).
    pub fn name(self) -> &'static str {
        match self {
            Edge::XMinus => "x-",
            Edge::XPlus => "x+",
            Edge::YMinus => "y-",
            Edge::YPlus => "y+",
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IceConfig {
    /// Sheet length along the sailing direction x (m); the ship enters at x = 0.
    pub length_m: f64,
    /// Sheet width across (y), centred on y = 0 (m); the structure's track is at
    /// `structure.track_offset_m`.
    pub width_m: f64,
    pub thickness_m: f64,
    /// Particles through the thickness; dx = thickness / layers.
    #[serde(default = "default_layers")]
    pub layers: usize,
    #[serde(default = "default_e")]
    pub youngs_modulus_pa: f64,
    #[serde(default = "default_rho_ice")]
    pub density_kg_m3: f64,
    /// Critical stretch in tension; or give `tensile_strength_pa` (default 0.000625).
    #[serde(default)]
    pub critical_stretch_tension: Option<f64>,
    /// Critical stretch in compression (magnitude); or give `compressive_strength_pa`
    /// (default 0.003133).
    #[serde(default)]
    pub critical_stretch_compression: Option<f64>,
    /// Uniaxial compressive strength σc (Pa), an alternative to the critical stretch:
    /// s0c = σc / E (see [`IceConfig::s0_compression`]).
    #[serde(default)]
    pub compressive_strength_pa: Option<f64>,
    /// Uniaxial tensile strength σt (Pa), an alternative to the critical stretch: s0t = σt / E.
    /// Not derived from the compressive strength: when only that is given, the tensile
    /// critical stretch keeps its own value (given or default).
    #[serde(default)]
    pub tensile_strength_pa: Option<f64>,
    /// m = δ/dx.
    #[serde(default = "default_m")]
    pub horizon_ratio: f64,
    /// Default `energy-bending`: the sheet gets plate theory's membrane and bending stiffness
    /// for its number of layers (docs/model.md); `energy` and `off` as for specimens.
    #[serde(default = "default_sc")]
    pub surface_correction: SurfaceCorrection,
    #[serde(default = "default_pv")]
    pub partial_volume: PartialVolume,
    /// Edges held fixed (default: all but the one the ship enters).
    #[serde(default = "default_edges")]
    pub fixed_edges: Vec<Edge>,
    /// Depth of the fixed boundary layers, in particles.
    #[serde(default = "default_boundary_layers")]
    pub boundary_layers: usize,
    /// Broken ice: the sheet cut into floes before the first step (`floes`); none = level ice
    /// (the paper).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub floes: Option<crate::floes::FloeConfig>,
}

/// Allowed strengths (Pa): ice is ~0.5–15 MPa; the range catches MPa typed as Pa.
pub const STRENGTH_RANGE_PA: (f64, f64) = (1e4, 1e9);

/// Allowed Young's moduli (Pa): ice is ~1–10 GPa; the range catches GPa typed as Pa.
pub const YOUNGS_MODULUS_RANGE_PA: (f64, f64) = (1e6, 1e12);

/// Largest gravity accepted (m/s²): Earth's is 9.81; far larger values only blow a run up.
pub const MAX_GRAVITY: f64 = 1000.0;

use crate::material::MAX_CRITICAL_STRETCH;

impl IceConfig {
    /// Critical stretch in tension: `critical_stretch_tension`, else `tensile_strength_pa / E`,
    /// else the paper's 0.000625.
    pub fn s0_tension(&self) -> f64 {
        stretch_of(
            self.critical_stretch_tension,
            self.tensile_strength_pa,
            self.youngs_modulus_pa,
            default_s0t(),
        )
    }

    /// Critical stretch in compression: `critical_stretch_compression`, else
    /// `compressive_strength_pa / E`, else the paper's 0.003133.
    pub fn s0_compression(&self) -> f64 {
        stretch_of(
            self.critical_stretch_compression,
            self.compressive_strength_pa,
            self.youngs_modulus_pa,
            default_s0c(),
        )
    }
}

/// Strength ↔ critical stretch in the bond-based model: under uniaxial stress σ the bonds along
/// the load carry the largest stretch, equal to the axial strain σ/E (lateral bonds stretch
/// less, −ν σ/E), so the first bonds reach s0 when σ = E·s0. The paper's pairs follow this
/// exactly: 1.8 GPa × 0.003133 = 5.64 MPa (its "5.6 MPa" compressive strength) and
/// 1.8 GPa × 0.000625 = 1.125 MPa (its bending strength).
pub fn strength_to_stretch(strength_pa: f64, youngs_modulus_pa: f64) -> f64 {
    strength_pa / youngs_modulus_pa
}

fn stretch_of(stretch: Option<f64>, strength: Option<f64>, e: f64, default: f64) -> f64 {
    match (stretch, strength) {
        (Some(s), _) => s,
        (None, Some(sigma)) => strength_to_stretch(sigma, e),
        (None, None) => default,
    }
}

fn default_layers() -> usize {
    4
}
fn default_e() -> f64 {
    1.8e9
}
fn default_rho_ice() -> f64 {
    920.0
}
fn default_s0t() -> f64 {
    0.000625
}
fn default_s0c() -> f64 {
    0.003133
}
fn default_m() -> f64 {
    3.015
}
fn default_sc() -> SurfaceCorrection {
    SurfaceCorrection::EnergyBending
}
fn default_pv() -> PartialVolume {
    PartialVolume::Linear
}
fn default_edges() -> Vec<Edge> {
    vec![Edge::XPlus, Edge::YMinus, Edge::YPlus]
}
fn default_boundary_layers() -> usize {
    3
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StructureConfig {
    pub shape: ShapeConfig,
    /// Speed along +x in knots (give this or `speed_m_per_s`).
    #[serde(default)]
    pub speed_kn: Option<f64>,
    #[serde(default)]
    pub speed_m_per_s: Option<f64>,
    /// Clearance between the structure and the ice edge at t = 0 (m).
    #[serde(default = "default_gap")]
    pub start_gap_m: f64,
    /// Spacing of the structure's surface particles (m); default: dx/2.
    #[serde(default)]
    pub particle_spacing_m: Option<f64>,
    /// Lateral offset of the track from the sheet's centreline (m).
    #[serde(default)]
    pub track_offset_m: f64,
    /// A compliant structure: carried on a spring and a damper by a carriage that moves at
    /// the speed above (`bodies::Mount`); none = rigid, moving exactly as prescribed (the
    /// paper).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mount: Option<crate::bodies::MountConfig>,
}

fn default_gap() -> f64 {
    0.1
}

/// The full ship, for Lindqvist's and Riska's formulas (Table 4 defaults).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ShipConfig {
    pub length_m: f64,
    pub breadth_m: f64,
    pub draught_m: f64,
    pub stem_angle_deg: f64,
    pub waterline_angle_deg: f64,
    pub flexural_strength_pa: f64,
    pub poisson: f64,
    pub friction: f64,
    /// Bow length for Riska's formula (m); default the ship-bow structure's length (the
    /// paper's bow model: 16 m).
    pub bow_length_m: Option<f64>,
    /// Parallel midbody for Riska's formula (m); default `length_m / 2` (at most what the
    /// bow leaves of the length).
    pub parallel_length_m: Option<f64>,
}

impl ShipConfig {
    /// The parallel midbody in effect (m): as given, else half the length, at most what the
    /// bow leaves of it.
    pub fn parallel_length(&self, structure: &StructureConfig) -> f64 {
        self.parallel_length_m.unwrap_or_else(|| {
            (0.5 * self.length_m).min((self.length_m - self.bow_length(structure)).max(0.0))
        })
    }

    /// The bow length in effect (m): as given, else the ship-bow structure's length, else
    /// the paper's 16 m.
    pub fn bow_length(&self, structure: &StructureConfig) -> f64 {
        self.bow_length_m.unwrap_or(match &structure.shape {
            ShapeConfig::ShipBow(b) => b.length_m,
            _ => 16.0,
        })
    }
}

impl Default for ShipConfig {
    fn default() -> Self {
        ShipConfig {
            length_m: 101.1,
            breadth_m: 20.4,
            draught_m: 7.5,
            stem_angle_deg: 20.0,
            waterline_angle_deg: 20.0,
            flexural_strength_pa: 1.125e6,
            poisson: 0.33,
            friction: 0.15,
            bow_length_m: None,
            parallel_length_m: None,
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RunConfig {
    /// Simulated time (s).
    pub duration_s: f64,
    /// Time step (s); default: the stable step × `safety`.
    pub dt_s: Option<f64>,
    pub safety: f64,
    /// Ice load is averaged over and written every this many steps.
    pub load_every: usize,
    /// Snapshots (VTU frame, fragments, damage images) every this many seconds; 0 = none.
    pub snapshot_interval_s: f64,
    /// Further snapshot times (s), in addition to the interval.
    pub snapshot_times_s: Vec<f64>,
    /// Write VTU/PVD frames.
    pub vtk: bool,
    /// Write top and side damage images at snapshots.
    pub images: bool,
    /// Log line every this many steps (when no progress bar).
    pub log_every: usize,
    /// Icebreaking window for the mean load starts at first contact plus this (s).
    pub mean_window_start_s: f64,
    /// Write a checkpoint every this many steps; 0 = not by step count.
    pub checkpoint_every_steps: u64,
    /// Write a checkpoint every this many minutes of wall time; 0 = not by time.
    pub checkpoint_every_min: f64,
    /// Sides of the hull panels whose largest pressure `hull_panels.csv` records (m), at
    /// least two lattice spacings each; default 0.5, 1, 2 and 4 m, those of them that are
    /// (`analysis::panels`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub panel_sides_m: Option<Vec<f64>>,
}

impl Default for RunConfig {
    fn default() -> Self {
        RunConfig {
            duration_s: 10.0,
            dt_s: None,
            safety: crate::integrator::DEFAULT_SAFETY,
            load_every: 50,
            snapshot_interval_s: 1.0,
            snapshot_times_s: Vec::new(),
            vtk: true,
            images: true,
            log_every: 2000,
            mean_window_start_s: 0.0,
            checkpoint_every_steps: 0,
            checkpoint_every_min: 10.0,
            panel_sides_m: None,
        }
    }
}

/// Makes a relative mesh file (`structure.shape.file` of `kind = "mesh"`) absolute against
/// `dir`, the folder of the scenario file, so that a scenario finds its mesh from any working
/// directory, and its resolved scenario (and a resume from it) names the same file. Text
/// without a relative mesh path, or that does not parse, is returned as it is (so its errors
/// keep their line numbers).
pub fn with_paths_from(text: &str, dir: &std::path::Path) -> String {
    let Ok(mut doc) = text.parse::<toml::Table>() else {
        return text.to_string();
    };
    let Some(shape) = doc
        .get_mut("structure")
        .and_then(|s| s.get_mut("shape"))
        .and_then(|s| s.as_table_mut())
    else {
        return text.to_string();
    };
    if shape.get("kind").and_then(|k| k.as_str()) != Some("mesh") {
        return text.to_string();
    }
    let Some(file) = shape.get("file").filter(|f| {
        f.as_str()
            .is_some_and(|f| !std::path::Path::new(f).is_absolute())
    }) else {
        return text.to_string();
    };
    let (_, anchored) = anchor_setting((MESH_FILE_KEY.into(), file.clone()), dir);
    shape.insert("file".into(), anchored);
    toml::to_string(&doc).unwrap_or_else(|_| text.to_string())
}

/// The key path of a mesh structure's file.
pub const MESH_FILE_KEY: &str = "structure.shape.file";

/// A setting of [`MESH_FILE_KEY`] to a relative path, made absolute against `dir`: the working
/// directory for the command line's `--set`, the sweep file's folder for its `[set]`, `[vary]`
/// and `[[case]]`. The resolved scenario then names the file absolute, so a resume from any
/// folder finds it. Any other setting is returned as it is.
pub fn anchor_setting(
    (key, value): (String, toml::Value),
    dir: &std::path::Path,
) -> (String, toml::Value) {
    let toml::Value::String(file) = &value else {
        return (key, value);
    };
    if key != MESH_FILE_KEY || std::path::Path::new(file).is_absolute() {
        return (key, value);
    }
    let joined = dir.join(file);
    let absolute = std::path::absolute(&joined).unwrap_or(joined);
    (
        key,
        toml::Value::String(absolute.to_string_lossy().into_owned()),
    )
}

impl Scenario {
    /// Parses and validates a scenario. Errors carry the line: of the syntax or type error, or
    /// of the key that failed validation.
    pub fn from_toml(text: &str) -> Result<Scenario, ScenarioError> {
        let s: Scenario = toml::from_str(text).map_err(|e| {
            let (line, column) = match e.span() {
                Some(r) => {
                    let (l, c) = line_col(text, r.start);
                    (Some(l), Some(c))
                }
                None => (None, None),
            };
            ScenarioError {
                key: String::new(),
                value: String::new(),
                allowed: e.message().trim().to_string(),
                line,
                column,
            }
        })?;
        s.validate().map_err(|mut e| {
            e.line = locate_key(text, &e.key);
            e
        })?;
        Ok(s)
    }

    /// The resolved scenario ([`Scenario::resolved`]: every default and derived value filled
    /// in) as TOML.
    pub fn resolved_toml(&self) -> String {
        // Every field is a plain number, string, bool, array or table, so this cannot fail
        // for a scenario that deserialised.
        toml::to_string(&self.resolved()).expect("a scenario serialises to TOML")
    }

    /// Hash (FNV-1a, 64 bit) of the resolved scenario without the checkpoint cadence: what a
    /// checkpoint must match to be resumed. The cadence is left out because it does not change
    /// the results, and a resumed run may well want another one.
    ///
    /// The hash covers [`crate::PHYSICS_REVISION`] too: a checkpoint written by code with
    /// other physics is not resumed.
    ///
    /// A mesh structure's file is hashed by its content too: a checkpoint is not resumed
    /// against an edited mesh of the same name.
    pub fn physics_hash(&self) -> u64 {
        let mesh = match &self.structure.shape {
            ShapeConfig::Mesh(m) => match std::fs::read(&m.file) {
                Ok(bytes) => format!("\nmesh content {:016x}", fnv1a64(&bytes)),
                Err(e) => format!("\nmesh unreadable: {e}"),
            },
            _ => String::new(),
        };
        let text = format!(
            "physics revision {}\n{}{mesh}",
            crate::PHYSICS_REVISION,
            self.physics_toml()
        );
        fnv1a64(text.as_bytes())
    }

    /// The resolved scenario without the checkpoint cadence and the title, a label (what
    /// [`physics_hash`] hashes).
    ///
    /// [`physics_hash`]: Scenario::physics_hash
    pub fn physics_toml(&self) -> String {
        self.without_labels().resolved_toml()
    }

    /// The scenario without what does not change the run: the title and the checkpoint cadence.
    fn without_labels(&self) -> Scenario {
        let mut s = self.clone();
        s.title.clear();
        s.run.checkpoint_every_steps = 0;
        s.run.checkpoint_every_min = 0.0;
        s
    }

    /// The scenario with the derived values filled in: both critical stretches (from a
    /// strength or the default). Re-reading it gives the same scenario (a stretch given
    /// together with a strength must agree with it, which the derived one does exactly).
    pub fn resolved(&self) -> Scenario {
        let mut s = self.clone();
        s.ice.critical_stretch_tension = Some(self.ice.s0_tension());
        s.ice.critical_stretch_compression = Some(self.ice.s0_compression());
        s
    }

    /// Whether this scenario and `other` describe the same run, once both are
    /// [`resolved`](Scenario::resolved). A strength is another way of giving a critical
    /// stretch (s0 = σ/E) and a resolved scenario carries the stretch as well, so scenarios
    /// that differ only in whether a strength was named (s0t = 0.000625, or σt = 1.125 MPa at
    /// E = 1.8 GPa) are the same run; so are scenarios that differ only in their title or
    /// checkpoint cadence, which [`physics_hash`](Scenario::physics_hash) leaves out too.
    pub fn same_run_as(&self, other: &Scenario) -> bool {
        let stretches_only = |s: &Scenario| {
            let mut s = s.without_labels().resolved();
            s.ice.compressive_strength_pa = None;
            s.ice.tensile_strength_pa = None;
            s
        };
        stretches_only(self) == stretches_only(other)
    }

    /// Where this scenario, whose results are on disk, and `other`, asked for now, differ
    /// only in keys that choose which files a run writes beside its results, not any figure
    /// of them (`run.vtk`, `run.images`, `run.log_every`): those keys as "key: held → asked",
    /// empty if none differ. A sweep keeps such a finished case. None if
    /// they are not the same run ([`same_run_as`](Scenario::same_run_as)) even with those keys
    /// alike. The snapshot times are not among them: `summary.json`'s fragment count is the
    /// last snapshot's.
    pub fn output_only_differences(&self, other: &Scenario) -> Option<Vec<String>> {
        let mut alike = self.clone();
        alike.run.vtk = other.run.vtk;
        alike.run.images = other.run.images;
        alike.run.log_every = other.run.log_every;
        if !alike.same_run_as(other) {
            return None;
        }
        let (a, b) = (&self.run, &other.run);
        let mut diffs = Vec::new();
        if a.vtk != b.vtk {
            diffs.push(format!("run.vtk: {} → {}", a.vtk, b.vtk));
        }
        if a.images != b.images {
            diffs.push(format!("run.images: {} → {}", a.images, b.images));
        }
        if a.log_every != b.log_every {
            diffs.push(format!("run.log_every: {} → {}", a.log_every, b.log_every));
        }
        Some(diffs)
    }

    pub fn dx(&self) -> f64 {
        self.ice.thickness_m / self.ice.layers as f64
    }

    /// The hull panel sides of `hull_panels.csv` (m): `run.panel_sides_m`, or the defaults of
    /// at least two lattice spacings.
    pub fn panel_sides(&self) -> Vec<f64> {
        self.run
            .panel_sides_m
            .clone()
            .unwrap_or_else(|| crate::analysis::panels::default_sides(2.0 * self.dx()))
    }

    pub fn speed_m_per_s(&self) -> f64 {
        match (self.structure.speed_kn, self.structure.speed_m_per_s) {
            (Some(k), _) => k * KNOT_MS,
            (None, Some(v)) => v,
            (None, None) => 0.0,
        }
    }

    /// Lattice size (nx, ny, nz). Saturates (`as usize`) for absurd inputs, which
    /// [`Scenario::validate`] then rejects by the particle count.
    pub fn lattice_dims(&self) -> [usize; 3] {
        let dx = self.dx();
        [
            (self.ice.length_m / dx).round() as usize,
            (self.ice.width_m / dx).round() as usize,
            self.ice.layers,
        ]
    }

    /// Spacing of the structure's surface particles (m).
    pub fn structure_spacing(&self) -> f64 {
        self.structure
            .particle_spacing_m
            .unwrap_or(crate::bodies::DEFAULT_SPACING_OVER_DX * self.dx())
    }

    /// Upper estimate of the structure's particle count, from its bounding box's surface,
    /// before any particle is made (`inf` for a shape that does not build).
    pub fn structure_particle_estimate(&self) -> f64 {
        let Ok(shape) = self.structure.shape.build() else {
            return f64::INFINITY;
        };
        let (lo, hi) = shape.bounding_box();
        let e = hi - lo;
        let area = 2.0 * (e.x * e.y + e.y * e.z + e.z * e.x);
        area / self.structure_spacing().powi(2)
    }

    /// Number of ice particles, without overflow.
    pub fn particle_count(&self) -> u64 {
        let [nx, ny, nz] = self.lattice_dims();
        (nx as u64)
            .saturating_mul(ny as u64)
            .saturating_mul(nz as u64)
    }

    /// Checks every value before any work starts.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        let pos = |key: &str, v: f64| -> Result<(), ScenarioError> {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(bad(key, v, "must be a finite number > 0"))
            }
        };
        let i = &self.ice;
        pos("ice.length_m", i.length_m)?;
        pos("ice.width_m", i.width_m)?;
        pos("ice.thickness_m", i.thickness_m)?;
        if i.layers < 2 || i.layers > 64 {
            return Err(bad(
                "ice.layers",
                i.layers,
                "particles through the thickness must be in 2..=64",
            ));
        }
        in_range(
            "ice.youngs_modulus_pa",
            i.youngs_modulus_pa,
            YOUNGS_MODULUS_RANGE_PA,
            "Pa (ice: ~1–10 GPa; the unit is Pa, not GPa)",
        )?;
        pos("ice.density_kg_m3", i.density_kg_m3)?;
        for (stretch_key, stretch, strength_key, strength) in [
            (
                "ice.critical_stretch_tension",
                i.critical_stretch_tension,
                "ice.tensile_strength_pa",
                i.tensile_strength_pa,
            ),
            (
                "ice.critical_stretch_compression",
                i.critical_stretch_compression,
                "ice.compressive_strength_pa",
                i.compressive_strength_pa,
            ),
        ] {
            if let Some(sigma) = strength {
                in_range(
                    strength_key,
                    sigma,
                    STRENGTH_RANGE_PA,
                    "Pa (ice: ~0.5–15 MPa; the unit is Pa, not MPa)",
                )?;
            }
            if let Some(s0) = stretch {
                pos(stretch_key, s0)?;
            }
            if let (Some(s0), Some(sigma)) = (stretch, strength) {
                // Both given: allowed only when they agree (a resolved scenario carries both).
                let derived = strength_to_stretch(sigma, i.youngs_modulus_pa);
                if (s0 - derived).abs() > 1e-12 * derived {
                    return Err(bad(
                        stretch_key,
                        s0,
                        format!(
                            "disagrees with {strength_key} = {sigma} (σ/E = {derived}); give one of the two (in a sweep, unset the base's {stretch_key})"
                        ),
                    ));
                }
            }
        }
        for (key, s0) in [
            ("ice.critical_stretch_tension", i.s0_tension()),
            ("ice.critical_stretch_compression", i.s0_compression()),
        ] {
            if !(s0.is_finite() && s0 > 0.0 && s0 <= MAX_CRITICAL_STRETCH) {
                return Err(bad(
                    key,
                    s0,
                    format!(
                        "critical stretch (strength / E) must be in (0, {MAX_CRITICAL_STRETCH}]"
                    ),
                ));
            }
        }
        if !(i.horizon_ratio >= 1.0 && i.horizon_ratio <= 6.0) {
            return Err(bad(
                "ice.horizon_ratio",
                i.horizon_ratio,
                format!(
                    "m = δ/dx must be in [1, 6] (the paper's 3.015): the horizon δ = m·dx = {} m at dx = {} m",
                    i.horizon_ratio * self.dx(),
                    self.dx()
                ),
            ));
        }
        let [nx, ny, _] = self.lattice_dims();
        if nx < 8 || ny < 8 {
            return Err(bad(
                "ice.length_m / ice.width_m",
                format!("{} × {}", i.length_m, i.width_m),
                format!(
                    "at least 8 particles along each side (dx = {} m)",
                    self.dx()
                ),
            ));
        }
        if self.particle_count() > MAX_PARTICLES {
            let n = self.particle_count();
            return Err(bad(
                "ice.length_m × width_m × thickness_m",
                format!(
                    "{} × {} × {} m at dx = {} m: {} particles",
                    compact_number(&i.length_m.to_string()),
                    compact_number(&i.width_m.to_string()),
                    compact_number(&i.thickness_m.to_string()),
                    compact_number(&self.dx().to_string()),
                    if n == u64::MAX {
                        "more than 1.8e19".to_string()
                    } else {
                        n.to_string()
                    }
                ),
                format!("at most {MAX_PARTICLES} particles (u32 particle indices)"),
            ));
        }
        if let Some((k, e)) = i
            .fixed_edges
            .iter()
            .enumerate()
            .find(|(k, e)| i.fixed_edges[..*k].contains(e))
        {
            return Err(bad(
                "ice.fixed_edges",
                format!(
                    "{:?}",
                    i.fixed_edges.iter().map(|e| e.name()).collect::<Vec<_>>()
                ),
                format!(
                    "lists \"{}\" twice (entry {}); give each edge once",
                    e.name(),
                    k + 1
                ),
            ));
        }
        if 2 * i.boundary_layers >= nx.min(ny) {
            return Err(bad(
                "ice.boundary_layers",
                i.boundary_layers,
                format!(
                    "2 × boundary_layers must be < min(nx, ny) = {}: at most {}",
                    nx.min(ny),
                    (nx.min(ny) - 1) / 2
                ),
            ));
        }
        if let Some(f) = &i.floes {
            let dx = self.dx();
            let (length, width) = (nx as f64 * dx, ny as f64 * dx);
            let (lo, hi) = crate::floes::FloeConfig::size_range(length, width, dx);
            if !(f.mean_size_m.is_finite() && f.mean_size_m >= lo && f.mean_size_m <= hi) {
                return Err(bad(
                    "ice.floes.mean_size_m",
                    f.mean_size_m,
                    format!(
                        "must be in [{lo:.4}, {hi:.4}] m: at least two particles across (2 dx, dx = {dx} m) and at least two floes on the {length} × {width} m sheet"
                    ),
                ));
            }
            if f.seed < 0 {
                return Err(bad(
                    "ice.floes.seed",
                    f.seed,
                    format!("must be an integer in [0, {}]", crate::floes::MAX_SEED),
                ));
            }
        }
        let w = &self.water;
        pos("water.density", w.density)?;
        if !(w.gravity.is_finite() && (0.0..=MAX_GRAVITY).contains(&w.gravity)) {
            return Err(bad(
                "water.gravity",
                w.gravity,
                format!("must be in [0, {MAX_GRAVITY}] m/s² (Earth: 9.81)"),
            ));
        }
        if !(w.sheet_interval_s.is_finite()
            && w.sheet_interval_s > 0.0
            && w.sheet_interval_s <= 10.0)
        {
            return Err(bad(
                "water.sheet_interval_s",
                w.sheet_interval_s,
                "must be in (0, 10] s",
            ));
        }
        if !(w.damping_per_s.is_finite() && w.damping_per_s >= 0.0) {
            return Err(bad("water.damping_per_s", w.damping_per_s, "must be ≥ 0"));
        }
        if !(w.drag_coefficient.is_finite() && (0.0..=10.0).contains(&w.drag_coefficient)) {
            return Err(bad(
                "water.drag_coefficient",
                w.drag_coefficient,
                "must be in [0, 10] (≈ 1 for a cube)",
            ));
        }
        if !(w.added_mass_factor.is_finite() && (0.0..=10.0).contains(&w.added_mass_factor)) {
            return Err(bad(
                "water.added_mass_factor",
                w.added_mass_factor,
                "must be in [0, 10] (0 = none; 1 = the sheet's characteristic length)",
            ));
        }
        if w.added_mass_factor > 0.0 && w.buoyancy != crate::forces::Buoyancy::Hydrostatic {
            return Err(bad(
                "water.added_mass_factor",
                w.added_mass_factor,
                "needs water.buoyancy = \"hydrostatic\" (the added mass is the intact sheet's), or 0",
            ));
        }
        if w.density <= i.density_kg_m3 {
            return Err(bad(
                "water.density",
                w.density,
                format!(
                    "must exceed the ice density {} for the sheet to float",
                    i.density_kg_m3
                ),
            ));
        }
        self.structure
            .shape
            .validate()
            .map_err(|e| bad(&format!("structure.shape.{}", e.key), e.value, e.allowed))?;
        match (self.structure.speed_kn, self.structure.speed_m_per_s) {
            (Some(_), Some(_)) => {
                return Err(bad(
                    "structure.speed_kn",
                    format!(
                        "{} with structure.speed_m_per_s = {}",
                        self.structure.speed_kn.unwrap_or(f64::NAN),
                        self.structure.speed_m_per_s.unwrap_or(f64::NAN)
                    ),
                    "give one speed, not both",
                ))
            }
            (None, None) => {
                return Err(bad(
                    "structure.speed_kn",
                    "missing",
                    "give speed_kn or speed_m_per_s",
                ))
            }
            _ => {}
        }
        let v = self.speed_m_per_s();
        if !(v.is_finite() && v > 0.0 && v < 50.0) {
            let (key, given) = match self.structure.speed_kn {
                Some(k) => ("structure.speed_kn", k),
                None => ("structure.speed_m_per_s", v),
            };
            return Err(bad(
                key,
                given,
                "the structure must move into the ice: speed in (0, 50) m/s (0 < speed_kn < 97.19)",
            ));
        }
        if !(self.structure.start_gap_m.is_finite() && self.structure.start_gap_m >= 0.0) {
            return Err(bad(
                "structure.start_gap_m",
                self.structure.start_gap_m,
                "must be ≥ 0: a negative gap would start the structure inside the ice",
            ));
        }
        if let Some(m) = &self.structure.mount {
            m.validate().map_err(|e| {
                bad(
                    &format!("structure.mount.{}", e.key),
                    e.value.clone(),
                    e.allowed.clone(),
                )
            })?;
        }
        if !self.structure.track_offset_m.is_finite() {
            return Err(bad(
                "structure.track_offset_m",
                self.structure.track_offset_m,
                "must be a finite number",
            ));
        }
        if let Some(s) = self.structure.particle_spacing_m {
            if !(s.is_finite() && s > 0.0 && s <= self.dx()) {
                return Err(bad(
                    "structure.particle_spacing_m",
                    s,
                    format!("must be in (0, dx = {}]", self.dx()),
                ));
            }
        }
        // The structure's particles are made from its surface at this spacing: refuse a shape
        // so large against the spacing that making them would exhaust memory.
        let n_struct = self.structure_particle_estimate();
        let spacing = self.structure_spacing();
        // NaN (a shape that does not build) fails too.
        if n_struct.partial_cmp(&MAX_STRUCTURE_PARTICLES) != Some(std::cmp::Ordering::Less) {
            return Err(bad(
                "structure.shape",
                format!("about {n_struct:.3e} surface particles at spacing {spacing} m"),
                format!("at most {MAX_STRUCTURE_PARTICLES:.0e} structure particles: a smaller shape or a larger structure.particle_spacing_m"),
            ));
        }
        let c = &self.contact;
        pos("contact.stiffness_factor", c.stiffness_factor)?;
        // A contact radius far below dx lets particles pass between each other and makes the
        // contact stiffness c_sh V/(2 r_sh), and with it the stable time step, degenerate
        // (the fuzz found r_sh/dx = 5e-324: dt = 0, a run that never ends).
        if !(c.radius_factor >= 0.1 && c.radius_factor <= 1.5) {
            return Err(bad(
                "contact.radius_factor",
                c.radius_factor,
                "r_sh/dx must be in [0.1, 1.5]",
            ));
        }
        if !(c.skin_factor >= 0.0 && c.skin_factor <= 2.0) {
            return Err(bad(
                "contact.skin_factor",
                c.skin_factor,
                "must be in [0, 2]",
            ));
        }
        pos("contact.exit_speed_m_s", c.exit_speed_m_s)?;
        if !(c.friction >= 0.0 && c.friction <= 1.0) {
            return Err(bad("contact.friction", c.friction, "μ must be in [0, 1]"));
        }
        if !(c.ice_friction >= 0.0 && c.ice_friction <= 1.0) {
            return Err(bad(
                "contact.ice_friction",
                c.ice_friction,
                "μ must be in [0, 1]",
            ));
        }
        if c.ice_friction > 0.0 && !c.ice_ice {
            return Err(bad(
                "contact.ice_friction",
                c.ice_friction,
                "needs contact.ice_ice = true (friction acts between ice particles in contact)",
            ));
        }
        if !(c.crushing_pressure_pa >= 0.0 && c.crushing_pressure_pa <= 1e9) {
            return Err(bad(
                "contact.crushing_pressure_pa",
                c.crushing_pressure_pa,
                "must be in [0, 1e9] Pa (0: no cap)",
            ));
        }
        let r = &self.run;
        pos("run.duration_s", r.duration_s)?;
        if !(r.checkpoint_every_min.is_finite() && r.checkpoint_every_min >= 0.0) {
            return Err(bad(
                "run.checkpoint_every_min",
                r.checkpoint_every_min,
                "must be ≥ 0 minutes (0 = not by time)",
            ));
        }
        if let Some(dt) = r.dt_s {
            pos("run.dt_s", dt)?;
        }
        if !(r.safety > 0.0 && r.safety <= 1.0) {
            return Err(bad("run.safety", r.safety, "must be in (0, 1]"));
        }
        if r.load_every == 0 {
            return Err(bad("run.load_every", 0, "must be ≥ 1 step"));
        }
        if let Some(sides) = &r.panel_sides_m {
            let min = 2.0 * self.dx();
            let allowed = format!(
                "1 to 8 sides in [{}, 100] m (two lattice spacings at the least), increasing",
                compact_number(&format!("{}", (min * 1e9).round() / 1e9))
            );
            if sides.is_empty() || sides.len() > 8 {
                return Err(bad("run.panel_sides_m", format!("{sides:?}"), allowed));
            }
            if let Some(a) = sides
                .iter()
                .find(|a| !(a.is_finite() && **a >= min && **a <= 100.0))
            {
                return Err(bad("run.panel_sides_m", a, allowed));
            }
            if sides.windows(2).any(|w| w[1] <= w[0]) {
                return Err(bad("run.panel_sides_m", format!("{sides:?}"), allowed));
            }
        }
        if r.log_every == 0 {
            return Err(bad("run.log_every", 0, "must be ≥ 1 step"));
        }
        if !(r.snapshot_interval_s.is_finite() && r.snapshot_interval_s >= 0.0) {
            return Err(bad(
                "run.snapshot_interval_s",
                r.snapshot_interval_s,
                "must be ≥ 0 (0 = none)",
            ));
        }
        if let Some(t) = r
            .snapshot_times_s
            .iter()
            .find(|t| !(t.is_finite() && **t >= 0.0 && **t <= r.duration_s))
        {
            return Err(bad(
                "run.snapshot_times_s",
                t,
                format!("times must be in [0, run.duration_s = {}] s", r.duration_s),
            ));
        }
        if !(r.mean_window_start_s.is_finite()
            && r.mean_window_start_s >= 0.0
            && r.mean_window_start_s < r.duration_s)
        {
            return Err(bad(
                "run.mean_window_start_s",
                r.mean_window_start_s,
                format!(
                    "must be in [0, run.duration_s = {}) s: the mean is taken from first contact + this to the end",
                    r.duration_s
                ),
            ));
        }
        let s = &self.ship;
        for (k, v) in [
            ("ship.length_m", s.length_m),
            ("ship.breadth_m", s.breadth_m),
            ("ship.draught_m", s.draught_m),
            ("ship.bow_length_m", s.bow_length(&self.structure)),
        ] {
            pos(k, v)?;
        }
        in_range(
            "ship.flexural_strength_pa",
            s.flexural_strength_pa,
            STRENGTH_RANGE_PA,
            "Pa (Lindqvist's σf; ice: ~0.3–2 MPa; the unit is Pa, not MPa)",
        )?;
        let bow = s.bow_length(&self.structure);
        if bow > s.length_m {
            return Err(bad(
                "ship.bow_length_m",
                bow,
                format!("must be at most ship.length_m = {} m", s.length_m),
            ));
        }
        if let Some(par) = s
            .parallel_length_m
            .filter(|p| !(p.is_finite() && *p >= 0.0 && p + bow <= s.length_m))
        {
            return Err(bad(
                "ship.parallel_length_m",
                par,
                format!(
                    "must be in [0, ship.length_m − ship.bow_length_m] = [0, {}]",
                    s.length_m - bow
                ),
            ));
        }
        for (k, v, lo, hi) in [
            ("ship.stem_angle_deg", s.stem_angle_deg, 0.0, 90.0),
            ("ship.waterline_angle_deg", s.waterline_angle_deg, 0.0, 90.0),
        ] {
            if !(v > lo && v < hi) {
                return Err(bad(k, v, format!("must be in ({lo}, {hi})")));
            }
        }
        if !(s.poisson >= 0.0 && s.poisson < 0.5) {
            return Err(bad("ship.poisson", s.poisson, "must be in [0, 0.5)"));
        }
        // Lindqvist's crushing term (Eq. 12) has 1 − μ sin β / cos φ in its denominator.
        let beta = s.stem_angle_deg.to_radians();
        let phi =
            crate::empirical::flare_angle_deg(s.stem_angle_deg, s.waterline_angle_deg).to_radians();
        let lock = phi.cos() / beta.sin();
        if !(s.friction >= 0.0 && s.friction <= 1.0 && s.friction < lock) {
            return Err(bad(
                "ship.friction",
                s.friction,
                format!(
                    "must be in [0, 1] and below cos φ / sin β = {lock:.4} for these angles (Lindqvist's Eq. 12)"
                ),
            ));
        }
        Ok(())
    }
}

/// 1-based line and column (in characters) of byte offset `at` in `text`.
fn line_col(text: &str, at: usize) -> (usize, usize) {
    let mut at = at.min(text.len());
    while !text.is_char_boundary(at) {
        at -= 1;
    }
    let before = &text[..at];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

/// The line where the dotted `key` (e.g. `ice.thickness_m`, or a table such as `ice`) is set
/// in `text`, for the usual layout of `[table]` headers and `key = value` lines. `None` when
/// it is not written there (a default) or written in a form this scan does not follow.
pub fn locate_key(text: &str, key: &str) -> Option<usize> {
    // Composite keys ("ice.length_m / ice.width_m") point at their first part.
    let key = key.split([' ', '/']).next()?.trim();
    if key.is_empty() {
        return None;
    }
    let mut table = String::new();
    let mut table_line = None;
    for (n, raw) in text.lines().enumerate() {
        let line = raw.trim();
        if line.starts_with('[') {
            let name = line.trim_start_matches('[');
            let name = name.split(']').next().unwrap_or("");
            table = name
                .split('.')
                .map(|p| p.trim().trim_matches('"'))
                .collect::<Vec<_>>()
                .join(".");
            if table == key {
                table_line = Some(n + 1);
            }
            continue;
        }
        let Some((lhs, _)) = line.split_once('=') else {
            continue;
        };
        if lhs.trim_start().starts_with('#') {
            continue;
        }
        let lhs: Vec<&str> = lhs.split('.').map(|p| p.trim().trim_matches('"')).collect();
        let full = if table.is_empty() {
            lhs.join(".")
        } else {
            format!("{table}.{}", lhs.join("."))
        };
        if full == key {
            return Some(n + 1);
        }
    }
    table_line
}

/// FNV-1a, 64 bit: a small stable hash (identifies a scenario; not a security measure).
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}
