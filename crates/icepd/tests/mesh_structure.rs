//! A structure read from an STL mesh (`kind = "mesh"`): against the analytic shape it
//! approximates, in geometry and in the loads of a run, and its input errors.
mod common;
use common::{tempdir, COARSE_SHEET};
use glam::DVec3;
use icepd::bodies::mesh::write_binary_stl;
use icepd::bodies::{Geometry, ShapeConfig};
use icepd::scenario::{with_paths_from, Scenario};
use std::f64::consts::PI;

const RADIUS: f64 = 0.8;
const HEIGHT: f64 = 4.0;
const SIDES: usize = 192;

/// A vertical cylinder as a closed prism of `SIDES` faces, its corners on the circle, centred
/// on the body origin (as the analytic cylinder with the waterline at half its height).
fn prism() -> Vec<[DVec3; 3]> {
    icepd::bodies::mesh::prism(RADIUS, HEIGHT, SIDES)
}

fn scenario(shape: &str, duration: f64) -> String {
    format!(
        r#"
title = "mesh test"
{COARSE_SHEET}[structure]
speed_m_per_s = 2.0
start_gap_m = 0.05
[structure.shape]
{shape}
[run]
duration_s = {duration}
snapshot_interval_s = 0.0
vtk = false
images = false
"#
    )
}

fn cylinder() -> String {
    format!("kind = \"vertical_cylinder\"\nradius_m = {RADIUS}\nheight_m = {HEIGHT}")
}

fn mesh_at(file: &str) -> String {
    format!("kind = \"mesh\"\nfile = \"{file}\"")
}

#[test]
fn a_prism_mesh_has_the_cylinder_s_distance_to_within_its_sagitta() {
    let dir = tempdir("mesh-geometry");
    let file = dir.join("prism.stl");
    std::fs::write(&file, write_binary_stl(&prism())).unwrap();
    let mesh = Scenario::from_toml(&scenario(&mesh_at(file.to_str().unwrap()), 0.1))
        .unwrap()
        .structure
        .shape
        .build()
        .unwrap();
    let cyl = Scenario::from_toml(&scenario(&cylinder(), 0.1))
        .unwrap()
        .structure
        .shape
        .build()
        .unwrap();
    // The flat faces lie inside the circle by at most r (1 − cos(π/n)); f32 corners add ~1e-7.
    let sagitta = RADIUS * (1.0 - (PI / SIDES as f64).cos()) + 1e-6;
    let mut worst: f64 = 0.0;
    for i in 0..40 {
        for j in 0..40 {
            for k in 0..10 {
                let p = DVec3::new(
                    -2.0 + 4.0 * i as f64 / 39.0,
                    -2.0 + 4.0 * j as f64 / 39.0,
                    -3.0 + 6.0 * k as f64 / 9.0,
                );
                let (dm, nm) = mesh.distance_and_normal(p);
                let (dc, nc) = cyl.distance_and_normal(p);
                worst = worst.max((dm - dc).abs());
                assert!((dm - dc).abs() <= sagitta, "{p}: mesh {dm}, cylinder {dc}");
                if dc.abs() > 0.05 && dc > -0.5 * RADIUS {
                    assert!(nm.dot(nc) > 0.999, "{p}: normals {nm} vs {nc}");
                }
            }
        }
    }
    println!("largest |d_mesh − d_cylinder| = {worst:.3e} m (sagitta {sagitta:.3e} m)");
    // Without `waterline_entrance_m`, the entrance is the mesh's length along x.
    assert!((mesh.waterline_entrance_m() - 2.0 * RADIUS).abs() < 1e-6);
    assert_eq!(cyl.waterline_entrance_m(), RADIUS);
    let (lo, hi) = mesh.bounding_box();
    assert!(
        (lo - DVec3::new(-RADIUS, -RADIUS, -2.0))
            .abs()
            .max_element()
            < 1e-6
    );
    assert!((hi - DVec3::new(RADIUS, RADIUS, 2.0)).abs().max_element() < 1e-6);
    // Its surface points: one per spacing² on the surface, slivers (0.026 m × 4 m on the
    // sides, fans on the caps) and all.
    let pts = mesh.surface_points(0.1);
    let area = 2.0 * PI * RADIUS * HEIGHT + 2.0 * PI * RADIUS * RADIUS;
    let ratio = pts.len() as f64 * 0.01 / area;
    assert!((ratio - 1.0).abs() < 0.01, "{} points: {ratio}", pts.len());
    assert!(pts.iter().all(|p| mesh.signed_distance(*p).abs() < 1e-6));
}

