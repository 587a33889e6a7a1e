//! A compliant structure: the rigid shape carried on a spring and a damper by a carriage that
//! moves at the prescribed speed (`[structure.mount]`). The ice load moves the structure
//! against the spring, so the load and the structure's motion feed each other — the set-up of
//! ice-induced vibrations of offshore structures (intermittent crushing, frequency lock-in,
//! continuous brittle crushing: Kärnä et al. 1999, Hendrikse & Nord 2019, ISO 19906 A.8.2.6),
//! with the structure reduced to one mass per direction (its modal mass and first natural
//! frequency). Not in the paper, whose structures are rigid and move as prescribed.
//!
//! Each chosen direction is an oscillator m ẍ + c ẋ + k x = F (F the ice load of Eq. 11 on
//! that axis, x the offset from the carriage), k = m (2π f_n)², c = 2 ζ √(k m), stepped with
//! the ice by velocity Verlet: a half kick and a drift before the ice's forces, a half kick
//! with the new load after; the damper reads the half-step velocity, so its work is exactly
//! the c v² dt the energy tally books.

use glam::DVec3;
use serde::{Deserialize, Serialize};
use std::f64::consts::TAU;

/// A direction the structure may move in on its mount.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum MountAxis {
    /// Along the carriage's motion (the ice drift, the longitudinal load).
    #[serde(rename = "x")]
    X,
    /// Across it (the lateral load).
    #[serde(rename = "y")]
    Y,
}

impl MountAxis {
    fn index(self) -> usize {
        match self {
            MountAxis::X => 0,
            MountAxis::Y => 1,
        }
    }
}

/// `[structure.mount]`: one mass on a spring and a damper per direction.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MountConfig {
    /// The structure's (modal) mass (kg).
    pub mass_kg: f64,
    /// Its natural frequency on the mount (Hz): k = m (2π f)².
    pub natural_frequency_hz: f64,
    /// Damping as a fraction of critical, ζ (0 = none).
    #[serde(default)]
    pub damping_ratio: f64,
    /// The directions it may move in (default: along the motion).
    #[serde(default = "default_axes")]
    pub directions: Vec<MountAxis>,
}

fn default_axes() -> Vec<MountAxis> {
    vec![MountAxis::X]
}

/// Why a mount cannot be built: the key (under `structure.mount.`), the value and the range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{key} = {value}: {allowed}")]
pub struct MountConfigError {
    pub key: &'static str,
    pub value: String,
    pub allowed: String,
}

impl MountConfig {
    pub fn validate(&self) -> Result<(), MountConfigError> {
        let err = |key, value: String, allowed: &str| MountConfigError {
            key,
            value,
            allowed: allowed.into(),
        };
        if !(self.mass_kg.is_finite() && self.mass_kg > 0.0 && self.mass_kg <= 1e12) {
            return Err(err(
                "mass_kg",
                self.mass_kg.to_string(),
                "must be in (0, 1e12] kg",
            ));
        }
        let f = self.natural_frequency_hz;
        if !(f.is_finite() && f > 0.0 && f <= 1000.0) {
            return Err(err(
                "natural_frequency_hz",
                f.to_string(),
                "must be in (0, 1000] Hz",
            ));
        }
        let z = self.damping_ratio;
        if !(z.is_finite() && (0.0..=10.0).contains(&z)) {
            return Err(err(
                "damping_ratio",
                z.to_string(),
                "must be in [0, 10] (a fraction of critical damping)",
            ));
        }
        let mut seen = [false; 2];
        for a in &self.directions {
            if std::mem::replace(&mut seen[a.index()], true) {
                return Err(err(
                    "directions",
                    format!("{:?}", self.directions),
                    "each direction at most once (\"x\", \"y\")",
                ));
            }
        }
        if self.directions.is_empty() {
            return Err(err(
                "directions",
                "[]".into(),
                "at least one of \"x\", \"y\"",
            ));
        }
        Ok(())
    }

    /// Spring stiffness k = m (2π f)² (N/m).
    pub fn stiffness_n_per_m(&self) -> f64 {
        self.mass_kg * (TAU * self.natural_frequency_hz).powi(2)
    }

    /// Damping coefficient c = 2 ζ √(k m) (N s/m).
    pub fn damping_n_s_per_m(&self) -> f64 {
        2.0 * self.damping_ratio * (self.stiffness_n_per_m() * self.mass_kg).sqrt()
    }

    /// The longest time step that resolves the oscillation: 1/100 of its period.
    pub fn max_time_step_s(&self) -> f64 {
        0.01 / self.natural_frequency_hz
    }
}

