//! Output names, checked before any work: the extension test, and the
//! formats of the commands that write per-vertex or per-face values — a
//! table of their own (`.csv`, `.seg`) or a mesh, where only PLY has
//! properties to hold the values.

use crate::CliResult;
use slicekit_core::io;
use std::path::Path;

/// Whether `p` ends in `.ext` (any case).
pub fn has_ext(p: &Path, ext: &str) -> bool {
    p.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case(ext))
}

/// Fails early (before any work) when `o` is neither the command's own
/// table format (`.csv`, `.seg`) nor a mesh format, and says so when the
/// mesh format cannot hold the values.
pub fn check(o: Option<&Path>, table: Option<&str>) -> CliResult {
    let Some(o) = o.filter(|o| !table.is_some_and(|t| has_ext(o, t))) else {
        return Ok(());
    };
    let or_table = table.map_or(String::new(), |t| format!(" .{t}, or"));
    let format = io::Format::from_path(o).map_err(|_| {
        format!(
            "{}: unknown output format (use{or_table} a mesh: .ply keeps the values, \
             .obj, .off or .stl the geometry only; optionally .gz)",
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
