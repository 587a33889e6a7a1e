//! Lindqvist formula (Xue et al. 2019, Eqs. 12–16) against Table 5 and basic physics.

use icepd::empirical::{
    flare_angle_deg, lindqvist, lindqvist_checked, LindqvistError, LindqvistInput, KNOT_MS,
};

/// Table 5, Lindqvist column (no submersion term, 3 kn): (h in m, R in N).
const TABLE5: [(f64, f64); 3] = [(0.50, 386_801.37), (0.75, 710_446.18), (1.00, 1_107_258.38)];

fn rel(a: f64, b: f64) -> f64 {
    (a - b) / b
}

#[test]
fn default_is_table4_at_half_metre_and_three_knots() {
    let d = LindqvistInput::default();
    assert_eq!(d.length_m, 101.1);
    assert_eq!(d.breadth_m, 20.4);
    assert_eq!(d.draught_m, 7.5);
    assert_eq!(d.stem_angle_deg, 20.0);
    assert_eq!(d.waterline_angle_deg, 20.0);
    assert_eq!(d.thickness_m, 0.5);
    assert_eq!(KNOT_MS, 1852.0 / 3600.0);
    assert!((d.speed_ms - 3.0 * 1852.0 / 3600.0).abs() < 1e-12);
    assert_eq!(d.flexural_strength_pa, 1.125e6);
    assert_eq!(d.youngs_modulus_pa, 1.8e9);
    assert_eq!(d.poisson, 0.33);
    assert_eq!(d.friction, 0.15);
    assert_eq!(d.rho_ice, 920.0);
    assert_eq!(d.rho_water, 1035.0);
    assert_eq!(d.gravity, 9.81);
    assert!(!d.with_submersion);
    assert_eq!(d.snow_thickness_m, 0.0);
    assert!(d.validate().is_ok());
}

#[test]
fn table5_lindqvist_column_within_half_percent() {
    for (h, expected) in TABLE5 {
        let r = lindqvist_checked(&LindqvistInput::table4(h)).unwrap();
        let e = rel(r.r_n, expected);
        println!(
            "h = {h:.2} m: Rc = {:.2} N, Rb = {:.2} N, Rs = {:.2} N (excluded), \
             R = {:.2} N vs Table 5 {expected:.2} N, rel. error {:+.4} %",
            r.rc_n,
            r.rb_n,
            r.rs_n,
            r.r_n,
            100.0 * e
        );
        assert!(
            e.abs() < 5e-3,
            "h = {h}: R = {} vs {expected} ({e:+e})",
            r.r_n
        );
    }
}

/// Forensic, not the implemented reading: the −0.1 % residual of the Table 5 check is a pure
/// speed-factor offset. With g = 9.8 m/s² the speed that makes each row exact is the same
/// for all three thicknesses, ≈ 1.54667 m/s (= 3 × 1.856 / 3.6), 0.22 % above 3 kn; with it
/// the three rows agree to 1e-5. Kept as a test so the claim in docs/lindqvist.md is checked.
#[test]
fn table5_residual_is_a_speed_offset() {
    for (h, expected) in TABLE5 {
        let input = LindqvistInput {
            gravity: 9.8,
            speed_ms: 3.0 * 1.856 / 3.6,
            ..LindqvistInput::table4(h)
        };
        let r = lindqvist(&input);
        let e = rel(r.r_n, expected);
        println!(
            "forensic h = {h:.2} m: R = {:.2} N, rel. error {:+.6} %",
            r.r_n,
            100.0 * e
        );
        assert!(e.abs() < 1e-5, "h = {h}: {e:+e}");
    }
}

#[test]
fn flare_angle_formula() {
    let r = lindqvist(&LindqvistInput::default());
    let expected = (20f64.to_radians().tan() / 20f64.to_radians().sin())
        .atan()
        .to_degrees();
    assert!((r.flare_angle_deg - expected).abs() < 1e-12);
    // atan(1 / cos 20°) = 46.7808…°
    assert!((r.flare_angle_deg - 46.780_821).abs() < 1e-5);
    // tan φ = tan β / sin α for other angles; φ → β as α → 90°; φ ≥ β always.
    for (b, a) in [(30.0, 45.0), (10.0, 60.0), (45.0, 15.0), (25.0, 89.0)] {
        let phi = flare_angle_deg(b, a);
        let lhs = phi.to_radians().tan();
        let rhs = f64::to_radians(b).tan() / f64::to_radians(a).sin();
        assert!((lhs - rhs).abs() < 1e-12 * rhs, "b={b} a={a}");
        assert!(phi >= b);
    }
    assert!((flare_angle_deg(30.0, 89.9999) - 30.0).abs() < 1e-6);
}

#[test]
fn grows_with_thickness() {
    let mut last = lindqvist(&LindqvistInput::table4(0.05));
    for i in 2..=60 {
        let h = 0.05 * i as f64;
        let r = lindqvist(&LindqvistInput::table4(h));
        assert!(r.rc_n > last.rc_n && r.rb_n > last.rb_n && r.rs_n > last.rs_n);
        assert!(r.r_n > last.r_n, "h = {h}");
        last = r;
    }
}

