//! Loading mesh input for subcommands, with the path in error messages.

use crate::CliResult;
use slicekit_core::io::{self, Loaded};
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

/// `--split-non-manifold`: when asked and the mesh has non-manifold edges or
/// vertices, the mesh the command computes on, split there (the sheets that
/// touch get their own vertex copies, appended after the input's vertices;
/// faces keep their order), with its topology. The caller reports results on
/// the input's vertices — the first `n_vertices()` of the split mesh.
pub fn split_if_asked(
    asked: bool,
    mesh: &slicekit_core::mesh::Mesh,
    topo: &slicekit_core::mesh::Topology,
) -> Option<(slicekit_core::mesh::Mesh, slicekit_core::mesh::Topology)> {
    if !asked || topo.is_manifold() {
        return None;
    }
    let (m, r) = slicekit_core::mesh::split_non_manifold(mesh, topo);
    eprintln!(
        "split: {} non-manifold edge(s), {} vertex copies (results on the input's vertices)",
        r.edges,
        r.copied_from.len()
    );
    let t = slicekit_core::mesh::Topology::new(&m);
    Some((m, t))
}
