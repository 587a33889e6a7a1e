//! Parameter studies (paper Sections 5.2–5.4): one base scenario, values varied by key path,
//! one run per case, and a table, linear fits and plots over the cases.
//!
//! A sweep file (TOML) names a base scenario (path relative to the sweep file) and what to
//! change. Overrides are applied to the base's parsed TOML before it is read as a [`Scenario`],
//! so a misspelt key path is rejected like a misspelt key in a scenario file. Layers, later
//! ones winning: the base, minus `unset`, plus `[set]` (every case), plus the case's own values
//! (`[vary]` axes, or a `[[case]]`'s `set`).
//!
//! ```toml
//! title = "ice thickness at 3 kn"
//! base = "../scenarios/paper-5.1-level-ice.toml"
//! unset = ["ice.critical_stretch_compression"]   # optional: keys removed from the base
//! plot_x = "ice.thickness_m"                     # optional: x axis of plots/mean_load.png
//! lindqvist = true                               # optional: draw Lindqvist's curve
//! fit = "ice.thickness_m"                        # or [[fit]] x = …, y = …, x_power = …
//!
//! [set]                                          # optional: for every case
//! run.duration_s = 10
//!
//! [vary]                                         # product of axes (first axis slowest) …
//! ice.thickness_m = [0.5, 0.75, 1.0]
//!
//! [reference]                                    # optional: one value per case, in order
//! label = "paper Table 5"
//! mean_resistance_n = [315828.46, 650577.60, 988055.98]
//!
//! # … or explicit cases instead of [vary]:
//! # [[case]]
//! # name = "E-1.8GPa"
//! # set = { ice.youngs_modulus_pa = 1.8e9, ice.compressive_strength_pa = 5.3e6 }
//! # reference = { mean_resistance_n = 318364 }
//! ```
//!
//! Each case runs into `DIR/cases/<name>/` (see [`crate::sim::run_with`]); a case is finished
//! when its `summary.json` exists (written last, atomically), records this build's
//! [`crate::PHYSICS_REVISION`], and its `scenario.resolved.toml` matches the case, so a rerun on
//! the same DIR runs only what is missing; an unfinished case with a checkpoint of its scenario
//! continues from there ([`CaseState`]). Outputs:
//! `DIR/sweep.csv`, `DIR/sweep.md`, `DIR/fit.csv` (when fits are asked),
//! `DIR/plots/mean_load.png`, `DIR/plots/load_histories.png` and a copy of the sweep file,
//! `DIR/sweep.toml`.

use crate::checkpoint;
use crate::output::csv::push_shortest;
use crate::output::{self, LegendPosition, LinePlot, Series, SeriesStyle};
use crate::record::RunInfo;
use crate::scenario::Scenario;
use crate::sim::{self, RunOutcome, RunProgress, Simulation, CHECKPOINT_FILE};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Mutex;
use toml::{Table, Value};

/// The per-case results a sweep tabulates (columns of `sweep.csv` after the varied keys).
pub const RESULT_COLUMNS: [&str; 9] = [
    "mean_resistance_n",
    "mean_resistance_engaged_n",
    "max_resistance_n",
    "mean_vertical_n",
    "max_vertical_n",
    "load_period_s",
    "lindqvist_resistance_n",
    "riska_resistance_n",
    "wall_s",
];

/// Quantities that `[reference]` values and fits may refer to.
pub const COMPARABLE: [&str; 8] = [
    "mean_resistance_n",
    "mean_resistance_engaged_n",
    "max_resistance_n",
    "mean_vertical_n",
    "max_vertical_n",
    "load_period_s",
    "lindqvist_resistance_n",
    "riska_resistance_n",
];

/// Scenario keys (prefixes) that Lindqvist's formula reads: varying one of them moves the
/// empirical curve, so it is drawn by default.
const LINDQVIST_INPUTS: [&str; 7] = [
    "ice.thickness_m",
    "ice.youngs_modulus_pa",
    "ice.density_kg_m3",
    "structure.speed_kn",
    "structure.speed_m_per_s",
    "water",
    "ship",
];

/// Scenario keys (prefixes) that Riska's formula reads (no ice properties but the
/// thickness): varying one of them draws its curve.
const RISKA_INPUTS: [&str; 4] = [
    "ice.thickness_m",
    "structure.speed_kn",
    "structure.speed_m_per_s",
    "ship",
];

/// An empirical resistance of a case's scenario (N), drawn between the cases.
type EmpiricalFormula = fn(&Scenario) -> f64;

/// Guard against a product of axes that no machine could run.
const MAX_CASES: usize = 10_000;

const SWEEP_KEYS: [&str; 10] = [
    "title",
    "base",
    "unset",
    "set",
    "vary",
    "case",
    "reference",
    "fit",
    "plot_x",
    "lindqvist",
];

#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    /// Bad input (sweep file, base scenario, options, or an output folder holding other
    /// results); the message names the key, the value and what is allowed.
    #[error("{0}")]
    Input(String),
    #[error("{what}")]
    Io {
        what: String,
        #[source]
        source: std::io::Error,
    },
    #[error("output: {0}")]
    Output(#[from] output::OutputError),
    #[error("starting a thread pool: {0}")]
    Threads(String),
    /// Some cases failed; the others ran and the tables hold them.
    #[error("{} of {total} cases failed: {}", failed.len(), failed.join("; "))]
    Failed { failed: Vec<String>, total: usize },
    /// Stopped on request ([`RunOptions::stop`]): the cases that were running kept their
    /// checkpoints, the tables hold the finished ones.
    #[error("interrupted: {}; rerun the same command to continue", describe_interrupted(.interrupted, .not_started))]
    Interrupted {
        /// Cases stopped with a checkpoint, as "name (step N)".
        interrupted: Vec<String>,
        /// Cases that had not started.
        not_started: Vec<String>,
    },
}

fn describe_interrupted(interrupted: &[String], not_started: &[String]) -> String {
    let mut parts = Vec::new();
    if !interrupted.is_empty() {
        parts.push(format!("checkpoint kept for {}", interrupted.join(", ")));
    }
    if !not_started.is_empty() {
        parts.push(format!("not started: {}", not_started.join(", ")));
    }
    if parts.is_empty() {
        "before any case started".into()
    } else {
        parts.join("; ")
    }
}

impl SweepError {
    /// True for errors in the user's input (the CLI exits with code 2).
    pub fn is_input(&self) -> bool {
        matches!(self, SweepError::Input(_))
    }
}

fn input(msg: impl Into<String>) -> SweepError {
    SweepError::Input(msg.into())
}

fn io_err(what: impl Into<String>) -> impl FnOnce(std::io::Error) -> SweepError {
    let what = what.into();
    move |source| SweepError::Io { what, source }
}

// ---------------------------------------------------------------------------------------------
// Key paths on TOML tables

/// Sets `path` (dot-separated) in `root` to `value`, creating intermediate tables. Errors if a
/// segment on the way holds a value that is not a table.
pub fn set_path(root: &mut Table, path: &str, value: Value) -> Result<(), String> {
    let segs = split_path(path)?;
    let (last, parents) = segs.split_last().ok_or("empty key path")?;
    let mut t = root;
    for (i, seg) in parents.iter().enumerate() {
        let entry = t
            .entry(seg.to_string())
            .or_insert_with(|| Value::Table(Table::new()));
        t = match entry {
            Value::Table(inner) => inner,
            other => {
                return Err(format!(
                    "{}: is a {}, not a table, so it has no key `{}`",
                    segs[..=i].join("."),
                    other.type_str(),
                    segs[i + 1]
                ))
            }
        };
    }
    t.insert(last.to_string(), value);
    Ok(())
}

/// The value at `path`, if every segment exists.
pub fn get_path<'a>(root: &'a Table, path: &str) -> Option<&'a Value> {
    let segs = split_path(path).ok()?;
    let (last, parents) = segs.split_last()?;
    let mut t = root;
    for seg in parents {
        t = t.get(*seg)?.as_table()?;
    }
    t.get(*last)
}

