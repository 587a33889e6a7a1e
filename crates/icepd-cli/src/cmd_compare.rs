//! `icepd compare`: runs side by side, their loads over a common window and the figures of
//! their summaries (`icepd::analysis::compare`).

use crate::{check_window_flags, input_error};
use anyhow::Result;
use icepd::analysis::compare::{self, RunRecord};
use std::path::PathBuf;

/// Runs side by side.
#[derive(clap::Args, Debug, Clone)]
pub struct CompareArgs {
    /// Run folders (of `icepd run`, or a sweep's case folders); the first is the reference of
    /// the relative differences. A run without `summary.json` (interrupted, or running) is
    /// compared by its `ice_load.csv` alone.
    #[arg(required = true, num_args = 2.., value_name = "DIR")]
    pub dirs: Vec<PathBuf>,
    /// Start of the common window (s); default: the latest first contact of the runs.
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    pub from_s: Option<f64>,
    /// End of the common window (s); default: the end of the shortest run.
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    pub to_s: Option<f64>,
    /// Print JSON instead of the Markdown table.
    #[arg(long)]
    pub json: bool,
}

pub fn run(a: &CompareArgs) -> Result<()> {
    check_window_flags(a.from_s, a.to_s)?;
    let runs = a
        .dirs
        .iter()
        .map(|d| RunRecord::read(d).map_err(|e| input_error(e.to_string())))
        .collect::<Result<Vec<_>>>()?;
    let window =
        compare::common_window(&runs, a.from_s, a.to_s).map_err(|e| input_error(e.to_string()))?;
    let c = compare::compare(&runs, window);
    if a.json {
        println!("{}", serde_json::to_string_pretty(&c)?);
    } else {
        print!("{}", compare::markdown(&c));
    }
    Ok(())
}
