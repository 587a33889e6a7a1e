//! Broken ice (`[ice.floes]`): a floe field cut into the sheet before the first step floats at
//! rest, is the fragments it says, meets a structure with less resistance than level ice of the
//! same thickness, and resumes from a checkpoint to the same bits.
mod common;

use icepd::bonds::Real;
use icepd::scenario::Scenario;
use icepd::sim::{self, RunOutcome, Simulation};

/// A cylinder (R = 0.8 m) at 1 m/s into a 6 × 6 × 0.6 m sheet (3 layers, dx = 0.2 m), cut into
/// floes of mean size `floes` m (0: level ice), its track `offset` m off the centreline.
fn cylinder(floes: f64, offset: f64, duration: f64, gap: f64, speed: f64) -> Scenario {
    let field = if floes > 0.0 {
        format!("[ice.floes]\nmean_size_m = {floes}\nseed = 1\n")
    } else {
        String::new()
    };
    Scenario::from_toml(&format!(
        r#"
title = "broken ice"
{}{field}
[structure]
speed_m_per_s = {speed}
start_gap_m = {gap}
track_offset_m = {offset}
[structure.shape]
kind = "vertical_cylinder"
radius_m = 0.8
height_m = 4.0
[run]
duration_s = {duration}
snapshot_interval_s = 0.1
log_every = 2000
vtk = false
images = false
"#,
        common::COARSE_SHEET
    ))
    .unwrap()
}

fn completed(o: RunOutcome) -> sim::RunSummary {
    match o {
        RunOutcome::Completed(s) => *s,
        other => panic!("expected a completed run: {other:?}"),
    }
}

/// With the structure 50 m off, the cut field stays where it floats: the cut bonds carry no
/// force and the ice–ice contact's range is shorter than the lattice spacing, so nothing moves
/// and nothing more breaks; the fragments are the floes at every output.
#[test]
fn a_floe_field_floats_at_rest_and_is_its_floes() {
    let s = cylinder(1.5, 0.0, 0.3, 50.0, 0.01);
    let mut sim = Simulation::new(&s).unwrap();
    let field = sim.floe_field.expect("a floe field");
    assert!(field.floes >= 12 && field.floes <= 16, "{field:?}");
    assert_eq!(sim.ice.bonds_broken(), field.bonds_cut);
    for _ in 0..(0.3 / sim.dt) as usize {
        assert_eq!(sim.step(), [0.0; 3]);
    }
    let vmax = (0..3)
        .flat_map(|k| sim.ice.v[k].iter())
        .fold(0.0 as Real, |a, v| a.max(v.abs()));
    assert!(vmax < 1e-3, "max |v| = {vmax} m/s");
    assert_eq!(sim.ice.bonds_broken(), field.bonds_cut);

    let dir = common::tempdir("floes-at-rest");
    let summary = completed(common::run_until(&s, &dir, None, false));
    assert_eq!(summary.floes, Some(field));
    let csv = std::fs::read_to_string(dir.join("fragments.csv")).unwrap();
    let rows: Vec<&str> = csv.lines().skip(1).collect();
    assert!(rows.len() >= 3, "{csv}");
    for row in rows {
        let n: usize = row.split(',').nth(1).unwrap().parse().unwrap();
        assert_eq!(n, field.floes, "{row}");
    }
    let json = std::fs::read_to_string(dir.join("summary.json")).unwrap();
    assert!(json.contains("\"bonds_cut\""), "{json}");
}

/// Pushed through floes of 1.5 m the cylinder meets about half the mean resistance of the
/// level sheet (measured 12.4–17.5 kN over four seeds and tracks against 26.5–28.9 kN over
/// three tracks): the floes are pushed aside instead of broken.
#[test]
fn a_structure_meets_less_resistance_in_broken_ice_than_in_level_ice() {
    let (level, broken) = (
        common::tempdir("floes-level"),
        common::tempdir("floes-broken"),
    );
    let l = completed(common::run_until(
        &cylinder(0.0, 0.0, 2.5, 0.05, 1.0),
        &level,
        None,
        false,
    ));
    let b = completed(common::run_until(
        &cylinder(1.5, 0.0, 2.5, 0.05, 1.0),
        &broken,
        None,
        false,
    ));
    eprintln!(
        "level {} N, broken {} N",
        l.mean_resistance_n, b.mean_resistance_n
    );
    assert!(l.mean_resistance_n > 0.0 && b.mean_resistance_n > 0.0);
    assert!(
        b.mean_resistance_n < 0.8 * l.mean_resistance_n,
        "broken {} N against level {} N",
        b.mean_resistance_n,
        l.mean_resistance_n
    );
    assert!(l.floes.is_none() && b.floes.is_some());
}

/// Interrupted twice and resumed, a run in broken ice writes what an uninterrupted one does:
/// the field is cut again when the run is rebuilt, and the checkpoint's bonds replace it.
#[test]
fn a_run_in_broken_ice_resumes_to_the_same_bits() {
    let s = cylinder(1.5, 0.0, 0.6, 0.05, 1.0);
    let (whole, parts) = (
        common::tempdir("floes-whole"),
        common::tempdir("floes-parts"),
    );
    let (a, b) = common::assert_resumes_to_the_same_bits(
        &s,
        &whole,
        &parts,
        &[3_000, 6_000],
        &["ice_load.csv", "fragments.csv", "energy.csv"],
    );
    assert_eq!(a.broken_bonds, b.broken_bonds);
    assert_eq!(a.floes, b.floes);
}