#[test]
fn a_cylinder_given_as_a_mesh_meets_the_cylinder_s_loads() {
    // The same coarse sheet pushed by the analytic cylinder and by its 192-sided prism, whose
    // surfaces lie 0.1 mm apart.
    let dir = tempdir("mesh-run");
    let file = dir.join("prism.stl");
    std::fs::write(&file, write_binary_stl(&prism())).unwrap();
    let run = |shape: &str, name: &str| {
        let s = Scenario::from_toml(&scenario(shape, 0.6)).unwrap();
        icepd::sim::run(&s, &dir.join(name), |_| {}).unwrap()
    };
    let a = run(&cylinder(), "cylinder");
    let b = run(
        &format!(
            "{}\nwaterline_entrance_m = {RADIUS}",
            mesh_at(file.to_str().unwrap())
        ),
        "mesh",
    );
    println!(
        "cylinder: mean {:.1} N, max {:.1} N, broken {}; mesh: mean {:.1} N, max {:.1} N, broken {}",
        a.mean_resistance_n,
        a.max_resistance_n,
        a.broken_bonds,
        b.mean_resistance_n,
        b.max_resistance_n,
        b.broken_bonds
    );
    assert!(a.mean_resistance_n > 1e3, "the cylinder meets the ice");
    // First contact within a step: the prism's corners are the cylinder's rounded to f32.
    assert!(
        (a.mean_window_s[0] - b.mean_window_s[0]).abs() <= 1.5 * a.dt_s,
        "first contact {:?} vs {:?}",
        a.mean_window_s,
        b.mean_window_s
    );
    // Until the first bond breaks, the same contact row by row: the structures are placed by
    // their foremost surface particles, which sit 6 µm apart, 3 µs at 2 m/s.
    let rows = |name: &str| -> Vec<(f64, u64)> {
        std::fs::read_to_string(dir.join(name).join("ice_load.csv"))
            .unwrap()
            .lines()
            .skip(1)
            .map(|l| {
                let c: Vec<&str> = l.split(',').collect();
                (c[4].parse().unwrap(), c[6].parse().unwrap())
            })
            .collect()
    };
    let (ra, rb) = (rows("cylinder"), rows("mesh"));
    assert_eq!(ra.len(), rb.len());
    let mut compared = 0;
    for (x, y) in ra.iter().zip(&rb).take_while(|(x, y)| x.1 == 0 && y.1 == 0) {
        assert!(
            (x.0 - y.0).abs() <= 0.01 * x.0.abs() + 1.0,
            "{x:?} vs {y:?}"
        );
        compared += usize::from(x.0.abs() > 1e3);
    }
    assert!(
        compared >= 2,
        "{compared} loaded rows before the first break"
    );
    // After it, rounding-level differences send the fragments different ways (a 1 mm track
    // offset moves the demo's mean by up to 26%, `docs/results/mesh-parity/`): the means and
    // maxima agree to a few per cent, the broken bonds to some 20%.
    let rel = |x: f64, y: f64| (x - y).abs() / y.abs();
    assert!(rel(b.mean_resistance_n, a.mean_resistance_n) < 0.1);
    assert!(rel(b.max_resistance_n, a.max_resistance_n) < 0.2);
    assert!(
        rel(b.broken_bonds as f64, a.broken_bonds as f64) < 0.25,
        "{} vs {}",
        b.broken_bonds,
        a.broken_bonds
    );
    // The engaged window: one radius of travel after first contact, as given.
    let [ea, _] = a.engaged_window_s.unwrap();
    let [eb, _] = b.engaged_window_s.unwrap();
    let (fa, fb) = (a.mean_window_s[0], b.mean_window_s[0]);
    assert!(((eb - fb) - (ea - fa)).abs() < 1e-9, "{ea} {eb}");
}

