//! Structure–ice contact (Eq. 10 between the hull and the ice): the hull as particles or as
//! an exact surface, the crushing cap, hull friction, and the per-block distance bounds that
//! let most of the sheet skip the search.

use super::{CellGrid, ContactParams, StructureModel, BLOCK_MARGIN};
use crate::bonds::{PdBody, Real};
use crate::integrator::{MotionBound, MOTION_BLOCK};
use glam::DVec3;
use rayon::prelude::*;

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
    /// The cells whose particles are measured against the structure: those with a surface
    /// particle in their 27-cell neighbourhood (`grid.occupied_neighbourhood()`), and for the
    /// exact surface every cell that can hold a point within the contact range of any face
    /// ([`StructureParticles::occupy_wall_zone`]).
    occupied: Vec<bool>,
    /// For the exact surface ([`StructureParticles::occupy_wall_zone`]), per cell a lower bound
    /// on |d| at its centre (m, rounded down; NaN where none is known), and `occupied_within`,
    /// a bound on |d| over every occupied cell: an ice particle at p in an unoccupied cell c
    /// cannot reach an occupied cell before it has moved (relative to the structure)
    /// clearance[c] − |p − centre(c)| − occupied_within (d is 1-Lipschitz). That keeps
    /// particles a metre from the hull culled for half a metre of motion rather than for the
    /// few centimetres to their cell's faces. Empty for the particle hull.
    clearance: Vec<Real>,
    occupied_within: f64,
    /// Per ice particle, whether it is held by a fixed edge (`ice.fixed_edges`); empty: none
    /// ([`StructureParticles::set_held`]). A held particle cannot give way, so what the
    /// structure does to it is tallied apart ([`HullPower::held_w`]), not as ice energy.
    held: Vec<bool>,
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
            clearance: Vec::new(),
            occupied_within: f64::INFINITY,
            held: Vec::new(),
        }
    }

    /// Marks the ice particles held by fixed edges (`held[i]`; an empty mask: none).
    pub fn set_held(&mut self, held: Vec<bool>) {
        self.held = held;
    }

    #[inline]
    fn is_held(&self, i: usize) -> bool {
        self.held.get(i).copied().unwrap_or(false)
    }

    /// Marks as occupied the cells that can hold a point within `range` of the exact surface
    /// of `shape` (|d| at the cell's centre ≤ range + the half diagonal; d is 1-Lipschitz),
    /// and those only, for the exact-surface contact, and records each other cell's
    /// clearance. Faces without surface particles (a bow model's aft cut
    /// and deck, which the particle hull leaves open) then repel like the others: without
    /// this, debris catching up with the bow from behind entered the hull through the aft
    /// cut unopposed and met the wall from inside (`tests/regression_open_aft_cut.rs`).
    ///
    /// Blocks of `WALL_BLOCK`³ cells are ruled out first by the distance at their centre
    /// (again by the Lipschitz bound, with a cell of margin): most of a hull's box lies far
    /// inside or outside it. The cells of the other blocks get the same test as before, so the
    /// same cells are occupied (paper 5.1: `icepd check` 5.4 s → 2.0–2.4 s, with the row skip
    /// below, the parallel normals and the fixed edges' pruned search
    /// `sim::least_signed_distance`).
    pub fn occupy_wall_zone(&mut self, shape: &crate::bodies::Shape, range: f64) {
        use crate::bodies::Geometry;
        const WALL_BLOCK: usize = 4;
        // Only the wall zone: the surface particles' neighbourhoods, which the particle hull
        // reads, may reach further from the surface than the contact range, and keeping them
        // would only widen the band of ice measured in vain.
        self.occupied.fill(false);
        let g = &self.grid;
        let [nx, ny, nz] = g.dims;
        let half_diagonal = 0.5 * 3f64.sqrt() * g.cell;
        let reach = range + half_diagonal;
        let centre_of = |ijk: [f64; 3]| {
            DVec3::from_array(std::array::from_fn(|k| {
                g.origin[k] + (ijk[k] + 0.5) * g.cell
            }))
        };
        let nb = [nx, ny, nz].map(|n| n.div_ceil(WALL_BLOCK));
        // Per block: whether it may hold a cell within reach, and |d| at its centre with the
        // centre (for the clearance of its cells when it holds none).
        let blocks: Vec<(bool, f64, DVec3)> = (0..nb[0] * nb[1] * nb[2])
            .into_par_iter()
            .map(|b| {
                let bijk = [b % nb[0], (b / nb[0]) % nb[1], b / (nb[0] * nb[1])];
                // The block's cells' centres span [first, last] per axis.
                let span = |k: usize| {
                    let first = bijk[k] * WALL_BLOCK;
                    let last = (first + WALL_BLOCK).min(g.dims[k]) - 1;
                    (first as f64, last as f64)
                };
                let (mut mid, mut half2) = ([0.0; 3], 0.0);
                for (k, m) in mid.iter_mut().enumerate() {
                    let (a, z) = span(k);
                    *m = 0.5 * (a + z);
                    half2 += (0.5 * (z - a) * g.cell).powi(2);
                }
                let c = centre_of(mid);
                let d = shape.signed_distance(c).abs();
                // A NaN distance keeps the block (its cells are tested one by one).
                let far = d > reach + half2.sqrt() + g.cell;
                (!far, d, c)
            })
            .collect();
        // Along a row of cells, a cell at |d| > reach also rules out the next cells within
        // |d| − reach of it (the same bound). Each cell's clearance is the bound it was ruled
        // out by: its own |d|, the row's last |d| less the distance along the row, or its
        // block's centre |d| less the distance to that centre.
        let mut clearance = vec![Real::NAN; self.occupied.len()];
        self.occupied
            .par_chunks_mut(nx)
            .zip(clearance.par_chunks_mut(nx))
            .enumerate()
            .for_each(|(row, (occ, clear))| {
                let (j, k) = (row % ny, row / ny);
                let mut i = 0;
                while i < nx {
                    let b = i / WALL_BLOCK + nb[0] * (j / WALL_BLOCK + nb[1] * (k / WALL_BLOCK));
                    let (near, block_d, block_c) = blocks[b];
                    if !near {
                        let end = ((i / WALL_BLOCK + 1) * WALL_BLOCK).min(nx);
                        for (m, c) in clear.iter_mut().enumerate().take(end).skip(i) {
                            let at = centre_of([m as f64, j as f64, k as f64]);
                            *c = reach_down(block_d - (at - block_c).length());
                        }
                        i = end;
                        continue;
                    }
                    let d = shape
                        .signed_distance(centre_of([i as f64, j as f64, k as f64]))
                        .abs();
                    occ[i] = d <= reach;
                    // Cells n·cell < d − reach further on are out of reach too.
                    let skip = if d > reach && d.is_finite() {
                        (((d - reach) / g.cell).ceil() as usize).saturating_sub(1)
                    } else {
                        0
                    };
                    for (m, c) in clear.iter_mut().enumerate().skip(i).take(1 + skip) {
                        *c = reach_down(d - (m - i) as f64 * g.cell);
                    }
                    i += 1 + skip;
                }
            });
        self.clearance = clearance;
        // A cell is occupied when |d| ≤ reach at its centre, so |d| ≤ reach + the half
        // diagonal anywhere in it.
        self.occupied_within = reach + half_diagonal;
    }

    /// How far an ice particle at `p` (structure frame) in the unoccupied cell `cell` (the
    /// cell it clamps to, outside the cells) may move relative to the structure before it can
    /// be in an occupied cell or clamp to one, by the cell's clearance (−∞ or NaN where none is
    /// known). Outside the cells, p's nearest point of their box stands for it: that
    /// projection lies in the cell it clamps to and moves no more than p does.
    #[inline]
    fn clearance_room(&self, cell: usize, p: [f64; 3]) -> f64 {
        let Some(&lb) = self.clearance.get(cell) else {
            return f64::NEG_INFINITY;
        };
        let g = &self.grid;
        let ijk = [
            cell % g.dims[0],
            (cell / g.dims[0]) % g.dims[1],
            cell / (g.dims[0] * g.dims[1]),
        ];
        let mut r2 = 0.0;
        for k in 0..3 {
            let lo = g.origin[k];
            let q = p[k].clamp(lo, lo + g.dims[k] as f64 * g.cell);
            let off = q - (lo + (ijk[k] as f64 + 0.5) * g.cell);
            r2 += off * off;
        }
        // NaN where the cell's bound is unknown: the caller's `max` then ignores it.
        lb as f64 - r2.sqrt() - self.occupied_within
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
    structure_ice_power(body, pos, structure, shape, origin, sliding, params).0
}

