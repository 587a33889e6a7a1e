//! Time integration: explicit velocity Verlet with boundary groups, the stable time step, and
//! adaptive dynamic relaxation (Kilic & Madenci 2010) for quasi-static problems.

use crate::bonds::{PdBody, Real};
use rayon::prelude::*;

/// Boundary condition of a particle group.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Boundary {
    /// Moves freely.
    Free,
    /// Held at zero displacement.
    Fixed,
    /// Moves at a prescribed velocity (m/s).
    Velocity([f64; 3]),
}

/// Per-particle boundary groups: a group index per particle into a small table.
/// Group 0 is always `Free`.
#[derive(Clone, Debug)]
pub struct BoundaryGroups {
    pub group: Vec<u8>,
    pub table: Vec<Boundary>,
}

impl BoundaryGroups {
    pub fn free(n: usize) -> Self {
        BoundaryGroups {
            group: vec![0; n],
            table: vec![Boundary::Free],
        }
    }

    /// Adds a group and assigns it to the particles for which `select(i)` holds; returns its id.
    pub fn add(&mut self, bc: Boundary, select: impl Fn(usize) -> bool) -> u8 {
        let id = self.table.len() as u8;
        self.table.push(bc);
        for (i, g) in self.group.iter_mut().enumerate() {
            if select(i) {
                *g = id;
            }
        }
        id
    }

    pub fn members(&self, id: u8) -> impl Iterator<Item = usize> + '_ {
        self.group
            .iter()
            .enumerate()
            .filter(move |(_, g)| **g == id)
            .map(|(i, _)| i)
    }

    pub fn is_constrained(&self, i: usize) -> bool {
        self.table[self.group[i] as usize] != Boundary::Free
    }
}

/// Parameters of the time integration.
#[derive(Clone, Debug, PartialEq)]
pub struct IntegrationParameters {
    /// Time step (s).
    pub dt: f64,
}

/// Default safety factor applied to the Silling–Askari stable time step.
pub const DEFAULT_SAFETY: f64 = 0.8;

/// Velocity Verlet, first half: `v += a·dt/2; u += v·dt` (a = force/ρ + `accel_extra`),
/// with prescribed groups set to their velocity.
pub fn kick_drift(body: &mut PdBody, bc: &BoundaryGroups, dt: f64) {
    update(body, bc, dt, true);
}

/// Velocity Verlet, second half: `v += a·dt/2` with the new forces.
pub fn kick(body: &mut PdBody, bc: &BoundaryGroups, dt: f64) {
    update(body, bc, dt, false);
}

/// Particles per block of the [`MotionBound`]: 16, one AVX-512 chunk of a lattice row.
pub const MOTION_BLOCK: usize = 16;

/// An upper bound on how far the particles of each block (particles `16b..16b + 16` in index
/// order) have moved: `travel[b]` grows at every drift by the largest displacement of a
/// particle of block b in that step, its rounding included. So between two instants no
/// particle of block b has moved more than the growth of `travel[b]`, and a contact search
/// can skip a whole block from 16 bytes instead of reading its particles. Derived state: a
/// fresh one (after a resume) only makes the searches look at every particle once more.
#[derive(Clone, Debug, Default)]
pub struct MotionBound {
    pub travel: Vec<f64>,
}

impl MotionBound {
    pub fn new(n: usize) -> Self {
        MotionBound {
            travel: vec![0.0; n.div_ceil(MOTION_BLOCK)],
        }
    }

    /// Grows the bound by the move of every particle from `before` to `after` (positions),
    /// for callers that move particles by other means than [`kick_drift_tracked`].
    pub fn advance(&mut self, before: &[Vec<Real>; 3], after: &[Vec<Real>; 3]) {
        let n = before[0].len();
        if self.travel.len() != n.div_ceil(MOTION_BLOCK) {
            *self = MotionBound::new(n);
        }
        for (b, t) in self.travel.iter_mut().enumerate() {
            let mut m = 0.0f64;
            for i in b * MOTION_BLOCK..((b + 1) * MOTION_BLOCK).min(n) {
                let d2: f64 = (0..3)
                    .map(|k| (after[k][i] as f64 - before[k][i] as f64).powi(2))
                    .sum();
                m = if d2.is_nan() {
                    f64::INFINITY
                } else {
                    m.max(d2)
                };
            }
            *t += m.sqrt() * (1.0 + 1e-9);
        }
    }
}

