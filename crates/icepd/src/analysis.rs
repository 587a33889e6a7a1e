//! Analysis of results: fragments (connected components of intact bonds), load statistics and
//! the dominant period of a load history.

use crate::bonds::PdBody;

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
    let v: Vec<f64> = ts
        .iter()
        .zip(ys)
        .filter(|(t, _)| **t >= t0 && **t <= t1)
        .map(|(_, y)| *y)
        .collect();
    if v.is_empty() {
        f64::NAN
    } else {
        v.iter().sum::<f64>() / v.len() as f64
    }
}

/// Dominant period (s) of a uniformly sampled signal: the peak of its periodogram (mean
/// removed), searched over periods from 4 samples up to half the record length. NaN if the
/// record is too short or flat.
pub fn dominant_period(ys: &[f64], sample_dt: f64) -> f64 {
    let n = ys.len();
    if n < 16 || sample_dt <= 0.0 {
        return f64::NAN;
    }
    let mean = ys.iter().sum::<f64>() / n as f64;
    let total = n as f64 * sample_dt;
    let mut best = (0.0, f64::NAN);
    // Frequencies k/T for k = 2..n/4 (periods from T/2 down to 4 samples).
    for k in 2..=(n / 4) {
        let w = 2.0 * std::f64::consts::PI * k as f64 / n as f64;
        let (mut re, mut im) = (0.0, 0.0);
        for (m, y) in ys.iter().enumerate() {
            let a = w * m as f64;
            re += (y - mean) * a.cos();
            im += (y - mean) * a.sin();
        }
        let p = re * re + im * im;
        if p > best.0 {
            best = (p, total / k as f64);
        }
    }
    best.1
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn period_of_a_sine() {
        let dt = 0.01;
        let ys: Vec<f64> = (0..4000)
            .map(|i| 3.0 + (2.0 * std::f64::consts::PI * i as f64 * dt / 8.0).sin())
            .collect();
        let p = dominant_period(&ys, dt);
        assert!((p - 8.0).abs() < 0.2, "period {p}");
    }
}
