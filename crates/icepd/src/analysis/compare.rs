//! Runs side by side (`icepd compare`; not in the paper): the figures of their `summary.json`,
//! and their loads over one common window of their `ice_load.csv`. Each run's own means are
//! over its own icebreaking window, so a run that was interrupted, or one of another length,
//! compares fairly only over the stretch of time all of them share.

use super::{load_magnitude, sample_interval, window_mean, window_std};
use crate::output::csv::read_columns_checked;
use crate::sweep::tables::md_num;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// What went wrong reading a run folder or choosing the window; the message names the file or
/// the flag.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum CompareError {
    #[error("{0}")]
    Read(String),
    #[error("{0}")]
    Window(String),
}

/// A run folder written by `icepd run` (or a sweep case), as [`compare`] reads it.
#[derive(Clone, Debug)]
pub struct RunRecord {
    pub dir: PathBuf,
    /// `summary.json`; None for a run that has not finished (interrupted, or still running).
    pub summary: Option<serde_json::Value>,
    /// `ice_load.csv`: the row times (s) and the load components Fx, Fy, Fz (N).
    pub t: Vec<f64>,
    pub f: [Vec<f64>; 3],
}

impl RunRecord {
    /// Reads `dir/ice_load.csv` (required) and `dir/summary.json` (if there).
    pub fn read(dir: &Path) -> Result<Self, CompareError> {
        let load = dir.join("ice_load.csv");
        if !load.is_file() {
            return Err(CompareError::Read(format!(
                "{}: no such file; a run folder of `icepd run` (or a sweep's case folder) holds it",
                load.display()
            )));
        }
        let [t, fx, fy, fz] = read_columns_checked(&load, ["t_s", "fx_n", "fy_n", "fz_n"])
            .map_err(CompareError::Read)?;
        let path = dir.join("summary.json");
        let summary = if path.is_file() {
            let text = std::fs::read_to_string(&path)
                .map_err(|e| CompareError::Read(format!("reading {}: {e}", path.display())))?;
            Some(serde_json::from_str(&text).map_err(|e| {
                CompareError::Read(format!("{}: not a run summary: {e}", path.display()))
            })?)
        } else {
            None
        };
        Ok(RunRecord {
            dir: dir.to_path_buf(),
            summary,
            t,
            f: [fx, fy, fz],
        })
    }

    /// Time of the first row with a load (s): first contact. None for a run that never
    /// touched the ice.
    pub fn first_contact_s(&self) -> Option<f64> {
        (0..self.t.len())
            .find(|&i| self.f.iter().any(|c| c[i] != 0.0))
            .map(|i| self.t[i])
    }

    /// Time of the last row (s).
    pub fn end_s(&self) -> Option<f64> {
        self.t.last().copied()
    }
}

/// The loads of one run over a window, from its `ice_load.csv` rows (each the load averaged
/// over `run.load_every` steps), as `summary.json` computes its own.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct WindowFigures {
    /// Rows in the window.
    pub samples: usize,
    /// Mean, standard deviation and largest row of the resistance −Fx (N).
    pub mean_resistance_n: f64,
    pub resistance_std_n: f64,
    pub max_resistance_n: f64,
    pub mean_lateral_n: f64,
    pub mean_vertical_n: f64,
    /// Mean |F| of the load vector (N).
    pub mean_load_magnitude_n: f64,
}

/// [`WindowFigures`] of `run` over [t0, t1].
pub fn window_figures(run: &RunRecord, t0: f64, t1: f64) -> WindowFigures {
    let t = &run.t;
    let r: Vec<f64> = run.f[0].iter().map(|x| -x).collect();
    let inside = |i: &usize| t[*i] >= t0 && t[*i] <= t1;
    WindowFigures {
        samples: (0..t.len()).filter(inside).count(),
        mean_resistance_n: window_mean(t, &r, t0, t1),
        resistance_std_n: window_std(t, &r, t0, t1),
        max_resistance_n: (0..t.len())
            .filter(inside)
            .map(|i| r[i])
            .fold(f64::NAN, f64::max),
        mean_lateral_n: window_mean(t, &run.f[1], t0, t1),
        mean_vertical_n: window_mean(t, &run.f[2], t0, t1),
        mean_load_magnitude_n: load_magnitude(t, [&run.f[0], &run.f[1], &run.f[2]], [t0, t1], None)
            .mean_n,
    }
}