/// The mount's state: the structure's offset from its carriage and its velocity relative to
/// the carriage, in world axes (zero on the axes it may not move in).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mount {
    pub mass_kg: f64,
    pub stiffness_n_per_m: f64,
    pub damping_n_s_per_m: f64,
    /// 1 on the axes the structure may move in, 0 elsewhere.
    pub free: DVec3,
    /// Offset from the carriage (m).
    pub offset: DVec3,
    /// Velocity relative to the carriage (m/s): the half-step velocity between
    /// [`Mount::drift`] and [`Mount::kick`], the full-step one after.
    pub velocity: DVec3,
    /// Acceleration at the end of the last step (m/s²), for the next half kick.
    pub acceleration: DVec3,
    /// Length of the path the offset has run since t = 0 (m): with the carriage's travel, a
    /// bound on how far the structure can have moved (the contact's skips).
    pub path_m: f64,
    /// Energy the damper has taken so far (J).
    pub damping_j: f64,
    /// Work the ice load has done on the mount so far (J): F · (the offset's change).
    pub ice_work_j: f64,
    /// The velocity at the half step, kept for the damper and the work between the two kicks.
    half_velocity: DVec3,
    /// The ice load on the free axes at the last kick (N).
    last_load: DVec3,
}

impl Mount {
    pub fn new(c: &MountConfig) -> Mount {
        let mut free = DVec3::ZERO;
        for a in &c.directions {
            free[a.index()] = 1.0;
        }
        Mount {
            mass_kg: c.mass_kg,
            stiffness_n_per_m: c.stiffness_n_per_m(),
            damping_n_s_per_m: c.damping_n_s_per_m(),
            free,
            offset: DVec3::ZERO,
            velocity: DVec3::ZERO,
            acceleration: DVec3::ZERO,
            path_m: 0.0,
            damping_j: 0.0,
            ice_work_j: 0.0,
            half_velocity: DVec3::ZERO,
            last_load: DVec3::ZERO,
        }
    }

    /// First half of a step of `dt`: half a kick with the last acceleration, then the drift
    /// to the offset at which the ice's forces are computed.
    pub fn drift(&mut self, dt: f64) {
        self.half_velocity = self.velocity + 0.5 * dt * self.acceleration;
        self.velocity = self.half_velocity;
        let step = self.half_velocity * dt;
        self.offset += step;
        self.path_m += step.length();
    }

    /// Second half: the acceleration under the ice load `load` (N, on the structure, world
    /// axes) at the new offset, and half a kick with it.
    pub fn kick(&mut self, load: [f64; 3], dt: f64) {
        let f = DVec3::from_array(load) * self.free;
        let v = self.half_velocity;
        let spring_and_damper = -self.stiffness_n_per_m * self.offset - self.damping_n_s_per_m * v;
        self.acceleration = (f + spring_and_damper) * self.free / self.mass_kg;
        self.velocity = v + 0.5 * dt * self.acceleration;
        self.damping_j += self.damping_n_s_per_m * v.length_squared() * dt;
        // The load over the drift, by the trapezoid rule: velocity Verlet's own work.
        self.ice_work_j += 0.5 * (self.last_load + f).dot(v) * dt;
        self.last_load = f;
    }

    /// Kinetic energy of the mass relative to the carriage (J).
    pub fn kinetic_j(&self) -> f64 {
        0.5 * self.mass_kg * self.velocity.length_squared()
    }

    /// Energy in the spring (J).
    pub fn spring_j(&self) -> f64 {
        0.5 * self.stiffness_n_per_m * self.offset.length_squared()
    }

    /// The state a checkpoint carries, in a fixed order.
    pub fn state(&self) -> [f64; 18] {
        let mut s = [0.0; 18];
        for k in 0..3 {
            s[k] = self.offset[k];
            s[3 + k] = self.velocity[k];
            s[6 + k] = self.acceleration[k];
            s[9 + k] = self.half_velocity[k];
            s[15 + k] = self.last_load[k];
        }
        s[12] = self.path_m;
        s[13] = self.damping_j;
        s[14] = self.ice_work_j;
        s
    }