#[test]
fn a_relative_mesh_path_is_taken_from_the_scenario_s_folder() {
    let dir = tempdir("mesh-path");
    std::fs::write(dir.join("prism.stl"), write_binary_stl(&prism())).unwrap();
    let text = scenario(&mesh_at("prism.stl"), 0.1);
    let resolved = with_paths_from(&text, &dir);
    let s = Scenario::from_toml(&resolved).unwrap();
    match &s.structure.shape {
        ShapeConfig::Mesh(m) => {
            assert!(m.file.is_absolute(), "{}", m.file.display());
            assert_eq!(
                m.file.canonicalize().unwrap(),
                dir.join("prism.stl").canonicalize().unwrap()
            );
        }
        other => panic!("{other:?}"),
    }
    // The checkpoint hash covers the file's content: an edited mesh is another run.
    let before = s.physics_hash();
    let mut tris = prism();
    tris.iter_mut().flatten().for_each(|v| v.x *= 1.01);
    std::fs::write(dir.join("prism.stl"), write_binary_stl(&tris)).unwrap();
    assert_ne!(s.physics_hash(), before);
    std::fs::write(dir.join("prism.stl"), write_binary_stl(&prism())).unwrap();
    assert_eq!(s.physics_hash(), before);
    // Text without a mesh comes back as it was (with its line numbers).
    let plain = scenario(&cylinder(), 0.1);
    assert_eq!(with_paths_from(&plain, &dir), plain);
}

#[test]
fn a_missing_or_open_mesh_is_refused_naming_the_file() {
    let dir = tempdir("mesh-errors");
    let missing = dir.join("nowhere.stl");
    let e = Scenario::from_toml(&scenario(&mesh_at(missing.to_str().unwrap()), 0.1))
        .unwrap_err()
        .to_string();
    println!("{e}");
    assert!(e.contains("structure.shape.file"), "{e}");
    assert!(
        e.contains("nowhere.stl") && e.contains("cannot read"),
        "{e}"
    );

    let mut open = prism();
    open.pop(); // one top triangle short
    let file = dir.join("open.stl");
    std::fs::write(&file, write_binary_stl(&open)).unwrap();
    let e = Scenario::from_toml(&scenario(&mesh_at(file.to_str().unwrap()), 0.1))
        .unwrap_err()
        .to_string();
    println!("{e}");
    assert!(
        e.contains("structure.shape.file") && e.contains("open.stl"),
        "{e}"
    );
    assert!(e.contains("not closed: 3 edges"), "{e}");

    let e = Scenario::from_toml(&scenario(
        &format!(
            "{}\nscale = -1.0",
            mesh_at(dir.join("prism.stl").to_str().unwrap())
        ),
        0.1,
    ))
    .unwrap_err()
    .to_string();
    assert!(e.contains("structure.shape.scale = -1"), "{e}");
    let e = Scenario::from_toml(&scenario(&format!("{}\ncolour = 1", mesh_at("x.stl")), 0.1))
        .unwrap_err()
        .to_string();
    assert!(e.contains("colour"), "unknown keys are refused: {e}");
}

