//! `icepd peaks`: the load peaks of a load history written by `icepd run` (`ice_load.csv`),
//! separated as full-scale ship ice-load records are (`analysis::load_peaks`).

use crate::cmd_period::HistoryArgs;
use crate::flag_out_of_range;
use anyhow::Result;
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
    println!("t_s,value_n");
    for p in &peaks {
        println!("{:.6},{:.1}", p.t_s, p.value_n);
    }
    Ok(())
}
