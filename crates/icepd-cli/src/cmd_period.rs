//! `icepd period`: the dominant period of a load history written by `icepd run`
//! (`ice_load.csv`), with the estimator of the run summary (`analysis::dominant_period`), so
//! that histories written before a change of the estimator can be read again.

use crate::{check_window_flags, flag_out_of_range, input_error};
use anyhow::Result;
use std::path::{Path, PathBuf};

/// A column of a load history (`ice_load.csv`) over a window: the input of `icepd period` and
/// `icepd peaks`.
#[derive(clap::Args, Debug, Clone)]
pub struct HistoryArgs {
    /// The history: a CSV with a `t_s` column, as `icepd run` writes `DIR/ice_load.csv`.
    pub file: PathBuf,
    /// The column to analyse.
    #[arg(long, default_value = "resistance_n")]
    pub column: String,
    /// Start of the window (s); default: the first sample with a non-zero value of the column
    /// (first contact).
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    pub from_s: Option<f64>,
    /// End of the window (s); default: the last sample.
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    pub to_s: Option<f64>,
}

impl HistoryArgs {
    /// The samples `(t_s, value)` of the window ([`read_window`]).
    pub(crate) fn read(&self) -> Result<Vec<(f64, f64)>> {
        read_window(&self.file, &self.column, self.from_s, self.to_s)
    }
}

/// Dominant period of one column of a load history (`ice_load.csv`).
#[derive(clap::Args, Debug, Clone)]
pub struct PeriodArgs {
    #[command(flatten)]
    pub history: HistoryArgs,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

pub fn run(a: &PeriodArgs) -> Result<()> {
    let window = a.history.read()?;
    let ts: Vec<f64> = window.iter().map(|w| w.0).collect();
    let dt = icepd::analysis::sample_interval(&ts);
    let values: Vec<f64> = window.iter().map(|w| w.1).collect();
    let period = icepd::analysis::dominant_period(&values, dt);
    let (t0, t1) = (window[0].0, window[window.len() - 1].0);
    if a.json {
        println!(
            "{}",
            serde_json::json!({
                "column": a.history.column,
                "window_s": [t0, t1],
                "samples": window.len(),
                "sample_dt_s": dt,
                "period_s": if period.is_finite() { Some(period) } else { None },
            })
        );
    } else if period.is_finite() {
        println!(
            "{}: dominant period {period:.3} s over [{t0:.3}, {t1:.3}] s ({} samples every {dt:.3e} s)",
            a.history.column,
            window.len()
        );
    } else {
        println!(
            "{}: no dominant period shorter than half the window ({:.3} s) over [{t0:.3}, {t1:.3}] s ({} samples every {dt:.3e} s)",
            a.history.column,
            0.5 * window.len() as f64 * dt,
            window.len()
        );
    }
    Ok(())
}

/// The samples `(t_s, value)` of `column` in a load history with `t_s` in [from, to]; `from`
/// defaults to the first non-zero value (first contact), `to` to the last sample. At least 16.
pub(crate) fn read_window(
    file: &Path,
    column: &str,
    from_s: Option<f64>,
    to_s: Option<f64>,
) -> Result<Vec<(f64, f64)>> {
    let text = std::fs::read_to_string(file)
        .map_err(|e| input_error(format!("reading {}: {e}", file.display())))?;
    // A byte-order mark (spreadsheet exports) is not part of the first column's name.
    let mut lines = text.trim_start_matches('\u{feff}').lines();
    let header: Vec<&str> = lines
        .next()
        .ok_or_else(|| input_error(format!("{}: empty file", file.display())))?
        .split(',')
        .collect();
    let col = |name: &str, what: &str| {
        header.iter().position(|h| *h == name).ok_or_else(|| {
            input_error(format!(
                "{what}: no such column in {}; columns: {}",
                file.display(),
                header.join(", ")
            ))
        })
    };
    let it = col("t_s", "t_s (the time column a load history needs)")?;
    let iy = col(column, &format!("--column {column}"))?;
    let mut ts = Vec::new();
    let mut ys = Vec::new();
    for (k, line) in lines.enumerate() {
        let f: Vec<&str> = line.split(',').collect();
        let num = |i: usize| -> Result<f64> {
            f.get(i)
                .and_then(|v| v.parse::<f64>().ok())
                .filter(|v| v.is_finite())
                .ok_or_else(|| {
                    input_error(format!(
                        "{} line {}: no finite number in column {} ({:?})",
                        file.display(),
                        k + 2,
                        header[i],
                        f.get(i).copied().unwrap_or("")
                    ))
                })
        };
        let t = num(it)?;
        if let Some(&prev) = ts.last() {
            if t <= prev {
                return Err(input_error(format!(
                    "{} line {}: t_s = {t} is not after the previous sample's {prev}: a load history's times must increase",
                    file.display(),
                    k + 2
                )));
            }
        }
        ts.push(t);
        ys.push(num(iy)?);
    }
    let from = from_s
        .or_else(|| {
            ts.iter()
                .zip(&ys)
                .find(|(_, y)| **y != 0.0)
                .map(|(t, _)| *t)
        })
        .unwrap_or(f64::NEG_INFINITY);
    let to = to_s.unwrap_or(f64::INFINITY);
    check_window_flags(from_s, to_s)?;
    if to <= from {
        return Err(flag_out_of_range(
            "--to-s",
            to,
            format!("later than the window's start, {from} s"),
        ));
    }
    let window: Vec<(f64, f64)> = ts
        .iter()
        .zip(&ys)
        .filter(|(t, _)| **t >= from && **t <= to)
        .map(|(t, y)| (*t, *y))
        .collect();
    if window.len() < 16 {
        return Err(input_error(format!(
            "{} samples in the window [{from}, {to}] s; at least 16 are needed",
            window.len()
        )));
    }
    Ok(window)
}
