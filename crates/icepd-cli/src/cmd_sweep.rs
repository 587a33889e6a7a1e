//! `icepd sweep`: parameter studies (paper Sections 5.2–5.4) over a base scenario.
use crate::input_error;
use anyhow::Result;
use clap::Args;
use icepd::sweep::{self, CaseState, Event, RunOptions, Sweep, SweepError};
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::Instant;

#[derive(Args, Debug)]
pub struct SweepArgs {
    /// Sweep file (TOML): a base scenario and the values to vary (see sweeps/).
    pub sweep: PathBuf,
    /// Output folder (default: runs/<sweep file name>). Rerunning on the same folder runs only
    /// the cases that have no results yet.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Cases run at once, each on threads/N threads (results do not depend on it).
    #[arg(long, default_value_t = 1)]
    pub jobs: usize,
    /// Run only this case (repeatable); the tables cover every finished case.
    #[arg(long = "case", value_name = "NAME")]
    pub cases: Vec<String>,
    /// Check every case and list them, run nothing.
    #[arg(long)]
    pub check: bool,
    /// Run no case: rewrite sweep.csv, sweep.md, fit.csv, spread.csv and the plots from the
    /// cases already finished in the folder (say, while others are still running elsewhere).
    #[arg(long, conflicts_with_all = ["cases", "check", "jobs"])]
    pub tables_only: bool,
    /// Accept a time step above the stable limit.
    #[arg(long)]
    pub force: bool,
    /// Take cases computed by code of another physics revision (stale) as finished instead of
    /// refusing the folder; sweep.md lists them.
    #[arg(long)]
    pub accept_stale: bool,
    /// Set a scenario key for every case, on top of the sweep file's [set] (repeatable), e.g.
    /// `--set ice.layers=2` for a quick coarse pass. VALUE is TOML (a number, true, "text");
    /// a bare word is taken as a string.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
}

fn map_err(e: SweepError) -> anyhow::Error {
    if e.is_input() {
        input_error(e.to_string())
    } else {
        anyhow::Error::new(e)
    }
}

pub fn run(a: &SweepArgs) -> Result<()> {
    let cwd = crate::cmd_run::working_dir()?;
    let extra = a
        .set
        .iter()
        .map(|s| {
            sweep::parse_setting(s)
                .map(|kv| icepd::scenario::anchor_setting(kv, &cwd))
                .map_err(input_error)
        })
        .collect::<Result<Vec<_>>>()?;
    let sw = Sweep::load_with(&a.sweep, &extra).map_err(map_err)?;
    let out = a.out.clone().unwrap_or_else(|| default_out(&a.sweep));
    if let Some(why) =
        icepd::output::folder::refusal(&out, icepd::output::folder::ResultKind::Sweep, true)
    {
        return Err(input_error(why));
    }
    if a.check {
        return check(&sw, &out, a);
    }
    tracing::info!(
        "sweep {}: {} cases over {} on {}, results in {}",
        sw.title,
        sw.cases.len(),
        if sw.varied.is_empty() {
            "nothing".into()
        } else {
            sw.varied.join(", ")
        },
        sw.base.display(),
        out.display()
    );
    crate::cmd_run::install_signal_handler();
    let opts = RunOptions {
        jobs: a.jobs,
        only: a.cases.clone(),
        tables_only: a.tables_only,
        force: a.force,
        accept_stale: a.accept_stale,
        info: crate::cmd_run::run_info(),
        stop: Some(&crate::cmd_run::STOP),
    };
    // Log progress at most every few seconds per case, so parallel jobs stay readable.
    let last_log: Mutex<Vec<(String, Instant)>> = Mutex::new(Vec::new());
    let on = |e: Event<'_>| match e {
        Event::Skipped {
            case,
            output_differs: [],
        } => tracing::info!("case {case}: finished earlier, kept"),
        Event::Skipped {
            case,
            output_differs,
        } => tracing::info!(
            "case {case}: finished earlier with other output settings ({}), kept as it was written",
            output_differs.join("; ")
        ),
        Event::Started {
            case,
            index,
            total,
            threads,
        } => tracing::info!(
            "case {case}: running ({}/{total}, {threads} thread{})",
            index + 1,
            if threads == 1 { "" } else { "s" }
        ),
        Event::Progress { case, progress: p } => {
            let mut l = last_log.lock().unwrap_or_else(|e| e.into_inner());
            let now = Instant::now();
            let due = match l.iter_mut().find(|(c, _)| c == case) {
                Some((_, t)) if now.duration_since(*t).as_secs_f64() < 10.0 => false,
                Some((_, t)) => {
                    *t = now;
                    true
                }
                None => {
                    l.push((case.to_string(), now));
                    true
                }
            };
            if due {
                tracing::info!(
                    "case {case}: step {}/{}  t {:.3} s  Fx {:.4} MN  broken {}  {:.2} ms/step",
                    p.step,
                    p.steps,
                    p.time_s,
                    p.load_n[0] / 1e6,
                    p.broken,
                    1e3 * p.wall_per_step_s
                );
            }
        }
        Event::Finished {
            case,
            mean_resistance_n,
            wall_s,
        } => tracing::info!(
            "case {case}: done, mean resistance {:.0} N in {:.1} s",
            mean_resistance_n,
            wall_s
        ),
        Event::Resuming { case, step } => {
            tracing::info!("case {case}: unfinished, resuming from its checkpoint at step {step}")
        }
        Event::Interrupted { case, step, time_s } => tracing::warn!(
            "case {case}: interrupted at step {step} (t = {time_s:.4} s), checkpoint kept"
        ),
        Event::Failed { case, error } => tracing::error!("case {case}: failed: {error}"),
        Event::Foreign { folders } => {
            let (dir, list) = (out.display(), folders.join(", "));
            tracing::warn!(
                "{dir}/cases: not cases of this sweep, left alone, not tabulated: {list}"
            )
        }
    };
    let report = match sweep::run(&sw, &out, &opts, &on) {
        Err(e @ SweepError::Interrupted { .. }) => {
            return Err(anyhow::Error::new(crate::Interrupted(format!(
                "sweep {e}: icepd sweep {} --out {}",
                a.sweep.display(),
                out.display()
            ))))
        }
        r => r.map_err(map_err)?,
    };
    println!(
        "{} cases: {} run now, {} finished earlier, {} without results",
        sw.cases.len(),
        report.ran.len(),
        report.skipped.len(),
        report.missing.len()
    );
    for f in &report.fits {
        match f.fit {
            Some(l) => println!(
                "fit {} = {:.6e} · {}{} + {:.6e} (R² = {:.4}, {} points)",
                f.spec.y,
                l.slope,
                f.spec.x,
                if f.spec.x_power == 1.0 {
                    String::new()
                } else {
                    format!("^{}", f.spec.x_power)
                },
                l.intercept,
                l.r2,
                l.n
            ),
            None => println!(
                "fit {} against {}: fewer than two finished cases",
                f.spec.y, f.spec.x
            ),
        }
    }
    if !report.missing.is_empty() {
        println!(
            "not finished: {} (rerun the same command to finish them)",
            report.missing.join(" ")
        );
    }
    println!(
        "results in {}/ (sweep.csv, sweep.md, plots/, cases/)",
        out.display()
    );
    Ok(())
}

