//! The tables of a sweep: `sweep.csv`, `sweep.md`, `fit.csv`.

use super::*;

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

/// A case's varied values, the first cells of its `sweep.md` rows.
fn md_varied(c: &Case) -> Vec<String> {
    c.values
        .iter()
        .map(|v| v.as_ref().map(cell).unwrap_or_default())
        .collect()
}

/// A `sweep.md` table's header and separator lines: a column per varied key, then `labels`.
fn md_header(s: &mut String, sweep: &Sweep, labels: &[&str]) {
    let mut head: Vec<String> = sweep.varied.iter().map(|k| format!("`{k}`")).collect();
    head.extend(labels.iter().map(|l| l.to_string()));
    s.push_str(&format!("| {} |\n", head.join(" | ")));
    s.push_str(&format!("|{}\n", "---|".repeat(head.len())));
}

/// The section of `sweep.md` on where each case's structure work went, if any case's summary
/// has the budget.
fn energy_md(s: &mut String, sweep: &Sweep, results: &[CaseResult]) {
    if !results.iter().any(|r| r.energy[0].is_finite()) {
        return;
    }
    s.push_str("\n## Where the structure's work went\n\n");
    s.push_str("The work W of the structure on the ice over the run, and each term of the energy budget (`summary.json` `energy`, docs/model.md \"Energy budget\") as a share of W: the ice's kinetic energy (and the water's under the sheet, with added mass), its intact bonds, fracture (the energy the broken bonds took), gravity and buoyancy, the elastic energy the hull and ice–ice contacts hold, what water drag and damping took (and the added mass that pieces breaking off the sheet shed), what the hull (crushing, friction, the rebound limit) dissipated, the structure's work on the fixed edges' held particles (a boundary, once the structure reaches one), what friction between ice particles dissipated, and the rest. — where a case's summary predates the term.\n\n");
    md_header(
        s,
        sweep,
        &[
            "W (kJ)",
            "kinetic",
            "bonds",
            "fracture",
            "gravity and buoyancy",
            "contacts",
            "water drag and damping",
            "hull",
            "fixed edges",
            "ice-ice friction",
            "rest",
            "case",
        ],
    );
    for r in results {
        let Some(c) = case_of(sweep, r) else { continue };
        let mut row = md_varied(c);
        row.push(md_num(r.energy[0] / 1e3));
        for x in &r.energy[1..] {
            row.push(if x.is_finite() {
                format!("{:.1} %", 100.0 * x)
            } else {
                "—".into()
            });
        }
        row.push(c.name.clone());
        s.push_str(&format!("| {} |\n", row.join(" | ")));
    }
}

/// The section of `sweep.md` on the ice load's moment, if any case's summary records it.
fn moment_md(s: &mut String, sweep: &Sweep, results: &[CaseResult]) {
    if !results.iter().any(|r| r.moment.is_some()) {
        return;
    }
    s.push_str("\n## Moment of the ice load\n\n");
    s.push_str("About the structure's origin (a bow's stem on the waterline, a cylinder's or cone's axis at the waterline; docs/model.md \"Moment of the ice load\"), in kN·m, axes x forward, y to port, z up: roll Mx, pitch My (> 0 bow down) and yaw Mz, their means over the engaged window (the whole mean window where there is none) and the largest |M| of a row. About another point P: M_P = M − P × F. — where a case's summary predates the moment or left it unknown.\n\n");
    md_header(
        s,
        sweep,
        &[
            "mean Mx",
            "mean My",
            "mean Mz",
            "max \\|Mx\\|",
            "max \\|My\\|",
            "max \\|Mz\\|",
            "case",
        ],
    );
    for r in results {
        let Some(c) = case_of(sweep, r) else { continue };
        let mut row = md_varied(c);
        match r.moment {
            Some(m) => {
                for k in 0..3 {
                    let engaged = m[3 + k];
                    row.push(md_num(
                        if engaged.is_finite() { engaged } else { m[k] } / 1e3,
                    ));
                }
                row.extend(m[6..].iter().map(|v| md_num(v / 1e3)));
            }
            None => row.extend(std::iter::repeat_n("—".to_string(), 6)),
        }
        row.push(c.name.clone());
        s.push_str(&format!("| {} |\n", row.join(" | ")));
    }
}

