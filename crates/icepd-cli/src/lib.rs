//! The `icepd` command line: a thin layer over the `icepd` library.
use anyhow::{Context, Result};
use clap::{Args, Parser, Subcommand, ValueEnum};
use icepd::bonds::SurfaceCorrection;
use icepd::output::folder::{self, ResultKind};
use icepd::specimen::{self, Load, SpecimenConfig};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

pub mod cmd_attainable;
pub mod cmd_bench;
pub mod cmd_compare;
pub mod cmd_croasdale;
pub mod cmd_export;
pub mod cmd_iso19906;
pub mod cmd_lindqvist;
pub mod cmd_peaks;
pub mod cmd_period;
pub mod cmd_plot;
pub mod cmd_riska;
pub mod cmd_run;
pub mod cmd_spectrum;
pub mod cmd_sweep;
pub mod cmd_verify;
pub mod convergence;
pub mod speed_args;

#[derive(Parser, Debug)]
#[command(
    name = "icepd",
    version,
    about = "Peridynamic ice loads on ships and structures in level ice"
)]
pub struct Cli {
    /// Worker threads (default: all cores).
    #[arg(long, global = true)]
    pub threads: Option<usize>,
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Run a level-ice scenario (default: the built-in demo of a bow breaking level ice).
    Run(cmd_run::RunArgs),
    /// Validate a scenario and print what it resolves to (particles, bonds, time step, memory).
    Check(cmd_run::CheckArgs),
    /// Uniaxial tension or compression test of the paper's 70 × 70 × 175 mm ice specimen.
    Specimen(SpecimenArgs),
    /// Convergence study of the specimen over lattice spacings and horizon ratios (Tables 1–3).
    Convergence(convergence::ConvergenceArgs),
    /// Time the hot paths (bond kernel on the paper's plate, a full ship step).
    Bench(cmd_bench::BenchArgs),
    /// Lindqvist's empirical level-ice resistance (Eqs. 12–16), defaults from the paper's Table 4.
    Lindqvist(cmd_lindqvist::LindqvistArgs),
    /// Croasdale's breaking load of level ice on a sloping structure: 2-D on a wide slope, or 3-D on a cone (ISO 19906).
    Croasdale(cmd_croasdale::CroasdaleArgs),
    /// Riska's level-ice resistance (Finnish-Swedish Ice Class Rules), a second empirical reference.
    Riska(cmd_riska::RiskaArgs),
    /// Attainable speed in level ice: where the net thrust meets the resistance of Lindqvist's and Riska's formulas and of a speed sweep
    Attainable(cmd_attainable::AttainableArgs),
    /// ISO 19906 global ice crushing load on a vertical structure (for the cylinder cases).
    Iso19906(cmd_iso19906::Iso19906Args),
    /// Parameter study: a base scenario run over varied values (paper Sections 5.2–5.4).
    Sweep(cmd_sweep::SweepArgs),
    /// Benchmarks against closed forms and experiments: a floating strip and plate (static
    /// deflection), a sheet's stiffness, Griffith's crack (fracture strength and crack speed) and
    /// the Kalthoff–Winkler impact test (crack path).
    Verify(cmd_verify::VerifyArgs),
    /// Dominant period of a load history (`DIR/ice_load.csv`), as the run summary computes it.
    Period(cmd_period::PeriodArgs),
    /// Load peaks of a load history (`DIR/ice_load.csv`), separated as full-scale ice-load
    /// records are (the load falls below half the smaller between two peaks).
    Peaks(cmd_peaks::PeaksArgs),
    /// Power spectral density of a load history (`DIR/ice_load.csv`) by Welch's method, with its
    /// standard deviation, peak frequency and mean crossing period (for vibration and fatigue).
    Spectrum(cmd_spectrum::SpectrumArgs),
    /// Runs side by side: their loads over a common window of `ice_load.csv` (an interrupted
    /// run included) and the figures of their `summary.json`, with the differences to the first.
    Compare(cmd_compare::CompareArgs),
    /// Redraw a run's load-history plot (`DIR/plots/ice_load.png`) from its `ice_load.csv`.
    Plot(cmd_plot::PlotArgs),
    /// Write a scenario's structure as a closed STL mesh (to inspect it, or to start a hull of
    /// one's own from it and run it back as `kind = "mesh"`).
    ExportStl(cmd_export::ExportArgs),
}

#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum LoadArg {
    Tension,
    Compression,
}

impl From<LoadArg> for Load {
    fn from(l: LoadArg) -> Load {
        match l {
            LoadArg::Tension => Load::Tension,
            LoadArg::Compression => Load::Compression,
        }
    }
}

#[derive(Clone, Copy, Debug, ValueEnum, PartialEq, Eq)]
pub enum OnOff {
    On,
    Off,
}

