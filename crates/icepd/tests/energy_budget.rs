//! The energy budget of a run (`Simulation::energy_budget`): the energy the broken bonds took
//! with them, and the balance W = K + U_bonds + E_fracture + U_water (+ the rest) where every
//! force is conservative.

mod common;
use common::{budget_cylinder as cylinder, run_budget};
use icepd::bonds::{PdBody, Real, SurfaceCorrection};
use icepd::lattice::{Lattice, PartialVolume};
use icepd::material::Pmb;

/// A uniaxial stretch ε = 1.5 s0 along x breaks the bonds whose direction has n_x² > 1/1.5
/// (their stretch ≈ ε n_x²) and keeps the others: the energy before is that of the bonds kept
/// plus the tally of those broken, to rounding.
#[test]
fn broken_bonds_take_exactly_their_elastic_energy() {
    let dx = 0.01;
    let s0 = 1e-3;
    let l = Lattice::new([10, 8, 6], dx, [0.0; 3]);
    let pmb = Pmb {
        youngs_modulus: 1.8e9,
        density: 920.0,
        s0_tension: s0,
        s0_compression: 3e-3,
        horizon: 3.015 * dx,
    };
    for correction in [SurfaceCorrection::Off, SurfaceCorrection::EnergyBending] {
        let mut body = PdBody::new(l.clone(), pmb.clone(), PartialVolume::Linear, correction);
        for i in 0..body.len() {
            let x = l.position(i)[0];
            body.u[0][i] = (1.5 * s0 * x) as Real;
        }
        let before = body.elastic_energy();
        body.compute_bond_forces();
        let broken = body.bonds_broken();
        let kept = body.elastic_energy();
        let tally = body.broken_bond_energy(0);
        assert!(
            broken > 1000 && kept > 0.0,
            "{correction:?}: {broken} broken, {kept} J kept"
        );
        assert!(
            ((kept + tally) / before - 1.0).abs() < 1e-5,
            "{correction:?}: {before} J before, {kept} J kept + {tally} J broken"
        );
        // Nothing new: nothing more.
        assert_eq!(body.broken_bond_energy(body.broken_pairs.len()), 0.0);
    }
}

/// A vertical cylinder pushed through a sheet at 2 m/s with every force conservative: Eq. 9's
/// buoyancy, no drag, damping, friction or crushing cap, the exact-surface wall without its
/// rebound limit. What the structure put in is found again, to the integration error: the
/// rest is a few per cent of the work and halves with the time step.
#[test]
fn the_budget_closes_when_every_force_is_conservative() {
    let mut rest = Vec::new();
    for safety in [0.8, 0.4] {
        let s = cylinder(
            "[contact]\nexit_speed_m_s = 1000.0\n",
            &format!("safety = {safety}\n"),
        );
        let (sim, b) = run_budget(&s);
        let work = b.structure_work_j;
        let frac = b.fracture_j.unwrap();
        let r = b.remainder_j.unwrap() / b.structure_work_j;
        assert!(
            sim.ice.bonds_broken() > 10_000 && frac > 0.2 * work,
            "safety {safety}: {} broken, fracture {frac} J of {work} J",
            sim.ice.bonds_broken()
        );
        assert!(
            b.kinetic_j > 0.1 * work && b.water_potential_j > 0.05 * work,
            "safety {safety}: {b:?}"
        );
        eprintln!("safety {safety}: {b:?}, rest {r:.4} of the work");
        rest.push(r);
    }
    assert!(rest[0].abs() < 0.08, "rest {:.3} of the work", rest[0]);
    assert!(
        rest[1].abs() < 0.6 * rest[0].abs() + 0.005,
        "rest {rest:?}: no first order"
    );
}

/// −dU/dz of `forces::water_potential_energy` is the vertical force `add_gravity_buoyancy`
/// applies (force density × V), for Eq. 9 and for both laws of the hydrostatic sheet (its wet
/// bottom layer and its dry interior), at heights above, across and below the waterline.
#[test]
fn water_potential_is_the_integral_of_the_water_force() {
    use icepd::forces::{self, Water, WaterFaces};
    let dx = 0.125;
    let l = Lattice::new([6, 5, 4], dx, [0.0, 0.0, -0.45]);
    let pmb = Pmb {
        youngs_modulus: 1.8e9,
        density: 920.0,
        s0_tension: 1.0,
        s0_compression: 1.0,
        horizon: 3.015 * dx,
    };
    let mut body = PdBody::new(l.clone(), pmb, PartialVolume::Off, SurfaceCorrection::Off);
    let z_ref: Vec<Real> = (0..body.len()).map(|i| l.position(i)[2] as Real).collect();
    let water = Water::default();
    let vol = l.volume();
    let hydro = WaterFaces::new(&body, Vec::new());
    let layer = 6 * 5;
    let mut checked = 0;
    for faces in [None, Some(&hydro)] {
        // A particle of the bottom layer (wet face) and one of the top layer (dry inside).
        for i in [7, 3 * layer + 8] {
            for dz in [0.31, 0.12, 0.033, -0.021, -0.17, -0.6] {
                let h = 1e-3;
                let mut at = |d: f64| {
                    body.u[2][i] = d as Real;
                    forces::water_potential_energy(&body, &z_ref, &water, faces)
                };
                let du = (at(dz + h) - at(dz - h)) / (2.0 * h);
                body.u[2][i] = dz as Real;
                for k in 0..3 {
                    body.force[k].iter_mut().for_each(|f| *f = 0.0);
                }
                forces::add_gravity_buoyancy(&mut body, &z_ref, &water, faces);
                let f = body.force[2][i] as f64 * vol;
                assert!(
                    (du + f).abs() <= 2e-3 * f.abs().max(1.0),
                    "{} particle {i}, u_z = {dz}: −dU/dz = {} N, force {f} N",
                    if faces.is_some() {
                        "hydrostatic"
                    } else {
                        "Eq. 9"
                    },
                    -du
                );
                body.u[2][i] = 0.0;
                checked += 1;
            }
        }
    }
    assert_eq!(checked, 24);
}

