//! A rigid structure sailing into a floating level-ice sheet (paper Sections 4–5): one
//! `Simulation` with one `step()`, and a `run()` that writes the results of a scenario.

use crate::analysis;
use crate::analysis::panels::{HullPanels, PanelLoad};
use crate::bodies::{Geometry, Mount, RigidBody, Shape};
use crate::bonds::{PdBody, Real};
use crate::checkpoint::{self, CheckpointError, Decoder, Encoder};
use crate::contact::{self, IceContact, StructureContact, StructureParticles};
use crate::empirical::{lindqvist, riska, LindqvistInput, RiskaInput};
use crate::forces;
use crate::integrator::{self, Boundary, BoundaryGroups, MotionBound};
use crate::lattice::Lattice;
use crate::material::Pmb;
use crate::output::{self, CsvWriter, FloatFormat, PvdWriter, VtuFrame};
use crate::record::{RunInfo, RunRecord};
use crate::scenario::{Edge, Scenario};
use glam::DVec3;
use rayon::prelude::*;
use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

mod pictures;
mod resume;
mod run;

pub use pictures::replot;
use pictures::*;
pub use resume::*;
pub use run::*;

/// The state of a level-ice simulation.
pub struct Simulation {
    pub scenario: Scenario,
    pub ice: PdBody,
    pub bc: BoundaryGroups,
    pub structure: RigidBody,
    /// The spring and damper a compliant structure rides on (`structure.mount`); None: the
    /// structure moves exactly as `structure` prescribes.
    pub mount: Option<Mount>,
    /// The floes cut into the sheet before the first step (`ice.floes`); None: level ice.
    pub floe_field: Option<crate::floes::FloeField>,
    pub structure_particles: StructureParticles,
    /// Per-particle distance bounds of the exact-surface contact (derived state).
    pub structure_contact: StructureContact,
    pub ice_contact: IceContact,
    /// Reference positions of the ice particles (m).
    pub xref: [Vec<Real>; 3],
    /// Current positions (m), refreshed each step.
    pub pos: [Vec<Real>; 3],
    /// How far each block of particles has moved (a bound), for the contact searches' skips.
    pub motion: MotionBound,
    pub dt: f64,
    pub stable_dt: f64,
    pub step: u64,
    pub time: f64,
    /// Ice load on the structure from the last step (N), world axes.
    pub load: [f64; 3],
    /// Its moment about the structure's origin (N·m, world axes; `analysis::load_moment`),
    /// from the contacts `record_panels` reads; NaN for a step that did not read them.
    pub moment: [f64; 3],
    /// Wall time spent in each part of the step (s), accumulated.
    pub timings: StepTimings,
    /// Broken-bond share per particle, for the water drag (None without drag).
    pub exposure: Option<forces::Exposure>,
    /// The intact sheet and its wet bottom faces, for the hydrostatic buoyancy (None with Eq. 9).
    pub water_faces: Option<forces::WaterFaces>,
    /// The water's added mass under the intact sheet (`water.added_mass_factor`; None
    /// without it).
    pub added_mass: Option<forces::AddedMass>,
    /// The last step's second half kick has not been applied yet
    /// ([`Simulation::step_deferring_kick`]): `ice.v` is the mid-step velocity until
    /// [`Simulation::finish_kick`] or the next step.
    kick_pending: bool,
    /// Energy the bonds the kernel broke so far held when they broke (J), tallied each step
    /// ([`PdBody::broken_bond_energy`]); NaN after a resume from a checkpoint of format 1,
    /// which did not carry it.
    pub fracture_j: f64,
    /// Energy the non-conservative forces took from the ice so far, tallied each step; NaN
    /// after a resume from a checkpoint of format 1, 2 or 3, which did not carry it (all of it).
    pub dissipated: Dissipated,
    /// The hull panels of `hull_panels.csv` (`run.panel_sides_m`, `analysis::panels`).
    pub panels: HullPanels,
    /// Whether a step reads its contact forces into `panel_loads`: on from `new`, since a run
    /// reads the panels at every step (so the benchmarks time what a run does).
    pub record_panels: bool,
    /// The most loaded panel of each size at the last step with `record_panels`.
    pub panel_loads: Vec<PanelLoad>,
}

/// Energy the forces without a potential took from the ice since the start of the run (J,
/// positive when dissipated): each step's power at the velocities the forces were computed
/// from, times the step ([`forces::WaterPower`], [`contact::HullPower`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct Dissipated {
    /// Quadratic water drag on broken ice (`water.drag_coefficient`).
    pub water_drag_j: f64,
    /// Linear water damping (`water.damping_per_s`).
    pub water_damping_j: f64,
    /// Crushing ice against the structure: pushing it past the knee of the wall force, at the
    /// crushing cap (`contact.crushing_pressure_pa`) or inside the surface
    /// ([`contact::HullPower::crushing_w`]).
    pub hull_crushing_j: f64,
    /// Coulomb friction at the structure (`contact.friction`).
    pub hull_friction_j: f64,
    /// The structure's rebound limit (`contact.exit_speed_m_s`).
    pub hull_rebound_j: f64,
    /// The structure's work on the ice particles held by the fixed edges (`ice.fixed_edges`),
    /// which cannot give way: a boundary, not ice; non-zero only once the structure reaches a
    /// held edge ([`contact::HullPower::held_w`]).
    pub fixed_edges_j: f64,
    /// The kinetic energy of the water's added mass that pieces breaking off the intact sheet
    /// left behind (`water.added_mass_factor`; [`forces::AddedMass::shed_energy`]).
    pub added_mass_shed_j: f64,
    /// Coulomb friction between ice particles in contact (`contact.ice_friction`).
    pub ice_friction_j: f64,
}

