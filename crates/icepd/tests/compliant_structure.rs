//! A compliant structure (`[structure.mount]`): a cylinder on a spring and a damper pushed
//! through a coarse sheet. Its mean offset is the mean load over the stiffness, the mount's
//! energy balances, a stiff mount is the rigid structure, and a run with a mount resumes from
//! its checkpoint to the same bits.
mod common;

use icepd::scenario::Scenario;
use icepd::sim::{self, RunOutcome};
use std::path::Path;

/// A 0.5 m cylinder at `speed` into a 4 × 4 × 0.3 m sheet (3 layers, dx = 0.1 m), with
/// friction and without a crushing cap (so the ice fails at the contact and the load
/// fluctuates), on the mount `mount` (a TOML table body; empty: rigid).
fn scenario(speed: f64, duration: f64, mount: &str) -> Scenario {
    // Log lines (where a stop request is seen) every 500 steps.
    let mount = if mount.is_empty() {
        String::new()
    } else {
        format!("[structure.mount]\n{mount}\n")
    };
    Scenario::from_toml(&format!(
        r#"
[ice]
length_m = 4.0
width_m = 4.0
thickness_m = 0.3
layers = 3
fixed_edges = ["x+", "y-", "y+"]

[water]
drag_coefficient = 1.0

[contact]
friction = 0.15

[structure]
speed_m_per_s = {speed}
start_gap_m = 0.02

[structure.shape]
kind = "vertical_cylinder"
radius_m = 0.5
height_m = 2.0

{mount}
[run]
duration_s = {duration}
load_every = 10
snapshot_interval_s = 0.0
log_every = 500
vtk = false
images = false
"#
    ))
    .unwrap()
}

/// The rows of `ice_load.csv`, each as numbers, and its header.
fn rows(dir: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(dir.join("ice_load.csv")).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(|c| c.parse().unwrap()).collect())
        .collect();
    (header, rows)
}

fn completed(outcome: RunOutcome) -> Box<sim::RunSummary> {
    match outcome {
        RunOutcome::Completed(s) => s,
        other => panic!("the run did not complete: {other:?}"),
    }
}

/// A soft mount (4 Hz, 12.5 t: k = 7.9·10⁶ N/m) backs away from the ice. Averaged over the
/// motion, m ẍ + c ẋ + k x = F gives k x̄ = F̄ − (m Δv + c Δx)/T, so the mean offset is the
/// mean load over the stiffness to within what the ends of the window leave.
#[test]
fn the_mean_offset_is_the_mean_load_over_the_stiffness_and_the_energy_balances() {
    let (mass, f_n, zeta) = (1.25e4, 4.0, 0.05);
    let s = scenario(
        1.0,
        0.6,
        &format!("mass_kg = {mass}\nnatural_frequency_hz = {f_n}\ndamping_ratio = {zeta}"),
    );
    let dir = common::tempdir("compliant-mean");
    let summary = completed(common::run_until(&s, &dir, None, false));
    let m = summary.mount.as_ref().expect("a mount summary");
    let k = mass * (std::f64::consts::TAU * f_n).powi(2);
    assert!((m.stiffness_n_per_m / k - 1.0).abs() < 1e-12);
    println!(
        "mean load {:.1} N, mean offset {:.4e} m, F/k {:.4e} m, sd {:.3e} m, max {:.3e} m; \
         dominant {:?} Hz, load {:?} Hz; work {:.3} J, rest {:.3e} J",
        -summary.mean_resistance_n,
        m.mean_x_m,
        m.static_x_m,
        m.std_x_m,
        m.max_abs_x_m,
        m.dominant_frequency_x_hz,
        m.load_frequency_hz,
        m.ice_work_j,
        m.remainder_j
    );
    // The ice pushes the cylinder back (−x), by millimetres to centimetres.
    assert!(
        summary.mean_resistance_n > 1e3,
        "{}",
        summary.mean_resistance_n
    );
    assert!(m.mean_x_m < -1e-4, "mean offset {} m", m.mean_x_m);
    assert!(m.max_abs_x_m > m.mean_x_m.abs());
    assert_eq!((m.mean_y_m, m.max_abs_y_m), (0.0, 0.0), "y is not free");

    // The identity from the rows: the window's first and last rows give Δx and Δv.
    let (header, rows) = rows(&dir);
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let (t, x, vx) = (col("t_s"), col("mount_x_m"), col("mount_vx_m_per_s"));
    let [w0, w1] = summary.mean_window_s;
    let window: Vec<&Vec<f64>> = rows.iter().filter(|r| r[t] >= w0 && r[t] <= w1).collect();
    let (first, last) = (window[0], window[window.len() - 1]);
    let span = last[t] - first[t];
    let c = m.damping_n_s_per_m;
    let ends = (mass * (last[vx] - first[vx]) + c * (last[x] - first[x])) / span / k;
    let residual = m.mean_x_m - m.static_x_m;
    println!("k x̄ − F̄ over k: {residual:.4e} m; the ends' term {ends:.4e} m");
    // Rows sample the offset at one step and the load over 10: allow 1% of the mean.
    assert!(
        (residual + ends).abs() < 0.01 * m.static_x_m.abs(),
        "mean offset {} m, F̄/k {} m, ends {ends} m",
        m.mean_x_m,
        m.static_x_m
    );
    // The ice's work on the mount is in the mass, the spring and the damper.
    assert!(m.ice_work_j > 0.0);
    assert!(m.damping_j > 0.0);
    assert!(
        m.remainder_j.abs() < 1e-3 * m.ice_work_j,
        "rest {} J of {} J",
        m.remainder_j,
        m.ice_work_j
    );
    // The offsets of the CSV are those of the structure's position column.
    let sx = col("structure_x_m");
    let x0 = rows[0][sx] - rows[0][x] - rows[0][t];
    for r in &rows {
        assert!(
            (r[sx] - r[x] - r[t] - x0).abs() < 1e-9,
            "row at {} s: the structure's x is the carriage's plus the offset",
            r[t]
        );
    }
    assert!(dir.join("plots/mount.png").is_file());
}