/// Removes `path`; returns the removed value.
pub fn remove_path(root: &mut Table, path: &str) -> Option<Value> {
    let segs = split_path(path).ok()?;
    let (last, parents) = segs.split_last()?;
    let mut t = root;
    for seg in parents {
        t = t.get_mut(*seg)?.as_table_mut()?;
    }
    t.remove(*last)
}

/// `KEY=VALUE` (the command line's `--set`): the value read as TOML (a number, a boolean, a
/// quoted string, an array), a bare word as a string.
pub fn parse_setting(arg: &str) -> Result<(String, Value), String> {
    let Some((key, value)) = arg.split_once('=') else {
        return Err(format!(
            "--set {arg}: expected KEY=VALUE, e.g. --set ice.layers=2"
        ));
    };
    let (key, value) = (key.trim(), value.trim());
    split_path(key).map_err(|e| format!("--set {arg}: {e}"))?;
    let parsed = format!("v = {value}")
        .parse::<Table>()
        .ok()
        .and_then(|mut t| t.remove("v"))
        .unwrap_or_else(|| Value::String(value.to_string()));
    Ok((key.to_string(), parsed))
}

fn split_path(path: &str) -> Result<Vec<&str>, String> {
    let segs: Vec<&str> = path.split('.').collect();
    if segs.iter().any(|s| s.is_empty()) {
        return Err(format!("`{path}`: not a key path (empty segment)"));
    }
    Ok(segs)
}

/// Flattens a table into (key path, leaf value) pairs: nested tables (TOML's dotted keys) and
/// quoted keys holding dots both become dot-separated paths; arrays are leaves.
fn flatten(prefix: &str, t: &Table, out: &mut Vec<(String, Value)>) {
    for (k, v) in t {
        let path = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            Value::Table(inner) => flatten(&path, inner, out),
            _ => out.push((path, v.clone())),
        }
    }
}

fn flatten_unique(what: &str, t: &Table) -> Result<Vec<(String, Value)>, SweepError> {
    let mut out = Vec::new();
    flatten("", t, &mut out);
    for (i, (k, _)) in out.iter().enumerate() {
        if out[..i].iter().any(|(k2, _)| k2 == k) {
            return Err(input(format!("{what}: key path {k} is given twice")));
        }
        split_path(k).map_err(|e| input(format!("{what}: {e}")))?;
    }
    Ok(out)
}

/// Reads a scenario from `base` with `overrides` applied in order, and validates it. Errors
/// name the key path: unknown paths are rejected (scenario keys are `deny_unknown_fields`).
pub fn scenario_with(base: &Table, overrides: &[(String, Value)]) -> Result<Scenario, String> {
    let mut t = base.clone();
    for (k, v) in overrides {
        set_path(&mut t, k, v.clone()).map_err(|e| format!("{k} = {v}: {e}"))?;
    }
    let s: Scenario = Value::Table(t)
        .try_into()
        .map_err(|e: toml::de::Error| describe_de_error(&e, overrides))?;
    s.validate().map_err(|e| e.to_string())?;
    Ok(s)
}

/// A scenario from its TOML `text` with `KEY=VALUE` settings (the command line's `--set`,
/// [`parse_setting`]) applied in order, validated; errors name the key path.
pub fn scenario_with_settings(text: &str, settings: &[String]) -> Result<Scenario, String> {
    let base: Table = text.parse().map_err(|e: toml::de::Error| e.to_string())?;
    let overrides = settings
        .iter()
        .map(|a| parse_setting(a))
        .collect::<Result<Vec<_>, _>>()?;
    scenario_with(&base, &overrides)
}

/// Turns a deserialisation error into "path = value: what is wrong". toml reports the table
/// the error is in on a line "in `a.b`"; an unknown field is then `a.b.<field>`.
fn describe_de_error(e: &toml::de::Error, overrides: &[(String, Value)]) -> String {
    let msg = e.message().trim();
    let shown = e.to_string();
    let parent = shown
        .lines()
        .find_map(|l| l.trim().strip_prefix("in `")?.strip_suffix('`'))
        .map(str::to_string);
    let joined = |field: &str| match &parent {
        Some(p) => format!("{p}.{field}"),
        None => field.to_string(),
    };
    let field = msg
        .strip_prefix("unknown field `")
        .and_then(|r| r.split('`').next());
    let (path, unknown) = match field {
        Some(f) => (joined(f), true),
        None => (parent.clone().unwrap_or_default(), false),
    };
    let culprit = overrides
        .iter()
        .find(|(k, _)| !path.is_empty() && (*k == path || k.starts_with(&format!("{path}."))));
    match (culprit, unknown) {
        (Some((k, v)), true) => {
            format!("{k} = {v}: unknown key path: the scenario has no key {path} ({msg})")
        }
        (None, true) => format!("{path}: unknown key ({msg})"),
        (Some((k, v)), false) => format!("{k} = {v}: {msg}"),
        (None, false) if !path.is_empty() => format!("{path}: {msg}"),
        (None, false) => msg.to_string(),
    }
}

// ---------------------------------------------------------------------------------------------
// The sweep file

/// A linear fit asked for in the sweep file: `y = slope · x^x_power + intercept`.
#[derive(Clone, Debug, PartialEq)]
pub struct FitSpec {
    pub x: String,
    pub y: String,
    pub x_power: f64,
    /// A published fit to compare with (e.g. the paper's Eqs. 17–19): (slope, intercept).
    pub reference: Option<(f64, f64)>,
    pub reference_label: String,
}

/// One case of a sweep.
#[derive(Clone, Debug)]
pub struct Case {
    /// Folder name under `DIR/cases/` and row label.
    pub name: String,
    /// Legend label in plots.
    pub label: String,
    /// The case's own overrides (on top of the sweep's `[set]`).
    pub overrides: Vec<(String, Value)>,
    /// The value of each varied key in this case (`None`: not set and no default to show).
    pub values: Vec<Option<Value>>,
    /// The scenario this case runs, resolved (derived critical stretches filled in).
    pub scenario: Scenario,
    /// Reference values: (quantity, value).
    pub reference: Vec<(String, f64)>,
    /// The merged TOML table the scenario was read from (to evaluate Lindqvist between cases).
    table: Table,
}

/// A parsed and validated sweep: every case's scenario has been read and checked.
#[derive(Clone, Debug)]
pub struct Sweep {
    pub title: String,
    /// The sweep file and its text (copied to `DIR/sweep.toml`).
    pub file: PathBuf,
    pub text: String,
    /// The base scenario file, resolved against the sweep file's folder.
    pub base: PathBuf,
    pub unset: Vec<String>,
    pub set: Vec<(String, Value)>,
    /// Varied key paths, one column each.
    pub varied: Vec<String>,
    pub cases: Vec<Case>,
    pub fits: Vec<FitSpec>,
    /// x axis of the mean-load plot (`None`: no varied key has a number in every case, so
    /// there is no such plot).
    pub plot_x: Option<String>,
    pub lindqvist: bool,
    /// Riska's curve in the mean-load plot: the sweep varies one of its inputs.
    pub riska: bool,
    pub reference_label: String,
    /// Quantities with reference values, in the order first seen.
    pub reference_quantities: Vec<String>,
}

impl Sweep {
    /// Reads a sweep file and its base scenario and builds every case.
    pub fn load(path: &Path) -> Result<Sweep, SweepError> {
        Sweep::load_with(path, &[])
    }