/// The window all `runs` share: from the latest first contact to the earliest last row, each
/// end replaced by `from_s` / `to_s` when given. An error names the run or the flag when the
/// window is empty or holds fewer than two rows of a run.
pub fn common_window(
    runs: &[RunRecord],
    from_s: Option<f64>,
    to_s: Option<f64>,
) -> Result<[f64; 2], CompareError> {
    let mut t0 = f64::NEG_INFINITY;
    let mut t1 = f64::INFINITY;
    for r in runs {
        let end = r.end_s().ok_or_else(|| {
            CompareError::Read(format!("{}: no rows", r.dir.join("ice_load.csv").display()))
        })?;
        t1 = t1.min(end);
        if from_s.is_none() {
            let c = r.first_contact_s().ok_or_else(|| {
                CompareError::Window(format!(
                    "{}: the structure never touched the ice (every load is 0); give --from-s",
                    r.dir.display()
                ))
            })?;
            t0 = t0.max(c);
        }
    }
    let t0 = from_s.unwrap_or(t0);
    let t1 = to_s.unwrap_or(t1);
    if t1 <= t0 {
        return Err(CompareError::Window(format!(
            "the window [{t0}, {t1}] s is empty: --from-s must be below --to-s and below the end of the shortest run ({:.4} s)",
            runs.iter()
                .filter_map(RunRecord::end_s)
                .fold(f64::INFINITY, f64::min)
        )));
    }
    for r in runs {
        let n = r.t.iter().filter(|t| **t >= t0 && **t <= t1).count();
        if n < 2 {
            return Err(CompareError::Window(format!(
                "{}: {n} row(s) of ice_load.csv in the window [{t0}, {t1}] s; at least 2 are needed (rows every {:.4} s)",
                r.dir.display(),
                sample_interval(&r.t)
            )));
        }
    }
    Ok([t0, t1])
}

/// How a figure of `summary.json` is shown.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Unit {
    /// Newtons, shown in kN.
    Kilonewton,
    /// Newton-metres, shown in kN·m.
    KilonewtonMetre,
    Second,
    Count,
    /// A share (%) of the structure's work, `energy.structure_work_j`.
    ShareOfWork,
}

/// The figures of `summary.json` that [`compare`] sets side by side: its key path (`/` between
/// levels), a label and how to show it. A figure no run has is left out.
pub const SUMMARY_FIGURES: &[(&str, &str, Unit)] = &[
    ("mean_resistance_n", "mean resistance", Unit::Kilonewton),
    (
        "mean_resistance_engaged_n",
        "mean resistance, engaged",
        Unit::Kilonewton,
    ),
    ("max_resistance_n", "max resistance", Unit::Kilonewton),
    ("resistance_std_n", "resistance std", Unit::Kilonewton),
    ("mean_vertical_n", "mean vertical", Unit::Kilonewton),
    ("max_vertical_n", "max vertical", Unit::Kilonewton),
    (
        "mean_load_magnitude_engaged_n",
        "mean |F|, engaged",
        Unit::Kilonewton,
    ),
    ("max_load_magnitude_n", "max |F|", Unit::Kilonewton),
    (
        "mean_moment_nm/0",
        "mean roll moment",
        Unit::KilonewtonMetre,
    ),
    (
        "mean_moment_nm/1",
        "mean pitch moment",
        Unit::KilonewtonMetre,
    ),
    ("mean_moment_nm/2", "mean yaw moment", Unit::KilonewtonMetre),
    (
        "mean_moment_engaged_nm/1",
        "mean pitch moment, engaged",
        Unit::KilonewtonMetre,
    ),
    ("load_period_s", "load period", Unit::Second),
    ("lindqvist_resistance_n", "Lindqvist", Unit::Kilonewton),
    ("broken_bonds", "broken bonds", Unit::Count),
    ("fragments", "fragments", Unit::Count),
    ("particles", "particles", Unit::Count),
    ("steps", "steps", Unit::Count),
    ("dt_s", "time step", Unit::Second),
    ("wall_s", "wall time", Unit::Second),
    ("energy/fracture_j", "work: fracture", Unit::ShareOfWork),
    (
        "energy/water_potential_j",
        "work: gravity and buoyancy",
        Unit::ShareOfWork,
    ),
    ("energy/kinetic_j", "work: kinetic", Unit::ShareOfWork),
    ("energy/water_drag_j", "work: water drag", Unit::ShareOfWork),
    (
        "energy/hull_friction_j",
        "work: hull friction",
        Unit::ShareOfWork,
    ),
    (
        "energy/ice_friction_j",
        "work: ice-ice friction",
        Unit::ShareOfWork,
    ),
    (
        "energy/hull_crushing_j",
        "work: crushing",
        Unit::ShareOfWork,
    ),
    (
        "energy/hull_rebound_j",
        "work: rebound limit",
        Unit::ShareOfWork,
    ),
    ("energy/remainder_j", "work: rest", Unit::ShareOfWork),
];

