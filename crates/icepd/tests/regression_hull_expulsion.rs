//! Regression: late in level-ice runs (paper 5.1 at t = 15.3 s; the 2-layer 3 kn case at
//! t = 16.1 s, with or without a smaller time step) a single crushed ice particle left the
//! hull at ~1,000–1,500 m/s and the run stopped on runaway kinetic energy. The exact-surface
//! wall's force is bounded (its d = 0 value, ~10⁹ N/m³), so ice compacted against the hull can
//! sink into it. The wall zone alone (0 ≤ d < R) stores F₀R/2 ≈ 2.4·10⁵ J/kg at d = 0 —
//! ~700 m/s when released — and the particle 1.5 dx inside leaves at ~1,000 m/s. Now the
//! wall's push is limited so that the particle never recedes faster than
//! `contact.exit_speed_m_s` relative to the structure (default 1 m/s), counting the force it
//! already has; the way in, and static support, still meet the full force (second test).
mod common;
use glam::DVec3;
use icepd::bodies::{Geometry, Shape};
use icepd::bonds::{PdBody, Real};
use icepd::contact::{
    structure_ice_with, ContactParams, Sliding, StructureParticles, DEFAULT_EXIT_SPEED_M_S,
};

const DX: f64 = 0.125;

/// A cylinder of radius 2 m with its surface particles, and a one-particle ice body.
fn rig() -> (Shape, StructureParticles, PdBody) {
    common::cylinder_rig(DX)
}

/// Releases one ice particle at rest 1.5 dx inside the wall of a cylinder of radius 2 m (the
/// wall acts within ~2 dx of its surface particles) and integrates it (symplectic Euler, the
/// wall force alone) until it is out of range; returns its speed.
fn exit_speed(params: &ContactParams) -> f64 {
    let (shape, sp, mut body) = rig();
    let rho = body.pmb.density;
    let dt = 5e-5;
    let (lo, hi) = shape.bounding_box();
    let mut x = DVec3::new(2.0 - 1.5 * DX, 0.0, 0.5 * (lo.z + hi.z));
    let mut v = DVec3::ZERO;
    let still = Sliding {
        velocity: DVec3::ZERO,
        dt,
    };
    for _ in 0..200_000 {
        if shape.signed_distance(x) > 2.0 * DX {
            return v.length();
        }
        body.force.fill(0.0);
        body.v[0][0] = v.x as Real;
        body.v[1][0] = v.y as Real;
        body.v[2][0] = v.z as Real;
        let pos = [vec![x.x as Real], vec![x.y as Real], vec![x.z as Real]];
        structure_ice_with(
            &mut body,
            &pos,
            &sp,
            Some(&shape),
            DVec3::ZERO,
            still,
            params,
        );
        let f = DVec3::new(
            body.force[0][0] as f64,
            body.force[1][0] as f64,
            body.force[2][0] as f64,
        );
        v += f / rho * dt;
        x += v * dt;
    }
    panic!("the particle never left the cylinder");
}

#[test]
fn a_particle_inside_the_hull_leaves_at_the_exit_speed() {
    let limited = exit_speed(&ContactParams::default());
    // The last steps in the range outside add the outer wall's push (≤ F₀ over < 2 dx).
    assert!(
        limited < 1.5 * DEFAULT_EXIT_SPEED_M_S + 1.0,
        "left at {limited} m/s"
    );
    assert!(
        limited > 0.5 * DEFAULT_EXIT_SPEED_M_S,
        "left at {limited} m/s"
    );
    let unlimited = exit_speed(&ContactParams {
        exit_speed_m_s: 1e12,
        ..ContactParams::default()
    });
    // What the runs met: sqrt(2 F₀ d/ρ) for d = 1.5 dx is over a thousand m/s.
    assert!(unlimited > 500.0, "unlimited wall: left at {unlimited} m/s");
}

/// The limit removes only the rebound: a particle pressed into the wall by a steady force
/// density (the ice behind it) comes to rest in the wall zone, held by the full wall force,
/// and one flying in at 5 m/s is stopped before d = 0.
#[test]
fn the_wall_still_holds_a_pressed_particle_and_stops_an_incoming_one() {
    use icepd::contact::surface_wall_force;
    let (shape, sp, mut body) = rig();
    let rho = body.pmb.density;
    let params = ContactParams::default();
    let c_sh = params.stiffness_factor * body.micro_modulus;
    let dt = 5e-5;
    let still = Sliding {
        velocity: DVec3::ZERO,
        dt,
    };
    let (lo, hi) = shape.bounding_box();
    let zc = 0.5 * (lo.z + hi.z);
    // Pressed radially inward by 30% of the wall's d = 0 force density; light damping.
    let push = 0.3 * surface_wall_force(c_sh, DX, DX, 0.0);
    let run = |x0: f64, v0: f64, push: f64, steps: usize, body: &mut PdBody| -> (f64, f64, f64) {
        let mut x = DVec3::new(x0, 0.0, zc);
        let mut v = DVec3::new(v0, 0.0, 0.0);
        let mut dmin = f64::INFINITY;
        for _ in 0..steps {
            body.force.fill(0.0);
            body.force[0][0] = -push as Real;
            body.v[0][0] = v.x as Real;
            body.v[1][0] = 0.0;
            body.v[2][0] = 0.0;
            let pos = [vec![x.x as Real], vec![x.y as Real], vec![x.z as Real]];
            structure_ice_with(body, &pos, &sp, Some(&shape), DVec3::ZERO, still, &params);
            let f = body.force[0][0] as f64 - 50.0 * rho * v.x;
            v.x += f / rho * dt;
            x += v * dt;
            dmin = dmin.min(shape.signed_distance(x));
        }
        (shape.signed_distance(x), v.x, dmin)
    };
    let (d, v, _) = run(2.0 + 0.9 * DX, 0.0, push, 40_000, &mut body);
    assert!(d > 0.0 && d < DX, "pressed particle at d = {d} m");
    assert!(v.abs() < 1e-2, "pressed particle still moving at {v} m/s");
    let (_, _, dmin) = run(2.0 + 1.5 * DX, -5.0, 0.0, 4_000, &mut body);
    assert!(dmin > 0.0, "the incoming particle reached d = {dmin} m");
}
