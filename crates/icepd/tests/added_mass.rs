//! The water's added mass under the intact sheet (`water.added_mass_factor`): a free sheet
//! pushed down and let go heaves on its Winkler foundation ρ_w g with the period
//! 2π √((ρ_i h + ρ_w L)/(ρ_w g)) of a mass on a spring, the water's mass ρ_w L per unit area
//! added to the ice's (L = factor × the sheet's characteristic length); the energy that leaves
//! the ice's motion is the water's kinetic energy, and what a piece breaking off takes out of
//! it is tallied.
mod common;
use common::PARKED_CYLINDER;
use icepd::bonds::Real;
use icepd::forces::characteristic_length;
use icepd::scenario::Scenario;
use icepd::sim::Simulation;

const THICKNESS: f64 = 0.5;
const SINK: f64 = 0.02;

fn sheet(added_mass_factor: f64, duration_s: f64) -> Scenario {
    Scenario::from_toml(&format!(
        r#"
title = "heaving sheet"
[ice]
length_m = 3.0
width_m = 3.0
thickness_m = {THICKNESS}
layers = 2
fixed_edges = []
[water]
buoyancy = "hydrostatic"
added_mass_factor = {added_mass_factor}
{PARKED_CYLINDER}[run]
duration_s = {duration_s}
snapshot_interval_s = 0.0
vtk = false
images = false
"#
    ))
    .unwrap()
}

fn mean_uz(sim: &Simulation) -> f64 {
    sim.ice.u[2].iter().map(|u| *u as f64).sum::<f64>() / sim.ice.len() as f64
}

/// The sheet let go `SINK` below its draft: the period of its heave (s), from the times its
/// mean displacement first crosses zero upwards and then comes back to its lowest, and the
/// largest relative drift of the energy K + K_water + U_water + U_bonds over the run.
fn heave(added_mass_factor: f64) -> (f64, f64) {
    let s = sheet(added_mass_factor, 10.0);
    let mut sim = Simulation::new(&s).unwrap();
    sim.ice.u[2].iter_mut().for_each(|u| *u = -SINK as Real);
    let e0 = sim.energy_budget(0.0);
    let energy = |b: &icepd::sim::EnergyBudget| {
        b.kinetic_j + b.water_kinetic_j + b.water_potential_j + b.bond_elastic_j
    };
    let start = energy(&e0);
    assert!(start > 0.0);
    let (mut prev, mut t_up, mut drift) = (mean_uz(&sim), None::<f64>, 0.0f64);
    let mut t_low = None;
    // Linear interpolation of the crossing between two steps.
    while sim.time < 10.0 {
        sim.step();
        let u = mean_uz(&sim);
        if sim.step.is_multiple_of(200) {
            drift = drift.max((energy(&sim.energy_budget(0.0)) - start).abs() / start);
        }
        if t_up.is_none() && prev < 0.0 && u >= 0.0 {
            t_up = Some(sim.time - sim.dt * u / (u - prev));
        } else if t_up.is_some() && prev > 0.0 && u <= 0.0 {
            // Down-crossing: half a period after the up-crossing.
            t_low = Some(sim.time - sim.dt * u / (u - prev));
            break;
        }
        prev = u;
    }
    let half = t_low.expect("the sheet came back down") - t_up.expect("the sheet rose");
    (2.0 * half, drift)
}

/// L (m) for `factor`: the factor times l = (D/ρ_w g)^¼, computed here from plate theory.
fn added_length(factor: f64) -> f64 {
    let s = sheet(factor, 1.0);
    let d = s.ice.youngs_modulus_pa * THICKNESS.powi(3) / (12.0 * (1.0 - 0.25f64.powi(2)));
    let l = (d / (s.water.density * s.water.gravity)).powf(0.25);
    assert!(
        (l / characteristic_length(s.ice.youngs_modulus_pa, THICKNESS, &s.water) - 1.0).abs()
            < 1e-12
    );
    factor * l
}

fn spring_period(added_mass_factor: f64) -> f64 {
    let s = sheet(added_mass_factor, 1.0);
    let (rho_i, rho_w, g) = (s.ice.density_kg_m3, s.water.density, s.water.gravity);
    let length = added_length(added_mass_factor);
    2.0 * std::f64::consts::PI * ((rho_i * THICKNESS + rho_w * length) / (rho_w * g)).sqrt()
}

/// 0.15 l = 1.0 m for 0.5 m ice at 1.8 GPa.
const FACTOR: f64 = 0.15;

#[test]
fn a_heaving_sheet_carries_the_waters_added_mass() {
    for factor in [0.0, FACTOR] {
        let (period, drift) = heave(factor);
        let theory = spring_period(factor);
        let err = period / theory - 1.0;
        eprintln!(
            "L = {:.3} m: heave period {period:.4} s, theory {theory:.4} s, energy drift {:.3}%",
            added_length(factor),
            100.0 * drift
        );
        assert!(
            err.abs() < 0.02,
            "factor {factor}: heave period {period:.4} s, mass on a spring {theory:.4} s ({:+.2}%)",
            100.0 * err
        );
        assert!(
            drift < 0.02,
            "factor {factor}: the energy drifted by {:.2}%",
            100.0 * drift
        );
    }
}

