//! Local ice pressure on the structure: the largest mean pressure over hull panels of given
//! sizes, the quantity of ice-class design rules and of pressure–area curves (the global load
//! of Eq. 11 says nothing of how concentrated it is).
//!
//! A panel of side a is a cube of side a in the structure's frame, placed on a grid of pitch
//! a/2 from the hull's lowest corner (overlapping panels, so a load patch is never split
//! between panels by more than half).
//! Its load is the vector sum of the contact forces of the ice particles inside it, and its
//! pressure that load's magnitude over the nominal panel area a², as design rules and
//! pressure–area curves take it. The hull area inside the cube (what the structure's surface
//! particles in it stand for, each a patch of spacing²) is reported beside it: a² for a flat
//! hull square to the grid, up to √3·a² for one cutting the cube diagonally, less where the
//! cube only grazes the hull or holds the stem line. Dividing by that area instead would
//! favour the grazing panels.

use glam::DVec3;
use rayon::prelude::*;
use std::collections::HashMap;

/// The largest panel pressure of one size at one time.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PanelLoad {
    /// Panel side a (m).
    pub side_m: f64,
    /// The largest |Σ F| / a² over the panels (Pa); 0 without contact.
    pub pressure_pa: f64,
    /// That panel's |Σ F| (N) and the hull area inside it (m²).
    pub force_n: f64,
    pub area_m2: f64,
}

/// The panel grids of a structure, one per panel size (static, in the structure's frame).
#[derive(Clone, Debug)]
pub struct HullPanels {
    grids: Vec<SizeGrid>,
}

#[derive(Clone, Debug)]
struct SizeGrid {
    side: f64,
    /// Corner of cell (0, 0, 0): the hull's lowest corner less a quarter panel, so that a
    /// panel larger than the structure holds it whole (and the ice touching it).
    origin: DVec3,
    /// Hull area per grid cell (m²), cells of side a/2; a panel is 2 × 2 × 2 cells.
    area: HashMap<[i64; 3], f64>,
}

impl SizeGrid {
    fn cell_of(&self, p: DVec3) -> [i64; 3] {
        let q = (p - self.origin) / (0.5 * self.side);
        [q.x.floor() as i64, q.y.floor() as i64, q.z.floor() as i64]
    }
}

impl HullPanels {
    /// Panels of each side in `sides_m` over the surface `points` (structure frame), each point
    /// standing for `patch_area` m² of hull.
    pub fn new(points: &[DVec3], patch_area: f64, sides_m: &[f64]) -> HullPanels {
        let lo = points
            .iter()
            .copied()
            .reduce(DVec3::min)
            .unwrap_or(DVec3::ZERO);
        let grids = sides_m
            .iter()
            .map(|&side| {
                let mut g = SizeGrid {
                    side,
                    origin: lo - DVec3::splat(0.25 * side),
                    area: HashMap::new(),
                };
                for &p in points {
                    *g.area.entry(g.cell_of(p)).or_insert(0.0) += patch_area;
                }
                g
            })
            .collect();
        HullPanels { grids }
    }

    /// The panel sides (m).
    pub fn sides(&self) -> Vec<f64> {
        self.grids.iter().map(|g| g.side).collect()
    }

    /// The most loaded panel of each size for the contact forces `contacts`: (position in the
    /// structure's frame, force on the structure in N), in any order.
    /// The sizes are independent and run in parallel.
    pub fn loads(&self, contacts: &[(DVec3, DVec3)]) -> Vec<PanelLoad> {
        self.grids
            .par_iter()
            .map(|g| g.most_loaded(contacts))
            .collect()
    }
}

/// Offset of the `m`-th cell (0..8) of a panel from its lower corner cell.
fn panel_cell(m: i64) -> [i64; 3] {
    [m & 1, (m >> 1) & 1, m >> 2]
}

