//! `icepd convergence`: the specimen study of the paper's Tables 1–3.
use crate::{input_error, prepare_out_dir, run_specimen_logged, LoadArg, SpecimenOptions};
use anyhow::{Context, Result};
use clap::Args;
use icepd::output::folder::ResultKind;
use icepd::specimen::{convergence_markdown, ConvergenceRow, Load};
use std::path::PathBuf;

#[derive(Args, Debug)]
pub struct ConvergenceArgs {
    /// Load case.
    #[arg(long, value_enum)]
    pub load: LoadArg,
    /// Lattice spacings (m), comma separated.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "0.0175,0.01,0.007,0.005,0.0035"
    )]
    pub dx: Vec<f64>,
    /// Horizon ratios m = δ/dx, comma separated.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "1.015,2.015,3.015,4.015,5.015"
    )]
    pub m: Vec<f64>,
    #[command(flatten)]
    pub opts: SpecimenOptions,
    /// Output folder.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Allow writing into a folder that already holds results; finished cases are reused.
    #[arg(long)]
    pub overwrite: bool,
}

pub fn run(a: &ConvergenceArgs) -> Result<()> {
    let load: Load = a.load.into();
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("runs/convergence-{}", load.name())));
    // Validate every case before any work starts.
    a.opts.check_strengths()?;
    for (flag, list) in [("--dx", &a.dx), ("--m", &a.m)] {
        if let Some((k, v)) = list
            .iter()
            .enumerate()
            .find(|(k, v)| list[..*k].contains(v))
        {
            return Err(input_error(format!(
                "{flag}: {v} is listed twice (entry {}); give each value once",
                k + 1
            )));
        }
    }
    for &dx in &a.dx {
        for &m in &a.m {
            a.opts
                .config(load, dx, m)
                .validate()
                .map_err(|e| input_error(crate::as_flags(&e)))?;
        }
    }
    prepare_out_dir(&out, ResultKind::Convergence, a.overwrite)?;
    let mut rows = Vec::new();
    for &dx in &a.dx {
        for &m in &a.m {
            let cfg = a.opts.config(load, dx, m);
            let case_dir = out.join(format!("dx{:.4}_m{:.3}", dx, m));
            let res = run_specimen_logged(&cfg);
            res.write(&case_dir)
                .with_context(|| format!("writing {}", case_dir.display()))?;
            let s = &res.summary;
            tracing::info!(
                "dx {dx} m {m}: critical load {:.1} N ({:+.1}%), {:.1} s",
                s.critical_load_n,
                100.0 * s.relative_error,
                s.wall_s
            );
            rows.push(ConvergenceRow::from(s));
            write_tables(&out, load, &rows, &a.dx, &a.m)?;
        }
    }
    println!("{}", convergence_markdown(load, &rows, &a.dx, &a.m));
    println!("results in {}", out.display());
    Ok(())
}

fn write_tables(
    out: &std::path::Path,
    load: Load,
    rows: &[ConvergenceRow],
    dxs: &[f64],
    ms: &[f64],
) -> Result<()> {
    let mut csv = String::from(
        "load,dx_m,m,horizon_m,critical_load_n,relative_error,strength_pa,apparent_youngs_modulus_pa,particles,steps,wall_s\n",
    );
    for r in rows {
        csv.push_str(&format!(
            "{},{},{},{},{:.3},{:.5},{:.1},{:.4e},{},{},{:.2}\n",
            load.name(),
            r.dx_m,
            r.m,
            r.horizon_m,
            r.critical_load_n,
            r.relative_error,
            r.strength_pa,
            r.apparent_youngs_modulus_pa,
            r.particles,
            r.steps,
            r.wall_s
        ));
    }
    icepd::output::write_atomic(out.join("convergence.csv"), csv.as_bytes())?;
    let md = convergence_markdown(load, rows, dxs, ms);
    icepd::output::write_atomic(out.join("convergence.md"), md.as_bytes())?;
    Ok(())
}
