//! Short-range contact forces (Eq. 10) between a rigid structure and the ice, and between ice
//! particles that are not bonded, with cell lists.
//!
//! Eq. 10 as printed, f = (y_j − y_k)/|y_j − y_k| · min{0, c_sh(|y_j − y_k|/(2 r_sh) − 1)}, points
//! from j towards k, i.e. it would attract; Silling (2000) and Madenci & Oterkus (2014) define
//! it as a repulsion. icepd uses the repulsive form: the force density on j is
//! c_sh (1 − r/(2 r_sh)) (y_j − y_k)/r for r < 2 r_sh, in N/m⁶ like a bond force density, so the
//! force in newtons between two particles is f · V_j · V_k (docs/model.md). Between the hull
//! and the ice the force acts along the hull's outward normal (see `StructureParticles`).

use crate::bonds::{PdBody, Real};
use crate::integrator::{MotionBound, MOTION_BLOCK};
use glam::DVec3;
use rayon::prelude::*;

mod state;

/// Contact parameters: c_sh = `stiffness_factor`·c and r_sh = `radius_factor`·dx.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ContactParams {
    /// c_sh / c (paper: 5).
    pub stiffness_factor: f64,
    /// r_sh / dx (paper: 0.5).
    pub radius_factor: f64,
    /// Contact between ice particles that are not bonded (fragments colliding and stacking).
    pub ice_ice: bool,
    /// Cell-list skin for ice–ice contact, as a fraction of dx.
    pub skin_factor: f64,
    /// Crushing pressure p_c (Pa): the structure–ice contact force on one ice particle is
    /// capped at p_c·dx², the pressure its face can carry before the ice crushes (a sub-lattice
    /// crushing model, docs/model.md). 0 = no cap (Eq. 10 as published).
    pub crushing_pressure_pa: f64,
    /// Coulomb friction coefficient μ between structure and ice (0 = frictionless, Eq. 10 as
    /// published; Table 4 gives 0.15 for Lindqvist's formula).
    pub friction: f64,
    /// How the structure repels the ice: its surface particles (the paper) or its exact
    /// surface (the continuum limit of the same wall, a conservative force field).
    pub structure_model: StructureModel,
    /// Exact surface only: the wall pushes an ice particle away no faster than this speed
    /// relative to the structure (m/s), a rebound limit (ice on steel rebounds little). The
    /// wall zone stores F₀R/2 ≈ 2.4·10⁵ J/kg at d = 0 (at any dx); ice compacted into it and
    /// released would leave at ~700 m/s, ~1,400 m/s from inside (the blow-ups of
    /// `tests/regression_hull_expulsion.rs`). Approach and static support are unchanged.
    /// Not written to resolved scenarios while at its default.
    #[serde(skip_serializing_if = "is_default_exit_speed")]
    pub exit_speed_m_s: f64,
}

/// Default of [`ContactParams::exit_speed_m_s`] (m/s).
pub const DEFAULT_EXIT_SPEED_M_S: f64 = 1.0;

fn is_default_exit_speed(v: &f64) -> bool {
    *v == DEFAULT_EXIT_SPEED_M_S
}

/// The structure side of structure–ice contact.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum StructureModel {
    /// Surface particles at spacing s, each of volume s²·dx, repelling along the hull's
    /// outward normal with Eq. 10's magnitude c_sh (1 − r/(2 r_sh)) summed over the particles
    /// within 2 r_sh. Not a conservative field: the magnitude depends on the distance to the
    /// nearest particles, the direction on the surface, so a particle moving along the hull
    /// into deep overlap gains energy no one paid for (`tests/regression_hull_energy.rs`).
    Particles,
    /// The exact signed distance d to the surface: force density c_sh·dx·2π(R²/6 − d²/2 +
    /// d³/(3R)) along the outward normal for 0 ≤ d < R = 2 r_sh (the particle wall's sum in
    /// the limit of a fine spacing), constant at its d = 0 value inside. A function of d alone
    /// along ∇d: conservative, no sampling ripple, no surface particles to loop over.
    #[default]
    Surface,
}

impl Default for ContactParams {
    fn default() -> Self {
        ContactParams {
            stiffness_factor: 5.0,
            radius_factor: 0.5,
            ice_ice: true,
            skin_factor: 0.25,
            crushing_pressure_pa: 0.0,
            friction: 0.0,
            structure_model: StructureModel::Surface,
            exit_speed_m_s: DEFAULT_EXIT_SPEED_M_S,
        }
    }
}

