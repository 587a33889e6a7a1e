//! The paper's uniaxial ice specimen tests (Section 3.1): a 70 × 70 × 175 mm prism loaded along
//! its long axis (x, so lattice rows run along it) at 0.01 m/s, and the convergence study of Tables 1–3.
//!
//! Grips: `reach` layers of particles (the stencil's reach, so every gauge particle has its full
//! family along the axis) are added beyond each end of the 175 mm gauge. The bottom grip
//! is fixed, the top grip moves at the loading velocity; grip particles are rigid (prescribed
//! motion) and bonded to the gauge like any other particle. The load is the mean of the bond
//! forces on the two grips; strain is the grip displacement over the distance between the
//! innermost grip layers.

use crate::bonds::{PdBody, SurfaceCorrection};
use crate::integrator::{self, Boundary, BoundaryGroups, DEFAULT_SAFETY};
use crate::lattice::{Lattice, PartialVolume};
use crate::material::{Pmb, MAX_CRITICAL_STRETCH};
use std::time::Instant;

/// Experimental critical loads the paper compares against (N).
pub const EXPERIMENT_COMPRESSION_N: f64 = 27440.0;
pub const EXPERIMENT_TENSION_N: f64 = 5512.5;
/// The most particles a specimen may have (a few GB of state; dx ≈ 0.37 mm for the paper's
/// specimen): a finer lattice is refused before anything is allocated.
pub const MAX_SPECIMEN_PARTICLES: f64 = 20_000_000.0;

#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Load {
    Tension,
    Compression,
}

impl Load {
    pub fn experiment_n(self) -> f64 {
        match self {
            Load::Tension => EXPERIMENT_TENSION_N,
            Load::Compression => EXPERIMENT_COMPRESSION_N,
        }
    }
    pub fn name(self) -> &'static str {
        match self {
            Load::Tension => "tension",
            Load::Compression => "compression",
        }
    }
}

/// A specimen test.
#[derive(Clone, Debug, serde::Serialize)]
pub struct SpecimenConfig {
    pub load: Load,
    /// Lattice spacing (m).
    pub dx: f64,
    /// Horizon ratio m = δ/dx.
    pub m: f64,
    /// Grip velocity (m/s).
    pub velocity: f64,
    /// Use only the critical stretch of the test's own load (as the paper calibrated).
    pub single_stretch: bool,
    pub surface_correction: SurfaceCorrection,
    pub partial_volume: PartialVolume,
    /// Specimen size (m): length (x, the loading axis), width (y), depth (z).
    pub size: [f64; 3],
    pub pmb: PmbSpec,
    /// Safety factor on the stable time step.
    pub safety: f64,
    /// Record a row of the force–displacement curve every this many steps.
    pub record_every: usize,
}

/// Material of the specimen (E, ρ, s0t, s0c); the horizon follows from dx and m.
#[derive(Clone, Debug, serde::Serialize)]
pub struct PmbSpec {
    pub youngs_modulus: f64,
    pub density: f64,
    pub s0_tension: f64,
    pub s0_compression: f64,
}

impl Default for PmbSpec {
    fn default() -> Self {
        let p = Pmb::paper_ice(1.0);
        PmbSpec {
            youngs_modulus: p.youngs_modulus,
            density: p.density,
            s0_tension: p.s0_tension,
            s0_compression: p.s0_compression,
        }
    }
}

impl SpecimenConfig {
    pub fn paper(load: Load, dx: f64) -> Self {
        SpecimenConfig {
            load,
            dx,
            m: 3.015,
            velocity: 0.01,
            single_stretch: false,
            surface_correction: SurfaceCorrection::Energy,
            partial_volume: PartialVolume::Linear,
            size: [0.175, 0.070, 0.070],
            pmb: PmbSpec::default(),
            safety: DEFAULT_SAFETY,
            record_every: 20,
        }
    }

