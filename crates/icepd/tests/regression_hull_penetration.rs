//! Regression: structure particles repelled ice along the pair vector, so an ice particle lying
//! in the single layer of hull particles felt no normal force and ice pushed hard enough
//! passed through the hull (seen in the paper-4.2 run: ice inside the bow). The repulsion now
//! acts along the hull's outward normal, and is strongest at the hull surface.
mod common;
use glam::DVec3;
use icepd::bodies::{Geometry, Shape, VerticalCylinder, VerticalCylinderConfig};
use icepd::bonds::{PdBody, Real, SurfaceCorrection};
use icepd::contact::{structure_ice, ContactParams, Sliding, StructureParticles};
use icepd::lattice::{Lattice, PartialVolume};
use icepd::material::Pmb;

fn normal_force_at(depth_outside: f64) -> f64 {
    let dx = 0.25;
    let (_, sp, mut body) = common::cylinder_rig(dx);
    body.force.iter_mut().for_each(|f| f.fill(0.0));
    // One ice particle on the +x side of the cylinder, `depth_outside` from its wall.
    let pos = [
        vec![(2.0 + depth_outside) as Real],
        vec![0.0 as Real],
        vec![0.0 as Real],
    ];
    let still = Sliding {
        velocity: DVec3::ZERO,
        dt: 1e-5,
    };
    structure_ice(
        &mut body,
        &pos,
        &sp,
        DVec3::ZERO,
        still,
        &ContactParams::default(),
    );
    body.force[0][0] as f64
}

#[test]
fn ice_in_the_hull_layer_is_pushed_out() {
    let on_wall = normal_force_at(0.0);
    let near = normal_force_at(0.1);
    let inside = normal_force_at(-0.05);
    assert!(on_wall > 0.0, "no outward force on the wall: {on_wall}");
    assert!(
        inside > 0.0,
        "ice just inside the hull is not pushed out: {inside}"
    );
    assert!(
        on_wall > near,
        "repulsion must grow towards the wall: {on_wall} vs {near}"
    );
    assert_eq!(
        normal_force_at(0.3),
        0.0,
        "no force beyond the contact range"
    );
}

/// Force density on one ice particle 0.05 m outside the cylinder wall, sliding along +y at
/// `vy` with friction μ = 0.2 (wall at rest).
fn sliding_force(vy: f64, dt: f64) -> (f64, f64) {
    let (_, sp, mut body) = common::cylinder_rig(0.25);
    body.force.fill(0.0);
    body.v[1][0] = vy as Real;
    let pos = [vec![2.05 as Real], vec![0.0 as Real], vec![0.0 as Real]];
    let params = ContactParams {
        friction: 0.2,
        ..ContactParams::default()
    };
    let wall = Sliding {
        velocity: DVec3::ZERO,
        dt,
    };
    structure_ice(&mut body, &pos, &sp, DVec3::ZERO, wall, &params);
    (body.force[0][0] as f64, body.force[1][0] as f64)
}

#[test]
fn coulomb_friction_opposes_sliding_and_never_reverses_it() {
    // Fast sliding: the tangential force is μ times the normal one, against the motion.
    let (fn_, ft) = sliding_force(1.0, 1e-8);
    assert!(fn_ > 0.0);
    assert!(
        (ft / fn_ + 0.2).abs() < 1e-4,
        "f_t/f_n = {} (want −0.2)",
        ft / fn_
    );
    // Creeping: limited to ρ v_t / dt, so one step stops the particle without reversing it.
    let (vy, dt) = (1e-7, 1e-5);
    let (_, ft) = sliding_force(vy, dt);
    let limit = 920.0 * vy / dt;
    assert!(
        (ft + limit).abs() < 1e-3 * limit,
        "creeping friction {ft} vs limit {limit}"
    );
}

#[test]
fn crushing_pressure_caps_the_contact_force_on_a_particle() {
    let dx = 0.25;
    let uncapped = normal_force_at(0.0);
    let cyl = Shape::VerticalCylinder(
        VerticalCylinder::new(&VerticalCylinderConfig {
            radius_m: 2.0,
            height_m: 4.0,
            waterline_z_m: None,
        })
        .unwrap(),
    );
    let pts = cyl.surface_points(0.5 * dx);
    let nrm: Vec<DVec3> = pts.iter().map(|p| cyl.outward_normal(*p)).collect();
    let sp = StructureParticles::new(pts, nrm, 0.25 * dx * dx * dx, dx);
    let mut body = PdBody::new(
        Lattice::new([1, 1, 1], dx, [0.0; 3]),
        Pmb::paper_ice(3.015 * dx),
        PartialVolume::Off,
        SurfaceCorrection::Off,
    );
    body.force.fill(0.0);
    let p_c = 2.0e5;
    // The cap must bind for the test to mean anything.
    assert!(uncapped * dx * dx * dx > p_c * dx * dx);
    let params = ContactParams {
        crushing_pressure_pa: p_c,
        ..ContactParams::default()
    };
    let pos = [vec![2.0 as Real], vec![0.0 as Real], vec![0.0 as Real]];
    let still = Sliding {
        velocity: DVec3::ZERO,
        dt: 1e-5,
    };
    let load = structure_ice(&mut body, &pos, &sp, DVec3::ZERO, still, &params);
    // Force on the particle p_c·dx² (N), and the load on the structure its opposite.
    let f = body.force[0][0] as f64 * dx * dx * dx;
    assert!((f - p_c * dx * dx).abs() < 1e-4 * p_c * dx * dx, "{f}");
    assert!((load[0] + f).abs() < 1e-6 * f);
}
