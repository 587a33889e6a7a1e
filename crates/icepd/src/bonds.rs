//! Bond state, damage (Eq. 8) and the bond-force kernel (Eqs. 3, 4, 6).
//!
//! Layout (see `docs/performance.md`): particle fields are structure-of-arrays; a bond is a
//! (particle, positive stencil offset) pair evaluated once and applied to both ends; bond state
//! is one bit per bond, offset-major, each lattice row padded to whole 64-bit words so a word
//! covers 64 consecutive particles of a row.

use crate::lattice::{Lattice, PartialVolume, Stencil};
use crate::material::Pmb;
use rayon::prelude::*;

/// Floating-point type of particle fields and the bond kernel (f32; f64 with feature `f64`).
#[cfg(not(feature = "f64"))]
pub type Real = f32;
#[cfg(feature = "f64")]
pub type Real = f64;

/// Which correction of the surface effect (missing bonds near free surfaces) is used.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SurfaceCorrection {
    /// No correction: particles near a free surface are softer (they miss bonds).
    Off,
    /// Energy method of Madenci & Oterkus (2014, §4.2): per particle and direction k the factor
    /// g_k = W_∞ / W_i under a uniform extension along k, with W_∞ the continuum value; a bond
    /// uses the mean of its two ends' factors, interpolated over direction by n_k².
    Energy,
}

/// Per-offset constants of the kernel.
#[derive(Clone, Copy, Debug)]
struct OffsetConst {
    d: [i32; 3],
    xi: [Real; 3],
    len: Real,
    inv_len: Real,
    /// c · weight · V (force density per unit stretch on a particle from one neighbour, N/m³).
    coef: Real,
    /// n_k² of the bond direction, for the directional correction.
    n2: [Real; 3],
}

/// Statistics from one evaluation of the bond forces.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct BondStats {
    /// Bonds that broke in this evaluation.
    pub broken: u64,
}

#[derive(Clone, Copy)]
struct SyncPtr<T>(*mut T);
unsafe impl<T> Send for SyncPtr<T> {}
unsafe impl<T> Sync for SyncPtr<T> {}

/// A peridynamic body on a lattice box: material, bonds and particle fields.
///
/// Fields are indexed by particle; `force` holds the force density Σ_j f_ij V_j (N/m³) of the
/// last evaluation, so the force on a particle in newtons is `force · V`.
pub struct PdBody {
    pub lattice: Lattice,
    pub stencil: Stencil,
    pub pmb: Pmb,
    pub surface_correction: SurfaceCorrection,
    pub partial_volume: PartialVolume,
    /// Micro-modulus c (N/m⁶).
    pub micro_modulus: f64,
    offsets: Vec<OffsetConst>,
    /// Per-particle directional correction factors g_x, g_y, g_z.
    pub corr: [Vec<Real>; 3],
    /// Displacement (m).
    pub u: [Vec<Real>; 3],
    /// Velocity (m/s).
    pub v: [Vec<Real>; 3],
    /// Force density (N/m³).
    pub force: [Vec<Real>; 3],
    words_per_row: usize,
    /// alive[(o·rows + row)·words_per_row + w], bit b ↔ particle ix = 64w + b.
    alive: Vec<u64>,
    /// Rows of y per thread chunk (≥ stencil reach, so a chunk writes only itself and the next).
    chunk_rows: usize,
    broken_total: u64,
    /// (2R+1)³ table over lattice offsets: +(oi+1) for a positive offset, −(oi+1) for the
    /// negative of one, 0 outside the stencil. Used to tell bonded pairs in contact search.
    offset_table: Vec<i32>,
}

