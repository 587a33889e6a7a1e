//! Level-ice simulation on coarse lattices: floating equilibrium, Newton's third law of the
//! contact, a cylinder breaking a sheet, scenario validation.
use icepd::bonds::Real;
use icepd::contact;
use icepd::scenario::Scenario;
use icepd::sim::Simulation;

fn cylinder_scenario(speed: f64, duration: f64, gap: f64) -> String {
    format!(
        r#"
title = "cylinder test"
[ice]
length_m = 6.0
width_m = 6.0
thickness_m = 0.6
layers = 3
[structure]
speed_m_per_s = {speed}
start_gap_m = {gap}
[structure.shape]
kind = "vertical_cylinder"
radius_m = 0.8
height_m = 4.0
[run]
duration_s = {duration}
snapshot_interval_s = 0.0
vtk = false
images = false
"#
    )
}

#[test]
fn floating_sheet_without_contact_stays_at_equilibrium() {
    // The cylinder starts 50 m away and moves slowly: no contact for the whole run.
    let s = Scenario::from_toml(&cylinder_scenario(0.01, 0.3, 50.0)).unwrap();
    let mut sim = Simulation::new(&s).unwrap();
    let steps = (0.3 / sim.dt) as usize;
    for _ in 0..steps {
        let f = sim.step();
        assert_eq!(f, [0.0; 3]);
    }
    let umax = sim.ice.u[2].iter().fold(0.0 as Real, |a, u| a.max(u.abs()));
    let vmax = sim.ice.v[2].iter().fold(0.0 as Real, |a, v| a.max(v.abs()));
    // Self-weight compresses a 0.6 m sheet by ~ρgh²/E ~ 1e-6 m: stays far below a millimetre.
    assert!(umax < 1e-4, "max |u_z| = {umax} m after {steps} steps");
    assert!(vmax < 1e-3, "max |v_z| = {vmax} m/s");
    assert_eq!(sim.ice.bonds_broken(), 0);
}

#[test]
fn contact_load_is_minus_the_contact_force_on_the_ice() {
    // Newton's third law for Eq. 11, frictionless and with Coulomb friction (the ice given a
    // sideways velocity so that it slides along the cylinder).
    use contact::StructureModel;
    for (model, mu) in [
        (StructureModel::Surface, 0.0),
        (StructureModel::Surface, 0.3),
        (StructureModel::Particles, 0.0),
        (StructureModel::Particles, 0.3),
    ] {
        let s = Scenario::from_toml(&cylinder_scenario(2.0, 1.0, 0.0)).unwrap();
        let mut sim = Simulation::new(&s).unwrap();
        // Move the cylinder 0.3 m into the sheet's edge and compare Eq. 11 with the ice's forces.
        let origin = sim.structure.position + glam::DVec3::new(0.3 + 0.8, 0.0, 0.0);
        for f in sim.ice.force.iter_mut() {
            f.fill(0.0);
        }
        sim.ice.v[1].fill(0.5);
        let params = contact::ContactParams {
            friction: mu,
            structure_model: model,
            ..s.contact.clone()
        };
        let sliding = contact::Sliding {
            velocity: sim.structure.velocity,
            dt: sim.dt,
        };
        let load = contact::structure_ice_with(
            &mut sim.ice,
            &sim.pos,
            &sim.structure_particles,
            Some(&sim.structure.shape),
            origin,
            sliding,
            &params,
        );
        let vol = sim.ice.lattice.volume();
        let on_ice: Vec<f64> = (0..3)
            .map(|k| sim.ice.force[k].iter().map(|f| *f as f64 * vol).sum())
            .collect();
        // The ice resists the cylinder moving in +x: the load on it points along −x.
        assert!(load[0] < -1e3, "load {load:?}");
        if mu > 0.0 {
            // Ice sliding in +y drags the cylinder along +y.
            assert!(
                load[1] > 1e-3 * load[0].abs(),
                "{model:?}, μ = {mu}: load {load:?}"
            );
        }
        for k in 0..3 {
            let scale = load[0].abs();
            assert!(
                (load[k] + on_ice[k]).abs() < 1e-5 * scale,
                "{model:?}, μ = {mu}, component {k}: load {} vs force on ice {}",
                load[k],
                on_ice[k]
            );
        }
    }
}