    /// [`Sweep::load`] with extra `(key path, value)` settings for every case on top of the
    /// file's `[set]` (the command line's `--set`, e.g. a coarser lattice for a quick pass).
    /// A key the sweep varies is refused: the cases would override it.
    pub fn load_with(path: &Path, extra: &[(String, Value)]) -> Result<Sweep, SweepError> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| input(format!("cannot read sweep file {}: {e}", path.display())))?;
        Sweep::parse(path, &text, extra).map_err(|e| match e {
            SweepError::Input(m) => input(format!("{}: {m}", path.display())),
            other => other,
        })
    }

    fn parse(path: &Path, text: &str, extra: &[(String, Value)]) -> Result<Sweep, SweepError> {
        let doc: Table = text.parse().map_err(|e: toml::de::Error| {
            let line = e
                .span()
                .map(|r| text[..r.start.min(text.len())].matches('\n').count() + 1);
            input(match line {
                Some(l) => format!("line {l}: {}", e.message()),
                None => e.message().to_string(),
            })
        })?;
        for k in doc.keys() {
            if !SWEEP_KEYS.contains(&k.as_str()) {
                return Err(input(format!(
                    "unknown key `{k}` in the sweep file; allowed: {}",
                    SWEEP_KEYS.join(", ")
                )));
            }
        }
        let title = match doc.get("title") {
            None => path
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default(),
            Some(v) => v
                .as_str()
                .ok_or_else(|| input(format!("title = {v}: must be a string")))?
                .to_string(),
        };
        let base_rel = match doc.get("base") {
            Some(Value::String(s)) => s.clone(),
            Some(v) => return Err(input(format!("base = {v}: must be a path (string)"))),
            None => {
                return Err(input(
                    "base: missing; name the base scenario, relative to the sweep file",
                ))
            }
        };
        let dir = path.parent().unwrap_or(Path::new(""));
        let base = dir.join(&base_rel);
        let base_text = std::fs::read_to_string(&base).map_err(|e| {
            input(format!(
                "base = \"{base_rel}\": cannot read {}: {e}",
                base.display()
            ))
        })?;
        // The base must be a valid scenario on its own (errors with line numbers).
        Scenario::from_toml(&base_text)
            .map_err(|e| input(format!("base scenario {}: {e}", base.display())))?;
        let mut base_table: Table = base_text
            .parse()
            .map_err(|e: toml::de::Error| input(format!("{}: {}", base.display(), e.message())))?;

        let unset: Vec<String> = match doc.get("unset") {
            None => Vec::new(),
            Some(Value::Array(a)) => a
                .iter()
                .map(|v| {
                    v.as_str()
                        .map(str::to_string)
                        .ok_or_else(|| input(format!("unset: {v} is not a key path (string)")))
                })
                .collect::<Result<_, _>>()?,
            Some(v) => return Err(input(format!("unset = {v}: must be a list of key paths"))),
        };
        for k in &unset {
            if remove_path(&mut base_table, k).is_none() {
                return Err(input(format!(
                    "unset: {k} is not set in the base scenario {} (nothing to remove)",
                    base.display()
                )));
            }
        }

        let mut set = match doc.get("set") {
            None => Vec::new(),
            Some(Value::Table(t)) => flatten_unique("[set]", t)?,
            Some(v) => return Err(input(format!("set = {v}: must be a table"))),
        };
        for (k, v) in extra {
            split_path(k).map_err(|e| input(format!("--set {k}: {e}")))?;
            set.retain(|(k2, _)| k2 != k);
            set.push((k.clone(), v.clone()));
        }

        let (mut drafts, varied) =
            match (doc.get("vary"), doc.get("case")) {
                (Some(_), Some(_)) => return Err(input(
                    "give either [vary] (a product of axes) or [[case]] (explicit cases), not both",
                )),
                (None, None) => {
                    return Err(input(
                        "nothing to vary: give [vary] axes or [[case]] entries",
                    ))
                }
                (Some(Value::Table(t)), None) => axes_cases(t, &set)?,
                (Some(v), None) => return Err(input(format!("vary = {v}: must be a table"))),
                (None, Some(Value::Array(a))) => explicit_cases(a)?,
                (None, Some(v)) => {
                    return Err(input(format!(
                        "case = {v}: must be an array of tables ([[case]])"
                    )))
                }
            };
        for (k, _) in extra {
            let overridden = varied.iter().any(|v| v == k)
                || drafts
                    .iter()
                    .any(|d| d.overrides.iter().any(|(k2, _)| k2 == k));
            if overridden {
                return Err(input(format!(
                    "--set {k}: the sweep sets this key per case, so it cannot be set for all of them"
                )));
            }
        }
        let (reference_label, mut reference_quantities) =
            parse_reference(doc.get("reference"), &mut drafts)?;
        for d in &drafts {
            for (q, _) in &d.reference {
                if !reference_quantities.contains(q) {
                    reference_quantities.push(q.clone());
                }
            }
        }

        // Build and validate every case's scenario now, before anything runs.
        let mut cases = Vec::with_capacity(drafts.len());
        for d in drafts {
            let all: Vec<(String, Value)> = set.iter().chain(&d.overrides).cloned().collect();
            let mut scenario = scenario_with(&base_table, &all)
                .map_err(|e| input(format!("case {}: {e}", d.name)))?
                .resolved();
            // The base's title describes the base (its thickness, say); a case's plots and
            // summary are titled by the sweep and the case, unless the case sets a title.
            if !all.iter().any(|(k, _)| k == "title") {
                scenario.title = format!("{title}: {}", d.name);
            }
            let mut table = base_table.clone();
            for (k, v) in &all {
                // Cannot fail: scenario_with applied the same paths.
                let _ = set_path(&mut table, k, v.clone());
            }
            // Each varied key's value: as set, else as resolved (a default of the base).
            let resolved = Value::try_from(&scenario)
                .ok()
                .and_then(|v| v.as_table().cloned());
            let values = varied
                .iter()
                .map(|k| {
                    get_path(&table, k)
                        .or_else(|| resolved.as_ref().and_then(|t| get_path(t, k)))
                        .cloned()
                })
                .collect();
            cases.push(Case {
                name: d.name,
                label: d.label,
                overrides: d.overrides,
                values,
                scenario,
                reference: d.reference,
                table,
            });
        }

        let fits = parse_fits(doc.get("fit"), &varied, &cases)?;
        let numeric = |k: &str| -> bool {
            let i = varied.iter().position(|v| v == k);
            i.is_some_and(|i| {
                cases
                    .iter()
                    .all(|c| c.values[i].as_ref().and_then(as_f64).is_some())
            })
        };
        let plot_x = match doc.get("plot_x") {
            Some(Value::String(k)) => {
                if !numeric(k) {
                    return Err(input(format!(
                        "plot_x = \"{k}\": must be a varied key with a number in every case (varied: {})",
                        varied.join(", ")
                    )));
                }
                Some(k.clone())
            }
            Some(v) => return Err(input(format!("plot_x = {v}: must be a key path"))),
            None => fits
                .first()
                .map(|f| f.x.clone())
                .or_else(|| varied.iter().find(|k| numeric(k)).cloned()),
        };
        // The ship formulas apply to ship bows only.
        let ships = cases.iter().all(|c| sim::is_ship(&c.scenario));
        let lindqvist = match doc.get("lindqvist") {
            Some(Value::Boolean(b)) => *b,
            Some(v) => return Err(input(format!("lindqvist = {v}: must be true or false"))),
            None => {
                ships
                    && varied.iter().any(|k| {
                        LINDQVIST_INPUTS
                            .iter()
                            .any(|p| k == p || k.starts_with(&format!("{p}.")))
                    })
            }
        };
        let riska = ships
            && varied.iter().any(|k| {
                RISKA_INPUTS
                    .iter()
                    .any(|p| k == p || k.starts_with(&format!("{p}.")))
            });
        Ok(Sweep {
            riska,
            title,
            file: path.to_path_buf(),
            text: text.to_string(),
            base,
            unset,
            set,
            varied,
            cases,
            fits,
            plot_x,
            lindqvist,
            reference_label,
            reference_quantities,
        })
    }

    /// The case folder of `case` under `out`.
    pub fn case_dir(out: &Path, case: &Case) -> PathBuf {
        out.join("cases").join(&case.name)
    }
}

/// A case before its scenario is read.
struct Draft {
    name: String,
    label: String,
    overrides: Vec<(String, Value)>,
    reference: Vec<(String, f64)>,
}

fn draft(name: String, label: String, overrides: Vec<(String, Value)>) -> Draft {
    Draft {
        name,
        label,
        overrides,
        reference: Vec::new(),
    }
}

