//! Regression: a nearest-neighbour bond that failed in compression was handed to an ice–ice
//! contact (Eq. 10, R = 2 r_sh = dx) already compressed by s0c·dx. The contact is c_sh/R =
//! 5c/dx stiff against the bond's c/dx, so the pair's force jumped fivefold at failure and the
//! pair flew apart with energy no one paid for; with c_sh = 25c the 12 m proxy of paper 5.1
//! (`docs/results/diagnostics/p51s-csh25.toml`) blew up at first contact at 80% and at 60%
//! of the stable step alike (bonds broke over the whole sheet within 0.05 s, before the hull
//! had done 300 J of work). The contact now starts at dx (1 − s0c), where the bond stops: failure releases the
//! bond's energy and never adds any.

use icepd::bonds::{Kernel, KernelContact, PdBody, Real, SurfaceCorrection};
use icepd::contact::{ice_ice_range, ContactParams, IceContact};
use icepd::lattice::{Lattice, PartialVolume};
use icepd::material::Pmb;

const DX: f64 = 0.125;

/// Force density on particle 0 of a bonded pair along x compressed by `strain`·dx, after one
/// bond evaluation (which breaks the bond beyond s0c) and the ice–ice contact; and whether the
/// bond is still intact.
fn pair_force(strain: f64, params: &ContactParams, in_kernel: bool) -> (f64, bool) {
    let l = Lattice::new([2, 1, 1], DX, [0.0; 3]);
    let mut body = PdBody::new(
        l.clone(),
        Pmb::paper_ice(3.015 * DX),
        PartialVolume::Off,
        SurfaceCorrection::Off,
    );
    if in_kernel {
        body.set_kernel(Kernel::Avx512);
        let k_sh = params.stiffness_factor * body.micro_modulus * DX * DX * DX;
        let range = ice_ice_range(params, DX, body.pmb.s0_compression);
        assert!(body.set_kernel_contact(Some(KernelContact { k_sh, range })));
    }
    body.u[0][1] = (-strain * DX) as Real;
    let pos: [Vec<Real>; 3] = std::array::from_fn(|k| {
        (0..2)
            .map(|i| l.position(i)[k] as Real + body.u[k][i])
            .collect()
    });
    let mut contact = IceContact::new(2);
    // Two evaluations: the first breaks the bond (it carries no force from that step on), the
    // second is the state the integrator sees from then on.
    for _ in 0..2 {
        body.compute_bond_forces();
        contact.apply(&mut body, &pos, params, None, 1e-4);
    }
    let intact = body.bond_between(0, 1) == Some(true);
    (body.force[0][0] as f64, intact)
}

fn check(params: &ContactParams, in_kernel: bool) {
    let s0c = Pmb::paper_ice(1.0).s0_compression;
    let (before, intact) = pair_force(0.99 * s0c, params, in_kernel);
    assert!(intact, "the bond holds at 0.99 s0c");
    // Compression pushes particle 0 towards −x.
    assert!(before < 0.0, "bond force {before}");
    let (after, intact) = pair_force(1.01 * s0c, params, in_kernel);
    assert!(!intact, "the bond fails beyond s0c");
    assert!(
        after.abs() <= before.abs(),
        "c_sh = {}c, kernel {in_kernel}: {after:.4e} N/m³ after failure against {before:.4e} before: the contact created energy",
        params.stiffness_factor
    );
    // Deeper, the broken pair is held apart by Eq. 10 from the new range on.
    let strain = 0.05;
    let (deep, intact) = pair_force(strain, params, in_kernel);
    assert!(!intact);
    let pmb = Pmb::paper_ice(3.015 * DX);
    let range = ice_ice_range(params, DX, pmb.s0_compression);
    let c_sh = params.stiffness_factor * pmb.micro_modulus();
    let expected = -c_sh * (1.0 - (1.0 - strain) * DX / range) * DX.powi(3);
    assert!(
        (deep - expected).abs() <= 1e-5 * expected.abs(),
        "{deep:.6e} against Eq. 10's {expected:.6e}"
    );
}