/// Power the structure–ice contact takes from the ice in one evaluation (W, positive when
/// dissipated), at the ice's velocities relative to the structure that the forces were
/// computed from. The wall force of the exact surface depends on the distance alone; while it
/// grows with depth it stores energy ([`surface_wall_potential`]), past the knee where it
/// stops growing ([`WallKnee`]) pushing further is crushing. Friction and the rebound limit
/// have no potential.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct HullPower {
    /// Crushing: the wall force past its knee (the cap p_c/dx, or its d = 0 value inside the
    /// surface) times the speed the particle moves in, × V (negative where it moves out).
    pub crushing_w: f64,
    /// Coulomb friction: μ|f_n| |v_t| V per sliding particle.
    pub friction_w: f64,
    /// The rebound limit (`contact.exit_speed_m_s`): the wall force it withholds from a
    /// receding particle times its normal speed, × V.
    pub rebound_w: f64,
    /// The structure's power on ice particles held by fixed edges, f·v_structure × V: its
    /// whole share of the load's work there, since such a particle cannot give way (none of it
    /// reaches the ice, and none enters the other tallies or the contact energy).
    pub held_w: f64,
}

impl HullPower {
    /// Adds one particle's power densities (× its volume `vi`): the rebound limit's, crushing's
    /// and friction's for a particle that can move; for one `held` by a fixed edge, the
    /// structure's power on it, f·v_structure (the force density `f` it meets).
    #[allow(clippy::too_many_arguments)]
    #[inline]
    fn tally(
        &mut self,
        held: bool,
        f: DVec3,
        sliding: Sliding,
        rebound: f64,
        crushing: f64,
        friction: f64,
        vi: f64,
    ) {
        if held {
            self.held_w += f.dot(sliding.velocity) * vi;
        } else {
            self.rebound_w += rebound * vi;
            self.crushing_w += crushing * vi;
            self.friction_w += friction * vi;
        }
    }

