//! Regression: the paper's 5.1 bow reaches the sheet's fixed far edge at t ≈ 19.7 s and
//! presses on its held particles, which cannot give way. The energy budget booked their wall
//! energy as the hull contact's (2.2 MJ at 20 s on the 2-layer sheet, twice the bow's work)
//! and the rebound limit's tally as −2.1 MJ: the budget closed, but its terms then described
//! the boundary, not the ice. Now what the structure does to held particles is one term,
//! `fixed_edges_j` (its share of the load's work, f·v_structure), and they enter neither the
//! contact energy nor the other tallies.
mod common;
use icepd::scenario::Scenario;

/// A cylinder (R = 0.5 m) driven at 2 m/s through a 2 × 3 × 0.6 m sheet whose far edge and
/// sides are held (three layers deep, the default), into the far edge.
fn into_the_far_edge() -> Scenario {
    Scenario::from_toml(
        r#"
title = "into the fixed edge"
[ice]
length_m = 2.0
width_m = 3.0
thickness_m = 0.6
layers = 3
[structure]
speed_m_per_s = 2.0
start_gap_m = 0.0
[structure.shape]
kind = "vertical_cylinder"
radius_m = 0.5
height_m = 4.0
[run]
duration_s = 1.4
snapshot_interval_s = 0.0
vtk = false
images = false
"#,
    )
    .unwrap()
}

#[test]
fn the_structures_work_on_held_particles_is_booked_to_the_fixed_edges() {
    let (_, b) = common::run_budget(&into_the_far_edge());
    let d = b.dissipated.unwrap();
    let w = b.structure_work_j;
    eprintln!("{b:?}");
    assert!(
        d.fixed_edges_j > 0.2 * w,
        "the cylinder presses on the held edge: {} J of {w} J",
        d.fixed_edges_j
    );
    let contact = b.structure_contact_j.unwrap();
    assert!(
        contact.abs() < 0.05 * w,
        "the hull contact holds the moving ice's energy only: {contact} J of {w} J"
    );
    assert!(
        d.hull_rebound_j.abs() + d.hull_crushing_j.abs() < 0.2 * w,
        "{d:?}"
    );
    let rest = b.remainder_j.unwrap();
    assert!(rest.abs() < 0.05 * w, "rest {rest} J of {w} J");
}
