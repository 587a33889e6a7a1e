//! Elastic closed forms: Young's modulus recovered from a bar, wave speed, energy conservation.
use icepd::bonds::SurfaceCorrection;
use icepd::lattice::PartialVolume;
use icepd::specimen::{self, Load, SpecimenConfig};

fn bar_modulus(section: f64, dx: f64, sc: SurfaceCorrection, pv: PartialVolume) -> f64 {
    let mut cfg = SpecimenConfig::paper(Load::Tension, dx);
    cfg.size = [0.175, section, section];
    cfg.surface_correction = sc;
    cfg.partial_volume = pv;
    cfg.single_stretch = true;
    let r = specimen::run(&cfg, |_| {});
    r.summary.extensometer_youngs_modulus_pa
}

#[test]
#[ignore]
fn explore_bar_modulus() {
    for section in [0.035, 0.07, 0.14] {
        for sc in [SurfaceCorrection::Off, SurfaceCorrection::Energy] {
            for pv in [PartialVolume::Off, PartialVolume::Linear] {
                let e = bar_modulus(section, 0.007, sc, pv);
                println!(
                    "section {section} sc {sc:?} pv {pv:?}: E = {:.4} GPa",
                    e / 1e9
                );
            }
        }
    }
}

#[test]
#[ignore]
fn explore_dump() {
    let mut cfg = SpecimenConfig::paper(Load::Tension, 0.007);
    cfg.size = [0.175, 0.14, 0.14];
    cfg.single_stretch = true;
    let r = specimen::run(&cfg, |_| {});
    r.write(std::path::Path::new("/tmp/dump")).unwrap();
}