    fn add(self, o: HullPower) -> HullPower {
        HullPower {
            crushing_w: self.crushing_w + o.crushing_w,
            friction_w: self.friction_w + o.friction_w,
            rebound_w: self.rebound_w + o.rebound_w,
            held_w: self.held_w + o.held_w,
        }
    }
}

/// [`structure_ice_with`], also returning the power crushing, friction and the rebound limit
/// dissipated ([`HullPower`], summed in chunk order).
pub fn structure_ice_power(
    body: &mut PdBody,
    pos: &[Vec<Real>; 3],
    structure: &StructureParticles,
    shape: Option<&crate::bodies::Shape>,
    origin: DVec3,
    sliding: Sliding,
    params: &ContactParams,
) -> ([f64; 3], HullPower) {
    let (load, power, _) =
        structure_ice_recorded(body, pos, structure, shape, origin, sliding, params, false);
    (load, power)
}

/// One ice particle's contact force on the structure, as Eq. 11 sums it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactForce {
    /// The ice particle's index.
    pub particle: u32,
    /// Its force on the structure (N).
    pub force: DVec3,
    /// Where the force acts on the structure, relative to the structure's origin (m): on the
    /// exact surface the point nearest the particle (the normal force's line through the
    /// particle meets the surface there, and hull friction acts there); on a particle hull,
    /// which has no surface point, the ice particle's centre.
    pub point: DVec3,
}