#[test]
fn a_bond_failing_in_compression_hands_over_to_the_contact_without_a_jump() {
    for factor in [5.0, 25.0] {
        let params = ContactParams {
            stiffness_factor: factor,
            ..ContactParams::default()
        };
        check(&params, false);
        if Kernel::Avx512.is_available() {
            check(&params, true);
        }
    }
}

#[test]
fn the_ice_ice_range_is_eq10s_unless_that_reaches_past_compressive_failure() {
    let p = ContactParams::default();
    // r_sh = dx/2: capped at dx (1 − s0c).
    assert_eq!(ice_ice_range(&p, 0.1, 0.003133), 0.1 * (1.0 - 0.003133));
    // A shorter r_sh is kept.
    let short = ContactParams {
        radius_factor: 0.4,
        ..p.clone()
    };
    assert!((ice_ice_range(&short, 0.1, 0.003133) - 0.08).abs() < 1e-15);
    // Bonds that cannot fail in compression leave Eq. 10's range.
    assert_eq!(ice_ice_range(&p, 0.1, f64::INFINITY), 0.1);
    assert_eq!(ice_ice_range(&p, 0.1, 1.0), 0.1);
}

/// A cylinder pushed into a sheet with c_sh = 25c: the ice's kinetic and elastic energy can
/// only come from the structure's work (gravity, buoyancy and contact store energy; fracture,
/// drag, friction and the hull's rebound limit take it away). Before the fix each bond that
/// failed in compression added 24× its stored energy, and the ice gained energy no one did
/// work for. As published, and with icepd's full model (corrections, hydrostatic sheet, drag,
/// crushing cap, friction).
#[test]
fn ice_gains_no_more_energy_than_the_structure_does_work() {
    let full = r#"
surface_correction = "energy-bending"
partial_volume = "linear"
[water]
drag_coefficient = 1.0
buoyancy = "hydrostatic"
[contact]
stiffness_factor = 25.0
crushing_pressure_pa = 1.0e6
friction = 0.15
"#;
    let published = "[contact]\nstiffness_factor = 25.0\n";
    // The crushing cap keeps the hull from failing bonds in 0.4 s; the sheet is loaded all
    // the same.
    for (extra, must_break) in [(published, true), (full, false)] {
        energy_bound(extra, must_break);
    }
}

fn energy_bound(extra: &str, must_break: bool) {
    use icepd::scenario::Scenario;
    use icepd::sim::Simulation;
    let toml = format!(
        r#"
title = "cylinder, stiff contact"
[ice]
length_m = 6.0
width_m = 6.0
thickness_m = 0.6
layers = 3
{extra}
[structure]
speed_m_per_s = 2.0
start_gap_m = 0.02
[structure.shape]
kind = "vertical_cylinder"
radius_m = 0.8
height_m = 4.0
[run]
duration_s = 0.4
snapshot_interval_s = 0.0
vtk = false
images = false
"#
    );
    let s = Scenario::from_toml(&toml).unwrap();
    let mut sim = Simulation::new(&s).unwrap();
    let e0 = sim.ice.kinetic_energy() + sim.ice.elastic_energy();
    let v = sim.structure.velocity;
    let steps = (0.4 / sim.dt) as usize;
    let mut work = 0.0;
    let mut worst = f64::NEG_INFINITY;
    for step in 1..=steps {
        let f = sim.step();
        // The load F is the ice's force on the structure: the structure does −F·v on the ice.
        work -= (f[0] * v.x + f[1] * v.y + f[2] * v.z) * sim.dt;
        if step % 50 == 0 || step == steps {
            let e = sim.ice.kinetic_energy() + sim.ice.elastic_energy() - e0;
            worst = worst.max(e - work);
            assert!(
                e <= 1.02 * work + 1.0,
                "t = {:.3} s: the ice gained {e:.4e} J, the structure did {work:.4e} J of work ({} bonds broken)",
                sim.time,
                sim.ice.bonds_broken()
            );
        }
    }
    if must_break {
        assert!(sim.ice.bonds_broken() > 100, "the sheet must break");
    }
    assert!(work > 100.0, "work {work} J");
    println!(
        "work {work:.4e} J, worst excess {worst:.4e} J, {} bonds broken",
        sim.ice.bonds_broken()
    );
}
