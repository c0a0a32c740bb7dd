//! Mesh file I/O: OBJ, PLY (ASCII, binary little and big endian), OFF, STL
//! (ASCII and binary), read and write, optionally gzip-compressed
//! (`*.off.gz`: read by the magic bytes, written by the name). PLY carries
//! per-vertex and per-face scalar properties ([`Attributes`]).
//!
//! The readers are hand-written (see the README for why): one error model
//! with line or byte positions, no allocation sized by a declared count that
//! the file cannot back, and a single pass over an in-memory buffer.

mod attributes;
mod error;
mod obj;
mod off;
mod ply;
mod stl;
mod text;

pub use attributes::{Attributes, Property, ScalarType};
pub use error::IoError;

use crate::mesh::{build, Mesh, PolygonSoup, Report};
use std::io::{Read, Write};
use std::path::{Path, PathBuf};

/// A file format, with its encoding where the format has several.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    Obj,
    Off,
    Ply(PlyEncoding),
    Stl { binary: bool },
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlyEncoding {
    Ascii,
    BinaryLittleEndian,
    BinaryBigEndian,
}

impl Format {
    /// The format named by a path's extension (a trailing `.gz` is skipped);
    /// binary encodings are the default for writing.
    pub fn from_path(path: &Path) -> Result<Format, IoError> {
        let name = path
            .file_name()
            .and_then(|n| n.to_str())
            .unwrap_or("")
            .to_ascii_lowercase();
        let name = name.strip_suffix(".gz").unwrap_or(&name);
        let ext = name.rsplit_once('.').map(|(_, e)| e).unwrap_or("");
        match ext {
            "obj" => Ok(Format::Obj),
            "off" => Ok(Format::Off),
            "ply" => Ok(Format::Ply(PlyEncoding::BinaryLittleEndian)),
            "stl" => Ok(Format::Stl { binary: true }),
            _ => Err(IoError::UnknownFormat {
                path: path.to_path_buf(),
            }),
        }
    }

    pub fn name(&self) -> &'static str {
        match self {
            Format::Obj => "obj",
            Format::Off => "off",
            Format::Ply(_) => "ply",
            Format::Stl { .. } => "stl",
        }
    }
}

/// A mesh read from a file: the validated mesh, what was repaired, and the
/// file's properties (face properties already mapped to triangles).
#[derive(Clone, Debug)]
pub struct Loaded {
    pub mesh: Mesh,
    pub report: Report,
    pub attributes: Attributes,
    pub format: Format,
}

/// Refuse files larger than this (decompressed), before reading them.
pub const MAX_FILE_BYTES: u64 = 4 << 30;

/// Reads a whole file, gunzipping when it starts with the gzip magic.
pub fn read_file_bytes(path: &Path) -> Result<Vec<u8>, IoError> {
    let io = |e| IoError::Io {
        path: path.to_path_buf(),
        source: e,
    };
    let meta = std::fs::metadata(path).map_err(io)?;
    if meta.is_dir() {
        return Err(IoError::Io {
            path: path.to_path_buf(),
            source: std::io::Error::other("is a directory"),
        });
    }
    if meta.len() > MAX_FILE_BYTES {
        return Err(IoError::Parse {
            format: "file",
            at: String::new(),
            msg: format!(
                "{} bytes is over the {} byte limit",
                meta.len(),
                MAX_FILE_BYTES
            ),
        });
    }
    let bytes = std::fs::read(path).map_err(io)?;
    if bytes.starts_with(&[0x1f, 0x8b]) {
        let mut out = Vec::new();
        flate2::read::MultiGzDecoder::new(&bytes[..])
            .take(MAX_FILE_BYTES + 1)
            .read_to_end(&mut out)
            .map_err(|e| IoError::Parse {
                format: "gzip",
                at: String::new(),
                msg: e.to_string(),
            })?;
        if out.len() as u64 > MAX_FILE_BYTES {
            return Err(IoError::Parse {
                format: "gzip",
                at: String::new(),
                msg: "decompressed size over the limit".into(),
            });
        }
        return Ok(out);
    }
    Ok(bytes)
}

