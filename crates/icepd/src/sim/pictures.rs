//! What a run draws: the load history plot and the snapshots (VTU frames, damage images, fragments).

use super::*;

pub(super) fn plot_loads(
    dir: &Path,
    ts: &[f64],
    fx: &[f64],
    fy: &[f64],
    fz: &[f64],
) -> Result<(), SimError> {
    if ts.is_empty() {
        return Ok(());
    }
    make_plots_dir(dir)?;
    let mn = |v: &[f64]| v.iter().map(|x| x / 1e6).collect::<Vec<f64>>();
    let plot = output::LinePlot {
        title: "Ice load on the structure".into(),
        x_label: "time (s)".into(),
        y_label: "load (MN)".into(),
        series: vec![
            output::Series::new("Fx (longitudinal)", ts.to_vec(), mn(fx)),
            output::Series::new("Fy (lateral)", ts.to_vec(), mn(fy)),
            output::Series::new("Fz (vertical)", ts.to_vec(), mn(fz)),
        ],
        ..Default::default()
    };
    output::line_plot_png(dir.join("plots").join("ice_load.png"), &plot)?;
    Ok(())
}

/// `DIR/plots/ice_moment.png`: the ice load's moment about the structure's origin against
/// time (MN·m), from the rows where it is known (a run resumed from an older checkpoint
/// lacks it before the resume); nothing is drawn without such a row.
pub(super) fn plot_moments(dir: &Path, ts: &[f64], m: [&[f64]; 3]) -> Result<bool, SimError> {
    let known: Vec<usize> = (0..ts.len())
        .filter(|&i| m.iter().all(|c| c[i].is_finite()))
        .collect();
    if known.is_empty() {
        return Ok(false);
    }
    make_plots_dir(dir)?;
    let t: Vec<f64> = known.iter().map(|&i| ts[i]).collect();
    let mnm = |c: &[f64]| known.iter().map(|&i| c[i] / 1e6).collect::<Vec<f64>>();
    let plot = output::LinePlot {
        title: "Moment of the ice load about the structure's origin".into(),
        x_label: "time (s)".into(),
        y_label: "moment (MN·m)".into(),
        series: vec![
            output::Series::new("Mx (roll)", t.clone(), mnm(m[0])),
            output::Series::new("My (pitch)", t.clone(), mnm(m[1])),
            output::Series::new("Mz (yaw)", t, mnm(m[2])),
        ],
        ..Default::default()
    };
    output::line_plot_png(dir.join("plots").join("ice_moment.png"), &plot)?;
    Ok(true)
}

/// `DIR/plots/mount.png`: a compliant structure's offset from its carriage against time (mm).
pub(super) fn plot_mount(dir: &Path, ts: &[f64], x: &[f64], y: &[f64]) -> Result<(), SimError> {
    if ts.is_empty() {
        return Ok(());
    }
    make_plots_dir(dir)?;
    let mm = |v: &[f64]| v.iter().map(|x| x * 1e3).collect::<Vec<f64>>();
    let mut series = vec![output::Series::new("x (along)", ts.to_vec(), mm(x))];
    if y.iter().any(|v| *v != 0.0) {
        series.push(output::Series::new("y (across)", ts.to_vec(), mm(y)));
    }
    let plot = output::LinePlot {
        title: "Structure on its mount: offset from the carriage".into(),
        x_label: "time (s)".into(),
        y_label: "offset (mm)".into(),
        series,
        ..Default::default()
    };
    output::line_plot_png(dir.join("plots").join("mount.png"), &plot)?;
    Ok(())
}

/// Redraws `DIR/plots/ice_load.png` from `DIR/ice_load.csv`, as `run` draws it at the end of a
/// run (for results drawn by an earlier version, or a run stopped before its end),
/// `DIR/plots/ice_moment.png` where the history has the load's moment,
/// `DIR/plots/mount.png` where the history has a mount's offsets, and
/// `DIR/plots/panel_pressure.png` from `DIR/hull_panels.csv` where that file is there with rows
/// of two panel sizes in contact. Returns the plots' paths.
pub fn replot(dir: &Path) -> Result<Vec<PathBuf>, SimError> {
    let mut drawn = vec![replot_loads(dir)?];
    if let Some([ts, mx, my, mz]) = output::read_columns(
        &dir.join("ice_load.csv"),
        ["t_s", "mx_nm", "my_nm", "mz_nm"],
    ) {
        if plot_moments(dir, &ts, [&mx, &my, &mz])? {
            drawn.push(dir.join("plots").join("ice_moment.png"));
        }
    }
    // A compliant structure's history has its offsets on the mount too.
    if let Some([ts, x, y]) =
        output::read_columns(&dir.join("ice_load.csv"), ["t_s", "mount_x_m", "mount_y_m"])
    {
        plot_mount(dir, &ts, &x, &y)?;
        drawn.push(dir.join("plots").join("mount.png"));
    }
    let panels = dir.join("hull_panels.csv");
    let header = std::fs::read_to_string(&panels)
        .ok()
        .and_then(|t| t.lines().next().map(str::to_string));
    if let Some(header) = header {
        let sides = panel_sides_of_header(&header).ok_or_else(|| {
            SimError::Input(format!(
                "{}: the header {header:?} is not that of a hull panel file \
                 (t_s, then p_<a>m_pa, f_<a>m_n, area_<a>m_m2 per panel side a)",
                panels.display()
            ))
        })?;
        let maxima = panel_maxima(&panels, &sides);
        if pressure_area_fit(&maxima).is_some() {
            plot_panel_pressures(dir, &maxima)?;
            drawn.push(dir.join("plots").join("panel_pressure.png"));
        }
    }
    Ok(drawn)
}

