//! A rigid structure sailing into a floating level-ice sheet (paper Sections 4–5): one
//! `Simulation` with one `step()`, and a `run()` that writes the results of a scenario.

use crate::analysis;
use crate::bodies::{Geometry, RigidBody, Shape};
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
use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// The state of a level-ice simulation.
pub struct Simulation {
    pub scenario: Scenario,
    pub ice: PdBody,
    pub bc: BoundaryGroups,
    pub structure: RigidBody,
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
    /// Wall time spent in each part of the step (s), accumulated.
    pub timings: StepTimings,
    /// Broken-bond share per particle, for the water drag (None without drag).
    pub exposure: Option<forces::Exposure>,
    /// The intact sheet and its wet bottom faces, for the hydrostatic buoyancy (None with Eq. 9).
    pub water_faces: Option<forces::WaterFaces>,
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
        let normals: Vec<DVec3> = points.iter().map(|p| shape.outward_normal(*p)).collect();
        let structure_particles =
            StructureParticles::new(points, normals, spacing * spacing * dx, range);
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
        if s.contact.ice_ice {
            // Broken nearest-neighbour bonds' contact in the bond kernel (where it is AVX-512).
            ice.set_kernel_contact(Some(crate::bonds::KernelContact {
                k_sh: s.contact.stiffness_factor * ice.micro_modulus * ice.lattice.volume(),
                range: contact::ice_ice_range(&s.contact, dx, ice.pmb.s0_compression),
            }));
        }
        let stiff = contact::contact_stiffness(ice.micro_modulus, dx, &s.contact);
        let stable_dt = ice.stable_time_step(stiff);
        let dt = s.run.dt_s.unwrap_or(s.run.safety * stable_dt);
        // Extreme but individually valid inputs can still make the step degenerate; refuse a
        // run that could not finish rather than loop for ever.
        let steps = s.run.duration_s / dt;
        if !(stable_dt.is_finite() && stable_dt > 0.0 && steps < 1e12) {
            return Err(SimError::Input(format!(
                "run: time step {dt:e} s (stable limit {stable_dt:e} s) gives {steps:e} steps for run.duration_s = {}: at most 10¹² steps",
                s.run.duration_s
            )));
        }
        let pos = xref.clone();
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
            structure_particles,
            xref,
            pos,
            motion: MotionBound::new(n),
            dt,
            stable_dt,
            step: 0,
            time: 0.0,
            load: [0.0; 3],
            timings: StepTimings::default(),
            exposure,
            water_faces,
        })
    }

    /// Steps between searches for the intact sheet (hydrostatic buoyancy).
    fn sheet_every(&self) -> u64 {
        ((self.scenario.water.sheet_interval_s / self.dt).round() as u64).max(1)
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
        }
    }

    /// One velocity-Verlet step of ice and structure; returns the ice load on the structure.
    pub fn step(&mut self) -> [f64; 3] {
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
        );
        self.time += dt;
        self.step += 1;
        let t1 = Instant::now();
        self.ice.compute_bond_forces();
        let t2 = Instant::now();
        let every = self.sheet_every();
        if let Some(w) = &mut self.water_faces {
            w.take_broken(&self.ice);
            if self.step.is_multiple_of(every) {
                w.find_sheet(&self.ice);
            }
        }
        let w = &self.scenario.water;
        forces::add_gravity_buoyancy(&mut self.ice, &self.xref[2], w, self.water_faces.as_ref());
        if let Some(e) = &mut self.exposure {
            e.update(&self.ice);
            let w = &self.scenario.water;
            forces::add_water_drag(&mut self.ice, &self.xref[2], w, &e.share, dt);
        }
        let t3 = Instant::now();
        let (t4, t5) = self.contact_forces();
        integrator::kick(&mut self.ice, &self.bc, dt);
        let t6 = Instant::now();
        let tm = &mut self.timings;
        tm.integrate_s += (t1 - t0).as_secs_f64() + (t6 - t5).as_secs_f64();
        tm.bonds_s += (t2 - t1).as_secs_f64();
        tm.body_forces_s += (t3 - t2).as_secs_f64();
        tm.structure_contact_s += (t4 - t3).as_secs_f64();
        tm.ice_contact_s += (t5 - t4).as_secs_f64();
        self.load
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
            );
        }
        let t_ice = Instant::now();
        let origin = self.structure.origin_at(self.time);
        self.load = self.structure_contact.apply(
            &mut self.ice,
            &self.pos,
            Some(&self.motion),
            &self.structure_particles,
            Some(&self.structure.shape),
            origin,
            self.time,
            self.structure.velocity.length(),
            contact::Sliding {
                velocity: self.structure.velocity,
                dt,
            },
            &self.scenario.contact,
        );
        let t_end = Instant::now();
        // (t4, t5) with t4 − t3 the structure's share and t5 − t4 the ice–ice share.
        let structure = t_end - t_ice;
        (t_start + structure, t_end)
    }

    /// Lindqvist's resistance for this scenario's ship, ice and speed (no submersion term);
    /// None unless the structure is a ship bow.
    pub fn lindqvist_resistance(&self) -> Option<f64> {
        is_ship(&self.scenario).then(|| lindqvist_resistance(&self.scenario))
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
    let input = LindqvistInput {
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
    };
    lindqvist(&input).r_n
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

/// Summary of a run (`summary.json`).
#[derive(Clone, Debug, serde::Serialize)]
pub struct RunSummary {
    pub title: String,
    /// [`crate::PHYSICS_REVISION`] of the code that computed the run.
    pub physics_revision: u32,
    /// Mean longitudinal resistance (N) over the icebreaking window.
    pub mean_resistance_n: f64,
    pub max_resistance_n: f64,
    pub mean_lateral_n: f64,
    pub mean_vertical_n: f64,
    pub max_vertical_n: f64,
    /// Dominant period of the longitudinal load over the window (s).
    pub load_period_s: f64,
    /// Lindqvist's resistance for the `[ship]`, the ice and the speed (N); null unless the
    /// structure is a ship bow.
    pub lindqvist_resistance_n: Option<f64>,
    /// Riska's resistance for the same ship, ice thickness and speed (N); null unless the
    /// structure is a ship bow.
    pub riska_resistance_n: Option<f64>,
    /// The window [start, end] (s): from first contact (+ run.mean_window_start_s) to the end.
    pub mean_window_s: [f64; 2],
    pub mean_window: String,
    /// Mean resistance once the whole waterline breadth is in the ice (N): over
    /// `engaged_window_s`, continuous icebreaking as the empirical formulas assume. None when
    /// the run ends before (fewer than 10 load samples in the window).
    pub mean_resistance_engaged_n: Option<f64>,
    /// Mean vertical load over `engaged_window_s` (N).
    pub mean_vertical_engaged_n: Option<f64>,
    /// [start, end] (s): from first contact plus the structure's waterline entrance length
    /// over its speed (`bodies::Shape::waterline_entrance_m`) to the end of the run.
    pub engaged_window_s: Option<[f64; 2]>,
    pub particles: usize,
    pub bonds: u64,
    pub broken_bonds: u64,
    pub fragments: usize,
    pub structure_particles: usize,
    pub steps: u64,
    pub dt_s: f64,
    pub wall_s: f64,
    pub ms_per_step: f64,
    pub threads: usize,
    pub speed_m_per_s: f64,
    /// Cell-list rebuilds of the ice–ice contact search.
    pub contact_rebuilds: u64,
    /// Wall time per part of the step (s).
    pub timings: StepTimings,
}

/// Progress report to the caller.
pub struct RunProgress {
    pub step: u64,
    pub steps: u64,
    pub time_s: f64,
    pub load_n: [f64; 3],
    pub broken: u64,
    pub wall_per_step_s: f64,
    /// Kinetic energy of the ice (J) and its fastest particle.
    pub kinetic_j: f64,
    pub max_speed_m_per_s: f64,
    pub fastest_particle: usize,
    /// Step of the latest checkpoint, if any.
    pub checkpoint_step: Option<u64>,
    /// Wall time spent in each part of the step so far (whole run, across resumes).
    pub timings: StepTimings,
    /// Ice–ice contact: pairs in contact now, candidate pairs in the Verlet list, rebuilds so far.
    pub ice_contact_pairs: usize,
    pub ice_contact_candidates: usize,
    pub ice_contact_rebuilds: u64,
    /// Ice particles evaluated against the structure's surface at the last step.
    pub structure_candidates: usize,
}

/// Name of the checkpoint file in a run directory.
pub const CHECKPOINT_FILE: &str = "checkpoint.bin";

/// Columns of `ice_load.csv`.
const LOAD_COLUMNS: [&str; 7] = [
    "t_s",
    "fx_n",
    "fy_n",
    "fz_n",
    "resistance_n",
    "structure_x_m",
    "broken_bonds",
];

/// Columns of `fragments.csv`.
const FRAGMENT_COLUMNS: [&str; 8] = [
    "t_s",
    "fragments",
    "largest",
    "size_1",
    "size_2_9",
    "size_10_99",
    "size_100_999",
    "size_1000_plus",
];

/// How a run is driven beyond its scenario.
#[derive(Default)]
pub struct RunOptions<'a> {
    /// Continue the run in `dir` from its checkpoint instead of starting afresh.
    pub resume: bool,
    /// When set (by a signal handler, say), the run writes a checkpoint before its next step
    /// and returns [`RunOutcome::Interrupted`].
    pub stop: Option<&'a AtomicBool>,
    /// Program, commit and command line for `run.json`.
    pub info: RunInfo,
}

