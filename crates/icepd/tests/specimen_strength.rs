//! The paper's ice specimen in uniaxial compression with both critical stretches (Section 3.1):
//! what the compressive critical stretch s0c does to the strength.
//!
//! Closed forms: under uniaxial compression of strain ε the bonds along the axis shorten by ε
//! and those across it lengthen by about ν ε, with the bond-based ν = 1/4. So the specimen
//! fails when the axial bonds reach s0c (strength ≈ E s0c) or the lateral ones reach s0t
//! (strength ≈ E s0t / ν = 4.5 MPa for the paper's ice), whichever comes first; the grips,
//! which hold the ends from expanding, bring the lateral failure in below the uniform estimate.
//! Beyond s0c ≈ s0t/ν the compressive limit never acts, which is why the paper's compressive
//! strengths of 4–6 MPa (Case III, s0c = σc/E = 0.0022–0.0033) all give one strength here.

use icepd::specimen::{self, Load, SpecimenConfig};

/// Compressive strength (Pa) of the specimen at dx = 1 cm with both critical stretches.
fn strength(s0c: f64) -> f64 {
    let mut cfg = SpecimenConfig::paper(Load::Compression, 0.01);
    cfg.pmb.s0_compression = s0c;
    cfg.validate().expect("valid specimen");
    let r = specimen::run(&cfg, |_| {});
    println!(
        "s0c = {s0c}: critical load {:.1} N, strength {:.4} MPa, {} steps",
        r.summary.critical_load_n,
        r.summary.strength_pa / 1e6,
        r.summary.steps
    );
    assert_eq!(r.summary.material.s0_compression, s0c);
    r.summary.strength_pa
}

#[test]
fn compressive_strength_follows_s0c_until_lateral_splitting_caps_it() {
    let p = SpecimenConfig::paper(Load::Compression, 0.01).pmb;
    let (e, s0t) = (p.youngs_modulus, p.s0_tension);
    // s0c = s0t: the axial bonds break first, at E s0c.
    let low = strength(s0t);
    assert!(
        (low / (e * s0t) - 1.0).abs() < 0.1,
        "strength {low} Pa against E s0c = {} Pa",
        e * s0t
    );
    // s0c far beyond s0t/ν = 0.0025: the lateral bonds break first, at one strength however
    // large s0c is, below the uniform estimate E s0t/ν.
    let (a, b) = (strength(0.01), strength(0.1));
    assert!(
        (a / b - 1.0).abs() < 1e-3,
        "s0c = 0.01: {a} Pa, s0c = 0.1: {b} Pa"
    );
    let splitting = e * s0t / 0.25;
    assert!(
        b < splitting && b > 0.5 * splitting,
        "strength {b} Pa against E s0t/ν = {splitting} Pa"
    );
    assert!(b > 2.0 * low);
}