/// Redraws `DIR/plots/ice_load.png` from `DIR/ice_load.csv`. Returns the plot's path.
pub fn replot_loads(dir: &Path) -> Result<PathBuf, SimError> {
    let csv = dir.join("ice_load.csv");
    if !csv.is_file() {
        return Err(SimError::Input(format!(
            "{}: no such file (the load history `icepd run` writes)",
            csv.display()
        )));
    }
    let [ts, fx, fy, fz] = output::read_columns_checked(&csv, ["t_s", "fx_n", "fy_n", "fz_n"])
        .map_err(|e| {
            SimError::Input(format!(
                "{e} (a load history has the columns t_s, fx_n, fy_n, fz_n, with numbers)"
            ))
        })?;
    if ts.is_empty() {
        return Err(SimError::Input(format!("{}: no rows", csv.display())));
    }
    plot_loads(dir, &ts, &fx, &fy, &fz)?;
    Ok(dir.join("plots").join("ice_load.png"))
}

/// The order to draw `n` particles in, the smallest `depth` first (the farthest from the eye,
/// with depth measured towards it), ties in index order.
fn far_to_near(n: usize, depth: &dyn Fn(usize) -> f32) -> Vec<usize> {
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| depth(a).total_cmp(&depth(b)));
    order
}

/// Writes a snapshot: VTU frames, damage images, fragment statistics. Returns the fragment count.
pub(super) fn snapshot(
    sim: &Simulation,
    dir: &Path,
    pvd_ice: &mut Option<PvdWriter>,
    pvd_str: &mut Option<PvdWriter>,
    frag_csv: &mut CsvWriter,
) -> Result<usize, SimError> {
    let n = sim.ice.len();
    let damage = sim.ice.damage();
    let (frag, sizes) = analysis::fragments(&sim.ice);
    let mut bins = [0usize; 5];
    for &s in &sizes {
        let b = match s {
            1 => 0,
            2..=9 => 1,
            10..=99 => 2,
            100..=999 => 3,
            _ => 4,
        };
        bins[b] += 1;
    }
    frag_csv.write_row(&[
        sim.time,
        sizes.len() as f64,
        sizes.iter().copied().max().unwrap_or(0) as f64,
        bins[0] as f64,
        bins[1] as f64,
        bins[2] as f64,
        bins[3] as f64,
        bins[4] as f64,
    ])?;
    let pos: Vec<[f32; 3]> = (0..n)
        .map(|i| {
            [
                sim.pos[0][i] as f32,
                sim.pos[1][i] as f32,
                sim.pos[2][i] as f32,
            ]
        })
        .collect();
    if let Some(p) = pvd_ice {
        let vec3 = |f: &crate::bonds::Field3| -> Vec<[f32; 3]> {
            (0..n)
                .map(|i| [f[0][i] as f32, f[1][i] as f32, f[2][i] as f32])
                .collect()
        };
        let (disp, vel) = (vec3(&sim.ice.u), vec3(&sim.ice.v));
        let frame = VtuFrame::new(&pos)
            .with_scalar("damage", &damage[..])
            .with_scalar("fragment", &frag[..])
            .with_vector("displacement", &disp[..])
            .with_vector("velocity", &vel[..]);
        p.write_frame(sim.time, &frame)?;
    }
    let o = sim.structure_origin();
    let spts: Vec<[f32; 3]> = sim
        .structure_particles
        .points
        .iter()
        .map(|p| {
            let w = *p + o;
            [w.x as f32, w.y as f32, w.z as f32]
        })
        .collect();
    if let Some(p) = pvd_str {
        p.write_frame(sim.time, &VtuFrame::new(&spts))?;
    }
    if sim.scenario.run.images {
        // Each view draws the particles farthest from its eye first, so that what lies
        // nearest covers the rest: the top view from the lowest to the highest, the side view
        // (a section at the track, looking towards −y) from the smallest y to the largest.
        // Ties keep the lattice's order.
        let top_order = far_to_near(n, &|i| pos[i][2]);
        let pick =
            |order: &[usize], k: usize| -> Vec<f32> { order.iter().map(|&i| pos[i][k]).collect() };
        let (xs, ys) = (pick(&top_order, 0), pick(&top_order, 1));
        let top_damage: Vec<f32> = top_order.iter().map(|&i| damage[i]).collect();
        let outline_top = structure_outline(
            &spts,
            |p| (p[0], p[1]),
            |p| p[2].abs() < 0.75 * sim.ice.lattice.dx as f32,
        );
        let ext = sim.ice.lattice.extent();
        let org = sim.ice.lattice.origin;
        let xr = (
            (org[0] - 0.05 * ext[0]).min(o.x - 2.0) as f32,
            (org[0] + 1.05 * ext[0]) as f32,
        );
        let top = output::FieldImage {
            title: format!("Damage, top view, t = {:.2} s", sim.time),
            xs: &xs,
            ys: &ys,
            values: &top_damage,
            value_range: (0.0, 1.0),
            colour_label: "damage φ".into(),
            x_label: "x (m)".into(),
            y_label: "y (m)".into(),
            x_range: Some(xr),
            y_range: Some((
                (org[1] - 0.05 * ext[1]) as f32,
                (org[1] + 1.05 * ext[1]) as f32,
            )),
            overlay: outline_top,
            point_size: Some(sim.ice.lattice.dx as f32),
            ..Default::default()
        };
        let tag = format!("{:08.3}", sim.time);
        output::scatter_field_png(
            dir.join("images").join(format!("damage_top_t{tag}.png")),
            &top,
        )?;
        // Side view: the half of the sheet y ≤ track, seen from the track.
        let keep: Vec<usize> = far_to_near(n, &|i| pos[i][1])
            .into_iter()
            .filter(|&i| pos[i][1] as f64 <= sim.structure.position.y)
            .collect();
        let (sx, sz) = (pick(&keep, 0), pick(&keep, 2));
        let sd: Vec<f32> = keep.iter().map(|&i| damage[i]).collect();
        let outline_side = structure_outline(
            &spts,
            |p| (p[0], p[2]),
            |p| (p[1] - o.y as f32).abs() < 0.75 * sim.ice.lattice.dx as f32,
        );
        let side = output::FieldImage {
            title: format!(
                "Damage, side view (centreline section and beyond), t = {:.2} s",
                sim.time
            ),
            xs: &sx,
            ys: &sz,
            values: &sd,
            value_range: (0.0, 1.0),
            colour_label: "damage φ".into(),
            x_label: "x (m)".into(),
            y_label: "z (m)".into(),
            x_range: Some(xr),
            y_range: Some((-4.0, 2.0)),
            overlay: outline_side,
            point_size: Some(sim.ice.lattice.dx as f32),
            ..Default::default()
        };
        output::scatter_field_png(
            dir.join("images").join(format!("damage_side_t{tag}.png")),
            &side,
        )?;
    }
    Ok(sizes.len())
}

