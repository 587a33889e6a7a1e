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

/// The cases (indices into `xs`) grouped into the lines of the mean-load plot: one group per
/// combination of the values of the `others` keys (one row of values per key, a value per
/// case) that are not a function of x, labelled "key = value, …" (None when there is one
/// group). Keys whose value follows from x (the same x, the same value) do not split lines.
fn line_groups(
    xs: &[f64],
    others: &[Vec<Option<f64>>],
    names: &[&String],
) -> Vec<(Option<String>, Vec<usize>)> {
    let follows_x = |vals: &[Option<f64>]| {
        (0..xs.len()).all(|i| {
            (0..xs.len())
                .all(|j| xs[i] != xs[j] || vals[i].map(f64::to_bits) == vals[j].map(f64::to_bits))
        })
    };
    let splitting: Vec<usize> = (0..others.len())
        .filter(|&k| !follows_x(&others[k]))
        .collect();
    let mut groups: Vec<(Vec<Option<u64>>, Vec<usize>)> = Vec::new();
    for i in 0..xs.len() {
        let id: Vec<Option<u64>> = splitting
            .iter()
            .map(|&k| others[k][i].map(f64::to_bits))
            .collect();
        match groups.iter_mut().find(|g| g.0 == id) {
            Some(g) => g.1.push(i),
            None => groups.push((id, vec![i])),
        }
    }
    groups
        .into_iter()
        .map(|(_, members)| {
            let label = (!splitting.is_empty()).then(|| {
                splitting
                    .iter()
                    .map(|&k| {
                        let v = others[k][members[0]].map_or("?".into(), |v| format!("{v}"));
                        format!("{} = {v}", names[k])
                    })
                    .collect::<Vec<_>>()
                    .join(", ")
            });
            (label, members)
        })
        .collect()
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
    // One line per value of the other varied keys that do not follow from x (a speed sweep's
    // duration does; a second parameter does not): one line through every case would zigzag
    // between them.
    let others: Vec<Vec<Option<f64>>> = sweep
        .varied
        .iter()
        .filter(|k| k.as_str() != key)
        .map(|k| pts.iter().map(|p| x_of(sweep, p.0, k)).collect())
        .collect();
    let names: Vec<&String> = sweep.varied.iter().filter(|k| k.as_str() != key).collect();
    let mut series = Vec::new();
    for (label, members) in line_groups(&xs, &others, &names) {
        series.push(
            Series::new(
                match label {
                    None => "icepd mean resistance".to_string(),
                    Some(l) => format!("icepd mean resistance, {l}"),
                },
                members.iter().map(|&i| sx(xs[i])).collect(),
                members
                    .iter()
                    .map(|&i| pts[i].2.get("mean_resistance_n") / 1e6)
                    .collect(),
            )
            .with_style(SeriesStyle::LineAndMarkers),
        );
    }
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

#[cfg(test)]
mod tests {
    use super::line_groups;

    #[test]
    fn a_second_parameter_splits_the_lines_and_a_key_that_follows_x_does_not() {
        let xs = [3.0, 5.0, 8.0, 3.0, 5.0, 8.0];
        let duration = [20.0, 12.0, 7.5, 20.0, 12.0, 7.5].map(Some).to_vec();
        let factor = [0.0, 0.0, 0.0, 1.0, 1.0, 1.0].map(Some).to_vec();
        let (d, f) = (
            "run.duration_s".to_string(),
            "water.added_mass_factor".to_string(),
        );
        let groups = line_groups(&xs, &[duration.clone(), factor], &[&d, &f]);
        assert_eq!(
            groups,
            vec![
                (Some("water.added_mass_factor = 0".into()), vec![0, 1, 2]),
                (Some("water.added_mass_factor = 1".into()), vec![3, 4, 5]),
            ]
        );
        // A speed sweep alone: its duration follows the speed, one line.
        let one = line_groups(&xs[..3], &[duration[..3].to_vec()], &[&d]);
        assert_eq!(one, vec![(None, vec![0, 1, 2])]);
    }
}
