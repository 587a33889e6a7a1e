//! ISO 19906 (2010, A.8.2.4.3) global ice crushing load on a vertical structure: level ice of
//! thickness h crushing against a face of width w (a cylinder's diameter). An empirical
//! reference for the vertical-cylinder scenarios (not in the paper), from full-scale
//! measurements (Molikpaq, Baltic lighthouses, Cook Inlet).
//!
//! `F = p_G h w`, `p_G = C_R (h/h₁)ⁿ (w/h)ᵐ`, with h₁ = 1 m, m = −0.16, n = −0.50 + h/5 for
//! h < 1 m and n = −0.30 from 1 m on. C_R is the ice strength coefficient: 2.8 MPa for
//! Arctic ice (the default), 2.4 MPa sub-Arctic, 1.8 MPa for the Baltic. The formula is
//! fitted to aspect ratios w/h ≳ 2 (a warning below).

use super::RangeError;
use serde::{Deserialize, Serialize};

/// Inputs, SI units.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Iso19906Input {
    /// Ice thickness h (m).
    pub thickness_m: f64,
    /// Width of the structure at the waterline w (m); a cylinder's diameter.
    pub width_m: f64,
    /// Ice strength coefficient C_R (Pa).
    pub strength_coefficient_pa: f64,
}

impl Default for Iso19906Input {
    /// The paper's 0.5 m ice on a 2 m wide face, Arctic C_R.
    fn default() -> Self {
        Self {
            thickness_m: 0.5,
            width_m: 2.0,
            strength_coefficient_pa: 2.8e6,
        }
    }
}

/// The global pressure and load.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Iso19906Result {
    /// Exponent n of the thickness.
    pub n: f64,
    /// Global average ice pressure p_G (Pa).
    pub pressure_pa: f64,
    /// Global load F = p_G h w (N).
    pub load_n: f64,
    /// Inputs outside the fitted range (empty if none).
    pub warnings: Vec<String>,
}

impl Iso19906Input {
    /// Thickness in (0, 50] m, width in (0, 1e4] m, C_R in [1e4, 1e9] Pa.
    pub fn validate(&self) -> Result<(), RangeError> {
        let check = |key, value: f64, ok: bool, allowed| {
            RangeError::check("iso19906", key, value, ok, allowed)
        };
        let (h, w, cr) = (self.thickness_m, self.width_m, self.strength_coefficient_pa);
        check(
            "thickness_m",
            h,
            h > 0.0 && h <= super::MAX_THICKNESS_M,
            "(0, 50] m",
        )?;
        check("width_m", w, w > 0.0 && w <= 1e4, "(0, 1e4] m")?;
        check(
            "strength_coefficient_pa",
            cr,
            super::within(super::STRENGTH_RANGE_PA, cr),
            "[1e4, 1e9] Pa (ISO 19906: 1.8–2.8 MPa; the unit is Pa, not MPa)",
        )?;
        Ok(())
    }
}

/// The thickness exponent n: −0.50 + h/5 below 1 m, −0.30 from 1 m on (continuous at 1 m).
pub fn thickness_exponent(h: f64) -> f64 {
    if h < 1.0 {
        -0.5 + h / 5.0
    } else {
        -0.3
    }
}

/// ISO 19906's global crushing load (no input checks; see [`iso19906_checked`]).
pub fn iso19906(input: &Iso19906Input) -> Iso19906Result {
    const M: f64 = -0.16;
    const H1: f64 = 1.0;
    let (h, w) = (input.thickness_m, input.width_m);
    let n = thickness_exponent(h);
    let p = input.strength_coefficient_pa * (h / H1).powf(n) * (w / h).powf(M);
    let mut warnings = Vec::new();
    if w / h < 2.0 {
        warnings.push(format!(
            "width_m / thickness_m = {:.2} is below the fitted aspect ratios (≳ 2)",
            w / h
        ));
    }
    Iso19906Result {
        n,
        pressure_pa: p,
        load_n: p * h * w,
        warnings,
    }
}

/// [`iso19906`] after [`Iso19906Input::validate`].
pub fn iso19906_checked(input: &Iso19906Input) -> Result<Iso19906Result, RangeError> {
    input.validate()?;
    Ok(iso19906(input))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn half_metre_ice_on_a_2_m_face_by_hand() {
        // n = −0.5 + 0.1 = −0.4; 0.5^−0.4 = 1.31951; (2/0.5)^−0.16 = 4^−0.16 = 0.80107;
        // p_G = 2.8 MPa · 1.05702 = 2.9597 MPa; F = p_G · 0.5 m · 2 m = 2.9597 MN.
        let r = iso19906(&Iso19906Input::default());
        assert!((r.n + 0.4).abs() < 1e-12);
        assert!(
            (r.pressure_pa - 2.9597e6).abs() < 200.0,
            "{}",
            r.pressure_pa
        );
        assert!((r.load_n - r.pressure_pa).abs() < 1e-6);
        assert!(r.warnings.is_empty());
    }

    #[test]
    fn exponent_is_continuous_and_the_size_effect_holds() {
        assert!((thickness_exponent(1.0 - 1e-12) - thickness_exponent(1.0)).abs() < 1e-11);
        // Wider faces see a lower average pressure (w^−0.16), a higher load (w^0.84).
        let at = |w: f64| {
            iso19906(&Iso19906Input {
                width_m: w,
                ..Iso19906Input::default()
            })
        };
        let (narrow, wide) = (at(2.0), at(20.0));
        assert!((wide.pressure_pa / narrow.pressure_pa - 10f64.powf(-0.16)).abs() < 1e-12);
        assert!((wide.load_n / narrow.load_n - 10f64.powf(0.84)).abs() < 1e-12);
        // A face narrower than twice the thickness is outside the fit.
        assert_eq!(at(0.8).warnings.len(), 1);
        let e = iso19906_checked(&Iso19906Input {
            thickness_m: 0.0,
            ..Iso19906Input::default()
        })
        .unwrap_err();
        assert_eq!(e.key, "thickness_m");
    }
}