/// How a run ended without error.
#[derive(Debug)]
pub enum RunOutcome {
    Completed(Box<RunSummary>),
    /// Stopped on request with a checkpoint at `step`.
    Interrupted {
        step: u64,
        time_s: f64,
        checkpoint: PathBuf,
    },
}

/// Everything of the time loop beyond the [`Simulation`] that a checkpoint must carry so that a
/// resumed run writes exactly what an uninterrupted one would.
#[derive(Clone, Debug, PartialEq)]
struct LoopState {
    /// Load summed since the last CSV row, and the number of steps in it.
    acc: [f64; 3],
    acc_n: u64,
    /// The load series written so far (for the summary and plot).
    ts: Vec<f64>,
    fx: Vec<f64>,
    fy: Vec<f64>,
    fz: Vec<f64>,
    first_contact: Option<f64>,
    max_res: f64,
    max_vert: f64,
    next_snapshot: f64,
    /// Listed snapshot times still ahead, sorted.
    extra_times: Vec<f64>,
    last_fragments: u64,
    /// Work done by the structure on the ice so far (J), for the runaway-energy check.
    work_in: f64,
    /// Wall time, time-loop time and steps of earlier segments of this run.
    wall_before_s: f64,
    loop_before_s: f64,
    load_rows: u64,
    fragment_rows: u64,
    pvd_ice: Vec<(f64, String)>,
    pvd_structure: Vec<(f64, String)>,
}

