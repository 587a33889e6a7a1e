//! Ice–ice contact (Eq. 10 between ice particles that are not bonded): a Verlet list of
//! candidate pairs rebuilt when particles have moved half the skin, with the pairs of freshly
//! broken bonds added between rebuilds.

use super::{ice_ice_range, CellGrid, ContactParams, BLOCK_MARGIN};
use crate::bonds::{PdBody, Real};
use crate::integrator::{MotionBound, MOTION_BLOCK};
use rayon::prelude::*;

mod state;

/// A pair (i, j), its force density on i and its friction's power density (W/m³).
type PairForce = (u32, u32, ([Real; 3], Real));

/// Sort key of the pair (i, j): i in the high half.
#[inline]
fn pair_key(i: u32, j: u32) -> u64 {
    ((i as u64) << 32) | j as u64
}

/// The union of two sorted key lists, sorted.
fn merge_sorted(a: &[u64], b: &[u64]) -> Vec<u64> {
    let mut out = Vec::with_capacity(a.len() + b.len());
    let (mut x, mut y) = (0, 0);
    while x < a.len() && y < b.len() {
        if a[x] <= b[y] {
            out.push(a[x]);
            x += 1;
        } else {
            out.push(b[y]);
            y += 1;
        }
    }
    out.extend_from_slice(&a[x..]);
    out.extend_from_slice(&b[y..]);
    out
}

/// Ice–ice contact between particles that are not bonded (never were, or whose bond broke).
///
/// A Verlet list: at a rebuild every unbonded pair within `range + skin` goes into `list`; the
/// list stays complete until some particle has moved half a skin, when it is rebuilt. Bonds
/// that break between rebuilds are checked every step until the next one. So a step costs
/// O(list), and the O(n) search runs only at rebuilds, over a grid whose memory is bounded by
/// the particle count however far fragments fly.
pub struct IceContact {
    built_at: [Vec<Real>; 3],
    pub rebuilds: u64,
    /// Wall time spent in rebuilds (s), since this value was created.
    pub rebuild_s: f64,
    /// Pairs in contact at the last evaluation.
    pub pairs: usize,
    /// Candidate pairs (i, j) at the last rebuild.
    list: Vec<(u32, u32)>,
    /// Length of `PdBody::broken_pairs` at the last rebuild.
    broken_seen: usize,
    /// The broken pairs seen so far as keys (i << 32 | j): a sorted part, and the pairs of the
    /// latest rebuilds as a tail of sorted runs, merged into it once it is an eighth of its
    /// size (a merge of millions of keys at every rebuild ran on one thread). Derived from
    /// `PdBody::broken_pairs`, rebuilt after a resume.
    broken_sorted: Vec<u64>,
    broken_tail: Vec<u64>,
    /// The grid of the last rebuild (cells ≥ range + skin, from `built_at`), for the fast
    /// particles' searches; derived, rebuilt from `built_at` after a resume.
    grid: Option<CellGrid>,
    /// Fast particles at the last evaluation (searched on their own, see `apply`).
    pub fast: usize,
    /// Blocks of particles not read at the last evaluation (their motion bound shows that
    /// none is fast).
    pub quiet_blocks: usize,
    /// `list` as each particle's partners, for the per-step gather; derived from `list` (built
    /// with it, or at the first evaluation after a resume).
    index: Option<PairIndex>,
    /// Scratch of the rebuilds: the current positions packed per particle (a pair's far end
    /// then costs one cache line, not three).
    packed: Vec<[Real; 4]>,
    /// 1 for the particles of `fast_list` (the fast particles of the last evaluation).
    fast_flag: Vec<u8>,
    fast_list: Vec<u32>,
    /// The motion bound at the last rebuild (None after a resume: every particle is then
    /// checked until the next one).
    built_travel: Option<Vec<f64>>,
    /// The pairs of `PdBody::broken_pairs[broken_seen..fresh_scanned]` whose contact the
    /// bond kernel does not evaluate, in that order.
    fresh: Vec<(u32, u32)>,
    fresh_scanned: usize,
    /// Scratch: each active particle's summed list force, pairs in contact and the power
    /// its friction dissipated in the pairs it is the lower index of (W/m³).
    gathered: Vec<([Real; 3], u32, f64)>,
    /// Power the ice–ice friction (`contact.ice_friction`) dissipated at the last evaluation
    /// (W): Σ over the sliding pairs of |f_t| |v_t| V.
    pub friction_w: f64,
}

