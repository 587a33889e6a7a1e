//! Riska's level-ice resistance (Riska, Wilhelmson, Englund and Leiviskä 1997, "Performance
//! of merchant vessels in the Baltic"), the formula behind the Finnish-Swedish Ice Class
//! Rules' power requirement. A second empirical reference for the ship's mean resistance,
//! independent of Lindqvist's (not in the paper): it is a fit to Baltic full-scale data in
//! the ship's main dimensions, the ice thickness and the speed only — no ice strength, no
//! modulus, no friction.
//!
//! `R = C1 + C2 v`, with (h the ice thickness, φ the stem angle at the centreline in
//! degrees, L_par the parallel midbody and L_bow the bow length):
//!
//! * `C1 = f1 B L_par h / (2T/B + 1) + (1 + 0.021 φ) (f2 B h² + f3 L_bow h² + f4 B L_bow h)`
//! * `C2 = (1 + 0.063 φ) (g1 h^1.5 + g2 B h) + g3 h (1 + 1.2 T/B) B² / √L`
//!
//! f1 = 0.23, f2 = 4.58, f3 = 1.47, f4 = 0.29 kN/m³; g1 = 18.9 kN/(m/s · m^1.5),
//! g2 = 0.67 kN/(m/s · m²), g3 = 1.55 kN/(m/s · m^2.5). The formula is fitted to merchant
//! ships of 65–250 m with L_bow/L in 0.15–0.4 and L_par/L in 0.25–0.75; outside those
//! ratios [`RiskaResult::warnings`] says so.

use super::{RangeError, KNOT_MS};
use serde::{Deserialize, Serialize};

/// The fitted coefficients, in newtons (kN × 1000) per the units in the module docs.
const F1: f64 = 0.23e3;
const F2: f64 = 4.58e3;
const F3: f64 = 1.47e3;
const F4: f64 = 0.29e3;
const G1: f64 = 18.9e3;
const G2: f64 = 0.67e3;
const G3: f64 = 1.55e3;

/// Inputs, SI units (the stem angle in degrees).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct RiskaInput {
    /// Ship length L (m).
    pub length_m: f64,
    /// Breadth B (m).
    pub breadth_m: f64,
    /// Draught T (m).
    pub draught_m: f64,
    /// Length of the bow L_bow (m).
    pub bow_length_m: f64,
    /// Length of the parallel midbody L_par (m).
    pub parallel_length_m: f64,
    /// Stem angle φ at the centreline, to the horizontal (degrees).
    pub stem_angle_deg: f64,
    /// Level-ice thickness h (m).
    pub thickness_m: f64,
    /// Speed v (m/s).
    pub speed_ms: f64,
}

impl Default for RiskaInput {
    /// The paper's icebreaker (Table 4: 101.1 × 20.4 m, draught 7.5 m, stem 20°) in 0.5 m ice
    /// at 3 kn. Its bow is the paper's 16 m bow model (the length over which the waterline
    /// reaches the full breadth); the paper gives no parallel midbody, so the default is
    /// L/2, the middle of the formula's fitted range (0.25–0.75 L).
    fn default() -> Self {
        Self {
            length_m: 101.1,
            breadth_m: 20.4,
            draught_m: 7.5,
            bow_length_m: 16.0,
            parallel_length_m: 101.1 / 2.0,
            stem_angle_deg: 20.0,
            thickness_m: 0.5,
            speed_ms: 3.0 * KNOT_MS,
        }
    }
}

/// The two coefficients and the resistance.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RiskaResult {
    /// C1, the speed-independent part (N).
    pub c1_n: f64,
    /// C2, the resistance per unit speed (N per m/s).
    pub c2_n_per_ms: f64,
    /// R = C1 + C2 v (N).
    pub r_n: f64,
    /// Inputs outside the ship proportions the formula was fitted to (empty if none).
    pub warnings: Vec<String>,
}

/// A bad input (see [`RangeError`]).
pub type RiskaError = RangeError;

impl RiskaInput {
    /// Every field finite; lengths, breadth, draught and thickness > 0; L_par ≥ 0;
    /// L_bow + L_par ≤ L; the stem angle in (0, 90) degrees; speed ≥ 0.
    pub fn validate(&self) -> Result<(), RiskaError> {
        let check = |key, value: f64, ok: bool, allowed| {
            RangeError::check("riska", key, value, ok, allowed)
        };
        check("length_m", self.length_m, self.length_m > 0.0, "> 0")?;
        check("breadth_m", self.breadth_m, self.breadth_m > 0.0, "> 0")?;
        check("draught_m", self.draught_m, self.draught_m > 0.0, "> 0")?;
        let lb = self.bow_length_m;
        check("bow_length_m", lb, lb > 0.0, "> 0")?;
        let lp = self.parallel_length_m;
        check("parallel_length_m", lp, lp >= 0.0, "≥ 0")?;
        check(
            "parallel_length_m",
            lp,
            lb + lp <= self.length_m,
            "bow_length_m + parallel_length_m ≤ length_m",
        )?;
        let phi = self.stem_angle_deg;
        check(
            "stem_angle_deg",
            phi,
            phi > 0.0 && phi < 90.0,
            "0 < stem_angle_deg < 90",
        )?;
        let h = self.thickness_m;
        check(
            "thickness_m",
            h,
            h > 0.0 && h <= super::MAX_THICKNESS_M,
            "(0, 50] m",
        )?;
        check("speed_ms", self.speed_ms, self.speed_ms >= 0.0, "≥ 0")?;
        Ok(())
    }
}

