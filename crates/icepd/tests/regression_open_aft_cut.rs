//! Regression: on the full 5.1 sheet as published (2 layers), from t ≈ 16 s crushed ice
//! particles thrown forward faster than the bow (~3 m/s against its 1.54 m/s) caught up with
//! it from behind and entered the hull through its aft cut. The bow model's surface particles
//! cover the side shell and the bottom but not the aft cut or the deck, and the exact-surface
//! contact measured only particles in cells near a surface particle, so the aft cut did not
//! repel. Inside, the wall met them from within (its force is the d = 0 value there, held
//! back by the rebound limit): a few stray particles, but each one inside booked φ(0)·V =
//! 3.4 MJ of contact energy and the tallies tens of MJ, so the energy budget of every run
//! that lasted that long was meaningless (the rest −2,224% of W at 20 s). Now every cell
//! that can hold a point within the contact range of any face of the exact surface is
//! measured (`StructureParticles::occupy_wall_zone`), and the aft cut repels like the shell.
use glam::DVec3;
use icepd::bodies::{Geometry, Shape, ShipBow, ShipBowConfig};
use icepd::bonds::{PdBody, Real, SurfaceCorrection};
use icepd::contact::{structure_ice_with, ContactParams, Sliding, StructureParticles};
use icepd::lattice::{Lattice, PartialVolume};
use icepd::material::Pmb;

const DX: f64 = 0.125;

/// A particle released 0.5 m behind the bow model's aft cut, 3 m/s faster than the bow
/// (which sails at 1.54 m/s), integrated under the hull's force alone for 2 s; returns the
/// least signed distance it reached and its final speed relative to the bow along x.
fn chase_the_bow(wall_zone: bool) -> (f64, f64) {
    let shape = Shape::ShipBow(ShipBow::new(&ShipBowConfig::paper()).unwrap());
    let spacing = 0.5 * DX;
    let pts = shape.surface_points(spacing);
    let nrm: Vec<DVec3> = pts.iter().map(|p| shape.outward_normal(*p)).collect();
    let mut sp = StructureParticles::new(pts, nrm, spacing * spacing * DX, DX);
    if wall_zone {
        sp.occupy_wall_zone(&shape, DX);
    }
    let mut body = PdBody::new(
        Lattice::new([1, 1, 1], DX, [0.0; 3]),
        Pmb::paper_ice(3.015 * DX),
        PartialVolume::Off,
        SurfaceCorrection::Off,
    );
    let rho = body.pmb.density;
    let (lo, _) = shape.bounding_box();
    let vs = DVec3::new(1.5433, 0.0, 0.0);
    let dt = 5e-5;
    let mut x = DVec3::new(lo.x - 0.5, 3.0, -0.5);
    let mut v = vs + DVec3::new(3.0, 0.0, 0.0);
    let params = ContactParams::default();
    let mut least = f64::INFINITY;
    for step in 0..40_000 {
        let origin = vs * (step as f64 * dt);
        least = least.min(shape.signed_distance(x - origin));
        body.force.fill(0.0);
        for k in 0..3 {
            body.v[k][0] = v[k] as Real;
        }
        let pos = [vec![x.x as Real], vec![x.y as Real], vec![x.z as Real]];
        let sliding = Sliding { velocity: vs, dt };
        structure_ice_with(&mut body, &pos, &sp, Some(&shape), origin, sliding, &params);
        let f = DVec3::new(
            body.force[0][0] as f64,
            body.force[1][0] as f64,
            body.force[2][0] as f64,
        );
        v += f / rho * dt;
        x += v * dt;
    }
    (least, v.x - vs.x)
}

#[test]
fn debris_chasing_the_bow_is_repelled_by_its_aft_cut() {
    let (least, v_rel) = chase_the_bow(true);
    assert!(
        least > 0.0,
        "the particle entered the hull: d reached {least} m"
    );
    assert!(
        v_rel < 0.0,
        "the aft cut stopped it and sent it back: {v_rel} m/s relative to the bow"
    );
    // What the occupancy of the surface particles alone let through.
    let (least, v_rel) = chase_the_bow(false);
    assert!(
        least < -1.0,
        "with the aft cut open the particle passes into the hull: d reached {least} m, {v_rel} m/s"
    );
}
