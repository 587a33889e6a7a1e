//! Body forces on floating ice: gravity and buoyancy (Eq. 9), and optional water damping and
//! drag on broken ice.

use crate::bonds::{PdBody, Real};
use rayon::prelude::*;

/// Water and gravity.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Water {
    /// Water density ρ_w (kg/m³).
    pub density: f64,
    /// Gravitational acceleration (m/s²).
    pub gravity: f64,
    /// Linear damping of the velocity of submerged ice relative to still water (1/s); 0 = none
    /// (the paper has none). Scaled by the submerged fraction of each particle.
    pub damping_per_s: f64,
    /// Quadratic drag coefficient C_d of broken ice in still water; 0 = none (the paper has
    /// none). A particle's wetted area is dx² times its fraction of broken bonds, so the intact
    /// sheet feels none and a free particle the drag of a cube, ½ ρ_w C_d dx² |v| v
    /// (`add_water_drag`, docs/model.md).
    pub drag_coefficient: f64,
    /// How the water carries the ice: `eq9` (the paper) or `hydrostatic` ([`Buoyancy`]).
    #[serde(skip_serializing_if = "is_default_buoyancy")]
    pub buoyancy: Buoyancy,
    /// For `hydrostatic`: how often the intact sheet (whose top stays dry) is found again
    /// among the fragments (s of simulated time).
    #[serde(skip_serializing_if = "is_default_sheet_interval")]
    pub sheet_interval_s: f64,
    /// For `hydrostatic`: the water's added mass under the intact sheet, ρ_w L per unit area
    /// for vertical motion only ([`AddedMass`]), with L this factor times the sheet's
    /// characteristic length l = (D/ρ_w g)^¼ (`icepd check` prints both; docs/model.md,
    /// "Added mass of the water"); 0 = none (the paper has none).
    #[serde(skip_serializing_if = "is_zero")]
    pub added_mass_factor: f64,
}

fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

/// The buoyancy model (`water.buoyancy`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Buoyancy {
    /// Eq. 9, per particle: each particle is buoyed by the water its own cell displaces. A sheet
    /// pushed down by more than its freeboard is then fully submerged and its support stops
    /// growing: the foundation of plate theory holds only over the freeboard.
    #[default]
    Eq9,
    /// The intact sheet (the fragment that holds the fixed edges, else the largest) carried
    /// by the water's pressure ρ_w g·depth on its underside, its top dry: the Winkler
    /// foundation k = ρ_w g of Hetényi, Croasdale and Lindqvist at any deflection. Every other
    /// fragment is flooded and buoyed as by Eq. 9, particle by particle (Archimedes' force,
    /// whatever the fragment's orientation).
    Hydrostatic,
}

impl Buoyancy {
    /// The name in scenario files (`water.buoyancy`).
    pub fn name(self) -> &'static str {
        match self {
            Buoyancy::Eq9 => "eq9",
            Buoyancy::Hydrostatic => "hydrostatic",
        }
    }
}

fn is_default_buoyancy(b: &Buoyancy) -> bool {
    *b == Buoyancy::Eq9
}

/// Default of [`Water::sheet_interval_s`].
pub const DEFAULT_SHEET_INTERVAL_S: f64 = 0.02;

fn is_default_sheet_interval(v: &f64) -> bool {
    *v == DEFAULT_SHEET_INTERVAL_S
}

impl Default for Water {
    fn default() -> Self {
        Water {
            density: 1035.0,
            gravity: 9.81,
            damping_per_s: 0.0,
            drag_coefficient: 0.0,
            buoyancy: Buoyancy::Eq9,
            sheet_interval_s: DEFAULT_SHEET_INTERVAL_S,
            added_mass_factor: 0.0,
        }
    }
}

/// Submerged fraction of a particle of size `dx` whose centre is at height `z` above the
/// waterline: l_w / dx with l_w = clamp(dx/2 − z, 0, dx).
#[inline]
pub fn submerged_fraction(z: f64, dx: f64) -> f64 {
    ((0.5 * dx - z) / dx).clamp(0.0, 1.0)
}