impl Dissipated {
    const UNKNOWN: Dissipated = Dissipated {
        water_drag_j: f64::NAN,
        water_damping_j: f64::NAN,
        hull_crushing_j: f64::NAN,
        hull_friction_j: f64::NAN,
        hull_rebound_j: f64::NAN,
        fixed_edges_j: f64::NAN,
        added_mass_shed_j: f64::NAN,
        ice_friction_j: f64::NAN,
    };

    /// The sum of the eight.
    pub fn total_j(&self) -> f64 {
        self.water_drag_j
            + self.water_damping_j
            + self.hull_crushing_j
            + self.hull_friction_j
            + self.hull_rebound_j
            + self.fixed_edges_j
            + self.added_mass_shed_j
            + self.ice_friction_j
    }

    /// The five of checkpoint format 3, then the one format 4 added, then format 5's (format 9's
    /// ice–ice friction comes at the payload's end).
    fn fields_mut(&mut self) -> [&mut f64; 7] {
        [
            &mut self.water_drag_j,
            &mut self.water_damping_j,
            &mut self.hull_crushing_j,
            &mut self.hull_friction_j,
            &mut self.hull_rebound_j,
            &mut self.fixed_edges_j,
            &mut self.added_mass_shed_j,
        ]
    }
}

/// Where the work of the structure on the ice went (J), from the start of the run
/// ([`Simulation::energy_budget`]).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct EnergyBudget {
    /// Work of the contact force of the structure on the ice, Σ −F·v_structure Δt.
    pub structure_work_j: f64,
    /// Kinetic energy of the ice.
    pub kinetic_j: f64,
    /// Kinetic energy of the water's added mass under the intact sheet
    /// ([`forces::AddedMass`]); 0 without it. A piece that breaks off the sheet leaves its
    /// share behind, tallied as [`Dissipated::added_mass_shed_j`].
    pub water_kinetic_j: f64,
    /// Elastic energy held by the intact bonds.
    pub bond_elastic_j: f64,
    /// Elastic energy the bonds held when they broke: the fracture energy of the model.
    /// None when not known (a run resumed from a checkpoint of format 1).
    pub fracture_j: Option<f64>,
    /// Potential energy of gravity and buoyancy relative to the start
    /// ([`forces::water_potential_energy`]).
    pub water_potential_j: f64,
    /// Elastic energy the structure–ice contact holds now, the potential of its wall force up
    /// to the knee where crushing begins ([`contact::structure_contact_energy`]). None for the
    /// surface-particle wall.
    pub structure_contact_j: Option<f64>,
    /// Elastic energy the ice–ice contacts hold now (fragments pressed together, broken
    /// bonds' ends pushed into each other; [`contact::ice_contact_energy`]).
    pub ice_contact_j: f64,
    /// What water drag and damping, crushing, hull friction and the rebound limit took, and the
    /// structure's work on the fixed edges ([`Dissipated`]); None when not known (a run resumed
    /// from a checkpoint of format 1, 2 or 3).
    #[serde(flatten)]
    pub dissipated: Option<Dissipated>,
    /// The rest, W − K − K_water − U_bonds − E_fracture − U_water − U_contact − U_ice_contact −
    /// dissipated: the jumps of the water's law (fragments leaving the
    /// hydrostatic sheet), what the surface-particle hull makes (its force is not a gradient,
    /// and its contact energy is not counted) and the integration error. A few per cent of W
    /// on a cylinder breaking a sheet, with every force conservative and with drag, damping,
    /// friction, the cap and the rebound limit on (`tests/energy_budget.rs`). None when a term
    /// is not known.
    pub remainder_j: Option<f64>,
}

/// Accumulated wall time of the parts of a step (s).
#[derive(Clone, Copy, Debug, Default, serde::Serialize)]
pub struct StepTimings {
    pub integrate_s: f64,
    pub bonds_s: f64,
    pub body_forces_s: f64,
    pub structure_contact_s: f64,
    pub ice_contact_s: f64,
}

impl StepTimings {
    /// The time spent in each part between `earlier` and these timings.
    pub fn since(&self, earlier: &StepTimings) -> StepTimings {
        StepTimings {
            integrate_s: self.integrate_s - earlier.integrate_s,
            bonds_s: self.bonds_s - earlier.bonds_s,
            body_forces_s: self.body_forces_s - earlier.body_forces_s,
            structure_contact_s: self.structure_contact_s - earlier.structure_contact_s,
            ice_contact_s: self.ice_contact_s - earlier.ice_contact_s,
        }
    }
}

/// What `Simulation::resolve` reports before running (used by `icepd check`).
#[derive(Clone, Debug, serde::Serialize)]
pub struct Resolved {
    pub particles: usize,
    pub lattice: [usize; 3],
    pub dx_m: f64,
    pub horizon_m: f64,
    pub bonds: u64,
    pub structure_particles: usize,
    pub dt_s: f64,
    pub stable_dt_s: f64,
    pub steps: u64,
    pub speed_m_per_s: f64,
    pub memory_estimate_bytes: u64,
    pub fixed_particles: usize,
    pub structure_start_x_m: f64,
    /// When the structure first comes within contact range of the ice (s),
    /// [`Simulation::reaches_ice_at_s`].
    pub reaches_ice_at_s: f64,
    /// How near the structure comes to each fixed edge zone (`ice.fixed_edges`).
    pub fixed_edge_clearance: Vec<EdgeClearance>,
    /// The sheet's characteristic length l = (D/ρ_w g)^¼ (m), the scale over which it bends;
    /// `water.added_mass_factor` is L/l.
    pub characteristic_length_m: f64,
    /// The water's added mass under the intact sheet per unit area (kg/m²), 0 without it,
    /// against the ice's own ρ_i h.
    pub added_mass_kg_per_m2: f64,
    /// The floes cut into the sheet before the first step (`ice.floes`); absent for level ice.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub floes: Option<crate::floes::FloeField>,
}