#[test]
fn the_waters_kinetic_energy_is_counted_and_ice_at_rest_has_none() {
    let mut sim = Simulation::new(&sheet(FACTOR, 1.0)).unwrap();
    assert_eq!(sim.energy_budget(0.0).water_kinetic_j, 0.0);
    sim.ice.u[2].iter_mut().for_each(|u| *u = -SINK as Real);
    // A quarter of the period: the sheet passes its draft at full speed.
    let quarter = spring_period(FACTOR) / 4.0;
    while sim.time < quarter {
        sim.step();
    }
    let b = sim.energy_budget(0.0);
    // K_water/K = ρ_a/ρ_i = ρ_w L/(ρ_i h) for a sheet moving as one.
    let ratio = b.water_kinetic_j / b.kinetic_j;
    let s = sheet(FACTOR, 1.0);
    let expected = s.water.density * added_length(FACTOR) / (s.ice.density_kg_m3 * THICKNESS);
    assert!(
        (ratio / expected - 1.0).abs() < 0.02,
        "K_water/K = {ratio:.4}, ρ_w L/(ρ_i h) = {expected:.4}"
    );
}

#[test]
fn added_mass_without_the_hydrostatic_sheet_is_refused() {
    let text = r#"
title = "t"
[ice]
length_m = 3.0
width_m = 3.0
thickness_m = 0.5
layers = 2
[water]
added_mass_factor = 1.0
[structure]
speed_m_per_s = 0.01
[structure.shape]
kind = "vertical_cylinder"
radius_m = 0.5
height_m = 3.0
"#;
    let e = Scenario::from_toml(text).and_then(|s| s.validate().map(|_| s));
    let msg = format!("{}", e.expect_err("refused"));
    assert!(
        msg.contains("water.added_mass_factor") && msg.contains("hydrostatic"),
        "{msg}"
    );
    let negative = text.replace(
        "added_mass_factor = 1.0",
        "added_mass_factor = -1.0\nbuoyancy = \"hydrostatic\"",
    );
    let e = Scenario::from_toml(&negative).and_then(|s| s.validate().map(|_| s));
    let msg = format!("{}", e.expect_err("refused"));
    assert!(msg.contains("water.added_mass_factor = -1"), "{msg}");
}

#[test]
fn a_piece_breaking_off_the_heaving_sheet_sheds_its_added_mass_and_the_budget_closes() {
    let s = sheet(FACTOR, 1.0);
    let mut sim = Simulation::new(&s).unwrap();
    sim.ice.u[2].iter_mut().for_each(|u| *u = -SINK as Real);
    let energy = |b: &icepd::sim::EnergyBudget| {
        b.kinetic_j + b.water_kinetic_j + b.water_potential_j + b.bond_elastic_j
    };
    let start = energy(&sim.energy_budget(0.0));
    let quarter = spring_period(FACTOR) / 4.0;
    while sim.time < quarter {
        sim.step();
    }
    // Cut the first third of the sheet (in x) off: every bond across the plane breaks. The
    // sheet moves as one, so its bonds hold next to no energy.
    let cut = sim.ice.lattice.nx / 3;
    let mut across = Vec::new();
    sim.ice.for_each_bond(|oi, i, j| {
        let (xi, xj) = (sim.ice.lattice.coords(i)[0], sim.ice.lattice.coords(j)[0]);
        if (xi < cut) != (xj < cut) {
            across.push((oi, i));
        }
    });
    for (oi, i) in across {
        sim.ice.break_bond(oi, i);
    }
    let before = sim.energy_budget(0.0);
    let piece: Vec<usize> = (0..sim.ice.len())
        .filter(|&i| sim.ice.lattice.coords(i)[0] < cut)
        .collect();
    let (rho_w, v) = (s.water.density, sim.ice.lattice.volume());
    let rho_a = rho_w * added_length(FACTOR) / THICKNESS;
    let piece_water_k: f64 = piece
        .iter()
        .map(|&i| 0.5 * rho_a * v * (sim.ice.v[2][i] as f64).powi(2))
        .sum();
    assert!(piece_water_k > 0.01 * before.water_kinetic_j);
    // Past the next search for the sheet (every 0.02 s).
    let until = sim.time + 0.03;
    while sim.time < until {
        sim.step();
    }
    let after = sim.energy_budget(0.0);
    let shed = after.dissipated.expect("tallied").added_mass_shed_j;
    assert!(
        (shed / piece_water_k - 1.0).abs() < 0.05,
        "shed {shed:.3} J, the piece's share of the water's kinetic energy {piece_water_k:.3} J"
    );
    // The sheet was let go from below its draft: the energy it started with is potential,
    // not the structure's work, so the budget's rest is not the check; this sum is.
    let gap = (energy(&after) + shed - start) / start;
    eprintln!(
        "shed {shed:.4} J of {piece_water_k:.4} J; energy + shed {:+.3}% from the start",
        100.0 * gap
    );
    assert!(
        gap.abs() < 0.01,
        "energy + shed {:.3} J against {start:.3} J at the start ({:+.2}%)",
        energy(&after) + shed,
        100.0 * gap
    );
}
