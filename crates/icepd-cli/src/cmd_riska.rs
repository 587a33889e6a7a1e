//! `icepd riska`: Riska et al. (1997) level-ice resistance (`icepd::empirical::riska`), the
//! Finnish-Swedish Ice Class Rules' formula. Defaults: the paper's icebreaker in 0.5 m ice at
//! 3 kn, its 16 m bow, a parallel midbody of L/2. SI units, the stem angle in degrees.

use crate::flag_out_of_range;
use crate::speed_args::SpeedArgs;
use anyhow::Result;
use icepd::empirical::{riska_checked, RiskaInput, KNOT_MS};

fn defaults() -> RiskaInput {
    RiskaInput::default()
}

/// Riska's level-ice resistance R = C1 + C2 v (ship dimensions, ice thickness and speed).
#[derive(clap::Args, Debug, Clone)]
pub struct RiskaArgs {
    /// Ship length L (m)
    #[arg(long, value_name = "M", allow_negative_numbers = true, default_value_t = defaults().length_m)]
    pub length: f64,
    /// Breadth B (m)
    #[arg(long, value_name = "M", allow_negative_numbers = true, default_value_t = defaults().breadth_m)]
    pub breadth: f64,
    /// Draught T (m)
    #[arg(long, value_name = "M", allow_negative_numbers = true, default_value_t = defaults().draught_m)]
    pub draught: f64,
    /// Bow length L_bow (m)
    #[arg(long, value_name = "M", allow_negative_numbers = true, default_value_t = defaults().bow_length_m)]
    pub bow_length: f64,
    /// Parallel midbody length L_par (m) [default: half the ship length]
    #[arg(long, value_name = "M", allow_negative_numbers = true)]
    pub parallel_length: Option<f64>,
    /// Stem angle at the centreline, to the horizontal (degrees)
    #[arg(long, value_name = "DEG", allow_negative_numbers = true, default_value_t = defaults().stem_angle_deg)]
    pub stem_angle_deg: f64,
    /// Ice thickness h (m)
    #[arg(long, value_name = "M", allow_negative_numbers = true, default_value_t = defaults().thickness_m)]
    pub thickness: f64,
    #[command(flatten)]
    pub speed: SpeedArgs,
    /// Print JSON
    #[arg(long)]
    pub json: bool,
}

pub fn run(a: &RiskaArgs) -> Result<()> {
    let (_, speed_ms) = a.speed.resolve()?;
    let input = RiskaInput {
        length_m: a.length,
        breadth_m: a.breadth,
        draught_m: a.draught,
        bow_length_m: a.bow_length,
        parallel_length_m: a.parallel_length.unwrap_or(0.5 * a.length),
        stem_angle_deg: a.stem_angle_deg,
        thickness_m: a.thickness,
        speed_ms,
    };
    let r = riska_checked(&input).map_err(|e| {
        let flag = if e.key == "stem_angle_deg" {
            "stem-angle-deg".to_string()
        } else {
            e.key.trim_end_matches("_m").replace('_', "-")
        };
        flag_out_of_range(&format!("--{flag}"), e.shown_value(), e.allowed)
    })?;
    for w in &r.warnings {
        eprintln!("warning: {w}: the formula was fitted to merchant ships in that range");
    }
    if a.json {
        println!("{}", serde_json::to_string(&r)?);
    } else {
        println!(
            "Riska level-ice resistance, {} m ice at {:.4} m/s ({:.2} kn), L = {} m, B = {} m, T = {} m:",
            input.thickness_m,
            input.speed_ms,
            input.speed_ms / KNOT_MS,
            input.length_m,
            input.breadth_m,
            input.draught_m
        );
        println!("  C1   {:>12.1} N", r.c1_n);
        println!("  C2   {:>12.1} N/(m/s)", r.c2_n_per_ms);
        println!("  R    {:>12.1} N", r.r_n);
    }
    Ok(())
}