/// [`structure_ice_power`], with `record` also returning each ice particle's force on the
/// structure ([`ContactForce`], in particle order).
#[allow(clippy::too_many_arguments)]
fn structure_ice_recorded(
    body: &mut PdBody,
    pos: &[Vec<Real>; 3],
    structure: &StructureParticles,
    shape: Option<&crate::bodies::Shape>,
    origin: DVec3,
    sliding: Sliding,
    params: &ContactParams,
    record: bool,
) -> ([f64; 3], HullPower, Vec<ContactForce>) {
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
    let knee = WallKnee::new(c_sh, dx, range, cap);
    let exit = params.exit_speed_m_s;
    let grid = &structure.grid;
    let pts = &structure.points;
    let nrm = &structure.normals;
    let occupied = &structure.occupied;
    const CH: usize = 2048;
    let [fx, fy, fz] = body.force.split_mut();
    let partial: Vec<([f64; 3], HullPower, Vec<ContactForce>)> = fx
        .par_chunks_mut(CH)
        .zip(fy.par_chunks_mut(CH))
        .zip(fz.par_chunks_mut(CH))
        .enumerate()
        .map(|(c, ((fx, fy), fz))| {
            let mut load = [0.0f64; 3];
            let mut power = HullPower::default();
            let mut recorded = Vec::new();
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
                let (mut rebound, mut crushing) = (0.0, 0.0);
                let mut point = pv;
                if let Some(shape) = surface {
                    let (d, n) = shape.distance_and_normal(pv);
                    if d < range {
                        point = pv - d * n;
                        let wall = surface_wall_force(c_sh, dx, range, d);
                        let other = DVec3::new(fx[l] as f64, fy[l] as f64, fz[l] as f64);
                        let (held, vn) = exit_limited(wall, n, i, other, vel, sliding, rho, exit);
                        rebound = rebound_power(wall, held, vn, cap);
                        crushing = crushing_power(&knee, d, vn);
                        f = n * held;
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
                    crushing = particle_crushing_power(f, i, vel, sliding, cap);
                }
                let (f, friction) = cap_and_friction(f, i, vel, sliding, cap, mu, rho);
                power.tally(
                    structure.is_held(i),
                    f,
                    sliding,
                    rebound,
                    crushing,
                    friction,
                    vi,
                );
                apply_wall_force(f, vi, [&mut fx[l], &mut fy[l], &mut fz[l]], &mut load);
                if record && f != DVec3::ZERO {
                    recorded.push(ContactForce {
                        particle: i as u32,
                        force: -f * vi,
                        point,
                    });
                }
            }
            (load, power, recorded)
        })
        .collect();
    let mut total = [0.0f64; 3];
    let mut power = HullPower::default();
    let mut recorded = Vec::new();
    for (p, w, r) in partial {
        for k in 0..3 {
            total[k] += p[k];
        }
        power = power.add(w);
        recorded.extend(r);
    }
    (total, power, recorded)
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
    /// Ice particles whose anchor ran out at the last step (placed again: culled anew, or
    /// measured, `evaluated`).
    pub anchored: usize,
    /// What crushing, friction and the rebound limit dissipated at the last step.
    pub power: HullPower,
    /// Set to have the next evaluations record each ice particle's force on the structure
    /// into `recorded` (for the hull panels, `analysis::panels`).
    pub record: bool,
    /// The contact forces of the last evaluation with `record` (empty without).
    pub recorded: Vec<ContactForce>,
}

impl StructureContact {
    pub fn new(n: usize) -> Self {
        StructureContact {
            anchors: vec![UNANCHORED; n],
            keys: vec![f64::NEG_INFINITY; n.div_ceil(MOTION_BLOCK)],
            evaluated: 0,
            blocks_skipped: 0,
            anchored: 0,
            power: HullPower::default(),
            record: false,
            recorded: Vec::new(),
        }
    }

