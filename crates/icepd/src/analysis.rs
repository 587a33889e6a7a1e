//! Analysis of results: fragments (connected components of intact bonds), load statistics,
//! the dominant period of a load history, its load peaks and its spectrum, and runs side by side.

pub mod compare;
pub mod extremes;
pub mod panels;
pub mod spectrum;

use crate::bonds::PdBody;
use glam::DVec3;

/// Fragment id per particle: connected components of the graph of intact bonds, numbered
/// 0, 1, … by their smallest particle index (so ids are deterministic), largest fragment first
/// is *not* implied.
pub fn fragments(body: &PdBody) -> (Vec<u32>, Vec<usize>) {
    let n = body.len();
    let mut parent: Vec<u32> = (0..n as u32).collect();
    fn find(p: &mut [u32], mut x: u32) -> u32 {
        while p[x as usize] != x {
            p[x as usize] = p[p[x as usize] as usize];
            x = p[x as usize];
        }
        x
    }
    body.for_each_bond(|oi, i, j| {
        if body.is_alive(oi, i) {
            let a = find(&mut parent, i as u32);
            let b = find(&mut parent, j as u32);
            if a != b {
                let (lo, hi) = if a < b { (a, b) } else { (b, a) };
                parent[hi as usize] = lo;
            }
        }
    });
    let mut id = vec![u32::MAX; n];
    let mut root_id = vec![u32::MAX; n];
    let mut sizes = Vec::new();
    for i in 0..n {
        let r = find(&mut parent, i as u32) as usize;
        if root_id[r] == u32::MAX {
            root_id[r] = sizes.len() as u32;
            sizes.push(0);
        }
        id[i] = root_id[r];
        sizes[root_id[r] as usize] += 1;
    }
    (id, sizes)
}

/// Mean of `ys` over samples with `ts` in [t0, t1].
pub fn window_mean(ts: &[f64], ys: &[f64], t0: f64, t1: f64) -> f64 {
    let v = window_values(ts, ys, t0, t1);
    if v.is_empty() {
        f64::NAN
    } else {
        v.iter().sum::<f64>() / v.len() as f64
    }
}

/// The samples of `ys` whose times `ts` lie in [t0, t1].
fn window_values(ts: &[f64], ys: &[f64], t0: f64, t1: f64) -> Vec<f64> {
    ts.iter()
        .zip(ys)
        .filter(|(t, _)| **t >= t0 && **t <= t1)
        .map(|(_, y)| *y)
        .collect()
}

/// Sample standard deviation of the samples of `ys` in the window [t0, t1] (n − 1 in the
/// denominator); NaN with fewer than two.
pub fn window_std(ts: &[f64], ys: &[f64], t0: f64, t1: f64) -> f64 {
    let v = window_values(ts, ys, t0, t1);
    if v.len() < 2 {
        return f64::NAN;
    }
    let mean = v.iter().sum::<f64>() / v.len() as f64;
    (v.iter().map(|y| (y - mean).powi(2)).sum::<f64>() / (v.len() - 1) as f64).sqrt()
}

/// The magnitude |F| of the ice load (Eq. 11's vector: resistance, lateral and vertical
/// together) over a load history whose rows are the load averaged over their interval, as
/// `ice_load.csv` holds it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoadMagnitude {
    /// Mean of |F| over the window (N).
    pub mean_n: f64,
    /// Mean of |F| over the engaged window, if there is one (N).
    pub mean_engaged_n: Option<f64>,
    /// Largest |F| of a row (N).
    pub max_n: f64,
}

/// [`LoadMagnitude`] of the rows (`ts`, `fx`, `fy`, `fz`), its means over `window` and
/// `engaged`.
pub fn load_magnitude(
    ts: &[f64],
    f: [&[f64]; 3],
    window: [f64; 2],
    engaged: Option<[f64; 2]>,
) -> LoadMagnitude {
    let mag: Vec<f64> = (0..ts.len())
        .map(|i| (f[0][i].powi(2) + f[1][i].powi(2) + f[2][i].powi(2)).sqrt())
        .collect();
    LoadMagnitude {
        mean_n: window_mean(ts, &mag, window[0], window[1]),
        mean_engaged_n: engaged.map(|[a, b]| window_mean(ts, &mag, a, b)),
        max_n: mag.iter().copied().fold(0.0, f64::max),
    }
}

