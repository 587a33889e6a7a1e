//! Empirical ice-resistance formulas.
//!
//! * [`lindqvist`] — Lindqvist (1989) level-ice resistance, Eqs. 12–16 of Xue et al. (2019),
//!   the formula the peridynamic loads of Table 5 are compared with.
//! * [`croasdale`] — Croasdale (1980) 2-D breaking load of level ice on a slope, a check of
//!   the model's bending failure of floating ice (not in the paper).

pub mod lindqvist;
pub use lindqvist::*;

pub mod croasdale;
pub use croasdale::*;