/// The same cylinder with the forces that have no potential on: quadratic drag on broken ice,
/// linear damping, Coulomb friction μ = 0.15 and the hull's rebound limit, the sheet breaking;
/// then also a 1 MPa crushing cap, under which the hull crushes its way through without
/// breaking the sheet. Those forces take a large share of the work, and once their tallies
/// and the contact's elastic energy are counted the budget closes as tightly as the
/// conservative one; without them it would not.
#[test]
fn the_budget_closes_with_crushing_drag_friction_and_the_rebound_limit() {
    for cap in [0.0, 1.0e6] {
        let s = cylinder(
            &format!(
                "[water]\ndrag_coefficient = 1.0\ndamping_per_s = 2.0\n[contact]\nfriction = 0.15\nexit_speed_m_s = 0.2\ncrushing_pressure_pa = {cap}\n"
            ),
            "",
        );
        let (_, b) = run_budget(&s);
        let work = b.structure_work_j;
        let d = b.dissipated.unwrap();
        eprintln!("cap {cap} Pa: {b:?}");
        let mut terms = vec![
            ("drag", d.water_drag_j),
            ("damping", d.water_damping_j),
            ("friction", d.hull_friction_j),
            ("rebound limit", d.hull_rebound_j),
        ];
        if cap > 0.0 {
            // The hull crushes a channel without breaking the sheet: most of the work.
            assert!(
                d.hull_crushing_j > 0.6 * work && d.hull_crushing_j < work,
                "crushing {} J of {work} J",
                d.hull_crushing_j
            );
            assert!(b.fracture_j.unwrap() < 0.01 * work, "{b:?}");
        } else {
            terms.push(("fracture", b.fracture_j.unwrap()));
        }
        for (name, x) in terms {
            assert!(x > 1e-4 * work, "cap {cap} Pa: {name}: {x} J of {work} J");
        }
        let rest = b.remainder_j.unwrap();
        assert!(
            d.total_j() > 0.1 * work,
            "cap {cap} Pa: dissipated {} J of {work} J",
            d.total_j()
        );
        assert!(
            rest.abs() < 0.05 * work,
            "cap {cap} Pa: rest {rest} J of {work} J after {} J dissipated",
            d.total_j()
        );
    }
}

/// −dφ/dd of the exact surface's elastic potential is its wall force up to the knee (the cap,
/// or the surface), and zero past it, where pushing further is crushing, not storing.
#[test]
fn wall_potential_is_the_integral_of_the_wall_force_up_to_the_knee() {
    use icepd::contact::{surface_wall_force, surface_wall_potential, WallKnee};
    let (c_sh, dx) = (5.0 * 3.0e15, 0.125);
    let range = dx;
    let wall0 = surface_wall_force(c_sh, dx, range, 0.0);
    for cap in [0.0, 0.3 * wall0] {
        let knee = WallKnee::new(c_sh, dx, range, cap);
        if cap > 0.0 {
            assert!((surface_wall_force(c_sh, dx, range, knee.knee) / cap - 1.0).abs() < 1e-9);
            assert!(knee.knee > 0.0 && knee.top == cap);
        } else {
            assert_eq!((knee.knee, knee.top), (0.0, wall0));
        }
        assert_eq!(surface_wall_potential(c_sh, dx, range, &knee, range), 0.0);
        for t in [-0.5, -0.1, 0.05, 0.2, 0.4, 0.6, 0.8, 0.95] {
            let d = t * range;
            let h = 1e-7 * range;
            let phi = |d: f64| surface_wall_potential(c_sh, dx, range, &knee, d);
            let force = -(phi(d + h) - phi(d - h)) / (2.0 * h);
            let expected = if d > knee.knee {
                surface_wall_force(c_sh, dx, range, d)
            } else {
                0.0
            };
            assert!(
                (force - expected).abs() <= 1e-5 * wall0,
                "cap {cap}, d = {d}: −dφ/dd = {force}, wall {expected}"
            );
        }
    }
}

