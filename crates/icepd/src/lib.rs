#![allow(clippy::needless_range_loop)] // index loops over parallel structure-of-arrays fields
#![allow(clippy::unnecessary_cast)] // `Real` is f32 or f64 (feature `f64`): casts are needed in one build
//! icepd: bond-based peridynamics (PMB) for ice loads on ships and structures in level ice.
//!
//! The library knows nothing of the command line; `icepd-cli` is a thin layer over it.
//! Module map: `lattice` (boxes, indices, stencils) · `material` (PMB micro-modulus, critical
//! stretch) · `bonds` (bond state, damage, the force kernel) · `integrator` (velocity Verlet,
//! stable time step, dynamic relaxation) · `forces` (gravity, buoyancy) · `contact` (short-range
//! forces, cell lists) · `bodies` (rigid structures) · `scenario` (TOML input) · `output` (CSV,
//! VTU/PVD, PNG) · `checkpoint` (resumable run state) · `record` (run.json) · `analysis` (loads, periods, fragments) · `empirical` (Lindqvist).
/// Revision of the physics: bumped whenever a change of the code changes the results of a run
/// of the same scenario (not for speed-ups that leave them bit for bit, nor for new options
/// that are off by default). `summary.json` records it, checkpoints are tied to it (it enters
/// [`scenario::Scenario::physics_hash`]), and a sweep does not take a case computed with
/// another revision as finished (`docs/model.md`, "Physics revisions", lists them).
pub const PHYSICS_REVISION: u32 = 2;

/// What is known to be wrong in the results of an earlier physics revision, for the tables
/// that take such results as they are (`docs/model.md`, "Physics revisions"); None if nothing
/// beyond the change itself is known.
pub fn physics_revision_caveat(revision: u32) -> Option<&'static str> {
    match revision {
        1 => Some(
            "revision 1 could let debris enter an exact-surface bow model through its open aft \
             cut (seen late in 20 s runs of the 5.1 sheet): once that happens its energy budget \
             is not usable (each particle inside books hundreds of kJ or more of contact energy, \
             and the hull's crushing and rebound tallies swing by up to tens of MJ), while its \
             loads are affected only by those single particles",
        ),
        _ => None,
    }
}

pub mod analysis;
pub mod bodies;
pub mod bonds;
pub mod checkpoint;
pub mod contact;
pub mod empirical;
pub mod floes;
pub mod forces;
pub mod integrator;
pub mod lattice;
pub mod material;
pub mod output;
pub mod record;
pub mod scenario;
pub mod sim;
pub mod specimen;
pub mod sweep;
pub mod verify;