impl LoopState {
    fn new(run: &crate::scenario::RunConfig) -> Self {
        let mut extra_times = run.snapshot_times_s.clone();
        extra_times.sort_by(f64::total_cmp);
        LoopState {
            acc: [0.0; 3],
            acc_n: 0,
            ts: Vec::new(),
            fx: Vec::new(),
            fy: Vec::new(),
            fz: Vec::new(),
            first_contact: None,
            max_res: 0.0,
            max_vert: f64::NEG_INFINITY,
            next_snapshot: 0.0,
            extra_times,
            last_fragments: 0,
            work_in: 0.0,
            wall_before_s: 0.0,
            loop_before_s: 0.0,
            load_rows: 0,
            fragment_rows: 0,
            pvd_ice: Vec::new(),
            pvd_structure: Vec::new(),
        }
    }

    fn write<W: Write>(&self, e: &mut Encoder<W>) -> std::io::Result<()> {
        for a in self.acc {
            e.f64(a)?;
        }
        e.u64(self.acc_n)?;
        for v in [&self.ts, &self.fx, &self.fy, &self.fz] {
            e.f64s(v)?;
        }
        e.opt_f64(self.first_contact)?;
        e.f64(self.max_res)?;
        e.f64(self.max_vert)?;
        e.f64(self.next_snapshot)?;
        e.f64s(&self.extra_times)?;
        e.u64(self.last_fragments)?;
        e.f64(self.work_in)?;
        e.f64(self.wall_before_s)?;
        e.f64(self.loop_before_s)?;
        e.u64(self.load_rows)?;
        e.u64(self.fragment_rows)?;
        for frames in [&self.pvd_ice, &self.pvd_structure] {
            e.u64(frames.len() as u64)?;
            for (t, f) in frames {
                e.f64(*t)?;
                e.str(f)?;
            }
        }
        Ok(())
    }

    fn read<R: Read>(d: &mut Decoder<R>) -> Result<Self, CheckpointError> {
        let acc = [d.f64()?, d.f64()?, d.f64()?];
        let acc_n = d.u64()?;
        let (ts, fx, fy, fz) = (d.f64s()?, d.f64s()?, d.f64s()?, d.f64s()?);
        if fx.len() != ts.len() || fy.len() != ts.len() || fz.len() != ts.len() {
            return Err(CheckpointError::Corrupt("load series lengths".into()));
        }
        let first_contact = d.opt_f64()?;
        let max_res = d.f64()?;
        let max_vert = d.f64()?;
        let next_snapshot = d.f64()?;
        let extra_times = d.f64s()?;
        let last_fragments = d.u64()?;
        let work_in = d.f64()?;
        let wall_before_s = d.f64()?;
        let loop_before_s = d.f64()?;
        let load_rows = d.u64()?;
        let fragment_rows = d.u64()?;
        let mut frames = [Vec::new(), Vec::new()];
        for f in &mut frames {
            let n = d.u64()?;
            for _ in 0..n {
                let t = d.f64()?;
                f.push((t, d.str()?));
            }
        }
        let [pvd_ice, pvd_structure] = frames;
        Ok(LoopState {
            acc,
            acc_n,
            ts,
            fx,
            fy,
            fz,
            first_contact,
            max_res,
            max_vert,
            next_snapshot,
            extra_times,
            last_fragments,
            work_in,
            wall_before_s,
            loop_before_s,
            load_rows,
            fragment_rows,
            pvd_ice,
            pvd_structure,
        })
    }
}

/// Writes the checkpoint `dir/checkpoint.bin` of the run at its current step.
fn write_checkpoint(dir: &Path, sim: &Simulation, st: &LoopState) -> Result<u64, SimError> {
    let path = dir.join(CHECKPOINT_FILE);
    let n = checkpoint::save(&path, sim.scenario.physics_hash(), |e| {
        e.str(env!("CARGO_PKG_VERSION"))?;
        e.str(&sim.scenario.physics_toml())?;
        e.f64(sim.dt)?;
        e.u64(sim.step)?;
        e.f64(sim.time)?;
        for l in sim.load {
            e.f64(l)?;
        }
        let t = &sim.timings;
        for v in [
            t.integrate_s,
            t.bonds_s,
            t.body_forces_s,
            t.structure_contact_s,
            t.ice_contact_s,
        ] {
            e.f64(v)?;
        }
        sim.ice.write_state(e)?;
        sim.ice_contact.write_state(e)?;
        st.write(e)
    })?;
    Ok(n)
}

/// The simulation saved in `dir/checkpoint.bin` by a run of `scenario`, ready to step on
/// (`icepd bench --case ship --from DIR` times the late steps of a run this way). The per-part
/// timings are those of the run so far.
pub fn load_checkpoint(dir: &Path, scenario: &Scenario) -> Result<Simulation, SimError> {
    let mut sim = Simulation::new(scenario)?;
    read_checkpoint(dir, &mut sim)?;
    Ok(sim)
}

/// Why a checkpoint written with scenario hash `hash` and (physics) scenario text `toml` is not
/// one of `scenario`: the keys that differ, or another physics revision; None if it is.
pub fn checkpoint_mismatch(hash: u64, toml: &str, scenario: &Scenario) -> Option<String> {
    let given = scenario.physics_toml();
    if hash == scenario.physics_hash() && toml == given {
        return None;
    }
    let diff = checkpoint::scenario_diff(toml, &given);
    Some(if diff.is_empty() {
        format!(
            "same scenario, but written by code of another physics revision (this build: {})",
            crate::PHYSICS_REVISION
        )
    } else {
        diff.join("; ")
    })
}

/// The step a run's checkpoint was written at, after checking the file is whole (length and
/// CRC). The payload starts with the program version, the scenario, the time step and the step
/// (see `write_checkpoint`).
pub fn checkpoint_step(path: &Path) -> Result<u64, CheckpointError> {
    checkpoint::verify(path)?;
    let (_, mut d) = checkpoint::open_payload(path)?;
    let _version = d.str()?;
    let _toml = d.str()?;
    let _dt = d.f64()?;
    d.u64()
}

