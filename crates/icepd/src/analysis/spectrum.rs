//! Power spectral density of a load history by Welch's method, and its spectral moments.
//!
//! Not in the paper, which reads its load histories by eye (a period of "about 8.25 s"). What a
//! designer takes from a load record for ice-induced vibration and fatigue is its spectrum: where
//! the load's variance lies in frequency (against the hull's and the structure's natural
//! frequencies) and the mean period of its cycles. Welch's estimate averages the periodograms of
//! overlapping windowed segments, trading frequency resolution (1/segment length) for a
//! variance that falls with the number of segments.

use realfft::RealFftPlanner;

/// One-sided power spectral density of a sampled signal and what it gives.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct LoadSpectrum {
    /// Frequencies of the estimate (Hz): k / segment length, k = 0 … segment/2.
    pub freq_hz: Vec<f64>,
    /// One-sided PSD at each frequency ((signal unit)² / Hz): the variance per unit frequency, so
    /// that its sum times `resolution_hz` is the variance of the signal about each segment's mean.
    pub psd: Vec<f64>,
    /// Samples per segment, and the segment's length (s).
    pub segment_samples: usize,
    pub segment_s: f64,
    /// Number of segments averaged (half-overlapping, Hann-windowed).
    pub segments: usize,
    /// Frequency resolution (Hz): 1 / segment length.
    pub resolution_hz: f64,
    /// The moments over every frequency above zero.
    pub moments: SpectralMoments,
}

/// Spectral moments of a [`LoadSpectrum`] over a band 0 < f ≤ `max_hz`.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct SpectralMoments {
    /// Upper end of the band (Hz); the Nyquist frequency for the whole spectrum.
    pub max_hz: f64,
    /// The zeroth spectral moment m0 = ∫ PSD df: the variance in the band ((signal unit)²; over
    /// the whole spectrum, the signal's variance about its segments' means); √m0 is the
    /// standard deviation.
    pub m0: f64,
    /// The second spectral moment m2 = ∫ f² PSD df ((signal unit)² Hz²).
    pub m2: f64,
    /// Frequency of the largest PSD in the band (Hz).
    pub peak_frequency_hz: f64,
    /// Rice's mean period of the load's up-crossings of its mean, √(m0/m2) (s): the mean cycle
    /// period a fatigue count of the band-limited history sees.
    pub mean_crossing_period_s: f64,
}

impl LoadSpectrum {
    /// The moments over 0 < f ≤ `max_hz` (say, below the frequency at which the bow passes the
    /// lattice's columns, v/dx, a line of the discretisation and not of the ice).
    pub fn band(&self, max_hz: f64) -> SpectralMoments {
        let (mut m0, mut m2) = (0.0, 0.0);
        let mut peak = (0.0, f64::NAN);
        let df = self.resolution_hz;
        for (f, p) in self.freq_hz.iter().zip(&self.psd).skip(1) {
            if *f > max_hz {
                break;
            }
            m0 += p * df;
            m2 += f * f * p * df;
            if *p > peak.0 {
                peak = (*p, *f);
            }
        }
        SpectralMoments {
            max_hz: max_hz.min(*self.freq_hz.last().unwrap_or(&0.0)),
            m0,
            m2,
            peak_frequency_hz: peak.1,
            mean_crossing_period_s: if m2 > 0.0 { (m0 / m2).sqrt() } else { f64::NAN },
        }
    }
}

/// Why a spectrum cannot be estimated.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SpectrumError {
    #[error("segment of {segment} samples: at least 8, and at most the record's {samples}")]
    Segment { segment: usize, samples: usize },
    #[error("sample interval {0} s: must be positive and finite")]
    SampleInterval(f64),
    #[error("sample {index} is not finite ({value})")]
    NotFinite { index: usize, value: f64 },
}

