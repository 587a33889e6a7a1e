//! Empirical ice-resistance formulas.
//!
//! * [`lindqvist`] — Lindqvist (1989) level-ice resistance, Eqs. 12–16 of Xue et al. (2019),
//!   the formula the peridynamic loads of Table 5 are compared with.

pub mod lindqvist;
pub use lindqvist::*;
