//! Lindqvist (1989) level-ice resistance of a ship, as written in Xue et al. (2019),
//! Section 5.2, Eqs. 12–16.
//!
//! Letters follow the paper: β is the stem angle, α the waterline entrance angle and
//! φ = atan(tan β / sin α) the flare angle (Lindqvist's own letters are φ, α and ψ for the
//! same three angles). All quantities are SI inside: metres, pascals, kg/m³, m/s, newtons;
//! angles are given in degrees in [`LindqvistInput`] and converted here.
//!
//! * Eq. 12, crushing at the stem:
//!   `Rc = ½ σf h² (tan β + μ cos β / cos φ) / (1 − μ sin β / cos φ)`
//! * Eq. 13, bending:
//!   `Rb = (27/64) σf B h^1.5 / sqrt(E / (12 (1 − ν²) g ρw))
//!   · (tan φ + μ cos β / (cos φ sin α)) · (1 + 1 / cos φ)`.
//!   The square root is Lindqvist's and is dimensionally sound: it equals `lc² / h^1.5` with
//!   `lc = (E h³ / (12 (1 − ν²) ρw g))^¼` the characteristic length, so
//!   `Rb = (27/64) σf B h³ / lc² · …` (newtons).
//! * Eq. 14, submersion: `Rs = (ρw − ρi) g h_tot B K`, `h_tot` = ice + snow thickness.
//! * Eq. 15: `K = T (B + T) / (B + 2T)
//!   + μ (0.7 L − T / tan β − B / (4 tan α) + T cos β cos φ sqrt(1 / sin² β + 1 / tan² α))`.
//! * Eq. 16, speed dependence:
//!   `R = (Rc + Rb) (1 + 1.4 V / sqrt(g h)) + Rs (1 + 9.4 V / sqrt(g L))`.
//!
//! This reading, with Table 4's data, g = 9.81 m/s² and V = 3 kn exactly, reproduces the
//! Lindqvist column of Table 5 (no submersion term) to about −0.1 % (see `docs/lindqvist.md`).

use serde::{Deserialize, Serialize};
use thiserror::Error;

/// One knot in metres per second (1852 m per hour).
pub const KNOT_MS: f64 = 1852.0 / 3600.0;

/// Inputs of the Lindqvist formula, SI units (angles in degrees).
///
/// [`Default`] is Table 4 of Xue et al. (2019) at h = 0.5 m and V = 3 kn, without the
/// submersion term (as in the paper's Table 5) and without snow.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct LindqvistInput {
    /// Ship length L (m), used in Eq. 15 and in the Froude number of Eq. 16.
    pub length_m: f64,
    /// Ship breadth B (m), Eqs. 13–15.
    pub breadth_m: f64,
    /// Draught T (m), Eq. 15.
    pub draught_m: f64,
    /// Stem angle β (degrees, to the horizontal), open interval (0, 90).
    pub stem_angle_deg: f64,
    /// Waterline entrance angle α (degrees, to the centreline), open interval (0, 90).
    pub waterline_angle_deg: f64,
    /// Level-ice thickness h (m).
    pub thickness_m: f64,
    /// Ship speed V (m/s); see [`KNOT_MS`].
    pub speed_ms: f64,
    /// Flexural (bending) strength of ice σf (Pa).
    pub flexural_strength_pa: f64,
    /// Young's modulus of ice E (Pa), Eq. 13.
    pub youngs_modulus_pa: f64,
    /// Poisson's ratio of ice ν, Eq. 13.
    pub poisson: f64,
    /// Ship–ice kinetic friction coefficient μ.
    pub friction: f64,
    /// Ice density ρi (kg/m³), Eq. 14.
    pub rho_ice: f64,
    /// Sea-water density ρw (kg/m³), Eqs. 13–14.
    pub rho_water: f64,
    /// Gravitational acceleration g (m/s²), Eqs. 13, 14 and 16.
    pub gravity: f64,
    /// Whether the total `r_n` includes the submersion term of Eq. 16. The paper's Table 5
    /// leaves it out (short simulation, little sliding ice); `rs_n` is computed either way.
    pub with_submersion: bool,
    /// Snow thickness on the ice (m); Eq. 14 uses `h_tot = thickness_m + snow_thickness_m`.
    /// Only the submersion term sees it.
    pub snow_thickness_m: f64,
}

impl Default for LindqvistInput {
    fn default() -> Self {
        Self {
            length_m: 101.1,
            breadth_m: 20.4,
            draught_m: 7.5,
            stem_angle_deg: 20.0,
            waterline_angle_deg: 20.0,
            thickness_m: 0.5,
            speed_ms: 3.0 * KNOT_MS,
            flexural_strength_pa: 1.125e6,
            youngs_modulus_pa: 1.8e9,
            poisson: 0.33,
            friction: 0.15,
            rho_ice: 920.0,
            rho_water: 1035.0,
            gravity: 9.81,
            with_submersion: false,
            snow_thickness_m: 0.0,
        }
    }
}

