//! Regression: the paper-4.2 run blew up (a particle at ~300–1000 m/s, the ice's kinetic energy
//! above the structure's work) with the surface-particle hull, whose repulsion has a magnitude
//! set by the distance to the nearest hull particles but a direction set by the surface: not
//! the gradient of any potential, so a particle that moves along the hull gains or loses energy
//! that no one paid for. The exact-surface model (`StructureModel::Surface`) is a function of
//! the signed distance along its gradient: work around a closed path is zero, and on a wall it
//! matches the particle sum it is the limit of.
mod common;
use glam::DVec3;
use icepd::bodies::Shape;
use icepd::bonds::{PdBody, Real};
use icepd::contact::{
    structure_ice_with, surface_wall_force, ContactParams, Sliding, StructureModel,
    StructureParticles,
};

const DX: f64 = 0.25;

struct Rig {
    shape: Shape,
    sp: StructureParticles,
    body: PdBody,
}

fn rig() -> Rig {
    let (shape, sp, body) = common::cylinder_rig(DX);
    Rig { shape, sp, body }
}

fn force(r: &mut Rig, p: DVec3, model: StructureModel) -> DVec3 {
    r.body.force.fill(0.0);
    let pos = [vec![p.x as Real], vec![p.y as Real], vec![p.z as Real]];
    // The force field itself: no rebound limit (a particle at rest here, with no other force,
    // would otherwise get only the push that takes it to the exit speed in one step).
    let params = ContactParams {
        structure_model: model,
        exit_speed_m_s: 1e12,
        ..ContactParams::default()
    };
    let still = Sliding {
        velocity: DVec3::ZERO,
        dt: 1e-5,
    };
    structure_ice_with(
        &mut r.body,
        &pos,
        &r.sp,
        Some(&r.shape),
        DVec3::ZERO,
        still,
        &params,
    );
    DVec3::new(
        r.body.force[0][0] as f64,
        r.body.force[1][0] as f64,
        r.body.force[2][0] as f64,
    )
}

/// Work of the contact force (per unit volume of ice) around a closed loop that dips into the
/// contact zone while moving along the wall: in at one height, along the wall at 0.02 m from
/// it, out, and back outside the range.
fn loop_work(r: &mut Rig, model: StructureModel) -> (f64, f64) {
    let radius = 2.0;
    let mut path = Vec::new();
    let n = 400;
    // Along the wall (angle 0 → 0.3 rad) at 0.02 m, then back at 0.4 m (out of range), with
    // radial legs between; z varies too so that the path crosses the hull particles' rows.
    for k in 0..=n {
        let a = 0.3 * k as f64 / n as f64;
        path.push(DVec3::new(
            (radius + 0.02) * a.cos(),
            (radius + 0.02) * a.sin(),
            0.4 * a,
        ));
    }
    for k in 0..=n {
        let d = 0.02 + 0.38 * k as f64 / n as f64;
        path.push(DVec3::new(
            (radius + d) * 0.3f64.cos(),
            (radius + d) * 0.3f64.sin(),
            0.12,
        ));
    }
    for k in 0..=n {
        let a = 0.3 * (1.0 - k as f64 / n as f64);
        path.push(DVec3::new(
            (radius + 0.4) * a.cos(),
            (radius + 0.4) * a.sin(),
            0.4 * a,
        ));
    }
    for k in 0..=n {
        let d = 0.4 - 0.38 * k as f64 / n as f64;
        path.push(DVec3::new(radius + d, 0.0, 0.0));
    }
    let mut work = 0.0;
    let mut scale = 0.0;
    for w in path.windows(2) {
        let mid = 0.5 * (w[0] + w[1]);
        let f = force(r, mid, model);
        work += f.dot(w[1] - w[0]);
        scale += f.length() * (w[1] - w[0]).length();
    }
    (work, scale)
}

#[test]
fn exact_surface_does_no_work_around_a_closed_loop_and_the_particle_wall_does() {
    let mut r = rig();
    let (w_surface, s_surface) = loop_work(&mut r, StructureModel::Surface);
    let (w_particles, s_particles) = loop_work(&mut r, StructureModel::Particles);
    assert!(s_surface > 0.0 && s_particles > 0.0);
    assert!(
        w_surface.abs() < 1e-4 * s_surface,
        "surface model: loop work {w_surface:e} of {s_surface:e}"
    );
    assert!(
        w_particles.abs() > 1e-3 * s_particles,
        "the particle wall was expected to do net work: {w_particles:e} of {s_particles:e}"
    );
}

#[test]
fn exact_surface_matches_the_particle_wall_it_is_the_limit_of() {
    let mut r = rig();
    for d in [0.0, 0.05, 0.1, 0.15, 0.2] {
        let p = DVec3::new(2.0 + d, 0.0, 0.6);
        let fs = force(&mut r, p, StructureModel::Surface);
        // Average the particle wall over a patch of positions (its sampling ripple).
        let mut fp = 0.0;
        let m = 8;
        for a in 0..m {
            for b in 0..m {
                let ang = 0.0625 * a as f64 / m as f64;
                let z = 0.6 + 0.125 * b as f64 / m as f64;
                let q = DVec3::new((2.0 + d) * ang.cos(), (2.0 + d) * ang.sin(), z);
                fp += force(&mut r, q, StructureModel::Particles)
                    .dot(q.normalize() * DVec3::new(1.0, 1.0, 0.0));
            }
        }
        fp /= (m * m) as f64;
        assert!(
            (fs.x / fp - 1.0).abs() < 0.12,
            "d = {d}: surface {} vs particles {fp}",
            fs.x
        );
        let c_sh = 5.0 * r.body.micro_modulus;
        assert!((fs.x - surface_wall_force(c_sh, DX, DX, d)).abs() <= 1e-5 * fs.x.abs().max(1.0));
    }
    assert_eq!(
        force(&mut r, DVec3::new(2.3, 0.0, 0.6), StructureModel::Surface),
        DVec3::ZERO
    );
}