impl OnOff {
    pub fn surface(self) -> SurfaceCorrection {
        match self {
            OnOff::On => SurfaceCorrection::Energy,
            OnOff::Off => SurfaceCorrection::Off,
        }
    }
}

/// Options shared by the specimen tests.
#[derive(Args, Debug, Clone)]
pub struct SpecimenOptions {
    /// Loading velocity of the moving grip (m/s).
    #[arg(long, default_value_t = 0.01, allow_negative_numbers = true)]
    pub velocity: f64,
    /// Use only the test's own critical stretch (s0t in tension, s0c in compression).
    #[arg(long)]
    pub single_stretch: bool,
    /// Surface correction for particles near free surfaces.
    #[arg(long, value_enum, default_value_t = OnOff::On)]
    pub surface_correction: OnOff,
    /// Partial volumes of neighbour cells cut by the horizon.
    #[arg(long, value_enum, default_value_t = OnOff::On)]
    pub partial_volume: OnOff,
    /// Young's modulus E of the ice (Pa); the paper's 1.8 GPa.
    #[arg(
        long,
        value_name = "PA",
        allow_negative_numbers = true,
        help_heading = "Ice"
    )]
    pub youngs_modulus: Option<f64>,
    /// Critical stretch in tension s0t; the paper's 0.000625.
    #[arg(
        long,
        value_name = "S0",
        allow_negative_numbers = true,
        help_heading = "Ice"
    )]
    pub critical_stretch_tension: Option<f64>,
    /// Critical stretch in compression s0c (magnitude); the paper's 0.003133.
    #[arg(
        long,
        value_name = "S0",
        allow_negative_numbers = true,
        help_heading = "Ice"
    )]
    pub critical_stretch_compression: Option<f64>,
    /// Tensile strength (Pa) in place of --critical-stretch-tension: s0t = σt / E.
    #[arg(
        long,
        value_name = "PA",
        allow_negative_numbers = true,
        help_heading = "Ice",
        conflicts_with = "critical_stretch_tension"
    )]
    pub tensile_strength: Option<f64>,
    /// Compressive strength (Pa) in place of --critical-stretch-compression: s0c = σc / E.
    #[arg(
        long,
        value_name = "PA",
        allow_negative_numbers = true,
        help_heading = "Ice",
        conflicts_with = "critical_stretch_compression"
    )]
    pub compressive_strength: Option<f64>,
}

#[derive(Args, Debug)]
pub struct SpecimenArgs {
    /// Load case.
    #[arg(long, value_enum)]
    pub load: LoadArg,
    /// Lattice spacing (m).
    #[arg(long, default_value_t = 0.005, allow_negative_numbers = true)]
    pub dx: f64,
    /// Horizon ratio m = δ/dx.
    #[arg(long, default_value_t = 3.015, allow_negative_numbers = true)]
    pub m: f64,
    #[command(flatten)]
    pub opts: SpecimenOptions,
    /// Output folder.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Allow writing into a folder that already holds results.
    #[arg(long)]
    pub overwrite: bool,
}

impl SpecimenOptions {
    /// The strengths given, in the scenario's range (which catches MPa typed as Pa).
    pub fn check_strengths(&self) -> Result<()> {
        let (lo, hi) = icepd::scenario::STRENGTH_RANGE_PA;
        for (flag, v) in [
            ("--tensile-strength", self.tensile_strength),
            ("--compressive-strength", self.compressive_strength),
        ] {
            if let Some(v) = v.filter(|v| !(v.is_finite() && (lo..=hi).contains(v))) {
                // The wording of the specimen's other range errors (`SpecimenConfig`).
                return Err(input_error(format!(
                    "{flag} = {v}: must be in [{lo:e}, {hi:e}] Pa (ice: ~0.5–15 MPa; the unit is Pa, not MPa)"
                )));
            }
        }
        Ok(())
    }

    pub fn config(&self, load: Load, dx: f64, m: f64) -> SpecimenConfig {
        let mut cfg = SpecimenConfig::paper(load, dx);
        cfg.m = m;
        cfg.velocity = self.velocity;
        cfg.single_stretch = self.single_stretch;
        cfg.surface_correction = self.surface_correction.surface();
        cfg.partial_volume = match self.partial_volume {
            OnOff::On => icepd::lattice::PartialVolume::Linear,
            OnOff::Off => icepd::lattice::PartialVolume::Off,
        };
        let e = self.youngs_modulus.unwrap_or(cfg.pmb.youngs_modulus);
        cfg.pmb.youngs_modulus = e;
        // A strength is converted at the modulus given, as `ice.*_strength_pa` in a scenario.
        if let Some(s0) = self
            .critical_stretch_tension
            .or(self.tensile_strength.map(|s| s / e))
        {
            cfg.pmb.s0_tension = s0;
        }
        if let Some(s0) = self
            .critical_stretch_compression
            .or(self.compressive_strength.map(|s| s / e))
        {
            cfg.pmb.s0_compression = s0;
        }
        cfg
    }
}