/// Why a [`LindqvistInput`] was rejected.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum LindqvistError {
    /// A field is NaN, infinite or outside its allowed range.
    #[error("{field} = {value} is out of range; allowed: {range}")]
    OutOfRange {
        /// Name of the offending [`LindqvistInput`] field.
        field: &'static str,
        /// The rejected value.
        value: f64,
        /// The allowed range, in words.
        range: &'static str,
    },
    /// Ice must float for Eq. 14 to mean anything.
    #[error("rho_water = {rho_water} is out of range; allowed: rho_water > rho_ice = {rho_ice}")]
    IceDoesNotFloat {
        /// Ice density (kg/m³).
        rho_ice: f64,
        /// Water density (kg/m³).
        rho_water: f64,
    },
    /// The denominator `1 − μ sin β / cos φ` of Eq. 12 is not positive: the friction locks.
    #[error(
        "friction = {friction} is out of range; allowed: friction < cos(flare)/sin(stem) = {limit} \
         for these angles (Eq. 12 denominator must stay positive)"
    )]
    FrictionLocks {
        /// The rejected friction coefficient.
        friction: f64,
        /// `cos φ / sin β` for the given angles.
        limit: f64,
    },
}

impl LindqvistError {
    /// The [`LindqvistInput`] field the error is about.
    pub fn field(&self) -> &'static str {
        match self {
            Self::OutOfRange { field, .. } => field,
            Self::IceDoesNotFloat { .. } => "rho_water",
            Self::FrictionLocks { .. } => "friction",
        }
    }
}

/// Output of [`lindqvist`]; forces in newtons.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LindqvistResult {
    /// Flare angle φ = atan(tan β / sin α) (degrees).
    pub flare_angle_deg: f64,
    /// Crushing resistance Rc, Eq. 12 (before the speed factor).
    pub rc_n: f64,
    /// Bending resistance Rb, Eq. 13 (before the speed factor).
    pub rb_n: f64,
    /// Submersion resistance Rs, Eq. 14 (before the speed factor). Always computed; it enters
    /// `r_n` only when `with_submersion` is set.
    pub rs_n: f64,
    /// K of Eq. 15 (m).
    pub k_m: f64,
    /// `1 + 1.4 V / sqrt(g h)`, the speed factor of `Rc + Rb` in Eq. 16.
    pub breaking_speed_factor: f64,
    /// `1 + 9.4 V / sqrt(g L)`, the speed factor of `Rs` in Eq. 16.
    pub submersion_speed_factor: f64,
    /// Whether `r_n` includes the submersion term.
    pub with_submersion: bool,
    /// Total resistance R, Eq. 16.
    pub r_n: f64,
}

fn check(
    field: &'static str,
    value: f64,
    range: &'static str,
    ok: impl Fn(f64) -> bool,
) -> Result<(), LindqvistError> {
    if value.is_finite() && ok(value) {
        Ok(())
    } else {
        Err(LindqvistError::OutOfRange {
            field,
            value,
            range,
        })
    }
}

/// Flare angle φ = atan(tan β / sin α) in degrees, from the stem angle β and the waterline
/// entrance angle α (degrees).
pub fn flare_angle_deg(stem_angle_deg: f64, waterline_angle_deg: f64) -> f64 {
    let beta = stem_angle_deg.to_radians();
    let alpha = waterline_angle_deg.to_radians();
    (beta.tan() / alpha.sin()).atan().to_degrees()
}

impl LindqvistInput {
    /// Table 4 inputs at ice thickness `thickness_m` (3 kn, no submersion term).
    pub fn table4(thickness_m: f64) -> Self {
        Self {
            thickness_m,
            ..Self::default()
        }
    }