/// Cases of a product of axes, first axis slowest; names like `thickness_m=0.75`.
fn axes_cases(t: &Table, set: &[(String, Value)]) -> Result<(Vec<Draft>, Vec<String>), SweepError> {
    let axes = flatten_unique("[vary]", t)?;
    if axes.is_empty() {
        return Err(input("[vary]: no axes"));
    }
    let mut lists = Vec::new();
    for (k, v) in &axes {
        if set.iter().any(|(s, _)| s == k) {
            return Err(input(format!(
                "{k}: is both in [set] and in [vary]; keep one"
            )));
        }
        match v {
            Value::Array(a) if !a.is_empty() => lists.push(a.clone()),
            _ => {
                return Err(input(format!(
                    "[vary] {k} = {v}: must be a non-empty list of values"
                )))
            }
        }
    }
    let total = lists
        .iter()
        .try_fold(1usize, |acc, l| acc.checked_mul(l.len()));
    match total {
        Some(n) if n <= MAX_CASES => {}
        _ => {
            return Err(input(format!(
                "[vary]: the product of the axes has more than {MAX_CASES} cases"
            )))
        }
    }
    // Short names from the last segment, unless two axes share it.
    let last = |k: &str| k.rsplit('.').next().unwrap_or(k).to_string();
    let short: Vec<String> = axes
        .iter()
        .map(|(k, _)| {
            let l = last(k);
            if axes.iter().filter(|(k2, _)| last(k2) == l).count() > 1 {
                k.clone()
            } else {
                l
            }
        })
        .collect();
    let mut cases = Vec::new();
    let mut idx = vec![0usize; lists.len()];
    loop {
        let mut overrides = Vec::new();
        let mut name = Vec::new();
        let mut label = Vec::new();
        for (a, &i) in idx.iter().enumerate() {
            let v = lists[a][i].clone();
            name.push(format!("{}={}", short[a], name_value(&v)));
            label.push(format!("{} = {}", short[a], cell(&v)));
            overrides.push((axes[a].0.clone(), v));
        }
        let name = name.join(",");
        if cases.iter().any(|c: &Draft| c.name == name) {
            return Err(input(format!(
                "[vary]: case {name} comes twice (a value is repeated on an axis)"
            )));
        }
        cases.push(draft(name, label.join(", "), overrides));
        // Odometer: the last axis turns fastest.
        let mut a = lists.len();
        loop {
            if a == 0 {
                let varied = axes.into_iter().map(|(k, _)| k).collect();
                return Ok((cases, varied));
            }
            a -= 1;
            idx[a] += 1;
            if idx[a] < lists[a].len() {
                break;
            }
            idx[a] = 0;
        }
    }
}

/// `[[case]]` entries: `name` (required), `set` (overrides), `reference` (values).
fn explicit_cases(a: &[Value]) -> Result<(Vec<Draft>, Vec<String>), SweepError> {
    if a.is_empty() {
        return Err(input("[[case]]: no cases"));
    }
    if a.len() > MAX_CASES {
        return Err(input(format!("[[case]]: more than {MAX_CASES} cases")));
    }
    let mut cases: Vec<Draft> = Vec::new();
    let mut varied: Vec<String> = Vec::new();
    for (i, v) in a.iter().enumerate() {
        let n = i + 1;
        let t = v
            .as_table()
            .ok_or_else(|| input(format!("case {n}: must be a table ([[case]])")))?;
        for k in t.keys() {
            if !["name", "set", "reference"].contains(&k.as_str()) {
                return Err(input(format!(
                    "case {n}: unknown key `{k}`; allowed: name, set (key paths and values), reference"
                )));
            }
        }
        let name = match t.get("name") {
            Some(Value::String(s)) => s.clone(),
            Some(v) => return Err(input(format!("case {n}: name = {v}: must be a string"))),
            None => {
                return Err(input(format!(
                    "case {n}: name: missing (it names the case's folder)"
                )))
            }
        };
        check_name(&name).map_err(|e| input(format!("case {n}: name = \"{name}\": {e}")))?;
        if cases.iter().any(|c| c.name == name) {
            return Err(input(format!("case {n}: name = \"{name}\": used twice")));
        }
        let overrides = match t.get("set") {
            None => Vec::new(),
            Some(Value::Table(s)) => flatten_unique(&format!("case {name}: set"), s)?,
            Some(v) => {
                return Err(input(format!(
                    "case {name}: set = {v}: must be a table of key paths and values"
                )))
            }
        };
        for (k, _) in &overrides {
            if !varied.contains(k) {
                varied.push(k.clone());
            }
        }
        let mut c = draft(name.clone(), name.clone(), overrides);
        match t.get("reference") {
            None => {}
            Some(Value::Table(r)) => {
                for (q, v) in r {
                    check_quantity(&format!("case {name}: reference"), q)?;
                    let x = as_f64(v).ok_or_else(|| {
                        input(format!("case {name}: reference.{q} = {v}: must be a number"))
                    })?;
                    c.reference.push((q.clone(), x));
                }
            }
            Some(v) => {
                return Err(input(format!(
                    "case {name}: reference = {v}: must be a table like {{ mean_resistance_n = 3.2e5 }}"
                )))
            }
        }
        cases.push(c);
    }
    Ok((cases, varied))
}

fn check_name(name: &str) -> Result<(), String> {
    let ok = !name.is_empty()
        && name.len() <= 100
        && name != "."
        && name != ".."
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "._-=,+".contains(c));
    if ok {
        Ok(())
    } else {
        Err("must be 1–100 characters of A–Z a–z 0–9 . _ - = , + (it names a folder)".into())
    }
}

fn check_quantity(what: &str, q: &str) -> Result<(), SweepError> {
    if COMPARABLE.contains(&q) {
        Ok(())
    } else {
        Err(input(format!(
            "{what}: `{q}` is not a result; allowed: {}",
            COMPARABLE.join(", ")
        )))
    }
}

/// `[reference]`: `label` and, per quantity, one number per case in case order.
fn parse_reference(
    v: Option<&Value>,
    cases: &mut [Draft],
) -> Result<(String, Vec<String>), SweepError> {
    let mut label = "reference".to_string();
    let mut quantities = Vec::new();
    let t = match v {
        None => return Ok((label, quantities)),
        Some(Value::Table(t)) => t,
        Some(v) => return Err(input(format!("reference = {v}: must be a table"))),
    };
    for (k, v) in t {
        if k == "label" {
            label = v
                .as_str()
                .ok_or_else(|| input(format!("reference.label = {v}: must be a string")))?
                .to_string();
            continue;
        }
        check_quantity("[reference]", k)?;
        let a = match v {
            Value::Array(a) if a.len() == cases.len() => a,
            _ => {
                return Err(input(format!(
                    "reference.{k} = {v}: must be a list of {} numbers, one per case in order",
                    cases.len()
                )))
            }
        };
        for (c, x) in cases.iter_mut().zip(a) {
            let x =
                as_f64(x).ok_or_else(|| input(format!("reference.{k}: {x} is not a number")))?;
            if c.reference.iter().any(|(q, _)| q == k) {
                return Err(input(format!(
                    "reference.{k}: case {} has its own reference.{k}; give one of them",
                    c.name
                )));
            }
            c.reference.push((k.clone(), x));
        }
        quantities.push(k.clone());
    }
    Ok((label, quantities))
}

