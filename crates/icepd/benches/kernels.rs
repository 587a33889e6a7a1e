//! Criterion benchmarks of the hot paths, the same cases as `icepd bench` (docs/performance.md):
//!
//! - `plate/step`: bond forces, bond breaking and velocity-Verlet integration on the paper's
//!   200 × 240 × 4 plate (dx = 0.125 m, δ = 3.015 dx, no corrections: LAMMPS's set-up);
//! - `plate/bond_forces`: the bond forces alone;
//! - `plate/bond_forces_corrected`: the same with icepd's full-model corrections
//!   (energy-bending surface correction, linear partial volumes), per bond and with the
//!   uniform factors (`PdBody::set_uniform_bond_factors`);
//! - `ship/contact`: structure–ice and ice–ice contact with the paper's 5.1 bow pressed 0.2 m
//!   into the sheet;
//! - `ship/step`: a full ship step of that case (bonds, contact, buoyancy, integration);
//! - `ship/contact_full_model`: the contact of `icepd-5.1-level-ice.toml` (crushing cap,
//!   friction) at the same place;
//! - `water/forces_with_drag`: gravity, Eq. 9's buoyancy and the quadratic drag on the plate's
//!   192,000 particles, every one moving and exposed (the drag's worst case);
//! - `panels/loads_{500,2000,8000}`: the most loaded hull panel of each default size (0.5, 1,
//!   2, 4 m) for that many ice particles in contact over a 20 × 6 m stretch of a 40 × 8 m
//!   hull wall (surface points every 6.25 cm), what a run does at every step.
//!
//!     cargo bench -p icepd --bench kernels
//!
//! Thread count: rayon's default (all cores), or `RAYON_NUM_THREADS`.

use criterion::{criterion_group, criterion_main, Criterion};
use icepd::bonds::{PdBody, Real, SurfaceCorrection};
use icepd::integrator::{self, BoundaryGroups};
use icepd::lattice::{Lattice, PartialVolume};
use icepd::material::Pmb;
use icepd::scenario::Scenario;
use icepd::sim::Simulation;
use std::hint::black_box;
use std::time::Duration;

/// The paper's plate with a small smooth velocity field, so that bonds stretch without
/// breaking (as `icepd bench --case plate`).
fn paper_plate() -> (PdBody, BoundaryGroups, f64) {
    paper_plate_with(PartialVolume::Off, SurfaceCorrection::Off)
}

fn paper_plate_with(pv: PartialVolume, sc: SurfaceCorrection) -> (PdBody, BoundaryGroups, f64) {
    let dx = 0.125;
    let lattice = Lattice::new([200, 240, 4], dx, [0.0; 3]);
    let mut pmb = Pmb::paper_ice(3.015 * dx);
    pmb.s0_compression = pmb.s0_tension;
    let mut body = PdBody::new(lattice, pmb, pv, sc);
    for i in 0..body.len() {
        let p = body.lattice.position(i);
        body.v[2][i] = (1e-3 * (p[0] * 0.3).sin() * (p[1] * 0.2).cos()) as Real;
    }
    let bc = BoundaryGroups::free(body.len());
    let dt = 0.8 * body.stable_time_step(0.0);
    body.compute_bond_forces();
    (body, bc, dt)
}

fn plate(c: &mut Criterion) {
    let (mut body, bc, dt) = paper_plate();
    let mut g = c.benchmark_group("plate");
    g.sample_size(30).measurement_time(Duration::from_secs(5));
    g.bench_function("step", |b| {
        b.iter(|| {
            integrator::kick_drift(&mut body, &bc, dt);
            black_box(body.compute_bond_forces());
            integrator::kick(&mut body, &bc, dt);
        })
    });
    g.bench_function("bond_forces", |b| {
        b.iter(|| black_box(body.compute_bond_forces()))
    });
    let (mut body, _, _) =
        paper_plate_with(PartialVolume::Linear, SurfaceCorrection::EnergyBending);
    for (name, uniform) in [
        ("bond_forces_corrected_per_bond", false),
        ("bond_forces_corrected", true),
    ] {
        body.set_uniform_bond_factors(uniform);
        g.bench_function(name, |b| b.iter(|| black_box(body.compute_bond_forces())));
    }
    g.finish();
}