/// [`kick_drift`], and in the same pass over the particles the current positions
/// `pos = xref + u` and the growth of the motion bound.
///
/// With `pending_kick`, the second half kick of the previous step (left pending by the caller,
/// with the same forces) is applied first in the same pass: `v += a·dt/2` twice, the same
/// arithmetic as [`kick`] then `kick_drift`, so the result is the same bit for bit, with one
/// pass over v and the forces less.
pub fn kick_drift_tracked(
    body: &mut PdBody,
    bc: &BoundaryGroups,
    dt: f64,
    xref: &[Vec<Real>; 3],
    pos: &mut [Vec<Real>; 3],
    motion: &mut MotionBound,
    pending_kick: bool,
) {
    let tables = GroupTables::new(bc, body.pmb.density);
    let n = body.len();
    if motion.travel.len() != n.div_ceil(MOTION_BLOCK) {
        *motion = MotionBound::new(n);
    }
    let [ux, uy, uz] = body.u.split_mut();
    let [vx, vy, vz] = body.v.split_mut();
    let [px, py, pz] = pos;
    let f = &body.force;
    ux.par_chunks_mut(CH)
        .zip(uy.par_chunks_mut(CH))
        .zip(uz.par_chunks_mut(CH))
        .zip(vx.par_chunks_mut(CH))
        .zip(vy.par_chunks_mut(CH))
        .zip(vz.par_chunks_mut(CH))
        .zip(px.par_chunks_mut(CH))
        .zip(py.par_chunks_mut(CH))
        .zip(pz.par_chunks_mut(CH))
        .zip(motion.travel.par_chunks_mut(CH / MOTION_BLOCK))
        .enumerate()
        .for_each(
            |(ci, (((((((((ux, uy), uz), vx), vy), vz), px), py), pz), travel))| {
                let base = ci * CH;
                let (mut u, mut v) = ([ux, uy, uz], [vx, vy, vz]);
                if pending_kick {
                    update_chunk::<true, true>(&tables, bc, f, base, &mut u, &mut v, dt);
                } else {
                    update_chunk::<true, false>(&tables, bc, f, base, &mut u, &mut v, dt);
                }
                for (k, p) in [px, py, pz].into_iter().enumerate() {
                    let x = &xref[k][base..base + p.len()];
                    for ((p, x), u) in p.iter_mut().zip(x).zip(u[k].iter()) {
                        *p = x + u;
                    }
                }
                // The displacement of this step is fl(u + fl(v·dt)) − u: at most
                // |v|·dt (1 + 2⁻²⁴) + 2⁻²⁴ |u_new| per particle (the f32 rounding of the product
                // and of the sum), bounded here with margins for the f32 norms.
                for (b, t) in travel.iter_mut().enumerate() {
                    let r = b * MOTION_BLOCK..((b + 1) * MOTION_BLOCK).min(u[0].len());
                    let v2 = max_norm2(&v, r.clone());
                    let u2 = max_norm2(&u, r);
                    let step = (v2 as f64).sqrt() * dt * (1.0 + 1e-5)
                        + (u2 as f64).sqrt() * (1.0 + 1e-5) * 2f64.powi(-22);
                    // A non-finite speed makes the bound infinite: nothing is skipped.
                    *t += if step.is_finite() {
                        step
                    } else {
                        f64::INFINITY
                    };
                }
            },
        );
}

/// The largest |a_l|² over the particles `r` (NaN if any is NaN). Compared as bit patterns,
/// which order non-negative floats (NaN above +∞), so the reduction vectorises.
#[inline]
fn max_norm2(a: &[&mut [Real]; 3], r: std::ops::Range<usize>) -> Real {
    let (x, y, z) = (&a[0][r.clone()], &a[1][r.clone()], &a[2][r]);
    let bits = x
        .iter()
        .zip(y)
        .zip(z)
        .map(|((x, y), z)| (x * x + y * y + z * z).to_bits())
        .max()
        .unwrap_or(0);
    Real::from_bits(bits)
}

/// Particles per parallel chunk of the updates (a multiple of [`MOTION_BLOCK`]).
const CH: usize = 4096;

/// Per-group tables indexed by the u8 group id (256 entries, so no bounds checks): whether
/// the group moves freely, and its prescribed velocity.
struct GroupTables {
    inv_rho: Real,
    free: [bool; 256],
    vel: [[Real; 256]; 3],
}

