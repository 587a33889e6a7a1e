//! Plots of a sweep: the mean load against the varied key, and the cases' load histories.

use super::*;

/// Scale and unit for a plot axis of `key`: strengths and moduli in MPa or GPa, by the largest
/// value (on a logarithmic axis the smallest, so that its decades read in MPa).
fn axis_of(key: &str, xs: &[f64], log: bool) -> (f64, String) {
    if key.ends_with("_pa") {
        let big = if log {
            xs.iter().fold(f64::INFINITY, |m, x| m.min(x.abs()))
        } else {
            xs.iter().fold(0.0f64, |m, x| m.max(x.abs()))
        };
        if big >= 1e8 {
            return (1e-9, format!("{} (GPa)", key.trim_end_matches("_pa")));
        }
        return (1e-6, format!("{} (MPa)", key.trim_end_matches("_pa")));
    }
    (1.0, key.to_string())
}

pub(super) fn write_plots(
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
        if let Some([t, f]) = output::read_columns(&path, ["t_s", "resistance_n"]) {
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
    let log = sweep.plot_x_log;
    let (scale, x_label) = axis_of(key, &xs, log);
    // On a logarithmic axis the plot's x is log₁₀ of the scaled value (all > 0, checked when
    // the sweep was read), and the curves' in-between points are spaced evenly in it.
    let sx = |x: f64| if log { (x * scale).log10() } else { x * scale };
    let x_label = if log {
        format!("log₁₀ {x_label}")
    } else {
        x_label
    };
    let (lo, hi) = xs
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
            (a.min(*x), b.max(*x))
        });
    let fine: Vec<f64> = (0..=60)
        .map(|i| {
            let f = i as f64 / 60.0;
            if log {
                lo * (hi / lo).powf(f)
            } else {
                lo + (hi - lo) * f
            }
        })
        .collect();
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