    /// [`structure_ice_with`] for a structure that has run a path of at most `travel` (m)
    /// since t = 0 (a bound growing with time: speed × time for a prescribed motion); the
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
        travel: f64,
        sliding: Sliding,
        params: &ContactParams,
    ) -> [f64; 3] {
        use crate::bodies::Geometry;
        let shape = match (params.structure_model, shape) {
            (StructureModel::Surface, Some(s)) => s,
            _ => {
                self.evaluated = body.len();
                let (load, power, recorded) = structure_ice_recorded(
                    body,
                    pos,
                    structure,
                    shape,
                    origin,
                    sliding,
                    params,
                    self.record,
                );
                self.power = power;
                self.recorded = recorded;
                return load;
            }
        };
        if self.anchors.len() != body.len() {
            let record = self.record;
            *self = StructureContact::new(body.len());
            self.record = record;
        }
        let record = self.record;
        let motion = motion.filter(|m| m.travel.len() == self.keys.len());
        let mu = params.friction;
        let rho = body.pmb.density;
        let dx = body.lattice.dx;
        let c_sh = params.stiffness_factor * body.micro_modulus;
        let range = 2.0 * params.radius_factor * dx;
        let vi = body.lattice.volume();
        let cap = params.crushing_pressure_pa / dx;
        let knee = WallKnee::new(c_sh, dx, range, cap);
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
        let vel = &body.v;
        let [fx, fy, fz] = body.force.split_mut();
        // Per chunk: load, particles evaluated, blocks skipped, particles anchored, power,
        // recorded forces.
        type Chunk = ([f64; 3], usize, usize, usize, HullPower, Vec<ContactForce>);
        let partial: Vec<Chunk> = fx
            .par_chunks_mut(CH)
            .zip(fy.par_chunks_mut(CH))
            .zip(fz.par_chunks_mut(CH))
            .zip(self.anchors.par_chunks_mut(CH))
            .zip(self.keys.par_chunks_mut(CH / MOTION_BLOCK))
            .enumerate()
            .map(|(c, ((((fx, fy), fz), anchors), keys))| {
                let mut load = [0.0f64; 3];
                let mut power = HullPower::default();
                let mut recorded = Vec::new();
                let (mut evaluated, mut skipped, mut anchored) = (0, 0, 0);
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
                        anchored += 1;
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
                        let cell = grid.cell_of(p);
                        if !occupied[cell] {
                            // Culled while it stays in this cell: the distance to its faces (0 in
                            // the border ring outside the cells, which clamps), or while it
                            // cannot reach an occupied one (its clearance).
                            let mut room = f64::INFINITY;
                            for k in 0..3 {
                                let t = (p[k] - grid.origin[k]) / grid.cell;
                                room = if t >= 0.0 && t < grid.dims[k] as f64 {
                                    room.min((t - t.floor()).min(t.floor() + 1.0 - t) * grid.cell)
                                } else {
                                    0.0
                                };
                            }
                            room = room.max(structure.clearance_room(cell, p));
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
                        let (held, vn) = exit_limited(wall, n, i, other, vel, sliding, rho, exit);
                        let (f, friction) =
                            cap_and_friction(n * held, i, vel, sliding, cap, mu, rho);
                        power.tally(
                            structure.is_held(i),
                            f,
                            sliding,
                            rebound_power(wall, held, vn, cap),
                            crushing_power(&knee, d, vn),
                            friction,
                            vi,
                        );
                        apply_wall_force(f, vi, [&mut fx[l], &mut fy[l], &mut fz[l]], &mut load);
                        if record && f != DVec3::ZERO {
                            recorded.push(ContactForce {
                                particle: i as u32,
                                force: -f * vi,
                                point: DVec3::from_array(p) - d * n,
                            });
                        }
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
                (load, evaluated, skipped, anchored, power, recorded)
            })
            .collect();
        let mut total = [0.0f64; 3];
        (self.evaluated, self.blocks_skipped, self.anchored) = (0, 0, 0);
        self.power = HullPower::default();
        self.recorded.clear();
        for (p, e, b, a, w, r) in partial {
            for k in 0..3 {
                total[k] += p[k];
            }
            self.evaluated += e;
            self.blocks_skipped += b;
            self.anchored += a;
            self.power = self.power.add(w);
            self.recorded.extend(r);
        }
        total
    }
}

