//! `icepd spectrum`: the power spectral density of a load history written by `icepd run`
//! (`ice_load.csv`) by Welch's method, with its spectral moments (`analysis::spectrum`).

use crate::cmd_period::HistoryArgs;
use crate::{flag_out_of_range, input_error};
use anyhow::Result;
use icepd::analysis::spectrum::{welch_psd, LoadSpectrum};
use icepd::output::{self, LegendPosition, LinePlot, Series};
use std::path::{Path, PathBuf};

/// Power spectral density of one column of a load history (`ice_load.csv`).
#[derive(clap::Args, Debug, Clone)]
pub struct SpectrumArgs {
    #[command(flatten)]
    pub history: HistoryArgs,
    /// Length of Welch's segments (s): the frequency resolution is its inverse. Segments overlap
    /// by half; longer ones resolve lower frequencies, shorter ones average more segments.
    #[arg(
        long,
        value_name = "S",
        default_value_t = 4.0,
        allow_negative_numbers = true
    )]
    pub segment_s: f64,
    /// Take the moments (standard deviation, peak, mean crossing period) over 0 < f ≤ this (Hz)
    /// only; default: up to the Nyquist frequency. A bow passing a lattice of spacing dx at
    /// speed v puts a line at v/dx that is the discretisation's, not the ice's.
    #[arg(long, value_name = "HZ", allow_negative_numbers = true)]
    pub max_hz: Option<f64>,
    /// Write the spectrum as CSV (`f_hz,psd`) to this file (refused if it exists).
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
    /// Draw the spectrum (log–log) to this PNG (refused if it exists).
    #[arg(long, value_name = "FILE")]
    pub png: Option<PathBuf>,
    /// Print JSON (the moments, and the spectrum itself).
    #[arg(long)]
    pub json: bool,
}

pub fn run(a: &SpectrumArgs) -> Result<()> {
    if !(a.segment_s.is_finite() && a.segment_s > 0.0) {
        return Err(flag_out_of_range(
            "--segment-s",
            a.segment_s,
            "a positive length (s), at most the window's",
        ));
    }
    if let Some(f) = a.max_hz {
        if !(f.is_finite() && f > 0.0) {
            return Err(flag_out_of_range(
                "--max-hz",
                f,
                "a positive frequency (Hz)",
            ));
        }
    }
    for (flag, path) in [("--csv", &a.csv), ("--png", &a.png)] {
        if let Some(p) = path {
            if p.exists() {
                return Err(input_error(format!(
                    "{flag} {}: the file exists; icepd does not overwrite results (remove it or name another)",
                    p.display()
                )));
            }
        }
    }
    let window = a.history.read()?;
    let (ts, ys): (Vec<f64>, Vec<f64>) = window.iter().copied().unzip();
    let dt = icepd::analysis::sample_interval(&ts);
    let (t0, t1) = (ts[0], ts[ts.len() - 1]);
    let samples = (a.segment_s / dt).round() as usize;
    if samples < 8 || samples > ys.len() {
        return Err(flag_out_of_range(
            "--segment-s",
            a.segment_s,
            format!(
                "[{:.4}, {:.3}] s: 8 samples of {dt:.3e} s up to the window's {} samples ([{t0:.3}, {t1:.3}] s)",
                8.0 * dt,
                ys.len() as f64 * dt,
                ys.len()
            ),
        ));
    }
    let mut s = welch_psd(&ys, dt, samples).map_err(|e| input_error(e.to_string()))?;
    if let Some(f) = a.max_hz {
        if f < s.resolution_hz {
            return Err(flag_out_of_range(
                "--max-hz",
                f,
                format!(
                    "at least the resolution 1/segment = {:.4} Hz (a longer --segment-s lowers it)",
                    s.resolution_hz
                ),
            ));
        }
        s.moments = s.band(f);
    }
    let m = s.moments;
    if let Some(p) = &a.csv {
        write_csv(p, &s)?;
    }
    if let Some(p) = &a.png {
        draw(p, &s, &a.history.column, [t0, t1])?;
    }
    if a.json {
        println!(
            "{}",
            serde_json::json!({
                "column": a.history.column,
                "window_s": [t0, t1],
                "sample_dt_s": dt,
                "spectrum": s,
            })
        );
        return Ok(());
    }
    println!(
        "{}: Welch PSD over [{t0:.3}, {t1:.3}] s, {} segments of {:.3} s (Hann, half overlap), resolution {:.4} Hz",
        a.history.column, s.segments, s.segment_s, s.resolution_hz
    );
    println!(
        "  up to {:.3} Hz: standard deviation √m0 = {:.4e}, peak at {:.4} Hz ({:.3} s), mean crossing period √(m0/m2) = {:.3} s",
        m.max_hz,
        m.m0.sqrt(),
        m.peak_frequency_hz,
        1.0 / m.peak_frequency_hz,
        m.mean_crossing_period_s
    );
    for (flag, p) in [("csv", &a.csv), ("png", &a.png)] {
        if let Some(p) = p {
            println!("  {flag}: {}", p.display());
        }
    }
    Ok(())
}

fn write_csv(path: &Path, s: &LoadSpectrum) -> Result<()> {
    output::write_atomic_with(path, |w| {
        use std::io::Write;
        writeln!(w, "f_hz,psd")?;
        for (f, p) in s.freq_hz.iter().zip(&s.psd) {
            writeln!(w, "{f:.6e},{p:.6e}")?;
        }
        Ok(())
    })
    .map_err(|e| input_error(format!("--csv {}: {e}", path.display())))
}

fn draw(path: &Path, s: &LoadSpectrum, column: &str, window: [f64; 2]) -> Result<()> {
    // Zero frequency has no place on a log axis, nor has an exactly zero bin.
    let (xs, ys): (Vec<f64>, Vec<f64>) = s
        .freq_hz
        .iter()
        .zip(&s.psd)
        .skip(1)
        .filter(|(_, p)| **p > 0.0)
        .map(|(f, p)| (*f, *p))
        .unzip();
    if xs.is_empty() {
        return Err(input_error(format!(
            "{column}: the spectrum is zero at every frequency above 0 (a constant load); nothing to draw"
        )));
    }
    let plot = LinePlot {
        title: format!(
            "{column}: power spectral density over {:.2}–{:.2} s ({} segments of {:.2} s)",
            window[0], window[1], s.segments, s.segment_s
        ),
        x_label: "frequency (Hz)".into(),
        y_label: if column.ends_with("_n") {
            "PSD (N² / Hz)".into()
        } else {
            "PSD (unit² / Hz)".into()
        },
        series: vec![Series::new(column, xs, ys)],
        legend: LegendPosition::Hidden,
        log_x: true,
        log_y: true,
        ..Default::default()
    };
    output::line_plot_png(path, &plot)
        .map_err(|e| input_error(format!("--png {}: {e}", path.display())))
}
