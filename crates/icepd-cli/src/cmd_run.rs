//! `icepd run` and `icepd check`: level-ice scenarios.
use crate::{flag_out_of_range, input_error, Interrupted};
use anyhow::{Context, Result};
use clap::Args;
use icepd::bodies::mesh::MeshBody;
use icepd::bodies::{Geometry, Shape, ShapeConfig};
use icepd::checkpoint;
use icepd::output::folder::{self, ResultKind};
use icepd::record::{machine_memory_bytes, peak_rss_bytes, RunInfo};
use icepd::scenario::Scenario;
use icepd::sim::{self, RunOptions, RunOutcome, SimError, Simulation, CHECKPOINT_FILE};
use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// The demo scenario, built into the binary so `icepd run` works from anywhere.
pub const DEMO_TOML: &str = include_str!("../../../scenarios/demo.toml");

#[derive(Args, Debug)]
pub struct RunArgs {
    /// Scenario file (TOML); default: the built-in demo (scenarios/demo.toml), or with
    /// --resume the run's own scenario.resolved.toml.
    pub scenario: Option<PathBuf>,
    /// Output folder (default: runs/<scenario name>).
    #[arg(long, conflicts_with = "resume")]
    pub out: Option<PathBuf>,
    /// Allow writing into a folder that already holds a run: its results are replaced and its
    /// snapshots (damage images, VTU frames, plots) removed. Never another command's results.
    #[arg(long, conflicts_with = "resume")]
    pub overwrite: bool,
    /// Accept a time step above the stable limit, or a memory estimate above the machine's RAM.
    #[arg(long)]
    pub force: bool,
    /// Continue the interrupted run in DIR from its checkpoint. A scenario given as well must
    /// resolve to the same one.
    #[arg(long, value_name = "DIR")]
    pub resume: Option<PathBuf>,
    /// Set a scenario key before the run (repeatable), e.g. `--set water.buoyancy=hydrostatic`
    /// or `--set ice.layers=2`. VALUE is TOML (a number, true, "text"); a bare word is text.
    #[arg(long = "set", value_name = "KEY=VALUE", conflicts_with = "resume")]
    pub set: Vec<String>,
    /// Write a checkpoint every N steps (overrides run.checkpoint_every_steps; 0 = off).
    #[arg(long, value_name = "N")]
    pub checkpoint_every_steps: Option<u64>,
    /// Write a checkpoint every MIN minutes of wall time (overrides run.checkpoint_every_min;
    /// 0 = off).
    #[arg(long, value_name = "MIN", allow_negative_numbers = true)]
    pub checkpoint_every_min: Option<f64>,
}

#[derive(Args, Debug)]
pub struct CheckArgs {
    /// Scenario file (TOML); default: the built-in demo.
    pub scenario: Option<PathBuf>,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
    /// Accept a time step above the stable limit, or a memory estimate above the machine's RAM.
    #[arg(long)]
    pub force: bool,
    /// Set a scenario key (repeatable), as for `icepd run`.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
}

/// Reads and validates a scenario; errors name the file and the key or line.
pub fn load(path: Option<&Path>) -> Result<(Scenario, String)> {
    load_with(path, &[])
}

/// [`load`] with `KEY=VALUE` settings applied first (the command line's `--set`); an unknown
/// key path or a bad value is an input error that names it.
pub fn load_with(path: Option<&Path>, sets: &[String]) -> Result<(Scenario, String)> {
    let (text, name) = match path {
        Some(p) => (
            icepd::scenario::with_paths_from(
                &std::fs::read_to_string(p).map_err(|e| {
                    input_error(format!("cannot read scenario {}: {e}", p.display()))
                })?,
                p.parent().unwrap_or(Path::new("")),
            ),
            p.file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "run".into()),
        ),
        None => (DEMO_TOML.to_string(), "demo".to_string()),
    };
    let shown = path
        .map(|p| p.display().to_string())
        .unwrap_or_else(|| "scenarios/demo.toml (built in)".into());
    if sets.is_empty() {
        let s = Scenario::from_toml(&text).map_err(|e| input_error(format!("{shown}: {e}")))?;
        return Ok((s, name));
    }
    let s = icepd::sweep::scenario_with_settings(&text, sets, &working_dir()?)
        .map_err(|e| input_error(format!("{shown}: {e}")))?;
    Ok((s, name))
}

