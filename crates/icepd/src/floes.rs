//! Broken ice: a field of floes cut into the sheet before the first step (`[ice.floes]`; not in
//! the paper, whose ice is level).
//!
//! The sheet's plan is divided into the Voronoi cells of seed points drawn uniformly over it, and
//! every bond whose two particles lie in different cells is broken, through the whole
//! thickness. The floes then meet only through the ice–ice contact (Eq. 10), whose range
//! dx (1 − s0c) is shorter than the lattice spacing, so the field starts at rest with no force
//! between its floes: broken ice at full concentration, the floes' edges touching, as in a
//! channel behind an icebreaker or a field of consolidated-free brash under pressure from its
//! boundaries. The cut bonds carry no energy (the sheet is at its floating equilibrium, every
//! stretch zero) and are not counted as fracture.
//!
//! The seeds come from SplitMix64 (Steele, Lea & Flood 2014), written out here so that a seed
//! gives the same field whatever the versions of the crates.

use crate::bonds::PdBody;
use crate::lattice::Lattice;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// `[ice.floes]`: the floe field.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FloeConfig {
    /// The floes' mean size (m): the square root of their mean plan area. The field has
    /// round(L·W / size²) floes.
    pub mean_size_m: f64,
    /// Seed of the floe centres: the same seed, the same field.
    #[serde(default = "default_seed")]
    pub seed: i64,
}

fn default_seed() -> i64 {
    1
}

/// The largest seed accepted (TOML integers are signed).
pub const MAX_SEED: i64 = i64::MAX;

impl FloeConfig {
    /// Number of floes on a sheet of plan `length` × `width` (m).
    pub fn count(&self, length: f64, width: f64) -> usize {
        ((length * width) / (self.mean_size_m * self.mean_size_m)).round() as usize
    }

    /// The allowed range of `mean_size_m` on a sheet of plan `length` × `width` with particle
    /// spacing `dx`: a floe at least two particles across, and at least two floes.
    pub fn size_range(length: f64, width: f64, dx: f64) -> (f64, f64) {
        (2.0 * dx, (0.5 * length * width).sqrt())
    }
}