/// Net vertical body force density (N/m³) of Eq. 9, continuous form:
/// Δf = −g ρ_i + g ρ_w · l_w/dx. The paper prints the partly submerged case as
/// −gρ_i + gρ_w(l_w/dx − 0.5), which jumps at both ends; with l_w the immersed length the
/// continuous expression is the one above (see docs/model.md).
#[inline]
pub fn gravity_buoyancy(z: f64, dx: f64, rho_ice: f64, water: &Water) -> f64 {
    water.gravity * (-rho_ice + water.density * submerged_fraction(z, dx))
}

/// Depth of the bottom of a floating sheet of thickness `thickness` at equilibrium:
/// buoyancy of the submerged depth d balances the weight, d = h ρ_i/ρ_w.
pub fn floating_draft(thickness: f64, rho_ice: f64, water: &Water) -> f64 {
    thickness * rho_ice / water.density
}

/// Runs `f(first particle, fx, fy, fz)` over chunks of the force components in parallel.
/// Each chunk also reports the power its water forces dissipated; the chunks' reports are
/// summed in chunk order, so the total does not depend on the threads.
fn par_force_chunks_sum(
    force: &mut crate::bonds::Field3,
    f: impl Fn(usize, &mut [Real], &mut [Real], &mut [Real]) -> WaterPower + Send + Sync,
) -> WaterPower {
    const CH: usize = WATER_CHUNK;
    let [fx, fy, fz] = force.split_mut();
    let parts: Vec<WaterPower> = fz
        .par_chunks_mut(CH)
        .zip(fx.par_chunks_mut(CH))
        .zip(fy.par_chunks_mut(CH))
        .enumerate()
        .map(|(c, ((fz, fx), fy))| f(c * CH, fx, fy, fz))
        .collect();
    parts.iter().fold(WaterPower::default(), |a, p| WaterPower {
        drag_w: a.drag_w + p.drag_w,
        damping_w: a.damping_w + p.damping_w,
    })
}

/// Power the water's velocity-dependent forces take from the ice in one evaluation (W,
/// positive when dissipated): Σ −f·v V over the particles, at the velocities the forces were
/// computed from. Gravity and buoyancy have a potential ([`water_potential_energy`]) and are
/// not in it.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WaterPower {
    /// Quadratic drag on broken ice ([`add_water_drag`]).
    pub drag_w: f64,
    /// Linear damping of submerged ice ([`Water::damping_per_s`]).
    pub damping_w: f64,
}

/// Adds gravity, buoyancy and water damping (force densities) to `body.force`.
/// `z_ref` gives each particle's reference height; the current height is z_ref + u_z.
/// The buoyancy is Eq. 9's, or with `faces` (the intact sheet and its wet bottom faces) that
/// of [`Buoyancy::Hydrostatic`].
pub fn add_gravity_buoyancy(
    body: &mut PdBody,
    z_ref: &[Real],
    water: &Water,
    faces: Option<&WaterFaces>,
) {
    add_water_forces(body, z_ref, water, faces, None, 0.0);
}

/// The forces of the water in one pass over the particles: [`add_gravity_buoyancy`], then,
/// with `exposure`, [`add_water_drag`] with that exposure and step `dt`. Each particle gets
/// the same operations in the same order as from the two calls, so the same bits; one pass
/// reads the fields once instead of twice, and each loop is written without branches so that
/// the compiler vectorises it.
pub fn add_water_forces(
    body: &mut PdBody,
    z_ref: &[Real],
    water: &Water,
    faces: Option<&WaterFaces>,
    exposure: Option<&[Real]>,
    dt: f64,
) -> WaterPower {
    water_pass(body, z_ref, water, Some(faces), exposure, dt)
}

