//! `icepd bench`: times the hot paths on the paper's plate.
use crate::{flag_out_of_range, input_error, peak_rss_bytes};
use anyhow::Result;
use clap::{Args, ValueEnum};
use icepd::bonds::{PdBody, SurfaceCorrection};
use icepd::integrator::{self, BoundaryGroups};
use icepd::lattice::{Lattice, PartialVolume};
use icepd::material::Pmb;
use std::time::Instant;

#[derive(Clone, Copy, Debug, ValueEnum, PartialEq, Eq)]
pub enum BenchCase {
    /// Bond forces, bond breaking and Verlet integration on a bare plate.
    Plate,
    /// Contact alone (structure–ice and ice–ice) with the paper's 5.1 bow pressed 0.2 m into
    /// the sheet.
    Contact,
    /// A full ship step (bonds, contact, buoyancy, outputs every N steps) on the paper's 5.1
    /// case, the bow pressed 0.2 m into the sheet.
    Ship,
}

/// Bond kernel choice for the benchmark.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum KernelChoice {
    /// The fastest this CPU runs.
    Auto,
    Portable,
    Avx512,
}

#[derive(Args, Debug)]
pub struct BenchArgs {
    #[arg(long, value_enum, default_value_t = BenchCase::Plate)]
    pub case: BenchCase,
    #[arg(long, default_value_t = 200)]
    pub nx: usize,
    #[arg(long, default_value_t = 240)]
    pub ny: usize,
    #[arg(long, default_value_t = 4)]
    pub nz: usize,
    /// Horizon ratio δ/dx.
    #[arg(long, default_value_t = 3.015)]
    pub m: f64,
    #[arg(long, default_value_t = 200)]
    pub steps: u64,
    /// Surface correction (the plate benchmark compares with LAMMPS, which has none).
    #[arg(long, value_enum, default_value_t = crate::OnOff::Off)]
    pub surface_correction: crate::OnOff,
    /// Partial volumes (LAMMPS peri/pmb counts whole cells).
    #[arg(long, value_enum, default_value_t = crate::OnOff::Off)]
    pub partial_volume: crate::OnOff,
    /// Bond kernel (auto: AVX-512 where the CPU has it).
    #[arg(long, value_enum, default_value_t = KernelChoice::Auto)]
    pub kernel: KernelChoice,
    /// `--case ship|contact`: start from the checkpoint of the run in this folder (its
    /// `checkpoint.bin` and `scenario.resolved.toml`, left unchanged) instead of the paper's
    /// 5.1 case at first contact: the late steps of a run, with the ice broken.
    #[arg(long, value_name = "DIR")]
    pub from: Option<std::path::PathBuf>,
    /// `--case ship`: steps as `icepd run` takes them, each step's last half kick done in the
    /// next step's first pass (on), or every step complete on its own (off); the same results.
    #[arg(long, value_enum, default_value_t = crate::OnOff::On)]
    pub fused_kick: crate::OnOff,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

fn select_kernel(body: &mut icepd::bonds::PdBody, k: KernelChoice) -> Result<&'static str> {
    use icepd::bonds::Kernel;
    let want = match k {
        KernelChoice::Auto => Kernel::best(),
        KernelChoice::Portable => Kernel::Portable,
        KernelChoice::Avx512 => Kernel::Avx512,
    };
    if !want.is_available() {
        return Err(input_error(format!(
            "--kernel {}: not available on this CPU/build (allowed: auto, portable)",
            want.name()
        )));
    }
    Ok(body.set_kernel(want).name())
}

pub fn run(a: &BenchArgs) -> Result<()> {
    if a.nx < 4 || a.ny < 4 || a.nz < 1 || a.nx * a.ny * a.nz > 100_000_000 {
        return Err(input_error(format!(
            "--nx {} --ny {} --nz {}: need nx, ny ≥ 4, nz ≥ 1 and at most 10⁸ particles",
            a.nx, a.ny, a.nz
        )));
    }
    if a.steps == 0 {
        return Err(flag_out_of_range("--steps", 0, "≥ 1"));
    }
    // The scenario's range of the horizon ratio (ice.horizon_ratio).
    if !(a.m.is_finite() && (1.0..=6.0).contains(&a.m)) {
        return Err(flag_out_of_range(
            "--m",
            a.m,
            "[1, 6] (the horizon ratio δ/dx; the paper's 3.015)",
        ));
    }
    let out = match a.case {
        BenchCase::Plate => plate(a)?,
        BenchCase::Contact => ship(a, true)?,
        BenchCase::Ship => ship(a, false)?,
    };
    if a.json {
        println!("{}", serde_json::to_string_pretty(&out)?);
    } else {
        println!(
            "{:?}: {} particles, {} directed bonds, {} steps on {} threads: {:.3} ms/step, {:.3e} directed bond evaluations/s, peak memory {:.0} MB",
            a.case,
            out["particles"],
            out["bonds"],
            out["steps"],
            out["threads"],
            out["ms_per_step"].as_f64().unwrap_or(f64::NAN),
            out["bond_evals_per_s"].as_f64().unwrap_or(f64::NAN),
            out["peak_rss_bytes"].as_f64().unwrap_or(0.0) / 1e6
        );
    }
    Ok(())
}

