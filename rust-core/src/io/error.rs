use crate::mesh::MeshError;
use std::path::PathBuf;

/// Why a file could not be read or written.
#[derive(Debug, thiserror::Error)]
pub enum IoError {
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{}: unknown mesh format (use .obj, .ply, .off or .stl, optionally .gz)", path.display())]
    UnknownFormat { path: PathBuf },
    #[error("{format}{}: {msg}", if at.is_empty() { String::new() } else { format!(" {at}") })]
    Parse {
        format: &'static str,
        at: String,
        msg: String,
    },
    #[error("{0}")]
    Mesh(#[from] MeshError),
}

impl IoError {
    pub(crate) fn parse(
        format: &'static str,
        at: impl Into<String>,
        msg: impl Into<String>,
    ) -> Self {
        IoError::Parse {
            format,
            at: at.into(),
            msg: msg.into(),
        }
    }
}
