//! Output writers: CSV, VTU/PVD, PNG.
//!
//! Everything here writes files so that an interrupted run leaves valid output behind:
//! [`atomic`] replaces whole files via temp file + rename (VTU frames, PVD collections, PNGs),
//! and [`CsvWriter`] hands complete rows to the OS as it goes.

pub mod atomic;
pub mod csv;

pub use atomic::{replace_atomic_via_path, write_atomic, write_atomic_with};
pub use csv::{CsvWriter, FloatFormat};