impl SizeGrid {
    /// The most loaded panel of this size. Sorting rather than hashing (a run reads the panels
    /// at every step): the contacts grouped by cell, then each loaded cell listed under the
    /// 8 panels holding it. The sums run in a fixed order — a cell's forces in the order of
    /// `contacts`, a panel's cells in the order of [`panel_cell`] — and ties go to the lowest
    /// corner, so the result does not depend on hashing or threads.
    fn most_loaded(&self, contacts: &[(DVec3, DVec3)]) -> PanelLoad {
        let mut best = PanelLoad {
            side_m: self.side,
            ..PanelLoad::default()
        };
        let mut by_cell: Vec<([i64; 3], DVec3)> = contacts
            .iter()
            .map(|&(p, f)| (self.cell_of(p), f))
            .collect();
        // Stable: each cell's forces stay in the order of `contacts`.
        by_cell.sort_by_key(|e| e.0);
        let mut cells: Vec<([i64; 3], DVec3)> = Vec::new();
        for (c, f) in by_cell {
            match cells.last_mut() {
                Some((last, sum)) if *last == c => *sum += f,
                _ => cells.push((c, DVec3::ZERO + f)),
            }
        }
        let nominal = self.side * self.side;
        let found = match PackedCells::new(&cells) {
            // The usual case: cells packed into one integer, in the same order.
            Some(packed) => {
                let keys: Vec<(u64, DVec3)> =
                    cells.iter().map(|&(c, f)| (packed.key(c), f)).collect();
                most_loaded_corner(&keys, nominal, |k, o| k - PackedCells::offset(o))
                    .map(|(w, f)| (packed.cell(w), f))
            }
            None => most_loaded_corner(&cells, nominal, |c, o| {
                [c[0] - o[0], c[1] - o[1], c[2] - o[2]]
            }),
        };
        if let Some((w, f)) = found {
            best.pressure_pa = f.length() / nominal;
            best.force_n = f.length();
            best.area_m2 = (0..8)
                .map(|m| {
                    let o = panel_cell(m);
                    let c = [w[0] + o[0], w[1] + o[1], w[2] + o[2]];
                    self.area.get(&c).copied().unwrap_or(0.0)
                })
                .fold(0.0, |a, x| a + x);
        }
        best
    }
}

/// Cells packed 21 bits per axis into a u64, relative to one below the lowest loaded cell (so
/// that every panel corner c − (0 or 1) is a field-wise subtraction without borrow); the
/// order of the keys is the order of the cells.
struct PackedCells {
    lo: [i64; 3],
}

impl PackedCells {
    const BITS: u32 = 21;

    /// None if the loaded cells span more than 2²¹ − 2 cells on an axis.
    fn new(cells: &[([i64; 3], DVec3)]) -> Option<PackedCells> {
        let mut lo = [i64::MAX; 3];
        let mut hi = [i64::MIN; 3];
        for (c, _) in cells {
            for k in 0..3 {
                lo[k] = lo[k].min(c[k]);
                hi[k] = hi[k].max(c[k]);
            }
        }
        let fits = (0..3).all(|k| (hi[k] as i128) - (lo[k] as i128) + 2 < 1i128 << Self::BITS);
        (!cells.is_empty() && fits).then(|| PackedCells {
            lo: [lo[0] - 1, lo[1] - 1, lo[2] - 1],
        })
    }

    fn key(&self, c: [i64; 3]) -> u64 {
        let f = |k: usize| (c[k] - self.lo[k]) as u64;
        (f(0) << (2 * Self::BITS)) | (f(1) << Self::BITS) | f(2)
    }

    fn offset(o: [i64; 3]) -> u64 {
        ((o[0] as u64) << (2 * Self::BITS)) | ((o[1] as u64) << Self::BITS) | o[2] as u64
    }

    fn cell(&self, key: u64) -> [i64; 3] {
        let mask = (1u64 << Self::BITS) - 1;
        let f = |shift: u32, k: usize| ((key >> shift) & mask) as i64 + self.lo[k];
        [f(2 * Self::BITS, 0), f(Self::BITS, 1), f(0, 2)]
    }
}

