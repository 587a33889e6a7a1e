//! The extreme ice load over a longer exposure, from the peaks of a short record: the
//! event-maximum method of Jordaan and co-workers (Jordaan, *Mechanics of Ice–Structure
//! Interaction*, Eng. Fract. Mech. 68, 2001; Jordaan, Maes, Brown and Hermans, "Probabilistic
//! analysis of local ice pressures", J. Offshore Mech. Arct. Eng. 115, 1993), used on measured
//! hull loads (Suominen and Kujala) and in ISO 19906's local pressures.
//!
//! Not in the paper, whose design figure is the largest load of one 20 s run. The peaks of a
//! load record above a threshold x0 arrive as a Poisson process of rate ν and their excess over
//! x0 is exponential with mean α. The largest of the peaks in an exposure T then follows
//! Gumbel's law F(z) = exp(−νT·e^{−(z − x0)/α}): most probable value x0 + α ln(νT), mean
//! x0 + α (ln(νT) + γ), and the value exceeded with probability p, x0 − α ln(−ln(1 − p)/(νT)).
//! A 20 s record holds tens of peaks, so α and ν carry a sampling error of order 1/√n, which
//! [`ExtremeEstimate::alpha_standard_error_n`] states; the extrapolation assumes the record is
//! a stationary sample of the exposure.

use super::LoadPeak;

/// Euler–Mascheroni constant: the mean of the standard Gumbel law.
const EULER_GAMMA: f64 = 0.577_215_664_901_532_9;

/// The extreme-value estimate from the peaks of one record.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct ExtremeEstimate {
    /// Threshold x0 the peaks exceed (N).
    pub threshold_n: f64,
    /// Number of peaks above it, and the record's length they came from (s).
    pub peaks: usize,
    pub record_s: f64,
    /// Their arrival rate ν = peaks / record (1/s).
    pub rate_per_s: f64,
    /// Mean excess α of the peaks over x0 (N): the exponential law's maximum-likelihood scale.
    pub alpha_n: f64,
    /// α/√n: its standard error.
    pub alpha_standard_error_n: f64,
    /// Coefficient of variation of the excesses (sample sd over mean): 1 for an exponential
    /// law, so a check of the assumption (well below 1: the peaks are more alike than
    /// exponential, and the extrapolation overstates the extreme; well above: it understates).
    pub excess_cv: f64,
    /// The exposure T (s) the extreme is for.
    pub exposure_s: f64,
    /// Most probable largest peak over T (the Gumbel mode), x0 + α ln(νT) (N).
    pub most_probable_n: f64,
    /// Mean largest peak over T, x0 + α (ln(νT) + γ) (N).
    pub mean_n: f64,
    /// The largest peak over T that is exceeded with probability 1/100 (N).
    pub exceeded_at_1_percent_n: f64,
}

/// Why no estimate can be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ExtremeError {
    #[error("{0} peaks above the threshold: at least 2 are needed to fit their excess")]
    TooFewPeaks(usize),
    #[error("record of {0} s: must be positive and finite")]
    Record(f64),
    #[error("exposure of {exposure_s} s: must be finite and longer than one mean interval between peaks ({interval_s:.3} s)")]
    Exposure { exposure_s: f64, interval_s: f64 },
}

