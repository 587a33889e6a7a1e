//! Running a sweep: which cases are finished, resumable or missing, and running the rest.

use super::*;

/// How to run a sweep.
#[derive(Clone, Debug)]
pub struct RunOptions<'a> {
    /// Cases run at once, each on its own pool of threads / jobs threads.
    pub jobs: usize,
    /// Run only these cases (by name); empty: all. The tables cover every finished case.
    pub only: Vec<String>,
    /// Run no case: only rewrite the tables and plots from the cases already finished (the
    /// others are listed as without results).
    pub tables_only: bool,
    /// Accept a time step above the stable limit.
    pub force: bool,
    /// Take cases computed by code of another physics revision as finished (they are listed
    /// in `sweep.md`); otherwise such a folder is an error, as results are never overwritten.
    pub accept_stale: bool,
    /// Program, commit and command line, for every case's `run.json`.
    pub info: RunInfo,
    /// When set (by a signal handler, say), the running cases write a checkpoint and stop, no
    /// further case starts, and [`run`] returns [`SweepError::Interrupted`]; a rerun on the
    /// same DIR resumes those cases from their checkpoints.
    pub stop: Option<&'a AtomicBool>,
}

impl Default for RunOptions<'_> {
    fn default() -> Self {
        RunOptions {
            jobs: 1,
            only: Vec::new(),
            tables_only: false,
            force: false,
            accept_stale: false,
            info: RunInfo::default(),
            stop: None,
        }
    }
}

/// What a sweep reports while it runs.
pub enum Event<'a> {
    /// Already finished on an earlier run of the same DIR. `output_differs` lists the keys of
    /// ([`Scenario::output_only_differences`]) it was run with otherwise ("key: held → asked"):
    /// its results are kept, its files are those it wrote.
    Skipped {
        case: &'a str,
        output_differs: &'a [String],
    },
    Started {
        case: &'a str,
        index: usize,
        total: usize,
        threads: usize,
    },
    Progress {
        case: &'a str,
        progress: &'a RunProgress,
    },
    Finished {
        case: &'a str,
        mean_resistance_n: f64,
        wall_s: f64,
    },
    /// An unfinished case found with a checkpoint of the same scenario: it continues from
    /// there instead of starting over.
    Resuming {
        case: &'a str,
        step: u64,
    },
    /// Stopped on request with a checkpoint at `step`.
    Interrupted {
        case: &'a str,
        step: u64,
        time_s: f64,
    },
    Failed {
        case: &'a str,
        error: String,
    },
    /// Folders in `DIR/cases` that are no case of this sweep (an earlier version of the sweep
    /// file, or another sweep's): left alone and not tabulated.
    Foreign {
        folders: &'a [String],
    },
}

/// The results of one case, read back from its `summary.json`.
#[derive(Clone, Debug, PartialEq)]
pub struct CaseResult {
    pub case: String,
    /// Values of [`RESULT_COLUMNS`], in order (NaN where the run recorded none).
    pub values: [f64; RESULT_COLUMNS.len()],
    pub dx_m: f64,
    pub particles: f64,
    pub steps: f64,
    pub critical_stretch_tension: f64,
    pub critical_stretch_compression: f64,
    /// Values of [`ENERGY_COLUMNS`], in order.
    pub energy: [f64; ENERGY_COLUMNS.len()],
    /// Values of [`MOUNT_COLUMNS`] for a compliant structure (`summary.json` `mount`), in
    /// order; None for a rigid one.
    pub mount: Option<[f64; MOUNT_COLUMNS.len()]>,
    /// Values of [`MOMENT_COLUMNS`], in order; None where the summary predates the moment
    /// (session 41).
    pub moment: Option<[f64; MOMENT_COLUMNS.len()]>,
}

/// The columns `sweep.csv` has, after the energy's, when a case's summary records the ice
/// load's moment about the structure's origin (`summary.json` `mean_moment_nm`,
/// `mean_moment_engaged_nm`, `max_abs_moment_nm`; docs/model.md "Moment of the ice load"):
/// roll, pitch and yaw (about x, y, z) of each.
pub const MOMENT_COLUMNS: [&str; 9] = [
    "mean_moment_x_nm",
    "mean_moment_y_nm",
    "mean_moment_z_nm",
    "mean_moment_engaged_x_nm",
    "mean_moment_engaged_y_nm",
    "mean_moment_engaged_z_nm",
    "max_abs_moment_x_nm",
    "max_abs_moment_y_nm",
    "max_abs_moment_z_nm",
];