impl PdBody {
    pub fn new(
        lattice: Lattice,
        pmb: Pmb,
        partial_volume: PartialVolume,
        surface_correction: SurfaceCorrection,
    ) -> Self {
        let dx = lattice.dx;
        let stencil = Stencil::new(dx, pmb.horizon, partial_volume);
        let c = pmb.micro_modulus();
        let vol = lattice.volume();
        let offsets: Vec<OffsetConst> = stencil
            .half
            .iter()
            .map(|o| OffsetConst {
                d: o.d,
                xi: [o.xi[0] as Real, o.xi[1] as Real, o.xi[2] as Real],
                len: o.len as Real,
                inv_len: (1.0 / o.len) as Real,
                coef: (c * o.weight * vol) as Real,
                n2: [
                    (o.xi[0] * o.xi[0] / (o.len * o.len)) as Real,
                    (o.xi[1] * o.xi[1] / (o.len * o.len)) as Real,
                    (o.xi[2] * o.xi[2] / (o.len * o.len)) as Real,
                ],
            })
            .collect();
        let n = lattice.len();
        let words_per_row = lattice.nx.div_ceil(64);
        let rows = lattice.rows();
        let mut alive = vec![0u64; offsets.len() * rows * words_per_row];
        // Set the bits of bonds whose far end lies inside the box.
        for (oi, o) in offsets.iter().enumerate() {
            for iz in 0..lattice.nz {
                for iy in 0..lattice.ny {
                    let jy = iy as i64 + o.d[1] as i64;
                    let jz = iz as i64 + o.d[2] as i64;
                    if jy < 0 || jy >= lattice.ny as i64 || jz < 0 || jz >= lattice.nz as i64 {
                        continue;
                    }
                    let (lo, hi) = x_range(lattice.nx, o.d[0]);
                    let row = iy + lattice.ny * iz;
                    let base = (oi * rows + row) * words_per_row;
                    for ix in lo..hi {
                        alive[base + ix / 64] |= 1u64 << (ix % 64);
                    }
                }
            }
        }
        let chunk_rows = (stencil.reach as usize).max(4);
        let r = stencil.reach;
        let side = (2 * r + 1) as usize;
        let mut offset_table = vec![0i32; side * side * side];
        for (oi, o) in offsets.iter().enumerate() {
            for (sgn, val) in [(1, oi as i32 + 1), (-1, -(oi as i32 + 1))] {
                let k = ((sgn * o.d[0] + r) as usize)
                    + side * (((sgn * o.d[1] + r) as usize) + side * ((sgn * o.d[2] + r) as usize));
                offset_table[k] = val;
            }
        }
        let mut body = PdBody {
            lattice,
            stencil,
            pmb,
            surface_correction,
            partial_volume,
            micro_modulus: c,
            offsets,
            corr: [vec![1.0; n], vec![1.0; n], vec![1.0; n]],
            u: [vec![0.0; n], vec![0.0; n], vec![0.0; n]],
            v: [vec![0.0; n], vec![0.0; n], vec![0.0; n]],
            force: [vec![0.0; n], vec![0.0; n], vec![0.0; n]],
            words_per_row,
            alive,
            chunk_rows,
            broken_total: 0,
            offset_table,
        };
        if surface_correction == SurfaceCorrection::Energy {
            body.corr = body.energy_correction_factors();
        }
        body
    }

    pub fn len(&self) -> usize {
        self.lattice.len()
    }

    pub fn is_empty(&self) -> bool {
        self.lattice.is_empty()
    }

    /// Number of unique bonds initially present (bonds whose both ends are in the box).
    pub fn bond_count_initial(&self) -> u64 {
        let mut n = 0u64;
        self.for_each_bond(|_, _, _| n += 1);
        n
    }

    /// Unique bonds currently intact.
    pub fn bonds_intact(&self) -> u64 {
        self.alive.iter().map(|w| w.count_ones() as u64).sum()
    }

    /// Bonds broken since the start.
    pub fn bonds_broken(&self) -> u64 {
        self.broken_total
    }

    pub fn is_alive(&self, oi: usize, i: usize) -> bool {
        let [ix, iy, iz] = self.lattice.coords(i);
        let row = iy + self.lattice.ny * iz;
        let w = self.alive[(oi * self.lattice.rows() + row) * self.words_per_row + ix / 64];
        (w >> (ix % 64)) & 1 == 1
    }

    /// For particles i and j: `Some(intact)` if they were bonded in the reference configuration,
    /// `None` if j is outside i's family.
    #[inline]
    pub fn bond_between(&self, i: usize, j: usize) -> Option<bool> {
        let ci = self.lattice.coords(i);
        let cj = self.lattice.coords(j);
        let r = self.stencil.reach as i64;
        let side = (2 * r + 1) as usize;
        let d = [
            cj[0] as i64 - ci[0] as i64,
            cj[1] as i64 - ci[1] as i64,
            cj[2] as i64 - ci[2] as i64,
        ];
        if d.iter().any(|c| c.abs() > r) {
            return None;
        }
        let k = (d[0] + r) as usize + side * ((d[1] + r) as usize + side * (d[2] + r) as usize);
        match self.offset_table[k] {
            0 => None,
            v if v > 0 => Some(self.is_alive(v as usize - 1, i)),
            v => Some(self.is_alive((-v) as usize - 1, j)),
        }
    }