impl GroupTables {
    fn new(bc: &BoundaryGroups, density: f64) -> Self {
        let mut free = [true; 256];
        let mut vel = [[0.0 as Real; 256]; 3];
        for (g, b) in bc.table.iter().enumerate() {
            match b {
                Boundary::Free => {}
                Boundary::Fixed => free[g] = false,
                Boundary::Velocity(v) => {
                    free[g] = false;
                    for k in 0..3 {
                        vel[k][g] = v[k] as Real;
                    }
                }
            }
        }
        GroupTables {
            inv_rho: (1.0 / density) as Real,
            free,
            vel,
        }
    }
}

fn update(body: &mut PdBody, bc: &BoundaryGroups, dt: f64, drift: bool) {
    let tables = GroupTables::new(bc, body.pmb.density);
    let [ux, uy, uz] = body.u.split_mut();
    let [vx, vy, vz] = body.v.split_mut();
    let f = &body.force;
    ux.par_chunks_mut(CH)
        .zip(uy.par_chunks_mut(CH))
        .zip(uz.par_chunks_mut(CH))
        .zip(vx.par_chunks_mut(CH))
        .zip(vy.par_chunks_mut(CH))
        .zip(vz.par_chunks_mut(CH))
        .enumerate()
        .for_each(|(ci, (((((ux, uy), uz), vx), vy), vz))| {
            let (mut u, mut v) = ([ux, uy, uz], [vx, vy, vz]);
            if drift {
                update_chunk::<true, false>(&tables, bc, f, ci * CH, &mut u, &mut v, dt);
            } else {
                update_chunk::<false, false>(&tables, bc, f, ci * CH, &mut u, &mut v, dt);
            }
        });
}

/// The Verlet update of the particles `base..base + u[0].len()`: a half kick, after a first
/// one (the previous step's second) with `PRE_KICK`, and the drift with `DRIFT`. The loop is
/// branch-free (selects), so the compiler vectorises it also in chunks holding fixed particles.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn update_chunk<const DRIFT: bool, const PRE_KICK: bool>(
    tables: &GroupTables,
    bc: &BoundaryGroups,
    f: &crate::bonds::Field3,
    base: usize,
    u: &mut [&mut [Real]; 3],
    v: &mut [&mut [Real]; 3],
    dt: f64,
) {
    let inv_rho = tables.inv_rho;
    let hdt = (0.5 * dt) as Real;
    let dtr = dt as Real;
    let g = &bc.group[base..base + u[0].len()];
    // Runs of one group: each a plain slice loop the compiler vectorises.
    let mut a = 0;
    while a < g.len() {
        let id = g[a];
        let len = g[a..].iter().position(|&x| x != id).unwrap_or(g.len() - a);
        let b = a + len;
        for k in 0..3 {
            let (uk, vk) = (&mut u[k][a..b], &mut v[k][a..b]);
            if tables.free[id as usize] {
                let fk = &f[k][base + a..base + b];
                for ((u, v), f) in uk.iter_mut().zip(vk.iter_mut()).zip(fk) {
                    if PRE_KICK {
                        *v += *f * inv_rho * hdt;
                    }
                    *v += *f * inv_rho * hdt;
                    if DRIFT {
                        *u += *v * dtr;
                    }
                }
            } else {
                let vp = tables.vel[k][id as usize];
                for (u, v) in uk.iter_mut().zip(vk.iter_mut()) {
                    *v = vp;
                    if DRIFT {
                        *u += *v * dtr;
                    }
                }
            }
        }
        a = b;
    }
}

/// What a static problem adds to the bond forces during dynamic relaxation.
pub trait StaticProblem {
    /// Adds the external force densities (N/m³) at the body's current displacement to `f`:
    /// loads, foundations, gravity and buoyancy.
    fn add_forces(&mut self, body: &PdBody, f: &mut [Vec<f64>; 3]);

    /// Stiffness density (N/m⁴) of `add_forces` on component k of particle i (a spring's
    /// constant; 0 for a load). Enters the fictitious density so that it stays stable.
    fn stiffness(&self, _i: usize, _k: usize) -> f64 {
        0.0
    }

    /// Sets, after each update, the displacements the relaxation does not own (for instance
    /// mirror images across a symmetry plane). Such particles must be constrained in the
    /// boundary groups, or the relaxation would move them too.
    fn constrain(&mut self, _body: &mut PdBody) {}

    /// Called after every iteration (progress, convergence histories).
    fn monitor(&mut self, _it: &RelaxIteration, _body: &PdBody) {}
}