/// The columns `sweep.csv` has, after the energy's and the moment's, when a case's structure
/// is on a mount:
/// `summary.json` `mount` fields, prefixed `mount_`.
pub const MOUNT_COLUMNS: [&str; 8] = [
    "mount_mean_x_m",
    "mount_std_x_m",
    "mount_max_abs_x_m",
    "mount_max_abs_vx_m_per_s",
    "mount_velocity_ratio",
    "mount_dominant_frequency_x_hz",
    "mount_frequency_ratio",
    "mount_load_frequency_hz",
];

/// The fields of `mount` in `summary.json` a sweep reads.
#[derive(serde::Deserialize)]
struct MountFields {
    mean_x_m: Option<f64>,
    std_x_m: Option<f64>,
    max_abs_x_m: Option<f64>,
    max_abs_vx_m_per_s: Option<f64>,
    velocity_ratio: Option<f64>,
    dominant_frequency_x_hz: Option<f64>,
    frequency_ratio: Option<f64>,
    load_frequency_hz: Option<f64>,
}

impl MountFields {
    fn values(&self) -> [f64; MOUNT_COLUMNS.len()] {
        [
            self.mean_x_m,
            self.std_x_m,
            self.max_abs_x_m,
            self.max_abs_vx_m_per_s,
            self.velocity_ratio,
            self.dominant_frequency_x_hz,
            self.frequency_ratio,
            self.load_frequency_hz,
        ]
        .map(|v| v.unwrap_or(f64::NAN))
    }
}

impl CaseResult {
    pub fn get(&self, quantity: &str) -> f64 {
        RESULT_COLUMNS
            .iter()
            .position(|q| *q == quantity)
            .map(|i| self.values[i])
            .unwrap_or(f64::NAN)
    }
}

/// Fields of `summary.json` a sweep reads; `null` (a NaN written by serde_json) reads as NaN.
#[derive(serde::Deserialize)]
struct SummaryFields {
    mean_resistance_n: Option<f64>,
    /// Absent from summaries written before it was recorded (session 10): NaN.
    #[serde(default)]
    mean_resistance_engaged_n: Option<f64>,
    max_resistance_n: Option<f64>,
    /// Absent from summaries written before it was recorded (session 32): computed from the
    /// case's `ice_load.csv` over the summary's windows, as the run computes it.
    #[serde(default)]
    resistance_std_n: Option<f64>,
    #[serde(default)]
    resistance_std_engaged_n: Option<f64>,
    mean_vertical_n: Option<f64>,
    max_vertical_n: Option<f64>,
    /// The most downward vertical load; absent from summaries written before it was recorded
    /// (session 32), null where a run resumed from an older checkpoint (format < 7): NaN.
    #[serde(default)]
    min_vertical_n: Option<f64>,
    /// Absent from summaries written before it was recorded (session 16): computed from the
    /// case's `ice_load.csv` over the summary's windows.
    #[serde(default)]
    mean_load_magnitude_n: Option<f64>,
    #[serde(default)]
    mean_load_magnitude_engaged_n: Option<f64>,
    #[serde(default)]
    max_load_magnitude_n: Option<f64>,
    #[serde(default)]
    mean_window_s: Option<[f64; 2]>,
    #[serde(default)]
    engaged_window_s: Option<[f64; 2]>,
    load_period_s: Option<f64>,
    /// Absent from summaries written before it was recorded (session 21): computed from the
    /// case's `ice_load.csv` over the summary's window.
    #[serde(default)]
    resistance_peaks: Option<PeakFields>,
    lindqvist_resistance_n: Option<f64>,
    wall_s: Option<f64>,
    particles: Option<f64>,
    steps: Option<f64>,
    /// Absent from summaries written before the energy budget (session 20).
    #[serde(default)]
    energy: Option<EnergyFields>,
    /// Absent for a rigid structure.
    #[serde(default)]
    mount: Option<MountFields>,
    /// Absent from summaries written before the moment was recorded (session 41); a
    /// component null where a run resumed from an older checkpoint left it unknown.
    #[serde(default)]
    mean_moment_nm: Option<[Option<f64>; 3]>,
    #[serde(default)]
    mean_moment_engaged_nm: Option<[Option<f64>; 3]>,
    #[serde(default)]
    max_abs_moment_nm: Option<[Option<f64>; 3]>,
}