/// Reads `dir/checkpoint.bin` into a simulation freshly built from the same scenario.
fn read_checkpoint(dir: &Path, sim: &mut Simulation) -> Result<LoopState, SimError> {
    let path = dir.join(CHECKPOINT_FILE);
    let st = checkpoint::load(&path, |d, header| {
        let _version = d.str()?;
        let toml = d.str()?;
        if let Some(why) = checkpoint_mismatch(header.scenario_hash, &toml, &sim.scenario) {
            return Err(CheckpointError::Mismatch(format!(
                "the scenario has changed since the checkpoint ({why})"
            )));
        }
        let dt = d.f64()?;
        if dt.to_bits() != sim.dt.to_bits() {
            return Err(CheckpointError::Mismatch(format!(
                "time step {dt:e} s, this run has {:e} s",
                sim.dt
            )));
        }
        sim.step = d.u64()?;
        sim.time = d.f64()?;
        for l in &mut sim.load {
            *l = d.f64()?;
        }
        let t = &mut sim.timings;
        for v in [
            &mut t.integrate_s,
            &mut t.bonds_s,
            &mut t.body_forces_s,
            &mut t.structure_contact_s,
            &mut t.ice_contact_s,
        ] {
            *v = d.f64()?;
        }
        sim.ice.read_state(d)?;
        if let Some(e) = &mut sim.exposure {
            e.reset();
        }
        if let Some(w) = &mut sim.water_faces {
            w.reset();
        }
        sim.ice_contact.read_state(d)?;
        LoopState::read(d)
    })?;
    // Current positions are derived state: x + u, exactly as `step` computes them.
    for k in 0..3 {
        let (p, x, u) = (&mut sim.pos[k], &sim.xref[k], &sim.ice.u[k]);
        for ((p, x), u) in p.iter_mut().zip(x).zip(u) {
            *p = x + u;
        }
    }
    Ok(st)
}

/// Kinetic energy of the ice and its fastest particle, from a pass that also checks that every
/// displacement, velocity and force is finite.
struct Health {
    kinetic_j: f64,
    max_speed: f64,
    fastest: usize,
}

/// Checks the state for a blow-up: a non-finite value anywhere, or kinetic energy beyond what
/// the structure can have put in. The ice starts at rest in floating equilibrium, so its
/// kinetic energy can only come from the work W of the structure (minus what bonds, damping
/// and breaking dissipate); the bound 2 W + ½ M v² (the whole sheet moving at the structure's
/// speed, at least 1 m/s) leaves room for the inexact contact work and is passed only by a run that is
/// creating energy, i.e. an unstable one.
fn check_health(sim: &Simulation, work_in: f64) -> Result<Health, SimError> {
    let n = sim.ice.len();
    let fields = [
        ("displacement", &sim.ice.u),
        ("velocity", &sim.ice.v),
        ("force density", &sim.ice.force),
    ];
    for (name, f) in fields {
        for k in 0..3 {
            if let Some(i) = f[k].iter().position(|x| !x.is_finite()) {
                return Err(blow_up(
                    sim,
                    Some(i),
                    format!("{name} {}", ["x", "y", "z"][k]),
                    format!("{name} is {}", f[k][i]),
                ));
            }
        }
    }
    let m = sim.ice.pmb.density * sim.ice.lattice.volume();
    let (mut ke, mut vmax2, mut fastest) = (0.0f64, 0.0f64, 0usize);
    for i in 0..n {
        let v2: f64 = (0..3).map(|k| (sim.ice.v[k][i] as f64).powi(2)).sum();
        ke += 0.5 * m * v2;
        if v2 > vmax2 {
            vmax2 = v2;
            fastest = i;
        }
    }
    // v: the structure's speed, at least 1 m/s, so that a slow structure's run is not
    // stopped by the small motions of settling or falling fragments.
    let vs = sim.structure.velocity.length().max(1.0);
    let bound = 2.0 * work_in.max(0.0) + 0.5 * m * n as f64 * vs * vs;
    if ke.is_nan() || ke > bound {
        return Err(blow_up(
            sim,
            Some(fastest),
            "kinetic energy".into(),
            format!(
                "runaway kinetic energy {ke:.4e} J, above 2 W + ½ M v² = {bound:.4e} J \
                 (work of the structure W = {work_in:.4e} J, M the ice mass, v = max(speed, 1 m/s)); fastest particle at {:.4e} m/s",
                vmax2.sqrt()
            ),
        ));
    }
    Ok(Health {
        kinetic_j: ke,
        max_speed: vmax2.sqrt(),
        fastest,
    })
}

fn blow_up(sim: &Simulation, particle: Option<usize>, quantity: String, what: String) -> SimError {
    let at = particle.map(|i| {
        let [ix, iy, iz] = sim.ice.lattice.coords(i);
        format!(
            "particle {i} (lattice {ix}, {iy}, {iz}; reference x = {:.3}, y = {:.3}, z = {:.3} m)",
            sim.xref[0][i], sim.xref[1][i], sim.xref[2][i]
        )
    });
    let ratio = sim.dt / sim.stable_dt;
    let cause = if ratio > 1.0 {
        format!(
            "the time step dt = {:.4e} s is {ratio:.2}× the stable limit {:.4e} s (accepted with --force): lower run.dt_s",
            sim.dt, sim.stable_dt
        )
    } else {
        format!(
            "the time step dt = {:.4e} s ({:.0}% of the stable limit {:.4e} s) may still be too large for the contact: lower run.safety, run.dt_s or contact.stiffness_factor",
            sim.dt,
            100.0 * ratio,
            sim.stable_dt
        )
    };
    SimError::BlowUp(Box::new(BlowUp {
        step: sim.step,
        time: sim.time,
        particle: at.unwrap_or_else(|| "the structure load".into()),
        quantity,
        what,
        cause,
        kept: String::new(),
    }))
}

