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
//! plot_x_log = false                             # optional: that axis logarithmic (x > 0)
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
//! `DIR/sweep.csv` and `DIR/sweep.md` (with the cases' energy budgets, [`ENERGY_COLUMNS`], and
//! the ice load's moments, [`MOMENT_COLUMNS`], where the cases recorded them),
//! `DIR/fit.csv` (when fits are asked), `DIR/spread.csv`
//! (mean, sd, extremes and change from the first case of the headline loads; two or more cases),
//! `DIR/plots/mean_load.png`, `DIR/plots/load_histories.png` and a copy of the sweep file,
//! `DIR/sweep.toml`.

use crate::analysis;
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
pub const RESULT_COLUMNS: [&str; 17] = [
    "mean_resistance_n",
    "mean_resistance_engaged_n",
    "max_resistance_n",
    "resistance_std_n",
    "resistance_std_engaged_n",
    "mean_vertical_n",
    "max_vertical_n",
    "min_vertical_n",
    "mean_load_magnitude_n",
    "mean_load_magnitude_engaged_n",
    "max_load_magnitude_n",
    "load_period_s",
    "resistance_peak_count",
    "resistance_peak_interval_s",
    "lindqvist_resistance_n",
    "riska_resistance_n",
    "wall_s",
];

/// Where each case's structure work went (`summary.json` `energy`): the work W (J), then each
/// term as a share of W. Columns of `sweep.csv` after the resolution and stretches, and a table
/// of `sweep.md`; NaN for a case whose summary predates the term (sessions 20, 22, 23).
pub const ENERGY_COLUMNS: [&str; 11] = [
    "structure_work_j",
    "kinetic_share",
    "bonds_share",
    "fracture_share",
    "water_potential_share",
    "contact_share",
    "water_dissipation_share",
    "hull_dissipation_share",
    "fixed_edges_share",
    "ice_friction_share",
    "rest_share",
];

/// Quantities that `[reference]` values and fits may refer to: the results less the wall time.
pub const COMPARABLE: &[&str] = RESULT_COLUMNS.split_last().unwrap().1;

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

const SWEEP_KEYS: [&str; 11] = [
    "title",
    "base",
    "unset",
    "set",
    "vary",
    "case",
    "reference",
    "fit",
    "plot_x",
    "plot_x_log",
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

mod fit;
mod paths;
mod plots;
mod runner;
mod spec;
pub(crate) mod tables;

pub use fit::*;
pub use paths::*;
use plots::*;
pub use runner::*;
pub use spec::*;
pub use tables::*;
