//! Parity: the single pass of the water's forces (`forces::add_water_forces`, what a run
//! calls) gives the bits of gravity–buoyancy, damping and drag computed particle by particle
//! from their definitions — the hydrostatic model's intact sheet and wet bottom faces found
//! from the broken bonds here, not from the flags `WaterFaces` keeps up to date as bonds
//! break.
#![allow(clippy::needless_range_loop)] // particle i, component k: parallel arrays
mod common;
use common::PARKED_CYLINDER;
use icepd::analysis::fragments;
use icepd::bonds::Real;
use icepd::forces::{self, Water};
use icepd::scenario::Scenario;
use icepd::sim::Simulation;

fn sheet(buoyancy: &str, damping_per_s: f64) -> Simulation {
    let s = Scenario::from_toml(&format!(
        r#"
title = "water forces parity"
[ice]
length_m = 3.0
width_m = 2.5
thickness_m = 0.5
layers = 4
fixed_edges = ["x+", "y-", "y+"]
[water]
buoyancy = "{buoyancy}"
drag_coefficient = 1.0
damping_per_s = {damping_per_s}
{PARKED_CYLINDER}[run]
duration_s = 0.1
snapshot_interval_s = 0.0
vtk = false
images = false
"#
    ))
    .unwrap();
    Simulation::new(&s).unwrap()
}