#[test]
fn cylinder_pushed_through_a_sheet_breaks_it_and_meets_resistance() {
    let s = Scenario::from_toml(&cylinder_scenario(2.0, 1.2, 0.05)).unwrap();
    let dir = tempdir();
    let summary = icepd::sim::run(&s, &dir, |_| {}).unwrap();
    assert!(
        summary.broken_bonds > 1000,
        "broken {}",
        summary.broken_bonds
    );
    assert!(
        summary.mean_resistance_n > 0.0,
        "mean resistance {}",
        summary.mean_resistance_n
    );
    assert!(summary.max_resistance_n > summary.mean_resistance_n);
    let csv = std::fs::read_to_string(dir.join("ice_load.csv")).unwrap();
    assert!(csv.starts_with("t_s,fx_n,fy_n,fz_n"));
    assert!(csv.lines().count() > 10);
    // A symmetric set-up: the lateral load is small against the longitudinal one.
    assert!(summary.mean_lateral_n.abs() < 0.2 * summary.mean_resistance_n);
    // The whole waterline breadth is in the ice one radius of travel after first contact,
    // 0.8 m / 2 m/s = 0.4 s; its mean is that of the CSV's resistance over the window.
    let [e0, e1] = summary.engaged_window_s.expect("engaged window");
    assert!((e0 - summary.mean_window_s[0] - 0.4).abs() < 1e-9, "{e0}");
    assert_eq!(e1, summary.mean_window_s[1]);
    let (mut sum, mut n) = (0.0, 0usize);
    for line in csv.lines().skip(1) {
        let cols: Vec<f64> = line.split(',').map(|c| c.parse().unwrap()).collect();
        if cols[0] >= e0 && cols[0] <= e1 {
            sum += -cols[1];
            n += 1;
        }
    }
    assert!(n >= 10, "{n} samples");
    let engaged = summary.mean_resistance_engaged_n.unwrap();
    assert!(
        (engaged - sum / n as f64).abs() <= 1e-9 * engaged.abs(),
        "{engaged}"
    );
    // Its standard deviation, from the same rows.
    let mut squares = 0.0;
    for line in csv.lines().skip(1) {
        let cols: Vec<f64> = line.split(',').map(|c| c.parse().unwrap()).collect();
        if cols[0] >= e0 && cols[0] <= e1 {
            squares += (-cols[1] - engaged).powi(2);
        }
    }
    let sd = (squares / (n - 1) as f64).sqrt();
    let got = summary.resistance_std_engaged_n.unwrap();
    assert!(
        sd > 0.0 && (got - sd).abs() <= 1e-9 * sd,
        "{got} against {sd}"
    );
    assert!(summary.resistance_std_n > 0.0);
    // The resistance peaks: above the window's mean, within the window, no larger than the
    // largest single-step load (each row is a mean over its interval).
    let peaks = &summary.resistance_peaks;
    assert!(peaks.count >= 1, "{peaks:?}");
    assert_eq!(peaks.threshold_n, summary.mean_resistance_n);
    for p in &peaks.largest {
        assert!(p.value_n > peaks.threshold_n && p.value_n <= summary.max_resistance_n);
        assert!(p.t_s >= summary.mean_window_s[0] && p.t_s <= summary.mean_window_s[1]);
    }
    assert!(peaks
        .largest
        .windows(2)
        .all(|w| w[0].value_n >= w[1].value_n));
}

