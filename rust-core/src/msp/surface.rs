//! The walking structure of the slice walker: flat face records with twins,
//! vertex → faces, and positions, all renumbered along a Morton (Z-order)
//! curve so that the faces a walk visits, and the vertices processed one
//! after another, sit close together in memory.
//!
//! A step is a chain of dependent loads (face → twin → vertex), so each face
//! keeps its corners and its three twins (`neighbour face << 2 | slot`) in one
//! 24-byte record. Renumbering changes no result: corner order inside a face
//! is kept, and the walker orders its starting edges by the *input* face id
//! ([`SliceSurface::input_face`]), so every walk visits the same faces in the
//! same order as on the input numbering (a test checks the bits).

use crate::mesh::{geometry, Mesh, Topology, Vec3, NONE};
use rayon::prelude::*;

#[derive(Clone, Copy, Debug)]
pub(crate) struct FaceRec {
    /// Corners, counter-clockwise (walk ids).
    pub v: [u32; 3],
    /// Twin of side `i` (corner `i` → `i+1`): `g << 2 | slot in g`, or [`NONE`].
    pub adj: [u32; 3],
}

/// What the walker needs of a mesh, built once per MSP run.
pub struct SliceSurface {
    pub(crate) pos: Vec<Vec3>,
    pub(crate) faces: Vec<FaceRec>,
    vf_start: Vec<u32>,
    vf: Vec<u32>,
    /// Walk face → input face.
    face_old: Vec<u32>,
    /// Walk vertex → input vertex, and back.
    vert_old: Vec<u32>,
    vert_new: Vec<u32>,
}

/// Spreads the low 21 bits of `x` to every third bit.
fn spread(mut x: u64) -> u64 {
    x &= 0x1f_ffff;
    x = (x | x << 32) & 0x1f00000000ffff;
    x = (x | x << 16) & 0x1f0000ff0000ff;
    x = (x | x << 8) & 0x100f00f00f00f00f;
    x = (x | x << 4) & 0x10c30c30c30c30c3;
    (x | x << 2) & 0x1249249249249249
}

/// Morton order of points: indices sorted by Z-order code, ties by index.
fn morton_order(points: impl ExactSizeIterator<Item = Vec3>, lo: Vec3, hi: Vec3) -> Vec<u32> {
    let scale = (hi - lo).max(Vec3::splat(1e-300));
    let q = |c: f64| ((c.clamp(0.0, 1.0)) * 2_097_151.0) as u64;
    let mut keyed: Vec<(u64, u32)> = points
        .enumerate()
        .map(|(i, p)| {
            let t = (p - lo) / scale;
            (
                spread(q(t.x)) | spread(q(t.y)) << 1 | spread(q(t.z)) << 2,
                i as u32,
            )
        })
        .collect();
    keyed.sort_unstable();
    keyed.into_iter().map(|(_, i)| i).collect()
}

impl SliceSurface {
    /// Builds the structure, renumbered in Morton order.
    pub fn new(mesh: &Mesh, topo: &Topology) -> Self {
        let (lo, hi) = geometry::bounds(&mesh.positions);
        let (vert_old, face_old) = rayon::join(
            || morton_order(mesh.positions.iter().copied(), lo, hi),
            || {
                let centroids = (0..mesh.n_faces()).map(|f| {
                    let [a, b, c] = mesh.corners(f);
                    (a + b + c) / 3.0
                });
                morton_order(centroids, lo, hi)
            },
        );
        Self::with_order(mesh, topo, vert_old, face_old)
    }

    /// Builds the structure in input order (for tests and tiny meshes).
    pub fn identity(mesh: &Mesh, topo: &Topology) -> Self {
        let nv = mesh.n_vertices() as u32;
        let nf = mesh.n_faces() as u32;
        Self::with_order(mesh, topo, (0..nv).collect(), (0..nf).collect())
    }

    fn with_order(mesh: &Mesh, topo: &Topology, vert_old: Vec<u32>, face_old: Vec<u32>) -> Self {
        let nv = mesh.n_vertices();
        let mut vert_new = vec![0u32; nv];
        for (n, &o) in vert_old.iter().enumerate() {
            vert_new[o as usize] = n as u32;
        }
        let mut face_new = vec![0u32; face_old.len()];
        for (n, &o) in face_old.iter().enumerate() {
            face_new[o as usize] = n as u32;
        }
        let pos = vert_old
            .iter()
            .map(|&o| mesh.positions[o as usize])
            .collect();
        let faces = face_old
            .par_iter()
            .map(|&fo| {
                let f = fo as usize;
                let t = mesh.triangles[f];
                let mut adj = [NONE; 3];
                for (s, a) in adj.iter_mut().enumerate() {
                    let g = topo.face_neighbors[f][s];
                    if g == NONE {
                        continue;
                    }
                    let (u, w) = (t[s], t[(s + 1) % 3]);
                    let tg = mesh.triangles[g as usize];
                    let slot = (0..3)
                        .find(|&k| {
                            let (x, y) = (tg[k], tg[(k + 1) % 3]);
                            (x == u && y == w) || (x == w && y == u)
                        })
                        .expect("twin shares the edge");
                    *a = face_new[g as usize] << 2 | slot as u32;
                }
                FaceRec {
                    v: t.map(|v| vert_new[v as usize]),
                    adj,
                }
            })
            .collect();
        let mut vf_start = Vec::with_capacity(nv + 1);
        let mut vf = Vec::with_capacity(topo.vf.len());
        vf_start.push(0);
        for &o in &vert_old {
            vf.extend(
                topo.vertex_faces(o as usize)
                    .iter()
                    .map(|&f| face_new[f as usize]),
            );
            vf_start.push(vf.len() as u32);
        }
        SliceSurface {
            pos,
            faces,
            vf_start,
            vf,
            face_old,
            vert_old,
            vert_new,
        }
    }

    pub fn n_faces(&self) -> usize {
        self.faces.len()
    }

    pub fn n_vertices(&self) -> usize {
        self.pos.len()
    }

    /// Faces around walk vertex `v` (walk ids).
    #[inline]
    pub fn vertex_faces(&self, v: u32) -> &[u32] {
        &self.vf[self.vf_start[v as usize] as usize..self.vf_start[v as usize + 1] as usize]
    }

    /// The input face id of walk face `f`.
    #[inline]
    pub fn input_face(&self, f: u32) -> u32 {
        self.face_old[f as usize]
    }

    /// Input vertex id of walk vertex `v`.
    #[inline]
    pub fn input_vertex(&self, v: u32) -> u32 {
        self.vert_old[v as usize]
    }

    /// Walk id of input vertex `v`.
    #[inline]
    pub fn walk_vertex(&self, v: u32) -> u32 {
        self.vert_new[v as usize]
    }
}
