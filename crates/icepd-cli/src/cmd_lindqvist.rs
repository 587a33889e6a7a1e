//! `icepd lindqvist`: the Lindqvist (1989) level-ice resistance, Eqs. 12–16 of Xue et al.
//! (2019), from the command line. Every flag defaults to Table 4 (h = 0.5 m, 3 kn, no
//! submersion term), so the bare command prints the first Lindqvist row of Table 5.
//! All values are SI (m, Pa, kg/m³, m/s²), angles in degrees, speed in knots or m/s.

use crate::input_error;
use crate::speed_args::SpeedArgs;
use anyhow::Result;
use icepd::empirical::{lindqvist, LindqvistError, LindqvistInput, LindqvistResult, KNOT_MS};

fn table4() -> LindqvistInput {
    LindqvistInput::default()
}

/// Lindqvist (1989) empirical level-ice resistance, Eqs. 12-16 of Xue et al. (2019).
/// Every flag defaults to Table 4 (h = 0.5 m, 3 kn); units are SI, angles in degrees.
#[derive(clap::Args, Debug, Clone)]
pub struct LindqvistArgs {
    /// Ship length L (m)
    #[arg(
        long,
        value_name = "M",
        allow_negative_numbers = true,
        default_value_t = table4().length_m
    )]
    pub length: f64,
    /// Ship breadth B (m)
    #[arg(
        long,
        value_name = "M",
        allow_negative_numbers = true,
        default_value_t = table4().breadth_m
    )]
    pub breadth: f64,
    /// Draught T (m)
    #[arg(
        long,
        value_name = "M",
        allow_negative_numbers = true,
        default_value_t = table4().draught_m
    )]
    pub draught: f64,
    /// Stem angle beta (degrees, in (0, 90))
    #[arg(
        long,
        value_name = "DEG",
        allow_negative_numbers = true,
        default_value_t = table4().stem_angle_deg
    )]
    pub stem_angle_deg: f64,
    /// Waterline entrance angle alpha (degrees, in (0, 90))
    #[arg(
        long,
        value_name = "DEG",
        allow_negative_numbers = true,
        default_value_t = table4().waterline_angle_deg
    )]
    pub waterline_angle_deg: f64,
    /// Level-ice thickness h (m)
    #[arg(
        long,
        value_name = "M",
        allow_negative_numbers = true,
        default_value_t = table4().thickness_m
    )]
    pub thickness: f64,
    #[command(flatten)]
    pub speed: SpeedArgs,
    /// Flexural strength of ice sigma_f (Pa)
    #[arg(
        long,
        value_name = "PA",
        allow_negative_numbers = true,
        default_value_t = table4().flexural_strength_pa
    )]
    pub flexural_strength: f64,
    /// Young's modulus of ice E (Pa)
    #[arg(
        long,
        value_name = "PA",
        allow_negative_numbers = true,
        default_value_t = table4().youngs_modulus_pa
    )]
    pub youngs_modulus: f64,
    /// Poisson's ratio of ice nu
    #[arg(
        long,
        value_name = "NU",
        allow_negative_numbers = true,
        default_value_t = table4().poisson
    )]
    pub poisson: f64,
    /// Ship-ice kinetic friction coefficient mu
    #[arg(
        long,
        value_name = "MU",
        allow_negative_numbers = true,
        default_value_t = table4().friction
    )]
    pub friction: f64,
    /// Ice density rho_i (kg/m^3)
    #[arg(
        long,
        value_name = "KG/M3",
        allow_negative_numbers = true,
        default_value_t = table4().rho_ice
    )]
    pub rho_ice: f64,
    /// Sea-water density rho_w (kg/m^3)
    #[arg(
        long,
        value_name = "KG/M3",
        allow_negative_numbers = true,
        default_value_t = table4().rho_water
    )]
    pub rho_water: f64,
    /// Gravitational acceleration g (m/s^2)
    #[arg(
        long,
        value_name = "M/S2",
        allow_negative_numbers = true,
        default_value_t = table4().gravity
    )]
    pub gravity: f64,
    /// Snow thickness on the ice (m); enters only the submersion term (Eq. 14)
    #[arg(
        long,
        value_name = "M",
        allow_negative_numbers = true,
        default_value_t = table4().snow_thickness_m
    )]
    pub snow_thickness: f64,
    /// Include the submersion term R_s in the total R (Table 5 leaves it out)
    #[arg(long)]
    pub with_submersion: bool,
    /// Print exactly one JSON object instead of the table
    #[arg(long)]
    pub json: bool,
}