#[test]
fn scenario_errors_name_the_key_and_range() {
    let bad = cylinder_scenario(2.0, 1.0, 0.0).replace("thickness_m = 0.6", "thickness_m = -1");
    let e = Scenario::from_toml(&bad).unwrap_err().to_string();
    assert!(e.contains("ice.thickness_m") && e.contains("-1"), "{e}");
    let bad = cylinder_scenario(2.0, 1.0, 0.0).replace("layers = 3", "layers = 1");
    let e = Scenario::from_toml(&bad).unwrap_err().to_string();
    assert!(e.contains("ice.layers") && e.contains("2..=64"), "{e}");
    let bad = cylinder_scenario(2.0, 1.0, 0.0).replace("[run]", "[run]\nbogus_key = 3");
    let e = Scenario::from_toml(&bad).unwrap_err().to_string();
    assert!(e.contains("bogus_key"), "{e}");
    let bad = cylinder_scenario(0.0, 1.0, 0.0);
    let e = Scenario::from_toml(&bad).unwrap_err().to_string();
    assert!(e.contains("speed"), "{e}");
    // Riska's midbody and bow must fit in the ship (101.1 m − 16 m).
    let bad = cylinder_scenario(2.0, 1.0, 0.0) + "[ship]\nparallel_length_m = 90.0\n";
    let e = Scenario::from_toml(&bad).unwrap_err().to_string();
    assert!(
        e.contains("ship.parallel_length_m") && e.contains("90") && e.contains("85.1"),
        "{e}"
    );
    // Lindqvist's Eq. 12 locks at μ = cos φ / sin β: for β = α = 80°, φ = atan(tan β / sin α)
    // = 80.15° and the limit is cos φ / sin β = 0.1737.
    let steep = cylinder_scenario(2.0, 1.0, 0.0)
        + "[ship]\nstem_angle_deg = 80.0\nwaterline_angle_deg = 80.0\nfriction = 0.18\n";
    let e = Scenario::from_toml(&steep).unwrap_err().to_string();
    assert!(
        e.contains("ship.friction") && e.contains("0.18") && e.contains("0.1737"),
        "{e}"
    );
    assert!(Scenario::from_toml(&steep.replace("friction = 0.18", "friction = 0.17")).is_ok());
}

fn tempdir() -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!(
        "icepd-test-{}-{:?}",
        std::process::id(),
        std::thread::current().id()
    ));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn ship_formulas_apply_to_bows_only_with_the_bow_length() {
    use icepd::empirical::{riska, RiskaInput, KNOT_MS};
    let demo = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/demo.toml"
    ))
    .unwrap();
    let s = Scenario::from_toml(&demo).unwrap();
    assert!(icepd::sim::is_ship(&s));
    // The demo's [ship] (50 × 10 m, draught 2.5 m, stem 20°) with its 8 m bow model as
    // Riska's bow length and half the ship as its midbody, in 0.75 m ice at 3 kn.
    let by_hand = riska(&RiskaInput {
        length_m: 50.0,
        breadth_m: 10.0,
        draught_m: 2.5,
        bow_length_m: 8.0,
        parallel_length_m: 25.0,
        stem_angle_deg: 20.0,
        thickness_m: 0.75,
        speed_ms: 3.0 * KNOT_MS,
    });
    assert!((icepd::sim::riska_resistance(&s) - by_hand.r_n).abs() < 1e-6);
    // Given explicitly, the midbody adds f1 B h / (2T/B + 1) per metre: 0.23 kN/m³ · 10 m ·
    // 0.75 m / 1.5 = 1.15 kN/m.
    let longer = demo.replace("[ship]\n", "[ship]\nparallel_length_m = 35.0\n");
    let longer = Scenario::from_toml(&longer).unwrap();
    let per_metre = (icepd::sim::riska_resistance(&longer) - by_hand.r_n) / 10.0;
    assert!((per_metre - 1150.0).abs() < 1e-6, "{per_metre}");
    // A ship hardly longer than its bow model: the default midbody is what the bow leaves
    // (12 m − 8 m = 4 m, not L/2 = 6 m), and the scenario stays valid.
    let short = Scenario::from_toml(&demo.replace("length_m = 50.0", "length_m = 12.0")).unwrap();
    assert_eq!(short.ship.parallel_length(&short.structure), 4.0);
    // A cylinder is not a ship.
    let cyl = Scenario::from_toml(&cylinder_scenario(2.0, 1.0, 0.05)).unwrap();
    assert!(!icepd::sim::is_ship(&cyl));
    // Without gravity Lindqvist's formula does not apply (its speed term divides by √(g h)):
    // no value rather than a non-finite one.
    let sim = Simulation::new(&s).unwrap();
    let r = sim.lindqvist_resistance().expect("the demo's ship");
    assert!(r.is_finite() && r > 0.0);
    let weightless = Scenario::from_toml(&demo.replace("gravity = 9.81", "gravity = 0.0")).unwrap();
    assert_eq!(
        Simulation::new(&weightless).unwrap().lindqvist_resistance(),
        None
    );
}