/// Most contact partners one particle is assumed to have when the contact stiffness enters the
/// stable time step: a wall of structure particles at spacing ≤ dx touches at most 4–5, and
/// close-packed fragments add a few more.
pub const CONTACT_PARTNERS_FOR_DT: f64 = 8.0;

/// Contact stiffness per particle for the stable time step (N/m⁴): partners · c_sh · V / (2 r_sh).
pub fn contact_stiffness(c: f64, dx: f64, p: &ContactParams) -> f64 {
    let c_sh = p.stiffness_factor * c;
    let r_sh = p.radius_factor * dx;
    CONTACT_PARTNERS_FOR_DT * c_sh * dx * dx * dx / (2.0 * r_sh)
}

/// Range of the ice–ice contact (m): Eq. 10's R = 2 r_sh, but never beyond dx (1 − s0c), the
/// distance at which a lattice nearest-neighbour bond fails in compression. With R = dx (the
/// paper's r_sh = dx/2) a nearest-neighbour pair whose bond broke at s = −s0c would be handed
/// to a contact already compressed by s0c·dx, 5× stiffer than the bond (c_sh/R against
/// c/|ξ|): its force jumps fivefold at failure and the pair is pushed apart with energy no
/// one paid for (25× with c_sh = 25c, which blew a sheet apart: `tests/regression_contact_jump.rs`).
/// From dx (1 − s0c) down the contact starts at zero force where the bond stopped, so failure
/// only releases energy. LAMMPS' `pair peri/pmb` does the same with its 0.9 |ξ|. A longer
/// range would also make broken bonds at rest in the lattice repel each other. With s0c ≥ 1
/// no bond can fail in compression (s ≥ −1), and R stays 2 r_sh.
pub fn ice_ice_range(params: &ContactParams, dx: f64, s0_compression: f64) -> f64 {
    let range = 2.0 * params.radius_factor * dx;
    if s0_compression < 1.0 {
        range.min(dx * (1.0 - s0_compression))
    } else {
        range
    }
}

/// A uniform grid of cells over a set of points, stored as CSR (cell → point indices), points
/// sorted by cell with ties in index order so iteration is deterministic.
#[derive(Clone, Debug, Default)]
pub struct CellGrid {
    pub origin: [f64; 3],
    pub cell: f64,
    pub dims: [usize; 3],
    pub start: Vec<u32>,
    pub ids: Vec<u32>,
}