/// Runs a scenario and writes its results into `dir` (see [`run_with`]).
pub fn run(
    scenario: &Scenario,
    dir: &Path,
    progress: impl FnMut(&RunProgress),
) -> Result<RunSummary, SimError> {
    match run_with(scenario, dir, &RunOptions::default(), progress)? {
        RunOutcome::Completed(s) => Ok(*s),
        RunOutcome::Interrupted { step, .. } => Err(SimError::Input(format!(
            "run stopped at step {step} without a stop request"
        ))),
    }
}

/// Runs (or with `opts.resume` continues) a scenario and writes its results into `dir`:
/// `ice_load.csv`, `summary.json`, `fragments.csv`, `plots/ice_load.png`,
/// `images/damage_{top,side}_t*.png`, `vtk/ice.pvd`, `vtk/structure.pvd`,
/// `scenario.resolved.toml`, `run.json`, and while it runs `checkpoint.bin`.
///
/// Crash safety: the CSV files get whole rows as they go, the `.pvd` collections and every
/// other file are replaced atomically, and the checkpoint is written atomically every
/// `run.checkpoint_every_steps` steps and/or `run.checkpoint_every_min` minutes and when
/// `opts.stop` is set. On a blow-up the run stops with [`SimError::BlowUp`] and the last
/// checkpoint (taken from a state that passed the same checks) is kept. The checkpoint is
/// removed when the run completes.
pub fn run_with(
    scenario: &Scenario,
    dir: &Path,
    opts: &RunOptions<'_>,
    mut progress: impl FnMut(&RunProgress),
) -> Result<RunOutcome, SimError> {
    let wall = Instant::now();
    let mut sim = Simulation::new(scenario)?;
    let res = sim.resolved();
    std::fs::create_dir_all(dir)?;
    let run = sim.scenario.run.clone();
    let vtk_dir = dir.join("vtk");
    let ckpt_path = dir.join(CHECKPOINT_FILE);
    let (mut st, mut csv, mut frag_csv, mut pvd_ice, mut pvd_str, previous) = if opts.resume {
        if !ckpt_path.is_file() {
            return Err(SimError::Input(format!(
                "{}: no checkpoint to resume from",
                ckpt_path.display()
            )));
        }
        let st = read_checkpoint(dir, &mut sim)?;
        let csv = CsvWriter::resume(
            dir.join("ice_load.csv"),
            &LOAD_COLUMNS,
            st.load_rows,
            FloatFormat::default(),
        )?;
        let frag = CsvWriter::resume(
            dir.join("fragments.csv"),
            &FRAGMENT_COLUMNS,
            st.fragment_rows,
            FloatFormat::default(),
        )?;
        let pi = if run.vtk {
            Some(PvdWriter::resume(&vtk_dir, "ice", st.pvd_ice.clone())?)
        } else {
            None
        };
        let ps = if run.vtk {
            Some(PvdWriter::resume(
                &vtk_dir,
                "structure",
                st.pvd_structure.clone(),
            )?)
        } else {
            None
        };
        (st, csv, frag, pi, ps, RunRecord::read(dir))
    } else {
        // A fresh run (possibly over an old one with --overwrite): an old checkpoint or summary
        // would describe another run.
        for stale in [CHECKPOINT_FILE, "summary.json"] {
            match std::fs::remove_file(dir.join(stale)) {
                Err(e) if e.kind() != std::io::ErrorKind::NotFound => return Err(e.into()),
                _ => {}
            }
        }
        let pi = if run.vtk {
            Some(PvdWriter::create(&vtk_dir, "ice")?)
        } else {
            None
        };
        let ps = if run.vtk {
            Some(PvdWriter::create(&vtk_dir, "structure")?)
        } else {
            None
        };
        (
            LoopState::new(&run),
            CsvWriter::create(dir.join("ice_load.csv"), &LOAD_COLUMNS)?,
            CsvWriter::create(dir.join("fragments.csv"), &FRAGMENT_COLUMNS)?,
            pi,
            ps,
            None,
        )
    };
    output::write_atomic(
        dir.join("scenario.resolved.toml"),
        sim.scenario.resolved_toml().as_bytes(),
    )?;
    if run.images {
        std::fs::create_dir_all(dir.join("images"))?;
    }
    let mut record = RunRecord::begin(&opts.info, sim.scenario.physics_hash(), sim.step, previous);
    record.write(dir)?;
    let steps = res.steps;
    let start_step = sim.step;
    let t0 = Instant::now();
    let every_steps = run.checkpoint_every_steps;
    let every_time = (run.checkpoint_every_min > 0.0)
        .then(|| Duration::from_secs_f64(run.checkpoint_every_min * 60.0));
    let mut last_checkpoint = Instant::now();
    let mut checkpoint_step: Option<u64> = opts.resume.then_some(sim.step);
    let vs = sim.structure.velocity;
    let outcome: Result<Option<RunOutcome>, SimError> = (|| {
        loop {
            let at_interval = run.snapshot_interval_s > 0.0 && sim.time >= st.next_snapshot - 1e-12;
            let at_listed = st
                .extra_times
                .first()
                .is_some_and(|t| sim.time >= t - 1e-12);
            if at_interval || at_listed {
                st.last_fragments =
                    snapshot(&sim, dir, &mut pvd_ice, &mut pvd_str, &mut frag_csv)? as u64;
                while run.snapshot_interval_s > 0.0 && st.next_snapshot <= sim.time + 1e-12 {
                    st.next_snapshot += run.snapshot_interval_s;
                }
                while st
                    .extra_times
                    .first()
                    .is_some_and(|t| sim.time >= t - 1e-12)
                {
                    st.extra_times.remove(0);
                }
            }
            if sim.step >= steps {
                return Ok(None);
            }
            let stop = opts.stop.is_some_and(|s| s.load(Ordering::SeqCst));
            let due_steps = every_steps > 0 && sim.step > start_step && sim.step % every_steps == 0;
            let due_time = every_time.is_some_and(|d| last_checkpoint.elapsed() >= d);
            if stop || due_steps || due_time {
                // Only a state that passes the blow-up checks becomes the checkpoint.
                check_health(&sim, st.work_in)?;
                st.load_rows = csv.rows();
                st.fragment_rows = frag_csv.rows();
                st.pvd_ice = pvd_ice
                    .as_ref()
                    .map(|p| p.frames().to_vec())
                    .unwrap_or_default();
                st.pvd_structure = pvd_str
                    .as_ref()
                    .map(|p| p.frames().to_vec())
                    .unwrap_or_default();
                let mut saved = st.clone();
                saved.wall_before_s += wall.elapsed().as_secs_f64();
                saved.loop_before_s += t0.elapsed().as_secs_f64();
                // Rows and frames must be on disk before the checkpoint that counts them.
                csv.sync()?;
                frag_csv.sync()?;
                write_checkpoint(dir, &sim, &saved)?;
                checkpoint_step = Some(sim.step);
                last_checkpoint = Instant::now();
                if stop {
                    return Ok(Some(RunOutcome::Interrupted {
                        step: sim.step,
                        time_s: sim.time,
                        checkpoint: ckpt_path.clone(),
                    }));
                }
            }
            let f = sim.step();
            if !(f[0].is_finite() && f[1].is_finite() && f[2].is_finite()) {
                return Err(blow_up(
                    &sim,
                    None,
                    "ice load".into(),
                    format!("non-finite ice load ({}, {}, {}) N", f[0], f[1], f[2]),
                ));
            }
            st.work_in -= (f[0] * vs.x + f[1] * vs.y + f[2] * vs.z) * sim.dt;
            if st.first_contact.is_none() && (f[0] != 0.0 || f[1] != 0.0 || f[2] != 0.0) {
                st.first_contact = Some(sim.time);
            }
            st.max_res = st.max_res.max(-f[0]);
            st.max_vert = st.max_vert.max(f[2]);
            for k in 0..3 {
                st.acc[k] += f[k];
            }
            st.acc_n += 1;
            let row_due = sim.step % run.load_every as u64 == 0 || sim.step == steps;
            let log_due = sim.step % run.log_every as u64 == 0 || sim.step == steps;
            let health = if row_due || log_due {
                // Before the row is written, so the CSV never gets a row of a blown-up state.
                Some(check_health(&sim, st.work_in)?)
            } else {
                None
            };
            if row_due {
                let n = st.acc_n as f64;
                let m = [st.acc[0] / n, st.acc[1] / n, st.acc[2] / n];
                csv.write_row(&[
                    sim.time,
                    m[0],
                    m[1],
                    m[2],
                    -m[0],
                    sim.structure.origin_at(sim.time).x,
                    sim.ice.bonds_broken() as f64,
                ])?;
                st.ts.push(sim.time);
                st.fx.push(m[0]);
                st.fy.push(m[1]);
                st.fz.push(m[2]);
                st.acc = [0.0; 3];
                st.acc_n = 0;
            }
            if let (true, Some(h)) = (log_due, health) {
                progress(&RunProgress {
                    kinetic_j: h.kinetic_j,
                    max_speed_m_per_s: h.max_speed,
                    fastest_particle: h.fastest,
                    checkpoint_step,
                    step: sim.step,
                    steps,
                    time_s: sim.time,
                    load_n: f,
                    broken: sim.ice.bonds_broken(),
                    wall_per_step_s: t0.elapsed().as_secs_f64()
                        / (sim.step - start_step).max(1) as f64,
                    timings: sim.timings,
                    ice_contact_pairs: sim.ice_contact.pairs,
                    ice_contact_candidates: sim.ice_contact.candidates(),
                    ice_contact_rebuilds: sim.ice_contact.rebuilds,
                    structure_candidates: sim.structure_contact.evaluated,
                });
            }
        }
    })();
    let segment_wall = wall.elapsed().as_secs_f64();
    match outcome {
        Err(mut e) => {
            let kept = match checkpoint_step {
                Some(s) => format!(
                    "the last good checkpoint (step {s}) is kept: {}",
                    ckpt_path.display()
                ),
                None => "no checkpoint had been written yet".to_string(),
            };
            let status = if let SimError::BlowUp(b) = &mut e {
                b.kept = kept;
                "blew up"
            } else {
                "failed"
            };
            record.end(status, sim.step, segment_wall, Some(e.to_string()));
            // The error is what matters; a record that cannot be written must not hide it.
            let _ = record.write(dir);
            Err(e)
        }
        Ok(Some(interrupted)) => {
            record.end("interrupted", sim.step, segment_wall, None);
            record.write(dir)?;
            Ok(interrupted)
        }
        Ok(None) => {
            csv.finish()?;
            frag_csv.finish()?;
            let summary = finish_summary(&sim, &res, &st, wall, t0);
            plot_loads(dir, &st.ts, &st.fx, &st.fy, &st.fz)?;
            let json = serde_json::to_string_pretty(&summary).expect("summary serialises");
            output::write_atomic(dir.join("summary.json"), json.as_bytes())?;
            // The results are final; the checkpoint is as large as the state, so it goes.
            match std::fs::remove_file(&ckpt_path) {
                Err(e) if e.kind() != std::io::ErrorKind::NotFound => return Err(e.into()),
                _ => {}
            }
            record.end("completed", sim.step, segment_wall, None);
            record.write(dir)?;
            Ok(RunOutcome::Completed(Box::new(summary)))
        }
    }
}