    /// Break bond (i, offset oi) irreversibly (used to pre-crack or in tests).
    pub fn break_bond(&mut self, oi: usize, i: usize) {
        let [ix, iy, iz] = self.lattice.coords(i);
        let row = iy + self.lattice.ny * iz;
        let k = (oi * self.lattice.rows() + row) * self.words_per_row + ix / 64;
        if (self.alive[k] >> (ix % 64)) & 1 == 1 {
            self.alive[k] &= !(1u64 << (ix % 64));
            self.broken_total += 1;
        }
    }

    /// Calls `f(oi, i, j)` for every unique bond present in the reference configuration.
    pub fn for_each_bond(&self, mut f: impl FnMut(usize, usize, usize)) {
        let l = &self.lattice;
        for (oi, o) in self.offsets.iter().enumerate() {
            for iz in 0..l.nz {
                let jz = iz as i64 + o.d[2] as i64;
                if jz < 0 || jz >= l.nz as i64 {
                    continue;
                }
                for iy in 0..l.ny {
                    let jy = iy + o.d[1] as usize;
                    if jy >= l.ny {
                        continue;
                    }
                    let (lo, hi) = x_range(l.nx, o.d[0]);
                    for ix in lo..hi {
                        let i = l.index(ix, iy, iz);
                        let j = l.index((ix as i64 + o.d[0] as i64) as usize, jy, jz as usize);
                        f(oi, i, j);
                    }
                }
            }
        }
    }

    /// Offset index → lattice offset.
    pub fn offset(&self, oi: usize) -> [i32; 3] {
        self.offsets[oi].d
    }

    pub fn offset_count(&self) -> usize {
        self.offsets.len()
    }

    /// Energy-method correction factors (Madenci & Oterkus 2014): under u = ε x_k e_k a bond
    /// stretches by ε n_k², so W_i ∝ Σ_j n_k⁴ |ξ| w V, while the continuum gives ∫ n_k⁴ |ξ| dV
    /// = π δ⁴ / 5. The factor is their ratio (geometry only; the material constants cancel).
    fn energy_correction_factors(&self) -> [Vec<Real>; 3] {
        let n = self.len();
        let vol = self.lattice.volume();
        let mut w = [vec![0.0f64; n], vec![0.0f64; n], vec![0.0f64; n]];
        let half = &self.stencil.half;
        self.for_each_bond(|oi, i, j| {
            let o = &half[oi];
            for k in 0..3 {
                let nk = o.xi[k] / o.len;
                let e = nk.powi(4) * o.len * o.weight * vol;
                w[k][i] += e;
                w[k][j] += e;
            }
        });
        let continuum = std::f64::consts::PI * self.pmb.horizon.powi(4) / 5.0;
        let mut out = [vec![1.0; n], vec![1.0; n], vec![1.0; n]];
        for k in 0..3 {
            for i in 0..n {
                out[k][i] = if w[k][i] > 0.0 {
                    (continuum / w[k][i]) as Real
                } else {
                    1.0
                };
            }
        }
        out
    }

    /// Effective micro-modulus factor of bond (oi, i, j): partial-volume weight × correction.
    fn bond_factor(&self, oi: usize, i: usize, j: usize) -> f64 {
        let o = &self.offsets[oi];
        let mut q = 0.0f64;
        for k in 0..3 {
            let a = 0.5 * (self.corr[k][i] as f64 + self.corr[k][j] as f64);
            q += o.n2[k] as f64 / (a * a);
        }
        let g = 1.0 / q.sqrt();
        g * self.stencil.half[oi].weight
    }

    /// Stable time step of Silling & Askari (2005): Δt_i = sqrt(2ρ / Σ_j V_j c_ij / |ξ_ij|),
    /// minimised over particles; `extra_stiffness` (N/m⁴, e.g. contact) is added to every sum.
    pub fn stable_time_step(&self, extra_stiffness: f64) -> f64 {
        let kmax = self.stable_stiffness_max() + extra_stiffness;
        (2.0 * self.pmb.density / kmax).sqrt()
    }