/// Outline of the structure in a view: for the points selected by `keep`, projected by `proj`,
/// the extreme second coordinate in bins of the first, on both sides.
fn structure_outline(
    pts: &[[f32; 3]],
    proj: impl Fn(&[f32; 3]) -> (f32, f32),
    keep: impl Fn(&[f32; 3]) -> bool,
) -> Vec<output::Polyline> {
    let sel: Vec<(f32, f32)> = pts.iter().filter(|p| keep(p)).map(&proj).collect();
    if sel.len() < 2 {
        return vec![];
    }
    let (a0, a1) = sel.iter().fold((f32::MAX, f32::MIN), |(lo, hi), p| {
        (lo.min(p.0), hi.max(p.0))
    });
    let bins = 60usize;
    let w = ((a1 - a0) / bins as f32).max(1e-6);
    let mut lo = vec![f32::MAX; bins + 1];
    let mut hi = vec![f32::MIN; bins + 1];
    for (a, b) in &sel {
        let k = (((a - a0) / w) as usize).min(bins);
        lo[k] = lo[k].min(*b);
        hi[k] = hi[k].max(*b);
    }
    let mut upper = Vec::new();
    let mut lower = Vec::new();
    for k in 0..=bins {
        if lo[k] <= hi[k] {
            let a = a0 + (k as f32 + 0.5) * w;
            upper.push((a, hi[k]));
            lower.push((a, lo[k]));
        }
    }
    lower.reverse();
    upper.extend(lower);
    vec![output::Polyline::closed(upper)]
}

