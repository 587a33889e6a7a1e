//! Coulomb friction between ice particles in contact (`contact.ice_friction`): the pair law
//! against its closed form (μ|f_n| while sliding, η|v_t| below the slip speed, Newton's third
//! law to the bit), the power it books against what it takes out of a run (the energy budget
//! closes), and the same bits on any number of threads.

mod common;
use common::{budget_cylinder, run_budget};
use icepd::bonds::{PdBody, Real, SurfaceCorrection};
use icepd::contact::{ice_ice_range, ContactParams, IceContact, ICE_FRICTION_PARTNERS};
use icepd::lattice::{Lattice, PartialVolume};
use icepd::material::Pmb;
use icepd::scenario::Scenario;
use icepd::sim::Simulation;

const DX: f64 = 0.125;

/// How the pair of [`sliding_pair`] reaches the contact: from the list built at a rebuild, as
/// a bond broken since the last rebuild, or with a particle that moved more than half a skin
/// since it (a "fast" one, searched on its own).
#[derive(Clone, Copy, Debug)]
enum Path {
    List,
    Fresh,
    Fast,
}

/// Two particles whose bond broke in compression, pressed together along x by `strain`·dx,
/// particle 1 sliding past particle 0 at `v1` (m/s) along y: the force densities on both after
/// one contact evaluation with friction μ and step `dt`, and the power booked.
fn sliding_pair(strain: f64, v1: f64, mu: f64, dt: f64) -> ([f64; 3], [f64; 3], f64) {
    sliding_pair_by(Path::List, strain, v1, mu, dt)
}

/// [`sliding_pair`], the pair reaching the contact by `path`.
fn sliding_pair_by(
    path: Path,
    strain: f64,
    v1: f64,
    mu: f64,
    dt: f64,
) -> ([f64; 3], [f64; 3], f64) {
    let l = Lattice::new([2, 1, 1], DX, [0.0; 3]);
    let mut body = PdBody::new(
        l.clone(),
        Pmb::paper_ice(3.015 * DX),
        PartialVolume::Off,
        SurfaceCorrection::Off,
    );
    let params = ContactParams {
        ice_friction: mu,
        ..ContactParams::default()
    };
    let positions = |body: &PdBody| -> [Vec<Real>; 3] {
        std::array::from_fn(|k| {
            (0..2)
                .map(|i| l.position(i)[k] as Real + body.u[k][i])
                .collect()
        })
    };
    let mut contact = IceContact::new(2);
    // Fresh and fast: a first evaluation builds the list, with the pair intact at rest (fresh)
    // or already broken in tension 0.2 dx apart (fast: particle 1 then moves 0.22 dx, beyond
    // half a skin). List: the evaluation below is the rebuild.
    if let Path::Fast = path {
        body.u[0][1] = (0.2 * DX) as Real;
        body.compute_bond_forces();
        assert_eq!(body.bond_between(0, 1), Some(false));
    }
    if !matches!(path, Path::List) {
        let pos = positions(&body);
        contact.apply(&mut body, &pos, &params, None, dt);
    }
    body.u[0][1] = (-strain * DX) as Real;
    body.v[1][1] = v1 as Real;
    body.compute_bond_forces();
    assert_eq!(body.bond_between(0, 1), Some(false), "the bond broke");
    for k in 0..3 {
        body.force[k].fill(0.0);
    }
    let pos = positions(&body);
    contact.apply(&mut body, &pos, &params, None, dt);
    assert_eq!(contact.rebuilds, 1, "{path:?}: one rebuild");
    assert_eq!(
        contact.fast,
        usize::from(matches!(path, Path::Fast)),
        "{path:?}"
    );
    let f = |i: usize| std::array::from_fn(|k| body.force[k][i] as f64);
    (f(0), f(1), contact.friction_w)
}

#[test]
fn every_contact_path_applies_the_same_friction() {
    for (v1, dt) in [(0.5, 1e-9), (1e-4, 5e-5)] {
        let list = sliding_pair(0.02, v1, 0.3, dt);
        assert!(list.0[1] > 0.0 && list.2 > 0.0, "{list:?}");
        for path in [Path::Fresh, Path::Fast] {
            let other = sliding_pair_by(path, 0.02, v1, 0.3, dt);
            assert_eq!(other, list, "{path:?}, v_t = {v1} m/s");
        }
    }
}

/// Eq. 10's normal force density on particle 0 (N/m³, along −x) at compression `strain`.
fn normal_force(strain: f64) -> f64 {
    let pmb = Pmb::paper_ice(3.015 * DX);
    let range = ice_ice_range(&ContactParams::default(), DX, pmb.s0_compression);
    5.0 * pmb.micro_modulus() * (1.0 - (1.0 - strain) * DX / range) * DX.powi(3)
}

