//! Output writers: CSV, VTU/PVD, PNG.
//!
//! Everything here writes files so that an interrupted run leaves valid output behind:
//! [`atomic`] replaces whole files via temp file + rename (VTU frames, PVD collections, PNGs),
//! and [`CsvWriter`] hands complete rows to the OS as it goes.

pub mod atomic;
pub mod csv;
pub mod folder;
pub mod plot;
pub mod vtk;

pub use atomic::{replace_atomic_via_path, write_atomic, write_atomic_with};
pub use csv::{read_columns, read_columns_checked, CsvWriter, FloatFormat};
pub use plot::{
    line_plot_png, scatter_field_png, ColourMap, FieldImage, LegendPosition, LinePlot, Polyline,
    Series, SeriesStyle, FONT_FAMILY,
};
pub use vtk::{
    write_vtu, write_vtu_with, PvdWriter, ScalarData, Vec3Data, VtkEncoding, VtuFrame, VTK_VERTEX,
};

/// Errors from the VTU and PNG writers.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// The operating system refused a file operation.
    #[error("I/O error: {0}")]
    Io(#[from] std::io::Error),
    /// The data cannot be written as asked (length mismatch, no finite values, bad range...).
    #[error("invalid output data: {0}")]
    InvalidData(String),
    /// The plotting backend failed.
    #[error("plotting failed: {0}")]
    Plot(String),
}

impl OutputError {
    pub(crate) fn invalid(msg: impl Into<String>) -> Self {
        Self::InvalidData(msg.into())
    }
}