/// `fit = "key"`, `[fit]` or `[[fit]]` with `x`, `y` (default mean_resistance_n), `x_power`
/// (default 1), `reference_slope` + `reference_intercept`, `reference_label`.
fn parse_fits(
    v: Option<&Value>,
    varied: &[String],
    cases: &[Case],
) -> Result<Vec<FitSpec>, SweepError> {
    let items: Vec<Value> = match v {
        None => return Ok(Vec::new()),
        Some(Value::Array(a)) => a.clone(),
        Some(other) => vec![other.clone()],
    };
    let mut fits = Vec::new();
    for item in items {
        let mut f = FitSpec {
            x: String::new(),
            y: "mean_resistance_n".into(),
            x_power: 1.0,
            reference: None,
            reference_label: "reference fit".into(),
        };
        match &item {
            Value::String(s) => f.x = s.clone(),
            Value::Table(t) => {
                let (mut slope, mut intercept) = (None, None);
                for (k, v) in t {
                    let num = || {
                        as_f64(v)
                            .filter(|x| x.is_finite())
                            .ok_or_else(|| input(format!("fit.{k} = {v}: must be a number")))
                    };
                    match k.as_str() {
                        "x" => {
                            f.x = v
                                .as_str()
                                .ok_or_else(|| input(format!("fit.x = {v}: must be a key path")))?
                                .to_string()
                        }
                        "y" => {
                            let y = v.as_str().ok_or_else(|| {
                                input(format!("fit.y = {v}: must be a result name"))
                            })?;
                            check_quantity("fit.y", y)?;
                            f.y = y.to_string();
                        }
                        "x_power" => {
                            let p = num()?;
                            if p == 0.0 {
                                return Err(input("fit.x_power = 0: must be non-zero"));
                            }
                            f.x_power = p;
                        }
                        "reference_slope" => slope = Some(num()?),
                        "reference_intercept" => intercept = Some(num()?),
                        "reference_label" => {
                            f.reference_label = v
                                .as_str()
                                .ok_or_else(|| {
                                    input(format!("fit.reference_label = {v}: must be a string"))
                                })?
                                .to_string()
                        }
                        _ => {
                            return Err(input(format!(
                                "fit: unknown key `{k}`; allowed: x, y, x_power, reference_slope, reference_intercept, reference_label"
                            )))
                        }
                    }
                }
                f.reference = match (slope, intercept) {
                    (Some(a), Some(b)) => Some((a, b)),
                    (None, None) => None,
                    _ => {
                        return Err(input(
                            "fit: give reference_slope and reference_intercept together",
                        ))
                    }
                };
            }
            other => {
                return Err(input(format!(
                    "fit = {other}: must be a key path or a table with x = \"key.path\""
                )))
            }
        }
        let i = varied.iter().position(|k| *k == f.x).ok_or_else(|| {
            input(format!(
                "fit.x = \"{}\": must be a varied key ({})",
                f.x,
                varied.join(", ")
            ))
        })?;
        for c in cases {
            let x = c.values[i].as_ref().and_then(as_f64);
            let ok = x.is_some_and(|x| x.powf(f.x_power).is_finite());
            if !ok {
                return Err(input(format!(
                    "fit.x = \"{}\": case {} has {} there, not a number{}",
                    f.x,
                    c.name,
                    c.values[i]
                        .as_ref()
                        .map(cell)
                        .unwrap_or_else(|| "nothing".into()),
                    if f.x_power != 1.0 {
                        " whose x_power is finite"
                    } else {
                        ""
                    }
                )));
            }
        }
        fits.push(f);
    }
    Ok(fits)
}

fn as_f64(v: &Value) -> Option<f64> {
    match v {
        Value::Float(x) => Some(*x),
        Value::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

/// A value as a table cell: numbers in shortest round-trip form, strings bare, others as TOML.
fn cell(v: &Value) -> String {
    match v {
        Value::Float(x) => num(*x),
        Value::Integer(i) => i.to_string(),
        Value::String(s) => s.clone(),
        Value::Boolean(b) => b.to_string(),
        other => other.to_string(),
    }
}

/// A value as part of a folder name (characters outside the allowed set become `_`).
fn name_value(v: &Value) -> String {
    let text = match v {
        // 1.8e9 rather than 1800000000: moduli and strengths in Pa stay readable.
        Value::Float(x) if x.abs() >= 1e5 => format!("{x:e}"),
        other => cell(other),
    };
    text.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "._-+".contains(c) {
                c
            } else {
                '_'
            }
        })
        .collect()
}

fn num(x: f64) -> String {
    let mut s = String::new();
    push_shortest(&mut s, x, x.abs());
    s
}

// ---------------------------------------------------------------------------------------------
// Linear fits

/// Least-squares line `y = slope · x + intercept` with the coefficient of determination
/// R² = 1 − SS_res / SS_tot (NaN when all y are equal, where R² is undefined).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct LinearFit {
    pub slope: f64,
    pub intercept: f64,
    pub r2: f64,
    pub n: usize,
}

/// Fits a line through the finite (x, y) pairs; `None` with fewer than two points or when all
/// x are equal.
pub fn linear_fit(x: &[f64], y: &[f64]) -> Option<LinearFit> {
    let pts: Vec<(f64, f64)> = x
        .iter()
        .zip(y)
        .filter(|(a, b)| a.is_finite() && b.is_finite())
        .map(|(a, b)| (*a, *b))
        .collect();
    let n = pts.len();
    if n < 2 {
        return None;
    }
    let mx = pts.iter().map(|p| p.0).sum::<f64>() / n as f64;
    let my = pts.iter().map(|p| p.1).sum::<f64>() / n as f64;
    // Centred sums: no cancellation for x ~ 1e9 (Young's modulus in Pa).
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let syy: f64 = pts.iter().map(|p| (p.1 - my).powi(2)).sum();
    if sxx <= 0.0 {
        return None;
    }
    let slope = sxy / sxx;
    let intercept = my - slope * mx;
    let ss_res: f64 = pts
        .iter()
        .map(|p| (p.1 - (slope * p.0 + intercept)).powi(2))
        .sum();
    let r2 = if syy > 0.0 {
        1.0 - ss_res / syy
    } else {
        f64::NAN
    };
    Some(LinearFit {
        slope,
        intercept,
        r2,
        n,
    })
}

// ---------------------------------------------------------------------------------------------
// Running

/// How to run a sweep.
#[derive(Clone, Debug)]
pub struct RunOptions<'a> {
    /// Cases run at once, each on its own pool of threads / jobs threads.
    pub jobs: usize,
    /// Run only these cases (by name); empty: all. The tables cover every finished case.
    pub only: Vec<String>,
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
            force: false,
            accept_stale: false,
            info: RunInfo::default(),
            stop: None,
        }
    }
}