/// SplitMix64: the next value of the state `s`.
fn splitmix64(s: &mut u64) -> u64 {
    *s = s.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *s;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A uniform number in [0, 1) from the top 53 bits.
fn unit(s: &mut u64) -> f64 {
    (splitmix64(s) >> 11) as f64 / (1u64 << 53) as f64
}

/// The floe centres: `count` points uniform over the plan of `lattice` (x from its low face,
/// y across its width), from `seed`.
pub fn seeds(lattice: &Lattice, count: usize, seed: i64) -> Vec<[f64; 2]> {
    let ext = lattice.extent();
    // The box [origin, origin + n·dx] is the particles' cells (`Lattice`).
    let lo = [lattice.origin[0], lattice.origin[1]];
    let mut s = seed as u64;
    (0..count)
        .map(|_| {
            let x = lo[0] + unit(&mut s) * ext[0];
            let y = lo[1] + unit(&mut s) * ext[1];
            [x, y]
        })
        .collect()
}

/// The floe of each column (ix + nx·iy) of `lattice`: the nearest of `seeds` in plan (ties to the
/// lower index). The seeds are bucketed on a grid of about one seed per cell and searched ring
/// by ring, so a field of many small floes costs what one of few does; the answer is that of
/// comparing every seed (a test checks the two agree).
pub fn column_floes(lattice: &Lattice, seeds: &[[f64; 2]]) -> Vec<u32> {
    let (nx, ny) = (lattice.nx, lattice.ny);
    let ext = lattice.extent();
    let lo = [lattice.origin[0], lattice.origin[1]];
    let cell = (ext[0] * ext[1] / seeds.len().max(1) as f64).sqrt();
    let dims = [
        ((ext[0] / cell).ceil() as usize).max(1),
        ((ext[1] / cell).ceil() as usize).max(1),
    ];
    let cell_of =
        |x: f64, k: usize| (((x - lo[k]) / cell).floor().max(0.0) as usize).min(dims[k] - 1);
    let mut buckets: Vec<Vec<u32>> = vec![Vec::new(); dims[0] * dims[1]];
    for (k, q) in seeds.iter().enumerate() {
        buckets[cell_of(q[0], 0) + dims[0] * cell_of(q[1], 1)].push(k as u32);
    }
    (0..nx * ny)
        .into_par_iter()
        .map(|c| {
            let p = lattice.position(lattice.index(c % nx, c / nx, 0));
            let (cx, cy) = (cell_of(p[0], 0) as i64, cell_of(p[1], 1) as i64);
            let mut best = (f64::INFINITY, u32::MAX);
            for r in 0..=dims[0].max(dims[1]) as i64 {
                for gy in (cy - r).max(0)..=(cy + r).min(dims[1] as i64 - 1) {
                    for gx in (cx - r).max(0)..=(cx + r).min(dims[0] as i64 - 1) {
                        // The ring r: the cells at Chebyshev distance r from the point's.
                        if (gx - cx).abs() != r && (gy - cy).abs() != r {
                            continue;
                        }
                        for &k in &buckets[gx as usize + dims[0] * gy as usize] {
                            let q = seeds[k as usize];
                            let d2 = (p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2);
                            if (d2, k) < best {
                                best = (d2, k);
                            }
                        }
                    }
                }
                // Every seed beyond ring r is at least r cells away.
                let reach = r as f64 * cell;
                if best.0 < reach * reach {
                    break;
                }
            }
            best.1
        })
        .collect()
}

/// What [`cut_floes`] did.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct FloeField {
    /// Floes with at least one particle.
    pub floes: usize,
    /// Bonds broken between them.
    pub bonds_cut: u64,
}

