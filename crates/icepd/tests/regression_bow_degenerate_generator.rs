//! Regression: the SDF of a small bow (the demo's 8 × 10 × 4 m, draught 2.5 m) panicked in
//! `f64::clamp` when rounding left a side generator's parameter range with max < min.
use glam::DVec3;
use icepd::bodies::{Geometry, ShipBow, ShipBowConfig};

#[test]
fn small_bow_signed_distance_does_not_panic() {
    let bow = ShipBow::new(&ShipBowConfig {
        length_m: 8.0,
        breadth_m: 10.0,
        depth_m: 4.0,
        draught_m: 2.5,
        stem_angle_deg: 20.0,
        waterline_angle_deg: 20.0,
    })
    .unwrap();
    let mut inside = 0;
    for i in 0..40 {
        for k in 0..40 {
            let p = DVec3::new(-10.0 + 0.4 * i as f64, 1.3, -3.0 + 0.15 * k as f64);
            let d = bow.signed_distance(p);
            assert!(d.is_finite());
            inside += (d < 0.0) as usize;
        }
    }
    assert!(inside > 0);
}