#[test]
fn fixed_edge_clearance_is_the_cylinders_distance_from_the_held_particles() {
    use icepd::scenario::Edge;
    // 6 × 6 m sheet, dx = 0.2 m (3 layers of 0.6 m), 3 held layers on x+, y−, y+: the
    // innermost held particles' centres lie on x = 5.5 m and y = ±2.5 m. The cylinder
    // (R = 0.8 m) sails along y = 0.
    let (r, face) = (0.8, 5.5);
    for (duration, reaches) in [(2.0, false), (8.0, true)] {
        let s = Scenario::from_toml(&cylinder_scenario(1.0, duration, 0.1)).unwrap();
        let sim = Simulation::new(&s).unwrap();
        let x0 = sim.structure.position.x;
        let c = sim.resolved().fixed_edge_clearance;
        let edges: Vec<Edge> = c.iter().map(|e| e.edge).collect();
        assert_eq!(edges, [Edge::XPlus, Edge::YMinus, Edge::YPlus]);
        for side in &c[1..] {
            // Nearest when the axis passes a particle column: 2.5 − R (sampled every dx, so
            // within (dx/2)² / (2 · 2.5) = 0.002 m of it).
            assert!((side.clearance_m - (2.5 - r)).abs() < 0.005, "{side:?}");
            assert_eq!(side.reached_at_s, None, "{side:?}");
            assert_eq!(side.in_contact_at_s, None, "{side:?}");
        }
        let far = &c[0];
        // The face's nearest particles sit 0.1 m off the track: the surface first touches
        // them when the axis is at face − √(R² − 0.1²).
        let touch_t = (face - (r * r - 0.01f64).sqrt() - x0) / 1.0;
        if reaches {
            let t = far
                .reached_at_s
                .expect("the cylinder reaches the x+ layers");
            // Sampled each dx of travel: within 0.2 s after the touch.
            assert!(
                t >= touch_t && t <= touch_t + 0.2 + 1e-9,
                "{t} vs {touch_t}"
            );
            assert!(far.clearance_m < 0.0, "{far:?}");
            // Within the contact range R = dx = 0.2 m: the surface passes R from the nearest
            // centres when the axis is at face − √((R + r)² − 0.1²); sampled each dx of travel, the
            // first sample within R comes at most 0.2 s after that, and before the reach.
            assert!((far.contact_range_m - 0.2).abs() < 1e-12, "{far:?}");
            let range_t = (face - ((r + 0.2) * (r + 0.2) - 0.01f64).sqrt() - x0) / 1.0;
            let tc = far.in_contact_at_s.expect("within the contact range first");
            assert!(
                tc >= range_t && tc <= range_t + 0.2 + 1e-9 && tc < t,
                "{tc} vs {range_t}, reached {t}"
            );
        } else {
            assert_eq!(far.reached_at_s, None);
            assert_eq!(far.in_contact_at_s, None);
            let end = x0 + duration;
            assert!(
                (far.clearance_m - ((face - end) - r)).abs() < 0.005,
                "{far:?}"
            );
        }
    }
    // No held layers: the listed edges hold nothing (and nothing is indexed out of range).
    let toml =
        cylinder_scenario(1.0, 2.0, 0.1).replace("layers = 3", "layers = 3\nboundary_layers = 0");
    let sim = Simulation::new(&Scenario::from_toml(&toml).unwrap()).unwrap();
    assert!(sim.resolved().fixed_edge_clearance.is_empty());
}