/// `--check`: every case is read and set up (as before a run); prints what would run and an
/// estimate of how long: each case to run is timed for a few steps on the threads a job would
/// get (as `icepd check` does), times its remaining steps and the whole-run factors.
fn check(sw: &Sweep, out: &Path, a: &SweepArgs) -> Result<()> {
    println!(
        "sweep {}: {} cases, base {}, output {}",
        sw.title,
        sw.cases.len(),
        sw.base.display(),
        out.display()
    );
    let per_job = sweep::threads_per_job(a.jobs).map_err(map_err)?;
    sweep::check_case_names(sw, &a.cases).map_err(map_err)?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(per_job)
        .build()
        .map_err(|e| anyhow::anyhow!("thread pool: {e}"))?;
    // Wall time (s) of the cases still to run, one after another, at the [low, middle, high]
    // whole-run factor.
    let mut to_run = (0usize, [0.0f64; 3]);
    for c in &sw.cases {
        let mut sim = icepd::sim::Simulation::new(&c.scenario)
            .map_err(|e| input_error(format!("case {}: {e}", c.name)))?;
        let r = sim.resolved();
        if sim.dt > sim.stable_dt && !a.force {
            return Err(input_error(format!(
                "case {}: run.dt_s = {:.4e}: above the stable limit {:.4e} s; lower it or pass --force",
                c.name, sim.dt, sim.stable_dt
            )));
        }
        let case_state = sweep::case_state(&Sweep::case_dir(out, c), c).map_err(map_err)?;
        let remaining = match case_state {
            CaseState::Finished => 0,
            CaseState::OtherRevision { .. } if a.accept_stale => 0,
            CaseState::Resumable { step } => r.steps.saturating_sub(step),
            _ => r.steps,
        };
        let selected = a.cases.is_empty() || a.cases.contains(&c.name);
        if selected && remaining > 0 {
            let probe_s = pool.install(|| crate::cmd_run::probe_step_s(&mut sim));
            to_run.0 += 1;
            for (t, f) in to_run.1.iter_mut().zip(crate::cmd_run::WHOLE_RUN_FACTOR) {
                *t += remaining as f64 * probe_s * f;
            }
        }
        let state = match case_state {
            CaseState::Finished => "  [has results]".to_string(),
            CaseState::OtherRevision { revision } => format!(
                "  [stale results: {}; this build {}]",
                sweep::describe_revision(revision),
                icepd::PHYSICS_REVISION
            ),
            CaseState::Resumable { step } => format!("  [unfinished: resumes from step {step}]"),
            CaseState::Partial => "  [unfinished, no checkpoint: starts over]".to_string(),
            CaseState::Absent => String::new(),
        };
        let edges = crate::cmd_run::fixed_edges_reached(&r.fixed_edge_clearance)
            .map_or(String::new(), |e| {
                format!(", presses on the fixed edge {e}")
            });
        println!(
            "  {:<40} dx {:.4} m, {} particles, {} steps of {:.3e} s, s0t {:.6}, s0c {:.6}, Lindqvist {}{}{}",
            c.name,
            r.dx_m,
            r.particles,
            r.steps,
            r.dt_s,
            c.scenario.ice.s0_tension(),
            c.scenario.ice.s0_compression(),
            sim.lindqvist_resistance()
                .map_or("— (not a ship)".into(), |l| format!("{l:.0} N")),
            edges,
            state
        );
    }
    if to_run.0 == 0 {
        println!("nothing to run");
    } else {
        // Cases at once share the machine; the sum over --jobs is what an even split gives.
        let jobs = a.jobs.min(to_run.0) as f64;
        let [lo, mid, hi] = to_run.1.map(|t| t / jobs / 3600.0);
        println!(
            "to run: {} case(s), estimated wall time {mid:.2} h ({lo:.2}–{hi:.2} h) with --jobs {} on {} threads ({per_job} per case; steps timed now on the intact sheet, as `icepd check` does)",
            to_run.0,
            a.jobs,
            rayon::current_num_threads()
        );
    }
    Ok(())
}

fn default_out(sweep: &Path) -> PathBuf {
    let name = sweep
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "sweep".into());
    Path::new("runs").join(name)
}