/// The moment of the ice load about the structure's origin (N·m): Σ r × f over the ice
/// particles in contact, with r where a particle's force f on the structure (the forces
/// Eq. 11 sums) acts, relative to the origin (`contact::ContactForce::point`), summed in f64
/// in the order given.
pub fn load_moment(contacts: &[(DVec3, DVec3)]) -> DVec3 {
    contacts
        .iter()
        .fold(DVec3::ZERO, |m, (r, f)| m + r.cross(*f))
}

/// The moment about `point` of a load whose force is `force` and whose moment about the
/// origin is `moment`: M_P = M_O − (P − O) × F, with `point` relative to the origin. What a
/// user needs to move `ice_load.csv`'s moments to a ship's centre of gravity or a pile's
/// mudline; it holds for the rows' means as for each step, as both are linear.
pub fn moment_about(moment: DVec3, force: DVec3, point: DVec3) -> DVec3 {
    moment - point.cross(force)
}

/// The sample interval of a load history's rows (s): the median spacing of `ts`, so that a
/// shorter last row (a run ending between two output steps) does not shift it. NaN with
/// fewer than two rows.
pub fn sample_interval(ts: &[f64]) -> f64 {
    let mut d: Vec<f64> = ts.windows(2).map(|w| w[1] - w[0]).collect();
    if d.is_empty() {
        return f64::NAN;
    }
    d.sort_by(f64::total_cmp);
    d[d.len() / 2]
}

/// Dominant period (s) of a uniformly sampled signal: the peak of its periodogram after the
/// least-squares line is removed, searched over periods from 4 samples up to half the record
/// length on a frequency grid 8 times finer than the record's own (k/T). NaN if the record is
/// too short or flat, and NaN ("not resolved") if the peak is the longest period searched: then
/// the periodogram still rises towards longer periods, and a record holding fewer than two
/// cycles cannot tell a period from a slow drift. Before, that case returned half the record
/// length, which read as a measured period (all the 20 s Case III runs gave 9.77 s).
///
/// Why the line and the fine grid: a ship's load history rises while the bow's breadth
/// engages, and that trend alone puts the periodogram's peak at the longest period searched;
/// on the plain grid k/T the long periods are also coarse (T/2, T/3, T/4: 9.8, 6.5, 4.9 s for
/// a 19.5 s record), so the estimate jumped between them from run to run.
pub fn dominant_period(ys: &[f64], sample_dt: f64) -> f64 {
    let n = ys.len();
    if n < 16 || sample_dt <= 0.0 || ys.iter().any(|y| !y.is_finite()) {
        return f64::NAN;
    }
    let nf = n as f64;
    let m_mean = 0.5 * (nf - 1.0);
    let y_mean = ys.iter().sum::<f64>() / nf;
    let (mut sxy, mut sxx) = (0.0, 0.0);
    for (m, y) in ys.iter().enumerate() {
        let dm = m as f64 - m_mean;
        sxy += dm * (y - y_mean);
        sxx += dm * dm;
    }
    let slope = sxy / sxx;
    let r: Vec<f64> = ys
        .iter()
        .enumerate()
        .map(|(m, y)| y - y_mean - slope * (m as f64 - m_mean))
        .collect();
    // A straight line (or a constant) has no period.
    let spread: f64 = ys.iter().map(|y| (y - y_mean).powi(2)).sum();
    let rest: f64 = r.iter().map(|v| v * v).sum();
    if rest <= 1e-20 * spread {
        return f64::NAN;
    }
    const FINE: usize = 8;
    let total = nf * sample_dt;
    let first = 2 * FINE;
    let mut best = (0.0, f64::NAN, first);
    // q cycles per record, q = 2, 2 + 1/8, …, n/4.
    for step in first..=(n / 4 * FINE) {
        let q = step as f64 / FINE as f64;
        let w = 2.0 * std::f64::consts::PI * q / nf;
        // e^{iwm} by rotation (no trigonometry per sample), renormalised now and then.
        let (c, s) = (w.cos(), w.sin());
        let (mut zr, mut zi) = (1.0f64, 0.0f64);
        let (mut re, mut im) = (0.0, 0.0);
        for (m, v) in r.iter().enumerate() {
            re += v * zr;
            im += v * zi;
            let t = zr * c - zi * s;
            zi = zr * s + zi * c;
            zr = t;
            if m % 1024 == 1023 {
                let norm = (zr * zr + zi * zi).sqrt();
                zr /= norm;
                zi /= norm;
            }
        }
        let p = re * re + im * im;
        if p > best.0 {
            best = (p, total / q, step);
        }
    }
    if best.2 == first {
        return f64::NAN;
    }
    best.1
}