/// The one loop of the water's forces: gravity, buoyancy and damping unless `gravity` is
/// None, then the drag with `exposure`; returns the power damping and drag dissipated.
fn water_pass(
    body: &mut PdBody,
    z_ref: &[Real],
    water: &Water,
    gravity: Option<Option<&WaterFaces>>,
    exposure: Option<&[Real]>,
    dt: f64,
) -> WaterPower {
    let dx = body.lattice.dx;
    let rho = body.pmb.density;
    let damp = water.damping_per_s;
    let uz = &body.u[2];
    let vel = &body.v;
    // In Real arithmetic, over contiguous slices: the compiler vectorises it.
    let (g, rw, rhoi) = (water.gravity as Real, water.density as Real, rho as Real);
    let (half, inv_dx) = ((0.5 * dx) as Real, (1.0 / dx) as Real);
    let kdamp = (damp * rho) as Real;
    let drag = exposure.filter(|_| water.drag_coefficient > 0.0);
    let kq = (0.5 * water.density * water.drag_coefficient / dx) as Real;
    let kmax = (rho / dt) as Real;
    let vol = body.lattice.volume();
    par_force_chunks_sum(&mut body.force, |base, fx, fy, fz| {
        let mut power = WaterPower::default();
        let n = fz.len();
        let (zr, uz) = (&z_ref[base..base + n], &uz[base..base + n]);
        match gravity {
            None => {}
            Some(None) => {
                for ((f, z), u) in fz.iter_mut().zip(zr).zip(uz) {
                    let frac = ((half - (z + u)) * inv_dx).clamp(0.0, 1.0);
                    *f += g * (rw * frac - rhoi);
                }
            }
            Some(Some(w)) => {
                let flags = &w.flags[base..base + n];
                for (((f, z), u), &fl) in fz.iter_mut().zip(zr).zip(uz).zip(flags) {
                    *f += hydrostatic_lane((z + u) as f64, dx, rho, water, fl) as Real;
                }
            }
        }
        if kdamp > 0.0 && gravity.is_some() {
            let mut p = 0.0f64;
            for l in 0..n {
                let i = base + l;
                let frac = ((half - (zr[l] + uz[l])) * inv_dx).clamp(0.0, 1.0);
                let k = kdamp * frac;
                let v = [vel[0][i], vel[1][i], vel[2][i]];
                fx[l] -= k * v[0];
                fy[l] -= k * v[1];
                fz[l] -= k * v[2];
                p += (k * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2])) as f64;
            }
            power.damping_w = p * vol;
        }
        if let Some(exposure) = drag {
            let (ex, vx, vy, vz) = (
                &exposure[base..base + n],
                &vel[0][base..base + n],
                &vel[1][base..base + n],
                &vel[2][base..base + n],
            );
            // The power density each lane dissipates, k|v|², kept in a scratch row so that
            // this loop stays as it was (vectorised) and the sum below is a second, cheap one.
            let mut pw = [0.0 as Real; WATER_CHUNK];
            for l in 0..n {
                let w = ex[l];
                let frac = ((half - (zr[l] + uz[l])) * inv_dx).clamp(0.0, 1.0);
                let (vx, vy, vz) = (vx[l], vy[l], vz[l]);
                let speed2 = vx * vx + vy * vy + vz * vz;
                let k = (kq * w * frac * speed2.sqrt()).min(kmax);
                // A particle with no broken bond keeps its force as it is (a select, not a
                // branch: f − 0·v could turn a −0 into +0).
                let dry = w == 0.0;
                fx[l] = if dry { fx[l] } else { fx[l] - k * vx };
                fy[l] = if dry { fy[l] } else { fy[l] - k * vy };
                fz[l] = if dry { fz[l] } else { fz[l] - k * vz };
                pw[l] = if dry { 0.0 } else { k * speed2 };
            }
            // DRAG_LANES independent partial sums: a single running sum would serialise it.
            let mut acc = [0.0 as Real; DRAG_LANES];
            let rows = pw[..n].chunks_exact(DRAG_LANES);
            let tail: f64 = rows.remainder().iter().map(|&x| x as f64).sum();
            for row in rows {
                for (a, x) in acc.iter_mut().zip(row) {
                    *a += x;
                }
            }
            let p = tail + acc.iter().map(|&a| a as f64).sum::<f64>();
            power.drag_w = p * vol;
        }
        power
    })
}

