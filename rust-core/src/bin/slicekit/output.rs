//! Outputs of the commands that write per-vertex or per-face values: their
//! names, checked before any work (a table of their own, `.csv` or `.seg`,
//! or a mesh, where only PLY has properties to hold the values), and the
//! `quality` property that carries the values into MeshLab.

use crate::CliResult;
use slicekit_core::io::{self, Property, ScalarType};
use std::path::Path;

/// Whether `p` ends in `.ext` (any case).
pub fn has_ext(p: &Path, ext: &str) -> bool {
    p.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case(ext))
}

/// Whether `p` ends in `.ext` or `.ext.gz` (any case): a text output that
/// [`io::write_file`] compresses when the name says so.
pub fn text_ext(p: &Path, ext: &str) -> bool {
    match p.file_stem().filter(|_| io::is_gz(p)) {
        Some(stem) => has_ext(Path::new(stem), ext),
        None => has_ext(p, ext),
    }
}

/// Fails early (before any work) when `o` is neither the command's own
/// table format (`.csv`, `.seg`) nor a mesh format, and says so when the
/// mesh format cannot hold the values.
pub fn check(o: Option<&Path>, table: Option<&str>) -> CliResult {
    let Some(o) = o.filter(|o| !table.is_some_and(|t| text_ext(o, t))) else {
        return Ok(());
    };
    let or_table = table.map_or(String::new(), |t| format!(" .{t}, or"));
    let format = io::Format::from_path(o).map_err(|_| {
        format!(
            "{}: unknown output format (use{or_table} a mesh: .ply keeps the values, \
             .obj, .off or .stl the geometry only; any of them .gz to compress)",
            o.display()
        )
    })?;
    if !matches!(format, io::Format::Ply(_)) {
        eprintln!(
            "note: {} will hold the geometry only; .ply keeps the values as properties",
            o.display()
        );
    }
    Ok(())
}

/// The values again as `quality` (float): the property MeshLab reads into
/// its vertex or face quality, which its own filters (Colorize by Quality,
/// Select by Quality, the histogram) work on; other readers ignore it or
/// keep it as one more attribute. A non-finite value (an SDF vertex whose
/// rays found no opposite side) is 0, as the MeshLab filter gives it: NaN
/// would spoil MeshLab's quality range.
pub fn quality(values: impl IntoIterator<Item = f64>) -> Property {
    let finite = values
        .into_iter()
        .map(|v| if v.is_finite() { v } else { 0.0 });
    Property::new("quality", ScalarType::F32, finite.collect())
}