    /// Checks every value; the error names the parameter, its value and the allowed range.
    pub fn validate(&self) -> Result<(), String> {
        let pos = |name: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(format!("{name} = {v}: must be a finite number > 0"))
            }
        };
        pos("dx", self.dx)?;
        // Slower runs for ever (the step is set by the lattice, not the loading), faster is an
        // impact, not the quasi-static test whose strength is measured.
        if !(self.velocity.is_finite() && (1e-3..=1.0).contains(&self.velocity)) {
            return Err(format!(
                "velocity = {} m/s: must be in [0.001, 1] m/s (the paper loads at 0.01)",
                self.velocity
            ));
        }
        if !(self.m.is_finite() && self.m >= 1.0 && self.m <= 8.0) {
            return Err(format!(
                "m = {}: the horizon ratio must be in [1, 8]",
                self.m
            ));
        }
        if !(self.safety > 0.0 && self.safety <= 1.0) {
            return Err(format!("safety = {}: must be in (0, 1]", self.safety));
        }
        let e = self.pmb.youngs_modulus;
        if !(e.is_finite() && (1e6..=1e12).contains(&e)) {
            return Err(format!(
                "youngs-modulus = {e} Pa: must be in [1e6, 1e12] Pa"
            ));
        }
        for (name, s0, strength) in [
            ("critical-stretch-tension", self.pmb.s0_tension, "tensile"),
            (
                "critical-stretch-compression",
                self.pmb.s0_compression,
                "compressive",
            ),
        ] {
            if !(s0.is_finite() && s0 > 0.0 && s0 <= MAX_CRITICAL_STRETCH) {
                return Err(format!(
                    "{name} = {s0} (given, or {strength}-strength / youngs-modulus): must be in (0, {MAX_CRITICAL_STRETCH}]"
                ));
            }
        }
        for (k, name) in ["length", "width", "depth"].iter().enumerate() {
            let n = (self.size[k] / self.dx).round();
            if n < 2.0 {
                return Err(format!(
                    "dx = {}: gives {n} particles across the specimen {name} ({} m); need dx ≤ {} m",
                    self.dx,
                    self.size[k],
                    self.size[k] / 2.0
                ));
            }
            if n > 2000.0 {
                return Err(format!(
                    "dx = {}: gives {n} particles across the specimen {name}; at most 2000",
                    self.dx
                ));
            }
        }
        let total: f64 = self.size.iter().map(|l| (l / self.dx).round()).product();
        if total > MAX_SPECIMEN_PARTICLES {
            return Err(format!(
                "dx = {}: gives {total} particles; at most 20,000,000 (dx ≥ {:.2e} m for this \
                 specimen)",
                self.dx,
                (self.size.iter().product::<f64>() / MAX_SPECIMEN_PARTICLES).cbrt()
            ));
        }
        Ok(())
    }
}

/// One row of the force–displacement record.
#[derive(Clone, Copy, Debug, serde::Serialize)]
pub struct CurvePoint {
    pub time_s: f64,
    pub displacement_m: f64,
    pub strain: f64,
    pub force_n: f64,
    pub stress_pa: f64,
    /// Strain between the quarter points of the gauge (an extensometer), from mean displacements.
    pub mid_strain: f64,
    pub broken_bonds: u64,
}

/// Why the test stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum StopReason {
    /// The load fell below half its peak after bonds broke.
    Failed,
    /// The strain limit was reached without failure.
    StrainLimit,
}

#[derive(Clone, Debug, serde::Serialize)]
pub struct SpecimenSummary {
    pub load: Load,
    pub dx_m: f64,
    pub m: f64,
    pub horizon_m: f64,
    pub single_stretch: bool,
    pub surface_correction: SurfaceCorrection,
    pub partial_volume: PartialVolume,
    pub critical_load_n: f64,
    pub strength_pa: f64,
    pub strain_at_peak: f64,
    pub apparent_youngs_modulus_pa: f64,
    /// Modulus from the extensometer strain between the gauge's quarter points.
    pub extensometer_youngs_modulus_pa: f64,
    pub experiment_n: f64,
    pub relative_error: f64,
    pub particles: usize,
    pub bonds: u64,
    pub broken_bonds: u64,
    pub steps: u64,
    pub dt_s: f64,
    pub wall_s: f64,
    pub threads: usize,
    pub stop_reason: StopReason,
    /// Particles along the gauge (x) and across the section (y, z).
    pub lattice: [usize; 3],
    /// The ice: E, ρ and the critical stretches the test ran with.
    pub material: PmbSpec,
}