/// Partial sums of the drag's power in [`water_pass`]: one vector of f32 on AVX-512.
const DRAG_LANES: usize = 16;

/// Particles per chunk of the water's pass ([`par_force_chunks_sum`]).
const WATER_CHUNK: usize = 4096;

/// [`hydrostatic_force`] of a particle with [`WaterFaces`] flags `fl`: every case computed and
/// one selected, so that the force loop has no branch.
#[inline(always)]
fn hydrostatic_lane(z: f64, dx: f64, rho_ice: f64, water: &Water, fl: u8) -> f64 {
    let flooded = gravity_buoyancy(z, dx, rho_ice, water);
    let dry = -water.gravity * rho_ice;
    let wet = dry + water.density * water.gravity * (0.5 * dx - z).max(0.0) / dx;
    let sheet = if fl & WET_BOTTOM != 0 { wet } else { dry };
    if fl & IN_SHEET != 0 {
        sheet
    } else {
        flooded
    }
}

/// ∫_z^∞ of the submerged fraction (m): the potential of Eq. 9's buoyancy per unit
/// ρ_w g, zero above the water, (dx/2 − z)²/2dx while the particle goes under, and growing by
/// the depth once it is under.
fn submerged_integral(z: f64, dx: f64) -> f64 {
    let h = 0.5 * dx;
    if z >= h {
        0.0
    } else if z >= h - dx {
        (h - z).powi(2) / (2.0 * dx)
    } else {
        0.5 * dx + (h - dx - z)
    }
}

/// Potential energy (J) of gravity and buoyancy, relative to the reference heights `z_ref`:
/// Σ V (U(z_ref + u_z) − U(z_ref)) over the particles, with U the potential whose force is the
/// one [`add_water_forces`] applies to the particle now (Eq. 9, or with `faces` the hydrostatic
/// sheet's: a wet bottom face the spring ρ_w g ((dx/2 − z)⁺)²/2dx, an interior particle its
/// weight alone). Damping and drag have no potential. A particle that changes law (a fragment
/// leaving the sheet) changes its U: the energy budget counts that jump with the dissipation.
pub fn water_potential_energy(
    body: &PdBody,
    z_ref: &[Real],
    water: &Water,
    faces: Option<&WaterFaces>,
) -> f64 {
    let dx = body.lattice.dx;
    let vol = body.lattice.volume();
    let (g, rw, ri) = (water.gravity, water.density, body.pmb.density);
    let u = |z: f64, fl: Option<u8>| -> f64 {
        let buoy = match fl {
            Some(f) if f & IN_SHEET != 0 => {
                if f & WET_BOTTOM != 0 {
                    (0.5 * dx - z).max(0.0).powi(2) / (2.0 * dx)
                } else {
                    0.0
                }
            }
            _ => submerged_integral(z, dx),
        };
        g * (ri * z + rw * buoy)
    };
    let mut e = 0.0;
    for (i, (&zr, &uz)) in z_ref.iter().zip(&body.u[2]).enumerate() {
        let fl = faces.map(|w| w.flags[i]);
        let (z0, z) = (zr as f64, (zr + uz) as f64);
        e += u(z, fl) - u(z0, fl);
    }
    e * vol
}

/// What [`WaterFaces::find_sheet`] changed: particles that left the intact sheet (a piece
/// broke off) and particles that joined it.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SheetChange {
    pub left: Vec<u32>,
    pub joined: Vec<u32>,
}

/// Which particles belong to the intact sheet and which of them have water under them, for
/// [`Buoyancy::Hydrostatic`], one byte each.
#[derive(Clone, Debug, Default)]
pub struct WaterFaces {
    flags: Vec<u8>,
    /// Broken pairs of the body already taken in.
    seen: usize,
    /// Lattice size (nx, ny): the particle above `i` is `i + nx·ny`.
    nx: usize,
    ny: usize,
    /// Particles held by the boundary: the fragment that holds one is the intact sheet.
    fixed: Vec<usize>,
}

