//! A whole run gives the same results on any number of threads: the kernel and the ice–ice
//! contact have their own bitwise tests (`kernel.rs`, `ice_contact.rs`); this one runs every
//! part of a step together — bow contact with friction and the crushing cap, the water's
//! forces (hydrostatic sheet, drag, added mass), ice–ice contact, fracture, the energy
//! tallies, hull panels and fragments — and compares every file the run writes.
mod common;

use icepd::scenario::Scenario;
use icepd::sim::{self, RunOptions, RunOutcome};
use std::path::Path;

/// A coarse bow into 0.6 m ice with the full model, long enough to break the sheet
/// (each particle model of the hull in turn), rigid or on the mount `mount` (a TOML table
/// body).
fn scenario(structure_model: &str, mount: &str) -> Scenario {
    let mount = if mount.is_empty() {
        String::new()
    } else {
        format!("[structure.mount]\n{mount}\n")
    };
    let text = format!(
        r#"
[ice]
length_m = 6.0
width_m = 8.0
thickness_m = 0.6
layers = 3
surface_correction = "energy-bending"
partial_volume = "linear"
fixed_edges = ["x+", "y-", "y+"]

[water]
drag_coefficient = 1.0
buoyancy = "hydrostatic"
added_mass_factor = 1.0

[contact]
crushing_pressure_pa = 1.0e6
friction = 0.15
structure_model = "{structure_model}"

[structure]
speed_m_per_s = 3.0
start_gap_m = 0.05

[structure.shape]
kind = "ship_bow"
length_m = 5.0
breadth_m = 5.0
depth_m = 3.0
draught_m = 1.8
stem_angle_deg = 20.0
waterline_angle_deg = 20.0

{mount}
[run]
duration_s = 0.6
load_every = 10
snapshot_interval_s = 0.3
log_every = 100000
vtk = false
images = false
"#
    );
    Scenario::from_toml(&text).unwrap()
}

/// Runs `s` into `dir` on a pool of `threads` threads.
fn run_on(s: &Scenario, dir: &Path, threads: usize) {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(|| {
            assert_eq!(rayon::current_num_threads(), threads);
            match sim::run_with(s, dir, &RunOptions::default(), |_| {}).unwrap() {
                RunOutcome::Completed(_) => {}
                other => panic!("the run did not complete: {other:?}"),
            }
        });
}

/// `summary.json` without what depends on the machine and the moment (wall time, memory,
/// threads, the time per part of a step).
fn physics_summary(dir: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(dir.join("summary.json")).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let obj = v.as_object_mut().unwrap();
    obj.retain(|k, _| {
        !(k.contains("wall")
            || k.contains("memory")
            || k.contains("thread")
            || k == "timings"
            || k == "ms_per_step")
    });
    v
}

/// Runs the scenario on 1 thread and on each of `others`, and compares what they wrote.
fn assert_runs_agree(structure_model: &str, mount: &str, others: &[usize]) {
    let s = scenario(structure_model, mount);
    let root = common::tempdir(&format!(
        "thread-parity-{structure_model}-{}",
        mount.is_empty()
    ));
    let one = root.join("1");
    run_on(&s, &one, 1);
    let others: Vec<_> = others
        .iter()
        .map(|&n| {
            let d = root.join(n.to_string());
            run_on(&s, &d, n);
            d
        })
        .collect();

    let summary = physics_summary(&one);
    let broken = summary["broken_bonds"].as_u64().unwrap();
    let mean = summary["mean_resistance_n"].as_f64().unwrap();
    println!("{structure_model}: mean resistance {mean:.1} N, {broken} broken bonds");
    // The comparison is only worth something if the run broke ice and loaded the hull.
    assert!(broken > 100, "{structure_model}: only {broken} bonds broke");
    assert!(mean > 0.0, "{structure_model}: mean resistance {mean} N");

    for other in &others {
        for file in [
            "ice_load.csv",
            "fragments.csv",
            "energy.csv",
            "hull_panels.csv",
        ] {
            let (a, b) = (
                std::fs::read(one.join(file)).unwrap(),
                std::fs::read(other.join(file)).unwrap(),
            );
            assert!(!a.is_empty(), "{file} is empty");
            assert!(
                a == b,
                "{structure_model}: {file} differs between 1 thread and {}",
                other.display()
            );
        }
        assert_eq!(
            summary,
            physics_summary(other),
            "{structure_model}: summary.json differs between 1 thread and {}",
            other.display()
        );
    }
    let _ = std::fs::remove_dir_all(&root);
}

/// The exact-surface hull, on a mount free in x and y (the rigid path is the mount's with
/// the offset left out, `docs/model.md`).
#[test]
fn a_full_model_bow_run_on_a_mount_is_bitwise_the_same_on_1_and_3_threads() {
    assert_runs_agree(
        "surface",
        "mass_kg = 2.0e4\nnatural_frequency_hz = 3.0\ndamping_ratio = 0.02\ndirections = [\"x\", \"y\"]",
        &[3],
    );
}

#[test]
fn a_rigid_particle_hull_run_is_bitwise_the_same_on_1_and_3_threads() {
    assert_runs_agree("particles", "", &[3]);
}
