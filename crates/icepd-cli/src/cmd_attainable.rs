//! `icepd attainable`: the attainable speed in level ice (`icepd::empirical::attainable`), where
//! the net thrust meets the resistance of Lindqvist's formula, Riska's, and a speed sweep's
//! mean loads. The ship and ice default to the paper's Table 4; the propulsion has no default.

use crate::{flag_out_of_range, input_error};
use anyhow::{Context, Result};
use icepd::empirical::{
    attainable_speed, attainable_speed_tabulated, lindqvist, riska, Attainable, LindqvistInput,
    Propulsion, RiskaInput, KNOT_MS,
};
use icepd::output::plot::{line_plot_png, LegendPosition, LinePlot, Series, SeriesStyle};
use std::path::{Path, PathBuf};

fn table4() -> LindqvistInput {
    LindqvistInput::default()
}

/// Attainable speed in level ice: where the net thrust T_B (1 − v/(3 v_ow) − 2v²/(3 v_ow²))
/// (Juva and Riska 2002) meets the ice resistance of Lindqvist's and Riska's formulas and, with
/// --sweep, of a speed sweep's mean loads. Ship and ice default to the paper's Table 4.
#[derive(clap::Args, Debug, Clone)]
pub struct AttainableArgs {
    /// Bollard pull T_B (N)
    #[arg(long, value_name = "N", allow_negative_numbers = true)]
    pub bollard_pull_n: f64,
    /// Open-water speed v_ow at the same power (knots)
    #[arg(long, value_name = "KN", allow_negative_numbers = true)]
    pub open_water_speed_kn: f64,
    /// Level-ice thickness h (m) [default: the sweep's, or Table 4's 0.5 m]
    #[arg(long, value_name = "M", allow_negative_numbers = true)]
    pub thickness: Option<f64>,
    /// Ship length L (m)
    #[arg(long, value_name = "M", allow_negative_numbers = true, default_value_t = table4().length_m)]
    pub length: f64,
    /// Ship breadth B (m)
    #[arg(long, value_name = "M", allow_negative_numbers = true, default_value_t = table4().breadth_m)]
    pub breadth: f64,
    /// Draught T (m)
    #[arg(long, value_name = "M", allow_negative_numbers = true, default_value_t = table4().draught_m)]
    pub draught: f64,
    /// Stem angle (degrees, in (0, 90))
    #[arg(long, value_name = "DEG", allow_negative_numbers = true, default_value_t = table4().stem_angle_deg)]
    pub stem_angle_deg: f64,
    /// Waterline entrance angle (degrees, in (0, 90)); Lindqvist only
    #[arg(long, value_name = "DEG", allow_negative_numbers = true, default_value_t = table4().waterline_angle_deg)]
    pub waterline_angle_deg: f64,
    /// Flexural strength of the ice (Pa); Lindqvist only
    #[arg(long, value_name = "PA", allow_negative_numbers = true, default_value_t = table4().flexural_strength_pa)]
    pub flexural_strength: f64,
    /// Ship–ice friction coefficient; Lindqvist only
    #[arg(long, value_name = "MU", allow_negative_numbers = true, default_value_t = table4().friction)]
    pub friction: f64,
    /// Include Lindqvist's submersion term (the paper's Table 5 leaves it out)
    #[arg(long)]
    pub with_submersion: bool,
    /// Bow length L_bow (m); Riska only
    #[arg(long, value_name = "M", allow_negative_numbers = true, default_value_t = RiskaInput::default().bow_length_m)]
    pub bow_length: f64,
    /// Parallel midbody length L_par (m); Riska only [default: half the ship length]
    #[arg(long, value_name = "M", allow_negative_numbers = true)]
    pub parallel_length: Option<f64>,
    /// A speed sweep's output folder (`icepd sweep --out DIR`): its `sweep.csv` gives the
    /// resistance at each of its speeds, linear between them and not extrapolated
    #[arg(long, value_name = "DIR")]
    pub sweep: Option<PathBuf>,
    /// The column of the sweep's resistance
    #[arg(long, value_name = "COLUMN", default_value = "mean_resistance_n")]
    pub column: String,
    /// Also draw the thrust and resistance curves into this PNG (refused if it exists)
    #[arg(long, value_name = "FILE")]
    pub plot: Option<PathBuf>,
    /// Print JSON
    #[arg(long)]
    pub json: bool,
}