/// One row of the comparison: a figure for each run (None where a run lacks it) in its unit,
/// and each run's difference relative to the first, (x − x₀)/x₀ (None without both, or with
/// x₀ = 0).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Row {
    pub key: String,
    pub label: String,
    #[serde(skip)]
    pub unit: Unit,
    /// The values as `summary.json` has them (N, s, counts) or, for shares, as fractions of
    /// the structure's work.
    pub values: Vec<Option<f64>>,
    pub relative: Vec<Option<f64>>,
}

fn relative(values: &[Option<f64>]) -> Vec<Option<f64>> {
    let first = values.first().copied().flatten();
    values
        .iter()
        .map(|v| match (first, *v) {
            (Some(a), Some(b)) if a != 0.0 && a.is_finite() && b.is_finite() => Some((b - a) / a),
            _ => None,
        })
        .collect()
}

fn lookup(v: &serde_json::Value, path: &str) -> Option<f64> {
    // A level that is an array is indexed by number (`mean_moment_nm/1`).
    path.split('/')
        .try_fold(v, |v, k| match (v.as_array(), k.parse::<usize>()) {
            (Some(a), Ok(i)) => a.get(i),
            _ => v.get(k),
        })
        .and_then(serde_json::Value::as_f64)
}

/// The comparison of `runs`: their loads over `window` (from `ice_load.csv`), then the figures
/// of their summaries.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Comparison {
    pub window_s: [f64; 2],
    pub runs: Vec<String>,
    /// Whether each run has its `summary.json` (it finished).
    pub finished: Vec<bool>,
    pub window: Vec<WindowFigures>,
    pub window_rows: Vec<Row>,
    pub summary_rows: Vec<Row>,
}

/// Compares `runs` over `window` ([`common_window`]).
pub fn compare(runs: &[RunRecord], window: [f64; 2]) -> Comparison {
    let figures: Vec<WindowFigures> = runs
        .iter()
        .map(|r| window_figures(r, window[0], window[1]))
        .collect();
    type Get = fn(&WindowFigures) -> f64;
    let window_quantities: [(&str, &str, Get); 6] = [
        ("mean_resistance_n", "mean resistance", |w| {
            w.mean_resistance_n
        }),
        ("resistance_std_n", "resistance std", |w| w.resistance_std_n),
        ("max_resistance_n", "max resistance (row)", |w| {
            w.max_resistance_n
        }),
        ("mean_lateral_n", "mean lateral", |w| w.mean_lateral_n),
        ("mean_vertical_n", "mean vertical", |w| w.mean_vertical_n),
        ("mean_load_magnitude_n", "mean |F|", |w| {
            w.mean_load_magnitude_n
        }),
    ];
    let window_rows = window_quantities
        .iter()
        .map(|(key, label, get)| {
            let values: Vec<Option<f64>> = figures.iter().map(|w| Some(get(w))).collect();
            Row {
                key: key.to_string(),
                label: label.to_string(),
                unit: Unit::Kilonewton,
                relative: relative(&values),
                values,
            }
        })
        .collect();
    let summary_rows = SUMMARY_FIGURES
        .iter()
        .filter_map(|&(key, label, unit)| {
            let values: Vec<Option<f64>> = runs
                .iter()
                .map(|r| {
                    let s = r.summary.as_ref()?;
                    let v = lookup(s, key)?;
                    match unit {
                        Unit::ShareOfWork => {
                            let w = lookup(s, "energy/structure_work_j")?;
                            (w != 0.0).then(|| v / w)
                        }
                        _ => Some(v),
                    }
                })
                .collect();
            values.iter().any(Option::is_some).then(|| Row {
                key: key.to_string(),
                label: label.to_string(),
                unit,
                relative: relative(&values),
                values,
            })
        })
        .collect();
    Comparison {
        window_s: window,
        runs: runs.iter().map(|r| r.dir.display().to_string()).collect(),
        finished: runs.iter().map(|r| r.summary.is_some()).collect(),
        window: figures,
        window_rows,
        summary_rows,
    }
}

