//! Short-range contact forces (Eq. 10) between a rigid structure and the ice, and between ice
//! particles that are not bonded, with cell lists.
//!
//! Eq. 10 as printed, f = (y_j − y_k)/|y_j − y_k| · min{0, c_sh(|y_j − y_k|/(2 r_sh) − 1)}, points
//! from j towards k, i.e. it would attract; Silling (2000) and Madenci & Oterkus (2014) define
//! it as a repulsion. icepd uses the repulsive form: the force density on j is
//! c_sh (1 − r/(2 r_sh)) (y_j − y_k)/r for r < 2 r_sh, in N/m⁶ like a bond force density, so the
//! force in newtons between two particles is f · V_j · V_k (docs/model.md). Between the hull
//! and the ice the force acts along the hull's outward normal (see `StructureParticles`).

mod grid;
mod ice;
mod structure;

pub use grid::CellGrid;
pub use ice::{ice_contact_energy, IceContact};
pub use structure::{
    structure_contact_energy, structure_ice, structure_ice_power, structure_ice_with,
    surface_wall_force, surface_wall_potential, ContactForce, HullPower, Sliding, StructureContact,
    StructureParticles, WallKnee,
};

/// Contact parameters: c_sh = `stiffness_factor`·c and r_sh = `radius_factor`·dx.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ContactParams {
    /// c_sh / c (paper: 5).
    pub stiffness_factor: f64,
    /// r_sh / dx (paper: 0.5).
    pub radius_factor: f64,
    /// Contact between ice particles that are not bonded (fragments colliding and stacking).
    pub ice_ice: bool,
    /// Cell-list skin for ice–ice contact, as a fraction of dx.
    pub skin_factor: f64,
    /// Crushing pressure p_c (Pa): the structure–ice contact force on one ice particle is
    /// capped at p_c·dx², the pressure its face can carry before the ice crushes (a sub-lattice
    /// crushing model, docs/model.md). 0 = no cap (Eq. 10 as published).
    pub crushing_pressure_pa: f64,
    /// Coulomb friction coefficient μ between structure and ice (0 = frictionless, Eq. 10 as
    /// published; Table 4 gives 0.15 for Lindqvist's formula).
    pub friction: f64,
    /// How the structure repels the ice: its surface particles (the paper) or its exact
    /// surface (the continuum limit of the same wall, a conservative force field).
    pub structure_model: StructureModel,
    /// Exact surface only: the wall pushes an ice particle away no faster than this speed
    /// relative to the structure (m/s), a rebound limit (ice on steel rebounds little). The
    /// wall zone stores F₀R/2 ≈ 2.4·10⁵ J/kg at d = 0 (at any dx); ice compacted into it and
    /// released would leave at ~700 m/s, ~1,400 m/s from inside (the blow-ups of
    /// `tests/regression_hull_expulsion.rs`). Approach and static support are unchanged.
    /// Not written to resolved scenarios while at its default.
    #[serde(skip_serializing_if = "is_default_exit_speed")]
    pub exit_speed_m_s: f64,
    /// Coulomb friction coefficient μ between ice particles in contact (fragments sliding on
    /// each other and on the sheet; 0 = frictionless, Eq. 10 as published). Not in the paper;
    /// measured ice-on-ice values are 0.05–0.5 (docs/model.md, "Ice–ice friction"). Not
    /// written to resolved scenarios while 0.
    #[serde(skip_serializing_if = "is_zero")]
    pub ice_friction: f64,
}

fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

/// Default of [`ContactParams::exit_speed_m_s`] (m/s).
pub const DEFAULT_EXIT_SPEED_M_S: f64 = 1.0;

fn is_default_exit_speed(v: &f64) -> bool {
    *v == DEFAULT_EXIT_SPEED_M_S
}

/// The structure side of structure–ice contact.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum StructureModel {
    /// Surface particles at spacing s, each of volume s²·dx, repelling along the hull's
    /// outward normal with Eq. 10's magnitude c_sh (1 − r/(2 r_sh)) summed over the particles
    /// within 2 r_sh. Not a conservative field: the magnitude depends on the distance to the
    /// nearest particles, the direction on the surface, so a particle moving along the hull
    /// into deep overlap gains energy no one paid for (`tests/regression_hull_energy.rs`).
    Particles,
    /// The exact signed distance d to the surface: force density c_sh·dx·2π(R²/6 − d²/2 +
    /// d³/(3R)) along the outward normal for 0 ≤ d < R = 2 r_sh (the particle wall's sum in
    /// the limit of a fine spacing), constant at its d = 0 value inside. A function of d alone
    /// along ∇d: conservative, no sampling ripple, no surface particles to loop over.
    #[default]
    Surface,
}

impl Default for ContactParams {
    fn default() -> Self {
        ContactParams {
            stiffness_factor: 5.0,
            radius_factor: 0.5,
            ice_ice: true,
            skin_factor: 0.25,
            crushing_pressure_pa: 0.0,
            friction: 0.0,
            structure_model: StructureModel::Surface,
            exit_speed_m_s: DEFAULT_EXIT_SPEED_M_S,
            ice_friction: 0.0,
        }
    }
}

/// Most contact partners one particle is assumed to have when the contact stiffness enters the
/// stable time step: a wall of structure particles at spacing ≤ dx touches at most 4–5, and
/// close-packed fragments add a few more.
pub const CONTACT_PARTNERS_FOR_DT: f64 = 8.0;

/// Most ice–ice contact partners one particle can have (close-packed equal spheres touch 12):
/// the ice–ice friction's viscous limit η = ρ/(2·12·Δt) keeps the sum of a particle's pair
/// frictions from reversing its sliding within a step.
pub const ICE_FRICTION_PARTNERS: f64 = 12.0;

/// Contact stiffness per particle for the stable time step (N/m⁴): partners · c_sh · V / (2 r_sh).
pub fn contact_stiffness(c: f64, dx: f64, p: &ContactParams) -> f64 {
    let c_sh = p.stiffness_factor * c;
    let r_sh = p.radius_factor * dx;
    CONTACT_PARTNERS_FOR_DT * c_sh * dx * dx * dx / (2.0 * r_sh)
}

/// Range of the ice–ice contact (m): Eq. 10's R = 2 r_sh, but never beyond dx (1 − s0c), the
/// distance at which a lattice nearest-neighbour bond fails in compression. With R = dx (the
/// paper's r_sh = dx/2) a nearest-neighbour pair whose bond broke at s = −s0c would be handed
/// to a contact already compressed by s0c·dx, 5× stiffer than the bond (c_sh/R against
/// c/|ξ|): its force jumps fivefold at failure and the pair is pushed apart with energy no
/// one paid for (25× with c_sh = 25c, which blew a sheet apart: `tests/regression_contact_jump.rs`).
/// From dx (1 − s0c) down the contact starts at zero force where the bond stopped, so failure
/// only releases energy. LAMMPS' `pair peri/pmb` does the same with its 0.9 |ξ|. A longer
/// range would also make broken bonds at rest in the lattice repel each other. With s0c ≥ 1
/// no bond can fail in compression (s ≥ −1), and R stays 2 r_sh.
pub fn ice_ice_range(params: &ContactParams, dx: f64, s0_compression: f64) -> f64 {
    let range = 2.0 * params.radius_factor * dx;
    if s0_compression < 1.0 {
        range.min(dx * (1.0 - s0_compression))
    } else {
        range
    }
}

/// Margin of the block keys (m): the f32 rounding of positions of tens of metres, of the
/// anchors' test and of the distances that set the keys (a few 10⁻⁶ m).
const BLOCK_MARGIN: f64 = 5e-5;