pub struct SpecimenResult {
    pub summary: SpecimenSummary,
    pub curve: Vec<CurvePoint>,
}

/// Progress report passed to the caller's callback.
pub struct Progress {
    pub step: u64,
    pub time_s: f64,
    pub force_n: f64,
    pub peak_n: f64,
    pub broken: u64,
}

/// Builds the specimen body and its grips (bottom = fixed grip at x < 0, top = moving grip).
pub fn build(cfg: &SpecimenConfig) -> (PdBody, BoundaryGroups, u8, u8, usize) {
    let n: Vec<usize> = (0..3)
        .map(|k| (cfg.size[k] / cfg.dx).round() as usize)
        .collect();
    let horizon = cfg.m * cfg.dx;
    let probe = crate::lattice::Stencil::new(cfg.dx, horizon, cfg.partial_volume);
    let grip = probe.reach.max(1) as usize;
    let nx = n[0] + 2 * grip;
    let lattice = Lattice::new(
        [nx, n[1], n[2]],
        cfg.dx,
        [-(grip as f64) * cfg.dx, 0.0, 0.0],
    );
    let mut pmb = Pmb {
        youngs_modulus: cfg.pmb.youngs_modulus,
        density: cfg.pmb.density,
        s0_tension: cfg.pmb.s0_tension,
        s0_compression: cfg.pmb.s0_compression,
        horizon,
    };
    if cfg.single_stretch {
        match cfg.load {
            Load::Tension => pmb.s0_compression = f64::INFINITY,
            Load::Compression => pmb.s0_tension = f64::INFINITY,
        }
    }
    let body = PdBody::new(
        lattice.clone(),
        pmb,
        cfg.partial_volume,
        cfg.surface_correction,
    );
    let mut bc = BoundaryGroups::free(lattice.len());
    let l2 = lattice.clone();
    let bottom = bc.add(Boundary::Fixed, |i| l2.coords(i)[0] < grip);
    let sign = match cfg.load {
        Load::Tension => 1.0,
        Load::Compression => -1.0,
    };
    let top = bc.add(Boundary::Velocity([sign * cfg.velocity, 0.0, 0.0]), |i| {
        l2.coords(i)[0] >= nx - grip
    });
    (body, bc, bottom, top, grip)
}