    /// Restores [`Mount::state`].
    pub fn set_state(&mut self, s: &[f64; 18]) {
        for k in 0..3 {
            self.offset[k] = s[k];
            self.velocity[k] = s[3 + k];
            self.acceleration[k] = s[6 + k];
            self.half_velocity[k] = s[9 + k];
            self.last_load[k] = s[15 + k];
        }
        self.path_m = s[12];
        self.damping_j = s[13];
        self.ice_work_j = s[14];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn config(f: f64, zeta: f64) -> MountConfig {
        MountConfig {
            mass_kg: 2.0e5,
            natural_frequency_hz: f,
            damping_ratio: zeta,
            directions: vec![MountAxis::X],
        }
    }

    /// Steps the mount under a constant load `f` (N along x) for `steps` steps of `dt`, and
    /// returns the offsets after each step.
    fn respond(c: &MountConfig, f: f64, dt: f64, steps: usize) -> (Mount, Vec<f64>) {
        let mut m = Mount::new(c);
        let mut xs = Vec::with_capacity(steps);
        for _ in 0..steps {
            m.drift(dt);
            m.kick([f, 3.0 * f, -2.0 * f], dt);
            xs.push(m.offset.x);
        }
        (m, xs)
    }

    /// A step load on a damped oscillator: x(t) = F/k (1 − e^{−ζωt}(cos ω_d t + ζ/√(1−ζ²)
    /// sin ω_d t)) (any vibrations text, e.g. Rao, Mechanical Vibrations, §4.3).
    #[test]
    fn a_step_load_gives_the_closed_form_damped_response() {
        let (f_n, zeta, load) = (1.5, 0.05, 1.0e6);
        let c = config(f_n, zeta);
        let dt = 1e-4;
        let steps = 40_000; // 4 s, six periods
        let (m, xs) = respond(&c, load, dt, steps);
        let k = c.stiffness_n_per_m();
        let w = TAU * f_n;
        let wd = w * (1.0 - zeta * zeta).sqrt();
        let mut worst = 0.0f64;
        // The load acts from the first kick, half a step before the first offset it moves;
        // the closed form is read at the step's end.
        for (n, x) in xs.iter().enumerate() {
            let t = (n + 1) as f64 * dt - 0.5 * dt;
            let exact = load / k
                * (1.0
                    - (-zeta * w * t).exp()
                        * ((wd * t).cos() + zeta / (1.0 - zeta * zeta).sqrt() * (wd * t).sin()));
            worst = worst.max((x - exact).abs());
        }
        println!(
            "step response: worst error {worst:e} m of a static {:e} m",
            load / k
        );
        assert!(worst < 2e-3 * load / k, "worst error {worst} m");
        // Only the free axis moves.
        assert_eq!(m.offset.y, 0.0);
        assert_eq!(m.offset.z, 0.0);
        // The peak overshoot: 1 + e^{−ζπ/√(1−ζ²)}.
        let peak = xs.iter().cloned().fold(f64::MIN, f64::max) / (load / k);
        let expected = 1.0 + (-zeta * std::f64::consts::PI / (1.0 - zeta * zeta).sqrt()).exp();
        assert!(
            (peak / expected - 1.0).abs() < 1e-3,
            "{peak} against {expected}"
        );
    }

    /// The ice's work on the mount is its kinetic and spring energy plus what the damper took.
    #[test]
    fn the_load_s_work_is_the_mount_s_energy_plus_its_damping() {
        for zeta in [0.0, 0.1, 1.0] {
            let c = config(2.0, zeta);
            let dt = 2e-4;
            let mut m = Mount::new(&c);
            // A load that rises and falls, as ice breaking against the structure.
            for n in 0..20_000 {
                let t = n as f64 * dt;
                m.drift(dt);
                m.kick(
                    [
                        5e5 * (1.0 + (7.0 * t).sin()) * (t < 2.5) as u8 as f64,
                        0.0,
                        0.0,
                    ],
                    dt,
                );
            }
            let stored = m.kinetic_j() + m.spring_j();
            let balance = m.ice_work_j - stored - m.damping_j;
            println!(
                "ζ = {zeta}: work {:.3} J, stored {stored:.3} J, damping {:.3} J, rest {balance:e} J",
                m.ice_work_j, m.damping_j
            );
            assert!(m.ice_work_j > 0.0);
            assert!(
                balance.abs() < 1e-5 * m.ice_work_j,
                "ζ = {zeta}: rest {balance} J of {} J",
                m.ice_work_j
            );
            if zeta == 0.0 {
                assert_eq!(m.damping_j, 0.0);
            }
        }
    }

    #[test]
    fn free_vibration_decays_by_the_logarithmic_decrement() {
        let (f_n, zeta) = (1.0, 0.02);
        let c = config(f_n, zeta);
        let dt = 1e-4;
        let mut m = Mount::new(&c);
        // Displaced by 0.1 m and let go.
        m.offset.x = 0.1;
        m.acceleration.x = -c.stiffness_n_per_m() * 0.1 / c.mass_kg;
        let mut maxima = Vec::new();
        let (mut prev2, mut prev) = (f64::NAN, 0.1);
        for _ in 0..100_000 {
            m.drift(dt);
            m.kick([0.0; 3], dt);
            if prev > prev2 && prev > m.offset.x {
                maxima.push(prev);
            }
            (prev2, prev) = (prev, m.offset.x);
        }
        assert!(maxima.len() >= 8, "{maxima:?}");
        let delta = (maxima[0] / maxima[5]).ln() / 5.0;
        let expected = TAU * zeta / (1.0 - zeta * zeta).sqrt();
        assert!(
            (delta / expected - 1.0).abs() < 1e-2,
            "{delta} against {expected}"
        );
    }

    #[test]
    fn bad_mounts_are_refused_with_the_key_and_the_range() {
        let ok = config(1.0, 0.02);
        assert!(ok.validate().is_ok());
        let mut c = ok.clone();
        c.mass_kg = 0.0;
        assert_eq!(c.validate().unwrap_err().key, "mass_kg");
        let mut c = ok.clone();
        c.natural_frequency_hz = f64::NAN;
        let e = c.validate().unwrap_err();
        assert!(e.to_string().contains("(0, 1000] Hz"), "{e}");
        let mut c = ok.clone();
        c.damping_ratio = -0.1;
        assert_eq!(c.validate().unwrap_err().key, "damping_ratio");
        let mut c = ok.clone();
        c.directions = vec![MountAxis::X, MountAxis::X];
        assert_eq!(c.validate().unwrap_err().key, "directions");
        c.directions.clear();
        assert_eq!(c.validate().unwrap_err().key, "directions");
    }
}
