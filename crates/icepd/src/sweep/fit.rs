//! Least-squares lines for the fits of a sweep (the paper's Eqs. 17–19).

/// Least-squares line `y = slope · x + intercept` with the coefficient of determination
/// R² = 1 − SS_res / SS_tot (NaN when all y are equal, where R² is undefined).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct LinearFit {
    pub slope: f64,
    pub intercept: f64,
    pub r2: f64,
    pub n: usize,
}

/// Fits a line through the finite (x, y) pairs; `None` with fewer than two points or when all
/// x are equal.
pub fn linear_fit(x: &[f64], y: &[f64]) -> Option<LinearFit> {
    let pts: Vec<(f64, f64)> = x
        .iter()
        .zip(y)
        .filter(|(a, b)| a.is_finite() && b.is_finite())
        .map(|(a, b)| (*a, *b))
        .collect();
    let n = pts.len();
    if n < 2 {
        return None;
    }
    let mx = pts.iter().map(|p| p.0).sum::<f64>() / n as f64;
    let my = pts.iter().map(|p| p.1).sum::<f64>() / n as f64;
    // Centred sums: no cancellation for x ~ 1e9 (Young's modulus in Pa).
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let syy: f64 = pts.iter().map(|p| (p.1 - my).powi(2)).sum();
    if sxx <= 0.0 {
        return None;
    }
    let slope = sxy / sxx;
    let intercept = my - slope * mx;
    let ss_res: f64 = pts
        .iter()
        .map(|p| (p.1 - (slope * p.0 + intercept)).powi(2))
        .sum();
    let r2 = if syy > 0.0 {
        1.0 - ss_res / syy
    } else {
        f64::NAN
    };
    Some(LinearFit {
        slope,
        intercept,
        r2,
        n,
    })
}

/// How a result spreads over a sweep's cases: what a reader needs to judge a claim such as
/// "changes by less than ±10%" (about the mean, or from the first case) or to compare a trend
/// with the run-to-run scatter of an ensemble.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Spread {
    /// Finite values used.
    pub n: usize,
    pub mean: f64,
    /// Sample standard deviation (n − 1 in the denominator).
    pub sd: f64,
    pub min: f64,
    pub max: f64,
    /// The first and last finite values, in case order.
    pub first: f64,
    pub last: f64,
    /// The value farthest from the first, as (value − first) / first.
    pub largest_change_from_first: f64,
}

/// The spread of the finite `values` (in case order); `None` with fewer than two.
pub fn spread(values: &[f64]) -> Option<Spread> {
    let v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    let n = v.len();
    if n < 2 {
        return None;
    }
    let mean = v.iter().sum::<f64>() / n as f64;
    let sd = (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt();
    let (first, last) = (v[0], v[n - 1]);
    let farthest = v
        .iter()
        .copied()
        .max_by(|a, b| (a - first).abs().total_cmp(&(b - first).abs()))
        .unwrap_or(first);
    Some(Spread {
        n,
        mean,
        sd,
        min: v.iter().copied().fold(f64::INFINITY, f64::min),
        max: v.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        first,
        last,
        largest_change_from_first: (farthest - first) / first,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linear_fit_of_exact_and_noisy_lines() {
        // Exact line: slope, intercept and R² = 1 to rounding, with x at the scale of E (Pa).
        let x = [1.8e9, 2.0e9, 2.2e9, 2.4e9];
        let y: Vec<f64> = x.iter().map(|x| 0.000131554 * x + 101891.0).collect();
        let f = linear_fit(&x, &y).unwrap();
        assert!((f.slope / 0.000131554 - 1.0).abs() < 1e-9, "{f:?}");
        assert!((f.intercept / 101891.0 - 1.0).abs() < 1e-6, "{f:?}");
        assert!((f.r2 - 1.0).abs() < 1e-12);
        // y = (0, 1, 1, 3) at x = (0, 1, 2, 3): slope 0.9, intercept −0.1,
        // SS_res = 0.7, SS_tot = 4.75, R² = 1 − 0.7/4.75 = 0.852631…
        let f = linear_fit(&[0.0, 1.0, 2.0, 3.0], &[0.0, 1.0, 1.0, 3.0]).unwrap();
        assert!((f.slope - 0.9).abs() < 1e-12, "{f:?}");
        assert!((f.intercept + 0.1).abs() < 1e-12, "{f:?}");
        assert!((f.r2 - (1.0 - 0.7 / 4.75)).abs() < 1e-12, "{f:?}");
        assert_eq!(f.n, 4);
        // Constant y: slope 0, R² undefined.
        let f = linear_fit(&[1.0, 2.0, 3.0], &[5.0, 5.0, 5.0]).unwrap();
        assert_eq!(f.slope, 0.0);
        assert!(f.r2.is_nan());
        // Too few or degenerate x.
        assert!(linear_fit(&[1.0], &[2.0]).is_none());
        assert!(linear_fit(&[2.0, 2.0], &[1.0, 3.0]).is_none());
        // Non-finite points are left out.
        let f = linear_fit(&[0.0, 1.0, 2.0], &[1.0, f64::NAN, 5.0]).unwrap();
        assert_eq!((f.slope, f.intercept, f.n), (2.0, 1.0, 2));
    }

    #[test]
    fn spread_of_known_values() {
        // 47, 48, 52, 46, 47: mean 48, deviations (−1, 0, 4, −2, −1), Σd² = 22,
        // sd = √(22/4) = 2.34521…; farthest from the first (47) is 52: +5/47.
        let s = spread(&[47.0, 48.0, f64::NAN, 52.0, 46.0, 47.0]).unwrap();
        assert_eq!(s.n, 5);
        assert!((s.mean - 48.0).abs() < 1e-12);
        assert!((s.sd - 5.5f64.sqrt()).abs() < 1e-12, "{s:?}");
        assert_eq!((s.min, s.max, s.first, s.last), (46.0, 52.0, 47.0, 47.0));
        assert!((s.largest_change_from_first - 5.0 / 47.0).abs() < 1e-12);
        // A fall farther than any rise is the largest change, with its sign.
        let s = spread(&[10.0, 11.0, 7.0]).unwrap();
        assert!((s.largest_change_from_first + 0.3).abs() < 1e-12);
        assert!(spread(&[1.0, f64::NAN]).is_none());
    }
}