/// The lower corner and force of the most loaded panel over the loaded `cells` (sorted by
/// key, each with its force), `corner(c, o)` the corner of which cell c is the cell at offset
/// o; None if no panel carries a load. Each panel's cells are summed in the order of
/// [`panel_cell`]; a tie goes to the lowest corner.
fn most_loaded_corner<K: Ord + Copy>(
    cells: &[(K, DVec3)],
    nominal: f64,
    corner: impl Fn(K, [i64; 3]) -> K,
) -> Option<(K, DVec3)> {
    let mut entries: Vec<(K, u8, u32)> = Vec::with_capacity(8 * cells.len());
    for (k, &(c, _)) in cells.iter().enumerate() {
        for m in 0..8 {
            entries.push((corner(c, panel_cell(m as i64)), m, k as u32));
        }
    }
    // (corner, m) is unique, so an unstable sort gives one order.
    entries.sort_unstable_by_key(|e| (e.0, e.1));
    let mut best: Option<(K, DVec3)> = None;
    let mut best_p = 0.0;
    for panel in entries.chunk_by(|a, b| a.0 == b.0) {
        let mut f = DVec3::ZERO;
        for &(_, _, k) in panel {
            f += cells[k as usize].1;
        }
        let p = f.length() / nominal;
        if p > best_p {
            best_p = p;
            best = Some((panel[0].0, f));
        }
    }
    best
}

/// Keeps in `peak`, per panel size, the more loaded of its panel and that of `now` (the same
/// sizes in the same order): the most loaded panel over a span of steps. An empty `peak` (a
/// span just begun) takes `now` whole; a tie keeps the earlier panel.
pub fn keep_most_loaded(peak: &mut Vec<PanelLoad>, now: &[PanelLoad]) {
    if peak.len() != now.len() {
        peak.clear();
        peak.extend_from_slice(now);
        return;
    }
    for (p, n) in peak.iter_mut().zip(now) {
        if n.pressure_pa > p.pressure_pa {
            *p = *n;
        }
    }
}

/// The default panel sides (m), of those at least `min_side` (two lattice spacings).
pub fn default_sides(min_side: f64) -> Vec<f64> {
    [0.5, 1.0, 2.0, 4.0]
        .into_iter()
        .filter(|&a| a >= min_side)
        .collect()
}

/// A pressure–area power law p = C · Aᵏ, fitted by least squares to ln p against ln A over the
/// panel sizes' largest pressures, A = a² the nominal panel area.
///
/// It is the envelope kind of relation (each size's largest over the run, at whatever time),
/// not the spatial one of a single instant. An exponent near −1 says the panels carry the same
/// force: the load sits in a patch smaller than the smallest panel, and only a finer lattice
/// with smaller panels can resolve how it spreads. Near 0, the pressure is uniform over the
/// sizes.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct PressureAreaFit {
    /// C: the fitted pressure on 1 m² (Pa).
    pub pressure_at_1m2_pa: f64,
    /// k, dimensionless.
    pub exponent: f64,
    /// R² of the fit in logarithms (NaN with all pressures equal).
    pub r2: f64,
    /// Panel sizes in the fit.
    pub sizes: usize,
}

impl PressureAreaFit {
    /// Fits the (side a in m, pressure in Pa) pairs with a positive pressure; `None` with fewer
    /// than two such sizes.
    pub fn fit(maxima: &[(f64, f64)]) -> Option<PressureAreaFit> {
        let (ln_a, ln_p): (Vec<f64>, Vec<f64>) = maxima
            .iter()
            .filter(|(a, p)| *a > 0.0 && *p > 0.0 && a.is_finite() && p.is_finite())
            .map(|(a, p)| ((a * a).ln(), p.ln()))
            .unzip();
        let line = crate::sweep::linear_fit(&ln_a, &ln_p)?;
        Some(PressureAreaFit {
            pressure_at_1m2_pa: line.intercept.exp(),
            exponent: line.slope,
            r2: line.r2,
            sizes: line.n,
        })
    }