/// A mount a thousand times stiffer than the contact can move (100 Hz, 10⁶ t) is the rigid
/// structure: the same loads up to the first broken bonds.
#[test]
fn a_stiff_mount_is_the_rigid_structure() {
    let rigid = scenario(0.5, 0.2, "");
    let stiff = scenario(
        0.5,
        0.2,
        "mass_kg = 1.0e9\nnatural_frequency_hz = 100.0\ndamping_ratio = 0.0",
    );
    let (dr, ds) = (
        common::tempdir("compliant-rigid"),
        common::tempdir("compliant-stiff"),
    );
    let (a, b) = (
        completed(common::run_until(&rigid, &dr, None, false)),
        completed(common::run_until(&stiff, &ds, None, false)),
    );
    assert_eq!(a.dt_s, b.dt_s, "100 Hz does not limit this time step");
    let (_, ra) = rows(&dr);
    let (_, rb) = rows(&ds);
    assert_eq!(ra.len(), rb.len());
    // Rows before the first broken bond (column 6), with a load.
    let mut compared = 0;
    for (p, q) in ra.iter().zip(&rb) {
        if p[6] > 0.0 || q[6] > 0.0 {
            break;
        }
        if p[1] == 0.0 {
            continue;
        }
        compared += 1;
        assert!(
            (p[1] / q[1] - 1.0).abs() < 1e-3,
            "t = {} s: rigid {} N, stiff mount {} N",
            p[0],
            p[1],
            q[1]
        );
    }
    println!(
        "{compared} loaded rows before the first break agree; means {:.1} and {:.1} N",
        a.mean_resistance_n, b.mean_resistance_n
    );
    assert!(compared >= 3, "only {compared} rows compared");
    let m = b.mount.as_ref().unwrap();
    assert!(
        m.max_abs_x_m < 1e-6,
        "the stiff mount moved {} m",
        m.max_abs_x_m
    );
    assert!(a.mount.is_none());
}

/// Interrupted twice and resumed, a run with a mount writes what an uninterrupted one does.
#[test]
fn a_run_on_a_mount_resumes_to_the_same_bits() {
    let s = scenario(
        0.5,
        0.3,
        "mass_kg = 5.0e3\nnatural_frequency_hz = 2.0\ndamping_ratio = 0.05\ndirections = [\"x\", \"y\"]",
    );
    let (whole, parts) = (
        common::tempdir("compliant-whole"),
        common::tempdir("compliant-parts"),
    );
    let (a, b) = common::assert_resumes_to_the_same_bits(
        &s,
        &whole,
        &parts,
        &[3_000, 6_000],
        &["ice_load.csv", "energy.csv", "hull_panels.csv"],
    );
    let (ma, mb) = (a.mount.unwrap(), b.mount.unwrap());
    assert_eq!(ma.mean_x_m.to_bits(), mb.mean_x_m.to_bits());
    assert_eq!(ma.ice_work_j.to_bits(), mb.ice_work_j.to_bits());
    assert_eq!(ma.max_abs_y_m.to_bits(), mb.max_abs_y_m.to_bits());
    assert!(ma.max_abs_x_m > 0.0);
}
