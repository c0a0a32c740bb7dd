//! Loading mesh input for subcommands, with the path in error messages.

use crate::CliResult;
use slicekit_core::io::{self, Loaded};
use slicekit_core::mesh::{Mesh, Topology};
use std::path::Path;

/// Reads and validates a mesh; errors name the file.
pub fn load(path: &Path) -> CliResult<Loaded> {
    io::read_mesh(path).map_err(|e| match e {
        io::IoError::Io { .. } | io::IoError::UnknownFormat { .. } => e.to_string().into(),
        other => format!("{}: {other}", path.display()).into(),
    })
}

/// Prints a JSON value on stdout, pretty.
pub fn print_json(v: &serde_json::Value) -> CliResult {
    outln!("{}", serde_json::to_string_pretty(v)?);
    Ok(())
}

/// `--split-non-manifold` of the commands that compute on a mesh (msp, sdf,
/// segment, skeleton).
#[derive(clap::Args, Clone, Copy)]
pub struct SplitArg {
    /// A mesh whose sheets touch at an edge or a vertex: compute on a copy
    /// split there (as `convert --split-non-manifold`: vertex copies after
    /// the input's vertices, faces in their order); the results are the
    /// input's vertices' and faces'.
    #[arg(long)]
    pub split_non_manifold: bool,
}

impl SplitArg {
    /// When asked and the mesh has non-manifold edges or vertices, splits it
    /// there (and says so on stderr); the caller reports on the input's
    /// vertices, the first `n_vertices()` of the copy.
    pub fn apply(self, mesh: &Mesh, topo: &Topology) -> Option<(Mesh, Topology)> {
        if !self.split_non_manifold || topo.is_manifold() {
            return None;
        }
        let (m, r) = slicekit_core::mesh::split_non_manifold(mesh, topo);
        eprintln!(
            "split: {} non-manifold edge(s), {} vertex copies (results on the input's vertices)",
            r.edges,
            r.copied_from.len()
        );
        let t = Topology::new(&m);
        Some((m, t))
    }
}