    /// max_i Σ_j c_ij V_j / |ξ_ij| (N/m⁴): the stiffness that limits the explicit time step.
    pub fn stable_stiffness_max(&self) -> f64 {
        let n = self.len();
        let vol = self.lattice.volume();
        let c = self.micro_modulus;
        let mut k = vec![0.0f64; n];
        let half = &self.stencil.half;
        self.for_each_bond(|oi, i, j| {
            let kij = c * self.bond_factor(oi, i, j) * vol / half[oi].len;
            k[i] += kij;
            k[j] += kij;
        });
        k.iter().cloned().fold(0.0, f64::max)
    }

    /// Damage φ of Eq. 8 per particle: 1 − (intact neighbour volume)/(neighbour volume).
    pub fn damage(&self) -> Vec<f32> {
        let n = self.len();
        let mut total = vec![0.0f64; n];
        let mut intact = vec![0.0f64; n];
        let half = &self.stencil.half;
        self.for_each_bond(|oi, i, j| {
            let w = half[oi].weight;
            total[i] += w;
            total[j] += w;
            if self.is_alive(oi, i) {
                intact[i] += w;
                intact[j] += w;
            }
        });
        (0..n)
            .map(|i| {
                if total[i] > 0.0 {
                    (1.0 - intact[i] / total[i]) as f32
                } else {
                    0.0
                }
            })
            .collect()
    }

    /// Stretch of bond (oi, i, j) (Eq. 3), in f64.
    pub fn stretch(&self, oi: usize, i: usize, j: usize) -> f64 {
        let o = &self.stencil.half[oi];
        let mut y2 = 0.0;
        for k in 0..3 {
            let e = o.xi[k] + self.u[k][j] as f64 - self.u[k][i] as f64;
            y2 += e * e;
        }
        (y2.sqrt() - o.len) / o.len
    }

    /// Elastic energy (J): Σ over intact bonds of ½ c_ij s² |ξ| V².
    pub fn elastic_energy(&self) -> f64 {
        let vol = self.lattice.volume();
        let c = self.micro_modulus;
        let half = &self.stencil.half;
        let mut e = 0.0;
        self.for_each_bond(|oi, i, j| {
            if self.is_alive(oi, i) {
                let s = self.stretch(oi, i, j);
                e += 0.5 * c * self.bond_factor(oi, i, j) * s * s * half[oi].len * vol * vol;
            }
        });
        e
    }

    /// Kinetic energy (J).
    pub fn kinetic_energy(&self) -> f64 {
        let m = self.pmb.density * self.lattice.volume();
        let mut e = 0.0;
        for i in 0..self.len() {
            let v2 = (0..3).map(|k| (self.v[k][i] as f64).powi(2)).sum::<f64>();
            e += 0.5 * m * v2;
        }
        e
    }

    /// Evaluates the bond forces into `self.force` (overwriting it) and breaks bonds whose
    /// stretch leaves [−s0c, s0t] (Eq. 6: a bond carries no force from the step it breaks).
    pub fn compute_bond_forces(&mut self) -> BondStats {
        let n = self.len();
        for f in self.force.iter_mut() {
            f.par_chunks_mut(16 * 1024).for_each(|c| c.fill(0.0));
        }
        let _ = n;
        let ny = self.lattice.ny;
        let nchunks = ny.div_ceil(self.chunk_rows);
        let fptr = [
            SyncPtr(self.force[0].as_mut_ptr()),
            SyncPtr(self.force[1].as_mut_ptr()),
            SyncPtr(self.force[2].as_mut_ptr()),
        ];
        let aptr = SyncPtr(self.alive.as_mut_ptr());
        let mut broken = 0u64;
        for colour in 0..2 {
            let ctx = KernelCtx {
                body: self,
                fptr,
                aptr,
            };
            broken += (0..nchunks)
                .into_par_iter()
                .filter(|k| k % 2 == colour)
                .map(|k| {
                    let y0 = k * ctx.body.chunk_rows;
                    let y1 = (y0 + ctx.body.chunk_rows).min(ny);
                    // SAFETY: chunks of one colour are at least `reach` rows apart, and a chunk
                    // writes forces only to its own rows and the next `reach` rows, and bond
                    // bits only of its own rows; so tasks of one colour touch disjoint memory.
                    unsafe { ctx.rows(y0, y1) }
                })
                .sum::<u64>();
        }
        self.broken_total += broken;
        BondStats { broken }
    }
}

/// Range of ix for which ix + d is inside [0, nx).
#[inline]
fn x_range(nx: usize, d: i32) -> (usize, usize) {
    if d >= 0 {
        (0, nx.saturating_sub(d as usize))
    } else {
        ((-d) as usize, nx)
    }
}