/// The folder a relative path given on the command line is taken from.
pub fn working_dir() -> Result<PathBuf> {
    std::env::current_dir()
        .map_err(|e| input_error(format!("cannot read the working directory: {e}")))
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

/// Refuses a run that would need more memory than the machine has (unless `force`).
pub fn check_memory(estimate: u64, machine: Option<u64>, force: bool) -> Result<()> {
    if let Some(total) = machine {
        if estimate > total && !force {
            return Err(input_error(format!(
                "memory estimate {:.2} GB exceeds the machine's {:.2} GB (MemTotal in /proc/meminfo): \
                 fewer particles (ice.layers, ice.length_m, ice.width_m, ice.horizon_ratio) or pass --force",
                estimate as f64 / 1e9,
                total as f64 / 1e9
            )));
        }
    }
    Ok(())
}

/// Every check before any work: memory (before anything is allocated), the set-up itself
/// (placement of the structure) and the time step. Returns the built simulation.
pub fn preflight(s: &Scenario, shown: &str, force: bool) -> Result<Simulation> {
    check_memory(sim::memory_estimate(s), machine_memory_bytes(), force)
        .map_err(|e| input_error(format!("{shown}: {e}")))?;
    let sim = Simulation::new(s).map_err(|e| input_error(format!("{shown}: {e}")))?;
    check_dt(&sim, force).map_err(|e| input_error(format!("{shown}: {e}")))?;
    // Not an error: a structure parked clear of the ice is how a floating sheet is checked.
    let reach_s = sim.reaches_ice_at_s();
    if reach_s >= s.run.duration_s {
        tracing::warn!(
            "{shown}: the structure {}, not before run.duration_s = {} s ends: the run records no ice load",
            if reach_s.is_finite() {
                format!("reaches the ice at t = {reach_s:.4} s")
            } else {
                "passes the ice by".to_string()
            },
            s.run.duration_s
        );
    }
    Ok(sim)
}

fn shown_name(path: Option<&Path>) -> String {
    path.map(|p| p.display().to_string())
        .unwrap_or_else(|| "scenarios/demo.toml (built in)".into())
}

/// Whole-run wall time per step over the time of a step of the intact sheet before contact,
/// as measured on the committed runs (docs/performance.md, "Estimated wall time"): 0.85–1.1
/// with icepd's full model, where few particles break loose, up to 2.0 as published, where the
/// bow pulverises a channel and the contact search has many free particles. The estimate is
/// the middle, the range is printed with it.
pub(crate) const WHOLE_RUN_FACTOR: [f64; 3] = [0.85, 1.3, 2.0];

/// Wall time of one step of `sim` on this machine and thread count (s), with the structure
/// still clear of the ice: the mean over at least 0.25 s and 10 steps (at most 1,000), after
/// two untimed steps that build the contact lists.
pub(crate) fn probe_step_s(sim: &mut Simulation) -> f64 {
    sim.step();
    sim.step();
    let t = Instant::now();
    let mut n = 0u32;
    while n < 10 || (t.elapsed().as_secs_f64() < 0.25 && n < 1000) {
        sim.step();
        n += 1;
    }
    t.elapsed().as_secs_f64() / n as f64
}

/// The mesh file and shape of a scenario whose structure is a mesh.
fn mesh_of<'a>(s: &Scenario, sim: &'a Simulation) -> Option<(String, &'a MeshBody)> {
    match (&s.structure.shape, &sim.structure.shape) {
        (ShapeConfig::Mesh(c), Shape::Mesh(m)) => Some((c.file.display().to_string(), m)),
        _ => None,
    }
}

