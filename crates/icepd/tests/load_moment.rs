//! The moment of the ice load about the structure's origin (`Simulation::moment`,
//! `ice_load.csv` `mx_nm,my_nm,mz_nm`): Newton's third law for moments, and what a vertical
//! cylinder's geometry says of it.
use glam::DVec3;
use icepd::scenario::Scenario;
use icepd::sim::Simulation;

fn scenario(shape: &str, friction: f64) -> Scenario {
    Scenario::from_toml(&format!(
        r#"
title = "load moment"
[ice]
length_m = 6.0
width_m = 6.0
thickness_m = 0.6
layers = 3
[structure]
speed_m_per_s = 2.0
start_gap_m = 0.0
[structure.shape]
{shape}
[contact]
ice_ice = false
friction = {friction}
[run]
duration_s = 1.0
snapshot_interval_s = 0.0
vtk = false
images = false
"#
    ))
    .unwrap()
}

const CYLINDER: &str = "kind = \"vertical_cylinder\"\nradius_m = 0.8\nheight_m = 4.0";
const BOW: &str = "kind = \"ship_bow\"\nlength_m = 4.0\nbreadth_m = 4.0\ndepth_m = 2.0\n\
                   draught_m = 1.2\nstem_angle_deg = 25.0\nwaterline_angle_deg = 25.0";

/// The structure's contact forces `travel` m past its first touch of the sheet's edge (the ice
/// not yet pushed away, so at 0.3 m particles lie inside the structure), the ice moving at
/// `v_ice` (so that hull friction acts): the simulation after its contact step, the load F
/// and moment M it recorded, and the moment of the forces on the ice about the same origin.
fn contact_at(s: &Scenario, travel: f64, v_ice: DVec3) -> (Simulation, DVec3, DVec3, DVec3) {
    let mut sim = Simulation::new(s).unwrap();
    // The structure first touches the sheet at t0; 0.3 m of travel later it is in.
    sim.time = sim.reaches_ice_at_s() + travel / sim.structure.velocity.x;
    for f in sim.ice.force.iter_mut() {
        f.fill(0.0);
    }
    for k in 0..3 {
        sim.ice.v[k].fill(v_ice[k] as _);
    }
    sim.contact_forces();
    let origin = sim.structure_origin();
    let vol = sim.ice.lattice.volume();
    let on_ice = (0..sim.ice.len()).fold(DVec3::ZERO, |m, i| {
        let r = DVec3::from_array(std::array::from_fn(|k| sim.pos[k][i] as f64)) - origin;
        let f = DVec3::from_array(std::array::from_fn(|k| sim.ice.force[k][i] as f64 * vol));
        m + r.cross(f)
    });
    let (load, moment) = (DVec3::from(sim.load), DVec3::from(sim.moment));
    (sim, load, moment, on_ice)
}

/// Newton's third law for moments: without friction the moment the structure records is
/// minus that of its contact forces on the ice, about the same point, for the exact-surface
/// cylinder and bow. Each force acts at the surface point nearest its particle, on the
/// particle's normal line: with hull friction the two moments differ by Σ (s − x) × f, the
/// friction's lever from the particle to the surface, at most the contact range (one dx).
#[test]
fn the_load_moment_is_minus_the_moment_of_the_contact_forces_on_the_ice() {
    use icepd::bodies::Geometry;
    for shape in [CYLINDER, BOW] {
        for mu in [0.0, 0.3] {
            let v_ice = DVec3::new(0.0, 0.5, 0.0);
            let (sim, load, moment, on_ice) = contact_at(&scenario(shape, mu), 0.3, v_ice);
            assert!(load.x < -1e3, "{shape}, μ = {mu}: load {load}");
            // Lever arms of about a metre: the moment's scale is |F| × 1 m.
            let scale = load.length();
            assert!(
                moment.length() > 1e-3 * scale,
                "{shape}, μ = {mu}: {moment}"
            );
            let origin = sim.structure_origin();
            let dx = sim.ice.lattice.dx;
            let (mut lever, mut friction) = (DVec3::ZERO, 0.0);
            for c in &sim.structure_contact.recorded {
                let x = DVec3::from_array(std::array::from_fn(|k| {
                    sim.pos[k][c.particle as usize] as f64
                })) - origin;
                // On the surface, on the particle's normal line, within the contact range.
                let (d, n) = sim.structure.shape.distance_and_normal(x);
                assert!(sim.structure.shape.signed_distance(c.point).abs() < 1e-9);
                assert!((x - d * n - c.point).length() < 1e-9);
                assert!(d.abs() <= dx + 1e-12, "{d}");
                lever += (c.point - x).cross(c.force);
                friction += c.force.reject_from(n).length();
            }
            if mu == 0.0 {
                assert!(friction < 1e-9 * scale, "{shape}: friction {friction}");
            } else {
                assert!(friction > 1e-2 * scale, "{shape}: friction {friction}");
            }
            assert!(lever.length() <= dx * friction + 1e-9 * scale);
            assert!(
                (moment + on_ice - lever).length() < 1e-5 * scale,
                "{shape}, μ = {mu}: recorded {moment} against {on_ice} on the ice and \
                 {lever} of friction's lever"
            );
        }
    }
}