fn finish_summary(
    sim: &Simulation,
    res: &Resolved,
    st: &LoopState,
    wall: Instant,
    t0: Instant,
) -> RunSummary {
    let run = &sim.scenario.run;
    let w0 = st.first_contact.unwrap_or(sim.time) + run.mean_window_start_s;
    let w1 = sim.time;
    let res_series: Vec<f64> = st.fx.iter().map(|v| -v).collect();
    let window: Vec<f64> = st
        .ts
        .iter()
        .zip(&res_series)
        .filter(|(t, _)| **t >= w0)
        .map(|(_, v)| *v)
        .collect();
    let sample_dt = sim.dt * run.load_every as f64;
    let engaged = engaged_window(sim, st.first_contact, &st.ts);
    RunSummary {
        title: sim.scenario.title.clone(),
        physics_revision: crate::PHYSICS_REVISION,
        mean_resistance_n: analysis::window_mean(&st.ts, &res_series, w0, w1),
        max_resistance_n: st.max_res,
        mean_lateral_n: analysis::window_mean(&st.ts, &st.fy, w0, w1),
        mean_vertical_n: analysis::window_mean(&st.ts, &st.fz, w0, w1),
        max_vertical_n: st.max_vert,
        load_period_s: analysis::dominant_period(&window, sample_dt),
        lindqvist_resistance_n: sim.lindqvist_resistance(),
        riska_resistance_n: is_ship(&sim.scenario).then(|| riska_resistance(&sim.scenario)),
        mean_window_s: [w0, w1],
        mean_window: "from the first structure-ice contact to the end of the run".into(),
        mean_resistance_engaged_n: engaged
            .map(|[a, b]| analysis::window_mean(&st.ts, &res_series, a, b)),
        mean_vertical_engaged_n: engaged.map(|[a, b]| analysis::window_mean(&st.ts, &st.fz, a, b)),
        engaged_window_s: engaged,
        particles: res.particles,
        bonds: res.bonds,
        broken_bonds: sim.ice.bonds_broken(),
        fragments: st.last_fragments as usize,
        structure_particles: res.structure_particles,
        steps: sim.step,
        dt_s: sim.dt,
        wall_s: st.wall_before_s + wall.elapsed().as_secs_f64(),
        ms_per_step: 1e3 * (st.loop_before_s + t0.elapsed().as_secs_f64()) / sim.step.max(1) as f64,
        threads: rayon::current_num_threads(),
        speed_m_per_s: sim.structure.velocity.x,
        contact_rebuilds: sim.ice_contact.rebuilds,
        timings: sim.timings,
    }
}