/// The state of a relaxation after one iteration.
#[derive(Clone, Copy, Debug)]
pub struct RelaxIteration {
    /// Iterations done (1 after the first).
    pub iteration: usize,
    /// Damping coefficient c of the iteration (per fictitious time unit).
    pub damping: f64,
    /// Estimated remaining change of the displacement relative to |u|₂ (the convergence
    /// criterion's quantity; ∞ while the decay is not yet steady). Updated once per window.
    pub error_estimate: f64,
    /// max |u| over free particles and components (m).
    pub max_displacement: f64,
}

/// Adaptive dynamic relaxation (Kilic & Madenci 2010): the static equilibrium of a body under
/// its bond forces plus a `StaticProblem`'s forces, found as the steady state of the damped
/// fictitious dynamics Λ ü + c Λ u̇ = F(u), integrated by central differences with Δt = 1.
/// Fixed and velocity groups are held where they are. (docs/model.md, "Static solver".)
///
/// - **Fictitious density**, per particle and component: Λ = ¼ (R + k_ext), with R the
///   Gershgorin bound of the bond stiffness row (`PdBody::stiffness_row_bounds`) and k_ext the
///   problem's own stiffness (`StaticProblem::stiffness`). Every eigenvalue of Λ⁻¹K is then at
///   most 4, the stability limit of central differences with Δt = 1. Kilic & Madenci's
///   Λ ≥ ¼ Σ_j |K_ij| is this bound; the factor 5 of the textbook code is not needed, and
///   each factor of Λ beyond what stability needs costs its square root in iterations.
/// - **Damping** c = 2ω, ω² the Rayleigh quotient u·Ku / u·Λu of the free displacement, with
///   Ku from one extra force evaluation at a tiny multiple of u per window (`Probe`). Kilic &
///   Madenci build it from ratios ΔF_i/Δu_i per degree of freedom, which are f32 noise once the
///   increments are small (it stopped a floating strip 64% short of its deflection); the
///   quotient of the velocity is dominated by high-frequency content and over-damps. The
///   quotient of u over-estimates the slowest mode, so once the decay is steady the damping is
///   refined from its measured rate (`RateEstimate::critical_damping`).
/// - **Convergence criterion**: every window of ~0.5/c iterations, d = |Δu|₂ over the window;
///   when the last `RATE_WINDOWS` windows decay geometrically at a steady rate r, the change
///   still to come is d q/(1 − q), q = e^(−rW). The relaxation stops when that is ≤ `tol` ·
///   |u|₂ (free degrees of freedom), after at least `MIN_ITERATIONS`.
/// - The displacement and velocity are kept in f64 and rounded into the body's f32 field
///   for each force evaluation: late increments are far below the f32 resolution of u, and
///   accumulating them in f32 would stall the relaxation. The f32 forces set a floor: below
///   an estimated error of ~10⁻⁵ the windows stop decaying steadily (`verify::TOL_RANGE`).
pub struct DynamicRelaxation {
    /// Relative tolerance of the convergence criterion (above).
    pub tol: f64,
    pub max_iter: usize,
}

/// Result of a relaxation.
#[derive(Clone, Copy, Debug)]
pub struct RelaxResult {
    pub iterations: usize,
    pub converged: bool,
    /// The criterion's error estimate at the end, relative to |u|₂.
    pub error_estimate: f64,
    /// Damping coefficient at the end.
    pub damping: f64,
}

/// Iterations before the convergence criterion is trusted (a guard for bodies that are
/// already at equilibrium, whose first windows are tiny).
pub const MIN_ITERATIONS: usize = 20;

/// A `StaticProblem` from a closure that adds load force densities (no stiffness).
struct ClosureLoads<F>(F, [Vec<Real>; 3]);

impl<F: FnMut(&PdBody, &mut [Vec<Real>; 3])> StaticProblem for ClosureLoads<F> {
    fn add_forces(&mut self, body: &PdBody, f: &mut [Vec<f64>; 3]) {
        for e in self.1.iter_mut() {
            e.fill(0.0);
        }
        (self.0)(body, &mut self.1);
        for k in 0..3 {
            for (f, e) in f[k].iter_mut().zip(&self.1[k]) {
                *f += *e as f64;
            }
        }
    }
}

impl DynamicRelaxation {
    /// Relaxes under the bond forces plus the force densities `external` adds (N/m³).
    pub fn solve(
        &self,
        body: &mut PdBody,
        bc: &BoundaryGroups,
        external: impl FnMut(&PdBody, &mut [Vec<Real>; 3]),
    ) -> RelaxResult {
        let n = body.len();
        let mut p = ClosureLoads(external, [vec![0.0; n], vec![0.0; n], vec![0.0; n]]);
        self.solve_problem(body, bc, &mut p)
    }

