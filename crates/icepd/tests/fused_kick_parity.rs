//! Parity of the two ways of stepping: `Simulation::step` (each step complete) and
//! `step_deferring_kick` (each step's last half kick done in the next step's first pass, as
//! `icepd run` steps) must give the same state bit for bit, whenever the pending kick is
//! finished. The case has every force that reads velocities: a bow breaking a sheet with
//! fixed edges, hull friction, the crushing cap, water drag, damping and the hydrostatic
//! buoyancy.

use icepd::scenario::Scenario;
use icepd::sim::Simulation;

const SCENARIO: &str = r#"
title = "fused kick parity"
[ice]
length_m = 6.0
width_m = 5.0
thickness_m = 0.5
layers = 2
surface_correction = "energy-bending"
partial_volume = "linear"
[water]
drag_coefficient = 1.0
damping_per_s = 0.5
buoyancy = "hydrostatic"
[structure]
speed_m_per_s = 4.0
start_gap_m = 0.02
[structure.shape]
kind = "ship_bow"
length_m = 3.0
breadth_m = 2.4
depth_m = 2.0
draught_m = 1.0
stem_angle_deg = 25.0
waterline_angle_deg = 25.0
[contact]
friction = 0.15
crushing_pressure_pa = 1.0e6
[run]
duration_s = 1.0
snapshot_interval_s = 0.0
vtk = false
images = false
"#;

fn bits(v: &[icepd::bonds::Real]) -> Vec<u64> {
    v.iter().map(|x| f64::from(*x).to_bits()).collect()
}

fn assert_same(a: &Simulation, b: &Simulation, when: &str) {
    assert!(!a.kick_pending() && !b.kick_pending());
    for k in 0..3 {
        assert!(
            bits(&a.ice.u[k]) == bits(&b.ice.u[k]),
            "{when}: u[{k}] differs"
        );
        assert!(
            bits(&a.ice.v[k]) == bits(&b.ice.v[k]),
            "{when}: v[{k}] differs"
        );
        assert!(
            bits(&a.pos[k]) == bits(&b.pos[k]),
            "{when}: positions[{k}] differ"
        );
    }
    assert_eq!(a.ice.bonds_broken(), b.ice.bonds_broken(), "{when}");
    assert_eq!(a.time.to_bits(), b.time.to_bits(), "{when}");
}

#[test]
fn deferred_kick_gives_the_same_state_bit_for_bit() {
    let s = Scenario::from_toml(SCENARIO).unwrap();
    let mut whole = Simulation::new(&s).unwrap();
    let mut deferred = Simulation::new(&s).unwrap();
    let steps = 8000;
    // Finish the pending kick at irregular steps (as the run loop does at its rows, logs,
    // snapshots and checkpoints), and compare there.
    let mut next_sync = 1;
    for k in 1..=steps {
        let fa = whole.step();
        let fb = deferred.step_deferring_kick();
        assert!(deferred.kick_pending());
        assert_eq!(
            fa.map(f64::to_bits),
            fb.map(f64::to_bits),
            "load at step {k}"
        );
        if k == next_sync || k == steps {
            deferred.finish_kick();
            assert_same(&whole, &deferred, &format!("step {k}"));
            next_sync += 1 + (k * 7919) % 997;
        }
    }
    // The bow broke the sheet: the comparison covered contact, fracture and fragments.
    assert!(
        whole.ice.bonds_broken() > 100,
        "{} broken",
        whole.ice.bonds_broken()
    );
    // A second finish does nothing.
    deferred.finish_kick();
    assert_same(&whole, &deferred, "after a second finish");
}
