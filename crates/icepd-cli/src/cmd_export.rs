//! `icepd export-stl`: a scenario's structure as a closed STL mesh, to inspect it, to start a
//! hull of one's own from the parametric bow, or to run it back as `kind = "mesh"`.

use crate::cmd_run::load_with;
use crate::{flag_out_of_range, input_error};
use anyhow::{Context, Result};
use icepd::bodies::mesh::{write_binary_stl, TriMesh};
use std::path::PathBuf;

/// Write a scenario's structure as a binary STL file (body frame, metres).
#[derive(clap::Args, Debug, Clone)]
pub struct ExportArgs {
    /// Scenario file (TOML); default: the built-in demo.
    pub scenario: Option<PathBuf>,
    /// The STL file to write; an existing file is not overwritten.
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
    /// Largest distance between the mesh's corners (m); default: the structure's particle
    /// spacing (dx/2 unless the scenario sets it).
    #[arg(long, value_name = "M", allow_negative_numbers = true)]
    pub spacing_m: Option<f64>,
    /// Set a scenario key (repeatable), as for `icepd run`.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
}

pub fn run(a: &ExportArgs) -> Result<()> {
    if let Some(h) = a.spacing_m {
        if !(h.is_finite() && h > 0.0) {
            return Err(flag_out_of_range("--spacing-m", h, "a positive length (m)"));
        }
    }
    if a.out.exists() {
        return Err(input_error(format!(
            "--out {}: the file exists; icepd does not overwrite it (remove it or name another)",
            a.out.display()
        )));
    }
    let (s, _) = load_with(a.scenario.as_deref(), &a.set)?;
    let shape = s
        .structure
        .shape
        .build()
        .map_err(|e| input_error(format!("structure.shape.{e}")))?;
    let spacing = a.spacing_m.unwrap_or_else(|| s.structure_spacing());
    let triangles = shape.triangles(spacing);
    // The written mesh is checked as `kind = "mesh"` will read it: closed and outward.
    let mesh = TriMesh::new(&triangles)
        .map_err(|e| anyhow::anyhow!("the exported mesh is not valid ({e}); please report it"))?;
    std::fs::write(&a.out, write_binary_stl(&triangles))
        .with_context(|| format!("writing {}", a.out.display()))?;
    let (lo, hi) = mesh.bounding_box_m();
    println!(
        "{}: {} triangles, volume {:.4} m³, area {:.4} m², box ({:.3}, {:.3}, {:.3}) – ({:.3}, {:.3}, {:.3}) m (body frame; corners at most {spacing} m apart)",
        a.out.display(),
        mesh.triangle_count(),
        mesh.volume(),
        mesh.area(),
        lo[0],
        lo[1],
        lo[2],
        hi[0],
        hi[1],
        hi[2]
    );
    Ok(())
}