/// Welch's PSD of `ys`, sampled every `sample_dt` seconds, over segments of `segment`
/// samples that overlap by half, each with its mean removed and a Hann window applied
/// (scaled so that the PSD integrates to the variance). A tail shorter than the overlap
/// step is left out.
pub fn welch_psd(
    ys: &[f64],
    sample_dt: f64,
    segment: usize,
) -> Result<LoadSpectrum, SpectrumError> {
    if !(sample_dt.is_finite() && sample_dt > 0.0) {
        return Err(SpectrumError::SampleInterval(sample_dt));
    }
    if segment < 8 || segment > ys.len() {
        return Err(SpectrumError::Segment {
            segment,
            samples: ys.len(),
        });
    }
    if let Some((index, &value)) = ys.iter().enumerate().find(|(_, y)| !y.is_finite()) {
        return Err(SpectrumError::NotFinite { index, value });
    }
    let n = segment;
    // The periodic Hann window: its overlapping halves sum to one.
    let window: Vec<f64> = (0..n)
        .map(|i| 0.5 * (1.0 - (2.0 * std::f64::consts::PI * i as f64 / n as f64).cos()))
        .collect();
    let w2: f64 = window.iter().map(|w| w * w).sum();
    let fs = 1.0 / sample_dt;
    let fft = RealFftPlanner::<f64>::new().plan_fft_forward(n);
    let mut input = fft.make_input_vec();
    let mut output = fft.make_output_vec();
    let mut scratch = fft.make_scratch_vec();
    let bins = n / 2 + 1;
    let mut sum = vec![0.0; bins];
    let step = (n / 2).max(1);
    let mut segments = 0;
    let mut start = 0;
    while start + n <= ys.len() {
        let seg = &ys[start..start + n];
        let mean = seg.iter().sum::<f64>() / n as f64;
        for ((x, y), w) in input.iter_mut().zip(seg).zip(&window) {
            *x = (y - mean) * w;
        }
        fft.process_with_scratch(&mut input, &mut output, &mut scratch)
            .expect("buffers made by the plan");
        for (s, c) in sum.iter_mut().zip(&output) {
            *s += c.norm_sqr();
        }
        segments += 1;
        start += step;
    }
    let resolution_hz = fs / n as f64;
    let psd: Vec<f64> = sum
        .iter()
        .enumerate()
        .map(|(k, s)| {
            // Every bin but zero and (for an even segment) Nyquist stands for ±f.
            let one_sided = if k == 0 || (n.is_multiple_of(2) && k == n / 2) {
                1.0
            } else {
                2.0
            };
            one_sided * s / (segments as f64 * fs * w2)
        })
        .collect();
    let freq_hz: Vec<f64> = (0..bins).map(|k| k as f64 * resolution_hz).collect();
    let mut spectrum = LoadSpectrum {
        freq_hz,
        psd,
        segment_samples: n,
        segment_s: n as f64 * sample_dt,
        segments,
        resolution_hz,
        moments: SpectralMoments {
            max_hz: f64::NAN,
            m0: f64::NAN,
            m2: f64::NAN,
            peak_frequency_hz: f64::NAN,
            mean_crossing_period_s: f64::NAN,
        },
    };
    spectrum.moments = spectrum.band(f64::INFINITY);
    Ok(spectrum)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// A sine of amplitude A holds variance A²/2, all at its frequency: the PSD peaks there,
    /// m0 is A²/2 and Rice's period is the sine's own.
    #[test]
    fn a_sine_has_its_variance_at_its_frequency() {
        let (dt, a, f0) = (0.01, 3.0, 2.5);
        let ys: Vec<f64> = (0..4096)
            .map(|i| 10.0 + a * (2.0 * PI * f0 * i as f64 * dt).sin())
            .collect();
        let s = welch_psd(&ys, dt, 512).unwrap();
        assert_eq!(s.segments, 15);
        assert!((s.resolution_hz - 100.0 / 512.0).abs() < 1e-12);
        assert!(
            (s.moments.peak_frequency_hz - f0).abs() <= s.resolution_hz,
            "{s:?}"
        );
        let var = 0.5 * a * a;
        assert!(
            (s.moments.m0 - var).abs() < 0.01 * var,
            "m0 {} against {var}",
            s.moments.m0
        );
        assert!(
            (s.moments.mean_crossing_period_s - 1.0 / f0).abs() < 0.01 / f0,
            "period {}",
            s.moments.mean_crossing_period_s
        );
    }

    /// Two sines: m0 adds their variances and m2 their f²-weighted ones (Parseval), so Rice's
    /// period is √((A₁² + A₂²)/(A₁² f₁² + A₂² f₂²)).
    #[test]
    fn two_sines_add_their_moments() {
        let dt = 0.02;
        let (a1, f1, a2, f2) = (2.0, 0.5, 1.0, 4.0);
        let ys: Vec<f64> = (0..8192)
            .map(|i| {
                let t = i as f64 * dt;
                a1 * (2.0 * PI * f1 * t).sin() + a2 * (2.0 * PI * f2 * t + 1.0).sin()
            })
            .collect();
        let s = welch_psd(&ys, dt, 1024).unwrap();
        let m0 = 0.5 * (a1 * a1 + a2 * a2);
        let m2 = 0.5 * (a1 * a1 * f1 * f1 + a2 * a2 * f2 * f2);
        assert!(
            (s.moments.m0 - m0).abs() < 0.01 * m0,
            "m0 {} against {m0}",
            s.moments.m0
        );
        assert!(
            (s.moments.m2 - m2).abs() < 0.02 * m2,
            "m2 {} against {m2}",
            s.moments.m2
        );
        assert!((s.moments.peak_frequency_hz - f1).abs() <= s.resolution_hz);
        let tz = (m0 / m2).sqrt();
        assert!((s.moments.mean_crossing_period_s - tz).abs() < 0.02 * tz);
        // Below 2 Hz only the slow sine is left, and its own period.
        let low = s.band(2.0);
        assert!((low.m0 - 0.5 * a1 * a1).abs() < 0.01 * a1 * a1, "{low:?}");
        assert!(
            (low.mean_crossing_period_s - 1.0 / f1).abs() < 0.02 / f1,
            "{low:?}"
        );
        assert_eq!(low.max_hz, 2.0);
        assert_eq!(s.moments.max_hz, 0.5 / dt);
    }

    /// White noise of variance σ² spreads it evenly up to Nyquist: a flat PSD of 2σ²·dt.
    #[test]
    fn white_noise_is_flat_at_its_variance_over_nyquist() {
        let dt = 0.001;
        // A fixed linear congruential sequence: uniform on [−½, ½), σ² = 1/12.
        let mut x: u64 = 12345;
        let ys: Vec<f64> = (0..65536)
            .map(|_| {
                x = x
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                (x >> 11) as f64 / (1u64 << 53) as f64 - 0.5
            })
            .collect();
        let s = welch_psd(&ys, dt, 256).unwrap();
        let level = 2.0 * dt / 12.0;
        let inner = &s.psd[8..120];
        let mean = inner.iter().sum::<f64>() / inner.len() as f64;
        assert!(
            (mean - level).abs() < 0.03 * level,
            "{mean} against {level}"
        );
        assert!(
            (s.moments.m0 - 1.0 / 12.0).abs() < 0.02 / 12.0,
            "m0 {}",
            s.moments.m0
        );
    }

    #[test]
    fn bad_inputs_are_refused() {
        let ys = vec![1.0; 100];
        assert!(matches!(
            welch_psd(&ys, 0.01, 4),
            Err(SpectrumError::Segment { .. })
        ));
        assert!(matches!(
            welch_psd(&ys, 0.01, 101),
            Err(SpectrumError::Segment { .. })
        ));
        assert!(matches!(
            welch_psd(&ys, 0.0, 16),
            Err(SpectrumError::SampleInterval(_))
        ));
        let mut bad = ys.clone();
        bad[7] = f64::NAN;
        assert!(matches!(
            welch_psd(&bad, 0.01, 16),
            Err(SpectrumError::NotFinite { index: 7, .. })
        ));
        // A constant has no variance and no period.
        let flat = welch_psd(&ys, 0.01, 16).unwrap();
        assert_eq!(flat.moments.m0, 0.0);
        assert!(flat.moments.mean_crossing_period_s.is_nan());
    }
}