/// The exact-surface wall force density `wall` on ice particle `i` along the outward normal
/// `n`, limited so that this step never leaves the particle receding from the structure faster
/// than `exit` (m/s, [`ContactParams::exit_speed_m_s`]) along `n`, counting the force density
/// `other` it already has (bonds, gravity, buoyancy). Approaching, or held against the hull
/// by the ice behind it, it meets the full force; what the limit removes is the rebound.
/// Returns the limited force density and the particle's normal speed relative to the
/// structure (positive receding).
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
) -> (f64, f64) {
    let v = DVec3::new(vel[0][i] as f64, vel[1][i] as f64, vel[2][i] as f64) - sliding.velocity;
    let vn = v.dot(n);
    let room = rho * (exit - vn) / sliding.dt - other.dot(n);
    (wall.min(room.max(0.0)), vn)
}

/// Power density of crushing a particle at signed distance `d` moving at normal speed `vn`
/// (positive receding): past the knee the wall force is constant at `top`, and its work on a
/// particle moving in, top·(−vn), is not stored.
#[inline]
fn crushing_power(knee: &WallKnee, d: f64, vn: f64) -> f64 {
    if d < knee.knee {
        -knee.top * vn
    } else {
        0.0
    }
}

/// Power density of crushing against the particle hull: where the sum `f` of its particles'
/// pushes exceeds the cap (`cap` > 0), the force the ice meets is the cap whatever the depth,
/// so its work on a particle moving against it, cap·(−v·f̂), is not stored (as past the exact
/// surface's knee, [`crushing_power`]); negative where the particle moves with it.
#[inline]
fn particle_crushing_power(
    f: DVec3,
    i: usize,
    vel: &crate::bonds::Field3,
    sliding: Sliding,
    cap: f64,
) -> f64 {
    let m = f.length();
    if !(cap > 0.0 && m > cap) {
        return 0.0;
    }
    let v = DVec3::new(vel[0][i] as f64, vel[1][i] as f64, vel[2][i] as f64) - sliding.velocity;
    -cap * v.dot(f / m)
}

/// Power density the rebound limit takes from a particle: the (capped) wall force `wall` has a
/// potential, the force `held` it was limited to does not; the difference, times the normal
/// speed `vn` relative to the structure, is the work withheld per unit time and volume.
#[inline]
fn rebound_power(wall: f64, held: f64, vn: f64, cap: f64) -> f64 {
    let capped = |f: f64| if cap > 0.0 { f.min(cap) } else { f };
    (capped(wall) - capped(held)) * vn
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
/// the structure's sliding, applied to the wall force density `f` on ice particle `i`; returns
/// the force density and the power density friction dissipates, |f_t| |v_t| (W/m³).
#[inline]
fn cap_and_friction(
    mut f: DVec3,
    i: usize,
    vel: &crate::bonds::Field3,
    sliding: Sliding,
    cap: f64,
    mu: f64,
    rho: f64,
) -> (DVec3, f64) {
    let mut dissipated = 0.0;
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
            dissipated = ft * vtn;
        }
    }
    (f, dissipated)
}

/// Where the exact surface's wall force stops growing as a particle is pushed in: the
/// distance `knee` below which it is constant at `top`, the crushing cap `cap` (force density,
/// 0 = none) where the wall reaches it, or else the surface itself (d = 0, inside which the
/// force stays at its d = 0 value).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WallKnee {
    pub knee: f64,
    pub top: f64,
}