    /// Checks every field: finite, lengths, strengths, modulus, densities and g positive,
    /// angles in (0, 90) degrees, speed and snow ≥ 0, ν in [0, 0.5), μ in [0, 1], ice lighter
    /// than water, and `1 − μ sin β / cos φ > 0` (Eq. 12).
    pub fn validate(&self) -> Result<(), LindqvistError> {
        let pos = |v: f64| v > 0.0;
        let nonneg = |v: f64| v >= 0.0;
        let angle = |v: f64| v > 0.0 && v < 90.0;
        check("length_m", self.length_m, "> 0 m", pos)?;
        check("breadth_m", self.breadth_m, "> 0 m", pos)?;
        check("draught_m", self.draught_m, "> 0 m", pos)?;
        check(
            "stem_angle_deg",
            self.stem_angle_deg,
            "(0, 90) degrees",
            angle,
        )?;
        check(
            "waterline_angle_deg",
            self.waterline_angle_deg,
            "(0, 90) degrees",
            angle,
        )?;
        check("thickness_m", self.thickness_m, "(0, 50] m", |h| {
            h > 0.0 && h <= super::MAX_THICKNESS_M
        })?;
        check("speed_ms", self.speed_ms, ">= 0 m/s", nonneg)?;
        check(
            "flexural_strength_pa",
            self.flexural_strength_pa,
            "[1e4, 1e9] Pa (ice: ~0.3–2 MPa; the unit is Pa, not MPa)",
            |v| super::within(super::STRENGTH_RANGE_PA, v),
        )?;
        check(
            "youngs_modulus_pa",
            self.youngs_modulus_pa,
            "[1e6, 1e12] Pa (ice: ~1–10 GPa; the unit is Pa, not GPa)",
            |v| super::within(super::YOUNGS_MODULUS_RANGE_PA, v),
        )?;
        check("poisson", self.poisson, "[0, 0.5)", |v| {
            (0.0..0.5).contains(&v)
        })?;
        check("friction", self.friction, "[0, 1]", |v| {
            (0.0..=1.0).contains(&v)
        })?;
        check("rho_ice", self.rho_ice, "> 0 kg/m^3", pos)?;
        check("rho_water", self.rho_water, "> 0 kg/m^3", pos)?;
        check("gravity", self.gravity, "> 0 m/s^2", pos)?;
        check("snow_thickness_m", self.snow_thickness_m, ">= 0 m", nonneg)?;
        if self.rho_water <= self.rho_ice {
            return Err(LindqvistError::IceDoesNotFloat {
                rho_ice: self.rho_ice,
                rho_water: self.rho_water,
            });
        }
        let beta = self.stem_angle_deg.to_radians();
        let phi = flare_angle_deg(self.stem_angle_deg, self.waterline_angle_deg).to_radians();
        let limit = phi.cos() / beta.sin();
        if self.friction >= limit {
            return Err(LindqvistError::FrictionLocks {
                friction: self.friction,
                limit,
            });
        }
        Ok(())
    }
}

/// Lindqvist (1989) resistance, Eqs. 12–16 of Xue et al. (2019).
///
/// Does not validate: call [`LindqvistInput::validate`] first (or use [`lindqvist_checked`]);
/// out-of-range inputs give meaningless or non-finite numbers. `rc_n`, `rb_n` and `rs_n` are
/// the static terms (Eqs. 12–14); `r_n` is Eq. 16, with the `Rs` term only if
/// `with_submersion`. For very short or blunt hulls the length bracket of Eq. 15 can go
/// negative; the formula is returned as written.
pub fn lindqvist(input: &LindqvistInput) -> LindqvistResult {
    let LindqvistInput {
        length_m: l,
        breadth_m: b,
        draught_m: t,
        thickness_m: h,
        speed_ms: v,
        flexural_strength_pa: sigma_f,
        youngs_modulus_pa: e,
        poisson: nu,
        friction: mu,
        rho_ice,
        rho_water,
        gravity: g,
        with_submersion,
        snow_thickness_m,
        ..
    } = *input;
    let beta = input.stem_angle_deg.to_radians();
    let alpha = input.waterline_angle_deg.to_radians();
    // Flare angle φ = atan(tan β / sin α).
    let phi = (beta.tan() / alpha.sin()).atan();
    let (sb, cb, tb) = (beta.sin(), beta.cos(), beta.tan());
    let (sa, ta) = (alpha.sin(), alpha.tan());
    let (cp, tp) = (phi.cos(), phi.tan());

    // Eq. 12: crushing.
    let rc_n = 0.5 * sigma_f * h * h * (tb + mu * cb / cp) / (1.0 - mu * sb / cp);

    // Eq. 13: bending, with Lindqvist's sqrt(E / (12 (1 − ν²) g ρw)) = lc² / h^1.5.
    let stiffness = (e / (12.0 * (1.0 - nu * nu) * g * rho_water)).sqrt();
    let rb_n = 27.0 / 64.0 * sigma_f * b * h.powf(1.5) / stiffness
        * (tp + mu * cb / (cp * sa))
        * (1.0 + 1.0 / cp);

    // Eq. 15: K (m).
    let k_m = t * (b + t) / (b + 2.0 * t)
        + mu * (0.7 * l - t / tb - b / (4.0 * ta)
            + t * cb * cp * (1.0 / (sb * sb) + 1.0 / (ta * ta)).sqrt());

    // Eq. 14: submersion, with h_tot = ice + snow.
    let h_tot = h + snow_thickness_m;
    let rs_n = (rho_water - rho_ice) * g * h_tot * b * k_m;

    // Eq. 16: speed dependence.
    let breaking_speed_factor = 1.0 + 1.4 * v / (g * h).sqrt();
    let submersion_speed_factor = 1.0 + 9.4 * v / (g * l).sqrt();
    let mut r_n = (rc_n + rb_n) * breaking_speed_factor;
    if with_submersion {
        r_n += rs_n * submersion_speed_factor;
    }

    LindqvistResult {
        flare_angle_deg: phi.to_degrees(),
        rc_n,
        rb_n,
        rs_n,
        k_m,
        breaking_speed_factor,
        submersion_speed_factor,
        with_submersion,
        r_n,
    }
}

/// [`LindqvistInput::validate`], then [`lindqvist`].
pub fn lindqvist_checked(input: &LindqvistInput) -> Result<LindqvistResult, LindqvistError> {
    input.validate()?;
    Ok(lindqvist(input))
}