pub fn check(a: &CheckArgs) -> Result<()> {
    let (s, _) = load_with(a.scenario.as_deref(), &a.set)?;
    let mut sim = preflight(&s, &shown_name(a.scenario.as_deref()), a.force)?;
    let r = sim.resolved();
    let probe_s = probe_step_s(&mut sim);
    let [lo_s, est_s, hi_s] = WHOLE_RUN_FACTOR.map(|f| r.steps as f64 * probe_s * f);
    if a.json {
        let mut v = serde_json::to_value(&r)?;
        v["estimated_wall_s"] = serde_json::json!(est_s);
        v["estimated_wall_range_s"] = serde_json::json!([lo_s, hi_s]);
        v["probe_ms_per_step"] = serde_json::json!(1e3 * probe_s);
        v["load_row_s"] = serde_json::json!(r.dt_s * s.run.load_every as f64);
        v["lattice_line_hz"] = serde_json::json!(r.speed_m_per_s / r.dx_m);
        if let Some((file, m)) = mesh_of(&s, &sim) {
            let (lo, hi) = m.mesh.bounding_box();
            v["mesh"] = serde_json::json!({
                "file": file,
                "triangles": m.mesh.triangle_count(),
                "vertices": m.mesh.vertex_count(),
                "volume_m3": m.mesh.volume(),
                "area_m2": m.mesh.area(),
                "box_m": [lo.to_array(), hi.to_array()],
                "turned_outward": m.mesh.was_flipped(),
                "waterline_entrance_m": m.waterline_entrance_m,
            });
        }
        if let Some(m) = &s.structure.mount {
            v["mount"] = serde_json::json!({
                "mass_kg": m.mass_kg,
                "natural_frequency_hz": m.natural_frequency_hz,
                "damping_ratio": m.damping_ratio,
                "stiffness_n_per_m": m.stiffness_n_per_m(),
                "damping_n_s_per_m": m.damping_n_s_per_m(),
                "directions": m.directions,
                "steps_per_period": 1.0 / (m.natural_frequency_hz * r.dt_s),
            });
        }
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
        if let (Some(f), Some(c)) = (r.floes, &s.ice.floes) {
            println!(
                "floes: {} (mean size {} m, seed {}), {} bonds cut between them before the first step",
                f.floes, c.mean_size_m, c.seed, f.bonds_cut
            );
        }
        println!(
            "structure: {} particles, starts at x = {:.3} m, speed {:.4} m/s, reaches the ice at t = {:.3} s",
            r.structure_particles, r.structure_start_x_m, r.speed_m_per_s, r.reaches_ice_at_s
        );
        if let Some((file, m)) = mesh_of(&s, &sim) {
            let (lo, hi) = m.mesh.bounding_box();
            let f = |v: [f64; 3]| format!("({:.3}, {:.3}, {:.3})", v[0], v[1], v[2]);
            println!(
                "mesh: {file}: {} triangles, {} vertices, volume {:.4} m³, area {:.4} m², box {} – {} m in the body frame, waterline entrance {:.3} m{}",
                m.mesh.triangle_count(),
                m.mesh.vertex_count(),
                m.mesh.volume(),
                m.mesh.area(),
                f(lo.to_array()),
                f(hi.to_array()),
                m.waterline_entrance_m,
                if m.mesh.was_flipped() {
                    "; its triangles were wound inward and are turned outward"
                } else {
                    ""
                }
            );
        }
        if let Some(m) = &s.structure.mount {
            println!(
                "mount: {:.4e} kg at {} Hz, damping ratio {} (k = {:.4e} N/m, c = {:.4e} N s/m), free along {}; 1 MN moves it {:.3} mm; {:.0} steps a period",
                m.mass_kg,
                m.natural_frequency_hz,
                m.damping_ratio,
                m.stiffness_n_per_m(),
                m.damping_n_s_per_m(),
                m.directions
                    .iter()
                    .map(|a| format!("{a:?}").to_lowercase())
                    .collect::<Vec<_>>()
                    .join(", "),
                1e9 / m.stiffness_n_per_m(),
                1.0 / (m.natural_frequency_hz * r.dt_s)
            );
        }
        println!(
            "fixed edges: {}",
            describe_clearance(&r.fixed_edge_clearance)
        );
        println!(
            "water: buoyancy \"{}\"; the sheet's characteristic length l = {:.3} m; added mass {}",
            s.water.buoyancy.name(),
            r.characteristic_length_m,
            if r.added_mass_kg_per_m2 > 0.0 {
                format!(
                    "{:.0} kg/m² (L = {} l = {:.3} m, {:.1}× the ice's {:.0} kg/m²)",
                    r.added_mass_kg_per_m2,
                    s.water.added_mass_factor,
                    r.added_mass_kg_per_m2 / s.water.density,
                    r.added_mass_kg_per_m2 / (s.ice.density_kg_m3 * s.ice.thickness_m),
                    s.ice.density_kg_m3 * s.ice.thickness_m
                )
            } else {
                "none".into()
            }
        );
        let c = &s.contact;
        let or_none = |on: bool, what: String| if on { what } else { "none".into() };
        println!(
            "contact: c_sh = {} c within 2 r_sh = {:.4} m; structure \"{}\"; crushing cap {}; hull friction {}; ice–ice contact {}, friction {}",
            c.stiffness_factor,
            2.0 * c.radius_factor * r.dx_m,
            match c.structure_model {
                icepd::contact::StructureModel::Surface => "surface",
                icepd::contact::StructureModel::Particles => "particles",
            },
            or_none(
                c.crushing_pressure_pa > 0.0,
                format!(
                    "{} MPa ({:.1} kN a particle)",
                    c.crushing_pressure_pa / 1e6,
                    c.crushing_pressure_pa * r.dx_m * r.dx_m / 1e3
                )
            ),
            or_none(c.friction > 0.0, format!("μ = {}", c.friction)),
            if c.ice_ice { "on" } else { "off" },
            or_none(c.ice_friction > 0.0, format!("μ = {}", c.ice_friction)),
        );
        println!(
            "time step: {:.4e} s (stable limit {:.4e} s); {} steps for {} s",
            r.dt_s, r.stable_dt_s, r.steps, s.run.duration_s
        );
        let row_s = r.dt_s * s.run.load_every as f64;
        println!(
            "load rows: every {} steps ({:.3} ms, spectrum to {:.1} Hz); the structure passes a lattice column every {:.4} s: a line at v/dx = {:.2} Hz in the load's spectrum, the lattice's, not the ice's (`icepd spectrum --max-hz`)",
            s.run.load_every,
            1e3 * row_s,
            0.5 / row_s,
            r.dx_m / r.speed_m_per_s,
            r.speed_m_per_s / r.dx_m
        );
        println!(
            "memory estimate: {:.1} MB; estimated wall time: {:.0} s on {} threads, {:.0}–{:.0} s ({:.3} ms/step measured now on the intact sheet; whole runs take {}–{}× that)",
            r.memory_estimate_bytes as f64 / 1e6,
            est_s,
            rayon::current_num_threads(),
            lo_s,
            hi_s,
            1e3 * probe_s,
            WHOLE_RUN_FACTOR[0],
            WHOLE_RUN_FACTOR[2]
        );
    }
    Ok(())
}