    /// The fitted pressure on an area of `area_m2` (Pa).
    pub fn pressure_pa(&self, area_m2: f64) -> f64 {
        self.pressure_at_1m2_pa * area_m2.powf(self.exponent)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A flat wall x = 0.01 m of points at spacing s (each s² of hull), `size` × `size` m,
    /// y from 0 and z from −size/2.
    fn wall(s: f64, size: f64) -> Vec<DVec3> {
        let n = (size / s).round() as i64;
        (0..n)
            .flat_map(|j| (0..n).map(move |k| (j, k)))
            .map(|(j, k)| {
                DVec3::new(
                    0.01,
                    (j as f64 + 0.5) * s,
                    (k as f64 + 0.5) * s - 0.5 * size,
                )
            })
            .collect()
    }

    /// A uniform pressure p on the whole wall: every panel size sees p, and the panel's force
    /// is p times its hull area, a² for a wall square to the grid.
    #[test]
    fn a_uniform_pressure_is_read_by_every_panel_size() {
        let s = 0.0625;
        let panels = HullPanels::new(&wall(s, 6.0), s * s, &[0.5, 1.0, 2.0]);
        let p = 2.0e6;
        // The ice particles pressing on it, at spacing 0.125 m just in front of the wall.
        let contacts: Vec<(DVec3, DVec3)> = (0..48)
            .flat_map(|j| (0..48).map(move |k| (j, k)))
            .map(|(j, k)| {
                let at = DVec3::new(
                    0.06,
                    (j as f64 + 0.5) * 0.125,
                    (k as f64 + 0.5) * 0.125 - 3.0,
                );
                (at, DVec3::new(-p * 0.125 * 0.125, 0.0, 0.0))
            })
            .collect();
        for l in panels.loads(&contacts) {
            assert!((l.pressure_pa - p).abs() < 1e-9 * p, "{l:?}");
            assert!((l.area_m2 - l.side_m * l.side_m).abs() < 1e-9, "{l:?}");
            assert!(
                (l.force_n - p * l.area_m2).abs() < 1e-6 * l.force_n,
                "{l:?}"
            );
        }
    }

    /// A wall at 45° to the grid: a panel holds √2·a² of it or less, and the pressure stays the
    /// load over a² — the nominal area, as pressure–area curves take it.
    #[test]
    fn a_tilted_wall_reports_its_hull_area_beside_the_nominal_pressure() {
        let s = 0.05;
        // The plane x = y, from (0, 0) to (6, 6) along it, z in [−3, 3].
        let n = (6.0 * 2f64.sqrt() / s) as i64;
        let m = (6.0 / s) as i64;
        let pts: Vec<DVec3> = (0..n)
            .flat_map(|j| (0..m).map(move |k| (j, k)))
            .map(|(j, k)| {
                let t = (j as f64 + 0.5) * s / 2f64.sqrt();
                DVec3::new(t, t, (k as f64 + 0.5) * s - 3.0)
            })
            .collect();
        let panels = HullPanels::new(&pts, s * s, &[1.0]);
        let f = DVec3::new(-1.0e5, 1.0e5, 0.0);
        let l = panels.loads(&[(DVec3::new(3.02, 3.01, 0.3), f)])[0];
        assert!((l.force_n - f.length()).abs() < 1e-6, "{l:?}");
        assert!((l.pressure_pa - f.length()).abs() < 1e-6, "{l:?}");
        assert!(l.area_m2 > 0.0 && l.area_m2 <= 2f64.sqrt() * 1.02, "{l:?}");
    }

    /// A point load: every panel size carries the whole force, and its pressure falls as 1/a².
    #[test]
    fn a_point_load_gives_pressure_falling_as_the_panel_area_grows() {
        let s = 0.125;
        let panels = HullPanels::new(&wall(s, 20.0), s * s, &[0.5, 1.0, 2.0, 4.0]);
        let f = DVec3::new(-1.0e5, 0.0, 0.0);
        let loads = panels.loads(&[(DVec3::new(0.05, 10.1, 0.2), f)]);
        for l in &loads {
            assert!((l.force_n - 1.0e5).abs() < 1e-6, "{l:?}");
            assert!(
                (l.pressure_pa - 1.0e5 / (l.side_m * l.side_m)).abs() < 1e-6 * l.pressure_pa,
                "{l:?}"
            );
        }
        // No contact, no pressure.
        assert!(panels.loads(&[]).iter().all(|l| l.pressure_pa == 0.0));
    }

    /// Two loads a panel side apart: the small panels see one each, a panel holding both sees
    /// their sum (the vector sum: opposed loads cancel).
    #[test]
    fn a_panel_sums_the_loads_inside_it() {
        let s = 0.125;
        let panels = HullPanels::new(&wall(s, 20.0), s * s, &[0.5, 4.0]);
        let f = DVec3::new(-1.0e5, 0.0, 0.0);
        let at = |y: f64| DVec3::new(0.05, y, 0.2);
        let l = panels.loads(&[(at(10.1), f), (at(11.1), f)]);
        assert!((l[0].force_n - 1.0e5).abs() < 1e-6, "{:?}", l[0]);
        assert!((l[1].force_n - 2.0e5).abs() < 1e-6, "{:?}", l[1]);
        let l = panels.loads(&[(at(10.1), f), (at(10.2), -f)]);
        assert!(l[1].force_n < 1e-6, "{:?}", l[1]);
    }

    #[test]
    fn default_sides_are_at_least_the_smallest_allowed() {
        assert_eq!(default_sides(0.25), vec![0.5, 1.0, 2.0, 4.0]);
        assert_eq!(default_sides(1.0), vec![1.0, 2.0, 4.0]);
    }

    /// A power law is recovered exactly; one size, or none with a load, gives no fit.
    #[test]
    fn a_pressure_area_power_law_is_recovered() {
        let law = |a: f64| 3.0e6 * (a * a).powf(-0.5);
        let pts: Vec<(f64, f64)> = [0.5, 1.0, 2.0, 4.0].iter().map(|&a| (a, law(a))).collect();
        let fit = PressureAreaFit::fit(&pts).unwrap();
        assert!((fit.exponent + 0.5).abs() < 1e-12, "{fit:?}");
        assert!(
            (fit.pressure_at_1m2_pa / 3.0e6 - 1.0).abs() < 1e-12,
            "{fit:?}"
        );
        assert!((fit.r2 - 1.0).abs() < 1e-12 && fit.sizes == 4);
        assert!((fit.pressure_pa(0.25) / law(0.5) - 1.0).abs() < 1e-12);
        // The same force on every panel: p ∝ 1/A.
        let f = 5.0e5;
        let same: Vec<(f64, f64)> = [1.0, 2.0, 4.0].iter().map(|&a| (a, f / (a * a))).collect();
        assert!((PressureAreaFit::fit(&same).unwrap().exponent + 1.0).abs() < 1e-12);
        // Sizes without contact are left out.
        assert_eq!(PressureAreaFit::fit(&[(0.5, 1e6), (1.0, 0.0)]), None);
        assert_eq!(PressureAreaFit::fit(&[]), None);
        assert_eq!(
            PressureAreaFit::fit(&[(0.5, 2e6), (1.0, 0.0), (2.0, 5e5)])
                .unwrap()
                .sizes,
            2
        );
    }

    /// Over a span of steps each size keeps its own most loaded panel, whole (pressure, force
    /// and area together), whichever step it came from.
    #[test]
    fn the_most_loaded_panel_of_a_span_is_kept_per_size() {
        let load = |side_m, pressure_pa, area_m2| PanelLoad {
            side_m,
            pressure_pa,
            force_n: pressure_pa * side_m * side_m,
            area_m2,
        };
        let mut peak = Vec::new();
        keep_most_loaded(&mut peak, &[load(0.5, 2e6, 0.2), load(1.0, 1e6, 0.9)]);
        assert_eq!(peak, [load(0.5, 2e6, 0.2), load(1.0, 1e6, 0.9)]);
        keep_most_loaded(&mut peak, &[load(0.5, 1e6, 0.25), load(1.0, 3e6, 1.0)]);
        assert_eq!(peak, [load(0.5, 2e6, 0.2), load(1.0, 3e6, 1.0)]);
        // A tie keeps the earlier panel; a step without contact changes nothing.
        keep_most_loaded(&mut peak, &[load(0.5, 2e6, 0.1), load(1.0, 0.0, 0.0)]);
        assert_eq!(peak, [load(0.5, 2e6, 0.2), load(1.0, 3e6, 1.0)]);
        peak.clear();
        keep_most_loaded(&mut peak, &[load(0.5, 0.0, 0.0)]);
        assert_eq!(peak, [load(0.5, 0.0, 0.0)]);
    }

    /// The panel search as first written (session 26): a hash map of cell forces, every
    /// candidate panel's 8 cells looked up, corners in ascending order.
    fn loads_by_hashing(g: &SizeGrid, contacts: &[(DVec3, DVec3)]) -> PanelLoad {
        let mut force: HashMap<[i64; 3], DVec3> = HashMap::new();
        for &(p, f) in contacts {
            *force.entry(g.cell_of(p)).or_insert(DVec3::ZERO) += f;
        }
        let mut best = PanelLoad {
            side_m: g.side,
            ..PanelLoad::default()
        };
        let mut corners: Vec<[i64; 3]> = force
            .keys()
            .flat_map(|c| {
                (0..8).map(move |m| [c[0] - (m & 1), c[1] - ((m >> 1) & 1), c[2] - (m >> 2)])
            })
            .collect();
        corners.sort_unstable();
        corners.dedup();
        for w in corners {
            let (mut f, mut area) = (DVec3::ZERO, 0.0);
            for m in 0..8 {
                let c = [w[0] + (m & 1), w[1] + ((m >> 1) & 1), w[2] + (m >> 2)];
                if let Some(v) = force.get(&c) {
                    f += *v;
                }
                area += g.area.get(&c).copied().unwrap_or(0.0);
            }
            let p = f.length() / (g.side * g.side);
            if p > best.pressure_pa {
                best = PanelLoad {
                    side_m: g.side,
                    pressure_pa: p,
                    force_n: f.length(),
                    area_m2: area,
                };
            }
        }
        best
    }

    /// The sorted search gives the hashed one's panels to the bit: random contact sets on a
    /// wall (ties included: equal forces on a regular pattern), and contacts too far apart to
    /// pack (the unpacked path).
    #[test]
    fn sorting_finds_the_same_panels_as_hashing() {
        let s = 0.05;
        let pts = wall(s, 4.0);
        let hull = HullPanels::new(&pts, s * s, &[0.2, 0.5, 1.0, 2.0]);
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let check = |contacts: &[(DVec3, DVec3)]| {
            let got = hull.loads(contacts);
            for (g, l) in hull.grids.iter().zip(&got) {
                let want = loads_by_hashing(g, contacts);
                assert_eq!(*l, want, "side {}", g.side);
            }
            got
        };
        for n in [0, 1, 5, 40, 300] {
            for _ in 0..20 {
                let contacts: Vec<(DVec3, DVec3)> = (0..n)
                    .map(|_| {
                        let p = DVec3::new(0.01 + 0.04 * next(), 4.0 * next(), 4.0 * next() - 2.0);
                        let f = DVec3::new(-1e4 * next(), 1e3 * (next() - 0.5), 1e3 * next());
                        (p, f)
                    })
                    .collect();
                check(&contacts);
            }
        }
        // Equal forces on a regular pattern: many panels tie, the lowest corner wins.
        let even: Vec<(DVec3, DVec3)> = (0..16)
            .flat_map(|i| (0..16).map(move |k| (i, k)))
            .map(|(i, k)| {
                let p = DVec3::new(0.01, 0.125 + 0.25 * i as f64, -1.875 + 0.25 * k as f64);
                (p, DVec3::new(-1e3, 0.0, 0.0))
            })
            .collect();
        assert!(check(&even)[0].pressure_pa > 0.0);
        // Contacts 2²¹ cells apart cannot be packed: the same panels by the unpacked path.
        let far = [
            (DVec3::new(0.01, 1.0, 0.0), DVec3::new(-2e3, 0.0, 0.0)),
            (DVec3::new(0.01, 1.05, 0.0), DVec3::new(-1e3, 0.0, 0.0)),
            (DVec3::new(0.01, 1.0e6, 0.0), DVec3::new(-5e2, 0.0, 0.0)),
        ];
        let got = check(&far);
        assert_eq!(got[1].force_n, 3e3, "{got:?}");
    }
}