fn plate(a: &BenchArgs) -> Result<serde_json::Value> {
    // The paper's plate: dx = 0.125 m, δ = m·dx, E = 1.8 GPa, ρ = 920, s0 = 0.000625.
    let dx = 0.125;
    let lattice = Lattice::new([a.nx, a.ny, a.nz], dx, [0.0; 3]);
    let mut pmb = Pmb::paper_ice(a.m * dx);
    pmb.s0_compression = pmb.s0_tension;
    let pv = match a.partial_volume {
        crate::OnOff::On => PartialVolume::Linear,
        crate::OnOff::Off => PartialVolume::Off,
    };
    let sc = match a.surface_correction {
        crate::OnOff::On => SurfaceCorrection::Energy,
        crate::OnOff::Off => SurfaceCorrection::Off,
    };
    let mut body = PdBody::new(lattice, pmb, pv, sc);
    let kernel = select_kernel(&mut body, a.kernel)?;
    let bc = BoundaryGroups::free(body.len());
    // A small smooth velocity field so bonds stretch (no breaking within the run).
    for i in 0..body.len() {
        let p = body.lattice.position(i);
        body.v[2][i] = (1e-3 * (p[0] * 0.3).sin() * (p[1] * 0.2).cos()) as icepd::bonds::Real;
    }
    let dt = 0.8 * body.stable_time_step(0.0);
    let bonds = 2 * body.bond_count_initial();
    body.compute_bond_forces();
    let warm = 5.min(a.steps);
    for _ in 0..warm {
        integrator::kick_drift(&mut body, &bc, dt);
        body.compute_bond_forces();
        integrator::kick(&mut body, &bc, dt);
    }
    let t = Instant::now();
    for _ in 0..a.steps {
        integrator::kick_drift(&mut body, &bc, dt);
        body.compute_bond_forces();
        integrator::kick(&mut body, &bc, dt);
    }
    let s = t.elapsed().as_secs_f64();
    Ok(serde_json::json!({
        "case": "plate",
        "kernel": kernel,
        "particles": body.len(),
        "bonds": bonds,
        "steps": a.steps,
        "threads": rayon::current_num_threads(),
        "ms_per_step": 1e3 * s / a.steps as f64,
        "bond_evals_per_s": bonds as f64 * a.steps as f64 / s,
        "ns_per_particle_step": 1e9 * s / (a.steps as f64 * body.len() as f64),
        "peak_rss_bytes": peak_rss_bytes(),
        "dt_s": dt,
    }))
}

fn ship(a: &BenchArgs, contact_only: bool) -> Result<serde_json::Value> {
    if let Some(dir) = &a.from {
        return ship_from(a, dir, contact_only);
    }
    let (mut s, _) = crate::cmd_run::load(Some(std::path::Path::new(
        "scenarios/paper-5.1-level-ice.toml",
    )))
    .or_else(|_| {
        let s = icepd::scenario::Scenario::from_toml(include_str!(
            "../../../scenarios/paper-5.1-level-ice.toml"
        ))
        .map_err(|e| input_error(e.to_string()))?;
        Ok::<_, anyhow::Error>((s, String::new()))
    })?;
    s.run.snapshot_interval_s = 0.0;
    let mut sim = icepd::sim::Simulation::new(&s).map_err(|e| input_error(e.to_string()))?;
    let kernel = select_kernel(&mut sim.ice, a.kernel)?;
    // The structure starts clear of the ice by the gap plus the contact range: press it 0.2 m
    // into the sheet (the first phase of contact).
    let range = 2.0 * s.contact.radius_factor * sim.ice.lattice.dx;
    sim.structure.position.x += s.structure.start_gap_m + range + 0.2;
    let bonds = 2 * sim.ice.bond_count_initial();
    let mut csv = Vec::new();
    let t = Instant::now();
    if contact_only {
        for _ in 0..a.steps {
            sim.contact_forces();
        }
    } else {
        for k in 0..a.steps {
            let f = ship_step(&mut sim, a.fused_kick);
            if k % s.run.load_every as u64 == 0 {
                csv.push(f);
            }
        }
        sim.finish_kick();
    }
    let secs = t.elapsed().as_secs_f64();
    Ok(ship_json(&sim, kernel, bonds, a.steps, secs, contact_only))
}