/// A sweep's resistance against speed.
struct SweepCurve {
    csv: PathBuf,
    /// (speed m/s, resistance N), sorted by speed.
    points: Vec<(f64, f64)>,
    thickness_m: Option<f64>,
}

/// Reads `DIR/sweep.csv`: the speed column (`structure.speed_kn` or `structure.speed_m_per_s`)
/// and `column`, the rows where both are finite; and the ice thickness of its first case.
fn read_sweep(dir: &Path, column: &str) -> Result<SweepCurve> {
    let csv = dir.join("sweep.csv");
    let text = std::fs::read_to_string(&csv).map_err(|e| {
        input_error(format!(
            "--sweep {}: reading {}: {e}",
            dir.display(),
            csv.display()
        ))
    })?;
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
    let at = |name: &str| head.iter().position(|h| *h == name);
    let (speed_col, to_ms) = match (at("structure.speed_kn"), at("structure.speed_m_per_s")) {
        (Some(i), _) => (i, KNOT_MS),
        (None, Some(i)) => (i, 1.0),
        (None, None) => {
            return Err(input_error(format!(
                "--sweep {}: {} has no speed column (structure.speed_kn or structure.speed_m_per_s): not a speed sweep",
                dir.display(),
                csv.display()
            )))
        }
    };
    let Some(r_col) = at(column) else {
        return Err(input_error(format!(
            "--column {column}: not a column of {}; columns: {}",
            csv.display(),
            head.join(" ")
        )));
    };
    let case_col = at("case");
    let mut points = Vec::new();
    let mut first_case = None;
    for line in lines {
        let cells: Vec<&str> = line.split(',').collect();
        let num = |i: usize| cells.get(i).and_then(|c| c.parse::<f64>().ok());
        if let (Some(v), Some(r)) = (num(speed_col), num(r_col)) {
            if v.is_finite() && r.is_finite() {
                points.push((v * to_ms, r));
                if first_case.is_none() {
                    first_case = case_col.and_then(|i| cells.get(i)).map(|c| c.to_string());
                }
            }
        }
    }
    points.sort_by(|a, b| a.0.total_cmp(&b.0));
    points.dedup_by(|a, b| a.0 == b.0);
    if points.len() < 2 {
        return Err(input_error(format!(
            "--sweep {}: {} has {} finished case(s) with a finite {column}; at least two speeds are needed",
            dir.display(),
            csv.display(),
            points.len()
        )));
    }
    let thickness_m = first_case
        .and_then(|c| {
            std::fs::read_to_string(dir.join("cases").join(c).join("scenario.resolved.toml")).ok()
        })
        .and_then(|t| icepd::scenario::Scenario::from_toml(&t).ok())
        .map(|s| s.ice.thickness_m);
    Ok(SweepCurve {
        csv,
        points,
        thickness_m,
    })
}

struct Report {
    bollard_pull_n: f64,
    open_water_speed_ms: f64,
    thickness_m: f64,
    lindqvist: Attainable,
    riska: Attainable,
    /// The sweep's, if one was given.
    sweep: Option<Attainable>,
}