/// Bounding box of the finite coordinates of `n` points (per axis; ±∞ where none is finite).
fn finite_bounds(n: usize, point: &impl Fn(usize) -> [f64; 3]) -> ([f64; 3], [f64; 3]) {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for i in 0..n {
        let p = point(i);
        for k in 0..3 {
            if p[k].is_finite() {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
    }
    (lo, hi)
}

impl CellGrid {
    /// Bins `points` (given by an accessor) into cells of size `cell`; the grid covers their
    /// bounding box, capped at `max_cells` cells per axis (points outside clamp to the border).
    pub fn build(n: usize, point: impl Fn(usize) -> [f64; 3], cell: f64, max_cells: usize) -> Self {
        let (lo, hi) = finite_bounds(n, &point);
        if n == 0 || !lo[0].is_finite() {
            return CellGrid {
                origin: [0.0; 3],
                cell,
                dims: [1, 1, 1],
                start: vec![0, 0],
                ids: vec![],
            };
        }
        let mut dims = [1usize; 3];
        for k in 0..3 {
            dims[k] = (((hi[k] - lo[k]) / cell).floor() as usize + 1).clamp(1, max_cells);
        }
        Self::fill(n, point, cell, lo, dims)
    }

    /// Bins the points into the grid of `dims` cells of size `cell` from `origin` (points
    /// outside clamp to the border cells).
    fn fill(
        n: usize,
        point: impl Fn(usize) -> [f64; 3],
        cell: f64,
        origin: [f64; 3],
        dims: [usize; 3],
    ) -> Self {
        let mut g = CellGrid {
            origin,
            cell,
            dims,
            start: vec![0; dims[0] * dims[1] * dims[2] + 1],
            ids: vec![0; n],
        };
        let keys: Vec<u32> = (0..n).map(|i| g.cell_of(point(i)) as u32).collect();
        for &k in &keys {
            g.start[k as usize + 1] += 1;
        }
        for c in 0..g.start.len() - 1 {
            g.start[c + 1] += g.start[c];
        }
        let mut fill = g.start.clone();
        for (i, &k) in keys.iter().enumerate() {
            g.ids[fill[k as usize] as usize] = i as u32;
            fill[k as usize] += 1;
        }
        g
    }

    /// Like `build`, with cells enlarged (from `cell` up) until the grid has at most
    /// `max_total` cells, so its memory is bounded whatever the points' spread.
    pub fn build_bounded(
        n: usize,
        point: impl Fn(usize) -> [f64; 3] + Copy,
        cell: f64,
        max_total: usize,
    ) -> Self {
        let (lo, hi) = finite_bounds(n, &point);
        Self::build_in_box(n, point, cell, max_total, lo, hi)
    }

    /// Like `build_bounded`, over the box that holds all but the outermost `trim` fraction of
    /// the points on each side of each axis: a few particles flung far (crushed ice sinking
    /// metres below the sheet) no longer stretch the grid and inflate every cell; they fall
    /// into the border cells, which stays correct (a clamped point's cell is never further
    /// from a neighbour's than its own would be).
    pub fn build_trimmed(
        n: usize,
        point: impl Fn(usize) -> [f64; 3] + Copy + Sync,
        cell: f64,
        max_total: usize,
        trim: f64,
    ) -> Self {
        let (mut lo, mut hi) = finite_bounds(n, &point);
        let k = ((n as f64 * trim) as usize).min(n.saturating_sub(1) / 2);
        if k > 0 {
            for a in 0..3 {
                let mut c: Vec<f64> = (0..n)
                    .into_par_iter()
                    .map(|i| point(i)[a])
                    .filter(|x| x.is_finite())
                    .collect();
                if c.len() > 2 * k {
                    let m = c.len();
                    lo[a] = *c.select_nth_unstable_by(k, f64::total_cmp).1;
                    hi[a] = *c.select_nth_unstable_by(m - 1 - k, f64::total_cmp).1;
                }
            }
        }
        Self::build_in_box(n, point, cell, max_total, lo, hi)
    }

    fn build_in_box(
        n: usize,
        point: impl Fn(usize) -> [f64; 3] + Copy,
        cell: f64,
        max_total: usize,
        lo: [f64; 3],
        hi: [f64; 3],
    ) -> Self {
        if n == 0 || !lo[0].is_finite() {
            return Self::build(n, point, cell, usize::MAX);
        }
        let mut c = cell;
        let cells = |c: f64| -> f64 {
            (0..3)
                .map(|k| ((hi[k] - lo[k]) / c).floor() + 1.0)
                .product::<f64>()
        };
        while cells(c) > max_total as f64 {
            c *= 1.25;
        }
        let mut dims = [1usize; 3];
        for k in 0..3 {
            dims[k] = (((hi[k] - lo[k]) / c).floor() as usize + 1).max(1);
        }
        Self::fill(n, point, c, lo, dims)
    }

    #[inline]
    fn axis(&self, k: usize, x: f64) -> usize {
        let c = ((x - self.origin[k]) / self.cell).floor();
        if c.is_nan() || c < 0.0 {
            0
        } else {
            (c as usize).min(self.dims[k] - 1)
        }
    }

    #[inline]
    pub fn cell_of(&self, p: [f64; 3]) -> usize {
        self.axis(0, p[0]) + self.dims[0] * (self.axis(1, p[1]) + self.dims[1] * self.axis(2, p[2]))
    }

    /// Whether p lies within `margin` of the grid's box.
    #[inline]
    pub fn near(&self, p: [f64; 3], margin: f64) -> bool {
        (0..3).all(|k| {
            p[k] >= self.origin[k] - margin
                && p[k] <= self.origin[k] + self.dims[k] as f64 * self.cell + margin
        })
    }

    /// For each cell, whether any of the 27 cells around it holds a point: one lookup tells
    /// that a query point has no neighbours (most ice particles under a hull's bounding box).
    pub fn occupied_neighbourhood(&self) -> Vec<bool> {
        let [nx, ny, nz] = self.dims;
        let mut occ = vec![false; nx * ny * nz];
        for z in 0..nz {
            for y in 0..ny {
                for x in 0..nx {
                    let c = x + nx * (y + ny * z);
                    if self.start[c + 1] == self.start[c] {
                        continue;
                    }
                    for zz in z.saturating_sub(1)..=(z + 1).min(nz - 1) {
                        for yy in y.saturating_sub(1)..=(y + 1).min(ny - 1) {
                            for xx in x.saturating_sub(1)..=(x + 1).min(nx - 1) {
                                occ[xx + nx * (yy + ny * zz)] = true;
                            }
                        }
                    }
                }
            }
        }
        occ
    }

    /// Calls f(j) for every point in the 27 cells around p.
    #[inline]
    pub fn for_neighbours(&self, p: [f64; 3], mut f: impl FnMut(usize)) {
        self.for_neighbour_slots(p, |slots| {
            for &j in &self.ids[slots] {
                f(j as usize);
            }
        });
    }

    /// Calls f with the ranges of `ids` (one per row of three cells) that hold the points in
    /// the 27 cells around p.
    #[inline]
    pub fn for_neighbour_slots(&self, p: [f64; 3], mut f: impl FnMut(std::ops::Range<usize>)) {
        let c = [self.axis(0, p[0]), self.axis(1, p[1]), self.axis(2, p[2])];
        let r = |k: usize| c[k].saturating_sub(1)..=(c[k] + 1).min(self.dims[k] - 1);
        for z in r(2) {
            for y in r(1) {
                let row = self.dims[0] * (y + self.dims[1] * z);
                let xr = r(0);
                let a = self.start[row + xr.start()] as usize;
                let b = self.start[row + xr.end() + 1] as usize;
                f(a..b);
            }
        }
    }
}

/// A rigid structure discretised as particles (body frame), with its static cell grid.
///
/// Each particle carries the hull's outward normal at its place, and pushes ice along it: a
/// single layer of particles repelling along the pair vector would have no normal force on
/// an ice particle lying in the layer, so ice driven hard enough would pass through the hull.
/// Along the normal, the repulsion of a flat wall grows monotonically up to the wall.
pub struct StructureParticles {
    pub points: Vec<DVec3>,
    /// Outward unit normal of the surface at each particle.
    pub normals: Vec<DVec3>,
    /// Volume attributed to each structure particle (m³): spacing² · dx, a patch of a shell one
    /// ice lattice spacing thick.
    pub volume: f64,
    grid: CellGrid,
    /// `grid.occupied_neighbourhood()`.
    occupied: Vec<bool>,
}

impl StructureParticles {
    pub fn new(points: Vec<DVec3>, normals: Vec<DVec3>, volume: f64, contact_range: f64) -> Self {
        assert_eq!(
            points.len(),
            normals.len(),
            "one normal per structure particle"
        );
        let grid = CellGrid::build(points.len(), |i| points[i].to_array(), contact_range, 4096);
        let occupied = grid.occupied_neighbourhood();
        StructureParticles {
            points,
            normals,
            volume,
            grid,
            occupied,
        }
    }
}

/// Rigid motion of the structure during a step, for friction: its velocity and the step.
#[derive(Clone, Copy, Debug)]
pub struct Sliding {
    pub velocity: DVec3,
    pub dt: f64,
}

/// Adds the structure–ice contact force densities to `body.force` and returns the ice load on
/// the structure (Eq. 11), F = Σ_k Σ_i f_sh(k, i) V_k V_i (N), summed in f64 in a fixed order.
/// `pos` holds the ice particles' current positions; `origin` the structure's position.
///
/// With `params.friction` μ > 0, an ice particle sliding along the structure (tangential
/// velocity v_t relative to it) also feels −μ|f_n| v_t/|v_t|, limited to ρ|v_t|/dt so that one
/// step can stop the sliding but never reverse it (explicit Coulomb friction stays stable).
///
/// Always the surface-particle wall (no shape is given); `structure_ice_with` follows
/// `params.structure_model`.
pub fn structure_ice(
    body: &mut PdBody,
    pos: &[Vec<Real>; 3],
    structure: &StructureParticles,
    origin: DVec3,
    sliding: Sliding,
    params: &ContactParams,
) -> [f64; 3] {
    structure_ice_with(body, pos, structure, None, origin, sliding, params)
}

/// Wall force density (N/m³) of the exact surface on an ice particle at signed distance `d`,
/// for c_sh, the ice spacing dx and the contact range R = 2 r_sh: the continuum limit of
/// Σ_k c_sh (1 − r_k/R)·s²dx over a flat wall of particles at areal density 1/s²,
/// c_sh·dx·2π ∫_d^R (1 − u/R) u du.
pub fn surface_wall_force(c_sh: f64, dx: f64, range: f64, d: f64) -> f64 {
    if d >= range {
        return 0.0;
    }
    let d = d.max(0.0);
    c_sh * dx
        * 2.0
        * std::f64::consts::PI
        * (range * range / 6.0 - 0.5 * d * d + d * d * d / (3.0 * range))
}

/// [`structure_ice`] with the structure model of `params`: `shape` is needed for
/// [`StructureModel::Surface`] (the surface particles then only cull which ice particles are
/// near).
pub fn structure_ice_with(
    body: &mut PdBody,
    pos: &[Vec<Real>; 3],
    structure: &StructureParticles,
    shape: Option<&crate::bodies::Shape>,
    origin: DVec3,
    sliding: Sliding,
    params: &ContactParams,
) -> [f64; 3] {
    use crate::bodies::Geometry;
    let surface = match params.structure_model {
        StructureModel::Surface => shape,
        StructureModel::Particles => None,
    };
    let mu = params.friction;
    let rho = body.pmb.density;
    let vel = &body.v;
    let dx = body.lattice.dx;
    let c_sh = params.stiffness_factor * body.micro_modulus;
    let range = 2.0 * params.radius_factor * dx;
    let vk = structure.volume;
    let vi = body.lattice.volume();
    // Force density cap: p_c · dx² / V_i.
    let cap = params.crushing_pressure_pa / dx;
    let exit = params.exit_speed_m_s;
    let grid = &structure.grid;
    let pts = &structure.points;
    let nrm = &structure.normals;
    let occupied = &structure.occupied;
    const CH: usize = 2048;
    let [fx, fy, fz] = body.force.split_mut();
    let partial: Vec<[f64; 3]> = fx
        .par_chunks_mut(CH)
        .zip(fy.par_chunks_mut(CH))
        .zip(fz.par_chunks_mut(CH))
        .enumerate()
        .map(|(c, ((fx, fy), fz))| {
            let mut load = [0.0f64; 3];
            for l in 0..fx.len() {
                let i = c * CH + l;
                let p = [
                    pos[0][i] as f64 - origin.x,
                    pos[1][i] as f64 - origin.y,
                    pos[2][i] as f64 - origin.z,
                ];
                if !grid.near(p, range) || !occupied[grid.cell_of(p)] {
                    continue;
                }
                let pv = DVec3::from_array(p);
                let mut f = DVec3::ZERO;
                if let Some(shape) = surface {
                    let (d, n) = shape.distance_and_normal(pv);
                    if d < range {
                        let wall = surface_wall_force(c_sh, dx, range, d);
                        let other = DVec3::new(fx[l] as f64, fy[l] as f64, fz[l] as f64);
                        f = n * exit_limited(wall, n, i, other, vel, sliding, rho, exit);
                    }
                } else {
                    grid.for_neighbours(p, |k| {
                        let r = (pv - pts[k]).length();
                        if r < range {
                            // Repulsive Eq. 10 with the magnitude c_sh (1 − r/(2 r_sh)),
                            // directed along the hull's outward normal: force density on the
                            // ice, × V_k.
                            f += nrm[k] * (c_sh * (1.0 - r / range) * vk);
                        }
                    });
                }
                let f = cap_and_friction(f, i, vel, sliding, cap, mu, rho);
                apply_wall_force(f, vi, [&mut fx[l], &mut fy[l], &mut fz[l]], &mut load);
            }
            load
        })
        .collect();
    let mut total = [0.0f64; 3];
    for p in partial {
        for k in 0..3 {
            total[k] += p[k];
        }
    }
    total
}

/// Where one ice particle was last measured against the structure, and how far it may move
/// before it can be within the contact range: while its displacement since then is at most
/// `reach` − (the structure's travel since the start), it is not (reach = the margin found
/// then plus the structure's travel then, so the test needs no time and no square root).
#[derive(Clone, Copy, Debug)]
struct Anchor {
    p: [Real; 3],
    /// Rounded down to the lattice's precision ([`reach_down`]).
    reach: Real,
}

const UNANCHORED: Anchor = Anchor {
    p: [0.0; 3],
    reach: Real::NEG_INFINITY,
};

/// `x` in the lattice's precision, rounded down (an anchor's reach must never grow).
fn reach_down(x: f64) -> Real {
    let r = x as Real;
    if (r as f64) > x {
        r.next_down()
    } else {
        r
    }
}

/// Exact-surface structure–ice contact that measures an ice particle only when it can be in
/// contact: the signed distance is 1-Lipschitz, so a particle found at distance d from the
/// surface stays beyond the range R while its own displacement plus the structure's since then
/// is below d − R. Far particles are bounded by the structure grid's box instead. Skipped
/// particles are exactly those whose force is zero, so the forces and the load are the same
/// numbers as [`structure_ice_with`] (`tests/structure_contact_parity.rs`); the anchors are
/// derived state (a fresh one after a resume gives the same results).
pub struct StructureContact {
    anchors: Vec<Anchor>,
    /// Per block of [`MOTION_BLOCK`] particles: a block whose motion bound plus the
    /// structure's travel is at most its key holds no particle that can have come within
    /// reach of its anchor, and is skipped whole (−∞: look at its particles).
    keys: Vec<f64>,
    /// Ice particles measured against the surface at the last step.
    pub evaluated: usize,
    /// Blocks skipped whole at the last step.
    pub blocks_skipped: usize,
}

/// Margin of the block keys (m): the f32 rounding of positions of tens of metres, of the
/// anchors' test and of the distances that set the keys (a few 10⁻⁶ m).
const BLOCK_MARGIN: f64 = 5e-5;

impl StructureContact {
    pub fn new(n: usize) -> Self {
        StructureContact {
            anchors: vec![UNANCHORED; n],
            keys: vec![f64::NEG_INFINITY; n.div_ceil(MOTION_BLOCK)],
            evaluated: 0,
            blocks_skipped: 0,
        }
    }

    /// [`structure_ice_with`] for a structure moving at `speed` (m/s) at `time`; the
    /// particle-wall model (or no shape) takes the plain path.
    #[allow(clippy::too_many_arguments)]
    pub fn apply(
        &mut self,
        body: &mut PdBody,
        pos: &[Vec<Real>; 3],
        motion: Option<&MotionBound>,
        structure: &StructureParticles,
        shape: Option<&crate::bodies::Shape>,
        origin: DVec3,
        time: f64,
        speed: f64,
        sliding: Sliding,
        params: &ContactParams,
    ) -> [f64; 3] {
        use crate::bodies::Geometry;
        let shape = match (params.structure_model, shape) {
            (StructureModel::Surface, Some(s)) => s,
            _ => {
                self.evaluated = body.len();
                return structure_ice_with(body, pos, structure, shape, origin, sliding, params);
            }
        };
        if self.anchors.len() != body.len() {
            *self = StructureContact::new(body.len());
        }
        let motion = motion.filter(|m| m.travel.len() == self.keys.len());
        let mu = params.friction;
        let rho = body.pmb.density;
        let dx = body.lattice.dx;
        let c_sh = params.stiffness_factor * body.micro_modulus;
        let range = 2.0 * params.radius_factor * dx;
        let vi = body.lattice.volume();
        let cap = params.crushing_pressure_pa / dx;
        let exit = params.exit_speed_m_s;
        // Rounding of f32 positions (~1e-6 m), of the sums below and of the anchors' test in
        // f32 (reach − travel for reaches of tens of metres: ~4e-6 m).
        let slack = 1e-3 * dx + 2e-5;
        let grid = &structure.grid;
        let occupied = &structure.occupied;
        let box_lo = grid.origin;
        let box_hi: [f64; 3] =
            std::array::from_fn(|k| grid.origin[k] + grid.dims[k] as f64 * grid.cell);
        const CH: usize = 2048;
        // The structure's travel since t = 0 (prescribed, constant speed).
        let travel = speed * time;
        let vel = &body.v;
        let [fx, fy, fz] = body.force.split_mut();
        let partial: Vec<([f64; 3], usize, usize)> = fx
            .par_chunks_mut(CH)
            .zip(fy.par_chunks_mut(CH))
            .zip(fz.par_chunks_mut(CH))
            .zip(self.anchors.par_chunks_mut(CH))
            .zip(self.keys.par_chunks_mut(CH / MOTION_BLOCK))
            .enumerate()
            .map(|(c, ((((fx, fy), fz), anchors), keys))| {
                let mut load = [0.0f64; 3];
                let (mut evaluated, mut skipped) = (0, 0);
                let r = c * CH..c * CH + fx.len();
                let (px, py, pz) = (&pos[0][r.clone()], &pos[1][r.clone()], &pos[2][r]);
                let travel_r = travel as Real;
                for (b, key) in keys.iter_mut().enumerate() {
                    let blk = b * MOTION_BLOCK..((b + 1) * MOTION_BLOCK).min(fx.len());
                    let moved = motion.map(|m| m.travel[c * (CH / MOTION_BLOCK) + b]);
                    // The whole block still within its anchors' reach (most far from the
                    // structure): nothing to read.
                    if moved.is_some_and(|m| travel + m <= *key) {
                        skipped += 1;
                        continue;
                    }
                    // Branch-free over the block (the compiler vectorises it), which
                    // particles may have come within range since their anchor.
                    let mut need = [false; MOTION_BLOCK];
                    for (l, a) in anchors[blk.clone()].iter().enumerate() {
                        let l = blk.start + l;
                        let room = a.reach - travel_r;
                        let d = [px[l] - a.p[0], py[l] - a.p[1], pz[l] - a.p[2]];
                        let d2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
                        need[l - blk.start] = !(room > 0.0 && d2 <= room * room);
                    }
                    for l in blk.clone() {
                        if !need[l - blk.start] {
                            continue;
                        }
                        let i = c * CH + l;
                        let a = &mut anchors[l];
                        let q = [pos[0][i], pos[1][i], pos[2][i]];
                        let p = [
                            q[0] as f64 - origin.x,
                            q[1] as f64 - origin.y,
                            q[2] as f64 - origin.z,
                        ];
                        a.p = q;
                        // Outside the grid's box grown by the range: culled until it moves the gap.
                        let mut gap = 0.0f64;
                        for k in 0..3 {
                            gap = gap
                                .max(box_lo[k] - range - p[k])
                                .max(p[k] - box_hi[k] - range);
                        }
                        if gap > 0.0 {
                            a.reach = reach_down(gap - slack + travel);
                            continue;
                        }
                        if !occupied[grid.cell_of(p)] {
                            // Culled while it stays in this cell: the distance to its faces (0 in
                            // the border ring outside the cells, which clamps).
                            let mut room = f64::INFINITY;
                            for k in 0..3 {
                                let t = (p[k] - grid.origin[k]) / grid.cell;
                                room = if t >= 0.0 && t < grid.dims[k] as f64 {
                                    room.min((t - t.floor()).min(t.floor() + 1.0 - t) * grid.cell)
                                } else {
                                    0.0
                                };
                            }
                            a.reach = reach_down(room - slack + travel);
                            continue;
                        }
                        evaluated += 1;
                        let (d, n) = shape.distance_and_normal(DVec3::from_array(p));
                        a.reach = reach_down(d - range - slack + travel);
                        if d >= range {
                            continue;
                        }
                        let wall = surface_wall_force(c_sh, dx, range, d);
                        let other = DVec3::new(fx[l] as f64, fy[l] as f64, fz[l] as f64);
                        let f = n * exit_limited(wall, n, i, other, vel, sliding, rho, exit);
                        let f = cap_and_friction(f, i, vel, sliding, cap, mu, rho);
                        apply_wall_force(f, vi, [&mut fx[l], &mut fy[l], &mut fz[l]], &mut load);
                    }
                    // The block's key: the least room any of its particles has left, in the
                    // units of travel + motion bound (see `keys`).
                    if let Some(m) = moved {
                        let mut room = f64::INFINITY;
                        for (l, a) in anchors[blk.clone()].iter().enumerate() {
                            let l = blk.start + l;
                            let d = [
                                (px[l] - a.p[0]) as f64,
                                (py[l] - a.p[1]) as f64,
                                (pz[l] - a.p[2]) as f64,
                            ];
                            let r =
                                a.reach as f64 - (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
                            if r.is_nan() {
                                room = f64::NEG_INFINITY;
                                break;
                            }
                            room = room.min(r);
                        }
                        *key = room + m - BLOCK_MARGIN;
                    }
                }
                (load, evaluated, skipped)
            })
            .collect();
        let mut total = [0.0f64; 3];
        (self.evaluated, self.blocks_skipped) = (0, 0);
        for (p, e, b) in partial {
            for k in 0..3 {
                total[k] += p[k];
            }
            self.evaluated += e;
            self.blocks_skipped += b;
        }
        total
    }
}

/// The exact-surface wall force density `wall` on ice particle `i` along the outward normal
/// `n`, limited so that this step never leaves the particle receding from the structure faster
/// than `exit` (m/s, [`ContactParams::exit_speed_m_s`]) along `n`, counting the force density
/// `other` it already has (bonds, gravity, buoyancy). Approaching, or held against the hull
/// by the ice behind it, it meets the full force; what the limit removes is the rebound.
#[allow(clippy::too_many_arguments)]
#[inline]
fn exit_limited(
    wall: f64,
    n: DVec3,
    i: usize,
    other: DVec3,
    vel: &crate::bonds::Field3,
    sliding: Sliding,
    rho: f64,
    exit: f64,
) -> f64 {
    let v = DVec3::new(vel[0][i] as f64, vel[1][i] as f64, vel[2][i] as f64) - sliding.velocity;
    let room = rho * (exit - v.dot(n)) / sliding.dt - other.dot(n);
    wall.min(room.max(0.0))
}

/// Adds the wall force density `f` to one ice particle's force and −f·V_i to the load (Eq. 11).
#[inline]
fn apply_wall_force(f: DVec3, vi: f64, force: [&mut Real; 3], load: &mut [f64; 3]) {
    if f != DVec3::ZERO {
        *force[0] += f.x as Real;
        *force[1] += f.y as Real;
        *force[2] += f.z as Real;
        load[0] -= f.x * vi;
        load[1] -= f.y * vi;
        load[2] -= f.z * vi;
    }
}

/// The crushing cap (force density at most `cap`, 0 = none) and Coulomb friction μ against
/// the structure's sliding, applied to the wall force density `f` on ice particle `i`.
#[inline]
fn cap_and_friction(
    mut f: DVec3,
    i: usize,
    vel: &crate::bonds::Field3,
    sliding: Sliding,
    cap: f64,
    mu: f64,
    rho: f64,
) -> DVec3 {
    if cap > 0.0 {
        let m = f.length();
        if m > cap {
            f *= cap / m;
        }
    }
    if mu > 0.0 && f != DVec3::ZERO {
        let fnorm = f.length();
        let nhat = f / fnorm;
        let v = DVec3::new(vel[0][i] as f64, vel[1][i] as f64, vel[2][i] as f64) - sliding.velocity;
        let vt = v - nhat * v.dot(nhat);
        let vtn = vt.length();
        if vtn > 0.0 {
            let ft = (mu * fnorm).min(rho * vtn / sliding.dt);
            f -= vt * (ft / vtn);
        }
    }
    f
}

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
    /// Scratch: each active particle's summed list force and pairs in contact.
    gathered: Vec<([Real; 3], u32)>,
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
    pub fn apply(
        &mut self,
        body: &mut PdBody,
        pos: &[Vec<Real>; 3],
        params: &ContactParams,
        motion: Option<&MotionBound>,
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
        let pair_force = |i: usize, j: usize| -> Option<[Real; 3]> {
            let (a, b) = (at(i), at(j));
            let d = [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
            let r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
            if r2 >= range2 || r2 == 0.0 {
                return None;
            }
            let s = factor(r2);
            Some([d[0] * s, d[1] * s, d[2] * s])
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
                }
                (acc, count)
            })
            .collect_into_vec(&mut self.gathered);
        let mut in_contact = 0usize;
        for (&i, &(acc, count)) in index.active.iter().zip(&self.gathered) {
            let i = i as usize;
            for (k, a) in acc.iter().enumerate() {
                body.force[k][i] += a;
            }
            in_contact += count as usize;
        }
        // The fresh pairs and the fast particles' pairs: few, summed in order.
        let mut forces: Vec<Vec<(u32, u32, [Real; 3])>> = self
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
            let found: Vec<Vec<(u32, u32, [Real; 3])>> = fast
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
        for (i, j, f) in forces.into_iter().flatten() {
            for k in 0..3 {
                body.force[k][i as usize] += f[k];
                body.force[k][j as usize] -= f[k];
            }
        }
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