/// A value in its unit for the table, as the sweep tables write numbers (whole units above
/// 1000, else four significant digits): kN, seconds (small ones in scientific notation),
/// counts with thousands separators, shares in per cent.
pub fn format_value(v: Option<f64>, unit: Unit) -> String {
    let Some(v) = v.filter(|v| v.is_finite()) else {
        return "—".into();
    };
    match unit {
        Unit::Kilonewton | Unit::KilonewtonMetre => md_num(v / 1000.0),
        Unit::Second if v != 0.0 && v.abs() < 1e-3 => format!("{v:.4e}"),
        Unit::Second => md_num(v),
        Unit::Count => thousands(v),
        Unit::ShareOfWork => format!("{:.1}%", 100.0 * v),
    }
}

/// A count with thousands separators: 1,234,567.
fn thousands(v: f64) -> String {
    let digits = format!("{:.0}", v.abs());
    let mut out = String::new();
    for (k, c) in digits.chars().enumerate() {
        if k > 0 && (digits.len() - k) % 3 == 0 {
            out.push(',');
        }
        out.push(c);
    }
    if v < 0.0 {
        format!("-{out}")
    } else {
        out
    }
}

fn unit_name(unit: Unit) -> &'static str {
    match unit {
        Unit::Kilonewton => " (kN)",
        Unit::KilonewtonMetre => " (kN·m)",
        Unit::Second => " (s)",
        Unit::Count | Unit::ShareOfWork => "",
    }
}

/// The comparison as a Markdown table: a column per run, each after the first with its
/// difference to the first in brackets.
pub fn markdown(c: &Comparison) -> String {
    let mut out = String::new();
    for (k, (r, done)) in c.runs.iter().zip(&c.finished).enumerate() {
        out.push_str(&format!(
            "{}: {r}{}\n",
            run_letter(k),
            if *done {
                ""
            } else {
                " (no summary.json: not finished)"
            }
        ));
    }
    out.push('\n');
    let head: Vec<String> = (0..c.runs.len()).map(run_letter).collect();
    out.push_str(&format!("| quantity | {} |\n", head.join(" | ")));
    out.push_str(&format!("|---|{}\n", "---|".repeat(c.runs.len())));
    let mut push = |row: &Row, prefix: &str| {
        let cells: Vec<String> = row
            .values
            .iter()
            .zip(&row.relative)
            .enumerate()
            .map(|(k, (v, rel))| {
                let s = format_value(*v, row.unit);
                match rel {
                    Some(rel) if k > 0 => format!("{s} ({:+.1}%)", 100.0 * rel),
                    _ => s,
                }
            })
            .collect();
        out.push_str(&format!(
            "| {prefix}{}{} | {} |\n",
            row.label.replace('|', "\\|"),
            unit_name(row.unit),
            cells.join(" | ")
        ));
    };
    let [t0, t1] = c.window_s;
    for row in &c.window_rows {
        push(row, &format!("[{t0:.2}, {t1:.2}] s: "));
    }
    for row in &c.summary_rows {
        push(row, "");
    }
    out
}

