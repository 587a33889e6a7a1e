//! Regression: structure particles repelled ice along the pair vector, so an ice particle lying
//! in the single layer of hull particles felt no normal force and ice pushed hard enough
//! passed through the hull (seen in the paper-4.2 run: ice inside the bow). The repulsion now
//! acts along the hull's outward normal, and is strongest at the hull surface.
use glam::DVec3;
use icepd::bodies::{Geometry, Shape, VerticalCylinder, VerticalCylinderConfig};
use icepd::bonds::{PdBody, Real, SurfaceCorrection};
use icepd::contact::{structure_ice, ContactParams, StructureParticles};
use icepd::lattice::{Lattice, PartialVolume};
use icepd::material::Pmb;

fn normal_force_at(depth_outside: f64) -> f64 {
    let dx = 0.25;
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
    body.force.iter_mut().for_each(|f| f.fill(0.0));
    // One ice particle on the +x side of the cylinder, `depth_outside` from its wall.
    let pos = [
        vec![(2.0 + depth_outside) as Real],
        vec![0.0 as Real],
        vec![0.0 as Real],
    ];
    structure_ice(&mut body, &pos, &sp, DVec3::ZERO, &ContactParams::default());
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