/// Coulomb friction between two ice particles in contact (`contact.ice_friction`), from i's
/// side: `d` = p_i − p_j, `s` the normal force factor (the normal force density on i is s·d),
/// `dv` = v_i − v_j. The tangential force density on i opposes the sliding v_t, with magnitude
/// min(μ|f_n|, η|v_t|): Coulomb's μ|f_n| while sliding, viscous below the slip speed μ|f_n|/η
/// (a regularised Coulomb law without per-pair state; η = ρ/(2·12·Δt), so the frictions of a
/// particle's pairs together never reverse its sliding within a step). Returns the force
/// density on i and |f_t||v_t| (W/m³; times V the pair's dissipated power). From j's side every
/// input changes sign exactly, so the two forces are exact opposites.
#[inline(always)]
fn pair_friction(d: [Real; 3], s: Real, dv: [Real; 3], mu: Real, eta: Real) -> ([Real; 3], Real) {
    let r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
    let inv_r2 = if r2 > 0.0 { 1.0 / r2 } else { 0.0 };
    let vn = (d[0] * dv[0] + d[1] * dv[1] + d[2] * dv[2]) * inv_r2;
    let vt = [dv[0] - d[0] * vn, dv[1] - d[1] * vn, dv[2] - d[2] * vn];
    let vt2 = vt[0] * vt[0] + vt[1] * vt[1] + vt[2] * vt[2];
    let vtn = vt2.sqrt();
    // |f_n| = s r (s ≥ 0 for a pair in contact, 0 otherwise).
    let ft = (mu * s * r2.sqrt()).min(eta * vtn);
    let k = if vtn > 0.0 { ft / vtn } else { 0.0 };
    ([-vt[0] * k, -vt[1] * k, -vt[2] * k], ft * vtn)
}

/// The candidate list as each particle's partners (both ends of every pair), so that each
/// particle sums the forces of its own pairs: in parallel over particles, with no atomics and
/// in an order fixed by the list alone (results do not depend on the thread count). Each pair
/// is evaluated from both ends; p_i − p_j = −(p_j − p_i) exactly in floating point, so the two
/// forces are exact opposites and Newton's third law holds pair by pair. Computing a pair twice
/// costs less than storing its force and reading it back (the pass is memory-bound).
struct PairIndex {
    /// Partners of particle i: `partner[start[i]..start[i + 1]]`, in list order.
    start: Vec<u32>,
    partner: Vec<u32>,
    /// The particles with partners, ascending.
    active: Vec<u32>,
}

impl PairIndex {
    /// Index of `list` over n particles.
    fn new(list: &[(u32, u32)], n: usize) -> Self {
        let mut start = vec![0u32; n + 1];
        for &(i, j) in list {
            start[i as usize + 1] += 1;
            start[j as usize + 1] += 1;
        }
        for k in 0..n {
            start[k + 1] += start[k];
        }
        let mut fill = start.clone();
        let mut partner = vec![0u32; 2 * list.len()];
        for &(i, j) in list {
            for (a, b) in [(i, j), (j, i)] {
                let at = &mut fill[a as usize];
                partner[*at as usize] = b;
                *at += 1;
            }
        }
        let active = (0..n as u32)
            .filter(|&i| start[i as usize + 1] > start[i as usize])
            .collect();
        PairIndex {
            start,
            partner,
            active,
        }
    }
}

/// The ice–ice search grid over the places `at`, cells at least `reach` wide. Up to 8 cells
/// per particle: late in a ship run fragments spread the box to ~60 × 50 × 8 m, and with 2 per
/// particle the cells grew to twice the reach (8× the candidates per search; rebuild searches
/// 51 → 27 ms late in paper 5.1 with 8, for 6 MB of cell starts).
fn rebuild_grid(at: &[Vec<Real>; 3], reach: f64) -> CellGrid {
    let n = at[0].len();
    CellGrid::build_trimmed(
        n,
        |i| [at[0][i] as f64, at[1][i] as f64, at[2][i] as f64],
        reach,
        8 * n + 1024,
        1e-3,
    )
}

