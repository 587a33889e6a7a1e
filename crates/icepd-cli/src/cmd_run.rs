//! `icepd run` and `icepd check`: level-ice scenarios.
use crate::{input_error, peak_rss_bytes, prepare_out_dir};
use anyhow::{Context, Result};
use clap::Args;
use icepd::scenario::Scenario;
use icepd::sim::{self, Simulation};
use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};

/// The demo scenario, built into the binary so `icepd run` works from anywhere.
pub const DEMO_TOML: &str = include_str!("../../../scenarios/demo.toml");

#[derive(Args, Debug)]
pub struct RunArgs {
    /// Scenario file (TOML); default: the built-in demo (scenarios/demo.toml).
    pub scenario: Option<PathBuf>,
    /// Output folder (default: runs/<scenario name>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Allow writing into a folder that already holds a run's results.
    #[arg(long)]
    pub overwrite: bool,
    /// Accept a time step above the stable limit.
    #[arg(long)]
    pub force: bool,
}

#[derive(Args, Debug)]
pub struct CheckArgs {
    /// Scenario file (TOML); default: the built-in demo.
    pub scenario: Option<PathBuf>,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

/// Reads and validates a scenario; errors name the file and the key or line.
pub fn load(path: Option<&Path>) -> Result<(Scenario, String)> {
    let (text, name) = match path {
        Some(p) => (
            std::fs::read_to_string(p)
                .map_err(|e| input_error(format!("cannot read scenario {}: {e}", p.display())))?,
            p.file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "run".into()),
        ),
        None => (DEMO_TOML.to_string(), "demo".to_string()),
    };
    let shown = path
        .map(|p| p.display().to_string())
        .unwrap_or_else(|| "scenarios/demo.toml (built in)".into());
    let s = Scenario::from_toml(&text).map_err(|e| input_error(format!("{shown}: {e}")))?;
    Ok((s, name))
}

fn check_dt(sim: &Simulation, force: bool) -> Result<()> {
    if sim.dt > sim.stable_dt && !force {
        return Err(input_error(format!(
            "run.dt_s = {:.4e}: above the stable limit {:.4e} s (Silling–Askari with contact); lower it or pass --force",
            sim.dt, sim.stable_dt
        )));
    }
    Ok(())
}

pub fn check(a: &CheckArgs) -> Result<()> {
    let (s, _) = load(a.scenario.as_deref())?;
    let sim = Simulation::new(&s).map_err(|e| input_error(e.to_string()))?;
    let r = sim.resolved();
    // Rough wall-time estimate from the measured kernel throughput on this machine class.
    let est_s = r.steps as f64 * (r.bonds as f64 * 2.5e-9 + r.particles as f64 * 60e-9)
        / rayon::current_num_threads() as f64;
    if a.json {
        let mut v = serde_json::to_value(&r)?;
        v["estimated_wall_s"] = serde_json::json!(est_s);
        println!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        println!("scenario: {}", s.title);
        println!(
            "ice lattice: {} × {} × {} = {} particles, dx = {} m, horizon = {:.4} m",
            r.lattice[0], r.lattice[1], r.lattice[2], r.particles, r.dx_m, r.horizon_m
        );
        println!(
            "bonds: {} unique ({} directed); fixed particles: {}",
            r.bonds,
            2 * r.bonds,
            r.fixed_particles
        );
        println!(
            "structure: {} particles, starts at x = {:.3} m, speed {:.4} m/s",
            r.structure_particles, r.structure_start_x_m, r.speed_m_per_s
        );
        println!(
            "time step: {:.4e} s (stable limit {:.4e} s); {} steps for {} s",
            r.dt_s, r.stable_dt_s, r.steps, s.run.duration_s
        );
        println!(
            "memory estimate: {:.1} MB; estimated wall time: {:.0} s on {} threads",
            r.memory_estimate_bytes as f64 / 1e6,
            est_s,
            rayon::current_num_threads()
        );
    }
    Ok(())
}

pub fn run(a: &RunArgs) -> Result<()> {
    let (s, name) = load(a.scenario.as_deref())?;
    // Without --out, a fresh folder: runs/<name>, or runs/<name>-2, -3, … if taken.
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| fresh_dir(Path::new("runs"), &name));
    {
        let sim = Simulation::new(&s).map_err(|e| input_error(e.to_string()))?;
        check_dt(&sim, a.force)?;
        let r = sim.resolved();
        tracing::info!(
            "{}: {} particles, {} bonds, structure {} particles, dt {:.3e} s, {} steps",
            if s.title.is_empty() { &name } else { &s.title },
            r.particles,
            r.bonds,
            r.structure_particles,
            r.dt_s,
            r.steps
        );
    }
    prepare_out_dir(&out, "summary.json", a.overwrite)?;
    let bar = if std::io::stderr().is_terminal() {
        let b = ProgressBar::new(0);
        b.set_style(
            ProgressStyle::with_template("{bar:40} {pos}/{len} steps  {msg}  ETA {eta}")
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        Some(b)
    } else {
        None
    };
    let summary = sim::run(&s, &out, |p| {
        if let Some(b) = &bar {
            b.set_length(p.steps);
            b.set_position(p.step);
            b.set_message(format!("t {:.2} s  Fx {:.3} MN  broken {}", p.time_s, p.load_n[0] / 1e6, p.broken));
        } else {
            tracing::info!(
                "step {:>9}/{}  t {:>8.4} s  Fx {:>10.4} MN  Fy {:>9.4} MN  Fz {:>9.4} MN  broken {:>9}  {:.2} ms/step",
                p.step,
                p.steps,
                p.time_s,
                p.load_n[0] / 1e6,
                p.load_n[1] / 1e6,
                p.load_n[2] / 1e6,
                p.broken,
                1e3 * p.wall_per_step_s
            );
        }
    })
    .with_context(|| format!("running {}", name))?;
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    println!(
        "mean resistance {:.0} N (Lindqvist {:.0} N), max {:.0} N, mean vertical {:.0} N, load period {:.2} s; {} steps of {:.3e} s in {:.1} s ({:.2} ms/step), peak memory {:.0} MB",
        summary.mean_resistance_n,
        summary.lindqvist_resistance_n,
        summary.max_resistance_n,
        summary.mean_vertical_n,
        summary.load_period_s,
        summary.steps,
        summary.dt_s,
        summary.wall_s,
        summary.ms_per_step,
        peak_rss_bytes() as f64 / 1e6
    );
    println!(
        "results in {}/ (summary.json, ice_load.csv, plots/, images/, vtk/ice.pvd)",
        out.display()
    );
    Ok(())
}

/// `base/name` if it holds no results yet, else the first free `base/name-k`.
pub fn fresh_dir(base: &Path, name: &str) -> PathBuf {
    let first = base.join(name);
    if !first.join("summary.json").exists() {
        return first;
    }
    (2..)
        .map(|k| base.join(format!("{name}-{k}")))
        .find(|d| !d.exists())
        .expect("some folder name is free")
}