/// One step of the ship benchmark, with or without the fused half kick.
fn ship_step(sim: &mut icepd::sim::Simulation, fused: crate::OnOff) -> [f64; 3] {
    match fused {
        crate::OnOff::On => sim.step_deferring_kick(),
        crate::OnOff::Off => sim.step(),
    }
}

/// `--case ship|contact --from DIR`: steps on from a run's checkpoint, in memory (the run's
/// folder is only read).
fn ship_from(
    a: &BenchArgs,
    dir: &std::path::Path,
    contact_only: bool,
) -> Result<serde_json::Value> {
    if !dir.join("checkpoint.bin").is_file() {
        return Err(input_error(format!(
            "--from {}: no checkpoint.bin there (a run interrupted with a checkpoint is needed)",
            dir.display()
        )));
    }
    // The checkpoint must match its scenario exactly; this loop writes no outputs anyway.
    let (s, _) = crate::cmd_run::load(Some(&dir.join("scenario.resolved.toml")))?;
    let mut sim = icepd::sim::load_checkpoint(dir, &s).map_err(|e| input_error(e.to_string()))?;
    let kernel = select_kernel(&mut sim.ice, a.kernel)?;
    sim.timings = Default::default();
    let rebuilds0 = sim.ice_contact.rebuilds;
    let bonds = 2 * sim.ice.bond_count_initial();
    let t = Instant::now();
    // The structure contact's culling, summed over the steps.
    let mut culling = [0usize; 3];
    for _ in 0..a.steps {
        if contact_only {
            sim.contact_forces();
        } else {
            ship_step(&mut sim, a.fused_kick);
        }
        let c = &sim.structure_contact;
        for (sum, v) in culling
            .iter_mut()
            .zip([c.blocks_skipped, c.anchored, c.evaluated])
        {
            *sum += v;
        }
    }
    sim.finish_kick();
    let secs = t.elapsed().as_secs_f64();
    let mut out = ship_json(&sim, kernel, bonds, a.steps, secs, contact_only);
    let per_step = culling.map(|v| v as f64 / a.steps as f64);
    out["structure_contact_per_step"] = serde_json::json!({
        "blocks": sim.ice.len().div_ceil(icepd::integrator::MOTION_BLOCK),
        "blocks_skipped": per_step[0],
        "particles_anchored": per_step[1],
        "particles_evaluated": per_step[2],
    });
    out["from"] = serde_json::json!(dir.display().to_string());
    out["t_s"] = serde_json::json!(sim.time);
    out["broken_bonds"] = serde_json::json!(sim.ice.bonds_broken());
    out["ice_contact_pairs"] = serde_json::json!(sim.ice_contact.pairs);
    out["ice_contact_candidates"] = serde_json::json!(sim.ice_contact.candidates());
    out["ice_contact_fast"] = serde_json::json!(sim.ice_contact.fast);
    out["ice_contact_rebuilds"] = serde_json::json!(sim.ice_contact.rebuilds - rebuilds0);
    out["ice_contact_rebuild_ms_per_step"] =
        serde_json::json!(1e3 * sim.ice_contact.rebuild_s / a.steps as f64);
    Ok(out)
}

fn ship_json(
    sim: &icepd::sim::Simulation,
    kernel: &str,
    bonds: u64,
    steps: u64,
    secs: f64,
    contact_only: bool,
) -> serde_json::Value {
    let per_step = |v: f64| 1e3 * v / steps as f64;
    let t = &sim.timings;
    serde_json::json!({
        "case": if contact_only { "contact" } else { "ship" },
        "kernel": kernel,
        "particles": sim.ice.len(),
        "bonds": bonds,
        "steps": steps,
        "threads": rayon::current_num_threads(),
        "ms_per_step": 1e3 * secs / steps as f64,
        "bond_evals_per_s": bonds as f64 * steps as f64 / secs,
        "timings": sim.timings,
        "ms_per_step_split": {
            "integrate": per_step(t.integrate_s),
            "bonds": per_step(t.bonds_s),
            "body_forces": per_step(t.body_forces_s),
            "structure_contact": per_step(t.structure_contact_s),
            "ice_contact": per_step(t.ice_contact_s),
        },
        "peak_rss_bytes": peak_rss_bytes(),
        "dt_s": sim.dt,
    })
}