#[test]
fn grows_with_speed() {
    let at = |v: f64| {
        lindqvist(&LindqvistInput {
            speed_ms: v,
            with_submersion: true,
            ..LindqvistInput::default()
        })
    };
    let r0 = at(0.0);
    // At rest Eq. 16 reduces to the static sum.
    assert!((r0.r_n - (r0.rc_n + r0.rb_n + r0.rs_n)).abs() < 1e-9 * r0.r_n);
    let mut last = r0.r_n;
    for i in 1..=40 {
        let r = at(0.25 * i as f64);
        assert!(r.r_n > last);
        last = r.r_n;
    }
    // The static terms do not depend on speed.
    let r = at(5.0);
    assert_eq!((r.rc_n, r.rb_n, r.rs_n), (r0.rc_n, r0.rb_n, r0.rs_n));
}

#[test]
fn submersion_term_is_positive_and_adds() {
    for (h, _) in TABLE5 {
        let without = lindqvist(&LindqvistInput::table4(h));
        let with = lindqvist(&LindqvistInput {
            with_submersion: true,
            ..LindqvistInput::table4(h)
        });
        assert!(without.rs_n > 0.0 && without.k_m > 0.0);
        assert_eq!(without.rs_n, with.rs_n);
        let v = 3.0 * KNOT_MS;
        let term = with.rs_n * (1.0 + 9.4 * v / (9.81f64 * 101.1).sqrt());
        assert!((with.r_n - without.r_n - term).abs() < 1e-9 * with.r_n);
        assert!(with.r_n > without.r_n);
        assert!(
            (without.r_n - (without.rc_n + without.rb_n) * without.breaking_speed_factor).abs()
                < 1e-9 * without.r_n
        );
    }
    // Snow adds to h_tot in Eq. 14 only.
    let snowy = lindqvist(&LindqvistInput {
        snow_thickness_m: 0.1,
        ..LindqvistInput::default()
    });
    let bare = lindqvist(&LindqvistInput::default());
    assert!((snowy.rs_n / bare.rs_n - 0.6 / 0.5).abs() < 1e-12);
    assert_eq!((snowy.rc_n, snowy.rb_n), (bare.rc_n, bare.rb_n));
}

#[test]
fn validation_rejects_bad_values() {
    let d = LindqvistInput::default();
    type Edit = fn(&mut LindqvistInput);
    let cases: [(&str, Edit); 22] = [
        ("length_m", |i| i.length_m = -1.0),
        ("breadth_m", |i| i.breadth_m = 0.0),
        ("draught_m", |i| i.draught_m = f64::NAN),
        ("stem_angle_deg", |i| i.stem_angle_deg = 0.0),
        ("stem_angle_deg", |i| i.stem_angle_deg = 90.0),
        ("waterline_angle_deg", |i| i.waterline_angle_deg = -5.0),
        ("waterline_angle_deg", |i| i.waterline_angle_deg = 95.0),
        ("thickness_m", |i| i.thickness_m = 0.0),
        ("speed_ms", |i| i.speed_ms = -0.1),
        ("speed_ms", |i| i.speed_ms = f64::INFINITY),
        ("flexural_strength_pa", |i| i.flexural_strength_pa = 0.0),
        ("youngs_modulus_pa", |i| i.youngs_modulus_pa = -1.8e9),
        ("poisson", |i| i.poisson = 0.5),
        ("poisson", |i| i.poisson = -0.1),
        ("friction", |i| i.friction = -0.01),
        ("friction", |i| i.friction = 1.5),
        ("rho_ice", |i| i.rho_ice = 0.0),
        ("rho_water", |i| i.rho_water = 900.0),
        ("gravity", |i| i.gravity = 0.0),
        ("snow_thickness_m", |i| i.snow_thickness_m = -0.1),
        // Steep stem and sharp waterline: cos φ / sin β ≈ 0.60 < μ.
        ("friction", |i| {
            i.stem_angle_deg = 60.0;
            i.waterline_angle_deg = 30.0;
            i.friction = 0.8
        }),
        ("rho_water", |i| {
            i.rho_ice = 1000.0;
            i.rho_water = 1000.0
        }),
    ];
    for (field, edit) in cases {
        let mut input = d.clone();
        edit(&mut input);
        let err = input.validate().expect_err(field);
        assert_eq!(err.field(), field, "{err}");
        let msg = err.to_string();
        assert!(msg.starts_with(field), "{msg}");
        assert!(msg.contains("allowed"), "{msg}");
        assert!(lindqvist_checked(&input).is_err());
    }
    let err = LindqvistInput {
        stem_angle_deg: 90.0,
        ..d.clone()
    }
    .validate()
    .unwrap_err();
    assert_eq!(
        err,
        LindqvistError::OutOfRange {
            field: "stem_angle_deg",
            value: 90.0,
            range: "(0, 90) degrees"
        }
    );
    assert_eq!(
        err.to_string(),
        "stem_angle_deg = 90 is out of range; allowed: (0, 90) degrees"
    );
}

#[test]
fn serde_round_trip_and_partial_input() {
    let d = LindqvistInput {
        with_submersion: true,
        ..LindqvistInput::table4(0.75)
    };
    let json = serde_json::to_string(&d).unwrap();
    let back: LindqvistInput = serde_json::from_str(&json).unwrap();
    assert_eq!(back, d);
    // Missing fields fall back to Table 4.
    let partial: LindqvistInput = serde_json::from_str(r#"{"thickness_m": 1.0}"#).unwrap();
    assert_eq!(partial, LindqvistInput::table4(1.0));
    let r = lindqvist(&d);
    let v: serde_json::Value = serde_json::to_value(r).unwrap();
    for k in ["rc_n", "rb_n", "rs_n", "r_n", "flare_angle_deg"] {
        assert!(v[k].is_f64(), "{k}");
    }
}
