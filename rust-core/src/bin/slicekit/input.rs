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
