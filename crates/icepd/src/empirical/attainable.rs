//! The attainable speed in level ice: the speed at which the ship's net thrust equals its ice
//! resistance, the figure a designer sizes the propulsion for (not in the paper).
//!
//! Net thrust, the propellers' thrust less the open-water resistance, in the approximation of
//! Juva and Riska (2002, "On the power requirement in the Finnish-Swedish ice class rules",
//! Winter Navigation Research Board research report), used by the Finnish-Swedish Ice Class Rules'
//! power guidelines:
//!
//! `T_net(v) = T_B (1 − v / (3 v_ow) − 2 v² / (3 v_ow²))`
//!
//! with `T_B` the bollard pull and `v_ow` the open-water speed at the same power:
//! `T_net(0) = T_B`, `T_net(v_ow) = 0`. The ship makes steady headway at the lowest speed
//! where `T_net(v) = R_ice(v)`. If the resistance at rest is above the bollard pull the ship is
//! stuck (it has to ram). The resistance is a formula's ([`lindqvist`](super::lindqvist),
//! [`riska`](super::riska)) or a speed sweep's mean loads, interpolated linearly between its
//! speeds and never extrapolated ([`attainable_speed_tabulated`]).

use super::RangeError;
use serde::{Deserialize, Serialize};

/// The ship's propulsion, SI units.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Propulsion {
    /// Bollard pull T_B (N).
    pub bollard_pull_n: f64,
    /// Open-water speed v_ow at the same power (m/s).
    pub open_water_speed_ms: f64,
}

impl Propulsion {
    /// Both inputs finite and > 0.
    pub fn validate(&self) -> Result<(), RangeError> {
        let check =
            |key, value: f64| RangeError::check("attainable", key, value, value > 0.0, "> 0");
        check("bollard_pull_n", self.bollard_pull_n)?;
        check("open_water_speed_ms", self.open_water_speed_ms)
    }

    /// The net thrust at speed `v` (m/s), N: Juva and Riska's parabola, zero at the open-water
    /// speed and negative beyond it.
    pub fn net_thrust_n(&self, v: f64) -> f64 {
        let x = v / self.open_water_speed_ms;
        self.bollard_pull_n * (1.0 - x / 3.0 - 2.0 * x * x / 3.0)
    }
}

/// Where the net thrust meets the resistance.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Attainable {
    /// Steady headway at `speed_ms`, where the resistance is `resistance_n` (= the net thrust).
    Speed { speed_ms: f64, resistance_n: f64 },
    /// The resistance at the lowest speed considered is above the net thrust there: at rest
    /// (a formula) the ship cannot break the ice continuously; for a sweep the attainable
    /// speed is below its lowest speed `speed_ms`, where the resistance is `resistance_n`.
    Below { speed_ms: f64, resistance_n: f64 },
    /// The net thrust stays above the sweep's resistance up to its highest speed `speed_ms`
    /// (where the resistance is `resistance_n`): the attainable speed is above the sweep.
    Above { speed_ms: f64, resistance_n: f64 },
}

/// Sub-intervals of [0, v_ow] scanned for the first crossing before it is refined: enough for
/// any resistance that is smooth on the scale of a hundredth of the open-water speed.
const SCAN_INTERVALS: usize = 1000;