impl IceContact {
    pub fn new(n: usize) -> Self {
        IceContact {
            built_at: [vec![Real::NAN; n], vec![Real::NAN; n], vec![Real::NAN; n]],
            rebuilds: 0,
            rebuild_s: 0.0,
            pairs: 0,
            list: Vec::new(),
            broken_seen: 0,
            broken_sorted: Vec::new(),
            broken_tail: Vec::new(),
            grid: None,
            fast: 0,
            quiet_blocks: 0,
            index: None,
            packed: Vec::new(),
            fast_flag: vec![0; n],
            fast_list: Vec::new(),
            built_travel: None,
            fresh: Vec::new(),
            fresh_scanned: 0,
            gathered: Vec::new(),
            friction_w: 0.0,
        }
    }

    /// Candidate pairs at the last rebuild.
    pub fn candidates(&self) -> usize {
        self.list.len()
    }

    /// Adds ice–ice contact force densities to `body.force`.
    ///
    /// Particles that have moved half a skin since the last rebuild ("fast": crushed ice
    /// flung off, a few among many) no longer force a rebuild each: while they are fewer than
    /// `fast_limit`, their pairs are searched every step instead — against the grid of the
    /// last rebuild for the others (each within half a skin of its place there) and among
    /// themselves on a small grid of their current places — and the list's pairs that involve
    /// them are skipped. So the rebuild rate follows the bulk of the ice, not its fastest
    /// particle.
    ///
    /// With `params.ice_friction` μ > 0 each pair in contact also feels Coulomb friction
    /// against its sliding ([`pair_friction`]; the velocities are the body's, the step's
    /// half-step ones during a step; `dt` sets the friction's viscous limit), and
    /// `friction_w` is the power it dissipated.
    pub fn apply(
        &mut self,
        body: &mut PdBody,
        pos: &[Vec<Real>; 3],
        params: &ContactParams,
        motion: Option<&MotionBound>,
        dt: f64,
    ) {
        let n = body.len();
        let dx = body.lattice.dx;
        let range = ice_ice_range(params, dx, body.pmb.s0_compression);
        let skin = params.skin_factor * dx;
        let half2 = (0.5 * skin * 0.5 * skin) as Real;
        let first = self.rebuilds == 0;
        if self.fast_flag.len() != n {
            self.fast_flag = vec![0; n];
            self.fast_list.clear();
        }
        for &i in &self.fast_list {
            self.fast_flag[i as usize] = 0;
        }
        // The particles that moved more than half a skin since the last build ("fast"), in
        // index order. A block whose motion bound has grown less than that since the build
        // holds none and is not read.
        let motion = motion.filter(|m| m.travel.len() == n.div_ceil(MOTION_BLOCK));
        let quiet = match (motion, &self.built_travel) {
            (Some(m), Some(bt)) if bt.len() == m.travel.len() => Some((m, bt)),
            _ => None,
        };
        let half_skin = 0.5 * skin - BLOCK_MARGIN;
        let quiet_block = |b: usize| quiet.is_some_and(|(m, bt)| m.travel[b] - bt[b] <= half_skin);
        let built = &self.built_at;
        // One pass over the blocks, in runs of 256: the fast particles in index order, and the
        // quiet blocks' count.
        const RUN: usize = 256;
        let blocks = n.div_ceil(MOTION_BLOCK);
        let (fast, quiet_blocks): (Vec<u32>, usize) = if first {
            (Vec::new(), 0)
        } else {
            let runs: Vec<(Vec<u32>, usize)> = (0..blocks.div_ceil(RUN))
                .into_par_iter()
                .map(|c| {
                    let (mut fast, mut quiet) = (Vec::new(), 0);
                    for b in c * RUN..((c + 1) * RUN).min(blocks) {
                        if quiet_block(b) {
                            quiet += 1;
                            continue;
                        }
                        for i in b * MOTION_BLOCK..((b + 1) * MOTION_BLOCK).min(n) {
                            let d = [
                                pos[0][i] - built[0][i],
                                pos[1][i] - built[1][i],
                                pos[2][i] - built[2][i],
                            ];
                            // A NaN displacement counts as moved.
                            let m2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
                            if m2 > half2 || m2.is_nan() {
                                fast.push(i as u32);
                            }
                        }
                    }
                    (fast, quiet)
                })
                .collect();
            let quiet = runs.iter().map(|r| r.1).sum();
            (runs.into_iter().flat_map(|r| r.0).collect(), quiet)
        };
        self.quiet_blocks = quiet_blocks;
        let fast_limit = 256.max(n / 64);
        self.fast_list = if first || fast.len() > fast_limit {
            let t = std::time::Instant::now();
            self.rebuild(body, pos, range, skin, motion);
            self.rebuild_s += t.elapsed().as_secs_f64();
            Vec::new()
        } else {
            for &i in &fast {
                self.fast_flag[i as usize] = 1;
            }
            fast
        };
        // Bonds broken since the rebuild whose contact the list does not hold and the bond
        // kernel does not evaluate: gathered as they break (each broken pair is looked at
        // once), checked every step until the next rebuild takes them in.
        if self.fresh_scanned < self.broken_seen {
            // After a resume (derived state): from the last rebuild on.
            self.fresh.clear();
            self.fresh_scanned = self.broken_seen;
        }
        let new = &body.broken_pairs[self.fresh_scanned.min(body.broken_pairs.len())..];
        self.fresh.extend(
            new.iter()
                .filter(|&&(i, j)| !body.contact_in_kernel(i as usize, j as usize)),
        );
        self.fresh_scanned = body.broken_pairs.len();
        let c_sh = params.stiffness_factor * body.micro_modulus;
        let vj = body.lattice.volume();
        let range2 = (range * range) as Real;
        // c_sh (1 − r/R)/r · V_j = c_sh V_j (1/r − 1/R), in the lattice's precision.
        let k_sh = (c_sh * vj) as Real;
        let inv_range = (1.0 / range) as Real;
        let flags = &self.fast_flag;
        let is_fast = |i: usize| flags[i] != 0;
        let skip = |i: u32, j: u32| is_fast(i as usize) || is_fast(j as usize);
        // The force density factor of Eq. 10 at squared distance r2 < R².
        let factor = |r2: Real| k_sh * (1.0 / r2.sqrt() - inv_range);
        let at = |i: usize| [pos[0][i], pos[1][i], pos[2][i]];
        let mu = params.ice_friction as Real;
        let friction = mu > 0.0;
        let eta = (body.pmb.density / (2.0 * super::ICE_FRICTION_PARTNERS * dt)) as Real;
        let vel = &body.v;
        let dv = |i: usize, j: usize| {
            [
                vel[0][i] - vel[0][j],
                vel[1][i] - vel[1][j],
                vel[2][i] - vel[2][j],
            ]
        };
        // A pair's force density on i and its friction's power density (0 without friction).
        let pair_force = |i: usize, j: usize| -> Option<([Real; 3], Real)> {
            let (a, b) = (at(i), at(j));
            let d = [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
            let r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
            if r2 >= range2 || r2 == 0.0 {
                return None;
            }
            let s = factor(r2);
            let f = [d[0] * s, d[1] * s, d[2] * s];
            if !friction {
                return Some((f, 0.0));
            }
            let (ft, p) = pair_friction(d, s, dv(i, j), mu, eta);
            Some(([f[0] + ft[0], f[1] + ft[1], f[2] + ft[2]], p))
        };
        // The list's pairs: each particle with partners sums the forces of its own (the list
        // is indexed at its rebuild, or here after a resume).
        if self.index.is_none() {
            // A list read back from a checkpoint of a run without the kernel's contact holds
            // the nearest-neighbour pairs too (a no-op otherwise).
            self.list
                .retain(|&(i, j)| !body.contact_in_kernel(i as usize, j as usize));
            self.index = Some(PairIndex::new(&self.list, n));
        }
        let index = self.index.as_ref().expect("indexed above");
        index
            .active
            .par_iter()
            .with_min_len(256)
            .map(|&i| {
                let i = i as usize;
                let (a, b) = (index.start[i] as usize, index.start[i + 1] as usize);
                let p = at(i);
                let fast_i = is_fast(i);
                let mut acc = [0.0 as Real; 3];
                let mut count = 0u32;
                let mut power = 0.0f64;
                for &j in &index.partner[a..b] {
                    let q = at(j as usize);
                    let d = [p[0] - q[0], p[1] - q[1], p[2] - q[2]];
                    let r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
                    // Branch-free (about half the candidates touch, so a branch would be
                    // mispredicted half the time): the force factor is computed for all and
                    // selected. Pairs with a fast end are left to the fast particles' own
                    // search.
                    let touching = (r2 < range2) & (r2 > 0.0) & !fast_i & !is_fast(j as usize);
                    let s = factor(r2);
                    let s = if touching { s } else { 0.0 };
                    count += (touching & (i < j as usize)) as u32;
                    for (a, d) in acc.iter_mut().zip(d) {
                        *a += d * s;
                    }
                    // Friction only where the pair touches (most candidates late in a run are
                    // broken nearest-neighbour bonds at rest just beyond the range).
                    if friction && touching {
                        let (ft, pw) = pair_friction(d, s, dv(i, j as usize), mu, eta);
                        for (a, f) in acc.iter_mut().zip(ft) {
                            *a += f;
                        }
                        // Each pair's power once, from its lower end.
                        if i < j as usize {
                            power += pw as f64;
                        }
                    }
                }
                (acc, count, power)
            })
            .collect_into_vec(&mut self.gathered);
        let mut in_contact = 0usize;
        let mut power = 0.0f64;
        for (&i, &(acc, count, pw)) in index.active.iter().zip(&self.gathered) {
            let i = i as usize;
            for (k, a) in acc.iter().enumerate() {
                body.force[k][i] += a;
            }
            in_contact += count as usize;
            power += pw;
        }
        // The fresh pairs and the fast particles' pairs: few, summed in order.
        let mut forces: Vec<Vec<PairForce>> = self
            .fresh
            .par_chunks(8192)
            .map(|chunk| {
                chunk
                    .iter()
                    .filter(|&&(i, j)| !skip(i, j))
                    .filter_map(|&(i, j)| pair_force(i as usize, j as usize).map(|f| (i, j, f)))
                    .collect()
            })
            .collect();
        let fast = &self.fast_list;
        if !fast.is_empty() {
            if self.grid.is_none() {
                // After a resume: the grid of the last rebuild, from the places it was built at.
                self.grid = Some(rebuild_grid(&self.built_at, range + skin));
            }
            let grid = self.grid.as_ref().expect("grid of the last rebuild");
            // Fast particles among themselves, on a grid of their current places.
            let fast_at = |k: usize| {
                let i = fast[k] as usize;
                [pos[0][i] as f64, pos[1][i] as f64, pos[2][i] as f64]
            };
            let mine = CellGrid::build_bounded(fast.len(), fast_at, range, 8 * fast.len() + 64);
            let unbonded = |i: usize, j: usize| {
                body.bond_between(i, j) != Some(true) && !body.contact_in_kernel(i, j)
            };
            let found: Vec<Vec<PairForce>> = fast
                .par_chunks(64)
                .enumerate()
                .map(|(c, chunk)| {
                    let mut out = Vec::new();
                    for (l, &i) in chunk.iter().enumerate() {
                        let k = c * 64 + l;
                        let i = i as usize;
                        let p = [pos[0][i] as f64, pos[1][i] as f64, pos[2][i] as f64];
                        grid.for_neighbours(p, |j| {
                            if is_fast(j) {
                                return;
                            }
                            if let Some(f) = pair_force(i, j) {
                                if unbonded(i, j) {
                                    out.push((i as u32, j as u32, f));
                                }
                            }
                        });
                        mine.for_neighbours(p, |m| {
                            if m <= k {
                                return;
                            }
                            let j = fast[m] as usize;
                            if let Some(f) = pair_force(i, j) {
                                if unbonded(i, j) {
                                    out.push((i as u32, j as u32, f));
                                }
                            }
                        });
                    }
                    out
                })
                .collect();
            forces.extend(found);
        }
        self.fast = fast.len();
        self.pairs = in_contact + forces.iter().map(|v| v.len()).sum::<usize>();
        for (i, j, (f, pw)) in forces.into_iter().flatten() {
            for k in 0..3 {
                body.force[k][i as usize] += f[k];
                body.force[k][j as usize] -= f[k];
            }
            power += pw as f64;
        }
        self.friction_w = power * body.lattice.volume();
    }

    /// Rebuilds the candidate list: unbonded pairs closer than `range + skin`, sorted by
    /// (i, j) so that the per-step pass walks the particle arrays in order.
    fn rebuild(
        &mut self,
        body: &PdBody,
        pos: &[Vec<Real>; 3],
        range: f64,
        skin: f64,
        motion: Option<&MotionBound>,
    ) {
        let n = body.len();
        let reach = range + skin;
        let reach2 = (reach * reach) as Real;
        // The positions packed one cache line per particle, for the distance checks.
        self.packed.resize(n, [0.0; 4]);
        self.packed
            .par_chunks_mut(4096)
            .enumerate()
            .for_each(|(c, out)| {
                for (l, q) in out.iter_mut().enumerate() {
                    let i = c * 4096 + l;
                    *q = [pos[0][i], pos[1][i], pos[2][i], 0.0];
                }
            });
        let packed = &self.packed;
        let close = |i: usize, j: usize| {
            let (a, b) = (packed[i], packed[j]);
            let d = [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
            d[0] * d[0] + d[1] * d[1] + d[2] * d[2] < reach2
        };
        // (A) pairs that lost their bond, from a sorted copy of the broken-pair list (merged
        // with the bonds broken since the last rebuild): i ascending, j a lattice neighbour of
        // i, so the distance checks stream through memory.
        let merged = self.broken_sorted.len() + self.broken_tail.len();
        if merged < body.broken_pairs.len() {
            let mut fresh: Vec<u64> = body.broken_pairs[merged..]
                .iter()
                .map(|&(i, j)| pair_key(i, j))
                .collect();
            fresh.par_sort_unstable();
            self.broken_tail.extend(fresh);
            if 8 * self.broken_tail.len() > self.broken_sorted.len() {
                let mut tail = std::mem::take(&mut self.broken_tail);
                tail.par_sort_unstable();
                let old = std::mem::take(&mut self.broken_sorted);
                self.broken_sorted = merge_sorted(&old, &tail);
            }
        }
        // The order of the filtered keys does not matter: they are sorted below.
        let mut keys: Vec<u64> = self
            .broken_sorted
            .par_chunks(8192)
            .chain(self.broken_tail.par_chunks(8192))
            .map(|c| {
                c.iter()
                    .copied()
                    .filter(|&k| {
                        let (i, j) = ((k >> 32) as usize, (k & 0xffff_ffff) as usize);
                        close(i, j) && !body.contact_in_kernel(i, j)
                    })
                    .collect::<Vec<_>>()
            })
            .collect::<Vec<_>>()
            .concat();
        // (B) pairs never bonded: reference distance > δ, so now within `reach` only if one end
        // has moved by ≥ (δ − reach)/2; before the next rebuild (each end moving < skin/2) a pair
        // can come within `range` only if one end has moved ≥ (δ − range)/2 − skin/2 now —
        // the same bound. Only such particles search the grid.
        let umin = (0.5 * (body.pmb.horizon - range - skin)).max(0.0) as Real;
        let umin2 = umin * umin;
        let u = &body.u;
        let mover = |i: usize| u[0][i] * u[0][i] + u[1][i] * u[1][i] + u[2][i] * u[2][i] >= umin2;
        let movers: Vec<u32> = (0..n as u32)
            .into_par_iter()
            .filter(|&i| mover(i as usize))
            .collect();
        // Cells at least `reach` wide, over all but the outermost particles (memory bounded
        // however far fragments fly); kept for the fast particles' searches until the next one.
        let grid = rebuild_grid(pos, reach);
        if !movers.is_empty() {
            // Positions and mover flags in the grid's (cell) order: the search reads three
            // contiguous cells per row instead of scattered particles.
            let slot: Vec<([Real; 3], bool)> = grid
                .ids
                .par_iter()
                .map(|&j| {
                    let j = j as usize;
                    ([pos[0][j], pos[1][j], pos[2][j]], mover(j))
                })
                .collect();
            let found: Vec<u64> = movers
                .par_chunks(512)
                .map(|chunk| {
                    let mut out = Vec::new();
                    for &i in chunk {
                        let i = i as usize;
                        let pi = [pos[0][i], pos[1][i], pos[2][i]];
                        let p = [pi[0] as f64, pi[1] as f64, pi[2] as f64];
                        grid.for_neighbour_slots(p, |slots| {
                            for s in slots {
                                let (q, moves) = slot[s];
                                let j = grid.ids[s] as usize;
                                if j == i || (j < i && moves) {
                                    continue;
                                }
                                let d = [pi[0] - q[0], pi[1] - q[1], pi[2] - q[2]];
                                if d[0] * d[0] + d[1] * d[1] + d[2] * d[2] >= reach2 {
                                    continue;
                                }
                                if body.bond_between(i, j).is_none() {
                                    out.push(pair_key(i as u32, j as u32));
                                }
                            }
                        });
                    }
                    out
                })
                .collect::<Vec<_>>()
                .concat();
            keys.extend(found);
        }
        keys.par_sort_unstable();
        let list: Vec<(u32, u32)> = keys
            .iter()
            .map(|&k| ((k >> 32) as u32, (k & 0xffff_ffff) as u32))
            .collect();
        self.index = Some(PairIndex::new(&list, n));
        self.list = list;
        self.grid = Some(grid);
        self.broken_seen = body.broken_pairs.len();
        // The list holds the fresh pairs now.
        self.fresh.clear();
        self.fresh_scanned = self.broken_seen;
        for k in 0..3 {
            self.built_at[k].copy_from_slice(&pos[k]);
        }
        self.built_travel = motion.map(|m| m.travel.clone());
        self.rebuilds += 1;
    }
}

/// Elastic energy the ice–ice contacts hold (J) at the positions `pos`: Σ over the pairs of
/// particles closer than the range R ([`ice_ice_range`]) and not joined by an intact bond of
/// φ(r) = c_sh V² (R − r)²/(2R), the potential of Eq. 10's force c_sh V² (1 − r/R). The same
/// pairs as [`IceContact::apply`] and the bond kernel's nearest-neighbour contact evaluate
/// together, found afresh on a cell grid (a function of the positions alone, so it needs no
/// state and costs one search, ~a rebuild's, per call). Summed in fixed chunks in index order:
/// the same bits on any number of threads. 0 when `params.ice_ice` is off.
pub fn ice_contact_energy(body: &PdBody, pos: &[Vec<Real>; 3], params: &ContactParams) -> f64 {
    let n = body.len();
    if !params.ice_ice || n == 0 {
        return 0.0;
    }
    let dx = body.lattice.dx;
    let range = ice_ice_range(params, dx, body.pmb.s0_compression);
    let v = body.lattice.volume();
    let c_sh = params.stiffness_factor * body.micro_modulus;
    let at = |i: usize| [pos[0][i] as f64, pos[1][i] as f64, pos[2][i] as f64];
    let grid = rebuild_grid(pos, range);
    const CH: usize = 4096;
    let parts: Vec<f64> = (0..n.div_ceil(CH))
        .into_par_iter()
        .map(|c| {
            let mut sum = 0.0;
            for i in c * CH..((c + 1) * CH).min(n) {
                let p = at(i);
                if !p.iter().all(|x| x.is_finite()) {
                    continue;
                }
                grid.for_neighbours(p, |j| {
                    if j <= i {
                        return;
                    }
                    let q = at(j);
                    let r = ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2))
                        .sqrt();
                    if r < range && r > 0.0 && body.bond_between(i, j) != Some(true) {
                        sum += (range - r) * (range - r);
                    }
                });
            }
            sum
        })
        .collect();
    parts.iter().sum::<f64>() * c_sh * v * v / (2.0 * range)
}