/// Cuts the floe field `config` into `body`: breaks every bond between two columns of different
/// floes. Returns how many floes have particles and how many bonds were cut.
pub fn cut_floes(body: &mut PdBody, config: &FloeConfig) -> FloeField {
    let l = body.lattice.clone();
    let ext = l.extent();
    let centres = seeds(&l, config.count(ext[0], ext[1]).max(1), config.seed);
    let floe = column_floes(&l, &centres);
    let layer = l.nx * l.ny;
    let mut cut = Vec::new();
    for oi in 0..body.offset_count() {
        body.for_each_bond_of(oi, |oi, i, j| {
            if floe[i % layer] != floe[j % layer] {
                cut.push((oi, i));
            }
        });
    }
    let before = body.bonds_broken();
    for &(oi, i) in &cut {
        body.break_bond(oi, i);
    }
    let mut used = vec![false; centres.len()];
    for &f in &floe {
        used[f as usize] = true;
    }
    FloeField {
        floes: used.iter().filter(|&&u| u).count(),
        bonds_cut: body.bonds_broken() - before,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// [`column_floes`] by comparing every seed with every column.
    fn column_floes_brute(lattice: &Lattice, seeds: &[[f64; 2]]) -> Vec<u32> {
        let (nx, ny) = (lattice.nx, lattice.ny);
        (0..nx * ny)
            .map(|c| {
                let p = lattice.position(lattice.index(c % nx, c / nx, 0));
                let mut best = (f64::INFINITY, 0u32);
                for (k, q) in seeds.iter().enumerate() {
                    let d2 = (p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2);
                    if d2 < best.0 {
                        best = (d2, k as u32);
                    }
                }
                best.1
            })
            .collect()
    }

    #[test]
    fn splitmix64_gives_the_published_sequence() {
        // The reference values of SplitMix64 from seed 0 (as in Vigna's splitmix64.c).
        let mut s = 0u64;
        assert_eq!(splitmix64(&mut s), 0xE220_A839_7B1D_CDAF);
        assert_eq!(splitmix64(&mut s), 0x6E78_9E6A_A1B9_65F4);
        assert_eq!(splitmix64(&mut s), 0x06C4_5D18_8009_454F);
    }

    fn sheet() -> PdBody {
        let dx = 0.25;
        let pmb = crate::material::Pmb {
            youngs_modulus: 1.8e9,
            density: 920.0,
            s0_tension: 0.000625,
            s0_compression: 0.003133,
            horizon: 3.015 * dx,
        };
        PdBody::new(
            Lattice::new([24, 20, 2], dx, [0.0, -2.5, -0.45]),
            pmb,
            crate::lattice::PartialVolume::Linear,
            crate::bonds::SurfaceCorrection::Off,
        )
    }

    /// Every bond between two floes is cut and every bond within one is kept, and the count
    /// returned is the number of bonds that changed.
    #[test]
    fn the_cut_follows_the_floes_exactly() {
        let mut body = sheet();
        let config = FloeConfig {
            mean_size_m: 1.5,
            seed: 3,
        };
        let field = cut_floes(&mut body, &config);
        let l = body.lattice.clone();
        let ext = l.extent();
        assert_eq!(config.count(ext[0], ext[1]), 13);
        let floe = column_floes(&l, &seeds(&l, 13, 3));
        let layer = l.nx * l.ny;
        let (mut across, mut within) = (0u64, 0u64);
        for i in 0..l.len() {
            body.for_each_half_bond_of(i, |_, j, intact| {
                let same = floe[i % layer] == floe[j % layer];
                assert_eq!(intact, same, "bond {i}–{j}");
                if same {
                    within += 1;
                } else {
                    across += 1;
                }
            });
        }
        assert!(within > 0 && across > 0);
        assert_eq!(field.bonds_cut, across);
        assert_eq!(body.bonds_broken(), across);
        assert!(field.floes >= 10 && field.floes <= 13, "{field:?}");
        // The same seed cuts the same field; another seed another one.
        let mut again = sheet();
        assert_eq!(cut_floes(&mut again, &config), field);
        let mut other = sheet();
        let o = cut_floes(&mut other, &FloeConfig { seed: 4, ..config });
        assert_ne!(o.bonds_cut, field.bonds_cut);
    }

    #[test]
    fn the_bucketed_search_finds_the_nearest_seed() {
        for (n, count, seed) in [
            ([37, 23, 1], 1, 5),
            ([37, 23, 1], 2, 5),
            ([60, 40, 1], 150, 9),
            ([50, 50, 1], 600, 2),
        ] {
            let l = Lattice::new(n, 0.2, [0.0, -2.3, 0.0]);
            let s = seeds(&l, count, seed);
            assert_eq!(
                column_floes(&l, &s),
                column_floes_brute(&l, &s),
                "{count} seeds"
            );
        }
        // Ties go to the lower index, as in the brute force: two seeds on one point.
        let l = Lattice::new([10, 10, 1], 1.0, [0.0, 0.0, 0.0]);
        let s = [[5.0, 5.0], [2.0, 2.0], [5.0, 5.0]];
        let f = column_floes(&l, &s);
        assert_eq!(f, column_floes_brute(&l, &s));
        assert!(!f.contains(&2));
    }

    #[test]
    fn seeds_are_uniform_over_the_plan() {
        let l = Lattice::new([100, 50, 1], 0.1, [0.0, -2.5, 0.0]);
        let s = seeds(&l, 20_000, 7);
        let (mx, my) = s
            .iter()
            .fold((0.0, 0.0), |(a, b), p| (a + p[0] / 2e4, b + p[1] / 2e4));
        // Plan [0, 10] × [−2.5, 2.5]: means 5 and 0, to a few standard errors.
        assert!((mx - 5.0).abs() < 0.06, "{mx}");
        assert!(my.abs() < 0.03, "{my}");
        assert!(s
            .iter()
            .all(|p| (0.0..10.0).contains(&p[0]) && (-2.5..2.5).contains(&p[1])));
    }
}