/// Parses bytes in the given format into a polygon soup and its properties
/// (per input polygon). The PLY and STL encodings are detected from the data.
pub fn parse(bytes: &[u8], format: Format) -> Result<(PolygonSoup, Attributes), IoError> {
    match format {
        Format::Obj => obj::read(bytes).map(|s| (s, Attributes::default())),
        Format::Off => off::read(bytes).map(|s| (s, Attributes::default())),
        Format::Ply(_) => ply::read(bytes),
        Format::Stl { .. } => stl::read(bytes).map(|s| (s, Attributes::default())),
    }
}

/// Reads, parses and validates a mesh file.
pub fn read_mesh(path: &Path) -> Result<Loaded, IoError> {
    let format = Format::from_path(path)?;
    let bytes = read_file_bytes(path)?;
    load_bytes(&bytes, format)
}

/// Parses and validates mesh bytes.
pub fn load_bytes(bytes: &[u8], format: Format) -> Result<Loaded, IoError> {
    let (soup, attrs) = parse(bytes, format)?;
    attrs.check_lengths(soup.positions.len(), soup.n_polygons())?;
    let (mesh, report) = build(soup)?;
    let attributes = attrs.for_triangles(&mesh.face_origin);
    Ok(Loaded {
        mesh,
        report,
        attributes,
        format,
    })
}

/// Encodes a mesh with its properties. OBJ, OFF and STL carry no properties.
pub fn encode(mesh: &Mesh, attrs: &Attributes, format: Format) -> Result<Vec<u8>, IoError> {
    attrs.check_lengths(mesh.n_vertices(), mesh.n_faces())?;
    let mut out = Vec::with_capacity(64 + 40 * mesh.n_vertices() + 16 * mesh.n_faces());
    match format {
        Format::Obj => obj::write(mesh, &mut out),
        Format::Off => off::write(mesh, &mut out),
        Format::Ply(enc) => ply::write(mesh, attrs, enc, &mut out),
        Format::Stl { binary } => stl::write(mesh, binary, &mut out),
    }
    Ok(out)
}

/// Writes `bytes` to `path` atomically: a temporary file beside it, then a
/// rename, so an error never leaves a partial file behind.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), IoError> {
    let io = |e| IoError::Io {
        path: path.to_path_buf(),
        source: e,
    };
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = path
        .file_name()
        .ok_or_else(|| io(std::io::Error::other("no file name")))?;
    let mut tmp_name = std::ffi::OsString::from(".");
    tmp_name.push(name);
    tmp_name.push(format!(".tmp{}", std::process::id()));
    let tmp: PathBuf = dir.join(tmp_name);
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if let Err(e) = result {
        let _ = std::fs::remove_file(&tmp);
        return Err(io(e));
    }
    Ok(())
}

/// Whether a path's name ends in `.gz` (any case): such a file is written
/// gzip-compressed ([`write_file`]).
pub fn is_gz(path: &Path) -> bool {
    path.file_name()
        .and_then(|n| n.to_str())
        .is_some_and(|n| n.to_ascii_lowercase().ends_with(".gz"))
}

/// [`write_atomic`], gzip-compressed when the name ends in `.gz` — so that
/// `out.off.gz` is what its name says (the readers gunzip by the magic
/// bytes, whatever the name).
pub fn write_file(path: &Path, bytes: &[u8]) -> Result<(), IoError> {
    if !is_gz(path) {
        return write_atomic(path, bytes);
    }
    let mut enc = flate2::write::GzEncoder::new(
        Vec::with_capacity(bytes.len() / 3),
        flate2::Compression::default(),
    );
    let gz = enc.write_all(bytes).and_then(|()| enc.finish());
    let gz = gz.map_err(|e| IoError::Io {
        path: path.to_path_buf(),
        source: e,
    })?;
    write_atomic(path, &gz)
}

/// Encodes and writes a mesh, format from the extension (`.gz` compressed).
pub fn write_mesh(path: &Path, mesh: &Mesh, attrs: &Attributes) -> Result<(), IoError> {
    let format = Format::from_path(path)?;
    let bytes = encode(mesh, attrs, format)?;
    write_file(path, &bytes)
}

/// A value as compact JSON text (for hosts that take JSON strings).
pub fn json_string<T: serde::Serialize>(v: &T) -> String {
    serde_json::to_string(v).unwrap_or_else(|e| format!("{{\"error\":\"{e}\"}}"))
}