/// A, B, …, Z, then 27, 28, …
fn run_letter(k: usize) -> String {
    if k < 26 {
        ((b'A' + k as u8) as char).to_string()
    } else {
        (k + 1).to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn record(t: &[f64], fx: &[f64], summary: Option<serde_json::Value>) -> RunRecord {
        RunRecord {
            dir: PathBuf::from("run"),
            summary,
            t: t.to_vec(),
            f: [fx.to_vec(), vec![0.0; t.len()], vec![0.0; t.len()]],
        }
    }

    #[test]
    fn the_common_window_runs_from_the_latest_contact_to_the_earliest_end() {
        let a = record(
            &[0.0, 1.0, 2.0, 3.0, 4.0],
            &[0.0, -1.0, -2.0, -3.0, -4.0],
            None,
        );
        let b = record(&[0.0, 1.0, 2.0, 3.0], &[0.0, 0.0, -5.0, -5.0], None);
        assert_eq!(
            common_window(&[a.clone(), b.clone()], None, None),
            Ok([2.0, 3.0])
        );
        assert_eq!(
            common_window(&[a.clone(), b.clone()], Some(0.5), None),
            Ok([0.5, 3.0])
        );
        // Too short, or reversed: the message names the flags.
        let e = common_window(&[a.clone(), b], Some(3.0), Some(2.0)).unwrap_err();
        assert!(
            e.to_string().contains("--from-s must be below --to-s"),
            "{e}"
        );
        let e = common_window(&[a], Some(3.5), None).unwrap_err();
        assert!(e.to_string().contains("1 row(s)"), "{e}");
    }

    #[test]
    fn window_figures_and_relative_differences_follow_the_rows() {
        // A ramp of resistance 1..4 kN over [1, 4] s: mean 2.5 kN, sample std √(5/3) kN.
        let a = record(
            &[0.0, 1.0, 2.0, 3.0, 4.0],
            &[0.0, -1e3, -2e3, -3e3, -4e3],
            None,
        );
        let w = window_figures(&a, 1.0, 4.0);
        assert_eq!(w.samples, 4);
        assert_eq!(w.mean_resistance_n, 2500.0);
        assert!((w.resistance_std_n - (5.0f64 / 3.0).sqrt() * 1e3).abs() < 1e-9);
        assert_eq!(w.max_resistance_n, 4000.0);
        assert_eq!(w.mean_load_magnitude_n, 2500.0);
        // A second run at 1.1× the load, with a summary the first lacks.
        let s = serde_json::json!({"mean_resistance_n": 2750.0,
            "mean_moment_nm": [10.0, -4500.0, null],
            "energy": {"structure_work_j": 200.0, "fracture_j": 50.0}});
        let b = record(
            &[0.0, 1.0, 2.0, 3.0, 4.0],
            &[0.0, -1.1e3, -2.2e3, -3.3e3, -4.4e3],
            Some(s),
        );
        let c = compare(&[a, b], [1.0, 4.0]);
        let mean = &c.window_rows[0];
        assert_eq!(mean.values, vec![Some(2500.0), Some(2750.0)]);
        assert!((mean.relative[1].unwrap() - 0.1).abs() < 1e-12);
        let frac = c
            .summary_rows
            .iter()
            .find(|r| r.key == "energy/fracture_j")
            .unwrap();
        assert_eq!(frac.values, vec![None, Some(0.25)]);
        assert_eq!(
            frac.relative,
            vec![None, None],
            "no difference without both"
        );
        assert!(
            !c.summary_rows.iter().any(|r| r.key == "fragments"),
            "a figure no run has is left out"
        );
        let md = markdown(&c);
        assert!(
            md.contains("| [1.00, 4.00] s: mean resistance (kN) | 2.500 | 2.750 (+10.0%) |"),
            "{md}"
        );
        assert!(md.contains("| work: fracture | — | 25.0% |"), "{md}");
        // An array's entries by number; an unknown one (null) is not shown.
        assert!(
            md.contains("| mean pitch moment (kN·m) | — | -4.500 |"),
            "{md}"
        );
        assert!(!md.contains("mean yaw moment"), "{md}");
        assert!(
            md.contains("A: run (no summary.json: not finished)"),
            "{md}"
        );
        assert_eq!(format_value(Some(1234567.0), Unit::Count), "1,234,567");
        assert_eq!(format_value(Some(999.0), Unit::Count), "999");
        assert_eq!(format_value(Some(4.549e-5), Unit::Second), "4.5490e-5");
        assert_eq!(format_value(Some(3.2567), Unit::Second), "3.257");
        assert_eq!(format_value(Some(f64::NAN), Unit::Kilonewton), "—");
    }
}