/// No intact bond to the particle below: the bottom face is open.
const BOTTOM_OPEN: u8 = 1;
/// Part of the intact sheet.
const IN_SHEET: u8 = 2;
/// Water under it ([`WaterFaces::wet_bottom`]), kept with the other two so that the force loop
/// reads one byte per particle; set from them whenever the sheet is found.
const WET_BOTTOM: u8 = 4;

impl WaterFaces {
    /// The intact lattice (bottom layer open below), the whole body the intact sheet;
    /// `fixed` lists the particles the boundary holds.
    pub fn new(body: &PdBody, fixed: Vec<usize>) -> Self {
        let l = &body.lattice;
        let layer = l.nx * l.ny;
        let mut flags = vec![IN_SHEET; body.len()];
        flags[..layer].iter_mut().for_each(|f| *f |= BOTTOM_OPEN);
        let mut w = WaterFaces {
            flags,
            seen: 0,
            nx: l.nx,
            ny: l.ny,
            fixed,
        };
        w.take_broken(body);
        w.refresh_wet();
        w
    }

    /// Takes in the bonds broken since the last call: a broken vertical nearest-neighbour bond
    /// opens the bottom face of the upper particle.
    pub fn take_broken(&mut self, body: &PdBody) {
        if self.seen > body.broken_pairs.len() {
            // The body was restored from a checkpoint: start again from its list.
            let mut w = WaterFaces::new(body, std::mem::take(&mut self.fixed));
            // The sheet as the checkpoint left it: no particle leaves it by this search.
            let _ = w.find_sheet(body);
            *self = w;
            return;
        }
        let layer = self.nx * self.ny;
        for &(i, j) in &body.broken_pairs[self.seen..] {
            let (lo, hi) = (i.min(j) as usize, i.max(j) as usize);
            // Same column, one layer up (index arithmetic alone could alias on a lattice
            // narrower than the stencil).
            if hi - lo == layer && hi % self.nx == lo % self.nx {
                // Its WET_BOTTOM stays clear: the bond held it to a particle of its own
                // fragment, the sheet, until find_sheet says otherwise.
                self.flags[hi] |= BOTTOM_OPEN;
            }
        }
        self.seen = body.broken_pairs.len();
    }

    /// Finds the intact sheet again among the fragments (connected components of intact
    /// bonds): the one that holds a fixed particle, else the largest. Returns the particles
    /// that left it and those that joined it, in index order.
    pub fn find_sheet(&mut self, body: &PdBody) -> SheetChange {
        let mut change = SheetChange::default();
        let (id, sizes) = crate::analysis::fragments(body);
        let mut sheet = vec![false; sizes.len()];
        for &p in &self.fixed {
            sheet[id[p] as usize] = true;
        }
        if self.fixed.is_empty() {
            // The largest; the first of equal ones.
            let big = (0..sizes.len()).rev().max_by_key(|&k| sizes[k]);
            if let Some(big) = big {
                sheet[big] = true;
            }
        }
        for (i, (f, &c)) in self.flags.iter_mut().zip(&id).enumerate() {
            let was = *f & IN_SHEET != 0;
            if sheet[c as usize] {
                *f |= IN_SHEET;
                if !was {
                    change.joined.push(i as u32);
                }
            } else {
                *f &= !IN_SHEET;
                if was {
                    change.left.push(i as u32);
                }
            }
        }
        self.refresh_wet();
        change
    }

    /// Sets every particle's WET_BOTTOM flag from the other two.
    fn refresh_wet(&mut self) {
        for i in 0..self.flags.len() {
            if self.wet_bottom(i) {
                self.flags[i] |= WET_BOTTOM;
            } else {
                self.flags[i] &= !WET_BOTTOM;
            }
        }
    }

    /// Forgets what was seen (after the body's state was replaced).
    pub fn reset(&mut self) {
        self.seen = usize::MAX;
    }