/// A cheap deterministic hash in [0, 1).
fn unit(k: usize) -> f64 {
    let mut x = (k as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ 0xD1B5_4A32_D192_ED03;
    x ^= x >> 31;
    x = x.wrapping_mul(0xBF58_476D_1CE4_E5B9);
    x ^= x >> 29;
    (x >> 11) as f64 / (1u64 << 53) as f64
}

/// The forces of the water on every particle, one at a time, as the definitions read.
fn reference(sim: &Simulation, hydrostatic: bool, dt: f64, f0: &[Vec<Real>; 3]) -> [Vec<Real>; 3] {
    let b = &sim.ice;
    let l = &b.lattice;
    let w: &Water = &sim.scenario.water;
    let (dx, rho) = (l.dx, b.pmb.density);
    let n = b.len();
    let layer = l.nx * l.ny;
    // The intact sheet: the largest fragment (the cut pieces are small).
    let (id, sizes) = fragments(b);
    let big = (0..sizes.len())
        .max_by_key(|&k| (sizes[k], usize::MAX - k))
        .unwrap() as u32;
    let in_sheet = |i: usize| id[i] == big;
    // Bottom face open: the bond to the particle below is broken, or there is none.
    let mut bond_below = vec![false; n];
    b.for_each_bond(|oi, i, j| {
        let (lo, hi) = (i.min(j), i.max(j));
        if hi - lo == layer && hi % l.nx == lo % l.nx && b.is_alive(oi, i) {
            bond_below[hi] = true;
        }
    });
    let wet = |i: usize| !bond_below[i] && (i < layer || !in_sheet(i - layer));
    let mut lost = vec![0u32; n];
    let mut total = vec![0u32; n];
    b.for_each_bond(|oi, i, j| {
        total[i] += 1;
        total[j] += 1;
        if !b.is_alive(oi, i) {
            lost[i] += 1;
            lost[j] += 1;
        }
    });
    let (half, inv_dx) = ((0.5 * dx) as Real, (1.0 / dx) as Real);
    let kdamp = (w.damping_per_s * rho) as Real;
    let kq = (0.5 * w.density * w.drag_coefficient / dx) as Real;
    let kmax = (rho / dt) as Real;
    let mut f = f0.clone();
    for i in 0..n {
        let zr = sim.xref[2][i];
        let z = zr + b.u[2][i];
        f[2][i] += if hydrostatic {
            let sheet = in_sheet(i).then(|| wet(i));
            forces::hydrostatic_force(z as f64, dx, rho, w, sheet) as Real
        } else {
            let frac = ((half - z) * inv_dx).clamp(0.0, 1.0);
            w.gravity as Real * (w.density as Real * frac - rho as Real)
        };
        let v = [b.v[0][i], b.v[1][i], b.v[2][i]];
        let frac = ((half - z) * inv_dx).clamp(0.0, 1.0);
        if kdamp > 0.0 {
            for k in 0..3 {
                f[k][i] -= kdamp * frac * v[k];
            }
        }
        let share = lost[i] as Real / total[i].max(1) as Real;
        if share != 0.0 {
            let speed = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
            let kd = (kq * share * frac * speed).min(kmax);
            for k in 0..3 {
                f[k][i] -= kd * v[k];
            }
        }
    }
    f
}

fn check(buoyancy: &str, damping_per_s: f64) {
    let hydrostatic = buoyancy == "hydrostatic";
    let mut sim = sheet(buoyancy, damping_per_s);
    let l = sim.ice.lattice.clone();
    let layer = l.nx * l.ny;
    let dt = sim.dt;
    // First: two blocks cut free — the whole thickness, and the two bottom layers under
    // the sheet (whose particles above then have water under them) — and one bond in seven
    // broken at random in the half x < L/2 (the other half keeps particles with no broken
    // bond, which feel no drag).
    let piece = |i: usize| {
        let [ix, iy, iz] = l.coords(i);
        if (4..8).contains(&ix) && (5..9).contains(&iy) {
            1
        } else if (11..15).contains(&ix) && (4..8).contains(&iy) && iz < 2 {
            2
        } else {
            0
        }
    };
    let block = |i: usize| piece(i) == 1;
    let mut cut = Vec::new();
    sim.ice.for_each_bond(|oi, i, j| {
        let random = l.coords(i)[0] < l.nx / 2 && unit(oi * 7919 + i) < 1.0 / 7.0;
        if piece(i) != piece(j) || random {
            cut.push((oi, i));
        }
    });
    for (oi, i) in cut {
        sim.ice.break_bond(oi, i);
    }
    // Then, after the sheet was found, vertical bonds inside the sheet alone: bottom faces
    // opened onto the sheet's own particles, which stay dry.
    let step = |sim: &mut Simulation| {
        if let Some(f) = sim.water_faces.as_mut() {
            f.take_broken(&sim.ice);
            f.find_sheet(&sim.ice);
        }
    };
    step(&mut sim);
    let mut vertical = Vec::new();
    sim.ice.for_each_bond(|oi, i, j| {
        let (lo, hi) = (i.min(j), i.max(j));
        if hi - lo == layer && !block(i) && unit(i + 1_000_003) < 0.3 {
            vertical.push((oi, i));
        }
    });
    assert!(vertical.len() > 20, "{} vertical bonds", vertical.len());
    for (oi, i) in vertical {
        sim.ice.break_bond(oi, i);
    }
    if let Some(f) = sim.water_faces.as_mut() {
        f.take_broken(&sim.ice);
    }
    let mut exposure = forces::Exposure::new(&sim.ice);
    exposure.update(&sim.ice);
    // Heights across the waterline, and motion in every direction.
    for i in 0..sim.ice.len() {
        sim.ice.u[2][i] = (0.6 * (unit(3 * i) - 0.5)) as Real;
        for k in 0..3 {
            sim.ice.v[k][i] = (4.0 * (unit(5 * i + k) - 0.5)) as Real;
        }
    }
    // Added onto forces already there, some of them −0 (which a drag of 0·v would turn into
    // +0 on a particle without broken bonds).
    let n = sim.ice.len();
    let f0: [Vec<Real>; 3] = std::array::from_fn(|k| {
        (0..n)
            .map(|i| match (3 * i + k) % 4 {
                0 => -0.0,
                1 => 0.0,
                _ => (1e4 * (unit(7 * i + k) - 0.5)) as Real,
            })
            .collect()
    });
    let expect = reference(&sim, hydrostatic, dt, &f0);
    for k in 0..3 {
        sim.ice.force[k].copy_from_slice(&f0[k]);
    }
    let w = sim.scenario.water.clone();
    forces::add_water_forces(
        &mut sim.ice,
        &sim.xref[2],
        &w,
        sim.water_faces.as_ref(),
        Some(&exposure.share),
        dt,
    );
    let mut wet_lifted = 0;
    for i in 0..sim.ice.len() {
        for k in 0..3 {
            assert_eq!(
                sim.ice.force[k][i].to_bits(),
                expect[k][i].to_bits(),
                "{buoyancy}: particle {i} component {k}: {} vs {}",
                sim.ice.force[k][i],
                expect[k][i]
            );
        }
        if expect[2][i] > 0.0 {
            wet_lifted += 1;
        }
    }
    // The set-up reaches the cases it is meant to: particles buoyed up, and broken ones.
    assert!(wet_lifted > 100, "{wet_lifted} particles buoyed up");
    let broken = exposure.share.iter().filter(|&&s| s > 0.0).count();
    assert!(
        broken > 1000 && n - broken > 200,
        "{broken} of {n} with broken bonds"
    );
}

#[test]
fn one_pass_gives_the_bits_of_the_definitions_with_hydrostatic_buoyancy() {
    check("hydrostatic", 0.7);
    check("hydrostatic", 0.0);
}

#[test]
fn one_pass_gives_the_bits_of_the_definitions_with_eq9() {
    check("eq9", 0.7);
    check("eq9", 0.0);
}