/// One load peak of a history: its time (s) and value (N).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct LoadPeak {
    pub t_s: f64,
    pub value_n: f64,
}

/// The load peaks of a history, separated as full-scale ship ice-load records are (the
/// "Rayleigh separation" of Suominen, Kujala and co-workers): two successive maxima are two
/// peaks only if the load between them drops below `separation` times the smaller of them;
/// otherwise they are one peak, the larger. Maxima at or below `threshold` are not peaks.
/// Returned in time order. A record that ends while the load is still above `separation`
/// times its last peak counts that peak too (the end is taken as its fall).
///
/// Why not every local maximum: a history sampled every few milliseconds has a maximum at
/// every fragment's contact; what a hull feels as one impact is a rise and a fall of the load.
pub fn load_peaks(ts: &[f64], ys: &[f64], threshold: f64, separation: f64) -> Vec<LoadPeak> {
    let mut peaks: Vec<LoadPeak> = Vec::new();
    // The current peak and the lowest load since it.
    let mut current: Option<(LoadPeak, f64)> = None;
    let n = ts.len().min(ys.len());
    for i in 0..n {
        let y = ys[i];
        if let Some((_, low)) = &mut current {
            *low = low.min(y);
        }
        let is_max = (i == 0 || ys[i - 1] < y) && (i + 1 == n || ys[i + 1] <= y);
        if !is_max || y <= threshold {
            continue;
        }
        let candidate = LoadPeak {
            t_s: ts[i],
            value_n: y,
        };
        current = match current {
            None => Some((candidate, f64::INFINITY)),
            Some((p, low)) if low < separation * p.value_n.min(y) => {
                peaks.push(p);
                Some((candidate, f64::INFINITY))
            }
            // One event: keep the larger maximum; the dip after a replaced one is forgotten
            // (what lies before the new maximum no longer separates it from the next).
            Some((p, low)) => Some(if y > p.value_n {
                (candidate, f64::INFINITY)
            } else {
                (p, low)
            }),
        };
    }
    if let Some((p, _)) = current {
        peaks.push(p);
    }
    peaks
}

/// Mean time between successive peaks (s): from the first to the last over their number less
/// one; None with fewer than two.
pub fn mean_interval(peaks: &[LoadPeak]) -> Option<f64> {
    (peaks.len() >= 2)
        .then(|| (peaks[peaks.len() - 1].t_s - peaks[0].t_s) / (peaks.len() - 1) as f64)
}

/// What a run's summary says of its load peaks ([`load_peaks`] over the summary's window).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct PeakSummary {
    /// Peaks count only above this load (N): the window's mean.
    pub threshold_n: f64,
    /// The Rayleigh separation ratio.
    pub separation: f64,
    pub count: usize,
    /// Mean time between successive peaks (s); null with fewer than two.
    pub mean_interval_s: Option<f64>,
    /// The largest peaks, largest first (at most 5).
    pub largest: Vec<LoadPeak>,
}

/// Separation ratio of [`PeakSummary`]: the load must fall below half the smaller peak.
pub const RAYLEIGH_SEPARATION: f64 = 0.5;