    /// Whether particle `i` of the intact sheet has water under it: its bottom face is open
    /// and the particle below is not part of the sheet (a crack inside the sheet stays dry:
    /// the water under the sheet cannot reach it).
    #[inline]
    fn wet_bottom(&self, i: usize) -> bool {
        let layer = self.nx * self.ny;
        self.flags[i] & BOTTOM_OPEN != 0 && (i < layer || self.flags[i - layer] & IN_SHEET == 0)
    }
}

/// The water's added mass under the intact sheet ([`Water::added_mass_factor`]).
///
/// A floating sheet that deflects moves the water under it: for a deflection of wavenumber k
/// on deep water, potential flow gives the pressure −ρ_w ẅ/k on its underside, an added mass
/// ρ_w/k per unit area, and the sheet bends at the scale of its characteristic length l, so
/// ρ_w l ≈ 15 times the ice's own mass for 0.5 m ice. Modelled locally, like the Winkler
/// foundation: every particle of the intact sheet carries its column's share, so its vertical
/// acceleration is f_z/(ρ_i + ρ_a) with ρ_a = ρ_w L/h (h the sheet's thickness). Broken pieces
/// keep only their drag; horizontal motion moves no water.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AddedMass {
    /// L (m): ρ_w L per unit area of sheet.
    pub length: f64,
    /// ρ_a, the added mass per unit volume of the sheet's particles (kg/m³).
    pub density: f64,
    /// ρ_i/(ρ_i + ρ_a), by which a sheet particle's vertical force density is scaled so that
    /// the integrator's f/ρ_i is its acceleration.
    pub force_scale: f64,
}

impl AddedMass {
    /// For a sheet of `thickness` (m), Young's modulus (Pa) and ice density `rho_ice`; None
    /// without added mass.
    pub fn new(water: &Water, thickness: f64, youngs_modulus: f64, rho_ice: f64) -> Option<Self> {
        (water.added_mass_factor > 0.0).then(|| {
            let length =
                water.added_mass_factor * characteristic_length(youngs_modulus, thickness, water);
            let density = water.density * length / thickness;
            AddedMass {
                length,
                density,
                force_scale: rho_ice / (rho_ice + density),
            }
        })
    }

    /// Scales the vertical force density of every particle of the intact sheet by
    /// [`AddedMass::force_scale`]. Call it once all forces of the step are in.
    pub fn apply(&self, body: &mut PdBody, faces: &WaterFaces) {
        let scale = self.force_scale as Real;
        body.force[2]
            .par_chunks_mut(WATER_CHUNK)
            .zip(faces.flags.par_chunks(WATER_CHUNK))
            .for_each(|(fz, fl)| {
                for (f, &fl) in fz.iter_mut().zip(fl) {
                    *f = if fl & IN_SHEET != 0 { *f * scale } else { *f };
                }
            });
    }

    /// The kinetic energy of the added mass the sheet's `change` shed (J): ½ ρ_a V v_z² of
    /// the particles that left it less that of those that joined it. A piece that breaks off
    /// keeps no added mass, so the water's motion under it is lost to the model there.
    pub fn shed_energy(&self, body: &PdBody, change: &SheetChange) -> f64 {
        let m = self.density * body.lattice.volume();
        let k = |ids: &[u32]| -> f64 {
            ids.iter()
                .map(|&i| 0.5 * m * (body.v[2][i as usize] as f64).powi(2))
                .sum()
        };
        k(&change.left) - k(&change.joined)
    }

    /// Kinetic energy of the added mass (J): ½ ρ_a V v_z² over the particles of the sheet.
    pub fn kinetic_energy(&self, body: &PdBody, faces: &WaterFaces) -> f64 {
        let m = self.density * body.lattice.volume();
        body.v[2]
            .iter()
            .zip(&faces.flags)
            .filter(|(_, &fl)| fl & IN_SHEET != 0)
            .map(|(&v, _)| 0.5 * m * (v as f64).powi(2))
            .sum()
    }
}