/// One line on how near the structure comes to the fixed edges.
fn describe_clearance(c: &[icepd::sim::EdgeClearance]) -> String {
    if c.is_empty() {
        return "none".into();
    }
    c.iter()
        .map(|e| {
            let name = e.edge.name();
            let range = e.contact_range_m;
            match (e.in_contact_at_s, e.reached_at_s) {
                (Some(tc), Some(t)) => format!(
                    "{name}: the structure presses on its held particles from t = {tc:.2} s (within the contact range, {range:.3} m) and reaches them at t = {t:.2} s"
                ),
                (Some(tc), None) => format!(
                    "{name}: the structure presses on its held particles from t = {tc:.2} s ({:.3} m at the nearest, within the contact range, {range:.3} m)",
                    e.clearance_m
                ),
                _ => format!(
                    "{name}: {:.2} m from the structure at the nearest",
                    e.clearance_m
                ),
            }
        })
        .collect::<Vec<_>>()
        .join("; ")
}

/// The fixed edges whose held particles come within the structure's contact range, and
/// from when ("x+ from t = 19.68 s", paper 5.1).
pub(crate) fn fixed_edges_reached(c: &[icepd::sim::EdgeClearance]) -> Option<String> {
    let reached: Vec<String> = c
        .iter()
        .filter_map(|e| {
            e.in_contact_at_s
                .map(|t| format!("{} from t = {t:.2} s", e.edge.name()))
        })
        .collect();
    (!reached.is_empty()).then(|| reached.join(", "))
}