/// The lowest speed in [0, v_ow] where the net thrust falls to the `resistance` (a function of
/// the speed in m/s, N): scanned on a fine grid for the first sign change, then bisected to
/// machine precision. [`Attainable::Below`] at 0 if the resistance at rest is at or above the
/// bollard pull. A resistance that stays ≥ 0 always crosses by v_ow, where the net thrust is 0.
pub fn attainable_speed(p: &Propulsion, resistance: impl Fn(f64) -> f64) -> Attainable {
    let surplus = |v: f64| p.net_thrust_n(v) - resistance(v);
    if surplus(0.0) <= 0.0 {
        return Attainable::Below {
            speed_ms: 0.0,
            resistance_n: resistance(0.0),
        };
    }
    let u = p.open_water_speed_ms;
    let mut lo = 0.0;
    let mut hi = f64::NAN;
    for k in 1..=SCAN_INTERVALS {
        let v = u * k as f64 / SCAN_INTERVALS as f64;
        if surplus(v) <= 0.0 {
            hi = v;
            break;
        }
        lo = v;
    }
    if hi.is_nan() {
        // A negative resistance at v_ow (no formula gives one): the thrust never runs out.
        return Attainable::Above {
            speed_ms: u,
            resistance_n: resistance(u),
        };
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if surplus(mid) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let v = 0.5 * (lo + hi);
    Attainable::Speed {
        speed_ms: v,
        resistance_n: resistance(v),
    }
}

/// The attainable speed on a tabulated resistance, `points` = (speed m/s, resistance N) sorted
/// by speed (at least two, as a speed sweep gives): linear between the points, exactly (the
/// crossing of a line and the thrust parabola on the first segment where the surplus changes
/// sign), and not extrapolated beyond them ([`Attainable::Below`], [`Attainable::Above`]).
pub fn attainable_speed_tabulated(p: &Propulsion, points: &[(f64, f64)]) -> Attainable {
    assert!(
        points.len() >= 2,
        "attainable_speed_tabulated: fewer than two points"
    );
    let surplus = |(v, r): (f64, f64)| p.net_thrust_n(v) - r;
    let (v0, r0) = points[0];
    if surplus(points[0]) <= 0.0 {
        return Attainable::Below {
            speed_ms: v0,
            resistance_n: r0,
        };
    }
    for w in points.windows(2) {
        let ((va, ra), (vb, rb)) = (w[0], w[1]);
        if surplus(w[1]) > 0.0 {
            continue;
        }
        // The surplus on the segment is −(A v² + B v + C), A > 0: positive at va and not at vb,
        // so the crossing is the larger root, taken in the form that does not cancel.
        let s = (rb - ra) / (vb - va);
        let (t, u) = (p.bollard_pull_n, p.open_water_speed_ms);
        let a = 2.0 * t / (3.0 * u * u);
        let b = t / (3.0 * u) + s;
        let c = ra - s * va - t;
        let root = (b * b - 4.0 * a * c).max(0.0).sqrt();
        let larger = if b >= 0.0 {
            2.0 * c / (-b - root)
        } else {
            (-b + root) / (2.0 * a)
        };
        let v = if larger.is_finite() {
            larger.clamp(va, vb)
        } else {
            vb
        };
        return Attainable::Speed {
            speed_ms: v,
            resistance_n: ra + s * (v - va),
        };
    }
    let (vn, rn) = points[points.len() - 1];
    Attainable::Above {
        speed_ms: vn,
        resistance_n: rn,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ship() -> Propulsion {
        Propulsion {
            bollard_pull_n: 1.0e6,
            open_water_speed_ms: 8.0,
        }
    }

    #[test]
    fn net_thrust_is_the_bollard_pull_at_rest_and_zero_at_the_open_water_speed() {
        let p = ship();
        assert_eq!(p.net_thrust_n(0.0), 1.0e6);
        assert!(p.net_thrust_n(8.0).abs() < 1e-9);
        // Half the open-water speed: 1 − 1/6 − 1/6 = 2/3 of the bollard pull.
        approx::assert_relative_eq!(p.net_thrust_n(4.0), 2.0e6 / 3.0, max_relative = 1e-15);
    }

    /// R = a + b v against the thrust parabola: the quadratic's root in closed form.
    #[test]
    fn a_linear_resistance_meets_the_thrust_where_the_quadratic_says() {
        let p = ship();
        let (a, b) = (3.0e5, 4.0e4);
        let (t, u) = (p.bollard_pull_n, p.open_water_speed_ms);
        let (qa, qb, qc) = (2.0 * t / (3.0 * u * u), t / (3.0 * u) + b, a - t);
        let exact = (-qb + (qb * qb - 4.0 * qa * qc).sqrt()) / (2.0 * qa);
        // 5.17 m/s (by hand: T_net = 506.7 kN = R there): not a degenerate case.
        assert!((5.1..5.2).contains(&exact), "{exact}");
        let Attainable::Speed { speed_ms, .. } = attainable_speed(&p, |v| a + b * v) else {
            panic!("no crossing")
        };
        approx::assert_relative_eq!(speed_ms, exact, max_relative = 1e-12);
        let line = [(1.0, a + b), (6.0, a + 6.0 * b)];
        let Attainable::Speed {
            speed_ms,
            resistance_n,
        } = attainable_speed_tabulated(&p, &line)
        else {
            panic!("no crossing")
        };
        approx::assert_relative_eq!(speed_ms, exact, max_relative = 1e-12);
        approx::assert_relative_eq!(resistance_n, p.net_thrust_n(exact), max_relative = 1e-12);
    }

    #[test]
    fn stuck_below_and_above_the_sweep() {
        let p = ship();
        assert_eq!(
            attainable_speed(&p, |_| 1.2e6),
            Attainable::Below {
                speed_ms: 0.0,
                resistance_n: 1.2e6
            }
        );
        // A sweep from 2 to 3 m/s whose resistance is above the thrust at 2 m/s.
        let high = [(2.0, 9.5e5), (3.0, 9.9e5)];
        assert!(matches!(
            attainable_speed_tabulated(&p, &high),
            Attainable::Below { speed_ms, .. } if speed_ms == 2.0
        ));
        let low = [(1.0, 1.0e5), (2.0, 1.1e5)];
        assert!(matches!(
            attainable_speed_tabulated(&p, &low),
            Attainable::Above { speed_ms, .. } if speed_ms == 2.0
        ));
    }

    /// The first crossing on a tabulated resistance that dips: a sweep's scatter can make the
    /// surplus change sign more than once, and the ship stops accelerating at the first.
    #[test]
    fn the_lowest_crossing_is_taken() {
        let p = ship();
        let pts = [(1.0, 1.0e5), (4.0, 9.0e5), (5.0, 1.0e5), (7.9, 2.0e5)];
        let Attainable::Speed { speed_ms, .. } = attainable_speed_tabulated(&p, &pts) else {
            panic!("no crossing")
        };
        assert!((1.0..4.0).contains(&speed_ms), "{speed_ms}");
        let r = 1.0e5 + (speed_ms - 1.0) * 8.0e5 / 3.0;
        approx::assert_relative_eq!(p.net_thrust_n(speed_ms), r, max_relative = 1e-10);
    }
}