    /// Relaxes under the bond forces plus `problem`'s forces and constraints.
    pub fn solve_problem<P: StaticProblem>(
        &self,
        body: &mut PdBody,
        bc: &BoundaryGroups,
        problem: &mut P,
    ) -> RelaxResult {
        let n = body.len();
        let mask: Vec<f64> = (0..n)
            .map(|i| if bc.is_constrained(i) { 0.0 } else { 1.0 })
            .collect();
        let held: [Vec<Real>; 3] = body.u.to_vecs();
        let kext: [Vec<f64>; 3] =
            std::array::from_fn(|k| (0..n).map(|i| problem.stiffness(i, k)).collect());
        let mut probe = Probe {
            mask: &mask,
            held: &held,
            kext: &kext,
        };
        let lam = probe.density(body);
        let inv_lam: [Vec<f64>; 3] =
            std::array::from_fn(|k| lam[k].iter().map(|l| 1.0 / l).collect());
        let mut u: [Vec<f64>; 3] =
            std::array::from_fn(|k| held[k].iter().map(|&x| x as f64).collect());
        let mut v = [vec![0.0f64; n], vec![0.0f64; n], vec![0.0f64; n]];
        let mut f = [vec![0.0f64; n], vec![0.0f64; n], vec![0.0f64; n]];
        let mut uw = u.clone();
        let mut rate = RateEstimate::default();
        let (mut c_rq, mut c_rate, mut c) = (0.0f64, f64::INFINITY, 0.0f64);
        let mut err = f64::INFINITY;
        problem.constrain(body);
        for it in 0..self.max_iter {
            if rate.left == 0 {
                // A new window: refresh the Rayleigh damping and fit the window to it.
                let q = probe.rayleigh_damping(body, problem, &u, &lam);
                if q.is_finite() && q > 0.0 {
                    c_rq = q;
                }
                c = c_rq.min(c_rate).min(1.99);
                rate.start_window(c);
            }
            body.compute_bond_forces();
            for k in 0..3 {
                f[k].par_iter_mut()
                    .zip(body.force[k].par_iter())
                    .for_each(|(f, b)| *f = *b as f64);
            }
            problem.add_forces(body, &mut f);
            let first = it == 0;
            let (a, b) = if first {
                (0.0, 0.5)
            } else {
                ((2.0 - c) / (2.0 + c), 2.0 / (2.0 + c))
            };
            let mut umax = 0.0f64;
            for k in 0..3 {
                let m = (&mut u[k], &mut v[k], &f[k], &inv_lam[k], &mut body.u[k]);
                umax = umax.max(update_dof(m.0, m.1, m.2, m.3, &mask, m.4, a, b));
            }
            if !umax.is_finite() {
                // Diverged (an eigenvalue beyond the stability limit): report, do not loop.
                err = f64::INFINITY;
                break;
            }
            problem.constrain(body);
            rate.left -= 1;
            if rate.left == 0 {
                let (mut d2, mut u2) = (0.0f64, 0.0f64);
                for k in 0..3 {
                    for i in 0..n {
                        let e = (u[k][i] - uw[k][i]) * mask[i];
                        d2 += e * e;
                        u2 += u[k][i] * u[k][i] * mask[i];
                    }
                    uw[k].copy_from_slice(&u[k]);
                }
                err = if u2 == 0.0 {
                    0.0
                } else {
                    rate.end_window(d2.sqrt(), u2.sqrt())
                };
                if let Some(cr) = rate.critical_damping(err) {
                    c_rate = cr.max(c_rq / 3.0);
                }
            }
            problem.monitor(
                &RelaxIteration {
                    iteration: it + 1,
                    damping: c,
                    error_estimate: err,
                    max_displacement: umax,
                },
                body,
            );
            if it + 1 >= MIN_ITERATIONS && err <= self.tol {
                return RelaxResult {
                    iterations: it + 1,
                    converged: true,
                    error_estimate: err,
                    damping: c,
                };
            }
        }
        RelaxResult {
            iterations: self.max_iter,
            converged: false,
            error_estimate: err,
            damping: c,
        }
    }
}