/// Set by SIGINT/SIGTERM/SIGHUP: the run checkpoints before its next step and exits.
pub(crate) static STOP: AtomicBool = AtomicBool::new(false);

/// Installs the signal handler (once per process). A second signal exits at once: a
/// checkpoint being written then is either complete or left as a temporary file beside the
/// previous one, which stays intact.
pub(crate) fn install_signal_handler() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let r = ctrlc::set_handler(|| {
            if STOP.swap(true, Ordering::SeqCst) {
                eprintln!("second interrupt: exiting now");
                std::process::exit(130);
            }
            eprintln!("interrupt: writing a checkpoint before the next step, then exiting (interrupt again to exit at once)");
        });
        if let Err(e) = r {
            tracing::warn!("no signal handler ({e}): an interrupt will not write a checkpoint");
        }
    });
}

/// Program, commit and command line for `run.json`.
pub(crate) fn run_info() -> RunInfo {
    RunInfo {
        program: format!("icepd {}", env!("CARGO_PKG_VERSION")),
        git_commit: env!("ICEPD_GIT_COMMIT").to_string(),
        command_line: command_line(),
    }
}

/// The command line, with arguments that hold spaces quoted.
pub(crate) fn command_line() -> String {
    std::env::args()
        .map(|a| {
            if a.is_empty() || a.contains([' ', '"', '\'']) {
                format!("{a:?}")
            } else {
                a
            }
        })
        .collect::<Vec<_>>()
        .join(" ")
}

/// Refuses to start a run in a folder that holds another command's results, or a run (any
/// trace of one, `output::folder`) unless `overwrite`.
pub fn prepare_run_dir(dir: &Path, overwrite: bool) -> Result<()> {
    if let Some(why) = folder::refusal(dir, ResultKind::Run, true) {
        return Err(input_error(why));
    }
    if let Some((_, m)) = folder::results_in(dir).filter(|_| !overwrite) {
        return Err(input_error(format!(
            "output folder {} already holds a run ({m}); choose another --out, continue it with --resume {}, or pass --overwrite",
            dir.display(),
            dir.display()
        )));
    }
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))
}

