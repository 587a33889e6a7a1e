//! Parity with another code: the cylinder indentation of
//! `docs/results/diagnostics/lammps-cylinder/cyl-lammps.toml` (R = 1 m at 0.5 m/s into a floating
//! 8 × 8 × 0.5 m sheet, 64 × 64 × 4 particles) against LAMMPS' `pair_style peri/pmb` on the same
//! set-up (`scripts/lammps-crosscheck.sh`, docs/validation.md "Cross-check against LAMMPS").
//! The reference figures were measured with LAMMPS 29 Sep 2021 (Debian `lammps`) and a wall of
//! particles at dx/4; they are the first load peak, when the sheet first fractures ahead of the
//! cylinder — the bonds' stiffness and strength, the contact and Eq. 11's volumes all set it.
//! Later peaks depend on where cracks run, which rounding alone moves (the full histories
//! differ window by window, as two runs of one code would). The tolerance, 20%, is what the
//! wall's sampling moves LAMMPS' own peak by (626–808 kN for walls at dx/2 to dx/4); bonds 30%
//! too soft fail it (E × 0.7 gives a peak of 528 kN; E × 1.3, 936 kN, passes).
use icepd::scenario::Scenario;
use icepd::sim::Simulation;

/// LAMMPS: the largest resistance (N, mean over 20 steps as ice_load.csv) before 0.30 s, and when (s).
const LAMMPS_PEAK_N: f64 = 807_600.0;
const LAMMPS_PEAK_T_S: f64 = 0.2085;
/// LAMMPS: the mean resistance (N) over the first 0.1 s of contact (from 0.1694 s).
const LAMMPS_FIRST_WINDOW_N: f64 = 297_700.0;
const FIRST_CONTACT_S: f64 = 0.1694;

#[test]
fn the_first_fracture_load_on_a_cylinder_agrees_with_lammps() {
    let text = include_str!("../../../docs/results/diagnostics/lammps-cylinder/cyl-lammps.toml");
    let mut s = Scenario::from_toml(text).unwrap();
    s.run.duration_s = 0.30;
    s.run.vtk = false;
    s.run.images = false;
    s.run.snapshot_interval_s = 0.0;
    let mut sim = Simulation::new(&s).unwrap();
    let every = s.run.load_every as u64;
    let (mut peak, mut peak_t) = (0.0f64, 0.0);
    let (mut sum, mut n) = (0.0, 0usize);
    let mut interval = 0.0;
    while sim.time < 0.30 {
        interval -= sim.step()[0];
        if !sim.step.is_multiple_of(every) {
            continue;
        }
        // As ice_load.csv (and the LAMMPS side) records it: the mean over the interval.
        let resistance = interval / every as f64;
        interval = 0.0;
        if resistance > peak {
            (peak, peak_t) = (resistance, sim.time);
        }
        if (FIRST_CONTACT_S..FIRST_CONTACT_S + 0.1).contains(&sim.time) {
            sum += resistance;
            n += 1;
        }
    }
    let window = sum / n as f64;
    println!(
        "peak {:.1} kN at {peak_t:.4} s (LAMMPS {:.1} kN at {LAMMPS_PEAK_T_S} s); first 0.1 s {:.1} kN (LAMMPS {:.1} kN)",
        peak / 1e3,
        LAMMPS_PEAK_N / 1e3,
        window / 1e3,
        LAMMPS_FIRST_WINDOW_N / 1e3
    );
    assert!(
        (peak / LAMMPS_PEAK_N - 1.0).abs() < 0.2,
        "peak {peak:.4e} N against LAMMPS' {LAMMPS_PEAK_N:.4e} N"
    );
    assert!(
        (peak_t - LAMMPS_PEAK_T_S).abs() < 0.005,
        "peak at {peak_t} s against LAMMPS' {LAMMPS_PEAK_T_S} s"
    );
    assert!(
        (window / LAMMPS_FIRST_WINDOW_N - 1.0).abs() < 0.2,
        "first 0.1 s: {window:.4e} N against LAMMPS' {LAMMPS_FIRST_WINDOW_N:.4e} N"
    );
}
