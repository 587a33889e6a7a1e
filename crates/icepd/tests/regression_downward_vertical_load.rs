//! Regression: `summary.json` gave only `max_vertical_n`, the largest upward load, which reads
//! 0 on an upward-breaking cone: the ice it bends up pushes the cone down, and that extreme was
//! only in `ice_load.csv`. `min_vertical_n` is the most downward load of a step, carried across
//! an interruption by the checkpoint (format 7).
mod common;
use common::{run_until as run, tempdir};
use icepd::scenario::Scenario;
use icepd::sim::{RunOutcome, RunSummary};
use std::path::Path;

/// A 45° cone, 4 m at the waterline, pushed into a 4 × 6 m sheet of 0.5 m ice at 0.5 m/s.
fn cone() -> Scenario {
    Scenario::from_toml(
        r#"
[ice]
length_m = 4.0
width_m = 6.0
thickness_m = 0.5
layers = 2
[water]
buoyancy = "hydrostatic"
[structure]
speed_m_per_s = 0.5
start_gap_m = 0.05
[structure.shape]
kind = "cone"
base_radius_m = 4.0
top_radius_m = 0.5
height_m = 3.5
waterline_z_m = 2.0
[run]
duration_s = 1.6
load_every = 20
images = false
"#,
    )
    .unwrap()
}

fn completed(o: RunOutcome) -> RunSummary {
    match o {
        RunOutcome::Completed(s) => *s,
        _ => panic!("the run completes"),
    }
}

/// The vertical load column of `ice_load.csv` (each row the mean over `run.load_every` steps).
fn fz_rows(dir: &Path) -> Vec<f64> {
    let text = std::fs::read_to_string(dir.join("ice_load.csv")).unwrap();
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let k = head.iter().position(|c| *c == "fz_n").unwrap();
    lines
        .map(|l| l.split(',').nth(k).unwrap().parse().unwrap())
        .collect()
}

#[test]
fn an_upward_breaking_cone_reports_its_downward_load() {
    let s = cone();
    let whole = tempdir("downward-whole");
    let full = completed(run(&s, &whole, None, false));
    let rows = fz_rows(&whole);
    let lowest_row = rows.iter().copied().fold(f64::INFINITY, f64::min);
    // The cone lifts the ice: its load points down, by kilonewtons at this size.
    assert!(lowest_row < -1e3, "lowest row {lowest_row} N");
    assert_eq!(full.max_vertical_n, 0.0, "no upward load on this cone");
    // A row is a mean of steps, so no row is below the lowest step.
    assert!(
        full.min_vertical_n <= lowest_row,
        "min_vertical_n {} N, lowest row {lowest_row} N",
        full.min_vertical_n
    );
    assert!(
        full.min_vertical_n > 3.0 * lowest_row,
        "min_vertical_n {} N against rows of {lowest_row} N",
        full.min_vertical_n
    );

    // Interrupted after the first contact and resumed: the same extreme.
    let parts = tempdir("downward-parts");
    let stop_at = (0.75 * full.steps as f64) as u64;
    assert!(matches!(
        run(&s, &parts, Some(stop_at), false),
        RunOutcome::Interrupted { .. }
    ));
    let resumed = completed(run(&s, &parts, None, true));
    assert_eq!(resumed.min_vertical_n, full.min_vertical_n);
    assert_eq!(resumed.max_vertical_n, full.max_vertical_n);
}