#[test]
fn a_sliding_pair_feels_coulomb_friction_against_its_sliding() {
    let strain = 0.02;
    let fn_expected = normal_force(strain);
    let rho = Pmb::paper_ice(1.0).density;
    let v1 = 0.5;
    for mu in [0.1, 0.3, 1.0] {
        // A short step: the viscous limit lies far above μ|f_n| at 0.5 m/s.
        let dt = 1e-9;
        assert!(rho / (2.0 * ICE_FRICTION_PARTNERS * dt) * v1 > 10.0 * mu * fn_expected);
        let (f0, f1, power) = sliding_pair(strain, v1, mu, dt);
        // Normal: Eq. 10 pushes 0 towards −x, as without friction.
        assert!(
            (f0[0] + fn_expected).abs() < 1e-5 * fn_expected,
            "μ = {mu}: normal {} against {fn_expected}",
            f0[0]
        );
        // Tangential: particle 1 slides along +y past 0, so friction drags 0 along +y with
        // μ|f_n| and holds 1 back with the opposite force, to the bit.
        assert!(
            (f0[1] / (mu * fn_expected) - 1.0).abs() < 1e-5,
            "μ = {mu}: tangential {} against μ|f_n| = {}",
            f0[1],
            mu * fn_expected
        );
        assert_eq!(f0[2], 0.0);
        for k in 0..3 {
            assert_eq!(f1[k], -f0[k], "μ = {mu}: Newton's third law, component {k}");
        }
        // The power it booked: |f_t| |v_t| V.
        let expected = mu * fn_expected * v1 * DX.powi(3);
        assert!(
            (power / expected - 1.0).abs() < 1e-5,
            "μ = {mu}: {power} W against {expected} W"
        );
    }
}

#[test]
fn below_the_slip_speed_friction_is_viscous_and_cannot_reverse_the_sliding() {
    let strain = 0.02;
    let mu = 0.3;
    let dt = 5e-5;
    let rho = Pmb::paper_ice(1.0).density;
    let eta = rho / (2.0 * ICE_FRICTION_PARTNERS * dt);
    let slip = mu * normal_force(strain) / eta;
    for v1 in [0.01 * slip, 0.5 * slip] {
        let (f0, f1, _) = sliding_pair(strain, v1, mu, dt);
        assert!(
            (f0[1] / (eta * v1) - 1.0).abs() < 1e-4,
            "v_t = {v1} m/s: {} against η v_t = {}",
            f0[1],
            eta * v1
        );
        assert_eq!(f1[1], -f0[1]);
        // Even from 12 such pairs at once, one step changes the relative sliding speed by
        // 2·12·f_t Δt/ρ ≤ v_t: it can stop it, not reverse it.
        let change = 2.0 * ICE_FRICTION_PARTNERS * f0[1] * dt / rho;
        assert!(change <= v1 * (1.0 + 1e-5), "{change} against {v1}");
    }
    // Above it: Coulomb's μ|f_n| whatever the speed.
    let (f_slow, ..) = sliding_pair(strain, 2.0 * slip, mu, dt);
    let (f_fast, ..) = sliding_pair(strain, 20.0 * slip, mu, dt);
    assert!((f_fast[1] / f_slow[1] - 1.0).abs() < 1e-5);
}

#[test]
fn no_friction_without_contact_or_without_sliding_or_without_mu() {
    // Apart (stretched, no contact): nothing at all.
    let (f0, _, p) = sliding_pair(-0.001, 0.5, 0.3, 1e-7);
    assert_eq!((f0, p), ([0.0; 3], 0.0));
    // Pressed but not sliding: the normal force only.
    let (f0, _, p) = sliding_pair(0.02, 0.0, 0.3, 1e-7);
    assert_eq!((f0[1], f0[2], p), (0.0, 0.0, 0.0));
    // μ = 0: the same forces as without the key (Eq. 10 as published).
    let (a, _, p) = sliding_pair(0.02, 0.5, 0.0, 1e-7);
    assert_eq!((a[1], p), (0.0, 0.0));
}

/// The cylinder of `tests/energy_budget.rs` (R = 0.8 m at 2 m/s through a 5 × 5 × 0.6 m sheet,
/// 0.5 s, every other force conservative), with ice–ice friction μ.
fn cylinder(mu: f64) -> Scenario {
    budget_cylinder(
        &format!("[contact]\nexit_speed_m_s = 1000.0\nice_friction = {mu}\n"),
        "",
    )
}

#[test]
fn the_budget_closes_with_ice_friction() {
    let (sim, b) = run_budget(&cylinder(0.3));
    let work = b.structure_work_j;
    let d = b.dissipated.unwrap();
    eprintln!("{b:?}");
    assert!(sim.ice.bonds_broken() > 10_000);
    // The crushed ice rubs on itself and on the sheet: a real share of the work.
    assert!(
        d.ice_friction_j > 0.02 * work && d.ice_friction_j < work,
        "ice friction {} J of {work} J",
        d.ice_friction_j
    );
    // Everything else is conservative here: what friction took is what the budget misses.
    let rest = b.remainder_j.unwrap();
    assert!(
        rest.abs() < 0.05 * work,
        "rest {rest} J of {work} J after {} J of ice friction",
        d.ice_friction_j
    );
    // Without the friction tally the budget would not close.
    assert!(d.ice_friction_j > 2.0 * rest.abs(), "{b:?}");
}

#[test]
fn ice_friction_does_not_depend_on_the_thread_count() {
    let s = cylinder(0.3);
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| {
                let mut sim = Simulation::new(&s).unwrap();
                let mut loads = Vec::new();
                for _ in 0..(0.1 / sim.dt) as usize {
                    loads.push(sim.step());
                }
                let u: Vec<Real> = sim.ice.u.iter().flatten().copied().collect();
                (loads, u, sim.dissipated.ice_friction_j)
            })
    };
    let (l1, u1, f1) = run(1);
    let (l2, u2, f2) = run(2);
    assert!(f1 > 0.0, "friction acted");
    assert_eq!(l1, l2);
    assert_eq!(u1, u2);
    assert_eq!(f1.to_bits(), f2.to_bits());
}