/// The section of `sweep.md` on a compliant structure's motion, if any case has a mount.
fn mount_md(s: &mut String, sweep: &Sweep, results: &[CaseResult]) {
    if !results.iter().any(|r| r.mount.is_some()) {
        return;
    }
    s.push_str("\n## The structure on its mount\n\n");
    s.push_str("Each case's offset from its carriage along x over the mean window (`summary.json` `mount`, docs/model.md \"Compliant structures\"): mean, standard deviation and largest, the largest velocity relative to the carriage and that over the carriage's speed (about 1–1.5 in frequency lock-in), the offset's dominant frequency and that over the natural frequency, and the longitudinal load's dominant frequency. — for a rigid case or a frequency not resolved.\n\n");
    // A cell's own bars are escaped, or Markdown reads them as column breaks.
    md_header(
        s,
        sweep,
        &[
            "mean x (mm)",
            "sd x (mm)",
            "max \\|x\\| (mm)",
            "max \\|ẋ\\| (m/s)",
            "max \\|ẋ\\| / v",
            "f_x (Hz)",
            "f_x / f_n",
            "f_load (Hz)",
            "case",
        ],
    );
    for r in results {
        let Some(c) = case_of(sweep, r) else { continue };
        let mut row = md_varied(c);
        match r.mount {
            Some(m) => {
                row.extend(m[..3].iter().map(|v| md_num(v * 1e3)));
                row.extend(m[3..].iter().map(|v| md_num(*v)));
            }
            None => row.extend(std::iter::repeat_n("—".to_string(), MOUNT_COLUMNS.len())),
        }
        row.push(c.name.clone());
        s.push_str(&format!("| {} |\n", row.join(" | ")));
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
    head.extend(EXTRA_COLUMNS[..5].iter().map(|s| s.to_string()));
    head.extend(ENERGY_COLUMNS.iter().map(|s| s.to_string()));
    // The load's moment, only in a sweep whose cases recorded it (session 41 on).
    let moments = results.iter().any(|r| r.moment.is_some());
    if moments {
        head.extend(MOMENT_COLUMNS.iter().map(|s| s.to_string()));
    }
    // A compliant structure's motion, only in a sweep that has one.
    let mounted = results.iter().any(|r| r.mount.is_some());
    if mounted {
        head.extend(MOUNT_COLUMNS.iter().map(|s| s.to_string()));
    }
    head.push(EXTRA_COLUMNS[5].to_string());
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
        row.extend(r.energy.iter().map(|v| num(*v)));
        if moments {
            let m = r.moment.unwrap_or([f64::NAN; MOMENT_COLUMNS.len()]);
            row.extend(m.iter().map(|v| num(*v)));
        }
        if mounted {
            let m = r.mount.unwrap_or([f64::NAN; MOUNT_COLUMNS.len()]);
            row.extend(m.iter().map(|v| num(*v)));
        }
        row.push(csv_field(&c.name));
        out.push_str(&row.join(","));
        out.push('\n');
    }
    out
}

/// A number for a Markdown table: whole units above 1000, else four significant digits.
pub fn md_num(x: f64) -> String {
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
        "resistance_std_n" => "resistance sd (N)",
        "resistance_std_engaged_n" => "engaged resistance sd (N)",
        "mean_vertical_n" => "mean vertical (N)",
        "max_vertical_n" => "max vertical (N)",
        "min_vertical_n" => "min vertical (N)",
        "mean_load_magnitude_n" => "mean load magnitude (N)",
        "mean_load_magnitude_engaged_n" => "engaged mean load magnitude (N)",
        "max_load_magnitude_n" => "max load magnitude (N)",
        "load_period_s" => "load period (s)",
        "resistance_peak_count" => "resistance peaks",
        "resistance_peak_interval_s" => "peak interval (s)",
        "lindqvist_resistance_n" => "Lindqvist (N)",
        "riska_resistance_n" => "Riska (N)",
        "wall_s" => "wall (s)",
        _ => "",
    }
}

/// The results `sweep.md` shows after the comparisons with the formulas and references.
const MD_QUANTITIES: [&str; 11] = [
    "mean_resistance_engaged_n",
    "max_resistance_n",
    "resistance_std_engaged_n",
    "mean_vertical_n",
    "max_vertical_n",
    "min_vertical_n",
    "mean_load_magnitude_engaged_n",
    "max_load_magnitude_n",
    "load_period_s",
    "resistance_peak_count",
    "resistance_peak_interval_s",
];

/// The results whose spread over the cases `sweep.md` and `spread.csv` give.
pub const SPREAD_QUANTITIES: [&str; 4] = [
    "mean_resistance_n",
    "mean_resistance_engaged_n",
    "max_resistance_n",
    "mean_load_magnitude_engaged_n",
];

/// The spread of each of [`SPREAD_QUANTITIES`] over the finished cases (in case order), for
/// those with at least two finite values.
pub fn spreads(results: &[CaseResult]) -> Vec<(&'static str, Spread)> {
    SPREAD_QUANTITIES
        .iter()
        .filter_map(|q| {
            let v: Vec<f64> = results.iter().map(|r| r.get(q)).collect();
            spread(&v).map(|s| (*q, s))
        })
        .collect()
}