/// The event-maximum estimate over an exposure of `exposure_s` from the `peaks` (all above
/// `threshold_n`, as [`super::load_peaks`] gives them) of a record `record_s` long.
pub fn event_maximum(
    peaks: &[LoadPeak],
    threshold_n: f64,
    record_s: f64,
    exposure_s: f64,
) -> Result<ExtremeEstimate, ExtremeError> {
    if !(record_s.is_finite() && record_s > 0.0) {
        return Err(ExtremeError::Record(record_s));
    }
    let n = peaks.len();
    if n < 2 {
        return Err(ExtremeError::TooFewPeaks(n));
    }
    let rate = n as f64 / record_s;
    // νT ≥ 1: an exposure shorter than one interval has no "largest of the peaks" to predict.
    if !(exposure_s.is_finite() && exposure_s * rate >= 1.0) {
        return Err(ExtremeError::Exposure {
            exposure_s,
            interval_s: 1.0 / rate,
        });
    }
    let alpha = peaks.iter().map(|p| p.value_n - threshold_n).sum::<f64>() / n as f64;
    let var = peaks
        .iter()
        .map(|p| (p.value_n - threshold_n - alpha).powi(2))
        .sum::<f64>()
        / (n - 1) as f64;
    let events = rate * exposure_s;
    let ln_events = events.ln();
    Ok(ExtremeEstimate {
        threshold_n,
        peaks: n,
        record_s,
        rate_per_s: rate,
        alpha_n: alpha,
        alpha_standard_error_n: alpha / (n as f64).sqrt(),
        excess_cv: var.sqrt() / alpha,
        exposure_s,
        most_probable_n: threshold_n + alpha * ln_events,
        mean_n: threshold_n + alpha * (ln_events + EULER_GAMMA),
        exceeded_at_1_percent_n: threshold_n - alpha * ((-(0.99f64).ln()) / events).ln(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn peaks_of(values: &[f64]) -> Vec<LoadPeak> {
        values
            .iter()
            .enumerate()
            .map(|(i, v)| LoadPeak {
                t_s: i as f64,
                value_n: *v,
            })
            .collect()
    }

    /// Hand calculation: excesses 1, 2, 3, 6 kN over 10 kN in 8 s: α = 3 kN, ν = 0.5/s; over
    /// 200 s, νT = 100: mode 10 + 3 ln 100 = 23.8155 kN, mean + 3γ, 1% value
    /// 10 − 3 ln(−ln 0.99 / 100) = 37.61596 kN.
    #[test]
    fn hand_calculation() {
        let p = peaks_of(&[11e3, 12e3, 13e3, 16e3]);
        let e = event_maximum(&p, 10e3, 8.0, 200.0).unwrap();
        assert_eq!(e.peaks, 4);
        assert!((e.rate_per_s - 0.5).abs() < 1e-12);
        assert!((e.alpha_n - 3e3).abs() < 1e-9);
        assert!((e.alpha_standard_error_n - 1.5e3).abs() < 1e-9);
        // Excesses 1, 2, 3, 6: sample sd √(14/3) kN over the mean 3 kN.
        assert!((e.excess_cv - (14.0f64 / 3.0).sqrt() / 3.0).abs() < 1e-12);
        assert!((e.most_probable_n - 23_815.51).abs() < 0.01, "{e:?}");
        assert!((e.mean_n - (23_815.51 + 3e3 * 0.577_215_66)).abs() < 0.01);
        let p1 = 10e3 - 3e3 * ((-(0.99f64).ln()) / 100.0).ln();
        assert!((e.exceeded_at_1_percent_n - p1).abs() < 1e-6);
        assert!(
            (e.exceeded_at_1_percent_n - 37_615.96).abs() < 0.01,
            "{e:?}"
        );
    }

    /// The Gumbel law is right: on many records of Poisson-many exponential peaks, the largest
    /// peak of each exposure has the predicted mean, and exceeds the 1% value in about 1% of
    /// the exposures.
    #[test]
    fn the_largest_of_exponential_peaks_follows_the_prediction() {
        // A fixed linear congruential sequence, uniform on (0, 1).
        let mut x: u64 = 987_654_321;
        let mut uniform = move || {
            x = x
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((x >> 11) as f64 + 0.5) / (1u64 << 53) as f64
        };
        let (x0, alpha, per_exposure) = (5e4, 2e4, 200usize);
        let exposures = 4000;
        let mut maxima = Vec::with_capacity(exposures);
        for _ in 0..exposures {
            let m = (0..per_exposure)
                .map(|_| x0 - alpha * uniform().ln())
                .fold(f64::NEG_INFINITY, f64::max);
            maxima.push(m);
        }
        // The prediction from the exact law: νT = 200 events per exposure.
        let exact = peaks_of(&[x0 + alpha, x0 + alpha]);
        let e = event_maximum(&exact, x0, 2.0, 200.0).unwrap();
        let mean = maxima.iter().sum::<f64>() / exposures as f64;
        // Gumbel's sd is απ/√6; over 4000 exposures the mean's error is ~0.02 α.
        assert!(
            (mean - e.mean_n).abs() < 0.06 * alpha,
            "{mean} against {}",
            e.mean_n
        );
        let above = maxima
            .iter()
            .filter(|m| **m > e.exceeded_at_1_percent_n)
            .count();
        assert!(
            (20..=62).contains(&above),
            "{above} of {exposures} above the 1% value"
        );
    }

    #[test]
    fn bad_inputs_are_refused() {
        let p = peaks_of(&[2.0, 3.0]);
        assert_eq!(
            event_maximum(&p[..1], 1.0, 10.0, 100.0),
            Err(ExtremeError::TooFewPeaks(1))
        );
        assert_eq!(
            event_maximum(&p, 1.0, 0.0, 100.0),
            Err(ExtremeError::Record(0.0))
        );
        assert!(matches!(
            event_maximum(&p, 1.0, 10.0, 1.0),
            Err(ExtremeError::Exposure { .. })
        ));
    }
}