/// The window in which the structure's whole waterline breadth is in the ice: from first
/// contact plus the waterline entrance length over the speed to the end of the run; None
/// without contact, speed, or 10 load samples in it.
fn engaged_window(sim: &Simulation, first_contact: Option<f64>, ts: &[f64]) -> Option<[f64; 2]> {
    let speed = sim.structure.velocity.length();
    let t0 = first_contact? + sim.structure.shape.waterline_entrance_m() / speed;
    let t1 = sim.time;
    let samples = ts.iter().filter(|t| **t >= t0 && **t <= t1).count();
    (speed > 0.0 && t0.is_finite() && samples >= 10).then_some([t0, t1])
}

fn plot_loads(dir: &Path, ts: &[f64], fx: &[f64], fy: &[f64], fz: &[f64]) -> Result<(), SimError> {
    if ts.is_empty() {
        return Ok(());
    }
    std::fs::create_dir_all(dir.join("plots"))?;
    let mn = |v: &[f64]| v.iter().map(|x| x / 1e6).collect::<Vec<f64>>();
    let plot = output::LinePlot {
        title: "Ice load on the structure".into(),
        x_label: "time (s)".into(),
        y_label: "load (MN)".into(),
        series: vec![
            output::Series::new("Fx (longitudinal)", ts.to_vec(), mn(fx)),
            output::Series::new("Fy (lateral)", ts.to_vec(), mn(fy)),
            output::Series::new("Fz (vertical)", ts.to_vec(), mn(fz)),
        ],
        ..Default::default()
    };
    output::line_plot_png(dir.join("plots").join("ice_load.png"), &plot)?;
    Ok(())
}