impl WallKnee {
    pub fn new(c_sh: f64, dx: f64, range: f64, cap: f64) -> Self {
        let wall0 = surface_wall_force(c_sh, dx, range, 0.0);
        if !(cap > 0.0 && wall0 > cap) {
            return WallKnee {
                knee: 0.0,
                top: wall0,
            };
        }
        // The wall force decreases with d: bisect for wall(d) = cap.
        let (mut lo, mut hi) = (0.0, range);
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if surface_wall_force(c_sh, dx, range, mid) > cap {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        WallKnee {
            knee: 0.5 * (lo + hi),
            top: cap,
        }
    }
}

/// Elastic potential per unit volume (J/m³) of the exact surface's wall force at signed
/// distance `d`: φ(d) = ∫_max(d, knee)^R wall(s) ds ([`WallKnee`]). Beyond the knee the force
/// no longer grows with depth: pushing a particle further is crushing it against the
/// structure (at p_c with the cap), tallied as work ([`HullPower::crushing_w`]), not stored.
pub fn surface_wall_potential(c_sh: f64, dx: f64, range: f64, knee: &WallKnee, d: f64) -> f64 {
    if d >= range {
        return 0.0;
    }
    let k = c_sh * dx * 2.0 * std::f64::consts::PI;
    let (r, s) = (range, d.max(knee.knee));
    k * (r * r * r / 12.0 - r * r * s / 6.0 + s * s * s / 6.0 - s.powi(4) / (12.0 * r))
}

/// Elastic energy the exact-surface contact holds (J): Σ φ(d_i) V_i over the ice particles
/// within its range that can move ([`surface_wall_potential`]; held ones are the boundary's,
/// [`HullPower::held_w`]), at the current positions `pos` and the
/// structure's `origin`. Crushing, friction and the rebound limit are work, not potential
/// ([`HullPower`]). None for the surface-particle wall, whose force is not a gradient.
pub fn structure_contact_energy(
    body: &PdBody,
    pos: &[Vec<Real>; 3],
    structure: &StructureParticles,
    shape: Option<&crate::bodies::Shape>,
    origin: DVec3,
    params: &ContactParams,
) -> Option<f64> {
    use crate::bodies::Geometry;
    let shape = match (params.structure_model, shape) {
        (StructureModel::Surface, Some(s)) => s,
        _ => return None,
    };
    let dx = body.lattice.dx;
    let c_sh = params.stiffness_factor * body.micro_modulus;
    let range = 2.0 * params.radius_factor * dx;
    let knee = WallKnee::new(c_sh, dx, range, params.crushing_pressure_pa / dx);
    let grid = &structure.grid;
    const CH: usize = 4096;
    let parts: Vec<f64> = (0..body.len().div_ceil(CH))
        .into_par_iter()
        .map(|c| {
            let mut u = 0.0;
            for i in c * CH..((c + 1) * CH).min(body.len()) {
                let p = [
                    pos[0][i] as f64 - origin.x,
                    pos[1][i] as f64 - origin.y,
                    pos[2][i] as f64 - origin.z,
                ];
                if !grid.near(p, range)
                    || !structure.occupied[grid.cell_of(p)]
                    || structure.is_held(i)
                {
                    continue;
                }
                let (d, _) = shape.distance_and_normal(DVec3::from_array(p));
                u += surface_wall_potential(c_sh, dx, range, &knee, d);
            }
            u
        })
        .collect();
    Some(parts.iter().sum::<f64>() * body.lattice.volume())
}

#[cfg(test)]
mod wall_zone_tests {
    use super::*;
    use crate::bodies::{
        Cone, ConeConfig, Geometry, Shape, ShipBow, ShipBowConfig, Sphere, SphereConfig,
        VerticalCylinder, VerticalCylinderConfig,
    };