/// Draws `DIR/plots/energy.png` from `DIR/energy.csv`: where the structure's work has gone
/// over the run (MJ, cumulative). Terms that stay zero (forces the scenario does not use) are
/// left out; nothing is drawn without rows.
pub(super) fn plot_energy(dir: &Path) -> Result<(), SimError> {
    let csv = dir.join("energy.csv");
    let label = |name: &'static str| match name {
        "structure_work_j" => "structure's work W",
        "kinetic_j" => "kinetic",
        "water_kinetic_j" => "water's kinetic (added mass)",
        "bond_elastic_j" => "bonds",
        "fracture_j" => "fracture",
        "water_potential_j" => "gravity and buoyancy",
        "structure_contact_j" => "hull contact",
        "ice_contact_j" => "ice-ice contact",
        "water_drag_j" => "water drag",
        "water_damping_j" => "water damping",
        "hull_crushing_j" => "crushing",
        "hull_friction_j" => "hull friction",
        "hull_rebound_j" => "rebound limit",
        "fixed_edges_j" => "fixed edges",
        "added_mass_shed_j" => "added mass shed",
        "ice_friction_j" => "ice-ice friction",
        "remainder_j" => "rest",
        other => other,
    };
    // Column by column: a file of an earlier version lacks the terms added since.
    let series: Vec<output::Series> = ENERGY_COLUMNS[2..]
        .iter()
        .filter_map(|name| {
            let [ts, v] = output::read_columns(&csv, ["t_s", name])?;
            (ts.len() >= 2 && v.iter().any(|x| *x != 0.0 && x.is_finite()))
                .then(|| output::Series::new(label(name), ts, v.iter().map(|x| x / 1e6).collect()))
        })
        .collect();
    if series.is_empty() {
        return Ok(());
    }
    let plot = output::LinePlot {
        title: "Where the structure's work went".into(),
        x_label: "time (s)".into(),
        y_label: "energy since the start (MJ)".into(),
        series,
        ..Default::default()
    };
    make_plots_dir(dir)?;
    output::line_plot_png(dir.join("plots").join("energy.png"), &plot)?;
    Ok(())
}

/// Draws `DIR/plots/panel_pressure.png`: each hull panel size's largest pressure of the run
/// against the panel area, on logarithmic axes, with the fitted power law. Nothing is drawn
/// with fewer than two panel sizes in contact.
pub(super) fn plot_panel_pressures(dir: &Path, maxima: &[PanelMax]) -> Result<(), SimError> {
    let Some(fit) = pressure_area_fit(maxima) else {
        return Ok(());
    };
    let (areas, mpa): (Vec<f64>, Vec<f64>) = maxima
        .iter()
        .filter(|m| m.pressure_pa > 0.0)
        .map(|m| (m.side_m * m.side_m, m.pressure_pa / 1e6))
        .unzip();
    let (a0, a1) = (areas[0], areas[areas.len() - 1]);
    // The fitted line over the sizes measured, in 20 steps of equal ratio.
    let line_a: Vec<f64> = (0..=20)
        .map(|i| a0 * (a1 / a0).powf(f64::from(i) / 20.0))
        .collect();
    let line_p: Vec<f64> = line_a.iter().map(|&a| fit.pressure_pa(a) / 1e6).collect();
    let plot = output::LinePlot {
        title: "Largest pressure on a hull panel".into(),
        x_label: "panel area a² (m²)".into(),
        y_label: "pressure (MPa)".into(),
        series: vec![
            output::Series::new("largest of the run, per panel size", areas, mpa)
                .with_style(output::SeriesStyle::Markers),
            output::Series::new(
                format!(
                    "p = {:.3} MPa · A^{:.2} (R² = {:.3})",
                    fit.pressure_at_1m2_pa / 1e6,
                    fit.exponent,
                    fit.r2
                ),
                line_a,
                line_p,
            ),
        ],
        log_x: true,
        log_y: true,
        ..Default::default()
    };
    make_plots_dir(dir)?;
    output::line_plot_png(dir.join("plots").join("panel_pressure.png"), &plot)?;
    Ok(())
}

/// `dir/plots`, created if need be; the error names the folder (it may be a file).
fn make_plots_dir(dir: &Path) -> Result<(), SimError> {
    let plots = dir.join("plots");
    std::fs::create_dir_all(&plots).map_err(|e| {
        SimError::from(std::io::Error::new(
            e.kind(),
            format!("creating the folder {}: {e}", plots.display()),
        ))
    })
}

#[cfg(test)]
mod tests {
    #[test]
    fn particles_are_drawn_from_the_farthest_to_the_nearest() {
        // Heights of a sheet's particles, one pushed under and one thrown on top.
        let z = [0.0f32, -0.5, 0.0, 0.3, -0.1, 0.0];
        assert_eq!(super::far_to_near(6, &|i| z[i]), vec![1, 4, 0, 2, 5, 3]);
    }
}