/// The sheet's characteristic length l = (D/(ρ_w g))^¼ (m), D = E h³/(12 (1 − ν²)) with the
/// bond-based ν = 1/4: the length over which a floating sheet bends (Hetényi).
pub fn characteristic_length(youngs_modulus: f64, thickness: f64, water: &Water) -> f64 {
    let d = youngs_modulus * thickness.powi(3) / (12.0 * (1.0 - 0.0625));
    (d / (water.density * water.gravity)).powf(0.25)
}

/// Net vertical force density (N/m³) on one particle of size `dx` centred at height `z` under
/// [`Buoyancy::Hydrostatic`]: in the intact sheet, −g ρ_i plus the pressure ρ_w g·depth/dx on
/// its bottom face when water is under it (depth of the face below the waterline, ≥ 0);
/// elsewhere Eq. 9's [`gravity_buoyancy`].
#[inline]
pub fn hydrostatic_force(z: f64, dx: f64, rho_ice: f64, water: &Water, sheet: Option<bool>) -> f64 {
    let fl = match sheet {
        None => 0,
        Some(false) => IN_SHEET,
        Some(true) => IN_SHEET | WET_BOTTOM,
    };
    hydrostatic_lane(z, dx, rho_ice, water, fl)
}

/// Adds the quadratic drag of still water on broken ice (force densities) to `body.force`.
///
/// f = −(½ ρ_w C_d A/V)·w·|v| v with A/V = 1/dx, `exposure` w ∈ [0, 1] the particle's fraction
/// of broken bonds (its wetted share of a cube's face) and w scaled by the submerged fraction.
/// The drag is limited to what stops the particle in one step (|Δv| ≤ |v|), so it can never
/// reverse a velocity, however fast a particle is ejected.
pub fn add_water_drag(
    body: &mut PdBody,
    z_ref: &[Real],
    water: &Water,
    exposure: &[Real],
    dt: f64,
) -> WaterPower {
    water_pass(body, z_ref, water, None, Some(exposure), dt)
}

/// Per-particle share of broken bonds, kept up to date from the body's broken-bond list: the
/// exposure of `add_water_drag`. Rebuilt exactly from that list after a checkpoint is read.
#[derive(Clone, Debug, Default)]
pub struct Exposure {
    total: Vec<u16>,
    lost: Vec<u16>,
    seen: usize,
    /// Fraction of each particle's bonds that are broken.
    pub share: Vec<Real>,
}

impl Exposure {
    pub fn new(body: &PdBody) -> Self {
        let n = body.len();
        let mut total = vec![0u16; n];
        body.for_each_bond(|_, i, j| {
            total[i] += 1;
            total[j] += 1;
        });
        let mut e = Exposure {
            total,
            lost: vec![0; n],
            seen: 0,
            share: vec![0.0; n],
        };
        e.update(body);
        e
    }

    /// Takes in the bonds broken since the last call.
    pub fn update(&mut self, body: &PdBody) {
        if self.seen > body.broken_pairs.len() {
            // The body was restored from a checkpoint: start again from its list.
            self.lost.iter_mut().for_each(|l| *l = 0);
            self.share.iter_mut().for_each(|s| *s = 0.0);
            self.seen = 0;
        }
        for &(i, j) in &body.broken_pairs[self.seen..] {
            for p in [i as usize, j as usize] {
                self.lost[p] += 1;
                self.share[p] = self.lost[p] as Real / self.total[p].max(1) as Real;
            }
        }
        self.seen = body.broken_pairs.len();
    }

    /// Forgets what was seen (after the body's state was replaced).
    pub fn reset(&mut self) {
        self.seen = usize::MAX;
    }
}

#[cfg(test)]
mod tests {

    #[test]
    fn a_buoyancy_models_name_is_its_scenario_value() {
        for b in [Buoyancy::Eq9, Buoyancy::Hydrostatic] {
            assert_eq!(
                serde_json::to_string(&b).unwrap(),
                format!("\"{}\"", b.name())
            );
        }
    }

    use super::*;

