//! `icepd peaks`: the load peaks of a load history written by `icepd run` (`ice_load.csv`),
//! separated as full-scale ship ice-load records are (`analysis::load_peaks`).

use crate::cmd_period::HistoryArgs;
use crate::{flag_out_of_range, input_error};
use anyhow::Result;
use icepd::analysis::extremes::event_maximum;
use icepd::analysis::{load_peaks, mean_interval, LoadPeak, RAYLEIGH_SEPARATION};

/// Load peaks of one column of a load history (`ice_load.csv`).
#[derive(clap::Args, Debug, Clone)]
pub struct PeaksArgs {
    #[command(flatten)]
    pub history: HistoryArgs,
    /// Only maxima above this load count as peaks (N); default: the window's mean, as the run
    /// summary's `resistance_peaks`.
    #[arg(long, value_name = "N", allow_negative_numbers = true)]
    pub threshold_n: Option<f64>,
    /// Two maxima are two peaks only if the load between them falls below this fraction of the
    /// smaller (the Rayleigh separation), in (0, 1].
    #[arg(long, default_value_t = RAYLEIGH_SEPARATION)]
    pub separation: f64,
    /// Also estimate the largest peak over an exposure this long (s), by the event-maximum
    /// method: the peaks' excess over the threshold taken as exponential and their arrivals as
    /// Poisson, fitted to this record (`analysis::extremes`). E.g. 3600 for an hour in this ice.
    #[arg(long, value_name = "S")]
    pub exposure_s: Option<f64>,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

pub fn run(a: &PeaksArgs) -> Result<()> {
    if !(a.separation > 0.0 && a.separation <= 1.0) {
        return Err(flag_out_of_range(
            "--separation",
            a.separation,
            "(0, 1] (the fraction of the smaller peak the load must fall below between two peaks)",
        ));
    }
    if let Some(th) = a.threshold_n {
        if !th.is_finite() {
            return Err(flag_out_of_range("--threshold-n", th, "a finite load (N)"));
        }
    }
    if let Some(t) = a.exposure_s {
        if !(t.is_finite() && t > 0.0) {
            return Err(flag_out_of_range(
                "--exposure-s",
                t,
                "a positive duration (s)",
            ));
        }
    }
    let window = a.history.read()?;
    let (ts, ys): (Vec<f64>, Vec<f64>) = window.iter().copied().unzip();
    let mean = ys.iter().sum::<f64>() / ys.len() as f64;
    let threshold = a.threshold_n.unwrap_or(mean);
    let peaks = load_peaks(&ts, &ys, threshold, a.separation);
    let (t0, t1) = (ts[0], ts[ts.len() - 1]);
    let interval = mean_interval(&peaks);
    let largest = peaks
        .iter()
        .copied()
        .max_by(|p, q| p.value_n.total_cmp(&q.value_n));
    let extreme = match a.exposure_s {
        None => None,
        Some(t) => Some(event_maximum(&peaks, threshold, t1 - t0, t).map_err(|e| {
            input_error(format!(
                "--exposure-s {t}: {e} (this record: {} peaks in {:.3} s)",
                peaks.len(),
                t1 - t0
            ))
        })?),
    };
    if a.json {
        println!(
            "{}",
            serde_json::json!({
                "column": a.history.column,
                "window_s": [t0, t1],
                "threshold_n": threshold,
                "separation": a.separation,
                "count": peaks.len(),
                "mean_interval_s": interval,
                "peaks": peaks,
                "extreme": extreme,
            })
        );
        return Ok(());
    }
    println!(
        "{}: {} peaks above {threshold:.0} N over [{t0:.3}, {t1:.3}] s (separation {}: the load falls below {} × the smaller between two){}",
        a.history.column,
        peaks.len(),
        a.separation,
        a.separation,
        match interval {
            Some(dt) => format!(", mean interval {dt:.3} s"),
            None => String::new(),
        }
    );
    if let Some(LoadPeak { t_s, value_n }) = largest {
        println!("largest {value_n:.0} N at {t_s:.3} s");
    }
    if let Some(e) = extreme {
        println!(
            "over {:.0} s ({:.0} peaks expected, {:.4} a second; excess over the threshold taken as exponential, mean α = {:.0} ± {:.0} N, coefficient of variation {:.2} (1 if exponential)): most probable largest peak {:.0} N, mean {:.0} N, exceeded with 1% probability {:.0} N",
            e.exposure_s,
            e.rate_per_s * e.exposure_s,
            e.rate_per_s,
            e.alpha_n,
            e.alpha_standard_error_n,
            e.excess_cv,
            e.most_probable_n,
            e.mean_n,
            e.exceeded_at_1_percent_n
        );
    }
    println!("t_s,value_n");
    for p in &peaks {
        println!("{:.6},{:.1}", p.t_s, p.value_n);
    }
    Ok(())
}
