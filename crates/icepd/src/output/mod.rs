//! Output writers: CSV, VTU/PVD, PNG.