/// The scenario of a run to resume, and the checks that it is the checkpoint's.
fn resume_scenario(a: &RunArgs, dir: &Path) -> Result<(Scenario, String, String)> {
    let ckpt = dir.join(CHECKPOINT_FILE);
    if !ckpt.is_file() {
        return Err(input_error(if dir.join("summary.json").is_file() {
            format!(
                "{}: the run is complete (summary.json) and has no checkpoint to resume",
                dir.display()
            )
        } else {
            format!(
                "{}: no checkpoint to resume ({CHECKPOINT_FILE} is missing)",
                dir.display()
            )
        }));
    }
    let path = a
        .scenario
        .clone()
        .unwrap_or_else(|| dir.join("scenario.resolved.toml"));
    let (mut s, _) = load(Some(&path))?;
    apply_overrides(a, &mut s)?;
    let (header, version, toml) = checkpoint::read_identity(&ckpt)
        .map_err(|e| input_error(format!("{}: {e}", ckpt.display())))?;
    if let Some(why) = sim::checkpoint_mismatch(header.scenario_hash, &toml, &s) {
        return Err(input_error(format!(
            "{}: the scenario differs from the checkpoint's (written by icepd {version}), so the run cannot be resumed with it: {why}",
            path.display()
        )));
    }
    let name = dir
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "run".into());
    Ok((s, name, path.display().to_string()))
}

fn apply_overrides(a: &RunArgs, s: &mut Scenario) -> Result<()> {
    if let Some(n) = a.checkpoint_every_steps {
        s.run.checkpoint_every_steps = n;
    }
    if let Some(m) = a.checkpoint_every_min {
        if !(m.is_finite() && m >= 0.0) {
            return Err(flag_out_of_range(
                "--checkpoint-every-min",
                m,
                "≥ 0 minutes (0 = not by time)",
            ));
        }
        s.run.checkpoint_every_min = m;
    }
    Ok(())
}