/// `hull_panels.csv` reads the panels at every step, not only at the rows: with a row every 7
/// steps, each row holds per size the most loaded panel of its 7 steps, those a row every
/// step writes one by one, and the summary's maxima are the same either way (the physics does
/// not depend on how often rows are written: the loads are the same to the bit).
#[test]
fn hull_panel_rows_hold_the_most_loaded_panel_since_the_previous_row() {
    let every = |n: usize| {
        let toml = cylinder_scenario(2.0, 0.3, 0.05).replace(
            "[run]",
            &format!("[run]\nload_every = {n}\npanel_sides_m = [0.5, 1.0]"),
        );
        let s = Scenario::from_toml(&toml).unwrap();
        let dir = tempdir();
        let summary = icepd::sim::run(&s, &dir, |_| {}).unwrap();
        let rows: Vec<Vec<f64>> = std::fs::read_to_string(dir.join("hull_panels.csv"))
            .unwrap()
            .lines()
            .skip(1)
            .map(|l| l.split(',').map(|c| c.parse().unwrap()).collect())
            .collect();
        (summary, rows)
    };
    let (s1, each) = every(1);
    let (s7, rows) = every(7);
    assert_eq!(s1.steps, s7.steps);
    assert_eq!(s1.max_resistance_n, s7.max_resistance_n);
    assert_eq!(rows.len(), each.len().div_ceil(7));
    let mut differs = 0;
    for (r, span) in rows.iter().zip(each.chunks(7)) {
        assert_eq!(
            r[0],
            span.last().unwrap()[0],
            "the row is written at the span's end"
        );
        for k in 0..2 {
            let at = 1 + 3 * k;
            // The first step of the span with the largest pressure, whole.
            let best = span
                .iter()
                .fold(&span[0], |b, x| if x[at] > b[at] { x } else { b });
            assert_eq!(&r[at..at + 3], &best[at..at + 3], "t = {}, size {k}", r[0]);
            if best[at] != span.last().unwrap()[at] {
                differs += 1;
            }
        }
    }
    // Sampling at the rows alone would have missed those peaks.
    println!(
        "{} rows; in {differs} (row, size) the span's peak is not at its last step",
        rows.len()
    );
    assert!(differs > 10, "{differs}");
    for (a, b) in s1.max_panel_pressures.iter().zip(&s7.max_panel_pressures) {
        assert_eq!(a.pressure_pa, b.pressure_pa, "{a:?} {b:?}");
        assert_eq!(a.force_n, b.force_n);
        assert!(b.t_s >= a.t_s && b.t_s - a.t_s < 7.0 * s1.dt_s * (1.0 + 1e-9));
    }
}

