//! Empirical ice-resistance formulas.
