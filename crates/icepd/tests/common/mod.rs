//! Set-ups shared by the hull-contact and energy-budget tests (not every test binary that
//! includes this module uses each).
#![allow(dead_code)]
use glam::DVec3;
use icepd::bodies::{Geometry, Shape, VerticalCylinder, VerticalCylinderConfig};
use icepd::bonds::{PdBody, SurfaceCorrection};
use icepd::contact::StructureParticles;
use icepd::lattice::{Lattice, PartialVolume};
use icepd::material::Pmb;
use icepd::scenario::Scenario;
use icepd::sim::{self, EnergyBudget, RunOptions, RunOutcome, Simulation};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

/// A fresh, empty folder under the system's temporary one, named by `name` and the process.
pub fn tempdir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("icepd-test-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Runs `s` into `dir` (resuming its checkpoint if `resume`) until the progress report passes
/// step `stop_at`, then asks the run to stop, as Ctrl-C does.
pub fn run_until(s: &Scenario, dir: &Path, stop_at: Option<u64>, resume: bool) -> RunOutcome {
    let stop = AtomicBool::new(false);
    let opts = RunOptions {
        resume,
        stop: Some(&stop),
        ..Default::default()
    };
    sim::run_with(s, dir, &opts, |p| {
        if stop_at.is_some_and(|k| p.step >= k) {
            stop.store(true, Ordering::SeqCst);
        }
    })
    .unwrap()
}

/// Runs `s` whole into `whole`, and into `parts` stopped at each of `stops` and resumed, then
/// checks that `files` are byte for byte the same; returns the two runs' summaries.
pub fn assert_resumes_to_the_same_bits(
    s: &Scenario,
    whole: &Path,
    parts: &Path,
    stops: &[u64],
    files: &[&str],
) -> (Box<sim::RunSummary>, Box<sim::RunSummary>) {
    let done = |o: RunOutcome| match o {
        RunOutcome::Completed(s) => s,
        other => panic!("expected a completed run: {other:?}"),
    };
    let a = done(run_until(s, whole, None, false));
    let mut resume = false;
    for &stop in stops {
        match run_until(s, parts, Some(stop), resume) {
            RunOutcome::Interrupted { .. } => {}
            other => panic!("expected a stop at step {stop}: {other:?}"),
        }
        resume = true;
    }
    let b = done(run_until(s, parts, None, true));
    for file in files {
        assert!(
            std::fs::read(whole.join(file)).unwrap() == std::fs::read(parts.join(file)).unwrap(),
            "{file} differs after the resumes"
        );
    }
    (a, b)
}

/// The coarse test sheet, as a scenario's `[ice]` table: 6 m × 6 m × 0.6 m in 3 layers
/// (dx = 0.2 m).
pub const COARSE_SHEET: &str = "[ice]
length_m = 6.0
width_m = 6.0
thickness_m = 0.6
layers = 3
";

/// The `[structure]` of a scenario that tests a floating sheet on its own: a cylinder parked
/// 50 m off, which never reaches the ice.
pub const PARKED_CYLINDER: &str = r#"[structure]
speed_m_per_s = 0.01
start_gap_m = 50.0
[structure.shape]
kind = "vertical_cylinder"
radius_m = 0.5
height_m = 3.0
"#;

/// A vertical cylinder of radius 2 m and height 4 m, its surface particles at spacing dx/2
/// (each standing for spacing² × dx, as in the scenarios), and a one-particle ice body of
/// spacing dx.
pub fn cylinder_rig(dx: f64) -> (Shape, StructureParticles, PdBody) {
    let shape = Shape::VerticalCylinder(
        VerticalCylinder::new(&VerticalCylinderConfig {
            radius_m: 2.0,
            height_m: 4.0,
            waterline_z_m: None,
        })
        .unwrap(),
    );
    let s = 0.5 * dx;
    let pts = shape.surface_points(s);
    let nrm: Vec<DVec3> = pts.iter().map(|p| shape.outward_normal(*p)).collect();
    let sp = StructureParticles::new(pts, nrm, s * s * dx, dx);
    let body = PdBody::new(
        Lattice::new([1, 1, 1], dx, [0.0; 3]),
        Pmb::paper_ice(3.015 * dx),
        PartialVolume::Off,
        SurfaceCorrection::Off,
    );
    (shape, sp, body)
}

/// Steps `s` through its duration, summing the structure's work, and returns the budget.
pub fn run_budget(s: &Scenario) -> (Simulation, EnergyBudget) {
    let mut sim = Simulation::new(s).unwrap();
    let v: DVec3 = sim.structure.velocity;
    let steps = (s.run.duration_s / sim.dt) as usize;
    let mut work = 0.0;
    for _ in 0..steps {
        let f = sim.step();
        work -= (f[0] * v.x + f[1] * v.y + f[2] * v.z) * sim.dt;
    }
    let b = sim.energy_budget(work);
    (sim, b)
}

/// A vertical cylinder (R = 0.8 m) pushed at 2 m/s through a 5 × 5 × 0.6 m sheet for 0.5 s,
/// with the TOML tables `tables` and the extra `[run]` keys `run`.
pub fn budget_cylinder(tables: &str, run: &str) -> Scenario {
    Scenario::from_toml(&format!(
        r#"
title = "energy budget"
[ice]
length_m = 5.0
width_m = 5.0
thickness_m = 0.6
layers = 3
[structure]
speed_m_per_s = 2.0
start_gap_m = 0.0
[structure.shape]
kind = "vertical_cylinder"
radius_m = 0.8
height_m = 4.0
{tables}
[run]
duration_s = 0.5
snapshot_interval_s = 0.0
vtk = false
images = false
{run}"#
    ))
    .unwrap()
}