/// Runs a specimen test to failure.
pub fn run(cfg: &SpecimenConfig, mut progress: impl FnMut(&Progress)) -> SpecimenResult {
    let wall = Instant::now();
    let (mut body, bc, bottom, top, grip) = build(cfg);
    let dt = cfg.safety * body.stable_time_step(0.0);
    let lattice = body.lattice.clone();
    let vol = lattice.volume();
    let area = lattice.ny as f64 * lattice.dx * lattice.nz as f64 * lattice.dx;
    let gauge = (lattice.nx - 2 * grip) as f64 * lattice.dx;
    let l_eff = gauge + lattice.dx;
    let bottom_ids: Vec<usize> = bc.members(bottom).collect();
    let top_ids: Vec<usize> = bc.members(top).collect();
    let bonds = body.bond_count_initial();
    // Extensometer planes at the gauge's quarter points.
    let (q1, q3) = (
        grip + (lattice.nx - 2 * grip) / 4,
        grip + 3 * (lattice.nx - 2 * grip) / 4,
    );
    let plane = |ix: usize| -> Vec<usize> {
        (0..lattice.nz)
            .flat_map(|iz| (0..lattice.ny).map(move |iy| (iy, iz)))
            .map(|(iy, iz)| lattice.index(ix, iy, iz))
            .collect()
    };
    let (p1, p3) = (plane(q1), plane(q3));
    let ext_len = (q3 - q1) as f64 * lattice.dx;
    let sign = match cfg.load {
        Load::Tension => 1.0,
        Load::Compression => -1.0,
    };
    let s0 = match cfg.load {
        Load::Tension => cfg.pmb.s0_tension,
        Load::Compression => cfg.pmb.s0_compression,
    };
    // Strain guard: far beyond any failure strain of the material.
    let strain_limit = 6.0 * s0;
    let mut curve = Vec::new();
    let mut peak = 0.0f64;
    let mut strain_at_peak = 0.0;
    let mut step: u64 = 0;
    let reason;
    body.compute_bond_forces();
    loop {
        integrator::kick_drift(&mut body, &bc, dt);
        body.compute_bond_forces();
        integrator::kick(&mut body, &bc, dt);
        step += 1;
        let t = step as f64 * dt;
        let disp = cfg.velocity * t;
        let strain = disp / l_eff;
        // Load in the loading sense: positive when the specimen resists the grips.
        let fb: f64 = bottom_ids.iter().map(|&i| body.force[0][i] as f64).sum();
        let ft: f64 = top_ids.iter().map(|&i| body.force[0][i] as f64).sum();
        let force = sign * 0.5 * (fb - ft) * vol;
        if force > peak {
            peak = force;
            strain_at_peak = strain;
        }
        let failed = body.bonds_broken() > 0 && force < 0.5 * peak;
        if step.is_multiple_of(cfg.record_every as u64) || failed {
            let mean =
                |p: &[usize]| p.iter().map(|&i| body.u[0][i] as f64).sum::<f64>() / p.len() as f64;
            let mid_strain = sign * (mean(&p3) - mean(&p1)) / ext_len;
            curve.push(CurvePoint {
                time_s: t,
                displacement_m: disp,
                strain,
                force_n: force,
                stress_pa: force / area,
                mid_strain,
                broken_bonds: body.bonds_broken(),
            });
            if step.is_multiple_of(cfg.record_every as u64 * 50) {
                progress(&Progress {
                    step,
                    time_s: t,
                    force_n: force,
                    peak_n: peak,
                    broken: body.bonds_broken(),
                });
            }
        }
        if failed {
            reason = StopReason::Failed;
            break;
        }
        if strain > strain_limit {
            reason = StopReason::StrainLimit;
            break;
        }
    }
    let e_app = apparent_modulus(&curve, peak, strain_at_peak, |p| p.strain);
    let e_ext = apparent_modulus(&curve, peak, strain_at_peak, |p| p.mid_strain);
    let summary = SpecimenSummary {
        load: cfg.load,
        dx_m: cfg.dx,
        m: cfg.m,
        horizon_m: cfg.m * cfg.dx,
        single_stretch: cfg.single_stretch,
        surface_correction: cfg.surface_correction,
        partial_volume: cfg.partial_volume,
        critical_load_n: peak,
        strength_pa: peak / area,
        strain_at_peak,
        apparent_youngs_modulus_pa: e_app,
        extensometer_youngs_modulus_pa: e_ext,
        experiment_n: cfg.load.experiment_n(),
        relative_error: (peak - cfg.load.experiment_n()) / cfg.load.experiment_n(),
        particles: body.len(),
        bonds,
        broken_bonds: body.bonds_broken(),
        steps: step,
        dt_s: dt,
        wall_s: wall.elapsed().as_secs_f64(),
        threads: rayon::current_num_threads(),
        stop_reason: reason,
        lattice: [lattice.nx - 2 * grip, lattice.ny, lattice.nz],
        material: cfg.pmb.clone(),
    };
    SpecimenResult { summary, curve }
}

/// Least-squares slope of stress against strain over the part of the curve where the load
/// lies between 10% and 60% of the peak, before the peak; `strain` picks the strain measure.
pub fn apparent_modulus(
    curve: &[CurvePoint],
    peak: f64,
    strain_at_peak: f64,
    strain: impl Fn(&CurvePoint) -> f64,
) -> f64 {
    let pts: Vec<&CurvePoint> = curve
        .iter()
        .take_while(|p| p.strain <= strain_at_peak)
        .filter(|p| p.force_n > 0.1 * peak && p.force_n < 0.6 * peak)
        .collect();
    if pts.len() < 2 {
        return f64::NAN;
    }
    let n = pts.len() as f64;
    let mx = pts.iter().map(|p| strain(p)).sum::<f64>() / n;
    let my = pts.iter().map(|p| p.stress_pa).sum::<f64>() / n;
    let sxy: f64 = pts
        .iter()
        .map(|p| (strain(p) - mx) * (p.stress_pa - my))
        .sum();
    let sxx: f64 = pts.iter().map(|p| (strain(p) - mx).powi(2)).sum();
    sxy / sxx
}

