//! Parity: the exact-surface hull contact with per-particle distance bounds
//! (`StructureContact`, what a run uses) gives bit for bit the forces and the load of the plain
//! pass that measures every particle near the hull (`structure_ice_with`), while measuring far
//! fewer particles. Ice particles wander (a few jump by several contact ranges in one step) and
//! the bow advances, so bounds run out, are renewed and are broken by jumps; whole blocks far
//! from the hull are skipped on the motion bound the wander grows.
#![allow(clippy::needless_range_loop)] // index loops over the three axes read clearest here
use glam::DVec3;
use icepd::bodies::{Geometry, Shape, ShipBow, ShipBowConfig};
use icepd::bonds::{PdBody, Real, SurfaceCorrection};
use icepd::contact::{
    structure_ice_with, ContactParams, Sliding, StructureContact, StructureParticles,
};
use icepd::integrator::MotionBound;
use icepd::lattice::{Lattice, PartialVolume};
use icepd::material::Pmb;

const DX: f64 = 0.25;

/// A small deterministic generator (xorshift), so the test needs no seed crate.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    }
}

#[test]
fn bounded_structure_contact_matches_the_plain_pass() {
    parity(false);
}

/// The same with the hull's wall zone and cell clearances as a run has them
/// (`StructureParticles::occupy_wall_zone`): particles in cells away from the hull, and
/// beyond the cells' box, culled for their clearance, never miss a contact.
#[test]
fn bounded_structure_contact_with_the_wall_zone_matches_the_plain_pass() {
    parity(true);
}

fn parity(wall_zone: bool) {
    let shape = Shape::ShipBow(
        ShipBow::new(&ShipBowConfig {
            length_m: 8.0,
            breadth_m: 10.0,
            depth_m: 4.0,
            draught_m: 2.5,
            stem_angle_deg: 20.0,
            waterline_angle_deg: 20.0,
        })
        .unwrap(),
    );
    let s = 0.5 * DX;
    let pts = shape.surface_points(s);
    let nrm: Vec<DVec3> = pts.iter().map(|p| shape.outward_normal(*p)).collect();
    let mut sp = StructureParticles::new(pts, nrm, s * s * DX, DX);
    if wall_zone {
        sp.occupy_wall_zone(&shape, DX);
    }
    // A 12 × 12 m sheet of 2 layers at the waterline, ahead of and around the stem.
    let lattice = Lattice::new([48, 48, 2], DX, [-6.0, -6.0, -DX]);
    let mut a = PdBody::new(
        lattice,
        Pmb::paper_ice(3.015 * DX),
        PartialVolume::Off,
        SurfaceCorrection::Off,
    );
    let n = a.len();
    let mut b = PdBody::new(
        a.lattice.clone(),
        Pmb::paper_ice(3.015 * DX),
        PartialVolume::Off,
        SurfaceCorrection::Off,
    );
    let mut pos: [Vec<Real>; 3] =
        std::array::from_fn(|k| (0..n).map(|i| a.lattice.position(i)[k] as Real).collect());
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    for i in 0..n {
        let v = [rng.next(), rng.next(), rng.next()];
        for k in 0..3 {
            a.v[k][i] = v[k] as Real;
            b.v[k][i] = v[k] as Real;
        }
    }
    let params = ContactParams {
        friction: 0.15,
        crushing_pressure_pa: 2e6,
        ..ContactParams::default()
    };
    let velocity = DVec3::new(1.5, 0.0, 0.0);
    let dt = 2e-3;
    let mut bounded = StructureContact::new(n);
    // The bound on each block's motion, as the drift keeps it (here from the wander below).
    let mut motion = MotionBound::new(n);
    let (mut touching_steps, mut measured, mut plain_measured) = (0, 0usize, 0usize);
    let (mut skipped, mut anchored) = (0usize, 0usize);
    for step in 0..300 {
        let time = step as f64 * dt;
        // The stem starts 1 m short of the sheet's centre and sails 0.9 m.
        let origin = DVec3::new(-1.0, 0.0, 0.0) + velocity * time;
        let sliding = Sliding { velocity, dt };
        a.force.fill(0.0);
        b.force.fill(0.0);
        let la = bounded.apply(
            &mut a,
            &pos,
            Some(&motion),
            &sp,
            Some(&shape),
            origin,
            velocity.length() * time,
            sliding,
            &params,
        );
        let lb = structure_ice_with(&mut b, &pos, &sp, Some(&shape), origin, sliding, &params);
        assert_eq!(la, lb, "load at step {step}");
        for k in 0..3 {
            for i in 0..n {
                assert_eq!(
                    a.force[k][i].to_bits(),
                    b.force[k][i].to_bits(),
                    "force[{k}][{i}] at step {step}"
                );
            }
        }
        if lb != [0.0; 3] {
            touching_steps += 1;
        }
        measured += bounded.evaluated;
        skipped += bounded.blocks_skipped;
        anchored += bounded.anchored;
        // What the plain pass measures: every particle in an occupied cell near the hull.
        plain_measured += (0..n)
            .filter(|&i| {
                let p = DVec3::new(pos[0][i] as f64, pos[1][i] as f64, pos[2][i] as f64) - origin;
                shape.signed_distance(p) < 4.0 * DX
            })
            .count();
        // Wander: small random steps, and every 7th step a few particles jump 3 ranges.
        let before = pos.clone();
        for i in 0..n {
            let jump = if step % 7 == 0 && i % 97 == 0 {
                3.0 * DX
            } else {
                0.002
            };
            for k in 0..3 {
                pos[k][i] += (jump * rng.next()) as Real;
            }
            // And the sheet streams towards the bow, so that the bounds are consumed at the
            // rate the motion bound grows (a bound too small would miss contacts).
            pos[0][i] -= 0.008;
        }
        motion.advance(&before, &pos);
    }
    assert!(
        skipped > 3000,
        "{skipped} blocks skipped whole over 300 steps: the block bound must be exercised"
    );
    assert!(
        touching_steps > 200,
        "the bow touched the ice on {touching_steps} steps"
    );
    println!(
        "wall zone {wall_zone}: {measured} measured, {anchored} anchored, {skipped} blocks skipped"
    );
    assert!(
        measured * 2 < plain_measured,
        "bounded pass measured {measured} particles, the plain pass's region holds {plain_measured}"
    );
}
