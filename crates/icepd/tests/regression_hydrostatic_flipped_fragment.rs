//! Regression: with `water.buoyancy = "hydrostatic"` a 2 m strip pushed down a slope until it
//! broke blew up a few seconds later (runaway kinetic energy, 3.2·10⁴ J against 9·10³ J of
//! work). The first version put the water's pressure on the lattice's bottom and top faces of
//! every fragment; a fragment tipped past 90° then had its "bottom" face on top and was pushed
//! down by the pressure meant to lift it, and sank faster and faster. Broken fragments are now
//! buoyed particle by particle as by Eq. 9, whatever their orientation; only the intact sheet,
//! which cannot turn over, rests on the pressure under its bottom face.
mod common;
use common::PARKED_CYLINDER;
use icepd::bonds::Real;
use icepd::forces;
use icepd::scenario::Scenario;
use icepd::sim::Simulation;

#[test]
fn a_fragment_turned_upside_down_is_still_buoyed_up() {
    let s = Scenario::from_toml(&format!(
        r#"
title = "flipped fragment"
[ice]
length_m = 3.0
width_m = 3.0
thickness_m = 0.5
layers = 4
fixed_edges = ["x+", "x-", "y-", "y+"]
[water]
buoyancy = "hydrostatic"
{PARKED_CYLINDER}[run]
duration_s = 0.1
snapshot_interval_s = 0.0
vtk = false
images = false
"#
    ))
    .unwrap();
    let mut sim = Simulation::new(&s).unwrap();
    let l = sim.ice.lattice.clone();
    // A 2 × 2 column block in the middle, cut free: every bond with one end inside broken.
    let inside = |i: usize| {
        let [ix, iy, _] = l.coords(i);
        (11..13).contains(&ix) && (11..13).contains(&iy)
    };
    let mut cut = Vec::new();
    sim.ice.for_each_bond(|oi, i, j| {
        if inside(i) != inside(j) {
            cut.push((oi, i));
        }
    });
    for (oi, i) in cut {
        sim.ice.break_bond(oi, i);
    }
    let faces = sim.water_faces.as_mut().expect("hydrostatic buoyancy");
    faces.take_broken(&sim.ice);
    faces.find_sheet(&sim.ice);
    let block: Vec<usize> = (0..l.len()).filter(|&i| inside(i)).collect();
    let vol = l.volume();
    let net_on_block = |sim: &mut Simulation| -> f64 {
        sim.ice.force.fill(0.0);
        let w = sim.scenario.water.clone();
        forces::add_gravity_buoyancy(&mut sim.ice, &sim.xref[2], &w, sim.water_faces.as_ref());
        block
            .iter()
            .map(|&i| sim.ice.force[2][i] as f64 * vol)
            .sum()
    };
    // Pushed 0.3 m under water, upright and then turned upside down (layer k where layer
    // 3 − k was): the same set of heights, so the same Archimedes force, which lifts it.
    for &i in &block {
        sim.ice.u[2][i] = -0.3;
    }
    let upright = net_on_block(&mut sim);
    let dx = l.dx as Real;
    for &i in &block {
        let iz = l.coords(i)[2] as Real;
        sim.ice.u[2][i] = -0.3 + (3.0 - 2.0 * iz) * dx;
    }
    let flipped = net_on_block(&mut sim);
    let (rho_w, rho_i, g) = (1035.0, 920.0, 9.81);
    let archimedes = (rho_w - rho_i) * g * block.len() as f64 * vol;
    assert!(
        (upright - archimedes).abs() < 1e-6 * archimedes,
        "upright {upright} N vs {archimedes} N"
    );
    assert!(
        (flipped - archimedes).abs() < 1e-6 * archimedes,
        "flipped {flipped} N vs {archimedes} N"
    );
}