pub fn run(a: &RunArgs) -> Result<()> {
    let (s, name, shown, out) = match &a.resume {
        Some(dir) => {
            let (s, name, shown) = resume_scenario(a, dir)?;
            (s, name, shown, dir.clone())
        }
        None => {
            let (mut s, name) = load_with(a.scenario.as_deref(), &a.set)?;
            apply_overrides(a, &mut s)?;
            // Without --out, a fresh folder: runs/<name>, or runs/<name>-2, -3, … if taken.
            let out = a
                .out
                .clone()
                .unwrap_or_else(|| fresh_dir(Path::new("runs"), &name));
            (s, name, shown_name(a.scenario.as_deref()), out)
        }
    };
    {
        let sim = preflight(&s, &shown, a.force)?;
        let r = sim.resolved();
        tracing::info!(
            "{}: {} particles, {} bonds, structure {} particles, dt {:.3e} s, {} steps, memory estimate {:.0} MB",
            if s.title.is_empty() { &name } else { &s.title },
            r.particles,
            r.bonds,
            r.structure_particles,
            r.dt_s,
            r.steps,
            r.memory_estimate_bytes as f64 / 1e6
        );
        if let Some(f) = r.floes {
            tracing::info!(
                "broken ice: {} floes, {} bonds cut between them before the first step (the broken-bond counts include them)",
                f.floes,
                f.bonds_cut
            );
        }
        if let Some(reached) = fixed_edges_reached(&r.fixed_edge_clearance) {
            tracing::warn!(
                "the structure comes within contact range of the held particles of the fixed edge {reached} of {} s: the load from then on includes ice pressed against a boundary that does not give way",
                s.run.duration_s
            );
        }
    }
    if a.resume.is_none() {
        prepare_run_dir(&out, a.overwrite)?;
    }
    install_signal_handler();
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
    let opts = RunOptions {
        resume: a.resume.is_some(),
        stop: Some(&STOP),
        info: run_info(),
    };
    // The previous report's timings: each log line splits the steps since.
    let mut last_timings: Option<sim::StepTimings> = None;
    let outcome = sim::run_with(&s, &out, &opts, |p| {
        if let Some(b) = &bar {
            b.set_length(p.steps);
            b.set_position(p.step);
            b.set_message(format!(
                "t {:.2} s  Fx {:.3} MN  broken {}",
                p.time_s,
                p.load_n[0] / 1e6,
                p.broken
            ));
        } else {
            tracing::info!(
                "step {:>9}/{}  t {:>8.4} s  Fx {:>10.4} MN  Fy {:>9.4} MN  Fz {:>9.4} MN  broken {:>9}  KE {:.3e} J  {:.2} ms/step (mean {:.2})",
                p.step,
                p.steps,
                p.time_s,
                p.load_n[0] / 1e6,
                p.load_n[1] / 1e6,
                p.load_n[2] / 1e6,
                p.broken,
                p.kinetic_j,
                1e3 * p.wall_per_step_s,
                1e3 * p.mean_wall_per_step_s
            );
            if let Some((x, v)) = p.mount {
                tracing::info!(
                    "    mount: offset x {:+.3} mm  y {:+.3} mm  velocity x {:+.4} m/s  y {:+.4} m/s",
                    1e3 * x.x,
                    1e3 * x.y,
                    v.x,
                    v.y
                );
            }
            let t = &match last_timings.replace(p.timings) {
                Some(earlier) => p.timings.since(&earlier),
                None => p.timings,
            };
            let total = (t.integrate_s
                + t.bonds_s
                + t.body_forces_s
                + t.structure_contact_s
                + t.ice_contact_s)
                .max(1e-300);
            let pc = |x: f64| 100.0 * x / total;
            tracing::info!(
                "    time split: bonds {:.0}%  hull contact {:.0}%  ice contact {:.0}%  body forces {:.0}%  integration {:.0}% | hull: {} particles measured | ice contact: {} pairs, {} candidates, {} rebuilds",
                pc(t.bonds_s),
                pc(t.structure_contact_s),
                pc(t.ice_contact_s),
                pc(t.body_forces_s),
                pc(t.integrate_s),
                p.structure_candidates,
                p.ice_contact_pairs,
                p.ice_contact_candidates,
                p.ice_contact_rebuilds
            );
            let e = &p.energy;
            if e.structure_work_j > 0.0 {
                let pc = |x: f64| 100.0 * x / e.structure_work_j;
                let opt = |x: Option<f64>| x.map_or("?".into(), |x| format!("{:.0}%", pc(x)));
                // The dissipating forces a scenario does not use tally exactly 0: left out.
                let water_kinetic = if e.water_kinetic_j != 0.0 {
                    format!(" + water's kinetic {:.0}%", pc(e.water_kinetic_j))
                } else {
                    String::new()
                };
                let dissipated: String = match e.dissipated {
                    None => " + dissipated ?".into(),
                    Some(d) => [
                        ("drag", d.water_drag_j),
                        ("damping", d.water_damping_j),
                        ("crushing", d.hull_crushing_j),
                        ("hull friction", d.hull_friction_j),
                        ("rebound limit", d.hull_rebound_j),
                        ("fixed edges", d.fixed_edges_j),
                        ("added mass shed", d.added_mass_shed_j),
                        ("ice-ice friction", d.ice_friction_j),
                    ]
                    .iter()
                    .filter(|(_, x)| *x != 0.0)
                    .map(|(name, x)| format!(" + {name} {:.0}%", pc(*x)))
                    .collect(),
                };
                tracing::info!(
                    "    energy: structure's work {:.4e} J = kinetic {:.0}%{water_kinetic} + bonds {:.0}% + fracture {} + gravity and buoyancy {:.0}% + hull contact {} + ice-ice contact {:.0}%{dissipated} + rest {}",
                    e.structure_work_j,
                    pc(e.kinetic_j),
                    pc(e.bond_elastic_j),
                    opt(e.fracture_j),
                    pc(e.water_potential_j),
                    opt(e.structure_contact_j),
                    pc(e.ice_contact_j),
                    opt(e.remainder_j)
                );
            }
        }
    });
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    let outcome = outcome.map_err(|e| match e {
        // A checkpoint that does not fit is a problem of the input (the folder given).
        SimError::Checkpoint(_) | SimError::Input(_) => {
            input_error(format!("{}: {e}", out.display()))
        }
        e => anyhow::Error::new(e).context(format!("running {name}")),
    })?;
    let summary = match outcome {
        RunOutcome::Completed(s) => s,
        RunOutcome::Interrupted {
            step,
            time_s,
            checkpoint,
        } => {
            return Err(anyhow::Error::new(Interrupted(format!(
                "interrupted at step {step} (t = {time_s:.4} s); checkpoint {}; continue with: icepd run --resume {}",
                checkpoint.display(),
                out.display()
            ))));
        }
    };
    println!(
        "mean resistance {:.0} N{}, max {:.0} N, mean vertical {:.0} N, mean |F| {:.0} N, {}; {} steps of {:.3e} s in {:.1} s ({:.2} ms/step), peak memory {:.0} MB",
        summary.mean_resistance_n,
        match (summary.lindqvist_resistance_n, summary.riska_resistance_n) {
            (Some(l), Some(r)) => format!(" (Lindqvist {l:.0} N, Riska {r:.0} N)"),
            _ => String::new(),
        },
        summary.max_resistance_n,
        summary.mean_vertical_n,
        summary.mean_load_magnitude_n,
        period_text(summary.load_period_s),
        summary.steps,
        summary.dt_s,
        summary.wall_s,
        summary.ms_per_step,
        peak_rss_bytes() as f64 / 1e6
    );
    let peaks = &summary.resistance_peaks;
    println!(
        "resistance peaks above the mean ({:.0} N, separation {}): {}{}{}",
        peaks.threshold_n,
        peaks.separation,
        peaks.count,
        match peaks.largest.first() {
            Some(p) => format!(", largest {:.0} N at {:.2} s", p.value_n, p.t_s),
            None => String::new(),
        },
        match peaks.mean_interval_s {
            Some(dt) => format!(", mean interval {dt:.2} s"),
            None => String::new(),
        }
    );
    if !summary.max_panel_pressures.is_empty() {
        let panels: Vec<String> = summary
            .max_panel_pressures
            .iter()
            .map(|m| {
                format!(
                    "{} m {:.2} MPa ({:.0} kN at {:.2} s)",
                    m.side_m,
                    m.pressure_pa / 1e6,
                    m.force_n / 1e3,
                    m.t_s
                )
            })
            .collect();
        println!("largest hull panel pressures: {}", panels.join(", "));
    }
    if let Some(fit) = summary.panel_pressure_area {
        println!(
            "pressure-area: p = {:.3} MPa · A^{:.2} (A in m², R² {:.3}, {} panel sizes)",
            fit.pressure_at_1m2_pa / 1e6,
            fit.exponent,
            fit.r2,
            fit.sizes
        );
    }
    println!("results in {}/ ({})", out.display(), written_files(&s.run));
    Ok(())
}

/// What a finished run left in its folder, as its closing line lists it.
fn written_files(run: &icepd::scenario::RunConfig) -> String {
    let mut files = vec![
        "summary.json",
        "run.json",
        "ice_load.csv",
        "hull_panels.csv",
        "fragments.csv",
        "energy.csv",
        "plots/",
    ];
    if run.images {
        files.push("images/");
    }
    if run.vtk {
        files.push("vtk/ice.pvd");
    }
    files.join(", ")
}

/// `base/name` if it holds no results yet, else the first free `base/name-k`.
pub fn fresh_dir(base: &Path, name: &str) -> PathBuf {
    let taken = |d: &Path| folder::results_in(d).is_some();
    let first = base.join(name);
    if !taken(&first) {
        return first;
    }
    (2..)
        .map(|k| base.join(format!("{name}-{k}")))
        .find(|d| !d.exists())
        .expect("some folder name is free")
}

/// The summary's load period in words: a number, or why there is none.
fn period_text(period_s: f64) -> String {
    if period_s.is_finite() {
        format!("load period {period_s:.2} s")
    } else {
        "load period not resolved (none shorter than half the window dominates)".into()
    }
}