impl SpecimenResult {
    /// Writes `force_displacement.csv` and `summary.json` into `dir`.
    pub fn write(&self, dir: &std::path::Path) -> std::io::Result<()> {
        std::fs::create_dir_all(dir)?;
        let mut s = String::from(
            "time_s,displacement_m,strain,force_n,stress_pa,extensometer_strain,broken_bonds\n",
        );
        for p in &self.curve {
            s.push_str(&format!(
                "{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{}\n",
                p.time_s,
                p.displacement_m,
                p.strain,
                p.force_n,
                p.stress_pa,
                p.mid_strain,
                p.broken_bonds
            ));
        }
        crate::output::write_atomic(dir.join("force_displacement.csv"), s.as_bytes())?;
        if !self.curve.is_empty() {
            let plot = crate::output::LinePlot {
                title: format!(
                    "Ice specimen, {}: dx = {} mm, m = {}",
                    self.summary.load.name(),
                    self.summary.dx_m * 1e3,
                    self.summary.m
                ),
                x_label: "grip displacement (mm)".into(),
                y_label: "load (kN)".into(),
                series: vec![crate::output::Series::new(
                    "peridynamics",
                    self.curve.iter().map(|p| p.displacement_m * 1e3).collect(),
                    self.curve.iter().map(|p| p.force_n / 1e3).collect(),
                )],
                ..Default::default()
            };
            crate::output::line_plot_png(dir.join("force_displacement.png"), &plot)
                .map_err(|e| std::io::Error::other(e.to_string()))?;
        }
        let json = serde_json::to_string_pretty(&self.summary).expect("summary serialises");
        crate::output::write_atomic(dir.join("summary.json"), json.as_bytes())
    }
}

/// One case of the convergence study.
#[derive(Clone, Debug, serde::Serialize)]
pub struct ConvergenceRow {
    pub dx_m: f64,
    pub m: f64,
    pub horizon_m: f64,
    pub critical_load_n: f64,
    pub relative_error: f64,
    pub strength_pa: f64,
    pub apparent_youngs_modulus_pa: f64,
    pub particles: usize,
    pub steps: u64,
    pub wall_s: f64,
}

impl From<&SpecimenSummary> for ConvergenceRow {
    fn from(s: &SpecimenSummary) -> Self {
        ConvergenceRow {
            dx_m: s.dx_m,
            m: s.m,
            horizon_m: s.horizon_m,
            critical_load_n: s.critical_load_n,
            relative_error: s.relative_error,
            strength_pa: s.strength_pa,
            apparent_youngs_modulus_pa: s.apparent_youngs_modulus_pa,
            particles: s.particles,
            steps: s.steps,
            wall_s: s.wall_s,
        }
    }
}

/// The study as two Markdown tables in the paper's layout (rows dx, columns m): critical loads
/// (N) and relative errors |F − F_exp| / F_exp. Missing cases show as "–".
pub fn convergence_markdown(
    load: Load,
    rows: &[ConvergenceRow],
    dxs: &[f64],
    ms: &[f64],
) -> String {
    let find = |dx: f64, m: f64| {
        rows.iter()
            .find(|r| (r.dx_m - dx).abs() < 1e-12 && (r.m - m).abs() < 1e-12)
    };
    let mut s = format!(
        "Critical load (N), {} — experiment {:.1} N\n\n| dx (mm) |",
        load.name(),
        load.experiment_n()
    );
    for m in ms {
        s.push_str(&format!(" m = {m} |"));
    }
    s.push_str("\n|---|");
    s.push_str(&"---|".repeat(ms.len()));
    s.push('\n');
    let mut err = s.replace("Critical load (N)", "Relative error");
    for &dx in dxs {
        s.push_str(&format!("| {} |", dx * 1e3));
        err.push_str(&format!("| {} |", dx * 1e3));
        for &m in ms {
            match find(dx, m) {
                Some(r) => {
                    s.push_str(&format!(" {:.1} |", r.critical_load_n));
                    err.push_str(&format!(" {:.3} |", r.relative_error.abs()));
                }
                None => {
                    s.push_str(" – |");
                    err.push_str(" – |");
                }
            }
        }
        s.push('\n');
        err.push('\n');
    }
    format!("{s}\n{err}")
}