/// The paper's 5.1 case with the bow pressed 0.2 m into the sheet (as `icepd bench --case
/// ship`).
fn bow_in_sheet() -> Simulation {
    bow_in_sheet_of(include_str!("../../../scenarios/paper-5.1-level-ice.toml"))
}

fn bow_in_sheet_of(toml: &str) -> Simulation {
    let mut s = Scenario::from_toml(toml).expect("the shipped 5.1 scenario parses");
    s.run.snapshot_interval_s = 0.0;
    let mut sim = Simulation::new(&s).expect("the shipped 5.1 scenario builds");
    let range = 2.0 * s.contact.radius_factor * sim.ice.lattice.dx;
    sim.structure.position.x += s.structure.start_gap_m + range + 0.2;
    sim
}

fn ship(c: &mut Criterion) {
    let mut sim = bow_in_sheet();
    let mut g = c.benchmark_group("ship");
    g.sample_size(20).measurement_time(Duration::from_secs(5));
    g.bench_function("contact", |b| b.iter(|| black_box(sim.contact_forces())));
    g.bench_function("step", |b| b.iter(|| black_box(sim.step())));
    // What a log line adds: the whole budget, and the ice–ice contact energy's search in it.
    g.bench_function("energy_budget", |b| {
        b.iter(|| black_box(sim.energy_budget(0.0)))
    });
    g.bench_function("ice_contact_energy", |b| {
        b.iter(|| {
            black_box(icepd::contact::ice_contact_energy(
                &sim.ice,
                &sim.pos,
                &sim.scenario.contact,
            ))
        })
    });
    let mut full = bow_in_sheet_of(include_str!("../../../scenarios/icepd-5.1-level-ice.toml"));
    g.bench_function("contact_full_model", |b| {
        b.iter(|| black_box(full.contact_forces()))
    });
    g.finish();
}

fn water(c: &mut Criterion) {
    let (mut body, _, dt) = paper_plate();
    let n = body.len();
    let z_ref: Vec<Real> = (0..n)
        .map(|i| (body.lattice.position(i)[2] - 0.4) as Real)
        .collect();
    for i in 0..n {
        body.v[0][i] = (0.3 + 1e-3 * i as f64 % 0.1) as Real;
    }
    let exposed = vec![0.5 as Real; n];
    let water = icepd::forces::Water {
        drag_coefficient: 1.0,
        ..Default::default()
    };
    let mut g = c.benchmark_group("water");
    g.sample_size(30).measurement_time(Duration::from_secs(5));
    g.bench_function("forces_with_drag", |b| {
        b.iter(|| {
            black_box(icepd::forces::add_water_forces(
                &mut body,
                &z_ref,
                &water,
                None,
                Some(&exposed),
                dt,
            ))
        })
    });
    g.finish();
}

/// Hull panels read from `n` contact forces spread over a hull wall (`analysis::panels`).
fn panels(c: &mut Criterion) {
    use glam::DVec3;
    use icepd::analysis::panels::{default_sides, HullPanels};
    let s = 0.0625;
    let wall: Vec<DVec3> = (0..640)
        .flat_map(|i| (0..128).map(move |k| DVec3::new(0.0, i as f64 * s, k as f64 * s - 4.0)))
        .collect();
    let hull = HullPanels::new(&wall, s * s, &default_sides(0.25));
    // A fixed pseudo-random sequence (no RNG crate needed): positions and forces.
    let mut state = 0x2545_f491_4f6c_dd1du64;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut g = c.benchmark_group("panels");
    g.sample_size(20).measurement_time(Duration::from_secs(3));
    for n in [500, 2000, 8000] {
        let contacts: Vec<(DVec3, DVec3)> = (0..n)
            .map(|_| {
                let p = DVec3::new(
                    0.01 + 0.1 * next(),
                    10.0 + 20.0 * next(),
                    3.0 * next() - 3.0,
                );
                let f = DVec3::new(-1e4 * next(), 2e3 * (next() - 0.5), 3e3 * next());
                (p, f)
            })
            .collect();
        g.bench_function(format!("loads_{n}"), |b| {
            b.iter(|| black_box(hull.loads(&contacts)))
        });
    }
    g.finish();
}

criterion_group!(benches, plate, ship, water, panels);
criterion_main!(benches);