/// [`PeakSummary`] of the samples of `ys` in the window [t0, t1], above their mean.
pub fn peak_summary(ts: &[f64], ys: &[f64], t0: f64, t1: f64) -> PeakSummary {
    let (wt, wy): (Vec<f64>, Vec<f64>) = ts
        .iter()
        .zip(ys)
        .filter(|(t, _)| **t >= t0 && **t <= t1)
        .map(|(t, y)| (*t, *y))
        .unzip();
    let threshold = if wy.is_empty() {
        0.0
    } else {
        wy.iter().sum::<f64>() / wy.len() as f64
    };
    let peaks = load_peaks(&wt, &wy, threshold, RAYLEIGH_SEPARATION);
    let mean_interval_s = mean_interval(&peaks);
    let mut largest = peaks.clone();
    largest.sort_by(|a, b| {
        b.value_n
            .total_cmp(&a.value_n)
            .then(a.t_s.total_cmp(&b.t_s))
    });
    largest.truncate(5);
    PeakSummary {
        threshold_n: threshold,
        separation: RAYLEIGH_SEPARATION,
        count: peaks.len(),
        mean_interval_s,
        largest,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A beam of 2 m lever pushed back by 10 kN at its tip and lifted by 3 kN: the moment
    /// about the origin by hand, and about the tip (where the force acts) nothing.
    #[test]
    fn the_moment_of_a_load_is_its_lever_arms_cross_its_forces() {
        let tip = DVec3::new(2.0, 0.0, -0.5);
        let f = DVec3::new(-1e4, 0.0, 3e3);
        let m = load_moment(&[(tip, f)]);
        // M = r × f = (r_y f_z − r_z f_y, r_z f_x − r_x f_z, r_x f_y − r_y f_x).
        assert_eq!(m, DVec3::new(0.0, -0.5 * -1e4 - 2.0 * 3e3, 0.0));
        assert_eq!(moment_about(m, f, tip), DVec3::ZERO);
        // Two equal and opposite forces 1 m apart across the track: a pure couple, the same
        // about every point.
        let couple = [
            (DVec3::new(0.0, 0.5, 0.0), DVec3::new(-100.0, 0.0, 0.0)),
            (DVec3::new(0.0, -0.5, 0.0), DVec3::new(100.0, 0.0, 0.0)),
        ];
        let mc = load_moment(&couple);
        assert_eq!(mc, DVec3::new(0.0, 0.0, 100.0));
        let total: DVec3 = couple.iter().map(|c| c.1).sum();
        assert_eq!(moment_about(mc, total, DVec3::new(7.0, -3.0, 2.0)), mc);
    }

    #[test]
    fn window_std_is_the_sample_standard_deviation_inside_the_window() {
        let ts = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0];
        let ys = [100.0, 2.0, 4.0, 4.0, 6.0, -100.0];
        // 2, 4, 4, 6: mean 4, squares 4 + 0 + 0 + 4 over 3.
        assert!((window_std(&ts, &ys, 1.0, 4.0) - (8.0f64 / 3.0).sqrt()).abs() < 1e-12);
        assert!(window_std(&ts, &ys, 1.0, 1.5).is_nan());
    }

    #[test]
    fn load_magnitude_of_known_vectors() {
        // Rows (3, 4, 0), (0, 0, 12) and (−2, 3, 6): magnitudes 5, 12 and 7.
        let ts = [0.0, 1.0, 2.0];
        let (fx, fy, fz) = ([3.0, 0.0, -2.0], [4.0, 0.0, 3.0], [0.0, 12.0, 6.0]);
        let m = load_magnitude(&ts, [&fx, &fy, &fz], [0.0, 2.0], Some([1.0, 2.0]));
        assert_eq!(m.mean_n, 8.0);
        assert_eq!(m.mean_engaged_n, Some(9.5));
        assert_eq!(m.max_n, 12.0);
        let m = load_magnitude(&ts, [&fx, &fy, &fz], [0.5, 2.0], None);
        assert_eq!((m.mean_n, m.mean_engaged_n), (9.5, None));
    }

    fn times(n: usize) -> Vec<f64> {
        (0..n).map(|i| i as f64).collect()
    }

    #[test]
    fn peaks_are_separated_by_a_fall_below_half_the_smaller() {
        // 10, dip to 4, 6: the dip is not below half of 6, so one peak (10).
        let ys = [0.0, 10.0, 4.0, 6.0, 0.0];
        let p = load_peaks(&times(5), &ys, 0.0, 0.5);
        assert_eq!(
            p,
            vec![LoadPeak {
                t_s: 1.0,
                value_n: 10.0
            }]
        );
        // 10, dip to 2, 6: two peaks.
        let ys = [0.0, 10.0, 2.0, 6.0, 0.0];
        let p = load_peaks(&times(5), &ys, 0.0, 0.5);
        assert_eq!(p.len(), 2);
        assert_eq!((p[0].value_n, p[1].value_n), (10.0, 6.0));
        // 6, shallow dip, 10 (the larger second replaces the first), deep dip, 8.
        let ys = [0.0, 6.0, 5.0, 10.0, 1.0, 8.0, 0.0];
        let p = load_peaks(&times(7), &ys, 0.0, 0.5);
        assert_eq!(p.iter().map(|q| q.t_s).collect::<Vec<_>>(), vec![3.0, 5.0]);
    }

    #[test]
    fn peaks_at_or_below_the_threshold_are_ignored() {
        let ys = [0.0, 3.0, 0.0, 9.0, 0.0, 2.0, 0.0];
        let p = load_peaks(&times(7), &ys, 3.0, 0.5);
        assert_eq!(
            p,
            vec![LoadPeak {
                t_s: 3.0,
                value_n: 9.0
            }]
        );
    }

    /// Impacts every 2.5 s (a raised cosine pulse of 0.5 s) on a low, noisy background: one
    /// peak per impact, 2.5 s apart, whatever the jitter on the background.
    #[test]
    fn peaks_of_periodic_impacts_on_a_noisy_background() {
        let dt = 0.005;
        let n = 4000; // 20 s
        let ts: Vec<f64> = (0..n).map(|i| i as f64 * dt).collect();
        let ys: Vec<f64> = ts
            .iter()
            .enumerate()
            .map(|(i, &t)| {
                let phase = (t - 1.0).rem_euclid(2.5);
                let pulse = if phase < 0.5 {
                    0.5 * (1.0 - (2.0 * std::f64::consts::PI * phase / 0.5).cos())
                } else {
                    0.0
                };
                // Deterministic jitter of ±5% of the impact height.
                let jitter = 0.05 * ((i * 7919 % 101) as f64 / 100.0 - 0.5);
                100e3 * (pulse + 0.1 + jitter)
            })
            .collect();
        let s = peak_summary(&ts, &ys, 0.0, 20.0);
        assert_eq!(s.count, 8, "{s:?}");
        let interval = s.mean_interval_s.unwrap();
        assert!((interval - 2.5).abs() < 0.05, "interval {interval}");
        assert!(s.largest[0].value_n > 100e3 && s.largest[0].value_n < 115e3);
        assert_eq!(s.largest.len(), 5);
    }

    #[test]
    fn sample_interval_ignores_a_short_last_row() {
        let ts = [0.0, 0.5, 1.0, 1.5, 2.0, 2.1];
        assert_eq!(sample_interval(&ts), 0.5);
        assert!(sample_interval(&[1.0]).is_nan());
    }

    #[test]
    fn period_of_a_sine() {
        let dt = 0.01;
        let ys: Vec<f64> = (0..4000)
            .map(|i| 3.0 + (2.0 * std::f64::consts::PI * i as f64 * dt / 8.0).sin())
            .collect();
        let p = dominant_period(&ys, dt);
        assert!((p - 8.0).abs() < 0.2, "period {p}");
    }

    /// A load that rises through the run with a 7.3 s oscillation on top (a period that is not
    /// the record length over an integer): the trend must not win, and the estimate must not
    /// snap to T/k.
    #[test]
    fn period_of_a_sine_on_a_rising_trend() {
        let dt = 0.005;
        let n = 3900; // 19.5 s, like the paper-5.1 record
        let ys: Vec<f64> = (0..n)
            .map(|i| {
                let t = i as f64 * dt;
                10e3 + 3e3 * t + 8e3 * (2.0 * std::f64::consts::PI * t / 7.3).sin()
            })
            .collect();
        let p = dominant_period(&ys, dt);
        assert!((p - 7.3).abs() < 0.25, "period {p}");
    }

    /// A 15 s oscillation in a 19.5 s record (1.3 cycles): the periodogram peaks at the
    /// longest period searched, T/2, which is not a period of the signal.
    #[test]
    fn no_period_longer_than_half_the_record() {
        let dt = 0.005;
        let ys: Vec<f64> = (0..3900)
            .map(|i| 5e3 * (2.0 * std::f64::consts::PI * i as f64 * dt / 15.0).sin())
            .collect();
        let p = dominant_period(&ys, dt);
        assert!(p.is_nan(), "period {p}");
        // The same oscillation over 60 s (4 cycles) is resolved.
        let ys: Vec<f64> = (0..12000)
            .map(|i| 5e3 * (2.0 * std::f64::consts::PI * i as f64 * dt / 15.0).sin())
            .collect();
        let p = dominant_period(&ys, dt);
        assert!((p - 15.0).abs() < 0.5, "period {p}");
    }

    #[test]
    fn no_period_of_a_flat_or_short_record() {
        assert!(dominant_period(&[1.0; 100], 0.01).is_nan());
        assert!(dominant_period(&[1.0, 2.0, 3.0], 0.01).is_nan());
    }
}
