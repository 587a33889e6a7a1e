//! `icepd plot DIR`: redraw a run's load-history plot from its `ice_load.csv`.

use crate::input_error;
use anyhow::Result;
use std::path::PathBuf;

/// Redraw `DIR/plots/ice_load.png` from `DIR/ice_load.csv`.
#[derive(clap::Args, Debug, Clone)]
pub struct PlotArgs {
    /// A run's output folder (as `icepd run --out DIR` writes it).
    pub dir: PathBuf,
}

pub fn run(a: &PlotArgs) -> Result<()> {
    let png = icepd::sim::replot_loads(&a.dir).map_err(|e| match e {
        icepd::sim::SimError::Input(m) => input_error(m),
        e => e.into(),
    })?;
    println!("{}", png.display());
    Ok(())
}