struct KernelCtx<'a> {
    body: &'a PdBody,
    fptr: [SyncPtr<Real>; 3],
    aptr: SyncPtr<u64>,
}
unsafe impl Sync for KernelCtx<'_> {}

const LANES: usize = 64;

impl KernelCtx<'_> {
    /// Bond forces of all bonds whose first end lies in rows y0..y1.
    unsafe fn rows(&self, y0: usize, y1: usize) -> u64 {
        let b = self.body;
        let l = &b.lattice;
        let (nx, ny, nz) = (l.nx, l.ny, l.nz);
        let rows = l.rows();
        let wpr = b.words_per_row;
        let s0t = b.pmb.s0_tension as Real;
        let s0c = -(b.pmb.s0_compression as Real);
        let mut broken = 0u64;
        let mut tmp = [[0.0 as Real; LANES]; 3];
        for iz in 0..nz {
            for iy in y0..y1 {
                let ri = iy + ny * iz;
                for (oi, o) in b.offsets.iter().enumerate() {
                    let jy = iy + o.d[1] as usize;
                    let jz = iz as i64 + o.d[2] as i64;
                    if jy >= ny || jz < 0 || jz >= nz as i64 {
                        continue;
                    }
                    let rj = jy + ny * jz as usize;
                    let (lo, hi) = x_range(nx, o.d[0]);
                    if lo >= hi {
                        continue;
                    }
                    let ibase = ri * nx;
                    let jbase = (rj * nx) as isize + o.d[0] as isize;
                    let wbase = (oi * rows + ri) * wpr;
                    let mut w = lo / LANES;
                    while w * LANES < hi {
                        let a = (w * LANES).max(lo);
                        let e = ((w + 1) * LANES).min(hi);
                        let len = e - a;
                        let word_ptr = self.aptr.0.add(wbase + w);
                        let word = *word_ptr;
                        let sh = a - w * LANES;
                        let mask = if len == 64 {
                            u64::MAX
                        } else {
                            ((1u64 << len) - 1) << sh
                        };
                        let live = word & mask;
                        if live != 0 {
                            let i0 = ibase + a;
                            let j0 = (jbase + a as isize) as usize;
                            let ui = [
                                &b.u[0][i0..i0 + len],
                                &b.u[1][i0..i0 + len],
                                &b.u[2][i0..i0 + len],
                            ];
                            let uj = [
                                &b.u[0][j0..j0 + len],
                                &b.u[1][j0..j0 + len],
                                &b.u[2][j0..j0 + len],
                            ];
                            let gi = [
                                &b.corr[0][i0..i0 + len],
                                &b.corr[1][i0..i0 + len],
                                &b.corr[2][i0..i0 + len],
                            ];
                            let gj = [
                                &b.corr[0][j0..j0 + len],
                                &b.corr[1][j0..j0 + len],
                                &b.corr[2][j0..j0 + len],
                            ];
                            let full = live == mask;
                            let mut need_slow = !full;
                            if full {
                                need_slow =
                                    bond_block_fast(o, ui, uj, gi, gj, &mut tmp, len, s0t, s0c);
                            }
                            if need_slow {
                                let (new_word, nb) = bond_block_masked(
                                    o,
                                    ui,
                                    uj,
                                    gi,
                                    gj,
                                    &mut tmp,
                                    len,
                                    live >> sh,
                                    s0t,
                                    s0c,
                                );
                                broken += nb as u64;
                                if nb > 0 {
                                    *word_ptr = (word & !mask) | (new_word << sh);
                                }
                            }
                            for k in 0..3 {
                                let fi =
                                    std::slice::from_raw_parts_mut(self.fptr[k].0.add(i0), len);
                                for (f, t) in fi.iter_mut().zip(&tmp[k][..len]) {
                                    *f += *t;
                                }
                                let fj =
                                    std::slice::from_raw_parts_mut(self.fptr[k].0.add(j0), len);
                                for (f, t) in fj.iter_mut().zip(&tmp[k][..len]) {
                                    *f -= *t;
                                }
                            }
                        }
                        w += 1;
                    }
                }
            }
        }
        broken
    }
}