/// One component of the central-difference update, v ← a v + b F/Λ, u ← u + v, on free
/// degrees of freedom (mask 1), rounding u into the body's field; returns max |u|.
#[allow(clippy::too_many_arguments)]
fn update_dof(
    u: &mut [f64],
    v: &mut [f64],
    f: &[f64],
    inv_lam: &[f64],
    mask: &[f64],
    bu: &mut [Real],
    a: f64,
    b: f64,
) -> f64 {
    const CH: usize = 4096;
    u.par_chunks_mut(CH)
        .zip(v.par_chunks_mut(CH))
        .zip(f.par_chunks(CH))
        .zip(inv_lam.par_chunks(CH))
        .zip(mask.par_chunks(CH))
        .zip(bu.par_chunks_mut(CH))
        .map(|(((((u, v), f), il), m), bu)| {
            let mut umax = 0.0f64;
            for l in 0..u.len() {
                let vh = m[l] * (a * v[l] + b * f[l] * il[l]);
                v[l] = vh;
                u[l] += vh;
                umax = umax.max(u[l].abs() * m[l]);
                if m[l] != 0.0 {
                    bu[l] = u[l] as Real;
                }
            }
            umax
        })
        .reduce(|| 0.0, f64::max)
}

/// Linear probes of the stiffness K: K z from one force evaluation at a tiny multiple of z
/// (held degrees of freedom at zero, mirror images following), so the response is linear and
/// no bond can break; the body's displacement is restored afterwards.
struct Probe<'a> {
    mask: &'a [f64],
    held: &'a [Vec<Real>; 3],
    kext: &'a [Vec<f64>; 3],
}

impl Probe<'_> {
    /// K z into `out` (free degrees of freedom only; zero elsewhere).
    fn apply<P: StaticProblem>(
        &mut self,
        body: &mut PdBody,
        problem: &mut P,
        z: &[Vec<f64>; 3],
        out: &mut [Vec<f64>; 3],
    ) {
        let n = body.len();
        let zmax = (0..3)
            .flat_map(|k| (0..n).map(move |i| (k, i)))
            .map(|(k, i)| (z[k][i] * self.mask[i]).abs())
            .fold(0.0, f64::max);
        for o in out.iter_mut() {
            o.fill(0.0);
        }
        if zmax == 0.0 {
            return;
        }
        let scale = 1e-6 * body.lattice.dx / zmax;
        for k in 0..3 {
            for i in 0..n {
                body.u[k][i] = (z[k][i] * scale * self.mask[i]) as Real;
            }
        }
        problem.constrain(body);
        body.compute_bond_forces();
        for k in 0..3 {
            for i in 0..n {
                if self.mask[i] != 0.0 {
                    let zi = z[k][i] * scale;
                    out[k][i] = (-(body.force[k][i] as f64) + self.kext[k][i] * zi) / scale;
                }
            }
        }
    }

    /// Restores the body's displacement from the relaxation's `u`.
    fn restore<P: StaticProblem>(&self, body: &mut PdBody, problem: &mut P, u: &[Vec<f64>; 3]) {
        for k in 0..3 {
            for i in 0..body.len() {
                body.u[k][i] = if self.mask[i] != 0.0 {
                    u[k][i] as Real
                } else {
                    self.held[k][i]
                };
            }
        }
        problem.constrain(body);
    }

    /// Fictitious density Λ (per degree of freedom): ¼ of the Gershgorin row bound, which
    /// bounds every eigenvalue of Λ⁻¹K by 4. (A power iteration found the largest eigenvalue
    /// at 3.0 for a 2-layer plate and 2.2 for a 4-layer strip: the bound is close enough that
    /// scaling Λ to the estimate would save at most ~15% of the iterations, against the risk
    /// of an estimate below the true maximum.)
    fn density(&self, body: &PdBody) -> [Vec<f64>; 3] {
        let n = body.len();
        let rows = body.stiffness_row_bounds();
        // A degree of freedom with no stiffness at all (a particle without bonds or springs)
        // gets the largest density of the body, so that it moves slowly instead of dividing
        // by zero.
        let fallback = rows
            .iter()
            .flat_map(|r| r.iter())
            .cloned()
            .fold(0.0, f64::max)
            .max(1.0);
        std::array::from_fn(|k| {
            (0..n)
                .map(|i| {
                    let s = rows[k][i] + self.kext[k][i];
                    0.25 * if s > 0.0 { s } else { fallback }
                })
                .collect()
        })
    }

    /// Damping c = 2ω with ω² = u·Ku / u·Λu, the Rayleigh quotient of the free displacement.
    fn rayleigh_damping<P: StaticProblem>(
        &mut self,
        body: &mut PdBody,
        problem: &mut P,
        u: &[Vec<f64>; 3],
        lam: &[Vec<f64>; 3],
    ) -> f64 {
        let n = body.len();
        let mut ku = [vec![0.0f64; n], vec![0.0f64; n], vec![0.0f64; n]];
        self.apply(body, problem, u, &mut ku);
        self.restore(body, problem, u);
        let (mut num, mut den) = (0.0f64, 0.0f64);
        for k in 0..3 {
            for i in 0..n {
                let z = u[k][i] * self.mask[i];
                num += z * ku[k][i];
                den += lam[k][i] * z * z;
            }
        }
        if num > 0.0 && den > 0.0 {
            2.0 * (num / den).sqrt()
        } else {
            0.0
        }
    }
}