/// The gap between the structure and one fixed edge zone (the `ice.boundary_layers` held
/// particles along an edge). Fixed ice does not give way, so a structure that comes near
/// it meets a confined sheet (`docs/validation.md`, "The sheet's edges"), and one that
/// reaches it meets a wall.
#[derive(Clone, Debug, serde::Serialize)]
pub struct EdgeClearance {
    pub edge: Edge,
    /// The least distance over the run from the structure's surface to the centres of the
    /// zone's innermost particles (m); negative when the structure reaches into the zone.
    pub clearance_m: f64,
    /// When the structure first reaches a centre of those particles (s), if it does.
    pub reached_at_s: Option<f64>,
    /// The structure–ice contact range R = 2 r_sh (m): closer than this, the structure
    /// pushes on the held particles.
    pub contact_range_m: f64,
    /// When the structure first comes within `contact_range_m` of them (s), if it does.
    pub in_contact_at_s: Option<f64>,
}

#[derive(Debug, thiserror::Error)]
pub enum SimError {
    #[error("{0}")]
    Input(String),
    #[error("output: {0}")]
    Output(#[from] output::OutputError),
    #[error("i/o: {0}")]
    Io(#[from] std::io::Error),
    #[error("checkpoint: {0}")]
    Checkpoint(#[from] CheckpointError),
    /// A numerical blow-up (boxed: it carries a full diagnostic).
    #[error("{0}")]
    BlowUp(Box<BlowUp>),
}

/// Diagnostic of a blow-up: when, where, which quantity, the likely cause, and what was kept.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("the run blew up at step {step} (t = {time:.6} s) at {particle}: {quantity}: {what}; likely cause: {cause}; {kept}")]
pub struct BlowUp {
    pub step: u64,
    pub time: f64,
    /// The particle (index, lattice coordinates, reference position) or "the structure load".
    pub particle: String,
    pub quantity: String,
    pub what: String,
    pub cause: String,
    /// Which checkpoint was kept.
    pub kept: String,
}

impl Simulation {
    pub fn new(scenario: &Scenario) -> Result<Self, SimError> {
        scenario
            .validate()
            .map_err(|e| SimError::Input(e.to_string()))?;
        let s = scenario;
        let dx = s.dx();
        let [nx, ny, nz] = s.lattice_dims();
        let draft = forces::floating_draft(s.ice.thickness_m, s.ice.density_kg_m3, &s.water);
        let origin = [0.0, -0.5 * ny as f64 * dx, -draft];
        let lattice = Lattice::new([nx, ny, nz], dx, origin);
        let pmb = Pmb {
            youngs_modulus: s.ice.youngs_modulus_pa,
            density: s.ice.density_kg_m3,
            s0_tension: s.ice.s0_tension(),
            s0_compression: s.ice.s0_compression(),
            horizon: s.ice.horizon_ratio * dx,
        };
        let mut ice = PdBody::new(
            lattice.clone(),
            pmb,
            s.ice.partial_volume,
            s.ice.surface_correction,
        );
        // Broken ice: the floes cut before anything reads the bonds (the water's sheet, the
        // drag's exposure). A resume restores the bonds from the checkpoint over these.
        let floe_field = s
            .ice
            .floes
            .as_ref()
            .map(|f| crate::floes::cut_floes(&mut ice, f));
        let n = lattice.len();
        let mut bc = BoundaryGroups::free(n);
        let b = s.ice.boundary_layers;
        let edges = s.ice.fixed_edges.clone();
        let l2 = lattice.clone();
        bc.add(Boundary::Fixed, |i| {
            let [ix, iy, _] = l2.coords(i);
            edges.iter().any(|e| match e {
                Edge::XMinus => ix < b,
                Edge::XPlus => ix >= nx - b,
                Edge::YMinus => iy < b,
                Edge::YPlus => iy >= ny - b,
            })
        });
        let mut xref = [vec![0.0; n], vec![0.0; n], vec![0.0; n]];
        for i in 0..n {
            let p = lattice.position(i);
            for k in 0..3 {
                xref[k][i] = p[k] as Real;
            }
        }
        let shape: Shape = s
            .structure
            .shape
            .build()
            .map_err(|e| SimError::Input(format!("structure.shape.{}", e)))?;
        let speed = s.speed_m_per_s();
        let spacing = s
            .structure
            .particle_spacing_m
            .unwrap_or(crate::bodies::DEFAULT_SPACING_OVER_DX * dx);
        let points = shape.surface_points(spacing);
        let range = 2.0 * s.contact.radius_factor * dx;
        // Each surface particle stands for a patch spacing² of a shell one dx thick, so the
        // contact stiffness of the hull does not depend on the chosen spacing.
        // One exact distance per particle (~10 µs on a bow): in parallel, in order.
        let normals: Vec<DVec3> = points
            .par_iter()
            .map(|p| shape.outward_normal(*p))
            .collect();
        let mut structure_particles =
            StructureParticles::new(points, normals, spacing * spacing * dx, range);
        if s.contact.structure_model == contact::StructureModel::Surface {
            structure_particles.occupy_wall_zone(&shape, range);
        }
        // The fixed edges' particles cannot give way: the energy budget books what the
        // structure does to them apart.
        structure_particles.set_held(bc.group.iter().map(|&g| g != 0).collect());
        // Place the structure so that its particles clear the ice box by start_gap + contact
        // range: the foremost structure particle within the box's y–z extent (grown by the
        // margin) sits that far behind the ice edge x = 0.
        let ext = lattice.extent();
        let box_min = DVec3::new(origin[0], origin[1], origin[2]);
        let box_max = box_min + DVec3::new(ext[0], ext[1], ext[2]);
        let margin = s.structure.start_gap_m + range;
        let y0 = s.structure.track_offset_m;
        let front = structure_particles
            .points
            .iter()
            .filter(|q| {
                q.y + y0 >= box_min.y - margin
                    && q.y + y0 <= box_max.y + margin
                    && q.z >= box_min.z - margin
                    && q.z <= box_max.z + margin
            })
            .map(|q| q.x)
            .fold(f64::NEG_INFINITY, f64::max);
        if !front.is_finite() {
            return Err(SimError::Input(
                "structure: no part of it is at the height and across the width of the ice sheet, so it would never touch the ice".into(),
            ));
        }
        let lo = box_min.x - margin - front;
        let structure = RigidBody::new(shape, DVec3::new(lo, y0, 0.0), DVec3::new(speed, 0.0, 0.0));
        // The placement above keeps the structure's particles clear of the ice; this checks the
        // solid shape itself, so no scenario can start with the structure inside the ice.
        if !structure.starts_clear_of(box_min, box_max, 0.0) {
            return Err(SimError::Input(format!(
                "structure: starts inside the ice (origin x = {lo:.3} m, ice edge x = {:.3} m); increase structure.start_gap_m",
                box_min.x
            )));
        }
        if s.contact.ice_ice && s.contact.ice_friction == 0.0 {
            // Broken nearest-neighbour bonds' contact in the bond kernel (where it is AVX-512).
            // Not with ice–ice friction, which reads the velocities: the contact list then
            // holds those pairs too, as it does with the portable kernel.
            ice.set_kernel_contact(Some(crate::bonds::KernelContact {
                k_sh: s.contact.stiffness_factor * ice.micro_modulus * ice.lattice.volume(),
                range: contact::ice_ice_range(&s.contact, dx, ice.pmb.s0_compression),
            }));
        }
        let stiff = contact::contact_stiffness(ice.micro_modulus, dx, &s.contact);
        let stable_dt = ice.stable_time_step(stiff);
        let dt = s.run.dt_s.unwrap_or(s.run.safety * stable_dt);
        // A compliant structure's oscillation must be resolved too (100 steps a period).
        let dt = match &s.structure.mount {
            Some(m) => dt.min(m.max_time_step_s()),
            None => dt,
        };
        // Extreme but individually valid inputs can still make the step degenerate; refuse a
        // run that could not finish rather than loop for ever.
        let steps = s.run.duration_s / dt;
        if !(stable_dt.is_finite() && stable_dt > 0.0 && steps < 1e12) {
            return Err(SimError::Input(format!(
                "run: time step {dt:e} s (stable limit {stable_dt:e} s) gives {steps:e} steps for run.duration_s = {}: at most 10¹² steps",
                s.run.duration_s
            )));
        }
        if dt > s.run.duration_s {
            return Err(SimError::Input(format!(
                "run.duration_s = {}: shorter than one time step ({dt:e} s); check the units of the inputs (ice.youngs_modulus_pa is in Pa)",
                s.run.duration_s
            )));
        }
        if s.run.load_every as f64 > steps {
            return Err(SimError::Input(format!(
                "run.load_every = {}: more than the run's {} steps, so no load would be recorded",
                s.run.load_every,
                steps.ceil()
            )));
        }
        // The damping is explicit: past one e-folding per step it overshoots and then diverges.
        if s.water.damping_per_s * dt >= 1.0 {
            return Err(SimError::Input(format!(
                "water.damping_per_s = {}: damping × time step = {:.3} must be < 1 (at dt = {dt:e} s: below {:.4e} /s)",
                s.water.damping_per_s,
                s.water.damping_per_s * dt,
                1.0 / dt
            )));
        }
        let pos = xref.clone();
        // Each surface particle stands for spacing² of hull (as in the contact).
        let panels = HullPanels::new(
            &structure_particles.points,
            spacing * spacing,
            &s.panel_sides(),
        );
        let exposure = (s.water.drag_coefficient > 0.0).then(|| forces::Exposure::new(&ice));
        let water_faces = (s.water.buoyancy == forces::Buoyancy::Hydrostatic).then(|| {
            let fixed = (0..n).filter(|&i| bc.group[i] != 0).collect();
            forces::WaterFaces::new(&ice, fixed)
        });
        Ok(Simulation {
            // Resolved, so scenario.resolved.toml records the critical stretches in use.
            scenario: s.resolved(),
            ice_contact: IceContact::new(n),
            structure_contact: StructureContact::new(n),
            ice,
            bc,
            structure,
            mount: s.structure.mount.as_ref().map(Mount::new),
            floe_field,
            structure_particles,
            xref,
            pos,
            motion: MotionBound::new(n),
            dt,
            stable_dt,
            step: 0,
            time: 0.0,
            load: [0.0; 3],
            moment: [0.0; 3],
            timings: StepTimings::default(),
            exposure,
            water_faces,
            added_mass: forces::AddedMass::new(
                &s.water,
                s.ice.thickness_m,
                s.ice.youngs_modulus_pa,
                s.ice.density_kg_m3,
            ),
            kick_pending: false,
            fracture_j: 0.0,
            dissipated: Dissipated::default(),
            panels,
            record_panels: true,
            panel_loads: Vec::new(),
        })
    }

    /// Steps between searches for the intact sheet (hydrostatic buoyancy).
    fn sheet_every(&self) -> u64 {
        ((self.scenario.water.sheet_interval_s / self.dt).round() as u64).max(1)
    }

    /// When the structure first comes within contact range of an ice particle (s), sailing
    /// from its start at its speed, found from the sheet's front column (for each y and z the
    /// first particle the structure can reach): by its exact surface
    /// (`contact.structure_model = "surface"`, sphere tracing each particle's path relative to
    /// the body) or by its surface particles (`"particles"`). At least about
    /// `structure.start_gap_m` over the speed; later on a slope, whose foremost part passes
    /// under or over the sheet. Infinite if the structure passes the sheet by.
    pub fn reaches_ice_at_s(&self) -> f64 {
        let dx = self.scenario.dx();
        let range = 2.0 * self.scenario.contact.radius_factor * dx;
        let n = self.ice.len();
        let x_at = |i: usize| self.pos[0][i] as f64;
        let x_front = (0..n).map(x_at).fold(f64::INFINITY, f64::min);
        let front: Vec<DVec3> = (0..n)
            .filter(|&i| x_at(i) <= x_front + 0.5 * dx)
            .map(|i| DVec3::new(x_at(i), self.pos[1][i] as f64, self.pos[2][i] as f64))
            .collect();
        let body = &self.structure;
        let v = body.velocity.x;
        match self.scenario.contact.structure_model {
            contact::StructureModel::Surface => {
                // Past this the structure has passed the sheet's front column by.
                let (lo, _) = body.bounding_box_at(0.0);
                let t_max = (x_front + range - lo.x) / v;
                front
                    .par_iter()
                    .map(|p| {
                        // The distance is 1-Lipschitz, so stepping by it never passes the
                        // offset surface d = range.
                        let mut t = 0.0;
                        for _ in 0..200 {
                            let gap = body.signed_distance_at(*p, t) - range;
                            if gap <= 1e-6 * dx {
                                return t;
                            }
                            t += gap / v;
                            if t > t_max {
                                break;
                            }
                        }
                        f64::INFINITY
                    })
                    .reduce(|| f64::INFINITY, f64::min)
            }
            contact::StructureModel::Particles => self
                .structure_particles
                .points
                .par_iter()
                .map(|q| {
                    let q = *q + body.position;
                    front
                        .iter()
                        .filter_map(|p| {
                            let lateral = (p.y - q.y).powi(2) + (p.z - q.z).powi(2);
                            (lateral < range * range)
                                .then(|| (p.x - q.x - (range * range - lateral).sqrt()) / v)
                        })
                        .fold(f64::INFINITY, f64::min)
                })
                .reduce(|| f64::INFINITY, f64::min)
                .max(0.0),
        }
    }

    pub fn resolved(&self) -> Resolved {
        let n = self.ice.len();
        let steps = (self.scenario.run.duration_s / self.dt).ceil() as u64;
        let bonds = self.ice.bond_count_initial();
        let mem = memory_estimate(&self.scenario);
        Resolved {
            particles: n,
            lattice: [
                self.ice.lattice.nx,
                self.ice.lattice.ny,
                self.ice.lattice.nz,
            ],
            dx_m: self.ice.lattice.dx,
            horizon_m: self.ice.pmb.horizon,
            bonds,
            structure_particles: self.structure_particles.points.len(),
            dt_s: self.dt,
            stable_dt_s: self.stable_dt,
            steps,
            speed_m_per_s: self.structure.velocity.x,
            memory_estimate_bytes: mem,
            fixed_particles: self.bc.group.iter().filter(|g| **g != 0).count(),
            structure_start_x_m: self.structure.position.x,
            reaches_ice_at_s: self.reaches_ice_at_s(),
            fixed_edge_clearance: self.fixed_edge_clearance(),
            characteristic_length_m: forces::characteristic_length(
                self.ice.pmb.youngs_modulus,
                self.scenario.ice.thickness_m,
                &self.scenario.water,
            ),
            added_mass_kg_per_m2: self
                .added_mass
                .map_or(0.0, |a| self.scenario.water.density * a.length),
            floes: self.floe_field,
        }
    }

    /// [`EdgeClearance`] of each fixed edge over the run: the structure's signed distance
    /// from the particles of the zone's inner face (the first held layer), sampled each time
    /// the structure has moved one dx.
    fn fixed_edge_clearance(&self) -> Vec<EdgeClearance> {
        let l = &self.ice.lattice;
        let b = self.scenario.ice.boundary_layers;
        let (nx, ny, nz) = (l.nx, l.ny, l.nz);
        let duration = self.scenario.run.duration_s;
        let travel = self.structure.velocity.length() * duration;
        let samples = (travel / l.dx).ceil().clamp(1.0, 1e5) as usize;
        let times: Vec<f64> = (0..=samples)
            .map(|k| duration * k as f64 / samples as f64)
            .collect();
        let point = |ix: usize, iy: usize, iz: usize| DVec3::from(l.position(l.index(ix, iy, iz)));
        let contact_range_m = 2.0 * self.scenario.contact.radius_factor * l.dx;
        // With no held layers a listed edge holds nothing.
        let held = if b == 0 {
            &[][..]
        } else {
            &self.scenario.ice.fixed_edges[..]
        };
        held.iter()
            .map(|&edge| {
                // The inner face of the zone: its particles, as (ix, iy) of each column.
                let face: Vec<(usize, usize)> = match edge {
                    Edge::XPlus => (0..ny).map(|iy| (nx - b, iy)).collect(),
                    Edge::XMinus => (0..ny).map(|iy| (b - 1, iy)).collect(),
                    Edge::YPlus => (0..nx).map(|ix| (ix, ny - b)).collect(),
                    Edge::YMinus => (0..nx).map(|ix| (ix, b - 1)).collect(),
                };
                let points: Vec<DVec3> = face
                    .iter()
                    .flat_map(|&(ix, iy)| (0..nz).map(move |iz| point(ix, iy, iz)))
                    .collect();
                let gaps: Vec<f64> = times
                    .par_iter()
                    .map(|&t| least_signed_distance(&self.structure, &points, t))
                    .collect();
                let clearance_m = gaps.iter().copied().fold(f64::INFINITY, f64::min);
                let first_within = |d: f64| {
                    times
                        .iter()
                        .zip(&gaps)
                        .find(|(_, g)| **g <= d)
                        .map(|(t, _)| *t)
                };
                EdgeClearance {
                    edge,
                    clearance_m,
                    reached_at_s: first_within(0.0),
                    contact_range_m,
                    in_contact_at_s: first_within(contact_range_m),
                }
            })
            .collect()
    }

    /// One velocity-Verlet step of ice and structure; returns the ice load on the structure.
    pub fn step(&mut self) -> [f64; 3] {
        let load = self.step_deferring_kick();
        self.finish_kick();
        load
    }

    /// [`Simulation::step`] without its last half kick, which the next step applies in its
    /// first pass over the particles (one pass less, the same results bit for bit). Until
    /// then `ice.v` holds the mid-step velocities: call [`Simulation::finish_kick`] before
    /// reading velocities, energies or writing a checkpoint.
    pub fn step_deferring_kick(&mut self) -> [f64; 3] {
        let dt = self.dt;
        let t0 = Instant::now();
        // The drift also writes the current positions x + u and the motion bound.
        integrator::kick_drift_tracked(
            &mut self.ice,
            &self.bc,
            dt,
            &self.xref,
            &mut self.pos,
            &mut self.motion,
            std::mem::take(&mut self.kick_pending),
        );
        self.time += dt;
        self.step += 1;
        if let Some(m) = &mut self.mount {
            m.drift(dt);
        }
        let t1 = Instant::now();
        let broken_before = self.ice.broken_pairs.len();
        self.ice.compute_bond_forces();
        self.fracture_j += self.ice.broken_bond_energy(broken_before);
        let t2 = Instant::now();
        let every = self.sheet_every();
        if let Some(w) = &mut self.water_faces {
            w.take_broken(&self.ice);
            if self.step.is_multiple_of(every) {
                let change = w.find_sheet(&self.ice);
                if let Some(a) = &self.added_mass {
                    self.dissipated.added_mass_shed_j += a.shed_energy(&self.ice, &change);
                }
            }
        }
        if let Some(e) = &mut self.exposure {
            e.update(&self.ice);
        }
        let water = forces::add_water_forces(
            &mut self.ice,
            &self.xref[2],
            &self.scenario.water,
            self.water_faces.as_ref(),
            self.exposure.as_ref().map(|e| e.share.as_slice()),
            dt,
        );
        let t3 = Instant::now();
        let (t4, t5) = self.contact_forces();
        if let Some(m) = &mut self.mount {
            m.kick(self.load, dt);
        }
        // Last: the added mass turns the sheet's forces into its accelerations.
        if let (Some(a), Some(w)) = (&self.added_mass, &self.water_faces) {
            a.apply(&mut self.ice, w);
        }
        let t6 = Instant::now();
        let hull = self.structure_contact.power;
        let d = &mut self.dissipated;
        d.water_drag_j += water.drag_w * dt;
        d.water_damping_j += water.damping_w * dt;
        d.hull_crushing_j += hull.crushing_w * dt;
        d.hull_friction_j += hull.friction_w * dt;
        d.hull_rebound_j += hull.rebound_w * dt;
        d.fixed_edges_j += hull.held_w * dt;
        if self.scenario.contact.ice_ice {
            d.ice_friction_j += self.ice_contact.friction_w * dt;
        }
        self.kick_pending = true;
        let tm = &mut self.timings;
        tm.integrate_s += (t1 - t0).as_secs_f64();
        tm.bonds_s += (t2 - t1).as_secs_f64();
        tm.body_forces_s += (t3 - t2 + (t6 - t5)).as_secs_f64();
        tm.structure_contact_s += (t4 - t3).as_secs_f64();
        tm.ice_contact_s += (t5 - t4).as_secs_f64();
        self.load
    }

    /// Applies the half kick a [`Simulation::step_deferring_kick`] left pending (none: nothing).
    pub fn finish_kick(&mut self) {
        if std::mem::take(&mut self.kick_pending) {
            let t0 = Instant::now();
            integrator::kick(&mut self.ice, &self.bc, self.dt);
            self.timings.integrate_s += t0.elapsed().as_secs_f64();
        }
    }

    /// The energy budget at the current state, given the structure's work so far (the run
    /// loop sums it). Reads the velocities: call it with no half kick pending. Its bond sum
    /// costs about one serial pass over the bonds.
    pub fn energy_budget(&self, structure_work_j: f64) -> EnergyBudget {
        assert!(
            !self.kick_pending,
            "energy_budget with a half kick pending: call finish_kick first"
        );
        let kinetic_j = self.ice.kinetic_energy();
        let water_kinetic_j = match (&self.added_mass, &self.water_faces) {
            (Some(a), Some(w)) => a.kinetic_energy(&self.ice, w),
            _ => 0.0,
        };
        let bond_elastic_j = self.ice.elastic_energy();
        let water_potential_j = forces::water_potential_energy(
            &self.ice,
            &self.xref[2],
            &self.scenario.water,
            self.water_faces.as_ref(),
        );
        let fracture_j = self.fracture_j.is_finite().then_some(self.fracture_j);
        let d = self.dissipated;
        let dissipated = d.total_j().is_finite().then_some(d);
        let structure_contact_j = contact::structure_contact_energy(
            &self.ice,
            &self.pos,
            &self.structure_particles,
            Some(&self.structure.shape),
            self.structure_origin(),
            &self.scenario.contact,
        );
        let ice_contact_j =
            contact::ice_contact_energy(&self.ice, &self.pos, &self.scenario.contact);
        EnergyBudget {
            structure_work_j,
            kinetic_j,
            water_kinetic_j,
            bond_elastic_j,
            fracture_j,
            water_potential_j,
            structure_contact_j,
            ice_contact_j,
            dissipated,
            remainder_j: fracture_j.zip(dissipated).map(|(f, d)| {
                structure_work_j
                    - kinetic_j
                    - water_kinetic_j
                    - bond_elastic_j
                    - f
                    - water_potential_j
                    - structure_contact_j.unwrap_or(0.0)
                    - ice_contact_j
                    - d.total_j()
            }),
        }
    }

    /// Where the structure's body origin is now (m): the prescribed motion, plus the offset
    /// on its mount.
    pub fn structure_origin(&self) -> DVec3 {
        let carriage = self.structure.origin_at(self.time);
        match &self.mount {
            Some(m) => carriage + m.offset,
            None => carriage,
        }
    }

    /// The structure's velocity now (m/s): the prescribed one, plus its velocity on its mount
    /// (the half-step velocity during a step's contact, the step's end one after).
    pub fn structure_velocity(&self) -> DVec3 {
        match &self.mount {
            Some(m) => self.structure.velocity + m.velocity,
            None => self.structure.velocity,
        }
    }

    /// A bound on the length of the structure's path since t = 0 (m), growing with time: the
    /// prescribed travel plus the path run on the mount (the contact's skips rely on it).
    pub fn structure_travel(&self) -> f64 {
        let carriage = self.structure.velocity.length() * self.time;
        match &self.mount {
            Some(m) => carriage + m.path_m,
            None => carriage,
        }
    }

    /// Whether a half kick is pending ([`Simulation::step_deferring_kick`]).
    pub fn kick_pending(&self) -> bool {
        self.kick_pending
    }

    /// Adds the ice–ice and the structure–ice (Eq. 10–11, sets `self.load`) contact forces at
    /// the current positions; returns the instants after each (structure, then ice–ice, as the
    /// timings count them). Ice–ice first: the hull's rebound limit
    /// (`contact.exit_speed_m_s`) counts every other force on a particle, so that ice pressed
    /// against the hull by the rubble behind it is held by the full wall force.
    pub fn contact_forces(&mut self) -> (Instant, Instant) {
        let dt = self.dt;
        let t_start = Instant::now();
        if self.scenario.contact.ice_ice {
            self.ice_contact.apply(
                &mut self.ice,
                &self.pos,
                &self.scenario.contact,
                Some(&self.motion),
                dt,
            );
        }
        let t_ice = Instant::now();
        let origin = self.structure_origin();
        let (travel, velocity) = (self.structure_travel(), self.structure_velocity());
        self.structure_contact.record = self.record_panels;
        self.load = self.structure_contact.apply(
            &mut self.ice,
            &self.pos,
            Some(&self.motion),
            &self.structure_particles,
            Some(&self.structure.shape),
            origin,
            travel,
            contact::Sliding { velocity, dt },
            &self.scenario.contact,
        );
        if self.record_panels {
            let contacts = self.contacts_in_structure_frame();
            self.moment = analysis::load_moment(&contacts).to_array();
            self.panel_loads = self.panels.loads(&contacts);
        } else {
            self.moment = [f64::NAN; 3];
        }
        let t_end = Instant::now();
        // (t4, t5) with t4 − t3 the structure's share and t5 − t4 the ice–ice share.
        let structure = t_end - t_ice;
        (t_start + structure, t_end)
    }

    /// The structure contact just applied: the force of each ice particle in contact on the
    /// structure (those Eq. 11 sums), at the point where it acts relative to the structure's
    /// origin ([`contact::ContactForce::point`]), in particle order. The hull panels and the
    /// load's moment are read from it.
    fn contacts_in_structure_frame(&self) -> Vec<(DVec3, DVec3)> {
        self.structure_contact
            .recorded
            .iter()
            .map(|c| (c.point, c.force))
            .collect()
    }

    /// Lindqvist's resistance for this scenario's ship, ice and speed (no submersion term);
    /// None unless the structure is a ship bow and the formula applies (it needs g > 0).
    pub fn lindqvist_resistance(&self) -> Option<f64> {
        (is_ship(&self.scenario) && lindqvist_input(&self.scenario).validate().is_ok())
            .then(|| lindqvist_resistance(&self.scenario))
    }
}

/// Estimated peak memory of a run of `s` (bytes), from the scenario alone, before anything is
/// allocated (so a run too large for the machine is refused in a second, not after minutes of
/// swapping): particle fields, bond bits, the structure, snapshot buffers and a fixed part for
/// the program itself. Broken bonds add 8 bytes each as the run goes (not included).
pub fn memory_estimate(s: &Scenario) -> u64 {
    let n = s.particle_count();
    let [nx, ny, nz] = s.lattice_dims();
    let dx = s.dx();
    let offsets = crate::lattice::Stencil::new(dx, s.ice.horizon_ratio * dx, s.ice.partial_volume)
        .half
        .len() as u64;
    let real = std::mem::size_of::<Real>() as u64;
    // Bond bits: one bit per (offset, particle), rows padded to whole 64-bit words.
    let bond_bits = offsets
        .saturating_mul(ny as u64 * nz as u64)
        .saturating_mul(nx.div_ceil(64) as u64 * 8);
    // Per particle: corr, u, v, force, xref, pos and the contact's built_at (7 × 3 Reals);
    // damage flag, boundary group, cell-list entry and key (10 bytes); and the buffers of a
    // snapshot (damage, fragment ids, f32 positions, displacements, velocities, the image
    // coordinates and the f64 damage sums: about 100 bytes).
    let per_particle = 21 * real + 10 + 100;
    // Structure: body-frame points and normals (2 × 24 bytes) and its cell list.
    let structure = (s.structure_particle_estimate().min(1e15) as u64).saturating_mul(56);
    const PROGRAM: u64 = 64 << 20;
    n.saturating_mul(per_particle)
        .saturating_add(bond_bits)
        .saturating_add(structure)
        .saturating_add(PROGRAM)
}

/// Whether the structure is a ship bow: the ship formulas (Lindqvist, Riska) and the `[ship]`
/// table apply only then.
pub fn is_ship(s: &Scenario) -> bool {
    matches!(s.structure.shape, crate::bodies::ShapeConfig::ShipBow(_))
}

/// Lindqvist's resistance for a scenario's ship, ice and speed (no submersion term), without
/// building the lattice (sweeps draw the empirical curve between their cases).
pub fn lindqvist_resistance(s: &Scenario) -> f64 {
    lindqvist(&lindqvist_input(s)).r_n
}

/// Lindqvist's input for a scenario's ship, ice and speed (no submersion term).
pub fn lindqvist_input(s: &Scenario) -> LindqvistInput {
    LindqvistInput {
        length_m: s.ship.length_m,
        breadth_m: s.ship.breadth_m,
        draught_m: s.ship.draught_m,
        stem_angle_deg: s.ship.stem_angle_deg,
        waterline_angle_deg: s.ship.waterline_angle_deg,
        thickness_m: s.ice.thickness_m,
        speed_ms: s.speed_m_per_s(),
        flexural_strength_pa: s.ship.flexural_strength_pa,
        youngs_modulus_pa: s.ice.youngs_modulus_pa,
        poisson: s.ship.poisson,
        friction: s.ship.friction,
        rho_ice: s.ice.density_kg_m3,
        rho_water: s.water.density,
        gravity: s.water.gravity,
        with_submersion: false,
        ..LindqvistInput::default()
    }
}

/// Riska's resistance for a scenario's ship (with its `bow_length_m`, default the bow
/// structure's length, and `parallel_length_m`), ice thickness and speed.
pub fn riska_resistance(s: &Scenario) -> f64 {
    let input = RiskaInput {
        length_m: s.ship.length_m,
        breadth_m: s.ship.breadth_m,
        draught_m: s.ship.draught_m,
        bow_length_m: s.ship.bow_length(&s.structure),
        parallel_length_m: s.ship.parallel_length(&s.structure),
        stem_angle_deg: s.ship.stem_angle_deg,
        thickness_m: s.ice.thickness_m,
        speed_ms: s.speed_m_per_s(),
    };
    riska(&input).r_n
}

/// The least signed distance of `structure` at time `t` from `points`: the minimum over all
/// of them, with the exact distance computed only for the points whose distance from the
/// structure's bounding box (a lower bound) is below the least found so far — the same value
/// as the minimum over every point, at fewer exact queries (`icepd check` spent 1.5 s of 5 on
/// paper 5.1's fixed edges).
fn least_signed_distance(structure: &RigidBody, points: &[DVec3], t: f64) -> f64 {
    let (lo, hi) = structure.bounding_box_at(t);
    let mut bounded: Vec<(f64, DVec3)> = points
        .iter()
        .map(|&p| (distance_outside_box(p, lo, hi), p))
        .collect();
    bounded.sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
    let mut least = f64::INFINITY;
    for (bound, p) in bounded {
        if bound >= least {
            break;
        }
        least = least.min(structure.signed_distance_at(p, t));
    }
    least
}

/// The distance of `p` from the box [lo, hi] where `p` lies outside it (a lower bound of a
/// contained body's signed distance), −∞ inside it (where the body's may be negative).
fn distance_outside_box(p: DVec3, lo: DVec3, hi: DVec3) -> f64 {
    let gap = (lo - p).max(p - hi).max(DVec3::ZERO);
    if gap == DVec3::ZERO {
        f64::NEG_INFINITY
    } else {
        gap.length()
    }
}

#[cfg(test)]
mod clearance_tests {
    use super::*;
    use crate::bodies::{ShipBow, ShipBowConfig};

    /// The pruned search gives the plain minimum over every point, bit for bit, for points
    /// all round the paper's bow and inside it, at several times.
    #[test]
    fn least_signed_distance_is_the_minimum_over_every_point() {
        let bow = RigidBody::new(
            Shape::ShipBow(ShipBow::new(&ShipBowConfig::paper()).unwrap()),
            DVec3::new(-20.0, 0.0, 0.0),
            DVec3::new(1.5, 0.0, 0.0),
        );
        // A lattice of points over a box larger than the bow's path: some inside the hull.
        let points: Vec<DVec3> = (0..40)
            .flat_map(|i| (0..30).flat_map(move |j| (0..6).map(move |k| (i, j, k))))
            .map(|(i, j, k)| {
                DVec3::new(
                    -40.0 + 1.37 * i as f64,
                    -16.0 + 1.1 * j as f64,
                    -9.0 + 2.3 * k as f64,
                )
            })
            .collect();
        let mut inside = 0;
        for t in [0.0, 3.3, 7.9, 15.0] {
            let every = points
                .iter()
                .map(|&p| bow.signed_distance_at(p, t))
                .fold(f64::INFINITY, f64::min);
            inside += (every < 0.0) as usize;
            let pruned = least_signed_distance(&bow, &points, t);
            assert_eq!(
                pruned.to_bits(),
                every.to_bits(),
                "t = {t}: {pruned} vs {every}"
            );
            // And for a row of points beside the hull only (all outside its box).
            let beside: Vec<DVec3> = (0..200)
                .map(|i| DVec3::new(-40.0 + 0.125 * i as f64, 12.0, -0.3))
                .collect();
            let every = beside
                .iter()
                .map(|&p| bow.signed_distance_at(p, t))
                .fold(f64::INFINITY, f64::min);
            assert_eq!(
                least_signed_distance(&bow, &beside, t).to_bits(),
                every.to_bits()
            );
        }
        assert!(inside > 0, "some points must lie inside the hull");
    }
}