/// The fields of `energy` in `summary.json` a sweep reads; each absent from summaries written
/// before it was recorded.
#[derive(serde::Deserialize)]
struct EnergyFields {
    structure_work_j: Option<f64>,
    kinetic_j: Option<f64>,
    #[serde(default)]
    water_kinetic_j: Option<f64>,
    bond_elastic_j: Option<f64>,
    fracture_j: Option<f64>,
    water_potential_j: Option<f64>,
    #[serde(default)]
    structure_contact_j: Option<f64>,
    #[serde(default)]
    ice_contact_j: Option<f64>,
    #[serde(default)]
    water_drag_j: Option<f64>,
    #[serde(default)]
    water_damping_j: Option<f64>,
    #[serde(default)]
    hull_crushing_j: Option<f64>,
    #[serde(default)]
    hull_friction_j: Option<f64>,
    #[serde(default)]
    hull_rebound_j: Option<f64>,
    #[serde(default)]
    fixed_edges_j: Option<f64>,
    #[serde(default)]
    added_mass_shed_j: Option<f64>,
    #[serde(default)]
    ice_friction_j: Option<f64>,
    remainder_j: Option<f64>,
}

impl EnergyFields {
    /// [`ENERGY_COLUMNS`]: W and the shares of W. A sum lacking a term is NaN; the ice–ice
    /// contact, not recorded before session 23, counts as 0 in the contact share (it is in the
    /// rest of those summaries, and a few joules). So does the fixed edges' share in summaries
    /// that have the other tallies (it is spread over the hull terms there, docs/model.md).
    fn shares(&self) -> [f64; ENERGY_COLUMNS.len()] {
        let f = |v: Option<f64>| v.unwrap_or(f64::NAN);
        let w = f(self.structure_work_j);
        let share = |x: f64| if w > 0.0 { x / w } else { f64::NAN };
        let sum = |v: &[Option<f64>]| v.iter().map(|x| f(*x)).sum::<f64>();
        [
            w,
            // The ice's and, with added mass, the water's (0 in summaries before it).
            share(f(self.kinetic_j) + self.water_kinetic_j.unwrap_or(0.0)),
            share(f(self.bond_elastic_j)),
            share(f(self.fracture_j)),
            share(f(self.water_potential_j)),
            share(f(self.structure_contact_j) + self.ice_contact_j.unwrap_or(0.0)),
            // The water's: drag, damping and (0 in summaries before it) the added mass shed.
            share(
                sum(&[self.water_drag_j, self.water_damping_j])
                    + self.added_mass_shed_j.unwrap_or(0.0),
            ),
            share(sum(&[
                self.hull_crushing_j,
                self.hull_friction_j,
                self.hull_rebound_j,
            ])),
            // Summaries with the other tallies but before this one: 0 (it is spread over the
            // hull terms there); without any tallies: unknown.
            share(
                self.fixed_edges_j
                    .unwrap_or(if self.hull_rebound_j.is_some() {
                        0.0
                    } else {
                        f64::NAN
                    }),
            ),
            // Summaries with the other tallies but before this one had no ice–ice friction.
            share(
                self.ice_friction_j
                    .unwrap_or(if self.hull_rebound_j.is_some() {
                        0.0
                    } else {
                        f64::NAN
                    }),
            ),
            share(f(self.remainder_j)),
        ]
    }
}

/// The fields of `resistance_peaks` in `summary.json` a sweep reads.
#[derive(serde::Deserialize)]
struct PeakFields {
    count: usize,
    mean_interval_s: Option<f64>,
}

/// A fit over the finished cases.
#[derive(Clone, Debug, PartialEq)]
pub struct FitResult {
    pub spec: FitSpec,
    pub fit: Option<LinearFit>,
}

/// What a sweep run did and found.
#[derive(Clone, Debug)]
pub struct Report {
    /// Cases run now, and cases found finished from an earlier run.
    pub ran: Vec<String>,
    pub skipped: Vec<String>,
    /// Cases without results (not selected by `only`, or failed).
    pub missing: Vec<String>,
    /// Results of every finished case, in case order.
    pub results: Vec<CaseResult>,
    pub fits: Vec<FitResult>,
}

/// What a case's folder holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CaseState {
    Finished,
    /// Results of this scenario computed by code of another physics revision (`None`: written
    /// before `summary.json` recorded it): stale, taken as finished only when asked
    /// ([`RunOptions::accept_stale`]).
    OtherRevision {
        revision: Option<u32>,
    },
    /// Started but not finished, with no usable checkpoint: redone from scratch.
    Partial,
    /// Started but not finished, with a checkpoint of this case's scenario at `step`.
    Resumable {
        step: u64,
    },
    Absent,
}