/// Windows spanned by a rate estimate.
const RATE_WINDOWS: usize = 6;
/// Window length in units of 1/c (fictitious time), and its bounds in iterations.
const WINDOW_TIME: f64 = 0.5;
const WINDOW_MIN: usize = 10;
const WINDOW_MAX: usize = 5000;
/// Error estimate below which the decay is taken as asymptotic enough to refine the damping.
const REFINE_BELOW: f64 = 0.3;

/// The decay rate of the relaxation, from the change of u over consecutive windows.
#[derive(Default)]
struct RateEstimate {
    /// Window length (iterations) and iterations left in the current window.
    len: usize,
    left: usize,
    /// Damping of the current window.
    c: f64,
    /// (|Δu| over the window, damping) of the last windows, oldest first.
    windows: std::collections::VecDeque<(f64, f64)>,
    /// The last steady rate (per iteration).
    r: f64,
    /// No more damping refinement (the error has been below 10⁻³).
    frozen: bool,
}

impl RateEstimate {
    fn start_window(&mut self, c: f64) {
        let target = if c > 0.0 {
            ((WINDOW_TIME / c).round() as usize).clamp(WINDOW_MIN, WINDOW_MAX)
        } else {
            WINDOW_MIN
        };
        if self.len == 0 || target > 2 * self.len || 2 * target < self.len {
            // The time scale changed: windows of another length do not compare.
            self.len = target;
            self.windows.clear();
        }
        self.left = self.len;
        self.c = c;
    }

    /// Records a window's change |Δu|₂ (with |u|₂) and returns the estimated remaining
    /// relative error, or ∞ while the decay is not steady.
    fn end_window(&mut self, d: f64, u: f64) -> f64 {
        self.windows.push_back((d, self.c));
        if self.windows.len() > RATE_WINDOWS + 1 {
            self.windows.pop_front();
        }
        self.r = 0.0;
        if self.windows.len() < RATE_WINDOWS + 1 {
            return f64::INFINITY;
        }
        let w = self.len as f64;
        let ws = &self.windows;
        let h = RATE_WINDOWS / 2;
        let r = (ws[0].0 / d).ln() / (RATE_WINDOWS as f64 * w);
        let r1 = (ws[0].0 / ws[h].0).ln() / (h as f64 * w);
        let r2 = (ws[h].0 / d).ln() / ((RATE_WINDOWS - h) as f64 * w);
        if !(r > 0.0 && (r1 - r2).abs() <= 0.3 * r) {
            return f64::INFINITY;
        }
        self.r = r;
        // Geometric series of the windows still to come.
        let q = (-r * w).exp();
        d * q / (1.0 - q) / u
    }