/// Percent with sign, one decimal.
fn pct(x: f64) -> String {
    if x.is_finite() {
        format!("{:+.1} %", 100.0 * x)
    } else {
        "—".into()
    }
}

/// The text of `spread.csv`.
pub fn spread_csv_text(spreads: &[(&str, Spread)]) -> String {
    let mut s = String::from("quantity,n,mean,sd,min,max,first,last,largest_change_from_first\n");
    for (q, v) in spreads {
        s.push_str(&format!(
            "{q},{},{},{},{},{},{},{},{}\n",
            v.n,
            num(v.mean),
            num(v.sd),
            num(v.min),
            num(v.max),
            num(v.first),
            num(v.last),
            num(v.largest_change_from_first)
        ));
    }
    s
}

/// The text of `sweep.md`.
pub fn md_text(
    sweep: &Sweep,
    results: &[CaseResult],
    fits: &[FitResult],
    spreads: &[(&str, Spread)],
    missing: &[String],
    stale: &[(String, Option<u32>)],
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
        "\nResistance: the longitudinal ice load on the structure (−Fx); means over the icebreaking window (first contact to the end of the run), and the engaged mean once the whole waterline breadth is in the ice (first contact + the structure's waterline entrance length / speed; — for a run too short, or recorded before it was); Lindqvist without the submersion term; Riska (Finnish-Swedish Ice Class Rules) with `ship.bow_length_m` and `ship.parallel_length_m`. Load magnitude: |F| of the whole ice load vector (resistance, lateral and vertical). Load period: the dominant period of the resistance over the window, — when none shorter than half the window dominates; resistance peaks: their number above the window's mean, two maxima counting as two only if the load falls below half the smaller between them (Rayleigh separation), and the mean interval between them. Relative differences are (icepd − other)/other.\n\n",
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
        let mut row = md_varied(c);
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
    energy_md(&mut s, sweep, results);
    moment_md(&mut s, sweep, results);
    mount_md(&mut s, sweep, results);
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
    if !spreads.is_empty() {
        s.push_str("\n## Spread over the cases\n\n");
        s.push_str("Over the finished cases, in case order: the mean, the sample standard deviation, the extremes relative to the mean, and the change from the first case to the last and to the case farthest from it.\n\n");
        s.push_str("| quantity | cases | mean | sd | sd / mean | min vs mean | max vs mean | last vs first | largest change from the first |\n|---|---|---|---|---|---|---|---|---|\n");
        for (q, v) in spreads {
            s.push_str(&format!(
                "| {} | {} | {} | {} | {:.1} % | {} | {} | {} | {} |\n",
                quantity_title(q),
                v.n,
                md_num(v.mean),
                md_num(v.sd),
                100.0 * v.sd / v.mean,
                rel(v.min, v.mean),
                rel(v.max, v.mean),
                rel(v.last, v.first),
                pct(v.largest_change_from_first)
            ));
        }
    }
    if !stale.is_empty() {
        let cases: Vec<String> = stale
            .iter()
            .map(|(name, r)| format!("{name} ({})", describe_revision(*r)))
            .collect();
        s.push_str(&format!(
            "\nComputed by code of another physics revision than this build's ({}), taken as they are (`--accept-stale`): {}.\n",
            crate::PHYSICS_REVISION,
            cases.join(", ")
        ));
        let mut revisions: Vec<u32> = stale.iter().filter_map(|(_, r)| *r).collect();
        revisions.sort_unstable();
        revisions.dedup();
        for r in revisions {
            if let Some(caveat) = crate::physics_revision_caveat(r) {
                let mut c = caveat.to_string();
                c[..1].make_ascii_uppercase();
                s.push_str(&format!("\n{c}.\n"));
            }
        }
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

pub(super) fn write_tables(
    sweep: &Sweep,
    out: &Path,
    results: &[CaseResult],
    fits: &[FitResult],
    missing: &[String],
    stale: &[(String, Option<u32>)],
) -> Result<(), SweepError> {
    let w = |name: &str, text: String| {
        output::write_atomic(out.join(name), text.as_bytes())
            .map_err(io_err(format!("writing {}", out.join(name).display())))
    };
    w("sweep.csv", csv_text(sweep, results))?;
    let spreads = spreads(results);
    w(
        "sweep.md",
        md_text(sweep, results, fits, &spreads, missing, stale),
    )?;
    if !fits.is_empty() {
        w("fit.csv", fit_csv_text(fits))?;
    } else {
        // One left by the sweep file before it dropped its fits would not match sweep.md.
        let stale = out.join("fit.csv");
        if stale.exists() {
            std::fs::remove_file(&stale)
                .map_err(io_err(format!("removing {}", stale.display())))?;
        }
    }
    if !spreads.is_empty() {
        w("spread.csv", spread_csv_text(&spreads))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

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
