use std::fmt::Write;

/// The largest coordinate magnitude accepted: the squares of lengths and
/// the fourth powers of the degenerate-face test stay finite below it.
pub const MAX_COORDINATE: f64 = 1e75;
/// The smallest non-zero extent (largest side of the bounding box) accepted.
pub const MIN_EXTENT: f64 = 1e-75;

/// Why a mesh was refused. Messages name the offending element ids.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum MeshError {
    #[error("the mesh is empty ({vertices} vertices, {faces} faces)")]
    Empty { vertices: usize, faces: usize },
    #[error("vertex {vertex} has a non-finite coordinate ({x}, {y}, {z})")]
    NonFinite {
        vertex: usize,
        x: f64,
        y: f64,
        z: f64,
    },
    #[error(
        "the coordinates reach {magnitude:e} and span {extent:e}: SliceKit takes coordinates up to \
         {MAX_COORDINATE:e} in magnitude spanning at least {MIN_EXTENT:e} (squared lengths would \
         overflow or underflow); rescale the mesh"
    )]
    CoordinateRange { magnitude: f64, extent: f64 },
    #[error("face {face} references vertex {index}, but the mesh has only {n_vertices} vertices")]
    IndexOutOfRange {
        face: usize,
        index: i64,
        n_vertices: usize,
    },
    #[error("face {face} has fewer than 3 corners ({corners})")]
    TooFewCorners { face: usize, corners: usize },
    #[error("face {face} uses vertex {vertex} more than once")]
    RepeatedIndex { face: usize, vertex: u32 },
    #[error("{count} duplicate face(s): {}", list(.pairs.iter().map(|(a, b)| format!("{b} repeats {a}"))))]
    DuplicateFaces {
        count: usize,
        pairs: Vec<(usize, usize)>,
    },
    #[error("every face has zero area ({dropped} dropped)")]
    AllFacesDegenerate { dropped: usize },
    #[error("the mesh is not manifold: {}", describe_nm(.edges, .vertices))]
    NonManifold {
        edges: Vec<[u32; 2]>,
        vertices: Vec<u32>,
    },
    #[error("the mesh is open: {count} boundary edge(s), e.g. {}", list(.examples.iter().map(|e| format!("{}-{}", e[0], e[1]))))]
    Open {
        count: usize,
        examples: Vec<[u32; 2]>,
    },
    #[error(
        "component {component} cannot be oriented consistently (a one-sided surface, like a \
         Möbius strip): face {face} would need both orientations"
    )]
    NonOrientable { component: u32, face: u32 },
    #[error("too large: {what} ({count}) exceeds the limit of {limit}")]
    TooLarge {
        what: &'static str,
        count: usize,
        limit: usize,
    },
}

pub(crate) fn list<I: Iterator<Item = String>>(items: I) -> String {
    let items: Vec<String> = items.collect();
    let mut s = String::new();
    for (i, it) in items.iter().take(10).enumerate() {
        if i > 0 {
            s.push_str(", ");
        }
        s.push_str(it);
    }
    if items.len() > 10 {
        let _ = write!(s, ", … ({} more)", items.len() - 10);
    }
    s
}

fn describe_nm(edges: &[[u32; 2]], vertices: &[u32]) -> String {
    let mut parts = Vec::new();
    if !edges.is_empty() {
        parts.push(format!(
            "{} non-manifold edge(s) (vertex pairs {})",
            edges.len(),
            list(edges.iter().map(|e| format!("{}-{}", e[0], e[1])))
        ));
    }
    if !vertices.is_empty() {
        parts.push(format!(
            "{} non-manifold vertex/vertices ({})",
            vertices.len(),
            list(vertices.iter().map(|v| v.to_string()))
        ));
    }
    parts.join("; ")
}