/// A frictionless wall pushes along its normal, and a vertical cylinder's normals are
/// horizontal and point away from its axis: its load has no vertical part, no moment about
/// the axis (yaw), and its line of action lies within the ice's thickness (My = z̄·Fx,
/// z̄ between the lowest and highest particle centres). With friction, ice keeping pace with
/// the cylinder but sliding across its face in +y drags the face along +y. The sliding
/// velocity's part in the tangent plane is horizontal and circumferential, so friction is
/// too, and it acts on the face, at the lever R: Mz = R·Σ|f_t|, at most R·μ·Σ|f_n|.
#[test]
fn a_vertical_cylinder_feels_a_yaw_moment_only_through_friction() {
    use icepd::bodies::Geometry;
    let across = DVec3::new(0.0, 0.5, 0.0);
    let (sim, load, moment, _) = contact_at(&scenario(CYLINDER, 0.0), 0.3, across);
    let r = 0.8;
    assert!(load.z.abs() < 1e-9 * load.length(), "{load}");
    assert!(moment.z.abs() < 1e-9 * r * load.length(), "{moment}");
    let z = &sim.pos[2];
    let lo = z.iter().fold(f64::INFINITY, |a, &v| a.min(v as f64)) - sim.structure_origin().z;
    let hi = z.iter().fold(f64::NEG_INFINITY, |a, &v| a.max(v as f64)) - sim.structure_origin().z;
    let z_bar = moment.y / load.x;
    assert!(z_bar > lo && z_bar < hi, "{z_bar} not in [{lo}, {hi}]");

    let (mu, s) = (0.3, scenario(CYLINDER, 0.3));
    let along = DVec3::new(Simulation::new(&s).unwrap().structure.velocity.x, 0.5, 0.0);
    let (sim, load, moment, _) = contact_at(&s, 0.1, along);
    assert!(load.y > 1e-2 * load.x.abs(), "{load}");
    let (mut tangential, mut normal) = (0.0, 0.0);
    for c in &sim.structure_contact.recorded {
        let (_, n) = sim.structure.shape.distance_and_normal(c.point);
        let f_n = c.force.dot(n);
        let f_t = c.force - f_n * n;
        // Circumferential: horizontal and perpendicular to the radius.
        assert!(f_t.z.abs() < 1e-9 * f_t.length() + 1e-12, "{f_t}");
        assert!(f_t.dot(c.point).abs() < 1e-9 * r * f_t.length() + 1e-12);
        tangential += f_t.length();
        normal += f_n.abs();
    }
    assert!(tangential > 1e-2 * normal, "{tangential} against {normal}");
    assert!(tangential <= mu * normal * (1.0 + 1e-9));
    assert!(
        (moment.z - r * tangential).abs() < 1e-6 * moment.z.abs(),
        "yaw {} N·m against R·Σ|f_t| = {} N·m",
        moment.z,
        r * tangential
    );
}