/// Bond forces of `len` consecutive intact bonds of one offset into `out`; returns the extreme
/// stretches. The stretch is computed as (2ξ·η + η·η) / (|ξ| (y + |ξ|)), which equals
/// (y − |ξ|)/|ξ| without the cancellation that f32 would suffer.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn bond_block_fast(
    o: &OffsetConst,
    ui: [&[Real]; 3],
    uj: [&[Real]; 3],
    gi: [&[Real]; 3],
    gj: [&[Real]; 3],
    out: &mut [[Real; LANES]; 3],
    len: usize,
    s0t: Real,
    s0c: Real,
) -> bool {
    let (uxi, uyi, uzi) = (&ui[0][..len], &ui[1][..len], &ui[2][..len]);
    let (uxj, uyj, uzj) = (&uj[0][..len], &uj[1][..len], &uj[2][..len]);
    let (gxi, gyi, gzi) = (&gi[0][..len], &gi[1][..len], &gi[2][..len]);
    let (gxj, gyj, gzj) = (&gj[0][..len], &gj[1][..len], &gj[2][..len]);
    let [ox, oy, oz] = out;
    let (ox, oy, oz) = (&mut ox[..len], &mut oy[..len], &mut oz[..len]);
    // An integer OR-reduction (not float min/max, which LLVM will not vectorise).
    let mut exceed = 0u32;
    let half = 0.5 as Real;
    for l in 0..len {
        let hx = uxj[l] - uxi[l];
        let hy = uyj[l] - uyi[l];
        let hz = uzj[l] - uzi[l];
        let ex = o.xi[0] + hx;
        let ey = o.xi[1] + hy;
        let ez = o.xi[2] + hz;
        let y = (ex * ex + ey * ey + ez * ez).sqrt();
        let num = hx * (o.xi[0] + ex) + hy * (o.xi[1] + ey) + hz * (o.xi[2] + ez);
        let q = 1.0 / ((y + o.len) * y);
        let s_over_y = num * o.inv_len * q;
        let s = s_over_y * y;
        exceed |= ((s > s0t) | (s < s0c)) as u32;
        let (ax, ay, az) = (gxi[l] + gxj[l], gyi[l] + gyj[l], gzi[l] + gzj[l]);
        let g = half / (o.n2[0] / (ax * ax) + o.n2[1] / (ay * ay) + o.n2[2] / (az * az)).sqrt();
        let fs = o.coef * g * s_over_y;
        ox[l] = fs * ex;
        oy[l] = fs * ey;
        oz[l] = fs * ez;
    }
    exceed != 0
}

/// As `bond_block_fast`, for a block with broken or breaking bonds: `live` has bit l set for an
/// intact bond in lane l. Returns the new bits and the number of bonds broken now.
#[allow(clippy::too_many_arguments)]
#[inline(never)]
fn bond_block_masked(
    o: &OffsetConst,
    ui: [&[Real]; 3],
    uj: [&[Real]; 3],
    gi: [&[Real]; 3],
    gj: [&[Real]; 3],
    out: &mut [[Real; LANES]; 3],
    len: usize,
    live: u64,
    s0t: Real,
    s0c: Real,
) -> (u64, u32) {
    let mut new_word = 0u64;
    let mut nb = 0u32;
    let half = 0.5 as Real;
    for l in 0..len {
        if (live >> l) & 1 == 0 {
            out[0][l] = 0.0;
            out[1][l] = 0.0;
            out[2][l] = 0.0;
            continue;
        }
        let hx = uj[0][l] - ui[0][l];
        let hy = uj[1][l] - ui[1][l];
        let hz = uj[2][l] - ui[2][l];
        let ex = o.xi[0] + hx;
        let ey = o.xi[1] + hy;
        let ez = o.xi[2] + hz;
        let y = (ex * ex + ey * ey + ez * ez).sqrt();
        let num = hx * (o.xi[0] + ex) + hy * (o.xi[1] + ey) + hz * (o.xi[2] + ez);
        let s = num * o.inv_len / (y + o.len);
        if s > s0t || s < s0c || !s.is_finite() {
            nb += 1;
            out[0][l] = 0.0;
            out[1][l] = 0.0;
            out[2][l] = 0.0;
            continue;
        }
        new_word |= 1u64 << l;
        let (ax, ay, az) = (
            gi[0][l] + gj[0][l],
            gi[1][l] + gj[1][l],
            gi[2][l] + gj[2][l],
        );
        let g = half / (o.n2[0] / (ax * ax) + o.n2[1] / (ay * ay) + o.n2[2] / (az * az)).sqrt();
        let fs = o.coef * g * s / y;
        out[0][l] = fs * ex;
        out[1][l] = fs * ey;
        out[2][l] = fs * ez;
    }
    (new_word, nb)
}
