//! `icepd croasdale`: Croasdale's (1980) 2-D breaking load of level ice on a sloping
//! structure (`icepd::empirical::croasdale`). Defaults: the paper's ice on a 20° slope, no
//! friction, per metre of a narrow strip. SI units, the slope in degrees.

use crate::flag_out_of_range;
use anyhow::Result;
use icepd::empirical::{croasdale_checked, CroasdaleInput};

fn defaults() -> CroasdaleInput {
    CroasdaleInput::default()
}

/// Croasdale's 2-D breaking load of level ice on a slope (first break, no ride-up).
#[derive(clap::Args, Debug, Clone)]
pub struct CroasdaleArgs {
    /// Ice thickness h (m)
    #[arg(long, value_name = "M", allow_negative_numbers = true, default_value_t = defaults().thickness_m)]
    pub thickness: f64,
    /// Flexural strength sigma_f (Pa)
    #[arg(long, value_name = "PA", allow_negative_numbers = true, default_value_t = defaults().flexural_strength_pa)]
    pub flexural_strength: f64,
    /// Young's modulus E (Pa)
    #[arg(long, value_name = "PA", allow_negative_numbers = true, default_value_t = defaults().youngs_modulus_pa)]
    pub youngs_modulus: f64,
    /// Poisson's ratio (used with --plane-strain)
    #[arg(long, allow_negative_numbers = true, default_value_t = defaults().poisson)]
    pub poisson: f64,
    /// Slope of the structure to the horizontal (degrees, in (0, 90))
    #[arg(long, value_name = "DEG", allow_negative_numbers = true, default_value_t = defaults().slope_deg)]
    pub slope_deg: f64,
    /// Ice-structure friction coefficient
    #[arg(long, allow_negative_numbers = true, default_value_t = defaults().friction)]
    pub friction: f64,
    /// Width of ice in contact (m)
    #[arg(long, value_name = "M", allow_negative_numbers = true, default_value_t = defaults().width_m)]
    pub width: f64,
    /// Water density (kg/m3)
    #[arg(long, allow_negative_numbers = true, default_value_t = defaults().rho_water)]
    pub rho_water: f64,
    /// Gravitational acceleration (m/s2)
    #[arg(long, allow_negative_numbers = true, default_value_t = defaults().gravity)]
    pub gravity: f64,
    /// A wide sheet (plate modulus E/(1 - nu^2)) instead of a strip with free sides
    #[arg(long)]
    pub plane_strain: bool,
    /// Print JSON
    #[arg(long)]
    pub json: bool,
}

pub fn run(a: &CroasdaleArgs) -> Result<()> {
    let input = CroasdaleInput {
        thickness_m: a.thickness,
        flexural_strength_pa: a.flexural_strength,
        youngs_modulus_pa: a.youngs_modulus,
        poisson: a.poisson,
        slope_deg: a.slope_deg,
        friction: a.friction,
        width_m: a.width,
        rho_water: a.rho_water,
        gravity: a.gravity,
        plane_strain: a.plane_strain,
    };
    let r = croasdale_checked(&input).map_err(|e| {
        let flag = e
            .key
            .trim_end_matches("_pa")
            .trim_end_matches("_m")
            .replace('_', "-");
        flag_out_of_range(&format!("--{flag}"), e.shown_value(), e.allowed)
    })?;
    if a.json {
        println!("{}", serde_json::to_string(&r)?);
    } else {
        println!(
            "Croasdale 2-D breaking load, {} m ice on a {}° slope, μ = {}, width {} m ({}):",
            input.thickness_m,
            input.slope_deg,
            input.friction,
            input.width_m,
            if input.plane_strain {
                "plane strain"
            } else {
                "beam"
            }
        );
        println!("  vertical V      {:>12.1} N", r.vertical_n);
        println!("  horizontal H    {:>12.1} N", r.horizontal_n);
        println!("  length 1/beta   {:>12.3} m", r.characteristic_length_m);
        println!(
            "  crack at        {:>12.3} m from the edge",
            r.break_distance_m
        );
        println!("  edge deflection {:>12.3} m", r.edge_deflection_m);
    }
    Ok(())
}