fn describe(a: &Attainable, tabulated: bool) -> String {
    let kn = |v: f64| v / KNOT_MS;
    match *a {
        Attainable::Speed {
            speed_ms,
            resistance_n,
        } => format!(
            "{:>6.2} kn ({:.3} m/s), resistance = net thrust = {:.1} kN",
            kn(speed_ms),
            speed_ms,
            resistance_n / 1e3
        ),
        Attainable::Below { resistance_n, .. } if !tabulated => format!(
            "stuck: the resistance at rest, {:.1} kN, is at or above the bollard pull (the ship has to ram)",
            resistance_n / 1e3
        ),
        Attainable::Below {
            speed_ms,
            resistance_n,
        } => format!(
            "below the sweep's lowest speed, {:.2} kn (resistance {:.1} kN there, above the net thrust)",
            kn(speed_ms),
            resistance_n / 1e3
        ),
        Attainable::Above {
            speed_ms,
            resistance_n,
        } => format!(
            "above {} {:.2} kn (resistance {:.1} kN there, below the net thrust)",
            if tabulated { "the sweep's highest speed," } else { "" },
            kn(speed_ms),
            resistance_n / 1e3
        ),
    }
}

pub fn run(a: &AttainableArgs) -> Result<()> {
    let propulsion = Propulsion {
        bollard_pull_n: a.bollard_pull_n,
        open_water_speed_ms: a.open_water_speed_kn * KNOT_MS,
    };
    propulsion.validate().map_err(|e| {
        let (flag, value) = match e.key {
            "bollard_pull_n" => ("--bollard-pull-n", a.bollard_pull_n),
            _ => ("--open-water-speed-kn", a.open_water_speed_kn),
        };
        flag_out_of_range(flag, value, "> 0 (finite)")
    })?;
    if let Some(p) = a.plot.as_ref().filter(|p| p.exists()) {
        return Err(input_error(format!(
            "--plot {}: the file exists; results are never overwritten: choose another name or move it away",
            p.display()
        )));
    }
    let sweep = a
        .sweep
        .as_deref()
        .map(|d| read_sweep(d, &a.column))
        .transpose()?;
    let held = sweep.as_ref().and_then(|s| s.thickness_m);
    let thickness_m = match (a.thickness, held) {
        (Some(h), Some(s)) if (h - s).abs() > 1e-9 * s => {
            return Err(flag_out_of_range(
                "--thickness",
                h,
                format!("{s} m, the sweep's ice: the formulas and the sweep must be for the same ice (leave --thickness out to take the sweep's)"),
            ))
        }
        (Some(h), _) => h,
        (None, Some(s)) => s,
        (None, None) => table4().thickness_m,
    };
    let lindqvist_at = |v: f64| LindqvistInput {
        length_m: a.length,
        breadth_m: a.breadth,
        draught_m: a.draught,
        stem_angle_deg: a.stem_angle_deg,
        waterline_angle_deg: a.waterline_angle_deg,
        thickness_m,
        speed_ms: v,
        flexural_strength_pa: a.flexural_strength,
        friction: a.friction,
        with_submersion: a.with_submersion,
        ..table4()
    };
    let riska_at = |v: f64| RiskaInput {
        length_m: a.length,
        breadth_m: a.breadth,
        draught_m: a.draught,
        bow_length_m: a.bow_length,
        parallel_length_m: a.parallel_length.unwrap_or(0.5 * a.length),
        stem_angle_deg: a.stem_angle_deg,
        thickness_m,
        speed_ms: v,
    };
    // The inputs at rest are checked once: the speed is the only one that moves.
    lindqvist_at(0.0).validate().map_err(|e| {
        input_error(format!(
            "{e} (the ship and ice flags of Lindqvist's formula)"
        ))
    })?;
    riska_at(0.0)
        .validate()
        .map_err(|e| input_error(format!("{e} (the ship and ice flags of Riska's formula)")))?;
    let lindqvist_r = |v: f64| lindqvist(&lindqvist_at(v)).r_n;
    let riska_r = |v: f64| riska(&riska_at(v)).r_n;
    let report = Report {
        bollard_pull_n: propulsion.bollard_pull_n,
        open_water_speed_ms: propulsion.open_water_speed_ms,
        thickness_m,
        lindqvist: attainable_speed(&propulsion, lindqvist_r),
        riska: attainable_speed(&propulsion, riska_r),
        sweep: sweep
            .as_ref()
            .map(|s| attainable_speed_tabulated(&propulsion, &s.points)),
    };
    if let Some(path) = &a.plot {
        plot(
            path,
            &propulsion,
            &lindqvist_r,
            &riska_r,
            sweep.as_ref(),
            &a.column,
        )?;
    }
    if a.json {
        let json = serde_json::json!({
            "bollard_pull_n": report.bollard_pull_n,
            "open_water_speed_ms": report.open_water_speed_ms,
            "thickness_m": report.thickness_m,
            "lindqvist": report.lindqvist,
            "riska": report.riska,
            "sweep": report.sweep,
        });
        println!("{json}");
        return Ok(());
    }
    println!(
        "Attainable speed in {thickness_m} m level ice: net thrust T_B (1 − v/(3 v_ow) − 2v²/(3 v_ow²)) (Juva and Riska 2002), T_B = {:.1} kN, v_ow = {} kn",
        propulsion.bollard_pull_n / 1e3,
        a.open_water_speed_kn
    );
    let lindqvist_label = if a.with_submersion {
        "Lindqvist (Eqs. 12–16, with R_s)"
    } else {
        "Lindqvist (Eqs. 12–16, no R_s)"
    };
    println!(
        "  {lindqvist_label:<34}{}",
        describe(&report.lindqvist, false)
    );
    println!(
        "  {:<34}{}",
        "Riska (FSICR)",
        describe(&report.riska, false)
    );
    if let (Some(s), Some(at)) = (&sweep, &report.sweep) {
        println!(
            "  {:<34}{}\n    ({}, {}, {} speeds, {:.2}–{:.2} kn)",
            "icepd sweep",
            describe(at, true),
            s.csv.display(),
            a.column,
            s.points.len(),
            s.points[0].0 / KNOT_MS,
            s.points[s.points.len() - 1].0 / KNOT_MS,
        );
    }
    if let Some(p) = &a.plot {
        println!("plot: {}", p.display());
    }
    Ok(())
}