/// Writes a snapshot: VTU frames, damage images, fragment statistics. Returns the fragment count.
fn snapshot(
    sim: &Simulation,
    dir: &Path,
    pvd_ice: &mut Option<PvdWriter>,
    pvd_str: &mut Option<PvdWriter>,
    frag_csv: &mut CsvWriter,
) -> Result<usize, SimError> {
    let n = sim.ice.len();
    let damage = sim.ice.damage();
    let (frag, sizes) = analysis::fragments(&sim.ice);
    let mut bins = [0usize; 5];
    for &s in &sizes {
        let b = match s {
            1 => 0,
            2..=9 => 1,
            10..=99 => 2,
            100..=999 => 3,
            _ => 4,
        };
        bins[b] += 1;
    }
    frag_csv.write_row(&[
        sim.time,
        sizes.len() as f64,
        sizes.iter().copied().max().unwrap_or(0) as f64,
        bins[0] as f64,
        bins[1] as f64,
        bins[2] as f64,
        bins[3] as f64,
        bins[4] as f64,
    ])?;
    let pos: Vec<[f32; 3]> = (0..n)
        .map(|i| {
            [
                sim.pos[0][i] as f32,
                sim.pos[1][i] as f32,
                sim.pos[2][i] as f32,
            ]
        })
        .collect();
    if let Some(p) = pvd_ice {
        let vec3 = |f: &crate::bonds::Field3| -> Vec<[f32; 3]> {
            (0..n)
                .map(|i| [f[0][i] as f32, f[1][i] as f32, f[2][i] as f32])
                .collect()
        };
        let (disp, vel) = (vec3(&sim.ice.u), vec3(&sim.ice.v));
        let frame = VtuFrame::new(&pos)
            .with_scalar("damage", &damage[..])
            .with_scalar("fragment", &frag[..])
            .with_vector("displacement", &disp[..])
            .with_vector("velocity", &vel[..]);
        p.write_frame(sim.time, &frame)?;
    }
    let o = sim.structure.origin_at(sim.time);
    let spts: Vec<[f32; 3]> = sim
        .structure_particles
        .points
        .iter()
        .map(|p| {
            let w = *p + o;
            [w.x as f32, w.y as f32, w.z as f32]
        })
        .collect();
    if let Some(p) = pvd_str {
        p.write_frame(sim.time, &VtuFrame::new(&spts))?;
    }
    if sim.scenario.run.images {
        let xs: Vec<f32> = pos.iter().map(|p| p[0]).collect();
        let ys: Vec<f32> = pos.iter().map(|p| p[1]).collect();
        let zs: Vec<f32> = pos.iter().map(|p| p[2]).collect();
        // Draw particles in order of height (top view) so the top surface is seen.
        let outline_top = structure_outline(
            &spts,
            |p| (p[0], p[1]),
            |p| p[2].abs() < 0.75 * sim.ice.lattice.dx as f32,
        );
        let ext = sim.ice.lattice.extent();
        let org = sim.ice.lattice.origin;
        let xr = (
            (org[0] - 0.05 * ext[0]).min(o.x - 2.0) as f32,
            (org[0] + 1.05 * ext[0]) as f32,
        );
        let top = output::FieldImage {
            title: format!("Damage, top view, t = {:.2} s", sim.time),
            xs: &xs,
            ys: &ys,
            values: &damage,
            value_range: (0.0, 1.0),
            colour_label: "damage φ".into(),
            x_label: "x (m)".into(),
            y_label: "y (m)".into(),
            x_range: Some(xr),
            y_range: Some((
                (org[1] - 0.05 * ext[1]) as f32,
                (org[1] + 1.05 * ext[1]) as f32,
            )),
            overlay: outline_top,
            ..Default::default()
        };
        let tag = format!("{:08.3}", sim.time);
        output::scatter_field_png(
            dir.join("images").join(format!("damage_top_t{tag}.png")),
            &top,
        )?;
        // Side view: the half of the sheet y < track, seen from −y.
        let keep: Vec<usize> = (0..n)
            .filter(|&i| ys[i] as f64 <= sim.structure.position.y)
            .collect();
        let sx: Vec<f32> = keep.iter().map(|&i| xs[i]).collect();
        let sz: Vec<f32> = keep.iter().map(|&i| zs[i]).collect();
        let sd: Vec<f32> = keep.iter().map(|&i| damage[i]).collect();
        let outline_side = structure_outline(
            &spts,
            |p| (p[0], p[2]),
            |p| (p[1] - o.y as f32).abs() < 0.75 * sim.ice.lattice.dx as f32,
        );
        let side = output::FieldImage {
            title: format!(
                "Damage, side view (centreline section and beyond), t = {:.2} s",
                sim.time
            ),
            xs: &sx,
            ys: &sz,
            values: &sd,
            value_range: (0.0, 1.0),
            colour_label: "damage φ".into(),
            x_label: "x (m)".into(),
            y_label: "z (m)".into(),
            x_range: Some(xr),
            y_range: Some((-4.0, 2.0)),
            overlay: outline_side,
            ..Default::default()
        };
        output::scatter_field_png(
            dir.join("images").join(format!("damage_side_t{tag}.png")),
            &side,
        )?;
    }
    Ok(sizes.len())
}

/// Outline of the structure in a view: for the points selected by `keep`, projected by `proj`,
/// the extreme second coordinate in bins of the first, on both sides.
fn structure_outline(
    pts: &[[f32; 3]],
    proj: impl Fn(&[f32; 3]) -> (f32, f32),
    keep: impl Fn(&[f32; 3]) -> bool,
) -> Vec<output::Polyline> {
    let sel: Vec<(f32, f32)> = pts.iter().filter(|p| keep(p)).map(&proj).collect();
    if sel.len() < 2 {
        return vec![];
    }
    let (a0, a1) = sel.iter().fold((f32::MAX, f32::MIN), |(lo, hi), p| {
        (lo.min(p.0), hi.max(p.0))
    });
    let bins = 60usize;
    let w = ((a1 - a0) / bins as f32).max(1e-6);
    let mut lo = vec![f32::MAX; bins + 1];
    let mut hi = vec![f32::MIN; bins + 1];
    for (a, b) in &sel {
        let k = (((a - a0) / w) as usize).min(bins);
        lo[k] = lo[k].min(*b);
        hi[k] = hi[k].max(*b);
    }
    let mut upper = Vec::new();
    let mut lower = Vec::new();
    for k in 0..=bins {
        if lo[k] <= hi[k] {
            let a = a0 + (k as f32 + 0.5) * w;
            upper.push((a, hi[k]));
            lower.push((a, lo[k]));
        }
    }
    lower.reverse();
    upper.extend(lower);
    vec![output::Polyline::closed(upper)]
}
