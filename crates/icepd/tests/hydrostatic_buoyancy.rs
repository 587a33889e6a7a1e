//! The hydrostatic buoyancy (`water.buoyancy = "hydrostatic"`): a floating sheet stays at its
//! Archimedes draft, and a sheet pushed down rests on the Winkler foundation ρ_w g w at any
//! depth, where Eq. 9 (the paper's) stops pushing back once the sheet's top is under water.
mod common;
use common::PARKED_CYLINDER;
use icepd::bonds::Real;
use icepd::scenario::Scenario;
use icepd::sim::Simulation;

fn sheet(buoyancy: &str, fixed: &str) -> Scenario {
    Scenario::from_toml(&format!(
        r#"
title = "floating sheet"
[ice]
length_m = 3.0
width_m = 3.0
thickness_m = 0.5
layers = 4
fixed_edges = [{fixed}]
[water]
buoyancy = "{buoyancy}"
{PARKED_CYLINDER}[run]
duration_s = 0.2
snapshot_interval_s = 0.0
vtk = false
images = false
"#
    ))
    .unwrap()
}

/// Net vertical force on the ice (N) after one step with every particle moved down by `sink`.
fn net_vertical_force(buoyancy: &str, sink: f64) -> f64 {
    net_vertical_force_cracked(buoyancy, sink, false)
}

/// The same, optionally with every vertical nearest-neighbour bond between the second and
/// third layers broken: a horizontal crack through the sheet, which stays one piece through
/// its longer bonds.
fn net_vertical_force_cracked(buoyancy: &str, sink: f64, crack: bool) -> f64 {
    let mut sim = Simulation::new(&sheet(buoyancy, "")).unwrap();
    if crack {
        let l = sim.ice.lattice.clone();
        let up = sim
            .ice
            .stencil
            .half
            .iter()
            .position(|o| o.d == [0, 0, 1])
            .unwrap();
        for iy in 0..l.ny {
            for ix in 0..l.nx {
                sim.ice.break_bond(up, l.index(ix, iy, 1));
            }
        }
    }
    sim.ice.u[2].iter_mut().for_each(|u| *u = -sink as Real);
    sim.step();
    let vol = sim.ice.lattice.volume();
    sim.ice.force[2].iter().map(|f| *f as f64 * vol).sum()
}

#[test]
fn hydrostatic_sheet_floats_at_equilibrium() {
    for fixed in ["", "\"x+\", \"y-\", \"y+\""] {
        let mut sim = Simulation::new(&sheet("hydrostatic", fixed)).unwrap();
        let steps = (0.2 / sim.dt) as usize;
        for _ in 0..steps {
            assert_eq!(sim.step(), [0.0; 3]);
        }
        let umax = sim.ice.u[2].iter().fold(0.0 as Real, |a, u| a.max(u.abs()));
        // The water's pressure acts on the bottom layer, the weight on every layer: the column
        // carries its weight in compression, ~ρgh²/E ~ 1e-6 m; nothing sinks or rises.
        assert!(umax < 1e-4, "fixed [{fixed}]: max |u_z| = {umax} m");
        assert_eq!(sim.ice.bonds_broken(), 0);
    }
}

#[test]
fn pushed_down_sheet_rests_on_a_winkler_foundation() {
    let (rho_w, rho_i, g, h) = (1035.0, 920.0, 9.81, 0.5);
    let area = 3.0 * 3.0;
    let freeboard = h * (1.0 - rho_i / rho_w);
    for sink in [0.02, 0.3] {
        let hydro = net_vertical_force("hydrostatic", sink);
        let eq9 = net_vertical_force("eq9", sink);
        // Dry top: ρ_w g w over the sheet at any depth.
        let winkler = rho_w * g * sink * area;
        assert!(
            (hydro - winkler).abs() < 0.01 * winkler,
            "hydrostatic, {sink} m: {hydro} N vs {winkler} N"
        );
        // Eq. 9: the same while the top is above water, at most (ρ_w − ρ_i) g h beyond.
        let capped = rho_w * g * sink.min(freeboard) * area;
        assert!(
            (eq9 - capped).abs() < 0.01 * capped,
            "Eq. 9, {sink} m: {eq9} N vs {capped} N"
        );
    }
}

#[test]
fn a_crack_inside_the_sheet_stays_dry() {
    // Water under the sheet cannot reach a crack inside it: the sheet pushed down 0.3 m is
    // pushed back by the same ρ_w g w with the crack as without (pressure on the crack's upper
    // face alone would add ρ_w g · depth over the whole sheet).
    let whole = net_vertical_force_cracked("hydrostatic", 0.3, false);
    let cracked = net_vertical_force_cracked("hydrostatic", 0.3, true);
    assert!(
        (cracked - whole).abs() < 1e-3 * whole,
        "cracked {cracked} N vs whole {whole} N"
    );
}