/// −∇ of `contact::ice_contact_energy` is the ice–ice contact force `IceContact::apply` gives
/// (force density × V), on a sheet the cylinder has broken: at the particles with the largest
/// contact forces, by central differences in each direction.
///
/// Which pairs are in contact when the run ends is chaotic (session 36, on the AVX-512 kernel:
/// none, where the portable kernel had left some), so six broken pairs spread over the
/// broken-bond list are also set at 0.7 of the contact range.
#[test]
fn ice_contact_energy_is_the_potential_of_the_ice_contact_force() {
    use icepd::contact::{ice_contact_energy, ice_ice_range, IceContact};
    let s = cylinder("[contact]\nexit_speed_m_s = 1000.0\n", "");
    let (mut sim, b) = run_budget(&s);
    let params = s.contact.clone();
    let range = ice_ice_range(&params, sim.ice.lattice.dx, sim.ice.pmb.s0_compression);
    let pairs = sim.ice.broken_pairs.clone();
    assert!(pairs.len() >= 60, "{} broken bonds", pairs.len());
    for &(i, j) in pairs.iter().step_by(pairs.len() / 6).take(6) {
        let (i, j) = (i as usize, j as usize);
        let d: Vec<f64> = (0..3)
            .map(|k| sim.pos[k][i] as f64 - sim.pos[k][j] as f64)
            .collect();
        let r = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        for (k, dk) in d.iter().enumerate() {
            sim.pos[k][i] = (sim.pos[k][j] as f64 + dk / r * 0.7 * range) as Real;
        }
    }
    let u = ice_contact_energy(&sim.ice, &sim.pos, &params);
    assert!(
        u > 0.0,
        "U = {u} J after placing pairs in contact (at the run's end {b:?})"
    );
    // The list-based contact alone (the AVX-512 kernel would take the nearest neighbours).
    sim.ice.set_kernel_contact(None);
    let n = sim.ice.len();
    for k in 0..3 {
        sim.ice.force[k].iter_mut().for_each(|f| *f = 0.0);
    }
    IceContact::new(n).apply(&mut sim.ice, &sim.pos, &params, None, sim.dt);
    let v = sim.ice.lattice.volume();
    let force = |i: usize| [0, 1, 2].map(|k| sim.ice.force[k][i] as f64 * v);
    let mut touched: Vec<(f64, usize)> = (0..n)
        .map(|i| {
            let f = force(i);
            ((f[0] * f[0] + f[1] * f[1] + f[2] * f[2]).sqrt(), i)
        })
        .filter(|(f, _)| *f > 0.0)
        .collect();
    eprintln!(
        "{} particles in contact, U = {u} J ({} J at the run's end)",
        touched.len(),
        b.ice_contact_j
    );
    assert!(touched.len() >= 2, "{} particles in contact", touched.len());
    touched.sort_by(|a, b| b.0.total_cmp(&a.0));
    let h = 2e-5;
    for &(fmax, i) in touched.iter().take(5) {
        let f = force(i);
        for (k, &fk) in f.iter().enumerate() {
            let x0 = sim.pos[k][i];
            let mut at = |x: f64| {
                sim.pos[k][i] = x as Real;
                ice_contact_energy(&sim.ice, &sim.pos, &params)
            };
            let (xp, xm) = (x0 as f64 + h, x0 as f64 - h);
            let (ep, em) = (at(xp), at(xm));
            sim.pos[k][i] = x0;
            let (xp, xm) = ((xp as Real) as f64, (xm as Real) as f64);
            let grad = -(ep - em) / (xp - xm);
            assert!(
                (grad - fk).abs() < 2e-3 * fmax,
                "particle {i}, axis {k}: −dU/dx = {grad} N, contact force {fk} N (|F| {fmax} N)"
            );
        }
    }
}

/// The paper's hull of particles (`structure_model = "particles"`) with the 1 MPa cap: its
/// force is no gradient, so its budget cannot close as the exact surface's does, but past the
/// cap it stores nothing, and the crushing it then does is booked. Before it was, the rest was
/// most of the work (55% of W on the thread-parity bow).
#[test]
fn the_particle_hull_books_its_crushing() {
    let s = cylinder(
        "[contact]\nstructure_model = \"particles\"\ncrushing_pressure_pa = 1.0e6\n",
        "",
    );
    let (_, b) = run_budget(&s);
    let work = b.structure_work_j;
    let d = b.dissipated.unwrap();
    let rest = b.remainder_j.unwrap();
    eprintln!(
        "particle hull, 1 MPa: {b:?}, rest {:.4} of the work",
        rest / work
    );
    assert!(
        d.hull_crushing_j > 0.5 * work && d.hull_crushing_j < work,
        "crushing {} J of {work} J",
        d.hull_crushing_j
    );
    assert!(rest.abs() < 0.1 * work, "rest {rest} J of {work} J");
}