/// Entry point of the binary: runs the command line and maps errors to exit codes
/// (2 for bad input, 1 for failures during a run, 130 for a run interrupted by a signal).
pub fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let _ = e.print();
            return if e.use_stderr() {
                ExitCode::from(2)
            } else {
                ExitCode::SUCCESS
            };
        }
    };
    init_logging();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            if let Some(i) = e.downcast_ref::<Interrupted>() {
                eprintln!("{}", i.0);
                return ExitCode::from(130);
            }
            eprintln!("error: {}", error_chain(&e));
            if e.downcast_ref::<InputError>().is_some() {
                ExitCode::from(2)
            } else {
                ExitCode::from(1)
            }
        }
    }
}

/// An error in the user's input (exit code 2).
#[derive(Debug)]
pub struct InputError(pub String);
impl std::fmt::Display for InputError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}
impl std::error::Error for InputError {}

/// A run stopped by a signal after writing its checkpoint (exit code 130, as for SIGINT).
#[derive(Debug)]
pub struct Interrupted(pub String);
impl std::fmt::Display for Interrupted {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}
impl std::error::Error for Interrupted {}

/// An error and its causes, `outer: cause: …`, each cause once: a library error that prints
/// its source in its own message (`i/o: {0}`) would otherwise show it twice.
pub fn error_chain(e: &anyhow::Error) -> String {
    let mut msg = e.to_string();
    for cause in e.chain().skip(1) {
        let c = cause.to_string();
        if !msg.contains(&c) {
            msg.push_str(": ");
            msg.push_str(&c);
        }
    }
    msg
}

pub fn input_error(msg: impl Into<String>) -> anyhow::Error {
    anyhow::Error::new(InputError(msg.into()))
}

/// A library error message with its leading config field names (`a_over_horizon = 0.5: …`,
/// `a_over_horizon, layers: …`, `velocity = 100 m/s: …`) written as the flags that set them
/// (`--a-over-horizon = 0.5: …`).
pub(crate) fn as_flags(message: &str) -> String {
    let Some((head, rest)) = message.split_once(':') else {
        return message.to_string();
    };
    let (names, value) = match head.split_once(" = ") {
        Some((n, v)) => (n, Some(v)),
        None => (head, None),
    };
    let flags: Vec<String> = names
        .split(", ")
        .map(|n| format!("--{}", n.replace('_', "-")))
        .collect();
    match value {
        Some(v) => format!("{} = {v}:{rest}", flags.join(", ")),
        None => format!("{}:{rest}", flags.join(", ")),
    }
}

/// The input error of a flag whose value is outside its range, in the library's wording
/// (`key = value is out of range; allowed: range`).
pub fn flag_out_of_range(
    flag: &str,
    value: impl std::fmt::Display,
    allowed: impl std::fmt::Display,
) -> anyhow::Error {
    input_error(format!(
        "{flag} = {value} is out of range; allowed: {allowed}"
    ))
}

/// `--from-s` and `--to-s`, the time window the load-history commands share: each, if given,
/// must be a finite time.
pub fn check_window_flags(from_s: Option<f64>, to_s: Option<f64>) -> anyhow::Result<()> {
    for (flag, v) in [("--from-s", from_s), ("--to-s", to_s)] {
        if let Some(v) = v.filter(|v| !v.is_finite()) {
            return Err(flag_out_of_range(flag, v, "a finite time (s)"));
        }
    }
    Ok(())
}

fn init_logging() {
    let filter = tracing_subscriber::EnvFilter::try_from_env("ICEPD_LOG")
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info"));
    // Colours only on a terminal: a log redirected to a file stays plain text.
    let _ = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_ansi(std::io::IsTerminal::is_terminal(&std::io::stderr()))
        .with_writer(std::io::stderr)
        .with_target(false)
        .without_time()
        .try_init();
}

/// Runs a parsed command line.
///
/// The whole command runs inside one rayon pool (`install`), so the time loop executes on a
/// worker thread and each parallel loop of a step is a cheap fork–join, not a hand-off from
/// the main thread.
pub fn run(cli: Cli) -> Result<()> {
    let mut builder = rayon::ThreadPoolBuilder::new();
    if let Some(t) = cli.threads {
        if t == 0 || t > 1024 {
            return Err(flag_out_of_range("--threads", t, "1..=1024"));
        }
        builder = builder.num_threads(t);
    }
    let pool = builder.build().context("starting the thread pool")?;
    pool.install(|| run_in_pool(cli))
}