/// What a case to run starts from.
#[derive(Clone, Copy, PartialEq)]
enum Start {
    Fresh,
    /// Clear the folder a killed run left without a checkpoint, then start.
    Clear,
    /// Continue from the checkpoint.
    Resume,
}

/// The physics revision `dir/summary.json` records (None if absent or unreadable).
fn summary_revision(dir: &Path) -> Option<u32> {
    #[derive(serde::Deserialize)]
    struct Revision {
        physics_revision: Option<u32>,
    }
    let text = std::fs::read_to_string(dir.join("summary.json")).ok()?;
    serde_json::from_str::<Revision>(&text)
        .ok()?
        .physics_revision
}

/// "revision N", or what an unrecorded one means.
pub fn describe_revision(revision: Option<u32>) -> String {
    match revision {
        Some(r) => format!("physics revision {r}"),
        None => "no recorded physics revision (written before icepd recorded it)".into(),
    }
}

/// The step of the checkpoint in `dir` if it was written for `case`'s scenario; None if there
/// is none, or it is unreadable or of another scenario (the case then starts over).
fn resumable_step(dir: &Path, case: &Case) -> Option<u64> {
    let path = dir.join(CHECKPOINT_FILE);
    let (header, _version, toml) = checkpoint::read_identity(&path).ok()?;
    if sim::checkpoint_mismatch(header.scenario_hash, &toml, &case.scenario).is_some() {
        return None;
    }
    sim::checkpoint_step(&path).ok()
}

/// Whether `dir` holds the finished results of `case`. A folder with results of a different
/// scenario is an error: it is never overwritten.
pub fn case_state(dir: &Path, case: &Case) -> Result<CaseState, SweepError> {
    if !dir.exists() {
        return Ok(CaseState::Absent);
    }
    if !dir.join("summary.json").exists() {
        return Ok(match resumable_step(dir, case) {
            Some(step) => CaseState::Resumable { step },
            None => CaseState::Partial,
        });
    }
    let held = std::fs::read_to_string(dir.join("scenario.resolved.toml"))
        .ok()
        .and_then(|t| Scenario::from_toml(&t).ok());
    let Some(held) = held else {
        return Err(input(format!(
            "case {}: {} holds results (summary.json) but no readable scenario.resolved.toml, so it cannot be matched to the case; move it away or choose another --out",
            case.name,
            dir.display()
        )));
    };
    // The title is a label: a case written before sweeps titled their cases is the same case;
    // so is one run with other frames, images or log lines.
    if held.output_only_differences(&case.scenario).is_some() {
        let revision = summary_revision(dir);
        return Ok(if revision == Some(crate::PHYSICS_REVISION) {
            CaseState::Finished
        } else {
            CaseState::OtherRevision { revision }
        });
    }
    // Both resolved, so a stretch named on one side only is not listed; the title is a label.
    let mut held = held.resolved();
    held.title.clone_from(&case.scenario.title);
    let diff = scenario_diff(&held, &case.scenario.resolved());
    Err(input(format!(
        "case {}: {} holds results of a different scenario ({}); results are never overwritten: choose another --out or move that folder away",
        case.name,
        dir.display(),
        diff
    )))
}

/// The output-only keys ([`Scenario::output_only_differences`]) the finished case in `dir` was
/// run with otherwise than `case` asks, as "key: held → asked" (empty if none, or unreadable).
pub fn output_differences(dir: &Path, case: &Case) -> Vec<String> {
    std::fs::read_to_string(dir.join("scenario.resolved.toml"))
        .ok()
        .and_then(|t| Scenario::from_toml(&t).ok())
        .and_then(|held| held.output_only_differences(&case.scenario))
        .unwrap_or_default()
}

/// The key paths where two scenarios differ, as "key: old → new" (at most five).
fn scenario_diff(old: &Scenario, new: &Scenario) -> String {
    let flat = |s: &Scenario| {
        let mut out = Vec::new();
        if let Ok(Value::Table(t)) = Value::try_from(s) {
            flatten("", &t, &mut out);
        }
        out
    };
    let (a, b) = (flat(old), flat(new));
    let mut diffs = Vec::new();
    for (k, v) in &b {
        match a.iter().find(|(k2, _)| k2 == k) {
            Some((_, v2)) if v2 == v => {}
            Some((_, v2)) => diffs.push(format!("{k}: {} → {}", cell(v2), cell(v))),
            None => diffs.push(format!("{k}: unset → {}", cell(v))),
        }
    }
    for (k, v) in &a {
        if !b.iter().any(|(k2, _)| k2 == k) {
            diffs.push(format!("{k}: {} → unset", cell(v)));
        }
    }
    let n = diffs.len();
    diffs.truncate(5);
    if n > 5 {
        diffs.push(format!("… {} more", n - 5));
    }
    if diffs.is_empty() {
        "differs".into()
    } else {
        diffs.join("; ")
    }
}