/// Riska's resistance (no input checks; see [`riska_checked`]).
pub fn riska(input: &RiskaInput) -> RiskaResult {
    let (l, b, t, h) = (
        input.length_m,
        input.breadth_m,
        input.draught_m,
        input.thickness_m,
    );
    let (lbow, lpar, phi) = (
        input.bow_length_m,
        input.parallel_length_m,
        input.stem_angle_deg,
    );
    let c1 = F1 * b * lpar * h / (2.0 * t / b + 1.0)
        + (1.0 + 0.021 * phi) * (F2 * b * h * h + F3 * lbow * h * h + F4 * b * lbow * h);
    let c2 = (1.0 + 0.063 * phi) * (G1 * h.powf(1.5) + G2 * b * h)
        + G3 * h * (1.0 + 1.2 * t / b) * b * b / l.sqrt();
    let mut warnings = Vec::new();
    let bow_ratio = lbow / l;
    if !(0.15..=0.4).contains(&bow_ratio) {
        warnings.push(format!(
            "bow_length_m / length_m = {bow_ratio:.3} is outside the fitted 0.15–0.4"
        ));
    }
    let par_ratio = lpar / l;
    if !(0.25..=0.75).contains(&par_ratio) {
        warnings.push(format!(
            "parallel_length_m / length_m = {par_ratio:.3} is outside the fitted 0.25–0.75"
        ));
    }
    if !(65.0..=250.0).contains(&l) {
        warnings.push(format!("length_m = {l} is outside the fitted 65–250 m"));
    }
    RiskaResult {
        c1_n: c1,
        c2_n_per_ms: c2,
        r_n: c1 + c2 * input.speed_ms,
        warnings,
    }
}

/// [`riska`] after [`RiskaInput::validate`].
pub fn riska_checked(input: &RiskaInput) -> Result<RiskaResult, RiskaError> {
    input.validate()?;
    Ok(riska(input))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_ship_by_hand() {
        // The paper's icebreaker, L_par = L/2 = 50.55 m, 0.5 m ice, 3 kn = 1.5433 m/s:
        // C1 = 0.23 · 20.4 · 50.55 · 0.5 / (15/20.4 + 1) = 68.34 kN
        //    + 1.42 · (4.58 · 20.4 · 0.25 + 1.47 · 16 · 0.25 + 0.29 · 20.4 · 16 · 0.5)
        //    = 1.42 · (23.358 + 5.88 + 47.328) = 108.72 kN  →  177.06 kN;
        // C2 = 2.26 · (18.9 · 0.35355 + 0.67 · 10.2) = 30.547
        //    + 1.55 · 0.5 · (1 + 9/20.4) · 416.16 / √101.1 = 46.228  →  76.774 kN/(m/s);
        // R = 177.06 + 76.774 · 1.5433 = 295.55 kN.
        let r = riska(&RiskaInput::default());
        assert!((r.c1_n - 177_064.0).abs() < 2.0, "{}", r.c1_n);
        assert!((r.c2_n_per_ms - 76_774.0).abs() < 2.0, "{}", r.c2_n_per_ms);
        assert!((r.r_n - 295_552.0).abs() < 3.0, "{}", r.r_n);
        assert!(r.warnings.is_empty(), "{:?}", r.warnings);
    }

    #[test]
    fn thickness_speed_and_midbody() {
        let base = RiskaInput::default();
        let at = |h: f64| {
            riska(&RiskaInput {
                thickness_m: h,
                ..base.clone()
            })
            .r_n
        };
        // The paper's Table 5 thicknesses (hand calculation as above): 295.6 / 482.3 / 693.4 kN.
        for (h, want) in [(0.5, 295_552.0), (0.75, 482_324.0), (1.0, 693_449.0)] {
            assert!((at(h) - want).abs() < 5.0, "h = {h}: {}", at(h));
        }
        // Linear in speed, C1 at rest.
        let still = riska(&RiskaInput {
            speed_ms: 0.0,
            ..base.clone()
        });
        assert_eq!(still.r_n, still.c1_n);
        // L_par only enters C1's first term, f1 B h / (2T/B + 1) per metre of midbody.
        let longer = riska(&RiskaInput {
            parallel_length_m: base.parallel_length_m + 1.0,
            ..base.clone()
        });
        let per_metre = F1 * 20.4 * 0.5 / (15.0 / 20.4 + 1.0);
        assert!((longer.r_n - riska(&base).r_n - per_metre).abs() < 1e-6);
    }

    #[test]
    fn warnings_and_errors_name_the_input() {
        let short_midbody = riska(&RiskaInput {
            parallel_length_m: 10.0,
            ..RiskaInput::default()
        });
        assert_eq!(short_midbody.warnings.len(), 1);
        assert!(short_midbody.warnings[0].contains("parallel_length_m"));
        let e = riska_checked(&RiskaInput {
            stem_angle_deg: 90.0,
            ..RiskaInput::default()
        })
        .unwrap_err();
        assert_eq!(e.key, "stem_angle_deg");
        let e = riska_checked(&RiskaInput {
            parallel_length_m: 90.0,
            ..RiskaInput::default()
        })
        .unwrap_err();
        assert_eq!(e.key, "parallel_length_m");
        assert!(e.to_string().contains("≤ length_m"), "{e}");
        let e = riska_checked(&RiskaInput {
            thickness_m: f64::NAN,
            ..RiskaInput::default()
        })
        .unwrap_err();
        assert_eq!(e.key, "thickness_m");
    }
}