fn run_in_pool(cli: Cli) -> Result<()> {
    let start = Instant::now();
    tracing::info!(
        "icepd {} | {} | {} threads | bond kernel {} | {}",
        env!("CARGO_PKG_VERSION"),
        std::env::args().collect::<Vec<_>>().join(" "),
        rayon::current_num_threads(),
        icepd::bonds::Kernel::best().name(),
        icepd::record::cpu_model().unwrap_or_else(|| "CPU unknown".into())
    );
    let r = match cli.command {
        Command::Run(a) => cmd_run::run(&a),
        Command::Check(a) => cmd_run::check(&a),
        Command::Specimen(a) => cmd_specimen(&a),
        Command::Convergence(a) => convergence::run(&a),
        Command::Lindqvist(a) => cmd_lindqvist::run(&a),
        Command::Croasdale(a) => cmd_croasdale::run(&a),
        Command::Riska(a) => cmd_riska::run(&a),
        Command::Attainable(a) => cmd_attainable::run(&a),
        Command::Iso19906(a) => cmd_iso19906::run(&a),
        Command::Bench(a) => cmd_bench::run(&a),
        Command::Sweep(a) => cmd_sweep::run(&a),
        Command::Verify(a) => cmd_verify::run(&a),
        Command::Period(a) => cmd_period::run(&a),
        Command::Compare(a) => cmd_compare::run(&a),
        Command::Peaks(a) => cmd_peaks::run(&a),
        Command::Spectrum(a) => cmd_spectrum::run(&a),
        Command::ExportStl(a) => cmd_export::run(&a),
        Command::Plot(a) => cmd_plot::run(&a),
    };
    tracing::info!(
        "done in {:.1} s, peak memory {:.1} MB",
        start.elapsed().as_secs_f64(),
        peak_rss_bytes() as f64 / 1e6
    );
    r
}

/// Peak resident memory of this process (bytes), from /proc/self/status; 0 where unknown.
pub fn peak_rss_bytes() -> u64 {
    icepd::record::peak_rss_bytes()
}

/// Refuses to write `kind`'s results into a folder that holds another command's, or its own
/// unless `overwrite`; creates the folder.
pub fn prepare_out_dir(dir: &Path, kind: ResultKind, overwrite: bool) -> Result<()> {
    if let Some(why) = folder::refusal(dir, kind, overwrite) {
        return Err(input_error(why));
    }
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))
}

fn cmd_specimen(a: &SpecimenArgs) -> Result<()> {
    a.opts.check_strengths()?;
    let cfg = a.opts.config(a.load.into(), a.dx, a.m);
    cfg.validate().map_err(|e| input_error(as_flags(&e)))?;
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("runs/specimen-{}", cfg.load.name())));
    prepare_out_dir(&out, ResultKind::Specimen, a.overwrite)?;
    let res = run_specimen_logged(&cfg);
    res.write(&out)
        .with_context(|| format!("writing results to {}", out.display()))?;
    let s = &res.summary;
    println!(
        "{} dx={} m m={} ({} particles, {} bonds): critical load {:.1} N (experiment {:.1} N, error {:+.1}%), strength {:.3} MPa, apparent E {:.3} GPa (extensometer {:.3} GPa), {} steps of {:.3e} s in {:.1} s",
        s.load.name(),
        s.dx_m,
        s.m,
        s.particles,
        s.bonds,
        s.critical_load_n,
        s.experiment_n,
        100.0 * s.relative_error,
        s.strength_pa / 1e6,
        s.apparent_youngs_modulus_pa / 1e9,
        s.extensometer_youngs_modulus_pa / 1e9,
        s.steps,
        s.dt_s,
        s.wall_s
    );
    println!("results in {}", out.display());
    Ok(())
}

pub fn run_specimen_logged(cfg: &SpecimenConfig) -> specimen::SpecimenResult {
    let t0 = Instant::now();
    specimen::run(cfg, |p| {
        tracing::info!(
            "step {:>8}  t {:.5e} s  load {:>10.1} N  peak {:>10.1} N  broken {:>8}  {:.1} µs/step",
            p.step,
            p.time_s,
            p.force_n,
            p.peak_n,
            p.broken,
            1e6 * t0.elapsed().as_secs_f64() / p.step as f64
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_error_chain_shows_each_cause_once() {
        // SimError::Io prints its source in its own message, and is its source's wrapper too.
        let io = std::io::Error::new(std::io::ErrorKind::AlreadyExists, "plots: File exists");
        let e = anyhow::Error::new(icepd::sim::SimError::from(io));
        assert_eq!(error_chain(&e), "i/o: plots: File exists");
        let e = anyhow::anyhow!("outer").context("writing x");
        assert_eq!(error_chain(&e), "writing x: outer");
    }
}