fn plot(
    path: &Path,
    p: &Propulsion,
    lindqvist_r: &dyn Fn(f64) -> f64,
    riska_r: &dyn Fn(f64) -> f64,
    sweep: Option<&SweepCurve>,
    column: &str,
) -> Result<()> {
    let n = 200;
    let vs: Vec<f64> = (0..=n)
        .map(|k| p.open_water_speed_ms * k as f64 / n as f64)
        .collect();
    let kn: Vec<f64> = vs.iter().map(|v| v / KNOT_MS).collect();
    let kilo = |f: &dyn Fn(f64) -> f64| vs.iter().map(|&v| f(v) / 1e3).collect::<Vec<_>>();
    let mut series = vec![
        Series::new("net thrust", kn.clone(), kilo(&|v| p.net_thrust_n(v))),
        Series::new("Lindqvist", kn.clone(), kilo(lindqvist_r)),
        Series::new("Riska", kn, kilo(riska_r)),
    ];
    if let Some(s) = sweep {
        series.push(
            Series::new(
                format!("icepd sweep ({column})"),
                s.points.iter().map(|q| q.0 / KNOT_MS).collect(),
                s.points.iter().map(|q| q.1 / 1e3).collect(),
            )
            .with_style(SeriesStyle::LineAndMarkers),
        );
    }
    let plot = LinePlot {
        title: "Attainable speed: net thrust against ice resistance".into(),
        x_label: "speed (kn)".into(),
        y_label: "force (kN)".into(),
        series,
        legend: LegendPosition::UpperRight,
        ..LinePlot::default()
    };
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    line_plot_png(path, &plot).with_context(|| format!("writing {}", path.display()))?;
    Ok(())
}