/// `hull_panels.csv` (`analysis::panels`): with a load row every step, a panel large enough to
/// hold the whole structure carries the step's whole ice load (the contact forces it reads
/// are the ones Eq. 11 sums), the small panels no more than it, and the summary's maxima are
/// the file's.
#[test]
fn hull_panels_carry_the_ice_load_and_concentrate_it_on_small_panels() {
    let toml = cylinder_scenario(2.0, 0.5, 0.05).replace(
        "[run]",
        "[run]\nload_every = 1\npanel_sides_m = [0.5, 1.0, 100.0]",
    );
    let s = Scenario::from_toml(&toml).unwrap();
    assert_eq!(s.panel_sides(), vec![0.5, 1.0, 100.0]);
    let dir = tempdir();
    let summary = icepd::sim::run(&s, &dir, |_| {}).unwrap();
    let read = |name: &str| -> Vec<Vec<f64>> {
        std::fs::read_to_string(dir.join(name))
            .unwrap()
            .lines()
            .skip(1)
            .map(|l| l.split(',').map(|c| c.parse().unwrap()).collect())
            .collect()
    };
    let loads = read("ice_load.csv");
    let panels = read("hull_panels.csv");
    assert_eq!(loads.len(), panels.len());
    let (mut in_contact, mut worst) = (0, 0.0f64);
    for (l, p) in loads.iter().zip(&panels) {
        assert_eq!(l[0], p[0], "the same times");
        let total = (l[1] * l[1] + l[2] * l[2] + l[3] * l[3]).sqrt();
        let (f05, f1, f100) = (p[2], p[5], p[8]);
        // The panels sum the same contact forces as the load, in another order.
        assert!(
            (f100 - total).abs() <= 1e-9 * total + 1e-6,
            "t = {}: the 100 m panel carries {f100} N, the load is {total} N",
            p[0]
        );
        if total > 1e3 {
            worst = worst.max((f100 - total).abs() / total);
        }
        // p = F / a² (a small panel may hold more force than the whole: the lateral loads on
        // the two sides cancel in the total).
        assert!((p[1] - f05 / 0.25).abs() <= 1e-9 * p[1].max(1.0));
        assert!((p[4] - f1).abs() <= 1e-9 * p[4].max(1.0));
        if total > 0.0 {
            in_contact += 1;
        }
    }
    println!("{in_contact} rows in contact; 100 m panel against the load: worst {worst:.2e}");
    assert!(in_contact > 100, "{in_contact} rows in contact");
    let m = &summary.max_panel_pressures;
    assert_eq!(m.len(), 3);
    let best = panels.iter().map(|p| p[1]).fold(0.0, f64::max);
    assert_eq!(m[0].pressure_pa, best);
    assert!(m[0].pressure_pa > m[1].pressure_pa && m[1].pressure_pa > m[2].pressure_pa);
    // The pressure–area power law: least squares of ln p on ln a², summed here by hand.
    let pts: Vec<(f64, f64)> = m
        .iter()
        .map(|m| ((m.side_m * m.side_m).ln(), m.pressure_pa.ln()))
        .collect();
    let n = pts.len() as f64;
    let (sx, sy) = pts.iter().fold((0.0, 0.0), |(a, b), p| (a + p.0, b + p.1));
    let sxx: f64 = pts.iter().map(|p| p.0 * p.0).sum();
    let sxy: f64 = pts.iter().map(|p| p.0 * p.1).sum();
    let k = (n * sxy - sx * sy) / (n * sxx - sx * sx);
    let c = ((sy - k * sx) / n).exp();
    let fit = summary
        .panel_pressure_area
        .expect("three panel sizes in contact");
    println!("pressure-area fit {fit:?}");
    assert!((fit.exponent - k).abs() < 1e-9, "{fit:?}, by hand {k}");
    assert!(
        (fit.pressure_at_1m2_pa / c - 1.0).abs() < 1e-9,
        "{fit:?}, by hand {c}"
    );
    assert_eq!(fit.sizes, 3);
    // The 100 m panel holds the whole structure: far below the small panels' pressure.
    assert!(fit.exponent < -0.5, "{fit:?}");
    assert!(dir.join("plots").join("panel_pressure.png").is_file());
    std::fs::remove_file(dir.join("plots").join("panel_pressure.png")).unwrap();
    let drawn = icepd::sim::replot(&dir).unwrap();
    let names: Vec<_> = drawn.iter().map(|p| p.file_name().unwrap()).collect();
    assert_eq!(
        names,
        ["ice_load.png", "ice_moment.png", "panel_pressure.png"],
        "{drawn:?}"
    );
    assert!(dir.join("plots").join("panel_pressure.png").is_file());
    // A bad panel size is refused naming the key: below two lattice spacings (0.4 m here).
    let bad = toml.replace("[0.5, 1.0, 100.0]", "[0.3]");
    let e = Scenario::from_toml(&bad).unwrap_err().to_string();
    assert!(e.contains("run.panel_sides_m") && e.contains("0.4"), "{e}");
    let e = Scenario::from_toml(&toml.replace("[0.5, 1.0, 100.0]", "[1.0, 0.5]"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("increasing"), "{e}");
}
