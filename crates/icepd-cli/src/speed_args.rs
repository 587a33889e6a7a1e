//! The speed flags shared by the empirical formulas' commands (`lindqvist`, `riska`).

use crate::{flag_out_of_range, input_error};
use anyhow::Result;
use icepd::empirical::KNOT_MS;

/// Default speed in knots (the paper's 3 kn, Table 5).
pub const DEFAULT_SPEED_KN: f64 = 3.0;

/// A ship speed in knots or in m/s.
#[derive(clap::Args, Debug, Clone)]
pub struct SpeedArgs {
    /// Ship speed in knots [default: 3 kn when neither speed flag is given]
    #[arg(
        long,
        value_name = "KN",
        allow_negative_numbers = true,
        conflicts_with = "speed_ms"
    )]
    pub speed_kn: Option<f64>,
    /// Ship speed in m/s (alternative to --speed-kn)
    #[arg(long, value_name = "M/S", allow_negative_numbers = true)]
    pub speed_ms: Option<f64>,
}

impl SpeedArgs {
    /// The flag in effect and the speed in m/s; an input error (exit 2) naming the flag,
    /// its value and the allowed range unless the speed is finite and ≥ 0.
    pub fn resolve(&self) -> Result<(&'static str, f64)> {
        let (flag, value, ms) = match (self.speed_kn, self.speed_ms) {
            (Some(_), Some(_)) => {
                return Err(input_error(
                    "--speed-kn and --speed-ms are mutually exclusive",
                ))
            }
            (Some(kn), None) => ("--speed-kn", kn, kn * KNOT_MS),
            (None, Some(ms)) => ("--speed-ms", ms, ms),
            (None, None) => ("--speed-kn", DEFAULT_SPEED_KN, DEFAULT_SPEED_KN * KNOT_MS),
        };
        if !(value.is_finite() && value >= 0.0) {
            let unit = if flag == "--speed-kn" { "kn" } else { "m/s" };
            return Err(flag_out_of_range(flag, value, format!(">= 0 {unit}")));
        }
        Ok((flag, ms))
    }
}