    /// The block-culled wall zone occupies exactly the cells that testing every cell does, for
    /// each kind of shape (the paper's bow at two contact ranges: its box has 10⁵–10⁶ cells),
    /// every surface particle's cell among them; each other cell's clearance is a lower bound
    /// on |d| at its centre, and the bound over the occupied cells holds.
    #[test]
    fn block_culling_occupies_the_cells_the_test_of_every_cell_does() {
        let shapes = [
            (
                Shape::ShipBow(ShipBow::new(&ShipBowConfig::paper()).unwrap()),
                0.25,
            ),
            (
                Shape::ShipBow(ShipBow::new(&ShipBowConfig::paper()).unwrap()),
                0.5,
            ),
            (
                Shape::VerticalCylinder(
                    VerticalCylinder::new(&VerticalCylinderConfig {
                        radius_m: 1.0,
                        height_m: 3.0,
                        waterline_z_m: None,
                    })
                    .unwrap(),
                ),
                0.125,
            ),
            (
                Shape::Cone(
                    Cone::new(&ConeConfig {
                        base_radius_m: 3.0,
                        top_radius_m: 0.5,
                        height_m: 4.0,
                        waterline_z_m: 1.5,
                    })
                    .unwrap(),
                ),
                0.125,
            ),
            (
                Shape::Sphere(Sphere::new(&SphereConfig { radius_m: 2.0 }).unwrap()),
                0.125,
            ),
        ];
        for (shape, range) in shapes {
            let spacing = 0.5 * range;
            let pts = shape.surface_points(spacing);
            let nrm: Vec<DVec3> = pts.iter().map(|p| shape.outward_normal(*p)).collect();
            let mut sp = StructureParticles::new(pts, nrm, spacing * spacing * range, range);
            let before = sp.occupied.clone();
            sp.occupy_wall_zone(&shape, range);
            let g = &sp.grid;
            let [nx, ny, _] = g.dims;
            let reach = range + 0.5 * 3f64.sqrt() * g.cell;
            let distance: Vec<f64> = (0..before.len())
                .map(|c| {
                    let ijk = [c % nx, (c / nx) % ny, c / (nx * ny)];
                    let centre = DVec3::from_array(std::array::from_fn(|k| {
                        g.origin[k] + (ijk[k] as f64 + 0.5) * g.cell
                    }));
                    shape.signed_distance(centre).abs()
                })
                .collect();
            let every: Vec<bool> = distance.iter().map(|d| *d <= reach).collect();
            let added = every
                .iter()
                .zip(&before)
                .filter(|(e, b)| **e && !**b)
                .count();
            for (c, d) in distance.iter().enumerate() {
                // The cells of the surface particles are in the zone.
                let has_particle = g.start[c + 1] > g.start[c];
                assert!(
                    !has_particle || every[c],
                    "cell {c} holds a particle, |d| {d}"
                );
                if every[c] {
                    assert!(d + 0.5 * 3f64.sqrt() * g.cell <= sp.occupied_within + 1e-12);
                } else {
                    let lb = sp.clearance[c] as f64;
                    assert!(lb <= *d, "cell {c}: clearance {lb} above |d| {d}");
                }
            }
            // The clearance is of use: over the unoccupied cells it averages more than half
            // their mean |d|.
            let (mut lb_sum, mut d_sum) = (0.0, 0.0);
            for (c, d) in distance.iter().enumerate().filter(|(c, _)| !every[*c]) {
                lb_sum += (sp.clearance[c] as f64).max(0.0);
                d_sum += d;
            }
            assert!(lb_sum > 0.5 * d_sum, "{lb_sum} against {d_sum}");
            println!(
                "{:?}-like shape, range {range} m: {} cells, {added} added to the wall zone",
                g.dims,
                every.len()
            );
            // The bow's aft cut and deck have no surface particles: the zone must add their
            // cells (the test must exercise it); a sphere's particles cover it whole.
            if matches!(shape, Shape::ShipBow(_)) {
                assert!(added > 0, "the wall zone must add the aft cut's cells");
            }
            let differ = every.iter().zip(&sp.occupied).position(|(a, b)| a != b);
            assert_eq!(
                differ, None,
                "cell {differ:?} differs from the test of every cell"
            );
        }
    }
}