    /// Critical damping 2ω of the slowest mode, from its decay rate, when it is clearly
    /// overdamped and the decay is in its asymptotic phase (estimated error below
    /// `REFINE_BELOW`, and not yet below 10⁻³).
    fn critical_damping(&mut self, err: f64) -> Option<f64> {
        // Once the error has been below 10⁻³ the windows approach the f32 noise of the forces,
        // where a steady-looking rate can be spurious: the damping found by then is kept.
        if err < 1e-3 {
            self.frozen = true;
        }
        if self.frozen || self.r <= 0.0 || err > REFINE_BELOW {
            return None;
        }
        let (cmin, cmax, csum) = self
            .windows
            .iter()
            .fold((f64::INFINITY, 0.0f64, 0.0f64), |(a, b, s), x| {
                (a.min(x.1), b.max(x.1), s + x.1)
            });
        let cbar = csum / self.windows.len() as f64;
        let r = self.r;
        if cmax > 1.1 * cmin || r >= 0.3 * cbar {
            return None;
        }
        // An overdamped mode decays at r = c/2 − sqrt(c²/4 − ω²), so ω² = r (c − r); 20%
        // above critical keeps it from oscillating when ω is slightly underestimated.
        Some(1.2 * 2.0 * (r * (cbar - r)).sqrt())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bonds::SurfaceCorrection;
    use crate::lattice::{Lattice, PartialVolume};
    use crate::material::Pmb;

    /// The tracked drift is the plain drift (bit for bit), writes x + u, and its motion bound
    /// covers every particle's true displacement (measured in f64) without exceeding the sum of
    /// the per-step maxima by more than its margins.
    #[test]
    fn tracked_drift_matches_the_plain_kicks_and_drift_and_bounds_the_motion() {
        let dx = 0.1;
        let lattice = Lattice::new([37, 5, 3], dx, [0.0; 3]);
        let mk = || {
            PdBody::new(
                lattice.clone(),
                Pmb::paper_ice(3.015 * dx),
                PartialVolume::Off,
                SurfaceCorrection::Off,
            )
        };
        let (mut a, mut b) = (mk(), mk());
        let n = a.len();
        let mut bc = BoundaryGroups::free(n);
        bc.add(Boundary::Velocity([0.3, 0.0, -0.1]), |i| i % 37 == 0);
        bc.add(Boundary::Fixed, |i| i % 37 == 36);
        // Smooth forces and velocities that differ from block to block, one block fast.
        for i in 0..n {
            for k in 0..3 {
                let v = ((i * (k + 3)) as f64 * 0.37).sin() * if i / 16 == 4 { 40.0 } else { 0.5 };
                a.v[k][i] = v as Real;
                b.v[k][i] = v as Real;
                let f = ((i + 7 * k) as f64 * 0.11).cos() * 1e6;
                a.force[k][i] = f as Real;
                b.force[k][i] = f as Real;
            }
        }
        let xref: [Vec<Real>; 3] =
            std::array::from_fn(|k| (0..n).map(|i| lattice.position(i)[k] as Real).collect());
        let mut pos = xref.clone();
        let mut motion = MotionBound::new(n);
        let dt = 1e-4;
        let start: [Vec<f64>; 3] = std::array::from_fn(|_| vec![0.0; n]);
        let mut per_step_max = vec![0.0f64; motion.travel.len()];
        for step in 0..200 {
            let before: [Vec<Real>; 3] = std::array::from_fn(|k| a.u[k].to_vec());
            // Every third step with the previous step's half kick fused in.
            let pending = step % 3 == 1;
            kick_drift_tracked(&mut a, &bc, dt, &xref, &mut pos, &mut motion, pending);
            if pending {
                kick(&mut b, &bc, dt);
            }
            kick_drift(&mut b, &bc, dt);
            for blk in 0..per_step_max.len() {
                let mut m = 0.0f64;
                for i in blk * MOTION_BLOCK..((blk + 1) * MOTION_BLOCK).min(n) {
                    let d2: f64 = (0..3)
                        .map(|k| (a.u[k][i] as f64 - before[k][i] as f64).powi(2))
                        .sum();
                    m = m.max(d2.sqrt());
                }
                per_step_max[blk] += m;
            }
        }
        for k in 0..3 {
            for i in 0..n {
                assert_eq!(a.u[k][i].to_bits(), b.u[k][i].to_bits(), "u[{k}][{i}]");
                assert_eq!(a.v[k][i].to_bits(), b.v[k][i].to_bits(), "v[{k}][{i}]");
                assert_eq!(pos[k][i], xref[k][i] + a.u[k][i], "pos[{k}][{i}]");
            }
        }
        for (blk, &t) in motion.travel.iter().enumerate() {
            let mut moved = 0.0f64;
            for i in blk * MOTION_BLOCK..((blk + 1) * MOTION_BLOCK).min(n) {
                let d2: f64 = (0..3)
                    .map(|k| (a.u[k][i] as f64 - start[k][i]).powi(2))
                    .sum();
                moved = moved.max(d2.sqrt());
            }
            assert!(moved <= t, "block {blk}: moved {moved} m, bound {t} m");
            let tight = per_step_max[blk];
            assert!(
                t <= tight * (1.0 + 1e-4) + 1e-9,
                "block {blk}: bound {t} m against {tight} m of per-step maxima"
            );
        }
    }
}