/// The threads each of `jobs` cases run at once gets on the current pool (its threads / jobs);
/// an input error unless 1 ≤ jobs ≤ threads.
pub fn threads_per_job(jobs: usize) -> Result<usize, SweepError> {
    let threads = rayon::current_num_threads();
    if jobs == 0 || jobs > threads {
        return Err(input(format!(
            "--jobs {jobs}: must be in 1..={threads} (each job needs a thread)"
        )));
    }
    Ok(threads / jobs)
}

/// An input error naming the first of `names` (`--case`) that is not one of the sweep's cases.
pub fn check_case_names(sweep: &Sweep, names: &[String]) -> Result<(), SweepError> {
    match names
        .iter()
        .find(|n| !sweep.cases.iter().any(|c| &c.name == *n))
    {
        Some(name) => Err(input(format!(
            "--case {name}: no such case; cases: {}",
            sweep
                .cases
                .iter()
                .map(|c| c.name.as_str())
                .collect::<Vec<_>>()
                .join(" ")
        ))),
        None => Ok(()),
    }
}

/// Runs the sweep into `out`: checks every case (scenario, time step, existing results) before
/// running any, runs the missing ones, and writes the tables, fits and plots.
pub fn run(
    sweep: &Sweep,
    out: &Path,
    opts: &RunOptions,
    on: &(dyn Fn(Event<'_>) + Sync),
) -> Result<Report, SweepError> {
    let threads = rayon::current_num_threads();
    threads_per_job(opts.jobs)?;
    check_case_names(sweep, &opts.only)?;
    if let Some(why) = output::folder::refusal(out, output::folder::ResultKind::Sweep, true) {
        return Err(input(why));
    }
    if opts.tables_only && !out.join("cases").is_dir() {
        return Err(input(format!(
            "--tables-only: {} holds no cases of a sweep to tabulate",
            out.display()
        )));
    }
    // Every case must set up (lattice, structure placement, time step) before any runs.
    let to_set_up = if opts.tables_only {
        &[][..]
    } else {
        &sweep.cases[..]
    };
    for c in to_set_up {
        let sim =
            Simulation::new(&c.scenario).map_err(|e| input(format!("case {}: {e}", c.name)))?;
        if sim.dt > sim.stable_dt && !opts.force {
            return Err(input(format!(
                "case {}: run.dt_s = {:.4e}: above the stable limit {:.4e} s; lower it or pass --force",
                c.name, sim.dt, sim.stable_dt
            )));
        }
    }
    let mut todo = Vec::new();
    let mut skipped = Vec::new();
    let mut resuming = Vec::new();
    let mut stale = Vec::new();
    for c in &sweep.cases {
        let dir = Sweep::case_dir(out, c);
        let selected = !opts.tables_only && (opts.only.is_empty() || opts.only.contains(&c.name));
        match case_state(&dir, c)? {
            CaseState::Finished => skipped.push(c.name.clone()),
            CaseState::OtherRevision { revision } if opts.accept_stale => {
                stale.push((c.name.clone(), revision));
                skipped.push(c.name.clone())
            }
            CaseState::OtherRevision { revision } => {
                return Err(input(format!(
                    "case {}: {} holds results of this scenario from code with {}, and this build computes physics revision {}; results are never overwritten: choose another --out, move that folder away, or pass --accept-stale to tabulate them as they are",
                    c.name,
                    dir.display(),
                    describe_revision(revision),
                    crate::PHYSICS_REVISION
                )))
            }
            CaseState::Partial if selected => todo.push((c, Start::Clear)),
            CaseState::Resumable { step } if selected => {
                resuming.push((c.name.clone(), step));
                todo.push((c, Start::Resume))
            }
            CaseState::Absent if selected => todo.push((c, Start::Fresh)),
            _ => {}
        }
    }
    if opts.tables_only && skipped.is_empty() {
        // Tabulating nothing would replace the tables of whatever sweep the folder holds.
        return Err(input(format!(
            "--tables-only: none of the {} cases of {} is finished in {} (its cases folder holds: {}); is it another sweep's folder?",
            sweep.cases.len(),
            sweep.file.display(),
            out.display(),
            folder_names(&out.join("cases"))
        )));
    }
    std::fs::create_dir_all(out.join("cases"))
        .map_err(io_err(format!("creating {}", out.display())))?;
    output::write_atomic(out.join("sweep.toml"), sweep.text.as_bytes()).map_err(io_err(
        format!("writing {}", out.join("sweep.toml").display()),
    ))?;
    for name in &skipped {
        let differs = sweep
            .cases
            .iter()
            .find(|c| &c.name == name)
            .map(|c| output_differences(&Sweep::case_dir(out, c), c))
            .unwrap_or_default();
        on(Event::Skipped {
            case: name,
            output_differs: &differs,
        });
    }
    let foreign: Vec<String> = folder_list(&out.join("cases"))
        .into_iter()
        .filter(|f| !sweep.cases.iter().any(|c| &c.name == f))
        .collect();
    if !foreign.is_empty() {
        on(Event::Foreign { folders: &foreign });
    }
    for (name, step) in &resuming {
        on(Event::Resuming {
            case: name,
            step: *step,
        });
    }
    // A folder without summary.json or a checkpoint of its case is what a killed run leaves:
    // redo it from scratch, so no stale snapshot of it survives next to the new results.
    for (c, start) in &todo {
        if *start == Start::Clear {
            let dir = Sweep::case_dir(out, c);
            std::fs::remove_dir_all(&dir)
                .map_err(io_err(format!("clearing the unfinished {}", dir.display())))?;
        }
    }

    let total = todo.len();
    let jobs = opts.jobs.min(total.max(1));
    let failures: Mutex<Vec<String>> = Mutex::new(Vec::new());
    let ran: Mutex<Vec<String>> = Mutex::new(Vec::new());
    let interrupted: Mutex<Vec<String>> = Mutex::new(Vec::new());
    let stopped = || opts.stop.is_some_and(|s| s.load(Ordering::SeqCst));
    let run_one = |index: usize, case: &Case, start: Start| {
        if stopped() {
            return;
        }
        let dir = Sweep::case_dir(out, case);
        on(Event::Started {
            case: &case.name,
            index,
            total,
            threads: rayon::current_num_threads(),
        });
        let run_opts = sim::RunOptions {
            resume: start == Start::Resume,
            stop: opts.stop,
            info: opts.info.clone(),
        };
        let r = sim::run_with(&case.scenario, &dir, &run_opts, |p| {
            on(Event::Progress {
                case: &case.name,
                progress: p,
            })
        });
        match r {
            Ok(RunOutcome::Completed(s)) => {
                on(Event::Finished {
                    case: &case.name,
                    mean_resistance_n: s.mean_resistance_n,
                    wall_s: s.wall_s,
                });
                lock(&ran).push(case.name.clone());
            }
            Ok(RunOutcome::Interrupted { step, time_s, .. }) => {
                on(Event::Interrupted {
                    case: &case.name,
                    step,
                    time_s,
                });
                lock(&interrupted).push(format!("{} (step {step})", case.name));
            }
            Err(e) => {
                let msg = e.to_string();
                on(Event::Failed {
                    case: &case.name,
                    error: msg.clone(),
                });
                lock(&failures).push(format!("{}: {msg}", case.name));
            }
        }
    };
    if jobs <= 1 {
        for (i, (c, start)) in todo.iter().enumerate() {
            run_one(i, c, *start);
        }
    } else {
        // Each job gets its own pool, so the cases' parallel loops do not compete for one.
        let per = threads / jobs;
        let next = AtomicUsize::new(0);
        let pool_error: Mutex<Option<String>> = Mutex::new(None);
        std::thread::scope(|sc| {
            for _ in 0..jobs {
                sc.spawn(|| {
                    let pool = match rayon::ThreadPoolBuilder::new().num_threads(per).build() {
                        Ok(p) => p,
                        Err(e) => {
                            *lock(&pool_error) = Some(e.to_string());
                            return;
                        }
                    };
                    loop {
                        let i = next.fetch_add(1, Ordering::Relaxed);
                        let Some((c, start)) = todo.get(i) else { break };
                        pool.install(|| run_one(i, c, *start));
                    }
                });
            }
        });
        let pool_error = lock(&pool_error).take();
        if let Some(e) = pool_error {
            return Err(SweepError::Threads(e));
        }
    }
    let failed = std::mem::take(&mut *lock(&failures));
    let mut ran = std::mem::take(&mut *lock(&ran));
    ran.sort_by_key(|n| sweep.cases.iter().position(|c| &c.name == n));

    let mut results = Vec::new();
    let mut missing = Vec::new();
    for c in &sweep.cases {
        let dir = Sweep::case_dir(out, c);
        if dir.join("summary.json").exists() {
            results.push(read_result(&dir, c)?);
        } else {
            missing.push(c.name.clone());
        }
    }
    let fits = compute_fits(sweep, &results);
    write_tables(sweep, out, &results, &fits, &missing, &stale)?;
    write_plots(sweep, out, &results, &fits)?;
    let interrupted = std::mem::take(&mut *lock(&interrupted));
    if stopped() {
        let not_started = todo
            .iter()
            .map(|(c, _)| &c.name)
            .filter(|n| {
                !ran.contains(n)
                    && !interrupted.iter().any(|i| i.starts_with(&format!("{n} (")))
                    && !failed.iter().any(|f| f.starts_with(&format!("{n}: ")))
            })
            .cloned()
            .collect();
        return Err(SweepError::Interrupted {
            interrupted,
            not_started,
        });
    }
    if !failed.is_empty() {
        return Err(SweepError::Failed {
            failed,
            total: sweep.cases.len(),
        });
    }
    Ok(Report {
        ran,
        skipped,
        missing,
        results,
        fits,
    })
}

fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    // A panicking case thread must not hide the other cases' results.
    m.lock().unwrap_or_else(|p| p.into_inner())
}

fn read_result(dir: &Path, case: &Case) -> Result<CaseResult, SweepError> {
    let path = dir.join("summary.json");
    let text =
        std::fs::read_to_string(&path).map_err(io_err(format!("reading {}", path.display())))?;
    let s: SummaryFields = serde_json::from_str(&text)
        .map_err(|e| input(format!("{}: not a run summary: {e}", path.display())))?;
    let f = |v: Option<f64>| v.unwrap_or(f64::NAN);
    let magnitude = match (s.mean_load_magnitude_n, s.max_load_magnitude_n) {
        (Some(mean_n), Some(max_n)) => Some(analysis::LoadMagnitude {
            mean_n,
            mean_engaged_n: s.mean_load_magnitude_engaged_n,
            max_n,
        }),
        _ => magnitude_from_history(dir, s.mean_window_s, s.engaged_window_s),
    };
    let history = resistance_history(dir, s.mean_window_s);
    let peaks = s
        .resistance_peaks
        .or_else(|| history.as_ref().map(peaks_of));
    let sd = match s.resistance_std_n {
        Some(whole) => [Some(whole), s.resistance_std_engaged_n],
        None => resistance_std_from_history(dir, s.mean_window_s, s.engaged_window_s),
    };
    Ok(CaseResult {
        case: case.name.clone(),
        values: [
            f(s.mean_resistance_n),
            f(s.mean_resistance_engaged_n),
            f(s.max_resistance_n),
            f(sd[0]),
            f(sd[1]),
            f(s.mean_vertical_n),
            f(s.max_vertical_n),
            f(s.min_vertical_n),
            f(magnitude.map(|m| m.mean_n)),
            f(magnitude.and_then(|m| m.mean_engaged_n)),
            f(magnitude.map(|m| m.max_n)),
            history.as_ref().map_or(f(s.load_period_s), period_of),
            peaks.as_ref().map_or(f64::NAN, |p| p.count as f64),
            f(peaks.and_then(|p| p.mean_interval_s)),
            f(s.lindqvist_resistance_n),
            // From the case's scenario, so that summaries written before it was recorded
            // still tabulate it.
            if sim::is_ship(&case.scenario) {
                sim::riska_resistance(&case.scenario)
            } else {
                f64::NAN
            },
            f(s.wall_s),
        ],
        dx_m: case.scenario.dx(),
        particles: f(s.particles),
        steps: f(s.steps),
        critical_stretch_tension: case.scenario.ice.s0_tension(),
        critical_stretch_compression: case.scenario.ice.s0_compression(),
        energy: s
            .energy
            .map_or([f64::NAN; ENERGY_COLUMNS.len()], |e| e.shares()),
        mount: s.mount.map(|m| m.values()),
        moment: s.mean_moment_nm.map(|mean| {
            let axes = |v: Option<[Option<f64>; 3]>| v.unwrap_or([None; 3]).map(f);
            let [mean, engaged, max] = [
                axes(Some(mean)),
                axes(s.mean_moment_engaged_nm),
                axes(s.max_abs_moment_nm),
            ];
            std::array::from_fn(|i| [mean, engaged, max][i / 3][i % 3])
        }),
    })
}

/// The resistance's standard deviation over the whole and the engaged window of a case
/// written before the summary recorded it, from its `ice_load.csv` (`analysis::window_std`, as
/// the run computes it); None where the history or a window is missing.
fn resistance_std_from_history(
    dir: &Path,
    window: Option<[f64; 2]>,
    engaged: Option<[f64; 2]>,
) -> [Option<f64>; 2] {
    let Some([t, fx]) = output::read_columns(&dir.join("ice_load.csv"), ["t_s", "fx_n"]) else {
        return [None, None];
    };
    let resistance: Vec<f64> = fx.iter().map(|f| -f).collect();
    let sd = |w: Option<[f64; 2]>| w.map(|[a, b]| analysis::window_std(&t, &resistance, a, b));
    [sd(window), sd(engaged)]
}

/// |F| statistics of a case written before the summary recorded them, from its
/// `ice_load.csv` and the summary's windows; None without them.
fn magnitude_from_history(
    dir: &Path,
    window: Option<[f64; 2]>,
    engaged: Option<[f64; 2]>,
) -> Option<analysis::LoadMagnitude> {
    let [t, fx, fy, fz] =
        output::read_columns(&dir.join("ice_load.csv"), ["t_s", "fx_n", "fy_n", "fz_n"])?;
    Some(analysis::load_magnitude(
        &t,
        [&fx, &fy, &fz],
        window?,
        engaged,
    ))
}

/// The resistance over the summary's window from a case's `ice_load.csv`: (t, −Fx) of the rows
/// in it. None without a history or window.
fn resistance_history(dir: &Path, window: Option<[f64; 2]>) -> Option<(Vec<f64>, Vec<f64>)> {
    let [w0, w1] = window?;
    let [t, fx] = output::read_columns(&dir.join("ice_load.csv"), ["t_s", "fx_n"])?;
    Some(
        t.iter()
            .zip(&fx)
            .filter(|(t, _)| **t >= w0 && **t <= w1)
            .map(|(t, f)| (*t, -f))
            .unzip(),
    )
}

/// The load period of a case's history by the current estimator (`analysis::dominant_period`):
/// summaries written before its last change (session 21: a peak at the end of the search is
/// "not resolved") keep the value they were written with, the table gives the current one.
/// The sample interval is the rows' median spacing (`analysis::sample_interval`).
fn period_of(history: &(Vec<f64>, Vec<f64>)) -> f64 {
    analysis::dominant_period(&history.1, analysis::sample_interval(&history.0))
}

/// [`PeakFields`] of a case whose summary predates them, from its history (as the run
/// computes them).
fn peaks_of(history: &(Vec<f64>, Vec<f64>)) -> PeakFields {
    let (t, r) = history;
    let p = analysis::peak_summary(t, r, f64::NEG_INFINITY, f64::INFINITY);
    PeakFields {
        count: p.count,
        mean_interval_s: p.mean_interval_s,
    }
}

pub(super) fn case_of<'a>(sweep: &'a Sweep, r: &CaseResult) -> Option<&'a Case> {
    sweep.cases.iter().find(|c| c.name == r.case)
}

pub(super) fn x_of(sweep: &Sweep, case: &Case, key: &str) -> Option<f64> {
    let i = sweep.varied.iter().position(|k| k == key)?;
    case.values.get(i)?.as_ref().and_then(as_f64)
}

fn compute_fits(sweep: &Sweep, results: &[CaseResult]) -> Vec<FitResult> {
    sweep
        .fits
        .iter()
        .map(|spec| {
            let mut xs = Vec::new();
            let mut ys = Vec::new();
            for r in results {
                if let Some(x) = case_of(sweep, r).and_then(|c| x_of(sweep, c, &spec.x)) {
                    xs.push(x.powf(spec.x_power));
                    ys.push(r.get(&spec.y));
                }
            }
            FitResult {
                spec: spec.clone(),
                fit: linear_fit(&xs, &ys),
            }
        })
        .collect()
}

/// The names of the folders in `dir`, sorted (none if it is missing).
fn folder_list(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .flatten()
        .filter(|e| e.path().is_dir())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

/// [`folder_list`] for a message ("nothing" if none).
fn folder_names(dir: &Path) -> String {
    let names = folder_list(dir);
    if names.is_empty() {
        "nothing".into()
    } else {
        names.join(", ")
    }
}