/// What a sweep reports while it runs.
pub enum Event<'a> {
    /// Already finished on an earlier run of the same DIR.
    Skipped {
        case: &'a str,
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
    mean_vertical_n: Option<f64>,
    max_vertical_n: Option<f64>,
    load_period_s: Option<f64>,
    lindqvist_resistance_n: Option<f64>,
    wall_s: Option<f64>,
    particles: Option<f64>,
    steps: Option<f64>,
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
    let mut held = held.resolved();
    // The title is a label: a case written before sweeps titled their cases is the same case.
    held.title.clone_from(&case.scenario.title);
    if held == case.scenario {
        let revision = summary_revision(dir);
        return Ok(if revision == Some(crate::PHYSICS_REVISION) {
            CaseState::Finished
        } else {
            CaseState::OtherRevision { revision }
        });
    }
    let diff = scenario_diff(&held, &case.scenario);
    Err(input(format!(
        "case {}: {} holds results of a different scenario ({}); results are never overwritten: choose another --out or move that folder away",
        case.name,
        dir.display(),
        diff
    )))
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

/// Runs the sweep into `out`: checks every case (scenario, time step, existing results) before
/// running any, runs the missing ones, and writes the tables, fits and plots.
pub fn run(
    sweep: &Sweep,
    out: &Path,
    opts: &RunOptions,
    on: &(dyn Fn(Event<'_>) + Sync),
) -> Result<Report, SweepError> {
    let threads = rayon::current_num_threads();
    if opts.jobs == 0 || opts.jobs > threads {
        return Err(input(format!(
            "--jobs {}: must be in 1..={threads} (each job needs a thread)",
            opts.jobs
        )));
    }
    for name in &opts.only {
        if !sweep.cases.iter().any(|c| &c.name == name) {
            return Err(input(format!(
                "--case {name}: no such case; cases: {}",
                sweep
                    .cases
                    .iter()
                    .map(|c| c.name.as_str())
                    .collect::<Vec<_>>()
                    .join(" ")
            )));
        }
    }
    // Every case must set up (lattice, structure placement, time step) before any runs.
    for c in &sweep.cases {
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
        let selected = opts.only.is_empty() || opts.only.contains(&c.name);
        match case_state(&dir, c)? {
            CaseState::Finished => skipped.push(c.name.clone()),
            CaseState::OtherRevision { revision } if opts.accept_stale => {
                stale.push(format!("{} ({})", c.name, describe_revision(revision)));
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
    std::fs::create_dir_all(out.join("cases"))
        .map_err(io_err(format!("creating {}", out.display())))?;
    output::write_atomic(out.join("sweep.toml"), sweep.text.as_bytes()).map_err(io_err(
        format!("writing {}", out.join("sweep.toml").display()),
    ))?;
    for name in &skipped {
        on(Event::Skipped { case: name });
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
        let per = (threads / jobs).max(1);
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
    Ok(CaseResult {
        case: case.name.clone(),
        values: [
            f(s.mean_resistance_n),
            f(s.mean_resistance_engaged_n),
            f(s.max_resistance_n),
            f(s.mean_vertical_n),
            f(s.max_vertical_n),
            f(s.load_period_s),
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
    })
}

fn case_of<'a>(sweep: &'a Sweep, r: &CaseResult) -> Option<&'a Case> {
    sweep.cases.iter().find(|c| c.name == r.case)
}

fn x_of(sweep: &Sweep, case: &Case, key: &str) -> Option<f64> {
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

// ---------------------------------------------------------------------------------------------
// Tables

/// Extra columns after [`RESULT_COLUMNS`] in `sweep.csv`.
const EXTRA_COLUMNS: [&str; 6] = [
    "dx_m",
    "particles",
    "steps",
    "critical_stretch_tension",
    "critical_stretch_compression",
    "case",
];

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// The text of `sweep.csv`: a column per varied key (named by its path), the results, any
/// reference values (`reference_<quantity>`), resolution and derived stretches, the case name.
pub fn csv_text(sweep: &Sweep, results: &[CaseResult]) -> String {
    let mut head: Vec<String> = sweep.varied.clone();
    head.extend(RESULT_COLUMNS.iter().map(|s| s.to_string()));
    head.extend(
        sweep
            .reference_quantities
            .iter()
            .map(|q| format!("reference_{q}")),
    );
    head.extend(EXTRA_COLUMNS.iter().map(|s| s.to_string()));
    let mut out: String = head
        .iter()
        .map(|h| csv_field(h))
        .collect::<Vec<_>>()
        .join(",");
    out.push('\n');
    for r in results {
        let Some(c) = case_of(sweep, r) else { continue };
        let mut row: Vec<String> = c
            .values
            .iter()
            .map(|v| v.as_ref().map(|v| csv_field(&cell(v))).unwrap_or_default())
            .collect();
        row.extend(r.values.iter().map(|v| num(*v)));
        for q in &sweep.reference_quantities {
            row.push(
                c.reference
                    .iter()
                    .find(|(k, _)| k == q)
                    .map(|(_, v)| num(*v))
                    .unwrap_or_default(),
            );
        }
        row.push(num(r.dx_m));
        row.push(num(r.particles));
        row.push(num(r.steps));
        row.push(num(r.critical_stretch_tension));
        row.push(num(r.critical_stretch_compression));
        row.push(csv_field(&c.name));
        out.push_str(&row.join(","));
        out.push('\n');
    }
    out
}

/// A number for a Markdown table: whole units above 1000, else four significant digits.
fn md_num(x: f64) -> String {
    if !x.is_finite() {
        return "—".into();
    }
    if x.abs() >= 1000.0 || (x.fract() == 0.0 && x.abs() < 1e15) {
        format!("{x:.0}")
    } else if x == 0.0 {
        "0".into()
    } else {
        let d = (3 - x.abs().log10().floor() as i32).clamp(0, 12) as usize;
        format!("{x:.d$}")
    }
}

/// Six significant digits (fit coefficients; fit.csv has them in full).
fn sig6(x: f64) -> String {
    if x.is_finite() {
        format!("{x:.5e}")
    } else {
        "—".into()
    }
}

/// Relative difference (a − b)/b in percent, signed.
fn rel(a: f64, b: f64) -> String {
    if a.is_finite() && b.is_finite() && b != 0.0 {
        format!("{:+.1} %", 100.0 * (a - b) / b)
    } else {
        "—".into()
    }
}

fn quantity_title(q: &str) -> &'static str {
    match q {
        "mean_resistance_n" => "mean resistance (N)",
        "mean_resistance_engaged_n" => "engaged mean resistance (N)",
        "max_resistance_n" => "max resistance (N)",
        "mean_vertical_n" => "mean vertical (N)",
        "max_vertical_n" => "max vertical (N)",
        "load_period_s" => "load period (s)",
        "lindqvist_resistance_n" => "Lindqvist (N)",
        "riska_resistance_n" => "Riska (N)",
        "wall_s" => "wall (s)",
        _ => "",
    }
}

/// The results `sweep.md` shows after the comparisons with the formulas and references.
const MD_QUANTITIES: [&str; 5] = [
    "mean_resistance_engaged_n",
    "max_resistance_n",
    "mean_vertical_n",
    "max_vertical_n",
    "load_period_s",
];

/// The text of `sweep.md`.
pub fn md_text(
    sweep: &Sweep,
    results: &[CaseResult],
    fits: &[FitResult],
    missing: &[String],
    stale: &[String],
) -> String {
    let mut s = format!("# {}\n\n", sweep.title);
    s.push_str(&format!(
        "Sweep `{}` on the base scenario `{}`: {} cases, {} finished.\n",
        sweep.file.display(),
        sweep.base.display(),
        sweep.cases.len(),
        results.len()
    ));
    if !sweep.unset.is_empty() {
        s.push_str(&format!(
            "Removed from the base: {}.\n",
            sweep
                .unset
                .iter()
                .map(|k| format!("`{k}`"))
                .collect::<Vec<_>>()
                .join(", ")
        ));
    }
    if !sweep.set.is_empty() {
        s.push_str(&format!(
            "Every case: {}.\n",
            sweep
                .set
                .iter()
                .map(|(k, v)| format!("`{k} = {}`", cell(v)))
                .collect::<Vec<_>>()
                .join(", ")
        ));
    }
    s.push_str(
        "\nResistance: the longitudinal ice load on the structure (−Fx); means over the icebreaking window (first contact to the end of the run), and the engaged mean once the whole waterline breadth is in the ice (first contact + the structure's waterline entrance length / speed; — for a run too short, or recorded before it was); Lindqvist without the submersion term; Riska (Finnish-Swedish Ice Class Rules) with `ship.bow_length_m` and `ship.parallel_length_m`. Relative differences are (icepd − other)/other.\n\n",
    );
    let mut head: Vec<String> = sweep.varied.iter().map(|k| format!("`{k}`")).collect();
    head.push("mean resistance (N)".into());
    head.push("Lindqvist (N)".into());
    head.push("vs Lindqvist".into());
    head.push("Riska (N)".into());
    head.push("vs Riska".into());
    for q in &sweep.reference_quantities {
        let title = quantity_title(q);
        head.push(format!("{}: {title}", sweep.reference_label));
        let short = title.split(" (").next().unwrap_or(title);
        head.push(format!("vs {}: {short}", sweep.reference_label));
    }
    for q in MD_QUANTITIES {
        head.push(quantity_title(q).into());
    }
    head.extend(["dx (m)", "particles", "wall (s)", "case"].map(String::from));
    s.push_str(&format!("| {} |\n", head.join(" | ")));
    s.push_str(&format!("|{}\n", "---|".repeat(head.len())));
    for r in results {
        let Some(c) = case_of(sweep, r) else { continue };
        let mut row: Vec<String> = c
            .values
            .iter()
            .map(|v| v.as_ref().map(cell).unwrap_or_default())
            .collect();
        let mean = r.get("mean_resistance_n");
        let lq = r.get("lindqvist_resistance_n");
        row.push(md_num(mean));
        row.push(md_num(lq));
        row.push(rel(mean, lq));
        let rk = r.get("riska_resistance_n");
        row.push(md_num(rk));
        row.push(rel(mean, rk));
        for q in &sweep.reference_quantities {
            let refv = c
                .reference
                .iter()
                .find(|(k, _)| k == q)
                .map(|(_, v)| *v)
                .unwrap_or(f64::NAN);
            row.push(md_num(refv));
            row.push(rel(r.get(q), refv));
        }
        for q in MD_QUANTITIES {
            row.push(md_num(r.get(q)));
        }
        row.push(md_num(r.dx_m));
        row.push(md_num(r.particles));
        row.push(format!("{:.1}", r.get("wall_s")));
        row.push(c.name.clone());
        s.push_str(&format!("| {} |\n", row.join(" | ")));
    }
    if !fits.is_empty() {
        s.push_str("\n## Linear fits\n\n");
        s.push_str("| fit | slope | intercept | R² | points | reference | reference slope | reference intercept |\n|---|---|---|---|---|---|---|---|\n");
        for f in fits {
            let x = if f.spec.x_power == 1.0 {
                f.spec.x.clone()
            } else {
                format!("{}^{}", f.spec.x, num(f.spec.x_power))
            };
            let (a, b, r2, n) = match f.fit {
                Some(l) => (
                    sig6(l.slope),
                    sig6(l.intercept),
                    format!("{:.4}", l.r2),
                    l.n.to_string(),
                ),
                None => (
                    "—".into(),
                    "—".into(),
                    "—".into(),
                    "fewer than 2 distinct x".into(),
                ),
            };
            let (rl, ra, rb) = match f.spec.reference {
                Some((ra, rb)) => (f.spec.reference_label.clone(), sig6(ra), sig6(rb)),
                None => (String::new(), String::new(), String::new()),
            };
            s.push_str(&format!(
                "| `{} = slope · {} + intercept` | {a} | {b} | {r2} | {n} | {rl} | {ra} | {rb} |\n",
                f.spec.y, x
            ));
        }
    }
    if !stale.is_empty() {
        s.push_str(&format!(
            "\nComputed by code of another physics revision than this build's ({}), taken as they are (`--accept-stale`): {}.\n",
            crate::PHYSICS_REVISION,
            stale.join(", ")
        ));
    }
    if !missing.is_empty() {
        s.push_str(&format!(
            "\nNot finished (no results yet): {}. Rerun the same command to finish them.\n",
            missing.join(", ")
        ));
    }
    if !results.is_empty() {
        s.push_str("\n## Plots\n\n");
        if sweep.plot_x.is_some() {
            s.push_str("![mean load](plots/mean_load.png)\n\n");
        }
        s.push_str("![load histories](plots/load_histories.png)\n");
    }
    s
}

/// The text of `fit.csv`.
pub fn fit_csv_text(fits: &[FitResult]) -> String {
    let mut s =
        String::from("y,x,x_power,n,slope,intercept,r2,reference_slope,reference_intercept\n");
    for f in fits {
        let (n, a, b, r2) = match f.fit {
            Some(l) => (l.n.to_string(), num(l.slope), num(l.intercept), num(l.r2)),
            None => ("0".into(), String::new(), String::new(), String::new()),
        };
        let (ra, rb) = match f.spec.reference {
            Some((ra, rb)) => (num(ra), num(rb)),
            None => (String::new(), String::new()),
        };
        s.push_str(&format!(
            "{},{},{},{n},{a},{b},{r2},{ra},{rb}\n",
            csv_field(&f.spec.y),
            csv_field(&f.spec.x),
            num(f.spec.x_power)
        ));
    }
    s
}

fn write_tables(
    sweep: &Sweep,
    out: &Path,
    results: &[CaseResult],
    fits: &[FitResult],
    missing: &[String],
    stale: &[String],
) -> Result<(), SweepError> {
    let w = |name: &str, text: String| {
        output::write_atomic(out.join(name), text.as_bytes())
            .map_err(io_err(format!("writing {}", out.join(name).display())))
    };
    w("sweep.csv", csv_text(sweep, results))?;
    w("sweep.md", md_text(sweep, results, fits, missing, stale))?;
    if !fits.is_empty() {
        w("fit.csv", fit_csv_text(fits))?;
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Plots

/// Scale and unit for a plot axis of `key`: strengths and moduli in MPa or GPa.
fn axis_of(key: &str, xs: &[f64]) -> (f64, String) {
    if key.ends_with("_pa") {
        let big = xs.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        if big >= 1e8 {
            return (1e-9, format!("{} (GPa)", key.trim_end_matches("_pa")));
        }
        return (1e-6, format!("{} (MPa)", key.trim_end_matches("_pa")));
    }
    (1.0, key.to_string())
}

fn write_plots(
    sweep: &Sweep,
    out: &Path,
    results: &[CaseResult],
    fits: &[FitResult],
) -> Result<(), SweepError> {
    if results.is_empty() {
        return Ok(());
    }
    let plots = out.join("plots");
    std::fs::create_dir_all(&plots).map_err(io_err(format!("creating {}", plots.display())))?;
    if let Some(key) = &sweep.plot_x {
        mean_load_plot(sweep, key, results, fits, &plots.join("mean_load.png"))?;
    }
    // Load histories overlaid (the paper's Figs. 13 and 15).
    let mut series = Vec::new();
    for r in results {
        let Some(c) = case_of(sweep, r) else { continue };
        let path = Sweep::case_dir(out, c).join("ice_load.csv");
        if let Some((t, f)) = read_history(&path) {
            let mn = f.iter().map(|v| v / 1e6).collect();
            series.push(Series::new(c.label.clone(), t, mn));
        }
    }
    if !series.is_empty() {
        let plot = LinePlot {
            title: format!("{}: ice load histories", sweep.title),
            x_label: "time (s)".into(),
            y_label: "resistance −Fx (MN)".into(),
            series,
            legend: LegendPosition::UpperLeft,
            ..Default::default()
        };
        output::line_plot_png(plots.join("load_histories.png"), &plot)?;
    }
    Ok(())
}

/// Mean load against the varied parameter: icepd, Lindqvist's curve (where it applies), the
/// reference values and the fits.
fn mean_load_plot(
    sweep: &Sweep,
    key: &str,
    results: &[CaseResult],
    fits: &[FitResult],
    path: &Path,
) -> Result<(), SweepError> {
    let pts: Vec<(&Case, f64, &CaseResult)> = results
        .iter()
        .filter_map(|r| {
            let c = case_of(sweep, r)?;
            Some((c, x_of(sweep, c, key)?, r))
        })
        .collect();
    if pts.is_empty() {
        return Ok(());
    }
    let xs: Vec<f64> = pts.iter().map(|p| p.1).collect();
    let (scale, x_label) = axis_of(key, &xs);
    let sx = |x: f64| x * scale;
    let (lo, hi) = xs
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
            (a.min(*x), b.max(*x))
        });
    let fine: Vec<f64> = (0..=60).map(|i| lo + (hi - lo) * i as f64 / 60.0).collect();
    let mut series = vec![Series::new(
        "icepd mean resistance",
        xs.iter().map(|x| sx(*x)).collect(),
        pts.iter()
            .map(|p| p.2.get("mean_resistance_n") / 1e6)
            .collect(),
    )
    .with_style(SeriesStyle::LineAndMarkers)];
    let formulas: [(bool, &str, &str, EmpiricalFormula); 2] = [
        (
            sweep.lindqvist,
            "Lindqvist (no submersion)",
            "lindqvist_resistance_n",
            sim::lindqvist_resistance,
        ),
        (
            sweep.riska,
            "Riska",
            "riska_resistance_n",
            sim::riska_resistance,
        ),
    ];
    for (drawn, label, quantity, formula) in formulas {
        if !drawn {
            continue;
        }
        // A smooth curve when only this key varies: the formula at in-between values of it.
        let curve: Option<Vec<f64>> = if sweep.varied.len() == 1 && hi > lo {
            let c0 = pts[0].0;
            fine.iter()
                .map(|x| {
                    let mut t = c0.table.clone();
                    set_path(&mut t, key, Value::Float(*x)).ok()?;
                    let s: Scenario = Value::Table(t).try_into().ok()?;
                    s.validate().ok()?;
                    Some(formula(&s) / 1e6)
                })
                .collect()
        } else {
            None
        };
        series.push(match curve {
            Some(ys) => Series::new(label, fine.iter().map(|x| sx(*x)).collect(), ys),
            None => Series::new(
                label,
                xs.iter().map(|x| sx(*x)).collect(),
                pts.iter().map(|p| p.2.get(quantity) / 1e6).collect(),
            )
            .with_style(SeriesStyle::LineAndMarkers),
        });
    }
    // Reference values as markers: the mean load, and Lindqvist's where it is drawn.
    for (q, what) in [
        ("mean_resistance_n", "mean resistance"),
        ("lindqvist_resistance_n", "Lindqvist"),
    ] {
        if !sweep.reference_quantities.iter().any(|r| r == q)
            || (q == "lindqvist_resistance_n" && !sweep.lindqvist)
        {
            continue;
        }
        let (rx, ry): (Vec<f64>, Vec<f64>) = pts
            .iter()
            .filter_map(|p| {
                let v = p.0.reference.iter().find(|(k, _)| k == q)?.1;
                Some((sx(p.1), v / 1e6))
            })
            .unzip();
        series.push(
            Series::new(format!("{}: {what}", sweep.reference_label), rx, ry)
                .with_style(SeriesStyle::Markers),
        );
    }
    for f in fits
        .iter()
        .filter(|f| f.spec.x == key && f.spec.y == "mean_resistance_n")
    {
        let line = |a: f64, b: f64| -> Vec<f64> {
            fine.iter()
                .map(|x| (a * x.powf(f.spec.x_power) + b) / 1e6)
                .collect()
        };
        if let Some(l) = f.fit {
            series.push(Series::new(
                if f.spec.x_power == 1.0 {
                    format!("linear fit (R² = {:.3})", l.r2)
                } else {
                    format!("linear fit in x^{} (R² = {:.3})", num(f.spec.x_power), l.r2)
                },
                fine.iter().map(|x| sx(*x)).collect(),
                line(l.slope, l.intercept),
            ));
        }
        if let Some((a, b)) = f.spec.reference {
            series.push(Series::new(
                f.spec.reference_label.clone(),
                fine.iter().map(|x| sx(*x)).collect(),
                line(a, b),
            ));
        }
    }
    let plot = LinePlot {
        title: format!("{}: mean ice load", sweep.title),
        x_label,
        y_label: "mean resistance (MN)".into(),
        series,
        legend: LegendPosition::UpperLeft,
        ..Default::default()
    };
    output::line_plot_png(path, &plot)?;
    Ok(())
}

/// (t_s, resistance_n) of a case's `ice_load.csv`; `None` if unreadable.
fn read_history(path: &Path) -> Option<(Vec<f64>, Vec<f64>)> {
    let text = std::fs::read_to_string(path).ok()?;
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next()?.split(',').collect();
    let it = head.iter().position(|h| *h == "t_s")?;
    let ir = head.iter().position(|h| *h == "resistance_n")?;
    let (mut t, mut f) = (Vec::new(), Vec::new());
    for l in lines {
        let cols: Vec<&str> = l.split(',').collect();
        if let (Some(a), Some(b)) = (cols.get(it), cols.get(ir)) {
            if let (Ok(a), Ok(b)) = (a.parse::<f64>(), b.parse::<f64>()) {
                t.push(a);
                f.push(b);
            }
        }
    }
    Some((t, f))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn command_line_settings() {
        assert_eq!(
            parse_setting("ice.layers=2").unwrap(),
            ("ice.layers".to_string(), Value::Integer(2))
        );
        assert_eq!(
            parse_setting(" run.vtk = false ").unwrap().1,
            Value::Boolean(false)
        );
        assert_eq!(
            parse_setting("contact.structure_model=surface").unwrap().1,
            Value::String("surface".into())
        );
        assert!(parse_setting("ice.layers").is_err());
        assert!(parse_setting("=2").is_err());
        assert!(parse_setting("ice..layers=2").is_err());
    }

    #[test]
    fn set_get_remove_paths() {
        let mut t: Table = "[ice]\nthickness_m = 0.5\n".parse().unwrap();
        set_path(&mut t, "ice.thickness_m", Value::Float(0.75)).unwrap();
        set_path(&mut t, "run.duration_s", Value::Integer(3)).unwrap();
        assert_eq!(get_path(&t, "ice.thickness_m"), Some(&Value::Float(0.75)));
        assert_eq!(get_path(&t, "run.duration_s"), Some(&Value::Integer(3)));
        let e = set_path(&mut t, "ice.thickness_m.x", Value::Integer(1)).unwrap_err();
        assert!(
            e.contains("ice.thickness_m") && e.contains("not a table"),
            "{e}"
        );
        assert!(set_path(&mut t, "ice..x", Value::Integer(1)).is_err());
        assert_eq!(
            remove_path(&mut t, "ice.thickness_m"),
            Some(Value::Float(0.75))
        );
        assert_eq!(get_path(&t, "ice.thickness_m"), None);
        assert_eq!(remove_path(&mut t, "nope.x"), None);
    }

    #[test]
    fn linear_fit_of_exact_and_noisy_lines() {
        // Exact line: slope, intercept and R² = 1 to rounding, with x at the scale of E (Pa).
        let x = [1.8e9, 2.0e9, 2.2e9, 2.4e9];
        let y: Vec<f64> = x.iter().map(|x| 0.000131554 * x + 101891.0).collect();
        let f = linear_fit(&x, &y).unwrap();
        assert!((f.slope / 0.000131554 - 1.0).abs() < 1e-9, "{f:?}");
        assert!((f.intercept / 101891.0 - 1.0).abs() < 1e-6, "{f:?}");
        assert!((f.r2 - 1.0).abs() < 1e-12);
        // y = (0, 1, 1, 3) at x = (0, 1, 2, 3): slope 0.9, intercept −0.1,
        // SS_res = 0.7, SS_tot = 4.75, R² = 1 − 0.7/4.75 = 0.852631…
        let f = linear_fit(&[0.0, 1.0, 2.0, 3.0], &[0.0, 1.0, 1.0, 3.0]).unwrap();
        assert!((f.slope - 0.9).abs() < 1e-12, "{f:?}");
        assert!((f.intercept + 0.1).abs() < 1e-12, "{f:?}");
        assert!((f.r2 - (1.0 - 0.7 / 4.75)).abs() < 1e-12, "{f:?}");
        assert_eq!(f.n, 4);
        // Constant y: slope 0, R² undefined.
        let f = linear_fit(&[1.0, 2.0, 3.0], &[5.0, 5.0, 5.0]).unwrap();
        assert_eq!(f.slope, 0.0);
        assert!(f.r2.is_nan());
        // Too few or degenerate x.
        assert!(linear_fit(&[1.0], &[2.0]).is_none());
        assert!(linear_fit(&[2.0, 2.0], &[1.0, 3.0]).is_none());
        // Non-finite points are left out.
        let f = linear_fit(&[0.0, 1.0, 2.0], &[1.0, f64::NAN, 5.0]).unwrap();
        assert_eq!((f.slope, f.intercept, f.n), (2.0, 1.0, 2));
    }

    #[test]
    fn md_numbers_and_relative_differences() {
        assert_eq!(md_num(315828.46), "315828");
        assert_eq!(md_num(8.25), "8.250");
        assert_eq!(md_num(675.0), "675");
        assert_eq!(sig6(-0.000029611), "-2.96110e-5");
        assert_eq!(md_num(f64::NAN), "—");
        assert_eq!(rel(315828.46, 386801.37), "-18.3 %");
        assert_eq!(rel(1.0, 0.0), "—");
    }
}
