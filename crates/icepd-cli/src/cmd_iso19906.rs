//! `icepd iso19906`: ISO 19906's global ice crushing load on a vertical structure
//! (`icepd::empirical::iso19906`). Defaults: 0.5 m ice on a 2 m wide face, C_R = 2.8 MPa.

use crate::flag_out_of_range;
use anyhow::Result;
use icepd::empirical::{iso19906_checked, Iso19906Input};

fn defaults() -> Iso19906Input {
    Iso19906Input::default()
}

/// ISO 19906 global ice crushing load on a vertical structure, F = C_R (h/1 m)^n (w/h)^-0.16 h w.
#[derive(clap::Args, Debug, Clone)]
pub struct Iso19906Args {
    /// Ice thickness h (m)
    #[arg(long, value_name = "M", allow_negative_numbers = true, default_value_t = defaults().thickness_m)]
    pub thickness: f64,
    /// Width of the structure at the waterline w (m), a cylinder's diameter
    #[arg(long, value_name = "M", allow_negative_numbers = true, default_value_t = defaults().width_m)]
    pub width: f64,
    /// Ice strength coefficient C_R (Pa): 2.8e6 Arctic, 2.4e6 sub-Arctic, 1.8e6 Baltic
    #[arg(long, value_name = "PA", allow_negative_numbers = true, default_value_t = defaults().strength_coefficient_pa)]
    pub cr: f64,
    /// Print JSON
    #[arg(long)]
    pub json: bool,
}

pub fn run(a: &Iso19906Args) -> Result<()> {
    let input = Iso19906Input {
        thickness_m: a.thickness,
        width_m: a.width,
        strength_coefficient_pa: a.cr,
    };
    let r = iso19906_checked(&input).map_err(|e| {
        let flag = match e.key {
            "strength_coefficient_pa" => "cr".to_string(),
            k => k.trim_end_matches("_m").to_string(),
        };
        flag_out_of_range(&format!("--{flag}"), e.shown_value(), e.allowed)
    })?;
    for w in &r.warnings {
        eprintln!("warning: {w}");
    }
    if a.json {
        println!("{}", serde_json::to_string(&r)?);
    } else {
        println!(
            "ISO 19906 global crushing load, {} m ice on a {} m wide face, C_R = {} MPa:",
            input.thickness_m,
            input.width_m,
            input.strength_coefficient_pa / 1e6
        );
        println!("  exponent n      {:>12.3}", r.n);
        println!("  pressure p_G    {:>12.4} MPa", r.pressure_pa / 1e6);
        println!("  load F          {:>12.1} N", r.load_n);
    }
    Ok(())
}