    #[test]
    fn eq9_cases_and_continuity() {
        let w = Water::default();
        let (dx, rho) = (0.125, 920.0);
        // Fully submerged and fully emerged cases of Eq. 9.
        assert!((gravity_buoyancy(-1.0, dx, rho, &w) - 9.81 * (1035.0 - 920.0)).abs() < 1e-9);
        assert!((gravity_buoyancy(1.0, dx, rho, &w) + 9.81 * 920.0).abs() < 1e-9);
        // Continuous at both transitions.
        for z in [-0.5 * dx, 0.5 * dx] {
            let a = gravity_buoyancy(z - 1e-9, dx, rho, &w);
            let b = gravity_buoyancy(z + 1e-9, dx, rho, &w);
            assert!((a - b).abs() < 1e-3, "jump at z = {z}: {a} vs {b}");
        }
        // Half submerged at the waterline.
        assert!((submerged_fraction(0.0, dx) - 0.5).abs() < 1e-12);
    }

    #[test]
    fn column_of_layers_floats_at_archimedes_draft() {
        // A column of 4 cells placed with its bottom at −d (d = hρ_i/ρ_w) has zero net force.
        let w = Water::default();
        let (dx, rho, n) = (0.125, 920.0, 4);
        let h = n as f64 * dx;
        let d = floating_draft(h, rho, &w);
        let net: f64 = (0..n)
            .map(|k| gravity_buoyancy(-d + (k as f64 + 0.5) * dx, dx, rho, &w))
            .sum();
        assert!(net.abs() < 1e-9 * 9.81 * rho, "net {net}");
    }

    /// Net force per unit area (Pa) of a column of `n` cells with its bottom at depth `d`,
    /// under the hydrostatic model, in the intact sheet or a flooded fragment.
    fn column_pressure(d: f64, n: usize, dx: f64, rho: f64, w: &Water, sheet: bool) -> f64 {
        (0..n)
            .map(|k| {
                let z = -d + (k as f64 + 0.5) * dx;
                hydrostatic_force(z, dx, rho, w, sheet.then_some(k == 0)) * dx
            })
            .sum()
    }

    #[test]
    fn hydrostatic_fragment_is_eq9() {
        let w = Water::default();
        let (dx, rho) = (0.125, 920.0);
        for k in -40..=40 {
            let z = k as f64 * 0.01;
            let a = hydrostatic_force(z, dx, rho, &w, None);
            assert_eq!(a, gravity_buoyancy(z, dx, rho, &w), "z {z}");
        }
    }

    #[test]
    fn hydrostatic_dry_sheet_is_a_winkler_foundation() {
        // Archimedes' draft is the equilibrium of both; pushed down by w the dry-topped column
        // is pushed back by ρ_w g w at any w (Winkler), the flooded one by at most its
        // submerged weight (ρ_w − ρ_i) g h once its top is under water.
        let w = Water::default();
        let (dx, rho, n) = (0.125, 920.0, 4);
        let h = n as f64 * dx;
        let d = floating_draft(h, rho, &w);
        let k = w.density * w.gravity;
        for dry in [true, false] {
            let p0 = column_pressure(d, n, dx, rho, &w, dry);
            assert!(p0.abs() < 1e-9 * k, "equilibrium {p0}");
        }
        for sink in [0.01, 0.05, 0.2, 1.0] {
            let dry = column_pressure(d + sink, n, dx, rho, &w, true);
            assert!((dry - k * sink).abs() < 1e-9 * k, "dry, {sink} m: {dry}");
            let wet = column_pressure(d + sink, n, dx, rho, &w, false);
            let freeboard = h - d;
            let expect = k * sink.min(freeboard);
            assert!(
                (wet - expect).abs() < 1e-9 * k,
                "wet, {sink} m: {wet} vs {expect}"
            );
        }
        // Eq. 9's column saturates the same way as the flooded one.
        let eq9: f64 = (0..n)
            .map(|j| gravity_buoyancy(-(d + 0.2) + (j as f64 + 0.5) * dx, dx, rho, &w) * dx)
            .sum();
        assert!((eq9 - k * (h - d)).abs() < 1e-6 * k, "Eq. 9 column {eq9}");
    }
}
