//! The mesh core: an indexed triangle mesh ([`Mesh`]), its validation from a
//! polygon soup ([`build`]), connectivity built once ([`Topology`]) and the
//! per-mesh geometric quantities ([`geometry`]).

mod build;
pub mod distance;
mod error;
pub mod geometry;
pub mod holes;
pub mod orient;
pub mod patch;
mod report;
pub mod shapes;
pub mod split;
mod topology;
mod triangulate;
pub mod weld;

pub use build::{build, PolygonSoup};
pub use error::{MeshError, MAX_COORDINATE, MIN_EXTENT};
pub use holes::{boundary_loops, fill_holes, fill_holes_with, FillParams, Filled, Patch};
pub use orient::{orient, Orientation, Sense};
pub use report::Report;
pub use split::{split_non_manifold, Split};
pub use topology::{Topology, NONE};
pub use triangulate::triangulate_polygon;
pub use weld::{weld, Welded};

/// The vector type used for positions everywhere (see the crate docs for why f64).
pub type Vec3 = glam::DVec3;

/// An indexed triangle mesh, validated (see [`build`]): finite positions,
/// in-range indices, no repeated index in a face, no duplicate or zero-area faces.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh {
    /// Vertex positions.
    pub positions: Vec<Vec3>,
    /// Triangles as vertex index triples, counter-clockwise seen from outside.
    pub triangles: Vec<[u32; 3]>,
    /// For each triangle, the index of the input polygon it came from, so results
    /// per face can be mapped back to quads and n-gons of the source file.
    pub face_origin: Vec<u32>,
}

impl Mesh {
    /// Number of vertices.
    pub fn n_vertices(&self) -> usize {
        self.positions.len()
    }

    /// Number of triangles.
    pub fn n_faces(&self) -> usize {
        self.triangles.len()
    }

    /// The three corner positions of triangle `f`.
    #[inline]
    pub fn corners(&self, f: usize) -> [Vec3; 3] {
        let t = self.triangles[f];
        [
            self.positions[t[0] as usize],
            self.positions[t[1] as usize],
            self.positions[t[2] as usize],
        ]
    }

    /// The faces for which `keep` holds (by face id), in order, with the
    /// vertices they use (in order of first use; the rest dropped) and their
    /// `face_origin`s; also each kept face's id here.
    pub fn select_faces(&self, keep: impl Fn(usize) -> bool) -> (Mesh, Vec<usize>) {
        let mut out = Mesh::default();
        let mut map = vec![u32::MAX; self.n_vertices()];
        let mut kept = Vec::new();
        for (f, t) in self.triangles.iter().enumerate() {
            if !keep(f) {
                continue;
            }
            out.triangles.push(t.map(|v| {
                if map[v as usize] == u32::MAX {
                    map[v as usize] = out.positions.len() as u32;
                    out.positions.push(self.positions[v as usize]);
                }
                map[v as usize]
            }));
            out.face_origin.push(self.face_origin[f]);
            kept.push(f);
        }
        (out, kept)
    }

    /// A triangle mesh from positions and triangles, validated like file input.
    pub fn from_triangles(
        positions: Vec<Vec3>,
        triangles: &[[u32; 3]],
    ) -> Result<(Mesh, Report), MeshError> {
        let soup = PolygonSoup::from_triangles(positions, triangles);
        build(soup)
    }
}