/// The command-line flag that sets a [`LindqvistInput`] field.
fn flag_of(field: &str, speed_flag: &'static str) -> &'static str {
    match field {
        "length_m" => "--length",
        "breadth_m" => "--breadth",
        "draught_m" => "--draught",
        "stem_angle_deg" => "--stem-angle-deg",
        "waterline_angle_deg" => "--waterline-angle-deg",
        "thickness_m" => "--thickness",
        "speed_ms" => speed_flag,
        "flexural_strength_pa" => "--flexural-strength",
        "youngs_modulus_pa" => "--youngs-modulus",
        "poisson" => "--poisson",
        "friction" => "--friction",
        "rho_ice" => "--rho-ice",
        "rho_water" => "--rho-water",
        "gravity" => "--gravity",
        "snow_thickness_m" => "--snow-thickness",
        _ => "(unknown flag)",
    }
}

impl LindqvistArgs {
    /// Builds and validates the library input; errors name the flag and its allowed range.
    pub fn to_input(&self) -> Result<LindqvistInput> {
        let (speed_flag, speed_ms) = self.speed.resolve()?;
        let input = LindqvistInput {
            length_m: self.length,
            breadth_m: self.breadth,
            draught_m: self.draught,
            stem_angle_deg: self.stem_angle_deg,
            waterline_angle_deg: self.waterline_angle_deg,
            thickness_m: self.thickness,
            speed_ms,
            flexural_strength_pa: self.flexural_strength,
            youngs_modulus_pa: self.youngs_modulus,
            poisson: self.poisson,
            friction: self.friction,
            rho_ice: self.rho_ice,
            rho_water: self.rho_water,
            gravity: self.gravity,
            with_submersion: self.with_submersion,
            snow_thickness_m: self.snow_thickness,
        };
        if let Err(e) = input.validate() {
            return Err(input_error(flag_message(&e, speed_flag)));
        }
        Ok(input)
    }
}

/// Rewrites a library validation error in terms of command-line flags.
fn flag_message(e: &LindqvistError, speed_flag: &'static str) -> String {
    match e {
        LindqvistError::OutOfRange {
            field,
            value,
            range,
        } => {
            let flag = flag_of(field, speed_flag);
            let value = icepd::scenario::compact_number(&value.to_string());
            format!("{flag} = {value} is out of range; allowed: {range}")
        }
        LindqvistError::IceDoesNotFloat { rho_ice, rho_water } => format!(
            "--rho-water = {rho_water} is out of range; allowed: > --rho-ice = {rho_ice} kg/m^3 \
             (ice must float)"
        ),
        LindqvistError::FrictionLocks { friction, limit } => format!(
            "--friction = {friction} is out of range; allowed: [0, {limit:.4}) for these \
             --stem-angle-deg and --waterline-angle-deg (cos(flare)/sin(stem); Eq. 12 \
             denominator must stay positive)"
        ),
    }
}

/// The human-readable table printed by [`run`].
pub fn render_table(input: &LindqvistInput, r: &LindqvistResult) -> String {
    let kn = input.speed_ms / KNOT_MS;
    let rs_note = if r.with_submersion {
        "included"
    } else {
        "not in R; add with --with-submersion"
    };
    let row = |name: &str, what: &str, value: f64, note: &str| {
        let line = format!(
            "  {name:<4} {what:<24} {value:>16.2} N {kn:>11.2} kN  {note}",
            kn = value / 1e3
        );
        format!("{}\n", line.trim_end())
    };
    let mut s = String::new();
    s.push_str("Lindqvist (1989) level-ice resistance, Xue et al. (2019) Eqs. 12-16\n");
    s.push_str(&format!(
        "  h = {:.3} m, V = {:.4} m/s ({:.3} kn), flare angle phi = {:.3} deg\n",
        input.thickness_m, input.speed_ms, kn, r.flare_angle_deg
    ));
    s.push_str(&row("R_c", "crushing (Eq. 12)", r.rc_n, ""));
    s.push_str(&row("R_b", "bending (Eq. 13)", r.rb_n, ""));
    s.push_str(&row("R_s", "submersion (Eq. 14)", r.rs_n, rs_note));
    s.push_str(&row(
        "R",
        "total (Eq. 16)",
        r.r_n,
        &format!(
            "speed factors {:.4} (R_c+R_b), {:.4} (R_s)",
            r.breaking_speed_factor, r.submersion_speed_factor
        ),
    ));
    s
}

/// The single JSON object printed by [`run`] with `--json`.
pub fn render_json(r: &LindqvistResult) -> Result<String> {
    Ok(serde_json::to_string(r)?)
}

/// Runs the subcommand: validates the flags, evaluates Eqs. 12–16 and prints the result.
pub fn run(args: &LindqvistArgs) -> Result<()> {
    let input = args.to_input()?;
    let r = lindqvist(&input);
    if args.json {
        println!("{}", render_json(&r)?);
    } else {
        print!("{}", render_table(&input, &r));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser, Debug)]
    struct Cli {
        #[command(flatten)]
        args: LindqvistArgs,
    }

    fn parse(argv: &[&str]) -> std::result::Result<LindqvistArgs, clap::Error> {
        let mut v = vec!["icepd-lindqvist"];
        v.extend_from_slice(argv);
        Cli::try_parse_from(v).map(|c| c.args)
    }

    #[test]
    fn defaults_are_table4() {
        let input = parse(&[]).unwrap().to_input().unwrap();
        assert_eq!(input, LindqvistInput::default());
        let r = lindqvist(&input);
        assert!((r.r_n / 386_801.37 - 1.0).abs() < 5e-3);
    }

    #[test]
    fn speed_flags() {
        let kn = parse(&["--speed-kn", "5"]).unwrap().to_input().unwrap();
        assert!((kn.speed_ms - 5.0 * KNOT_MS).abs() < 1e-12);
        let ms = parse(&["--speed-ms", "2.5"]).unwrap().to_input().unwrap();
        assert_eq!(ms.speed_ms, 2.5);
        assert!(parse(&["--speed-kn", "3", "--speed-ms", "1"]).is_err());
        let e = parse(&["--speed-kn", "-1"])
            .unwrap()
            .to_input()
            .unwrap_err()
            .to_string();
        assert!(e.contains("--speed-kn") && e.contains(">= 0 kn"), "{e}");
    }

    #[test]
    fn bad_values_name_the_flag_and_range() {
        for (argv, flag, range) in [
            (&["--length", "-5"][..], "--length", "> 0 m"),
            (&["--stem-angle-deg", "90"], "--stem-angle-deg", "(0, 90)"),
            (
                &["--waterline-angle-deg=0"],
                "--waterline-angle-deg",
                "(0, 90)",
            ),
            (&["--thickness", "0"], "--thickness", "(0, 50] m"),
            (&["--thickness", "1e300"], "--thickness", "(0, 50] m"),
            (&["--speed-ms", "NaN"], "--speed-ms", ">= 0 m/s"),
            (&["--poisson", "0.6"], "--poisson", "[0, 0.5)"),
            (&["--friction", "2"], "--friction", "[0, 1]"),
            (&["--rho-water", "900"], "--rho-water", "> --rho-ice"),
            (
                &["--youngs-modulus", "-1e9"],
                "--youngs-modulus",
                "[1e6, 1e12] Pa",
            ),
            (&["--youngs-modulus", "1.8"], "--youngs-modulus", "not GPa"),
            (
                &["--flexural-strength", "1.125"],
                "--flexural-strength",
                "not MPa",
            ),
            (
                &[
                    "--stem-angle-deg",
                    "60",
                    "--waterline-angle-deg",
                    "30",
                    "--friction",
                    "0.8",
                ],
                "--friction",
                "allowed: [0, 0.",
            ),
        ] {
            let e = parse(argv).unwrap().to_input().unwrap_err().to_string();
            assert!(e.starts_with(flag), "{argv:?}: {e}");
            assert!(e.contains(range), "{argv:?}: {e}");
        }
    }

    #[test]
    fn json_is_one_object_with_the_four_forces() {
        let args = parse(&["--with-submersion", "--json"]).unwrap();
        let r = lindqvist(&args.to_input().unwrap());
        let s = render_json(&r).unwrap();
        assert!(!s.contains('\n'));
        let v: serde_json::Value = serde_json::from_str(&s).unwrap();
        for k in ["rc_n", "rb_n", "rs_n", "r_n"] {
            assert!(v[k].as_f64().unwrap() > 0.0, "{k}");
        }
        let table = render_table(&args.to_input().unwrap(), &r);
        for k in ["R_c", "R_b", "R_s", "R ", " N", " kN"] {
            assert!(table.contains(k), "{k}: {table}");
        }
    }
}