#[test]
fn every_shape_exports_a_closed_mesh_of_its_own_distance() {
    use icepd::bodies::mesh::TriMesh;
    use icepd::bodies::{
        Cone, ConeConfig, Shape, ShipBow, ShipBowConfig, Sphere, SphereConfig, VerticalCylinder,
        VerticalCylinderConfig,
    };
    let shapes = [
        (
            "ship_bow",
            Shape::ShipBow(ShipBow::new(&ShipBowConfig::paper()).unwrap()),
        ),
        (
            "vertical_cylinder",
            Shape::VerticalCylinder(
                VerticalCylinder::new(&VerticalCylinderConfig {
                    radius_m: RADIUS,
                    height_m: HEIGHT,
                    waterline_z_m: None,
                })
                .unwrap(),
            ),
        ),
        (
            "cone",
            Shape::Cone(
                Cone::new(&ConeConfig {
                    base_radius_m: 3.0,
                    top_radius_m: 0.0,
                    height_m: 3.0,
                    waterline_z_m: 1.5,
                })
                .unwrap(),
            ),
        ),
        (
            "sphere",
            Shape::Sphere(Sphere::new(&SphereConfig { radius_m: 2.0 }).unwrap()),
        ),
    ];
    for (name, shape) in shapes {
        let spacing = 0.125;
        let mesh =
            TriMesh::new(&shape.triangles(spacing)).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(!mesh.was_flipped(), "{name} is written outward");
        let (lo, hi) = shape.bounding_box();
        let pad = DVec3::splat(0.5);
        let mut worst: f64 = 0.0;
        let n = 24;
        for i in 0..n {
            for j in 0..n {
                for k in 0..n {
                    let f = |a: usize| (a as f64 + 0.5) / n as f64;
                    let p = lo - pad + (hi - lo + 2.0 * pad) * DVec3::new(f(i), f(j), f(k));
                    let (a, b) = (shape.signed_distance(p), mesh.signed_distance(p));
                    worst = worst.max((a - b).abs());
                    if a.abs() > 0.01 {
                        assert_eq!(a.signum(), b.signum(), "{name} at {p}: {a} vs {b}");
                    }
                }
            }
        }
        let (mlo, mhi) = mesh.bounding_box();
        println!(
            "{name}: {} triangles, volume {:.4} m³, largest |Δd| {worst:.2e} m, box {mlo} – {mhi}",
            mesh.triangle_count(),
            mesh.volume()
        );
        assert!(worst < 0.01, "{name}: mesh and shape differ by {worst} m");
        // The enclosed volume against the solid's closed form (the bow's: its sections, the
        // waterline moved forward by z·cot β and cut at x = −L, integrated over z).
        let pi = std::f64::consts::PI;
        let volume = match &shape {
            Shape::ShipBow(b) => {
                let c = b.config();
                let cot = 1.0 / c.stem_angle_deg.to_radians().tan();
                let (zb, zt) = (-c.draught_m, c.depth_m - c.draught_m);
                let (nz, ns) = (400, 2000);
                (0..nz)
                    .map(|k| {
                        let z = zb + (zt - zb) * (k as f64 + 0.5) / nz as f64;
                        let span = z * cot + c.length_m;
                        let area: f64 = (0..ns)
                            .map(|i| {
                                let s = span * (i as f64 + 0.5) / ns as f64;
                                2.0 * b.waterline_half_breadth(s) * span / ns as f64
                            })
                            .sum();
                        area * (zt - zb) / nz as f64
                    })
                    .sum::<f64>()
            }
            Shape::VerticalCylinder(_) => pi * RADIUS * RADIUS * HEIGHT,
            Shape::Cone(_) => pi * 3.0 * (3.0f64 * 3.0) / 3.0,
            Shape::Sphere(_) => 4.0 / 3.0 * pi * 8.0,
            Shape::Mesh(_) => unreachable!(),
        };
        let rel = mesh.volume() / volume - 1.0;
        println!(
            "{name}: volume {:.4} m³ against {volume:.4} m³ ({:+.3}%)",
            mesh.volume(),
            100.0 * rel
        );
        assert!(
            rel.abs() < 5e-3,
            "{name}: volume {} against {volume}",
            mesh.volume()
        );
        // Corners on the surface: the mesh is inscribed, its box inside the shape's and within
        // the same 0.01 m of it.
        for (m, s) in [(mlo, lo), (mhi, hi)] {
            assert!((m - s).abs().max_element() < 0.01, "{name}: box {m} vs {s}");
        }
        assert!(
            mlo.cmpge(lo - 1e-9).all() && mhi.cmple(hi + 1e-9).all(),
            "{name}"
        );
    }
}
